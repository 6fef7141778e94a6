//! Guided mode: the joints yield to a hand, gravity compensated, within their limits; the
//! simulated teacher moves them; leaving guided mode is bumpless.

use rhythm_robot::RobotModel;
use rhythm_sim::{SimParams, Simulator, Teacher, TeacherConfig};
use rhythm_wire::FaultFlags;
use std::time::Duration;

use crate::{sim_at, steps, target};

/// Runs `n` periods of 10 ms, sending each period a target at the measured posture (as the
/// daemon does while teaching); calls `each` after every 1 ms step.
fn follow_measured(sim: &mut Simulator, from: u64, n: u64, mut each: impl FnMut(&Simulator)) {
    for k in from..from + n {
        let q = sim.joint_state().positions;
        sim.on_targets(&target(k, q, None), sim.time());
        for _ in 0..10 {
            sim.step_1ms();
            each(sim);
        }
    }
}

#[test]
fn a_guided_joint_is_gravity_compensated_and_yields_to_a_push_a_stiff_one_resists() {
    let model = RobotModel::hoap2();
    let mut q0 = model.rest_configuration();
    q0[0] = 0.8; // right arm raised forwards: gravity pulls it down
    q0[3] = -0.6;
    let push = |guided: bool| {
        let mut sim = sim_at(q0);
        sim.on_targets(&target(1, q0, None), sim.time());
        steps(&mut sim, 10);
        if guided {
            assert!(sim.set_guided(true));
            assert!(!sim.set_guided(true), "already guided");
        }
        // One second with nothing but gravity: the guided arm does not sag.
        follow_measured(&mut sim, 2, 100, |_| {});
        let held = sim.joint_state().positions;
        // A 0.3 N·m push on the elbow for 300 ms; a stiff arm is held at its posture.
        let start = sim.time();
        assert!(sim.push(3, 0.3, Duration::from_millis(300), start));
        if guided {
            follow_measured(&mut sim, 102, 30, |_| {});
        } else {
            for k in 102..132 {
                sim.on_targets(&target(k, held, None), sim.time());
                steps(&mut sim, 10);
            }
        }
        (held, sim.joint_state().positions[3] - held[3])
    };
    let (held, moved_guided) = push(true);
    for i in [0, 3] {
        assert!(
            (held[i] - q0[i]).abs() < 0.01,
            "joint {i} sagged to {}",
            held[i]
        );
    }
    let (_, moved_stiff) = push(false);
    // Stiff: kp = 25 N·m/rad holds it to about 0.3 / 25 = 12 mrad. Guided: it gives way.
    assert!(moved_stiff.abs() < 0.02, "stiff elbow moved {moved_stiff}");
    assert!(moved_guided > 0.1, "guided elbow moved only {moved_guided}");
}

#[test]
fn a_strong_hand_cannot_drive_a_guided_joint_beyond_its_velocity_or_position_limit() {
    let model = RobotModel::hoap2();
    let mut q0 = model.rest_configuration();
    q0[3] = -1.0;
    let mut sim = sim_at(q0);
    sim.on_targets(&target(1, q0, None), sim.time());
    steps(&mut sim, 10);
    sim.set_guided(true);
    let l = model.joint(3).limits;
    // 6 N·m towards the elbow's upper limit for 2 s: less than the motor's 9 N·m.
    let start = sim.time();
    sim.push(3, 6.0, Duration::from_millis(2000), start);
    let mut fastest: f64 = 0.0;
    let mut highest = f64::MIN;
    follow_measured(&mut sim, 2, 200, |s| {
        let j = &s.servos()[3];
        fastest = fastest.max(j.velocity().abs());
        highest = highest.max(j.position());
    });
    assert!(fastest <= l.velocity_max * (1.0 + 1e-9), "speed {fastest}");
    assert!(fastest > 1.0, "the push did move it fast: {fastest}");
    assert!(
        highest <= l.position_max + 2e-3,
        "reached {highest} past {}",
        l.position_max
    );
    assert!(
        sim.faults().is_empty(),
        "no hard-stop impact: {:?}",
        sim.faults()
    );
    // The targets it was sent stayed within the limits: none was clamped.
    assert_eq!(sim.stats().targets.clamped_position, 0);
}

#[test]
fn the_watchdog_still_latches_in_guided_mode() {
    let model = RobotModel::hoap2();
    let mut sim = sim_at(model.rest_configuration());
    sim.on_targets(&target(1, model.rest_configuration(), None), sim.time());
    sim.set_guided(true);
    steps(&mut sim, 600);
    assert!(sim.faults().contains(FaultFlags::WATCHDOG));
}

#[test]
fn the_teacher_moves_the_guided_arm_and_leaving_guided_mode_is_bumpless() {
    let model = RobotModel::hoap2();
    let config = TeacherConfig {
        enabled: true,
        ..TeacherConfig::default()
    };
    let teacher = Teacher::new(&config).unwrap();
    let mut sim = Simulator::new(
        &model,
        SimParams {
            teacher: Some(teacher.clone()),
            ..SimParams::default()
        },
    )
    .unwrap();
    let rest = model.rest_configuration();
    sim.on_targets(&target(1, rest, None), sim.time());
    steps(&mut sim, 10);
    // Stiff, the teacher does nothing.
    follow_measured(&mut sim, 2, 50, |_| {});
    assert!((sim.joint_state().positions[0] - rest[0]).abs() < 1e-3);
    sim.set_guided(true);
    // After taking hold (1.5 s), the arm follows the hand's movement within its grip.
    let mut worst: f64 = 0.0;
    let mut k = 52;
    let mut lo = f64::MAX;
    let mut hi = f64::MIN;
    for _ in 0..600 {
        follow_measured(&mut sim, k, 1, |_| {});
        k += 1;
        let t = sim.time().as_secs_f64();
        if t > 3.0 {
            let q = sim.joint_state().positions;
            for j in [0, 3] {
                let (aim, _) = teacher.movement(j, t).unwrap();
                worst = worst.max((q[j] - aim).abs());
            }
            lo = lo.min(q[0]);
            hi = hi.max(q[0]);
        }
    }
    assert!(worst < 0.1, "the arm strays {worst} rad from the hand");
    assert!(hi - lo > 0.6, "shoulder swing {}", hi - lo);
    // Leave guided mode mid-movement: the next millisecond the servo holds the arm where it
    // is, no kick (the reference continues from the measured position and velocity).
    let before = sim.joint_state();
    sim.set_guided(false);
    sim.step_1ms();
    let after = sim.joint_state();
    for j in 0..8 {
        let expected = before.positions[j] + 1e-3 * before.velocities[j];
        assert!(
            (after.positions[j] - expected).abs() < 1e-3,
            "joint {j}: {} vs {expected}",
            after.positions[j]
        );
    }
    // And stays stiff: the hand lets go, the arm settles near where it was left.
    follow_measured(&mut sim, k, 100, |_| {});
    assert!(sim.faults().is_empty(), "{:?}", sim.faults());
}
