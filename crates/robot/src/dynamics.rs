//! Gravity and inertia of one arm, for feed-forward in the daemon and the simulator's plant.
//!
//! **Model.** Each link is a point mass at its centre of mass (given in the link's own frame, see
//! [`LinkParams`](crate::LinkParams)); link rotational inertia about the centre of mass is
//! neglected (the links are slender and light; the servos' reflected rotor inertia dominates).
//! With `c_k(q)` the world position of link k's mass and `J_k` its 3×4 position Jacobian:
//!
//! ```text
//! V(q)  = g Σ_k m_k c_k,z(q)                        potential energy
//! G(q)  = ∂V/∂q,   G_i = g Σ_{k≥i} m_k ẑ·(a_i × (c_k − p_i))
//! M(q)  = Σ_k m_k J_kᵀ J_k                          joint-space inertia of the links
//! ```
//!
//! The equation of motion is `(M(q) + diag(I_r)) q̈ + c(q, q̇) + G(q) = τ − friction`, with `I_r`
//! the reflected rotor inertia. [`ArmModel::gravity_torques`] is `G(q)`: the torque the servos
//! must apply to hold the arm still (gravity itself acts on the joints with `−G`).
//!
//! **Simulator approximation.** [`ArmModel::effective_inertia`] is `M_ii(q) + I_r,i`, the
//! diagonal alone: a per-joint, decoupled plant `I_i(q) q̈_i = τ_i − G_i(q) − friction`. It
//! drops the off-diagonal coupling and the Coriolis and centrifugal terms `c(q, q̇)`. For the
//! HOAP-2 figures the reflected rotor inertia (1.6·10⁻³ kg·m² per joint) is of the same order as
//! the largest link term (5.2·10⁻³ kg·m² at the shoulder, arm straight) and the arm moves at
//! most 5 rad/s, so the dropped terms are a small fraction of what the position servo rejects.

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::joints::{Arm, JOINT_COUNT, JOINTS_PER_ARM};
use crate::kinematics::{ArmModel, Frames};
use crate::model::RobotModel;

impl ArmModel {
    /// World positions of the four link masses.
    fn mass_positions(&self, f: &Frames) -> [Vector3<f64>; JOINTS_PER_ARM] {
        std::array::from_fn(|k| {
            // Links 1–3 hang from the shoulder, link 4 from the elbow.
            let origin = if k < 3 { self.shoulder } else { f.elbow };
            origin + f.rotations[k] * self.centers_of_mass[k]
        })
    }

    /// Potential energy of the links in the gravity field, relative to z = 0 (J).
    pub fn potential_energy(&self, q: &Vector4<f64>) -> f64 {
        let f = self.frames(q);
        let c = self.mass_positions(&f);
        self.gravity
            * (0..JOINTS_PER_ARM)
                .map(|k| self.masses[k] * c[k].z)
                .sum::<f64>()
    }

    /// Gravity torques `G(q) = ∂V/∂q` (N·m): what each servo must apply to hold `q` still.
    pub fn gravity_torques(&self, q: &Vector4<f64>) -> Vector4<f64> {
        let f = self.frames(q);
        let c = self.mass_positions(&f);
        Vector4::from_fn(|i, _| {
            let axis = f.axes[i];
            let pivot = f.pivots[i];
            self.gravity
                * (i..JOINTS_PER_ARM)
                    .map(|k| self.masses[k] * axis.cross(&(c[k] - pivot)).z)
                    .sum::<f64>()
        })
    }

    /// The links' joint-space inertia matrix `M(q)` (kg·m²), symmetric positive semi-definite;
    /// the servos' rotor inertia is not included.
    pub fn mass_matrix(&self, q: &Vector4<f64>) -> Matrix4<f64> {
        let f = self.frames(q);
        let c = self.mass_positions(&f);
        let mut m = Matrix4::zeros();
        for (k, (c, mass)) in c.iter().zip(self.masses).enumerate() {
            let j = Self::point_jacobian(&f, c, k + 1);
            m += mass * j.transpose() * j;
        }
        m
    }

    /// Reflected rotor inertia `rotor_inertia · gear_ratio²` of each joint (kg·m²).
    pub fn reflected_inertia(&self) -> &Vector4<f64> {
        &self.reflected_inertia
    }

    /// The inertia each joint's decoupled plant sees: `M_ii(q)` plus the reflected rotor
    /// inertia (kg·m²). Always > 0 when the rotor inertia is.
    pub fn effective_inertia(&self, q: &Vector4<f64>) -> Vector4<f64> {
        self.mass_matrix(q).diagonal() + self.reflected_inertia
    }
}

impl RobotModel {
    /// [`ArmModel::gravity_torques`] of both arms, by joint index (N·m).
    pub fn gravity_torques(&self, q: &[f64; JOINT_COUNT]) -> [f64; JOINT_COUNT] {
        let mut tau = [0.0; JOINT_COUNT];
        for arm in Arm::ALL {
            arm.set_joints(&mut tau, &self.arm(arm).gravity_torques(&arm.joints_of(q)));
        }
        tau
    }

    /// [`ArmModel::effective_inertia`] of both arms, by joint index (kg·m²).
    pub fn effective_inertia(&self, q: &[f64; JOINT_COUNT]) -> [f64; JOINT_COUNT] {
        let mut inertia = [0.0; JOINT_COUNT];
        for arm in Arm::ALL {
            arm.set_joints(
                &mut inertia,
                &self.arm(arm).effective_inertia(&arm.joints_of(q)),
            );
        }
        inertia
    }
}
