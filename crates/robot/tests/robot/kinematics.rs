//! Forward kinematics, the Jacobian and the workspace rectangle.

use std::f64::consts::FRAC_PI_2;

use proptest::prelude::*;
use rhythm_robot::nalgebra::{Matrix3x4, Point3, Vector3, Vector4};
use rhythm_robot::{Arm, ArmModel, JOINT_COUNT};

use crate::{any_arm, hoap2, mirror, within_limits};

fn assert_near(a: &Point3<f64>, b: &Point3<f64>, tol: f64) {
    assert!((a - b).norm() <= tol, "{a} vs {b}");
}

fn right() -> ArmModel {
    hoap2().arm(Arm::Right).clone()
}

#[test]
fn zero_configuration_hangs_straight_down() {
    let model = hoap2();
    for arm in Arm::ALL {
        let a = model.arm(arm);
        let p = a.points(&Vector4::zeros());
        let s = a.shoulder();
        assert_near(&p.elbow, &(s + Vector3::new(0.0, 0.0, -0.101)), 1e-15);
        assert_near(&p.hand, &(s + Vector3::new(0.0, 0.0, -0.201)), 1e-15);
    }
    assert_eq!(
        model.arm(Arm::Right).shoulder(),
        Point3::new(0.0, -0.111, 0.0)
    );
    assert_eq!(
        model.arm(Arm::Left).shoulder(),
        Point3::new(0.0, 0.111, 0.0)
    );
}

#[test]
fn joint_axes_follow_the_documented_conventions() {
    let a = right();
    let s = a.shoulder();
    let hand = |q: [f64; 4]| a.hand_position(&Vector4::from(q)) - s;
    let close = |v: Vector3<f64>, w: [f64; 3]| {
        assert!((v - Vector3::from(w)).norm() < 1e-12, "{v} vs {w:?}");
    };
    // Positive pitch raises the arm forwards.
    close(hand([FRAC_PI_2, 0.0, 0.0, 0.0]), [0.201, 0.0, 0.0]);
    // Negative roll abducts the right arm (towards −y).
    close(hand([0.0, -FRAC_PI_2, 0.0, 0.0]), [0.0, -0.201, 0.0]);
    // Negative elbow flexes the forearm forwards.
    close(hand([0.0, 0.0, 0.0, -FRAC_PI_2]), [0.100, 0.0, -0.101]);
    // Positive yaw turns a forwards forearm towards +y.
    close(
        hand([0.0, 0.0, FRAC_PI_2, -FRAC_PI_2]),
        [0.0, 0.100, -0.101],
    );
    // Roll after pitch: the raised arm swings horizontally.
    close(hand([FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0]), [0.0, -0.201, 0.0]);
    // The elbow follows pitch and roll only.
    let q = Vector4::new(0.3, -0.7, 1.1, -0.9);
    let q_no_yaw = Vector4::new(0.3, -0.7, -0.4, 0.0);
    assert_near(&a.elbow_position(&q), &a.elbow_position(&q_no_yaw), 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn link_lengths_are_preserved(arm in any_arm(), q in within_limits(hoap2().arm(Arm::Right))) {
        let model = hoap2();
        let a = model.arm(arm);
        let q = if arm == Arm::Left { mirror(&q) } else { q };
        let p = a.points(&q);
        prop_assert!(((p.elbow - p.shoulder).norm() - 0.101).abs() < 1e-15);
        prop_assert!(((p.hand - p.elbow).norm() - 0.100).abs() < 1e-15);
        prop_assert_eq!(p.elbow, a.elbow_position(&q));
        prop_assert_eq!(p.hand, a.hand_position(&q));
    }

    #[test]
    fn left_arm_is_the_mirror_image_of_the_right(q in within_limits(hoap2().arm(Arm::Right))) {
        let model = hoap2();
        let r = model.arm(Arm::Right).points(&q);
        let l = model.arm(Arm::Left).points(&mirror(&q));
        for (a, b) in [(r.elbow, l.elbow), (r.hand, l.hand)] {
            prop_assert!((a.x - b.x).abs() < 1e-15 && (a.y + b.y).abs() < 1e-15 && (a.z - b.z).abs() < 1e-15);
        }
        prop_assert!(model.arm(Arm::Left).within_limits(&mirror(&q)));
    }

    /// The analytic Jacobian against central differences, also outside the limits (the
    /// kinematics is defined everywhere). The brief asks for 1e-6; the agreement is ~1e-10.
    #[test]
    fn jacobian_matches_central_differences(arm in any_arm(), q in prop::array::uniform4(-3.2..3.2f64)) {
        let model = hoap2();
        let a = model.arm(arm);
        let q = Vector4::from(q);
        let h = 1e-6;
        let mut fd = Matrix3x4::zeros();
        for i in 0..4 {
            let mut dq = Vector4::zeros();
            dq[i] = h;
            let d = (a.hand_position(&(q + dq)) - a.hand_position(&(q - dq))) / (2.0 * h);
            fd.set_column(i, &d);
        }
        let j = a.jacobian(&q);
        prop_assert!((j - fd).amax() < 1e-8, "J = {j}, fd = {fd}");
        let (hand, j2) = a.hand_and_jacobian(&q);
        prop_assert_eq!(hand, a.hand_position(&q));
        prop_assert_eq!(j2, j);
    }

    #[test]
    fn hand_stays_within_reach(arm in any_arm(), q in prop::array::uniform4(-10.0..10.0f64)) {
        let a = hoap2().arm(arm).clone();
        prop_assert!((a.hand_position(&Vector4::from(q)) - a.shoulder()).norm() <= a.reach() + 1e-15);
    }
}

#[test]
fn robot_level_hand_positions_use_each_arms_joints() {
    let model = hoap2();
    let mut q = [0.0; JOINT_COUNT];
    q[0] = 1.0;
    q[7] = -1.0;
    let [r, l] = model.hand_positions(&q);
    assert_eq!(
        r,
        model
            .arm(Arm::Right)
            .hand_position(&Vector4::new(1.0, 0.0, 0.0, 0.0))
    );
    assert_eq!(
        l,
        model
            .arm(Arm::Left)
            .hand_position(&Vector4::new(0.0, 0.0, 0.0, -1.0))
    );
}

#[test]
fn workspace_rectangle_maps_corners_and_clamps() {
    let model = hoap2();
    let w = model.arm(Arm::Right).workspace();
    let c = w.center();
    assert_eq!(c, Point3::new(0.12, -0.111, -0.06));
    assert_eq!(w.point(0.0, 0.0), Some(c));
    let corner = w.point(1.0, -1.0).expect("finite");
    assert_near(&corner, &Point3::new(0.12, -0.061, -0.11), 1e-15);
    assert_eq!(w.point(7.0, -3.0), Some(corner));
    assert_eq!(w.point(f64::NAN, 0.0), None);
    assert_eq!(w.point(0.0, f64::INFINITY), None);
    let (u, v) = w.normalized(&w.point(0.25, -0.75).expect("finite"));
    assert!((u - 0.25).abs() < 1e-12 && (v + 0.75).abs() < 1e-12);
    // The left rectangle mirrors the right one.
    let wl = model.arm(Arm::Left).workspace();
    let pl = wl.point(-0.4, 0.3).expect("finite");
    let pr = w.point(0.4, 0.3).expect("finite");
    assert_near(&pl, &Point3::new(pr.x, -pr.y, pr.z), 1e-15);
}

#[test]
fn configuration_fractions_span_the_limits_and_mirror() {
    let model = hoap2();
    let (r, l) = (model.arm(Arm::Right), model.arm(Arm::Left));
    assert_eq!(
        r.configuration_at_fractions(&Vector4::zeros()),
        *r.lower_limits()
    );
    assert_eq!(
        r.configuration_at_fractions(&Vector4::repeat(1.0)),
        *r.upper_limits()
    );
    let f = Vector4::new(0.1, 0.3, 0.7, 0.9);
    let qr = r.configuration_at_fractions(&f);
    let ql = l.configuration_at_fractions(&f);
    assert!((ql - mirror(&qr)).amax() < 1e-15);
}
