//! Limit checks and the target shaper: the safety invariants, tested hard.

use proptest::prelude::*;
use rhythm_robot::{
    JOINT_COUNT, JointCommand, JointLimits, JointMask, JointShaper, ShaperError, TargetShaper,
};

use crate::hoap2;

/// Rounding allowance on velocity and acceleration checks (rad/s, rad/s²).
const TOL: f64 = 1e-9;

fn limits_strategy() -> impl Strategy<Value = JointLimits> {
    prop_oneof![
        // The HOAP-2 joints themselves.
        (0..JOINT_COUNT).prop_map(|i| hoap2().joint(i).limits),
        // Arbitrary limits, from a narrow range and a slow joint to a wide, fast, stiff one.
        (-3.0..0.0f64, 0.01..4.0f64, 0.1..10.0f64, 1.0..500.0f64).prop_map(|(min, width, v, a)| {
            JointLimits {
                position_min: min,
                position_max: min + width,
                velocity_max: v,
                acceleration_max: a,
                torque_max: 1.0,
            }
        }),
    ]
}

fn period_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.01), Just(0.001), 0.001..0.05f64]
}

/// Desired values as a misbehaving caller might send them.
fn desired_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -5.0..5.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN),
    ]
}

/// One step of a caller: a desired position held for some steps, with or without a velocity.
fn segment_strategy() -> impl Strategy<Value = (f64, f64, usize)> {
    (
        desired_strategy(),
        prop_oneof![3 => Just(0.0), 1 => desired_strategy()],
        prop_oneof![3 => 1..5usize, 1 => 5..200usize],
    )
}

/// A previous command within the constraints: at rest anywhere, or moving where it can stop.
fn initial(shaper: &JointShaper, fraction: f64, velocity: f64) -> JointCommand {
    let l = shaper.limits();
    let p = l.position_min + fraction * (l.position_max - l.position_min);
    let moving = JointCommand {
        position: p,
        velocity: velocity * l.velocity_max,
    };
    if shaper.is_admissible(moving) {
        moving
    } else {
        JointCommand::at_rest(p)
    }
}

/// Asserts every invariant of one step from an admissible `prev` to `next`.
fn check_step(
    shaper: &JointShaper,
    prev: JointCommand,
    next: JointCommand,
) -> Result<(), TestCaseError> {
    let l = shaper.limits();
    let dt = shaper.dt();
    let (p, v) = (next.position, next.velocity);
    prop_assert!(p.is_finite() && v.is_finite(), "{next:?}");
    prop_assert!(
        p >= l.position_min && p <= l.position_max,
        "position {p} outside {l:?}"
    );
    prop_assert!(
        v.abs() <= l.velocity_max + TOL,
        "velocity {v} beyond {}",
        l.velocity_max
    );
    let implied_v = (p - prev.position) / dt;
    prop_assert!(
        implied_v.abs() <= l.velocity_max + TOL,
        "implied velocity {implied_v}"
    );
    prop_assert!(
        (implied_v - v).abs() <= TOL,
        "reported {v}, implied {implied_v}"
    );
    let accel = (v - prev.velocity) / dt;
    prop_assert!(
        accel.abs() <= l.acceleration_max + TOL,
        "acceleration {accel} beyond {}",
        l.acceleration_max
    );
    // It can always still stop before a limit at a_max.
    let stop = p + v * v.abs() / (2.0 * l.acceleration_max);
    prop_assert!(
        stop >= l.position_min - TOL && stop <= l.position_max + TOL,
        "cannot stop: {stop}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// For any sequence of desired positions and velocities, including NaN, ±∞ and huge
    /// values, the shaped commands never leave the position limits, never exceed v_max or
    /// a_max, and always leave room to brake.
    #[test]
    fn shaped_commands_respect_every_limit(
        limits in limits_strategy(),
        dt in period_strategy(),
        fraction in 0.0..=1.0f64,
        velocity in -1.0..=1.0f64,
        segments in prop::collection::vec(segment_strategy(), 1..40),
    ) {
        let shaper = JointShaper::new(limits, dt).expect("valid limits");
        let mut cmd = initial(&shaper, fraction, velocity);
        let mut prev_implied = cmd.velocity;
        for (x, v_d, steps) in segments {
            for _ in 0..steps {
                let next = shaper.step(cmd, x, v_d);
                check_step(&shaper, cmd, next)?;
                // Acceleration from positions alone, as the simulator would see it.
                if dt >= 0.005 {
                    let implied = (next.position - cmd.position) / dt;
                    let accel = (implied - prev_implied) / dt;
                    prop_assert!(accel.abs() <= limits.acceleration_max + 1e-6, "{accel}");
                    prev_implied = implied;
                }
                cmd = next;
            }
        }
    }

    /// A constant desired position within the limits is reached and held, from any
    /// admissible state, within the time a bang-bang profile needs plus slack.
    #[test]
    fn converges_to_a_reachable_constant_target(
        limits in limits_strategy(),
        dt in period_strategy(),
        fraction in 0.0..=1.0f64,
        velocity in -1.0..=1.0f64,
        target_fraction in 0.0..=1.0f64,
    ) {
        let shaper = JointShaper::new(limits, dt).expect("valid limits");
        let mut cmd = initial(&shaper, fraction, velocity);
        let x = limits.position_min + target_fraction * (limits.position_max - limits.position_min);
        let range = limits.position_max - limits.position_min;
        let v = limits.velocity_max;
        let a = limits.acceleration_max;
        let bound = ((range / v + 3.0 * v / a) / dt).ceil() as usize + 50;
        for _ in 0..bound {
            cmd = shaper.step(cmd, x, 0.0);
        }
        prop_assert!((cmd.position - x).abs() <= 1e-9, "{cmd:?} for {x}");
        prop_assert!(cmd.velocity.abs() <= 1e-9, "{cmd:?}");
        // And it stays there.
        let held = shaper.step(cmd, x, 0.0);
        prop_assert!((held.position - x).abs() <= 1e-9 && held.velocity.abs() <= 1e-9);
    }

    /// From rest, a constant target is approached monotonically and never passed, and about as
    /// fast as a continuous bang-bang (accelerate, cruise, brake) profile allows.
    #[test]
    fn approaches_from_rest_without_overshoot(
        limits in limits_strategy(),
        dt in period_strategy(),
        fraction in 0.0..=1.0f64,
        target_fraction in 0.0..=1.0f64,
    ) {
        let shaper = JointShaper::new(limits, dt).expect("valid limits");
        let start = limits.position_min + fraction * (limits.position_max - limits.position_min);
        let x = limits.position_min + target_fraction * (limits.position_max - limits.position_min);
        let d = (x - start).abs();
        let dir = (x - start).signum();
        let (v, a) = (limits.velocity_max, limits.acceleration_max);
        let optimal = if d >= v * v / a { d / v + v / a } else { 2.0 * (d / a).sqrt() };
        let mut cmd = JointCommand::at_rest(start);
        let mut arrived = None;
        for k in 1..=((optimal / dt) as usize * 2 + 100) {
            let next = shaper.step(cmd, x, 0.0);
            prop_assert!((next.position - cmd.position) * dir >= -1e-15, "moved back at step {k}");
            prop_assert!((next.position - x) * dir <= 1e-15, "passed the target at step {k}: {next:?}");
            cmd = next;
            if arrived.is_none() && (cmd.position - x).abs() <= 1e-6 {
                arrived = Some(k);
            }
        }
        let arrived = arrived.expect("arrives") as f64 * dt;
        prop_assert!(arrived <= optimal * 1.05 + 5.0 * dt, "took {arrived} s, bang-bang {optimal} s");
    }

    /// Hold (NaN desired) brakes at exactly a_max to rest and then stays.
    #[test]
    fn hold_brakes_at_the_acceleration_limit(
        limits in limits_strategy(),
        dt in period_strategy(),
        fraction in 0.0..=1.0f64,
        velocity in -1.0..=1.0f64,
    ) {
        let shaper = JointShaper::new(limits, dt).expect("valid limits");
        let mut cmd = initial(&shaper, fraction, velocity);
        let dv = limits.acceleration_max * dt;
        let steps = (cmd.velocity.abs() / dv).ceil() as usize + 2;
        for _ in 0..steps {
            let next = shaper.hold(cmd);
            check_step(&shaper, cmd, next)?;
            let expected = (cmd.velocity.abs() - dv).max(0.0);
            prop_assert!((next.velocity.abs() - expected).abs() <= 1e-12, "{next:?} from {cmd:?}");
            prop_assert!(next.velocity * cmd.velocity >= 0.0, "reversed while holding");
            cmd = next;
        }
        prop_assert_eq!(cmd.velocity, 0.0);
        prop_assert_eq!(shaper.hold(cmd), cmd);
    }

    /// A previous command that breaks the constraints (e.g. a measured state) is projected:
    /// the very first output is already within the position and velocity limits.
    #[test]
    fn garbage_previous_state_is_projected(
        limits in limits_strategy(),
        dt in period_strategy(),
        p in prop_oneof![any::<f64>(), -10.0..10.0f64],
        v in prop_oneof![any::<f64>(), -100.0..100.0f64],
        x in desired_strategy(),
        v_d in desired_strategy(),
    ) {
        let shaper = JointShaper::new(limits, dt).expect("valid limits");
        let mut cmd = JointCommand { position: p, velocity: v };
        for _ in 0..((2.0 * limits.velocity_max / limits.acceleration_max / dt) as usize + 5) {
            let next = shaper.step(cmd, x, v_d);
            prop_assert!(next.position.is_finite() && next.velocity.is_finite());
            prop_assert!(limits.contains(next.position), "{next:?}");
            prop_assert!(next.velocity.abs() <= limits.velocity_max, "{next:?}");
            cmd = next;
        }
        // Whatever it started from, it is admissible once it has had time to brake.
        let stop = cmd.position + cmd.velocity * cmd.velocity.abs() / (2.0 * limits.acceleration_max);
        prop_assert!(stop >= limits.position_min - TOL && stop <= limits.position_max + TOL);
    }
}

#[test]
fn pushing_into_a_limit_stops_exactly_at_it() {
    let model = hoap2();
    let limits = model.joint(3).limits; // right elbow, [−2.007, 0.017]
    let shaper = JointShaper::new(limits, 0.01).expect("valid");
    let mut cmd = JointCommand::at_rest(limits.position_min);
    let mut top_speed = 0.0f64;
    for _ in 0..300 {
        let next = shaper.step(cmd, 1e300, 0.0);
        assert!(next.position <= limits.position_max);
        top_speed = top_speed.max(next.velocity);
        cmd = next;
    }
    assert_eq!(top_speed, limits.velocity_max);
    assert!(
        (cmd.position - limits.position_max).abs() < 1e-12,
        "{cmd:?}"
    );
    assert!(cmd.velocity.abs() < 1e-9, "{cmd:?}");
}

#[test]
fn a_moving_target_with_its_velocity_is_tracked_closely() {
    let model = hoap2();
    let limits = model.joint(0).limits; // right shoulder pitch
    let dt = 0.01;
    let shaper = JointShaper::new(limits, dt).expect("valid");
    // 1 Hz, 0.5 rad: needs 3.1 rad/s and 19.7 rad/s², within 5 rad/s and 50 rad/s².
    let w = std::f64::consts::TAU;
    let x = |t: f64| 0.5 + 0.5 * (w * t).sin();
    let xd = |t: f64| 0.5 * w * (w * t).cos();
    let mut cmd = JointCommand::at_rest(x(0.0));
    let mut worst = 0.0f64;
    for k in 1..=500 {
        let t = f64::from(k) * dt;
        cmd = shaper.step(cmd, x(t), xd(t));
        if t >= 1.0 {
            worst = worst.max((cmd.position - x(t)).abs());
        }
    }
    assert!(worst < 1e-3, "tracking error {worst} rad");
}

#[test]
fn shaper_refuses_bad_periods_and_limits() {
    let limits = hoap2().joint(0).limits;
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            JointShaper::new(limits, dt),
            Err(ShaperError::InvalidPeriod(_))
        ));
    }
    for bad in [
        JointLimits {
            position_min: 1.0,
            position_max: 1.0,
            ..limits
        },
        JointLimits {
            position_max: f64::INFINITY,
            ..limits
        },
        JointLimits {
            velocity_max: 0.0,
            ..limits
        },
        JointLimits {
            acceleration_max: f64::NAN,
            ..limits
        },
    ] {
        assert!(matches!(
            JointShaper::new(bad, 0.01),
            Err(ShaperError::InvalidLimits(_))
        ));
    }
    assert!(TargetShaper::new(&hoap2(), 0.0, &[0.0; JOINT_COUNT]).is_err());
}

#[test]
fn target_shaper_shapes_every_joint_with_its_own_limits() {
    let model = hoap2();
    let dt = 0.01;
    let mut start = [0.0; JOINT_COUNT];
    start[0] = f64::NAN; // → the rest position
    start[1] = 5.0; // beyond the right roll's 0.017
    let mut shaper = TargetShaper::new(&model, dt, &start).expect("valid");
    assert_eq!(shaper.positions()[0], 0.0);
    assert_eq!(shaper.positions()[1], 0.017);
    assert_eq!(shaper.velocities(), [0.0; JOINT_COUNT]);

    let desired = [3.0, -3.0, 3.0, -3.0, 3.0, 3.0, -3.0, f64::NAN];
    for _ in 0..400 {
        let prev = *shaper.commands();
        let out = shaper.step(&desired);
        assert!(model.within_limits(&out));
        for (i, s) in shaper.shapers().iter().enumerate() {
            let next = shaper.commands()[i];
            assert!(
                (next.velocity - prev[i].velocity).abs() <= s.limits().acceleration_max * dt + TOL
            );
            assert!(next.velocity.abs() <= s.limits().velocity_max);
        }
    }
    let expected: [f64; JOINT_COUNT] = std::array::from_fn(|i| {
        if i == 7 {
            0.0
        } else {
            model.joint(i).limits.clamp_position(desired[i])
        }
    });
    for (got, want) in shaper.positions().iter().zip(expected) {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }

    // Reset from a measured state, then hold: every joint brakes to rest.
    let mut velocities = [4.0; JOINT_COUNT];
    velocities[2] = f64::NAN;
    velocities[3] = -40.0;
    shaper.reset(&model.rest_configuration(), &velocities);
    assert_eq!(shaper.velocities()[2], 0.0);
    assert_eq!(shaper.velocities()[3], -5.0);
    for _ in 0..100 {
        assert!(model.within_limits(&shaper.hold()));
    }
    assert_eq!(shaper.velocities(), [0.0; JOINT_COUNT]);

    // Tracking with velocities goes through the same limits.
    let out = shaper.step_tracking(&[0.1; JOINT_COUNT], &[f64::INFINITY; JOINT_COUNT]);
    assert!(model.within_limits(&out));
}

#[test]
fn limit_checks_find_and_clamp_violations() {
    let model = hoap2();
    let mut q = model.rest_configuration();
    assert!(model.within_limits(&q));
    assert_eq!(model.clamp_to_limits(&mut q), JointMask::EMPTY);
    q[1] = 0.5; // right roll max 0.017
    q[5] = f64::NAN;
    q[6] = f64::NEG_INFINITY;
    assert!(!model.within_limits(&q));
    let v = model.limit_violations(&q);
    assert_eq!(v.iter().collect::<Vec<_>>(), vec![1, 5, 6]);
    let clamped = model.clamp_to_limits(&mut q);
    assert_eq!(clamped, v);
    assert_eq!(clamped.count(), 3);
    assert_eq!(q[1], 0.017);
    assert_eq!(q[5], 0.0);
    assert_eq!(q[6], -1.588);
    assert!(model.within_limits(&q));
}

#[test]
fn step_clamp_holds_non_finite_and_limits_speed() {
    let model = hoap2();
    let dt = 0.01;
    let previous = [0.0; JOINT_COUNT];
    let mut target = [0.0, 0.01, 0.2, -0.049, 0.0, 0.0, 0.0, 0.0];
    target[4] = f64::NAN;
    target[5] = 3.0; // beyond left roll's 1.676, and far beyond 5 rad/s · 10 ms
    target[6] = 0.03;
    let report = model.clamp_step(&previous, &mut target, dt);
    assert_eq!(report.non_finite.iter().collect::<Vec<_>>(), vec![4]);
    assert_eq!(report.position.iter().collect::<Vec<_>>(), vec![5]);
    assert_eq!(report.velocity.iter().collect::<Vec<_>>(), vec![2, 5]);
    assert_eq!(report.changed().count(), 3);
    assert_eq!(target[2], 0.05);
    assert_eq!(target[4], 0.0);
    assert_eq!(target[5], 0.05);
    assert_eq!(target[6], 0.03);
    assert_eq!(target[3], -0.049);
    // Without a usable period nothing may move.
    let mut t = [0.01; JOINT_COUNT];
    let r = model.clamp_step(&previous, &mut t, f64::NAN);
    assert_eq!(t, [0.0; JOINT_COUNT]);
    assert_eq!(r.velocity.count(), JOINT_COUNT as u32);
}

#[test]
fn joint_mask_is_a_set_of_joint_indices() {
    let mut m = JointMask::EMPTY;
    assert!(m.is_empty());
    m.insert(0);
    m.insert(7);
    m.insert(8); // not a joint: ignored
    assert_eq!(m.bits(), 0b1000_0001);
    assert!(m.contains(7) && !m.contains(8) && !m.contains(3));
    assert_eq!(m.union(JointMask::from_bits(0b10)).count(), 3);
}
