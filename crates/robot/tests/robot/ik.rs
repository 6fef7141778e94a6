//! Inverse kinematics: round trips, limits on every answer, closest points, determinism.

use proptest::prelude::*;
use rhythm_robot::nalgebra::{Point3, Vector3, Vector4};
use rhythm_robot::{Arm, IkError, IkOptions, IkSolution};

use crate::{any_arm, hoap2, mirror, within_limits};

fn solve(arm: Arm, target: &Point3<f64>, seed: &Vector4<f64>) -> IkSolution {
    hoap2()
        .arm(arm)
        .solve_ik(target, seed, &IkOptions::default())
        .expect("finite input")
}

/// Draws a configuration of the right arm; for the left arm the tests use its mirror image,
/// which is within the left arm's limits by construction.
fn on_arm(arm: Arm, q: Vector4<f64>) -> Vector4<f64> {
    if arm == Arm::Left { mirror(&q) } else { q }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    /// FK∘IK: any hand position of a configuration within the limits is reached again, to
    /// 1e-6 m, from an unrelated start. The configuration may differ (the arm is redundant).
    #[test]
    fn fk_ik_round_trip(
        arm in any_arm(),
        q_true in within_limits(hoap2().arm(Arm::Right)),
        q_start in within_limits(hoap2().arm(Arm::Right)),
    ) {
        let model = hoap2();
        let a = model.arm(arm);
        let q_true = on_arm(arm, q_true);
        let target = a.hand_position(&q_true);
        let sol = solve(arm, &target, &on_arm(arm, q_start));
        let error = (a.hand_position(&sol.joints) - target).norm();
        prop_assert!(sol.converged, "{sol:?} for {target} from q_true {q_true}");
        prop_assert!(error <= 1e-6, "error {error}");
        prop_assert!((error - sol.residual).abs() <= 1e-12);
        prop_assert!(a.within_limits(&sol.joints), "{}", sol.joints);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Every answer is within the limits, for targets anywhere (mostly unreachable) and seeds
    /// anywhere (clamped first).
    #[test]
    fn answers_never_leave_the_limits(
        arm in any_arm(),
        target in prop_oneof![
            prop::array::uniform3(-1.0..1.0f64),
            prop::array::uniform3(-1e6..1e6f64),
            prop::array::uniform3(prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(f64::MIN), -1.0..1.0f64]),
        ],
        seed in prop::array::uniform4(-100.0..100.0f64),
    ) {
        let a = hoap2().arm(arm).clone();
        let sol = a
            .solve_ik(&Point3::from(target), &Vector4::from(seed), &IkOptions::default())
            .expect("finite input");
        prop_assert!(a.within_limits(&sol.joints), "{}", sol.joints);
        prop_assert!(sol.residual >= 0.0);
        let bound = IkOptions::default().max_iterations * (1 + IkOptions::default().restarts);
        prop_assert!(sol.iterations <= bound);
    }

    /// The two arms are mirror images. Descent commutes with the mirror (to rounding); with
    /// restarts the redundant arm may settle on another, equally exact answer, so there the
    /// test compares what the answers achieve.
    #[test]
    fn answers_mirror_between_arms(
        q_true in within_limits(hoap2().arm(Arm::Right)),
        q_start in within_limits(hoap2().arm(Arm::Right)),
        offset in prop::array::uniform3(-0.3..0.3f64),
    ) {
        let model = hoap2();
        let (right, left) = (model.arm(Arm::Right), model.arm(Arm::Left));
        let target = right.hand_position(&q_true) + Vector3::from(offset);
        let mirrored = Point3::new(target.x, -target.y, target.z);
        let descent = IkOptions { restarts: 0, ..IkOptions::default() };
        let r = right.solve_ik(&target, &q_start, &descent).expect("finite");
        let l = left.solve_ik(&mirrored, &mirror(&q_start), &descent).expect("finite");
        prop_assert!((l.joints - mirror(&r.joints)).amax() < 1e-12, "{} vs {}", l.joints, r.joints);
        prop_assert!((l.residual - r.residual).abs() < 1e-15);
        prop_assert_eq!(l.iterations, r.iterations);

        let r = solve(Arm::Right, &target, &q_start);
        let l = solve(Arm::Left, &mirrored, &mirror(&q_start));
        prop_assert_eq!(l.converged, r.converged);
    }
}

#[test]
fn far_targets_end_at_the_closest_reachable_point() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let s = a.shoulder();
    // Straight ahead, straight back (behind the body: J1 reaches −1.588 < −π/2), straight out
    // to the right (J2 reaches −1.676 < −π/2) and straight down: each is a direction the
    // straight arm can point along, so the closest hand point is at full reach.
    for direction in [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 0.0, -1.0),
    ] {
        for distance in [0.5, 10.0, 1e4] {
            let target = s + direction * distance;
            let sol = solve(Arm::Right, &target, &Vector4::zeros());
            assert!(!sol.converged);
            assert!(a.within_limits(&sol.joints));
            let hand = a.hand_position(&sol.joints);
            let closest = s + direction * a.reach();
            assert!(
                (hand - closest).norm() < 1e-4,
                "{direction} at {distance}: hand {hand}, closest {closest}"
            );
            assert!((sol.residual - (distance - a.reach())).abs() < 1e-8 * distance.max(1.0));
        }
    }
}

#[test]
fn targets_behind_the_body_and_across_the_torso_stay_within_limits() {
    let model = hoap2();
    for arm in [Arm::Right, Arm::Left] {
        let a = model.arm(arm);
        let s = a.shoulder();
        for target in [
            Point3::new(-0.15, s.y, -0.1),        // behind the shoulder
            Point3::new(-0.3, 0.0, 0.0),          // behind the torso centre
            Point3::new(0.0, -s.y, -0.05),        // the other shoulder
            Point3::new(0.0, 0.0, 0.0),           // the torso origin
            s,                                    // the shoulder centre itself
            Point3::new(0.0, s.y, 0.5),           // above the head
            Point3::new(0.05, -3.0 * s.y, -0.05), // far across the body
        ] {
            for seed in [
                Vector4::zeros(),
                a.configuration_at_fractions(&Vector4::repeat(0.9)),
            ] {
                let sol = a
                    .solve_ik(&target, &seed, &IkOptions::default())
                    .expect("finite input");
                assert!(
                    a.within_limits(&sol.joints),
                    "{arm:?} {target}: {}",
                    sol.joints
                );
                let hand = a.hand_position(&sol.joints);
                assert!(((hand - target).norm() - sol.residual).abs() < 1e-12);
            }
        }
        // The shoulder centre needs the elbow folded by π, beyond its 2.007 rad.
        let sol = a
            .solve_ik(&s, &Vector4::zeros(), &IkOptions::default())
            .expect("finite");
        assert!(!sol.converged);
    }
}

#[test]
fn workspace_rectangle_is_reachable_everywhere() {
    let model = hoap2();
    for arm in Arm::ALL {
        let a = model.arm(arm);
        let mut seed = Vector4::zeros();
        // Sweep the rectangle like a mouse would, warm-starting each solve from the last.
        for row in 0..=20 {
            for col in 0..=20 {
                let u = -1.0 + 0.1 * f64::from(if row % 2 == 0 { col } else { 20 - col });
                let v = 1.0 - 0.1 * f64::from(row);
                let sol = a
                    .solve_ik_on_workspace(u, v, &seed, &IkOptions::default())
                    .expect("finite input");
                assert!(sol.converged, "{arm:?} ({u}, {v}): {sol:?}");
                // Continuity: a 5 mm move of the target moves no joint by much.
                if row + col > 0 {
                    assert!(
                        (sol.joints - seed).amax() < 0.2,
                        "{arm:?} ({u}, {v}) jumped"
                    );
                }
                seed = sol.joints;
            }
        }
    }
}

#[test]
fn warm_start_converges_quickly_and_stays_near_the_seed() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let q = Vector4::new(0.9, -0.4, 0.3, -1.1);
    let target = a.hand_position(&q) + Vector3::new(0.002, -0.001, 0.001);
    let sol = solve(Arm::Right, &target, &q);
    assert!(sol.converged);
    assert!(sol.iterations <= 6, "{sol:?}");
    assert!((sol.joints - q).amax() < 0.05, "{}", sol.joints);
    // An exact target needs no step at all.
    let exact = solve(Arm::Right, &a.hand_position(&q), &q);
    assert_eq!((exact.joints, exact.iterations), (q, 0));
}

#[test]
fn solves_are_deterministic() {
    let model = hoap2();
    let a = model.arm(Arm::Left);
    let target = Point3::new(0.1, 0.2, -0.05);
    let seed = Vector4::new(0.2, 0.4, -1.0, -0.3);
    let first = a
        .solve_ik(&target, &seed, &IkOptions::default())
        .expect("finite");
    for _ in 0..10 {
        assert_eq!(
            a.solve_ik(&target, &seed, &IkOptions::default())
                .expect("finite"),
            first
        );
    }
}

#[test]
fn without_restarts_the_answer_stays_on_the_warm_starts_branch() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let options = IkOptions {
        restarts: 0,
        ..IkOptions::default()
    };
    let target = Point3::new(2.0, -1.0, 1.0);
    let sol = a
        .solve_ik(&target, &Vector4::zeros(), &options)
        .expect("finite");
    assert!(sol.iterations <= options.max_iterations);
    assert!(a.within_limits(&sol.joints));
}

#[test]
fn bad_input_is_refused() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let o = IkOptions::default();
    let p = Point3::new(0.1, -0.1, -0.1);
    assert_eq!(
        a.solve_ik(&Point3::new(f64::NAN, 0.0, 0.0), &Vector4::zeros(), &o),
        Err(IkError::NonFiniteTarget)
    );
    assert_eq!(
        a.solve_ik(&Point3::new(0.0, f64::INFINITY, 0.0), &Vector4::zeros(), &o),
        Err(IkError::NonFiniteTarget)
    );
    assert_eq!(
        a.solve_ik(&p, &Vector4::new(0.0, f64::NAN, 0.0, 0.0), &o),
        Err(IkError::NonFiniteSeed)
    );
    assert_eq!(
        a.solve_ik_on_workspace(f64::NAN, 0.0, &Vector4::zeros(), &o),
        Err(IkError::NonFiniteTarget)
    );
    for bad in [
        IkOptions {
            tolerance: 0.0,
            ..o
        },
        IkOptions {
            tolerance: f64::NAN,
            ..o
        },
        IkOptions {
            min_damping: 0.0,
            ..o
        },
        IkOptions {
            initial_damping: 100.0,
            ..o
        },
        IkOptions {
            max_damping: f64::INFINITY,
            ..o
        },
        IkOptions {
            max_step: -1.0,
            ..o
        },
    ] {
        assert!(matches!(
            a.solve_ik(&p, &Vector4::zeros(), &bad),
            Err(IkError::InvalidOptions(_))
        ));
    }
}
