//! The servo at the shipped gains: steps settle without sustained oscillation, a 1 Hz sine is
//! tracked within a stated error, gravity is held without offset, pushes and stops behave.
//!
//! `cargo test -p rhythm-sim --release --test sim -- --nocapture tracking` prints the figures.

use rhythm_robot::RobotModel;
use rhythm_sim::servo::{HardStops, JointServo, Load, SetPoint};
use rhythm_sim::{Interpolation, Phase, SimParams, Simulator};
use rhythm_wire::{FaultFlags, StatusFlags};
use std::f64::consts::{FRAC_PI_2, TAU};
use std::time::Duration;

use crate::{mid_range, sim_at, steps, target};

/// One joint's response to a position step of `amplitude` from `q0` (the other joints at `q0`
/// too), with gravity and inertia of the arm as it moves: (overshoot as a fraction of the step,
/// ms until it stays within 2 %, peak-to-peak over the last 500 ms of 3 s, final error).
fn step_response(
    model: &RobotModel,
    joint: usize,
    q0: [f64; 8],
    amplitude: f64,
) -> (f64, usize, f64, f64) {
    let j = model.joint(joint);
    let mut servo = JointServo::new(
        j.servo,
        &j.limits,
        HardStops::around(&j.limits, 0.0),
        q0[joint],
    );
    let goal = q0[joint] + amplitude;
    let mut q = q0;
    let (mut overshoot, mut settled_at) = (0.0f64, 0);
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for k in 0..3000 {
        q[joint] = servo.position();
        let load = Load {
            inertia: model.effective_inertia(&q)[joint],
            gravity: model.gravity_torques(&q)[joint],
            external: 0.0,
        };
        servo.step(
            SetPoint {
                position: goal,
                velocity: 0.0,
            },
            load,
            1e-3,
        );
        let progress = (servo.position() - q0[joint]) / amplitude;
        overshoot = overshoot.max(progress - 1.0);
        if (progress - 1.0).abs() > 0.02 {
            settled_at = k + 1;
        }
        if k >= 2500 {
            lo = lo.min(servo.position());
            hi = hi.max(servo.position());
        }
    }
    (overshoot, settled_at, hi - lo, servo.position() - goal)
}

#[test]
fn steps_settle_without_sustained_oscillation_at_the_shipped_gains() {
    let model = RobotModel::hoap2();
    let mid = mid_range(&model);
    let hanging = model.rest_configuration();
    for joint in 0..8 {
        // From the hanging arm, a step into the joint's range.
        let inwards = 0.3 * (mid[joint] - hanging[joint]).signum();
        for (q0, amplitude) in [(mid, 0.2), (mid, -0.5), (hanging, inwards)] {
            let (overshoot, settle_ms, ripple, error) = step_response(&model, joint, q0, amplitude);
            println!(
                "tracking: step joint {joint} from {:+.3} by {amplitude:+.2} rad: overshoot {:.1} %, \
                 2 % settling {settle_ms} ms, final error {error:.1e} rad, last-500-ms ripple {ripple:.1e} rad",
                q0[joint],
                overshoot * 100.0
            );
            assert!(overshoot < 0.20, "joint {joint}: overshoot {overshoot}");
            assert!(settle_ms < 700, "joint {joint}: settles in {settle_ms} ms");
            assert!(
                ripple < 1e-5,
                "joint {joint}: sustained oscillation {ripple}"
            );
            assert!(error.abs() < 1e-5, "joint {joint}: final error {error}");
        }
    }
}

/// Follows a 1 Hz sine of 0.7 rad about mid-range on every joint (starting at rest at its
/// lowest point), targets at 100 Hz with velocities, for 6 s; returns per joint (RMS servo error r − q, largest servo error, RMS error
/// against the target delayed by one period).
fn sine_tracking(interpolation: Interpolation) -> ([f64; 8], [f64; 8], [f64; 8]) {
    let model = RobotModel::hoap2();
    let mid = mid_range(&model);
    let mut sim = Simulator::new(
        &model,
        SimParams {
            interpolation,
            initial_positions: Some(mid.map(|m| m - 0.7)),
            ..SimParams::default()
        },
    )
    .unwrap();
    let (a, w) = (0.7, TAU);
    let x = |t: f64, i: usize| mid[i] - a * (w * t).cos();
    let mut delayed_sq = [0.0; 8];
    let mut samples = 0;
    for k in 0..600u64 {
        let t = k as f64 * 0.01;
        let positions = std::array::from_fn(|i| x(t, i));
        let velocities = [a * w * (w * t).sin(); 8];
        sim.on_targets(&target(k + 1, positions, Some(velocities)), sim.time());
        for _ in 0..10 {
            let now = sim.time().as_secs_f64();
            if now >= 1.0 {
                for (i, sq) in delayed_sq.iter_mut().enumerate() {
                    let e = x(now - 0.01, i) - sim.servos()[i].position();
                    *sq += e * e;
                }
                samples += 1;
            }
            sim.step_1ms();
        }
    }
    let s = sim.stats();
    assert_eq!(s.targets.applied, 600);
    assert_eq!(s.targets.clamped_position + s.targets.clamped_velocity, 0);
    assert_eq!(s.torque_saturated_steps, 0);
    assert!(sim.faults().is_empty());
    (
        s.tracking.map(|t| t.rms()),
        s.tracking.map(|t| t.max()),
        delayed_sq.map(|q| (q / samples as f64).sqrt()),
    )
}

#[test]
fn a_1_hz_sine_of_0_7_rad_is_tracked_within_4_5_mrad_rms() {
    for interpolation in [Interpolation::Hermite, Interpolation::Linear] {
        let (rms, max, delayed) = sine_tracking(interpolation);
        let fmt = |v: [f64; 8]| v.map(|x| format!("{:.2}", x * 1e3)).join(" ");
        println!("tracking: 1 Hz sine, 0.7 rad, {interpolation:?}, mrad per joint:");
        println!("tracking:   RMS servo error r - q           {}", fmt(rms));
        println!("tracking:   largest servo error             {}", fmt(max));
        println!(
            "tracking:   RMS error vs target 10 ms ago   {}",
            fmt(delayed)
        );
        for i in 0..8 {
            assert!(
                rms[i] < 4.5e-3,
                "{interpolation:?} joint {i}: RMS {}",
                rms[i]
            );
            assert!(max[i] < 9e-3, "{interpolation:?} joint {i}: max {}", max[i]);
            // The reference is the target stream delayed by one period, so the arm follows the
            // delayed targets about as closely as it follows its reference.
            assert!(
                delayed[i] < 5e-3,
                "{interpolation:?} joint {i}: vs delayed {}",
                delayed[i]
            );
        }
    }
}

#[test]
fn a_step_in_the_targets_is_followed_at_the_velocity_limit_and_settles() {
    let model = RobotModel::hoap2();
    let rest = model.rest_configuration();
    let mut sim = sim_at(rest);
    let mut goal = rest;
    goal[0] = 0.8;
    let mut previous = rest[0];
    let mut peak = f64::MIN;
    for k in 1..=300 {
        sim.on_targets(&target(k, goal, None), sim.time());
        for _ in 0..10 {
            sim.step_1ms();
            let r = sim.reference()[0];
            assert!(
                r.velocity.abs() <= 5.0 + 1e-9,
                "reference faster than the limit: {r:?}"
            );
            assert!((r.position - previous).abs() <= 5.0 * 1e-3 + 1e-9);
            previous = r.position;
            peak = peak.max(sim.servos()[0].position());
        }
    }
    let state = sim.joint_state();
    println!(
        "tracking: 0.8 rad target step on joint 0: overshoot {:.2} mrad, final error {:.1e} rad, {} targets velocity-clamped",
        (peak - 0.8) * 1e3,
        state.positions[0] - 0.8,
        sim.stats().targets.clamped_velocity
    );
    assert!((state.positions[0] - 0.8).abs() < 1e-5);
    // The reference stops dead at the end of a 5 rad/s ramp; the arm overshoots a little.
    assert!(peak - 0.8 < 0.03, "overshoot {}", peak - 0.8);
    // 0.8 rad at 5 rad/s takes 16 targets: the step, sent at once, is beyond the velocity limit
    // (the sender's doing) once; the same target repeated is within it, but the reference cannot
    // reach it in one period, so the following ones are slowed (counted apart).
    let t = sim.stats().targets;
    assert_eq!(t.clamped_velocity, 1);
    assert!((13..=16).contains(&t.slowed), "{t:?}");
    assert_eq!(sim.stats().targets.clamped_position, 0);
}

#[test]
fn gravity_is_held_without_steady_state_error() {
    let model = RobotModel::hoap2();
    let mut q = model.rest_configuration();
    q[0] = FRAC_PI_2; // right arm straight out in front: the largest gravity torque
    let mut sim = sim_at(q);
    for k in 1..=300 {
        sim.on_targets(&target(k, q, None), sim.time());
        steps(&mut sim, 10);
    }
    let state = sim.joint_state();
    let g = model.gravity_torques(&state.positions);
    assert!(
        g[0].abs() > 0.3,
        "the pose has a real gravity load: {}",
        g[0]
    );
    assert!(
        (state.positions[0] - FRAC_PI_2).abs() < 1e-6,
        "{}",
        state.positions[0]
    );
    assert!(
        (state.torques[0] - g[0]).abs() < 0.06,
        "the motor holds gravity (within Coulomb friction)"
    );
}

#[test]
fn a_push_deflects_a_joint_which_then_recovers() {
    let model = RobotModel::hoap2();
    let q = mid_range(&model);
    let mut sim = sim_at(q);
    let mut k = 0;
    let mut send = |sim: &mut Simulator, n: usize| {
        for _ in 0..n {
            k += 1;
            sim.on_targets(&target(k, q, None), sim.time());
            steps(sim, 10);
        }
    };
    send(&mut sim, 50);
    assert!(sim.push(3, 2.0, Duration::from_millis(200), sim.time()));
    send(&mut sim, 5);
    assert!(sim.joint_state().status.contains(StatusFlags::PUSH_ACTIVE));
    let deflection = sim.joint_state().positions[3] - q[3];
    send(&mut sim, 15);
    assert!(!sim.joint_state().status.contains(StatusFlags::PUSH_ACTIVE));
    send(&mut sim, 200);
    let after = sim.joint_state().positions[3] - q[3];
    println!(
        "tracking: 2 N·m push on the elbow: deflection {:.1} mrad, 2 s after {:.1e} rad",
        deflection * 1e3,
        after
    );
    assert!(deflection > 0.02, "{deflection}");
    assert!(after.abs() < 1e-4, "{after}");
    assert_eq!(sim.stats().pushes, 1);
    assert!(!sim.push(8, 1.0, Duration::from_millis(1), sim.time()));
    assert!(!sim.push(0, f64::NAN, Duration::from_millis(1), sim.time()));
}

#[test]
fn a_fast_impact_on_a_hard_stop_latches_the_fault_and_the_joint_stays_on_the_stop() {
    let model = RobotModel::hoap2();
    let mut q = mid_range(&model);
    let max = model.joint(3).limits.position_max;
    q[3] = max - 0.05;
    let mut sim = sim_at(q);
    for k in 1..=50 {
        sim.on_targets(&target(k, q, None), sim.time());
        steps(&mut sim, 10);
    }
    // A push far beyond what the servo resists drives the elbow onto its stop.
    sim.push(3, 9.0, Duration::from_millis(300), sim.time());
    for k in 51..=300 {
        sim.on_targets(&target(k, q, None), sim.time());
        for _ in 0..10 {
            sim.step_1ms();
            assert!(sim.servos()[3].position() <= max);
        }
    }
    assert!(sim.stats().hard_stop_hits[3] >= 1);
    assert!(sim.faults().contains(FaultFlags::HARD_STOP));
    assert_eq!(sim.stats().faults.hard_stop, 1);
    // HARD_STOP is a report, not an interlock: the joint goes back to its target.
    assert_eq!(sim.phase(), Phase::Following);
    let back = sim.joint_state().positions[3] - q[3];
    assert!(back.abs() < 1e-4, "{back}");
    sim.reset_faults();
    assert!(sim.faults().is_empty());
}

#[test]
fn a_gentle_touch_of_a_stop_is_counted_but_is_no_fault() {
    let model = RobotModel::hoap2();
    let mut q = model.rest_configuration();
    let max = model.joint(3).limits.position_max;
    q[3] = max - 0.02;
    let mut sim = sim_at(q);
    let mut goal = q;
    goal[3] = max;
    for k in 1..=100 {
        sim.on_targets(&target(k, goal, None), sim.time());
        steps(&mut sim, 10);
    }
    sim.push(3, 0.3, Duration::from_millis(200), sim.time());
    for k in 101..=200 {
        sim.on_targets(&target(k, goal, None), sim.time());
        steps(&mut sim, 10);
    }
    assert!(
        sim.stats().hard_stop_hits[3] >= 1,
        "{:?}",
        sim.stats().hard_stop_hits
    );
    assert!(!sim.faults().contains(FaultFlags::HARD_STOP));
}
