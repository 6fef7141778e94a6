//! From learned DOF to desired joint positions and velocities, and back from measured joints to
//! the DOF's units (ỹ, for slow-down feedback and status).
//!
//! * **Joint space**: DOF `d` drives joint `j`: `q_j = offset + scale · y_d`, `q̇_j = scale · ẏ_d`.
//! * **Both hands**: task space for the two arms: DOF 0–1 are the right hand's (u, v), DOF 2–3
//!   the left hand's, each arm solved as below by its own IK.
//! * **Task space**: the DOF are a normalised hand position on the arm's workspace rectangle
//!   (`u` = DOF 0 along the robot's left, `v` = DOF 1 up, and with a third DOF `w` forwards over
//!   `depth`), solved by the robot crate's limit-respecting IK, warm-started from the previous
//!   answer so that successive solutions are continuous; the velocity is the damped
//!   pseudo-inverse of the Jacobian applied to the hand's velocity, `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ ṗ`.
//!
//! Joints that no DOF drives hold the positions given by [`Mapping::set_hold`] (the robot's
//! measured posture when the link came up). Nothing here allocates after construction.

use rhythm_robot::nalgebra::{Matrix3, Point3, Vector3, Vector4};
use rhythm_robot::{Arm, IkOptions, JOINT_COUNT, RobotModel};

use crate::config::{JointMap, MappingConfig, Space};

/// Damping of the velocity pseudo-inverse (m).
const VELOCITY_DAMPING: f64 = 1e-3;

#[derive(Debug, Clone)]
enum Kind {
    Joint(Vec<JointMap>),
    Task {
        arm: Arm,
        depth: f64,
        seed: Vector4<f64>,
        options: IkOptions,
    },
    Both {
        seeds: [Vector4<f64>; 2],
        options: IkOptions,
    },
}

/// The arms of a two-handed mapping, in DOF order.
const HANDS: [Arm; 2] = [Arm::Right, Arm::Left];

/// The joint velocity that moves the hand at `pdot` from `q`: the damped pseudo-inverse of the
/// Jacobian, with the joints that sit on a limit and would be pushed past it frozen (their
/// columns removed), as the IK freezes them.
fn joint_velocity(
    arm: &rhythm_robot::ArmModel,
    q: &Vector4<f64>,
    pdot: &Vector3<f64>,
) -> Vector4<f64> {
    let full = arm.jacobian(q);
    let (lo, hi) = (arm.lower_limits(), arm.upper_limits());
    let mut j = full;
    let mut qdot = Vector4::zeros();
    for _ in 0..4 {
        let jjt = j * j.transpose() + Matrix3::identity() * (VELOCITY_DAMPING * VELOCITY_DAMPING);
        qdot = jjt
            .cholesky()
            .map(|c| j.transpose() * c.solve(pdot))
            .unwrap_or_else(Vector4::zeros);
        let mut frozen = false;
        for i in 0..4 {
            let at_lo = q[i] <= lo[i] + 1e-9 && qdot[i] < 0.0;
            let at_hi = q[i] >= hi[i] - 1e-9 && qdot[i] > 0.0;
            if (at_lo || at_hi) && j.column(i).iter().any(|&x| x != 0.0) {
                j.column_mut(i).fill(0.0);
                frozen = true;
            }
        }
        if !frozen {
            break;
        }
    }
    qdot.map(|v| if v.is_finite() { v } else { 0.0 })
}

/// What [`Mapping::desired`] produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    /// Desired joint positions (rad); NaN where there is nothing to follow.
    pub positions: [f64; JOINT_COUNT],
    /// Their velocities (rad/s).
    pub velocities: [f64; JOINT_COUNT],
    /// Task space: whether the IK reached the point (always true in joint space).
    pub converged: bool,
}

/// The map between learned DOF and the robot's joints.
#[derive(Debug, Clone)]
pub struct Mapping {
    kind: Kind,
    model: RobotModel,
    hold: [f64; JOINT_COUNT],
}

impl Mapping {
    /// The mapping `config` describes for `n_dof` DOF (validated by the configuration).
    pub fn new(config: &MappingConfig, model: &RobotModel) -> Self {
        let kind = match config.space {
            Space::Joint => Kind::Joint(config.joints.clone()),
            Space::Task if config.arm == crate::config::ArmName::Both => {
                let rest = model.rest_configuration();
                Kind::Both {
                    seeds: HANDS.map(|a| a.joints_of(&rest)),
                    options: IkOptions::default(),
                }
            }
            Space::Task => {
                let arm = config.arm.arm();
                Kind::Task {
                    arm,
                    depth: config.depth,
                    seed: arm.joints_of(&model.rest_configuration()),
                    options: IkOptions::default(),
                }
            }
        };
        Self {
            kind,
            model: model.clone(),
            hold: model.rest_configuration(),
        }
    }

    /// Positions for the joints no DOF drives, and the IK's warm start: the robot's posture.
    pub fn set_hold(&mut self, q: &[f64; JOINT_COUNT]) {
        self.hold = *q;
        match &mut self.kind {
            Kind::Task { arm, seed, .. } => *seed = arm.joints_of(q),
            Kind::Both { seeds, .. } => *seeds = HANDS.map(|a| a.joints_of(q)),
            Kind::Joint(_) => {}
        }
    }

    /// The joints the DOF drive.
    pub fn driven(&self) -> rhythm_robot::JointMask {
        let mut mask = rhythm_robot::JointMask::EMPTY;
        match &self.kind {
            Kind::Joint(joints) => joints.iter().for_each(|j| mask.insert(j.joint)),
            Kind::Task { arm, .. } => {
                for kind in rhythm_robot::JointKind::ALL {
                    mask.insert(arm.joint_index(kind));
                }
            }
            Kind::Both { .. } => {
                for arm in HANDS {
                    for kind in rhythm_robot::JointKind::ALL {
                        mask.insert(arm.joint_index(kind));
                    }
                }
            }
        }
        mask
    }

    /// The task-space arm, if any (with both hands, the right, whose hand DOF 0–1 give).
    pub fn arm(&self) -> Option<Arm> {
        match self.kind {
            Kind::Task { arm, .. } => Some(arm),
            Kind::Both { .. } => Some(Arm::Right),
            Kind::Joint(_) => None,
        }
    }

    /// The hand point of normalised DOF values `y` (task space only).
    fn point(&self, arm: Arm, depth: f64, y: &[f64]) -> Option<Point3<f64>> {
        let plane = self.model.arm(arm).workspace();
        let mut p = plane.point(y[0], y[1])?;
        if let Some(&w) = y.get(2) {
            if !w.is_finite() {
                return None;
            }
            p.x += 0.5 * w.clamp(-1.0, 1.0) * depth;
        }
        Some(p)
    }

    /// Desired joints for DOF positions `y` and velocities `ydot` (the learner's y and ẏ).
    pub fn desired(&mut self, y: &[f64], ydot: &[f64]) -> Desired {
        let mut out = Desired {
            positions: self.hold,
            velocities: [0.0; JOINT_COUNT],
            converged: true,
        };
        match &self.kind {
            Kind::Joint(joints) => {
                for (d, j) in joints.iter().enumerate() {
                    out.positions[j.joint] = j.offset + j.scale * y[d];
                    out.velocities[j.joint] = j.scale * ydot[d];
                }
            }
            Kind::Task { arm, depth, .. } => {
                let (arm, depth) = (*arm, *depth);
                let target =
                    self.point(arm, depth, y)
                        .unwrap_or(Point3::new(f64::NAN, f64::NAN, f64::NAN));
                let Kind::Task { seed, options, .. } = &mut self.kind else {
                    unreachable!("matched as task space above")
                };
                solve_arm(
                    &self.model,
                    arm,
                    depth,
                    &target,
                    y,
                    ydot,
                    seed,
                    options,
                    &mut out,
                );
            }
            Kind::Both { .. } => {
                for (h, arm) in HANDS.into_iter().enumerate() {
                    let (y, ydot) = (&y[2 * h..2 * h + 2], &ydot[2 * h..2 * h + 2]);
                    let target = self
                        .model
                        .arm(arm)
                        .workspace()
                        .point(y[0], y[1])
                        .unwrap_or(Point3::new(f64::NAN, f64::NAN, f64::NAN));
                    let Kind::Both { seeds, options } = &mut self.kind else {
                        unreachable!("matched as both hands above")
                    };
                    solve_arm(
                        &self.model,
                        arm,
                        0.0,
                        &target,
                        y,
                        ydot,
                        &mut seeds[h],
                        options,
                        &mut out,
                    );
                }
            }
        }
        out
    }

    /// The measured joints `q` in the DOF's units (ỹ) into `out[..n_dof]`.
    pub fn measured(&self, q: &[f64; JOINT_COUNT], out: &mut [f64]) {
        match &self.kind {
            Kind::Joint(joints) => {
                for (d, j) in joints.iter().enumerate() {
                    out[d] = (q[j.joint] - j.offset) / j.scale;
                }
            }
            Kind::Task { arm, depth, .. } => {
                let arm_model = self.model.arm(*arm);
                let p = arm_model.hand_position(&arm.joints_of(q));
                let plane = arm_model.workspace();
                let (u, v) = plane.normalized(&p);
                out[0] = u;
                out[1] = v;
                if let Some(w) = out.get_mut(2) {
                    *w = 2.0 * (p.x - plane.center().x) / depth;
                }
            }
            Kind::Both { .. } => {
                for (h, arm) in HANDS.into_iter().enumerate() {
                    let arm_model = self.model.arm(arm);
                    let p = arm_model.hand_position(&arm.joints_of(q));
                    let (u, v) = arm_model.workspace().normalized(&p);
                    if let Some(o) = out.get_mut(2 * h..2 * h + 2) {
                        o[0] = u;
                        o[1] = v;
                    }
                }
            }
        }
    }

    /// The range of DOF `dof`'s values that the robot can follow, in the DOF's units, narrowed
    /// by `margin` rad at each joint limit in joint space; the learner repels y from it
    /// (eqs. (18)–(19)). Task space: the workspace rectangle, [−1, 1] (the plane clamps beyond).
    pub fn dof_limits(&self, dof: usize, margin: f64) -> Option<(f64, f64)> {
        match &self.kind {
            Kind::Joint(joints) => {
                let j = joints.get(dof)?;
                let l = self.model.joint(j.joint).limits;
                let a = (l.position_min + margin - j.offset) / j.scale;
                let b = (l.position_max - margin - j.offset) / j.scale;
                let (lo, hi) = (a.min(b), a.max(b));
                (lo.is_finite() && hi.is_finite() && lo < hi).then_some((lo, hi))
            }
            Kind::Task { .. } | Kind::Both { .. } => Some((-1.0, 1.0)),
        }
    }

    /// Task space: the hand position (m) of joints `q`; `None` in joint space.
    pub fn hand(&self, q: &[f64; JOINT_COUNT]) -> Option<Point3<f64>> {
        self.arm()
            .map(|arm| self.model.arm(arm).hand_position(&arm.joints_of(q)))
    }

    /// Task space: the hand point the normalised DOF `y` ask for.
    pub fn hand_target(&self, y: &[f64]) -> Option<Point3<f64>> {
        match &self.kind {
            Kind::Task { arm, depth, .. } => self.point(*arm, *depth, y),
            Kind::Both { .. } => self.point(Arm::Right, 0.0, y.get(..2)?),
            Kind::Joint(_) => None,
        }
    }
}

/// One arm's IK towards the hand point `target` of its normalised DOF `y` (velocities `ydot`;
/// a third DOF forwards over `depth`), warm-started from and updating `seed`, into `out`.
#[allow(clippy::too_many_arguments)]
fn solve_arm(
    model: &RobotModel,
    arm: Arm,
    depth: f64,
    target: &Point3<f64>,
    y: &[f64],
    ydot: &[f64],
    seed: &mut Vector4<f64>,
    options: &IkOptions,
    out: &mut Desired,
) {
    let arm_model = model.arm(arm);
    let plane = arm_model.workspace();
    match arm_model.solve_ik(target, seed, options) {
        Ok(solution) => {
            *seed = solution.joints;
            out.converged &= solution.converged;
            let inside = |x: f64| x.abs() < 1.0;
            let mut pdot = Vector3::new(
                0.0,
                if inside(y[0]) {
                    0.5 * plane.width() * ydot[0]
                } else {
                    0.0
                },
                if inside(y[1]) {
                    0.5 * plane.height() * ydot[1]
                } else {
                    0.0
                },
            );
            if let (Some(&w), Some(&wd)) = (y.get(2), ydot.get(2)) {
                pdot.x = if inside(w) { 0.5 * depth * wd } else { 0.0 };
            }
            let qdot = joint_velocity(arm_model, &solution.joints, &pdot);
            arm.set_joints(&mut out.positions, &solution.joints);
            arm.set_joints(&mut out.velocities, &qdot);
        }
        Err(_) => {
            // A non-finite y: nothing to follow on this arm; the shaper holds it.
            out.converged = false;
            arm.set_joints(&mut out.positions, &Vector4::repeat(f64::NAN));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmName;

    #[test]
    fn task_space_reaches_the_point_and_maps_back() {
        let model = RobotModel::hoap2();
        let mut m = Mapping::new(&MappingConfig::default(), &model);
        let y = [0.3, -0.4];
        // Converge along a short path from the rest pose, as the loop would.
        let mut d = m.desired(&[0.0, 0.0], &[0.0, 0.0]);
        for _ in 0..3 {
            d = m.desired(&y, &[0.0, 0.0]);
        }
        assert!(d.converged);
        assert!(model.within_limits(&d.positions));
        let mut back = [0.0; 2];
        m.measured(&d.positions, &mut back);
        assert!(
            (back[0] - 0.3).abs() < 1e-6 && (back[1] + 0.4).abs() < 1e-6,
            "{back:?}"
        );
        // The left arm holds its rest position.
        assert_eq!(d.positions[4..], model.rest_configuration()[4..]);
    }

    #[test]
    fn task_space_velocity_matches_the_motion_of_the_solution() {
        let model = RobotModel::hoap2();
        let mut m = Mapping::new(&MappingConfig::default(), &model);
        let dt = 1e-4;
        let (y0, yd) = ([0.1, 0.2], [0.8, -0.5]);
        for _ in 0..3 {
            m.desired(&y0, &yd);
        }
        let a = m.desired(&y0, &yd);
        let b = m.desired(&[y0[0] + yd[0] * dt, y0[1] + yd[1] * dt], &yd);
        for i in 0..4 {
            let fd = (b.positions[i] - a.positions[i]) / dt;
            assert!(
                (fd - a.velocities[i]).abs() < 1e-2 * (1.0 + fd.abs()),
                "joint {i}: {fd} vs {}",
                a.velocities[i]
            );
        }
    }

    #[test]
    fn both_hands_reach_their_points_each_by_its_own_arm_and_map_back() {
        let model = RobotModel::hoap2();
        let config = MappingConfig {
            arm: ArmName::Both,
            ..MappingConfig::default()
        };
        let mut m = Mapping::new(&config, &model);
        let y = [0.3, -0.4, -0.2, 0.5];
        let mut d = m.desired(&[0.0; 4], &[0.0; 4]);
        for _ in 0..3 {
            d = m.desired(&y, &[0.0; 4]);
        }
        assert!(d.converged);
        assert!(model.within_limits(&d.positions));
        let mut back = [0.0; 4];
        m.measured(&d.positions, &mut back);
        for i in 0..4 {
            assert!((back[i] - y[i]).abs() < 1e-6, "{back:?}");
        }
        // Each hand is where its own workspace puts it (forward kinematics of its arm alone).
        for (h, arm) in [Arm::Right, Arm::Left].into_iter().enumerate() {
            let a = model.arm(arm);
            let want = a.workspace().point(y[2 * h], y[2 * h + 1]).unwrap();
            let got = a.hand_position(&arm.joints_of(&d.positions));
            assert!((want - got).norm() < 1e-6, "{arm:?}: {got} vs {want}");
        }
        assert_eq!(m.driven().bits(), 0xff);
    }

    #[test]
    fn joint_space_scales_and_offsets() {
        let model = RobotModel::hoap2();
        let config = MappingConfig {
            space: Space::Joint,
            arm: ArmName::Right,
            ..MappingConfig::default()
        };
        let mut m = Mapping::new(&config, &model);
        let d = m.desired(&[1.0, -1.0], &[2.0, 0.0]);
        assert_eq!(d.positions[0], 1.2);
        assert_eq!(d.positions[3], -1.3);
        assert_eq!(d.velocities[0], 1.2);
        let mut back = [0.0; 2];
        m.measured(&d.positions, &mut back);
        assert!((back[0] - 1.0).abs() < 1e-12 && (back[1] + 1.0).abs() < 1e-12);
        assert_eq!(m.driven().bits(), 0b1001);
    }
}
