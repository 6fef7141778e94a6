//! The HOAP-2 joint table: limits, link geometry, masses and servo parameters, read from TOML.
//!
//! The file (`config/hoap2.toml`) describes the **right** arm's four joints once, plus each arm's
//! shoulder offset and workspace rectangle; the left arm's joints are derived by the mirroring
//! rule of the crate documentation. [`RobotModel::hoap2`] is the same model built in code, and a
//! test holds the two equal.
//!
//! Sources: joint ranges, the 5 rad/s and 9 N·m limits, link lengths and masses are Fujitsu's
//! HOAP-2 figures as given in the project brief. The shoulder offset, the centres of mass, the
//! acceleration limit and every servo plant parameter are estimates for a small humanoid servo;
//! each is marked as such in the TOML file.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::joints::{
    Arm, JOINT_COUNT, JOINTS_PER_ARM, Joint, JointKind, JointLimits, LinkLengths, LinkParams,
    ServoParams,
};
use crate::kinematics::{ArmModel, WorkspacePlane};

/// One joint of the TOML file: the right arm's limits, its link and its servo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Lowest position of the right-arm joint (rad).
    pub position_min: f64,
    /// Highest position of the right-arm joint (rad).
    pub position_max: f64,
    /// Largest speed (rad/s).
    pub velocity_max: f64,
    /// Largest commanded acceleration (rad/s²).
    pub acceleration_max: f64,
    /// Largest servo torque (N·m).
    pub torque_max: f64,
    /// The link this joint moves.
    pub link: LinkParams,
    /// The servo that drives this joint.
    pub servo: ServoParams,
}

impl JointSpec {
    /// The right-arm limits of this joint.
    pub fn limits(&self) -> JointLimits {
        JointLimits {
            position_min: self.position_min,
            position_max: self.position_max,
            velocity_max: self.velocity_max,
            acceleration_max: self.acceleration_max,
            torque_max: self.torque_max,
        }
    }
}

/// The four joint kinds of the TOML file, by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointsSpec {
    /// J1.
    pub shoulder_pitch: JointSpec,
    /// J2.
    pub shoulder_roll: JointSpec,
    /// J3.
    pub upper_arm_yaw: JointSpec,
    /// J4.
    pub elbow: JointSpec,
}

impl JointsSpec {
    /// The spec of joint `kind`.
    pub fn get(&self, kind: JointKind) -> &JointSpec {
        match kind {
            JointKind::ShoulderPitch => &self.shoulder_pitch,
            JointKind::ShoulderRoll => &self.shoulder_roll,
            JointKind::UpperArmYaw => &self.upper_arm_yaw,
            JointKind::Elbow => &self.elbow,
        }
    }
}

/// A rectangle in a vertical plane x = const, in the torso frame, that the arm can reach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// Centre of the rectangle (m).
    pub center: [f64; 3],
    /// Extent along y (m).
    pub width: f64,
    /// Extent along z (m).
    pub height: f64,
}

/// Per-arm entries of the TOML file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Shoulder centre (where the J1, J2 and J3 axes meet) in the torso frame (m).
    pub shoulder_offset: [f64; 3],
    /// The rectangle a normalised 2-D input maps onto.
    pub workspace: WorkspaceSpec,
}

/// Both arms' entries of the TOML file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmsSpec {
    /// The right arm.
    pub right: ArmSpec,
    /// The left arm.
    pub left: ArmSpec,
}

impl ArmsSpec {
    /// The entry of `arm`.
    pub fn get(&self, arm: Arm) -> &ArmSpec {
        match arm {
            Arm::Right => &self.right,
            Arm::Left => &self.left,
        }
    }
}

/// The whole TOML file, as written: the serde schema of `config/hoap2.toml`.
///
/// Unknown keys are rejected at every level, so a misspelt key is an error naming the key rather
/// than a silently ignored setting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Model name, for logs.
    pub name: String,
    /// Gravitational acceleration along −z (m/s²).
    pub gravity: f64,
    /// Link lengths.
    pub links: LinkLengths,
    /// Per-arm placement and workspace.
    pub arms: ArmsSpec,
    /// The right arm's joints; the left arm's are mirrored from these.
    pub joints: JointsSpec,
}

/// Why a robot description was refused.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The text is not valid TOML, lacks a key, has an unknown key or a value of the wrong type.
    /// The message names the key and the line.
    #[error("robot model: {0}")]
    Parse(#[from] toml::de::Error),
    /// A value parsed but is out of its valid range.
    #[error("robot model: `{key}` {reason}")]
    Invalid {
        /// Dotted path of the offending key, e.g. `joints.elbow.velocity_max`.
        key: String,
        /// What was expected.
        reason: &'static str,
    },
}

/// The validated robot model: the joint table of both arms and each arm's kinematic chain.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    spec: RobotSpec,
    joints: [Joint; JOINT_COUNT],
    arms: [ArmModel; 2],
}

impl RobotModel {
    /// Parses and validates a robot description (the text of `config/hoap2.toml`).
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        let spec: RobotSpec = toml::from_str(text)?;
        Self::new(spec)
    }

    /// Validates `spec` and derives the left arm by mirroring.
    pub fn new(spec: RobotSpec) -> Result<Self, ModelError> {
        validate(&spec)?;
        let joints = std::array::from_fn(|i| {
            let arm = Arm::ALL[i / JOINTS_PER_ARM];
            let kind = JointKind::ALL[i % JOINTS_PER_ARM];
            let js = spec.joints.get(kind);
            let sign = arm.mirror_sign(kind);
            let mut link = js.link;
            if arm == Arm::Left {
                link.center_of_mass[1] = -link.center_of_mass[1];
            }
            Joint {
                arm,
                kind,
                limits: js.limits().mirrored(sign),
                link,
                servo: js.servo,
            }
        });
        let arms = Arm::ALL.map(|arm| {
            let arm_joints: [Joint; JOINTS_PER_ARM] =
                std::array::from_fn(|k| joints[arm.joint_index(JointKind::ALL[k])]);
            let a = spec.arms.get(arm);
            let w = &a.workspace;
            ArmModel::new(
                arm,
                Vector3::from(a.shoulder_offset),
                spec.links,
                spec.gravity,
                &arm_joints,
                WorkspacePlane::new(Point3::from(w.center), w.width, w.height),
            )
        });
        Ok(Self { spec, joints, arms })
    }

    /// The built-in HOAP-2 model, equal to the shipped `config/hoap2.toml`.
    pub fn hoap2() -> Self {
        let servo_shoulder = ServoParams {
            rotor_inertia: 1.0e-8,
            gear_ratio: 400.0,
            viscous_friction: 0.02,
            coulomb_friction: 0.05,
            kp: 40.0,
            ki: 200.0,
            kd: 1.0,
            integral_limit: 2.0,
        };
        let servo_distal = ServoParams {
            kp: 25.0,
            ki: 130.0,
            kd: 0.4,
            ..servo_shoulder
        };
        let joint = |min, max, mass, com_z, servo| JointSpec {
            position_min: min,
            position_max: max,
            velocity_max: 5.0,
            acceleration_max: 50.0,
            torque_max: 9.0,
            link: LinkParams {
                mass,
                center_of_mass: [0.0, 0.0, com_z],
            },
            servo,
        };
        let workspace = |y| WorkspaceSpec {
            center: [0.12, y, -0.06],
            width: 0.1,
            height: 0.1,
        };
        let spec = RobotSpec {
            name: "HOAP-2".to_owned(),
            gravity: 9.80665,
            links: LinkLengths {
                upper_arm: 0.101,
                forearm: 0.100,
            },
            arms: ArmsSpec {
                right: ArmSpec {
                    shoulder_offset: [0.0, -0.111, 0.0],
                    workspace: workspace(-0.111),
                },
                left: ArmSpec {
                    shoulder_offset: [0.0, 0.111, 0.0],
                    workspace: workspace(0.111),
                },
            },
            joints: JointsSpec {
                shoulder_pitch: joint(-1.588, 2.635, 0.199, 0.0, servo_shoulder),
                shoulder_roll: joint(-1.676, 0.017, 0.201, -0.025, servo_shoulder),
                upper_arm_yaw: joint(-1.588, 1.588, 0.218, -0.076, servo_distal),
                elbow: joint(-2.007, 0.017, 0.168, -0.050, servo_distal),
            },
        };
        Self::new(spec).expect("the built-in HOAP-2 model satisfies its own validation")
    }

    /// The description this model was built from.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The description as TOML (without the shipped file's comments); parses back to `self`.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.spec).expect("a RobotSpec of plain numbers always serialises")
    }

    /// All eight joints, by joint index.
    pub fn joints(&self) -> &[Joint; JOINT_COUNT] {
        &self.joints
    }

    /// Joint `index` (0–7). Panics if `index >= JOINT_COUNT`.
    pub fn joint(&self, index: usize) -> &Joint {
        &self.joints[index]
    }

    /// The limits of every joint, by joint index.
    pub fn limits(&self) -> [JointLimits; JOINT_COUNT] {
        self.joints.map(|j| j.limits)
    }

    /// The kinematic and dynamic model of one arm.
    pub fn arm(&self, arm: Arm) -> &ArmModel {
        &self.arms[arm.index()]
    }

    /// Gravitational acceleration (m/s²).
    pub fn gravity(&self) -> f64 {
        self.spec.gravity
    }

    /// The robot-wide zero configuration clamped into the limits (both arms hanging).
    pub fn rest_configuration(&self) -> [f64; JOINT_COUNT] {
        self.joints.map(|j| j.limits.rest_position())
    }
}

impl RobotModel {
    /// Hand positions of both arms for the robot-wide configuration `q`, by [`Arm::index`].
    pub fn hand_positions(&self, q: &[f64; JOINT_COUNT]) -> [Point3<f64>; 2] {
        Arm::ALL.map(|arm| self.arm(arm).hand_position(&arm.joints_of(q)))
    }
}

fn validate(spec: &RobotSpec) -> Result<(), ModelError> {
    let invalid = |key: String, reason| Err(ModelError::Invalid { key, reason });
    let positive = |key: &str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            invalid(key.to_owned(), "must be finite and > 0")
        }
    };
    let non_negative = |key: &str, x: f64| {
        if x.is_finite() && x >= 0.0 {
            Ok(())
        } else {
            invalid(key.to_owned(), "must be finite and >= 0")
        }
    };
    let finite = |key: &str, xs: &[f64]| {
        if xs.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            invalid(key.to_owned(), "must be finite")
        }
    };

    non_negative("gravity", spec.gravity)?;
    positive("links.upper_arm", spec.links.upper_arm)?;
    positive("links.forearm", spec.links.forearm)?;
    for arm in Arm::ALL {
        let a = spec.arms.get(arm);
        let p = format!("arms.{}", arm.name());
        finite(&format!("{p}.shoulder_offset"), &a.shoulder_offset)?;
        finite(&format!("{p}.workspace.center"), &a.workspace.center)?;
        positive(&format!("{p}.workspace.width"), a.workspace.width)?;
        positive(&format!("{p}.workspace.height"), a.workspace.height)?;
    }
    for kind in JointKind::ALL {
        let j = spec.joints.get(kind);
        let p = format!("joints.{}", kind.name());
        let key = |k: &str| format!("{p}.{k}");
        finite(&key("position_min"), &[j.position_min])?;
        finite(&key("position_max"), &[j.position_max])?;
        if j.position_min >= j.position_max {
            return invalid(key("position_min"), "must be < position_max");
        }
        positive(&key("velocity_max"), j.velocity_max)?;
        positive(&key("acceleration_max"), j.acceleration_max)?;
        positive(&key("torque_max"), j.torque_max)?;
        non_negative(&key("link.mass"), j.link.mass)?;
        finite(&key("link.center_of_mass"), &j.link.center_of_mass)?;
        let s = &j.servo;
        non_negative(&key("servo.rotor_inertia"), s.rotor_inertia)?;
        positive(&key("servo.gear_ratio"), s.gear_ratio)?;
        non_negative(&key("servo.viscous_friction"), s.viscous_friction)?;
        non_negative(&key("servo.coulomb_friction"), s.coulomb_friction)?;
        non_negative(&key("servo.kp"), s.kp)?;
        non_negative(&key("servo.ki"), s.ki)?;
        non_negative(&key("servo.kd"), s.kd)?;
        non_negative(&key("servo.integral_limit"), s.integral_limit)?;
    }
    Ok(())
}
