//! Host pauses of 15, 50 and 150 ms: the learner learns exactly what it learns without the pause
//! (the samples buffered meanwhile are learned in order, each tick interpolated at its own time),
//! and the robot gets at most one target per wake-up, never a burst and never a leap.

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
        // One target per wake-up, not one per skipped deadline. After a gap in the targets beyond
        // the joint server's hold timeout less 5 ms (25 ms: a wake-up 15 ms late is within it) the
        // pause's wake-up sends none: the arm may have braked, and the targets restart from the
        // next joint state, measured after it.
        let skipped = pause_ms / 10 + u64::from(pause_ms > 15);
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

/// A pause longer than the joint server's hold timeout (30 ms, less 5 ms) may leave the arm
/// braked where the targets stopped: no target goes out until a joint state that arrived after
/// the pause's wake-up, and the targets restart from that posture, not from the old stream. A
/// shorter pause continues the stream (the test above).
#[test]
fn after_a_pause_beyond_the_hold_timeout_the_targets_restart_from_the_braked_arm() {
    let config = config();
    let model = rhythm_robot::RobotModel::hoap2();
    let mut bench = Bench::new(&config);
    bench.run(6.0);
    let resyncs = bench.controller.counters().resyncs;
    let sent = bench.trace.targets.len();
    // 60 ms without a wake-up; the first wake-up after it has no joint state newer than the gap.
    bench.silent_robot = true;
    bench.wake(60 * MS);
    bench.wake(30_000);
    assert_eq!(
        bench.trace.targets.len(),
        sent,
        "no target before a fresh joint state"
    );
    // The arm braked 0.05 rad short on its shoulder; its state arrives.
    let mut braked = bench.trace.targets.last().unwrap().1.positions;
    braked[0] -= 0.05;
    bench.robot_q = braked;
    bench.held = true;
    bench.silent_robot = false;
    bench.wake(30_000);
    assert_eq!(bench.trace.targets.len(), sent + 1);
    assert_eq!(bench.controller.counters().resyncs, resyncs + 1);
    let first = bench.trace.targets.last().unwrap().1.positions;
    for (i, joint) in model.joints().iter().enumerate() {
        let step = (first[i] - braked[i]).abs();
        assert!(
            step <= joint.limits.velocity_max * 0.01 * (1.0 + 1e-9),
            "joint {i}: the first target is {step} rad from the braked arm"
        );
    }
    // Then one target per wake-up again.
    bench.held = false;
    bench.run(1.0);
    assert_eq!(bench.trace.targets.len(), sent + 101);
}
