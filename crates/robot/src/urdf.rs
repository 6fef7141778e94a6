//! The arms as URDF: the robot description generated from the model (one source of truth for
//! lengths, limits and masses), and the transform of every URDF joint at a configuration.
//!
//! The tree is `torso` → per arm `<arm>_shoulder_pitch_link` → `<arm>_shoulder_roll_link` →
//! `<arm>_upper_arm_yaw_link` → `<arm>_elbow_link` → `<arm>_hand`. Each revolute joint carries
//! the name of [`JOINT_NAMES`] and the axis of the kinematics module (J1 about −y, J2 about +x,
//! J3 about +z, J4 about +y, each in its parent link's frame); J1 sits at the shoulder offset,
//! J2 and J3 at the shoulder centre, J4 the upper arm's length down −z, the hand the forearm's
//! length below the elbow. Links are point masses at the model's centres of mass (zero inertia
//! about them), as the dynamics treat them.

use std::fmt::Write;

use nalgebra::{Point3, UnitQuaternion, Vector3};

use crate::joints::{Arm, JOINT_COUNT, JOINT_NAMES, JOINTS_PER_ARM, JointKind};
use crate::model::RobotModel;

/// The root frame: the torso frame of the model.
pub const ROOT_FRAME: &str = "torso";

/// Transforms per configuration: the eight revolute joints and the two fixed hand joints.
pub const TRANSFORM_COUNT: usize = JOINT_COUNT + 2;

/// The link joint `index` moves (`right_elbow` moves `right_elbow_link`).
pub const LINK_NAMES: [&str; JOINT_COUNT] = [
    "right_shoulder_pitch_link",
    "right_shoulder_roll_link",
    "right_upper_arm_yaw_link",
    "right_elbow_link",
    "left_shoulder_pitch_link",
    "left_shoulder_roll_link",
    "left_upper_arm_yaw_link",
    "left_elbow_link",
];

/// The hand frame of each arm (the hand's reference point, fixed to the elbow link).
pub const HAND_FRAMES: [&str; 2] = ["right_hand", "left_hand"];

/// One URDF joint's transform: the child frame in its parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTransform {
    /// Parent frame (a link name or [`ROOT_FRAME`]).
    pub parent: &'static str,
    /// Child frame (a link name or a hand frame).
    pub child: &'static str,
    /// The child's origin in the parent frame (m).
    pub translation: Vector3<f64>,
    /// The child's orientation in the parent frame.
    pub rotation: UnitQuaternion<f64>,
}

/// The axis of joint `kind` in its parent link's frame.
pub fn joint_axis(kind: JointKind) -> Vector3<f64> {
    match kind {
        JointKind::ShoulderPitch => -Vector3::y(),
        JointKind::ShoulderRoll => Vector3::x(),
        JointKind::UpperArmYaw => Vector3::z(),
        JointKind::Elbow => Vector3::y(),
    }
}

fn parent_of(arm: Arm, kind: JointKind) -> &'static str {
    match kind {
        JointKind::ShoulderPitch => ROOT_FRAME,
        _ => LINK_NAMES[arm.joint_index(kind) - 1],
    }
}

fn joint_origin(model: &RobotModel, arm: Arm, kind: JointKind) -> Vector3<f64> {
    match kind {
        JointKind::ShoulderPitch => model.arm(arm).shoulder().coords,
        JointKind::ShoulderRoll | JointKind::UpperArmYaw => Vector3::zeros(),
        JointKind::Elbow => Vector3::new(0.0, 0.0, -model.spec().links.upper_arm),
    }
}

/// Every URDF joint's transform at configuration `q` (rad, joint order of the model): the
/// revolute joints in joint order, then the right and the left hand. Composing them from the
/// root gives the forward kinematics of [`crate::ArmModel::points`].
pub fn transforms(model: &RobotModel, q: &[f64; JOINT_COUNT]) -> [FrameTransform; TRANSFORM_COUNT] {
    let forearm = model.spec().links.forearm;
    std::array::from_fn(|i| {
        if i < JOINT_COUNT {
            let arm = Arm::ALL[i / JOINTS_PER_ARM];
            let kind = JointKind::ALL[i % JOINTS_PER_ARM];
            let axis = nalgebra::Unit::new_normalize(joint_axis(kind));
            FrameTransform {
                parent: parent_of(arm, kind),
                child: LINK_NAMES[i],
                translation: joint_origin(model, arm, kind),
                rotation: UnitQuaternion::from_axis_angle(&axis, q[i]),
            }
        } else {
            let arm = Arm::ALL[i - JOINT_COUNT];
            FrameTransform {
                parent: LINK_NAMES[arm.joint_index(JointKind::Elbow)],
                child: HAND_FRAMES[arm.index()],
                translation: Vector3::new(0.0, 0.0, -forearm),
                rotation: UnitQuaternion::identity(),
            }
        }
    })
}

/// The hand positions of both arms at `q` (torso frame, m), by the model's forward kinematics.
pub fn hands(model: &RobotModel, q: &[f64; JOINT_COUNT]) -> [Point3<f64>; 2] {
    Arm::ALL.map(|arm| model.arm(arm).hand_position(&arm.joints_of(q)))
}

fn v3(v: &Vector3<f64>) -> String {
    // Adding 0 writes a negative zero as 0.
    format!("{} {} {}", v.x + 0.0, v.y + 0.0, v.z + 0.0)
}

/// The URDF of both arms, generated from `model`: the same text for the same model.
pub fn urdf(model: &RobotModel) -> String {
    let spec = model.spec();
    let (l1, l2) = (spec.links.upper_arm, spec.links.forearm);
    let mut s = String::new();
    let w = &mut s;
    // Writing to a String cannot fail.
    let _ = writeln!(w, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        w,
        "<!-- Generated from config/hoap2.toml by `rhythm urdf`; edit the TOML, not this file. -->"
    );
    let _ = writeln!(w, r#"<robot name="{}">"#, spec.name);
    let _ = writeln!(
        w,
        r#"  <material name="shell"><color rgba="0.85 0.85 0.88 1"/></material>"#
    );
    let _ = writeln!(
        w,
        r#"  <material name="joint"><color rgba="0.2 0.3 0.8 1"/></material>"#
    );
    let shoulder_y = model.arm(Arm::Left).shoulder().y - model.arm(Arm::Right).shoulder().y;
    let _ = writeln!(w, r#"  <link name="{ROOT_FRAME}">"#);
    let _ = writeln!(
        w,
        r#"    <visual><origin xyz="0 0 -0.06" rpy="0 0 0"/><geometry><box size="0.08 {} 0.14"/></geometry><material name="shell"/></visual>"#,
        (shoulder_y - 0.04).max(0.02)
    );
    let _ = writeln!(w, "  </link>");
    for arm in Arm::ALL {
        for kind in JointKind::ALL {
            let i = arm.joint_index(kind);
            let joint = model.joint(i);
            let link = LINK_NAMES[i];
            let com = Vector3::from(joint.link.center_of_mass);
            let _ = writeln!(w, r#"  <link name="{link}">"#);
            let _ = writeln!(
                w,
                r#"    <inertial><origin xyz="{}" rpy="0 0 0"/><mass value="{}"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#,
                v3(&com),
                joint.link.mass
            );
            match kind {
                JointKind::ShoulderPitch => {
                    let _ = writeln!(
                        w,
                        r#"    <visual><geometry><sphere radius="0.022"/></geometry><material name="joint"/></visual>"#
                    );
                }
                JointKind::UpperArmYaw => {
                    let _ = writeln!(
                        w,
                        r#"    <visual><origin xyz="0 0 {}" rpy="0 0 0"/><geometry><cylinder radius="0.018" length="{l1}"/></geometry><material name="shell"/></visual>"#,
                        -l1 / 2.0
                    );
                }
                JointKind::Elbow => {
                    let _ = writeln!(
                        w,
                        r#"    <visual><geometry><sphere radius="0.018"/></geometry><material name="joint"/></visual>"#
                    );
                    let _ = writeln!(
                        w,
                        r#"    <visual><origin xyz="0 0 {}" rpy="0 0 0"/><geometry><cylinder radius="0.015" length="{l2}"/></geometry><material name="shell"/></visual>"#,
                        -l2 / 2.0
                    );
                }
                JointKind::ShoulderRoll => {}
            }
            let _ = writeln!(w, "  </link>");
            let limits = joint.limits;
            let _ = writeln!(w, r#"  <joint name="{}" type="revolute">"#, JOINT_NAMES[i]);
            let _ = writeln!(
                w,
                r#"    <parent link="{}"/><child link="{link}"/>"#,
                parent_of(arm, kind)
            );
            let _ = writeln!(
                w,
                r#"    <origin xyz="{}" rpy="0 0 0"/><axis xyz="{}"/>"#,
                v3(&joint_origin(model, arm, kind)),
                v3(&joint_axis(kind))
            );
            let _ = writeln!(
                w,
                r#"    <limit lower="{}" upper="{}" velocity="{}" effort="{}"/>"#,
                limits.position_min, limits.position_max, limits.velocity_max, limits.torque_max
            );
            let _ = writeln!(w, "  </joint>");
        }
        let hand = HAND_FRAMES[arm.index()];
        let _ = writeln!(
            w,
            r#"  <link name="{hand}"><visual><geometry><sphere radius="0.02"/></geometry><material name="shell"/></visual></link>"#
        );
        let _ = writeln!(w, r#"  <joint name="{hand}_fixed" type="fixed">"#);
        let _ = writeln!(
            w,
            r#"    <parent link="{}"/><child link="{hand}"/>"#,
            LINK_NAMES[arm.joint_index(JointKind::Elbow)]
        );
        let _ = writeln!(w, r#"    <origin xyz="0 0 {}" rpy="0 0 0"/>"#, -l2);
        let _ = writeln!(w, "  </joint>");
    }
    let _ = writeln!(w, "</robot>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;

    fn compose(ts: &[FrameTransform], frame: &str) -> Isometry3<f64> {
        if frame == ROOT_FRAME {
            return Isometry3::identity();
        }
        let t = ts.iter().find(|t| t.child == frame).expect("frame in tree");
        compose(ts, t.parent) * Isometry3::from_parts(t.translation.into(), t.rotation)
    }

    #[test]
    fn composed_transforms_give_the_forward_kinematics() {
        let model = RobotModel::hoap2();
        for k in 0..50 {
            let f = f64::from(k) / 49.0;
            let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| {
                let l = model.joint(i).limits;
                let t = (f * (1.0 + i as f64 * 0.37)).fract();
                l.position_min + t * (l.position_max - l.position_min)
            });
            let ts = transforms(&model, &q);
            for arm in Arm::ALL {
                let points = model.arm(arm).points(&arm.joints_of(&q));
                let hand = compose(&ts, HAND_FRAMES[arm.index()]) * Point3::origin();
                let elbow =
                    compose(&ts, LINK_NAMES[arm.joint_index(JointKind::Elbow)]) * Point3::origin();
                assert!((hand - points.hand).norm() < 1e-12, "{arm:?} at {q:?}");
                assert!((elbow - points.elbow).norm() < 1e-12);
                assert!((hand - hands(&model, &q)[arm.index()]).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn the_urdf_names_every_joint_with_the_models_limits() {
        let model = RobotModel::hoap2();
        let text = urdf(&model);
        for (i, name) in JOINT_NAMES.iter().enumerate() {
            let l = model.joint(i).limits;
            let at = text
                .find(&format!(r#"<joint name="{name}" type="revolute">"#))
                .unwrap();
            let limit = &text[at..][..text[at..].find("</joint>").unwrap()];
            assert!(limit.contains(&format!(
                r#"lower="{}" upper="{}" velocity="{}" effort="{}""#,
                l.position_min, l.position_max, l.velocity_max, l.torque_max
            )));
        }
    }

    #[test]
    fn the_shipped_urdf_is_the_one_generated_from_the_shipped_toml() {
        let model = RobotModel::from_toml_str(include_str!("../../../config/hoap2.toml")).unwrap();
        assert_eq!(
            include_str!("../../../config/hoap2.urdf"),
            urdf(&model),
            "config/hoap2.urdf is stale: run `rhythm urdf --out config/hoap2.urdf`"
        );
    }
}
