//! Slow-down feedback through the daemon: with `daemon.mapping.feedback` on, the robot's measured
//! posture (ỹ) reaches the learner, so a held arm makes the replayed movement wait (eqs. (16)–(17))
//! and a free arm lets it run; with it off, the movement runs on whatever the arm does.

use crate::harness::{Bench, config};
use rhythm_wire::Mode;

/// Phase travelled by clock 0 over `seconds` of wake-ups, rad.
fn travel(bench: &mut Bench, seconds: f64) -> f64 {
    let mut total = 0.0;
    let mut last = bench.controller.learner().phase(0);
    for _ in 0..(seconds * 100.0).round() as usize {
        bench.wake(30_000);
        let now = bench.controller.learner().phase(0);
        total += (now - last).rem_euclid(std::f64::consts::TAU);
        last = now;
    }
    total
}

fn replaying(feedback: bool) -> Bench {
    let mut c = config();
    c.mapping.feedback = feedback;
    let mut bench = Bench::new(&c);
    bench.run(12.0);
    assert!(bench.controller.learned());
    bench.controller.set_mode(Mode::Replay);
    bench.run(1.0);
    bench
}

#[test]
fn a_held_arm_makes_the_replay_wait_only_with_feedback() {
    let mut with = replaying(true);
    let omega = with.controller.learner().omega(0);
    let free = travel(&mut with, 2.0);
    assert!(
        (free / (2.0 * omega) - 1.0).abs() < 0.05,
        "a free arm: {free} rad in 2 s at Ω = {omega}"
    );
    with.held = true;
    let held = travel(&mut with, 2.0);
    assert!(
        held < 0.5 * free,
        "a held arm slows the phase: {held} rad against {free} rad"
    );

    let mut without = replaying(false);
    without.held = true;
    let omega = without.controller.learner().omega(0);
    let ignored = travel(&mut without, 2.0);
    assert!(
        (ignored / (2.0 * omega) - 1.0).abs() < 0.05,
        "without feedback: {ignored} rad"
    );
}
