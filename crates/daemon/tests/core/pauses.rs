//! Host pauses of 15, 50 and 150 ms: the learner learns exactly what it learns without the pause
//! (the samples buffered meanwhile are learned in order, each tick interpolated at its own time),
//! and the robot gets one target per wake-up, never a burst and never a leap.

use crate::harness::{Bench, MS, OMEGA, START, assert_smooth, config};
use rhythm_robot::Arm;

/// Learns for 6 s, pauses once for `pause_ns`, learns on to 12 s.
fn run(pause_ns: Option<u64>) -> Bench {
    let mut bench = Bench::new(&config());
    bench.run(6.0);
    if let Some(p) = pause_ns {
        let wake = bench.wake(p);
        assert_eq!(
            wake.missed,
            p / (10 * MS),
            "the skipped deadlines are counted"
        );
    }
    while bench.schedule.deadline() < START + 12_000 * MS {
        bench.wake(30_000);
    }
    bench
}

#[test]
fn a_pause_loses_nothing_and_moves_nothing_too_fast() {
    let calm = run(None);
    let omega = calm.controller.learner().omega(0);
    assert!(
        (omega - OMEGA).abs() < 0.02 * OMEGA,
        "the calm run learns the figure-8: Ω = {omega}"
    );
    for pause_ms in [15, 50, 150] {
        let paused = run(Some(pause_ms * MS));
        // Nothing lost: every learner tick ran, in order, with the same demonstration.
        assert_eq!(
            paused.primitive(),
            calm.primitive(),
            "after a {pause_ms} ms pause the learner differs from the calm run"
        );
        let c = paused.controller.counters();
        assert_eq!(c.learner_ticks, calm.controller.counters().learner_ticks);
        assert!(c.catch_up_ticks >= pause_ms / 10, "{pause_ms} ms: {c:?}");
        assert_eq!((c.dropped_ticks, c.limit_clamps), (0, 0));
        // One target per wake-up: the pause's wake-up sent one, not one per skipped deadline.
        let skipped = pause_ms / 10;
        assert_eq!(
            paused.trace.targets.len() + skipped as usize,
            calm.trace.targets.len()
        );
        // Nothing jumping: every step within the velocity and acceleration limits.
        assert_smooth(&paused.model, &paused.trace);
        // And the hand is back on the calm run's path within three seconds.
        let hand = |q: &[f64; 8]| {
            paused
                .model
                .arm(Arm::Right)
                .hand_position(&Arm::Right.joints_of(q))
        };
        let after = START + 9_000 * MS;
        let mut compared = 0;
        for (t, p) in paused.trace.targets.iter().filter(|(t, _)| *t >= after) {
            if let Some((_, c)) = calm.trace.targets.iter().find(|(tc, _)| tc == t) {
                let d = (hand(&p.positions) - hand(&c.positions)).norm();
                assert!(
                    d < 1e-6,
                    "{pause_ms} ms pause: the hand is {d} m off the calm path at {t}"
                );
                compared += 1;
            }
        }
        assert!(compared > 250, "{compared}");
    }
}

#[test]
fn a_pause_beyond_the_catch_up_limit_is_dropped_and_counted() {
    let mut c = config();
    c.timing.catch_up_max = 20;
    let mut bench = Bench::new(&c);
    bench.run(3.0);
    bench.wake(400 * MS);
    bench.run(2.0);
    let counters = bench.controller.counters();
    // 41 learner ticks were due at the late wake-up; 20 ran, 21 were dropped.
    assert_eq!(counters.dropped_ticks, 21, "{counters:?}");
    assert_smooth(&bench.model, &bench.trace);
}
