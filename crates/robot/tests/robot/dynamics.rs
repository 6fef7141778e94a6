//! Gravity torques and inertia of the point-mass link model.

use std::f64::consts::FRAC_PI_2;

use proptest::prelude::*;
use rhythm_robot::nalgebra::{Vector3, Vector4};
use rhythm_robot::{Arm, JOINT_COUNT, RobotModel};

use crate::{any_arm, hoap2, mirror, within_limits};

const G: f64 = 9.80665;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// G(q) = ∂V/∂q, checked against central differences of the potential energy.
    #[test]
    fn gravity_is_the_gradient_of_potential_energy(arm in any_arm(), q in prop::array::uniform4(-3.2..3.2f64)) {
        let model = hoap2();
        let a = model.arm(arm);
        let q = Vector4::from(q);
        let h = 1e-6;
        let g = a.gravity_torques(&q);
        for i in 0..4 {
            let mut dq = Vector4::zeros();
            dq[i] = h;
            let fd = (a.potential_energy(&(q + dq)) - a.potential_energy(&(q - dq))) / (2.0 * h);
            prop_assert!((g[i] - fd).abs() < 1e-8, "joint {i}: {} vs {fd}", g[i]);
        }
    }

    /// The inertia matrix is symmetric positive semi-definite.
    #[test]
    fn mass_matrix_is_symmetric_positive_semidefinite(arm in any_arm(), q in prop::array::uniform4(-3.2..3.2f64)) {
        let model = hoap2();
        let m = model.arm(arm).mass_matrix(&Vector4::from(q));
        prop_assert!((m - m.transpose()).amax() < 1e-15);
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > -1e-15, "{eig}");
    }

    #[test]
    fn left_gravity_mirrors_right(q in within_limits(hoap2().arm(Arm::Right))) {
        let model = hoap2();
        let r = model.arm(Arm::Right).gravity_torques(&q);
        let l = model.arm(Arm::Left).gravity_torques(&mirror(&q));
        prop_assert!((l - mirror(&r)).amax() < 1e-14, "{l} vs {r}");
        let ir = model.arm(Arm::Right).effective_inertia(&q);
        let il = model.arm(Arm::Left).effective_inertia(&mirror(&q));
        prop_assert!((il - ir).amax() < 1e-15);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// With all the mass in one point at the hand, M = m JᵀJ and G = m g Jᵀẑ with the hand
    /// Jacobian, which is itself checked against finite differences.
    #[test]
    fn a_point_mass_at_the_hand_matches_the_hand_jacobian(arm in any_arm(), q in prop::array::uniform4(-3.2..3.2f64)) {
        let mut spec = hoap2().spec().clone();
        spec.joints.shoulder_pitch.link.mass = 0.0;
        spec.joints.shoulder_roll.link.mass = 0.0;
        spec.joints.upper_arm_yaw.link.mass = 0.0;
        spec.joints.elbow.link.mass = 0.5;
        spec.joints.elbow.link.center_of_mass = [0.0, 0.0, -spec.links.forearm];
        let model = RobotModel::new(spec).expect("valid");
        let a = model.arm(arm);
        let q = Vector4::from(q);
        let j = a.jacobian(&q);
        let m = 0.5 * j.transpose() * j;
        prop_assert!((a.mass_matrix(&q) - m).amax() < 1e-15);
        let g = 0.5 * G * j.transpose() * Vector3::z();
        prop_assert!((a.gravity_torques(&q) - g).amax() < 1e-14);
        prop_assert!((a.potential_energy(&q) - 0.5 * G * a.hand_position(&q).z).abs() < 1e-15);
    }
}

#[test]
fn hanging_arm_needs_no_torque() {
    let model = hoap2();
    let g = model.gravity_torques(&[0.0; JOINT_COUNT]);
    assert!(g.iter().all(|t| t.abs() < 1e-15), "{g:?}");
}

#[test]
fn horizontal_arm_holds_the_sum_of_its_moments() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    // Arm raised forwards to horizontal, elbow straight: every mass at its distance from the
    // shoulder, levered about the pitch axis; the elbow carries the forearm alone.
    let q = Vector4::new(FRAC_PI_2, 0.0, 0.0, 0.0);
    let g = a.gravity_torques(&q);
    let shoulder = G * (0.199 * 0.0 + 0.201 * 0.025 + 0.218 * 0.076 + 0.168 * (0.101 + 0.050));
    let elbow = G * 0.168 * 0.050;
    assert!((g[0] - shoulder).abs() < 1e-12, "{} vs {shoulder}", g[0]);
    // Roll and yaw axes are then vertical and along the arm: no gravity torque.
    assert!(g[1].abs() < 1e-12 && g[2].abs() < 1e-12, "{g}");
    // Positive elbow moves the hand backwards, i.e. down here: holding it takes −τ.
    assert!((g[3] + elbow).abs() < 1e-12, "{} vs {}", g[3], -elbow);
}

#[test]
fn inertia_at_the_hanging_pose_is_the_sum_of_m_r_squared() {
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let m = a.mass_matrix(&Vector4::zeros());
    let pitch = 0.201 * 0.025f64.powi(2) + 0.218 * 0.076f64.powi(2) + 0.168 * 0.151f64.powi(2);
    assert!((m[(0, 0)] - pitch).abs() < 1e-15);
    assert!((m[(1, 1)] - pitch).abs() < 1e-15);
    // All masses lie on the yaw axis of the straight hanging arm.
    assert!(m[(2, 2)].abs() < 1e-18);
    assert!((m[(3, 3)] - 0.168 * 0.05f64.powi(2)).abs() < 1e-15);
    let eff = a.effective_inertia(&Vector4::zeros());
    let rotor = a.reflected_inertia();
    for i in 0..4 {
        assert_eq!(eff[i], m[(i, i)] + rotor[i]);
        assert!(eff[i] >= 1.6e-3 - 1e-15);
    }
    // The figure config/hoap2.toml quotes for the gains: the largest shoulder inertia.
    assert!((eff[0] - 6.8e-3).abs() < 0.1e-3, "{}", eff[0]);
}

#[test]
fn robot_level_dynamics_map_both_arms() {
    let model = hoap2();
    let mut q = [0.0; JOINT_COUNT];
    q[0] = 1.0;
    q[4] = -0.5;
    q[7] = -1.2;
    let g = model.gravity_torques(&q);
    let i = model.effective_inertia(&q);
    for arm in Arm::ALL {
        let a = model.arm(arm);
        assert_eq!(arm.joints_of(&g), a.gravity_torques(&arm.joints_of(&q)));
        assert_eq!(arm.joints_of(&i), a.effective_inertia(&arm.joints_of(&q)));
    }
}

#[test]
fn largest_gravity_torque_is_well_inside_the_servo_limit() {
    // config/hoap2.toml sizes the integral limit (2 N·m) against this.
    let model = hoap2();
    let a = model.arm(Arm::Right);
    let mut worst = 0.0f64;
    for i in 0..=40 {
        let q = Vector4::new(
            -1.588 + f64::from(i) * (2.635 + 1.588) / 40.0,
            0.0,
            0.0,
            0.0,
        );
        worst = worst.max(a.gravity_torques(&q).amax());
    }
    assert!((worst - 0.4606).abs() < 1e-3, "{worst}");
}
