//! Teach mode: the learner learns the robot's measured joints in joint space (no input device),
//! the targets follow the arm, and the replay starts from where the hand left it.

use crate::harness::{Bench, config};
use rhythm_daemon::config::Space;
use rhythm_wire::Mode;
use std::f64::consts::TAU;

/// The hand's movement: joint 0 and joint 3 a quarter period apart at 0.7 Hz.
fn hand(t: f64) -> (f64, f64) {
    let phi = TAU * 0.7 * t;
    (0.6 + 0.3 * phi.sin(), -0.8 + 0.25 * phi.cos())
}

#[test]
fn teach_learns_the_measured_joints_and_the_replay_starts_where_the_arm_is() {
    let mut c = config();
    c.mapping.space = Space::Joint;
    let mut bench = Bench::new(&c);
    bench.run(0.5);
    assert_eq!(
        bench.controller.set_mode(Mode::Teach).code,
        rhythm_wire::ReplyCode::Ok
    );
    // The hand moves the arm: the robot reports the hand's posture whatever it is told.
    bench.held = true;
    let mut t = 0.0;
    let mut worst_follow: f64 = 0.0;
    for k in 0..2000 {
        (bench.robot_q[0], bench.robot_q[3]) = hand(t);
        bench.wake(30_000);
        t += 0.01;
        if k > 1000
            && let Some((_, target)) = bench.trace.targets.last()
        {
            // The targets follow the arm (a few ticks behind it).
            worst_follow = worst_follow.max((target.positions[0] - bench.robot_q[0]).abs());
        }
    }
    let learner = bench.controller.learner();
    assert!(bench.controller.learned());
    assert!(learner.locked(0));
    let omega = learner.omega(0);
    assert!((omega / (TAU * 0.7) - 1.0).abs() < 0.02, "Ω = {omega}");
    // ỹ = (q − offset) / scale: joint 0's taught amplitude 0.3 rad is 0.5 in DOF units.
    assert!(
        worst_follow < 0.15,
        "targets {worst_follow} rad behind the arm"
    );

    // Replay: the first target continues from the measured posture.
    let before = bench.robot_q;
    bench.controller.set_mode(Mode::Replay);
    bench.held = false;
    bench.wake(30_000);
    let (_, first) = bench.trace.targets.last().copied().unwrap();
    for j in [0, 3] {
        let step = (first.positions[j] - before[j]).abs();
        // At most one tick at the shaper's velocity limit (5 rad/s less its 20 % margin).
        assert!(step <= 0.04 + 1e-9, "joint {j} jumped {step} rad");
    }
    // The replayed joints move as taught: amplitude and frequency.
    let from = bench.trace.targets.len();
    bench.run(6.0);
    let q0: Vec<f64> = bench.trace.targets[from + 200..]
        .iter()
        .map(|(_, t)| t.positions[0])
        .collect();
    let (lo, hi) = q0
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &q| (a.min(q), b.max(q)));
    let amplitude = 0.5 * (hi - lo);
    assert!(
        (amplitude / 0.3 - 1.0).abs() < 0.1,
        "replayed amplitude {amplitude}"
    );
    let mean = q0.iter().sum::<f64>() / q0.len() as f64;
    let ups = q0
        .windows(2)
        .filter(|w| w[0] < mean && w[1] >= mean)
        .count() as f64;
    let seconds = q0.len() as f64 * 0.01;
    assert!(
        (ups / seconds / 0.7 - 1.0).abs() < 0.15,
        "{ups} cycles in {seconds} s"
    );
}
