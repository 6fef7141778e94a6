//! Hot switches of mode and modulation at random ticks never move a target by more than the
//! velocity limit allows in one tick, and replay is refused before anything is learned.

use crate::harness::{Bench, assert_smooth, config};
use rand::{Rng, SeedableRng};
use rhythm_wire::{Mode, Modulation, ReplyCode};

#[test]
fn random_hot_switches_never_make_a_target_jump() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    let mut bench = Bench::new(&config());
    assert_eq!(
        bench.controller.set_mode(Mode::Replay).code,
        ReplyCode::Rejected
    );
    bench.run(8.0);
    let mut switches = 0;
    for _ in 0..1500 {
        if rng.random_bool(0.02) {
            let outcome = match rng.random_range(0..4) {
                0 => bench.controller.set_mode(Mode::Learn),
                1 => bench.controller.set_mode(Mode::Replay),
                2 => bench.controller.set_mode(Mode::Hold),
                _ => bench.controller.modulate(&Modulation {
                    omega: Some(rng.random_range(2.0..12.0)),
                    r: Some(rng.random_range(0.0..2.0)),
                    g: Some(rng.random_range(-0.5..0.5)),
                }),
            };
            if outcome.code == ReplyCode::Ok {
                switches += 1;
            }
        }
        bench.wake(rng.random_range(0..3_000_000));
    }
    assert!(switches > 15, "{switches}");
    assert_smooth(&bench.model, &bench.trace);
    assert_eq!(bench.controller.counters().limit_clamps, 0);
}

#[test]
fn modulation_applies_in_replay_only_and_scales_the_learned_amplitude() {
    let mut bench = Bench::new(&config());
    bench.run(8.0);
    let m = Modulation {
        omega: Some(10.0),
        r: Some(1.5),
        g: Some(0.1),
    };
    assert_eq!(bench.controller.modulate(&m).code, ReplyCode::Rejected);
    assert_eq!(bench.controller.set_mode(Mode::Replay).code, ReplyCode::Ok);
    let r_learned = bench.controller.learner().replay_modulation(0).1;
    let learner = bench.controller.learner();
    let ratios: Vec<f64> = (0..learner.n_clocks())
        .map(|c| learner.omega(c) / learner.omega(0))
        .collect();
    assert_eq!(bench.controller.modulate(&m).code, ReplyCode::Ok);
    let learner = bench.controller.learner();
    assert_eq!(learner.omega(0), 10.0);
    // With a clock per DOF, the others keep their learned ratio to the first.
    for (c, ratio) in ratios.iter().enumerate() {
        assert!((learner.omega(c) - 10.0 * ratio).abs() < 1e-12);
    }
    assert_eq!(learner.replay_modulation(0), (0.1, 1.5 * r_learned));
    // Setting r = 1.5 again is idempotent: a factor of the learned amplitude, not cumulative.
    bench.controller.modulate(&m);
    assert_eq!(
        bench.controller.learner().replay_modulation(1).1,
        1.5 * r_learned
    );
    bench.run(3.0);
    assert_smooth(&bench.model, &bench.trace);
}
