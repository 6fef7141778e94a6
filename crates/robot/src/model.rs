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

use nalgebra::{Point3, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::kinematics::{ArmModel, WorkspacePlane};

/// Joints in one arm.
pub const JOINTS_PER_ARM: usize = 4;

/// Joints in the robot model: two arms of [`JOINTS_PER_ARM`].
pub const JOINT_COUNT: usize = 2 * JOINTS_PER_ARM;

/// The name of each joint, by joint index.
pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "right_shoulder_pitch",
    "right_shoulder_roll",
    "right_upper_arm_yaw",
    "right_elbow",
    "left_shoulder_pitch",
    "left_shoulder_roll",
    "left_upper_arm_yaw",
    "left_elbow",
];

/// One of the two arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arm {
    /// The right arm, joints 0–3.
    Right,
    /// The left arm, joints 4–7.
    Left,
}

impl Arm {
    /// Both arms, in joint-index order.
    pub const ALL: [Arm; 2] = [Arm::Right, Arm::Left];

    /// 0 for the right arm, 1 for the left.
    pub const fn index(self) -> usize {
        match self {
            Arm::Right => 0,
            Arm::Left => 1,
        }
    }

    /// Lower-case name, as in the TOML file.
    pub const fn name(self) -> &'static str {
        match self {
            Arm::Right => "right",
            Arm::Left => "left",
        }
    }

    /// The robot-wide index of this arm's joint `kind` (0–7).
    pub const fn joint_index(self, kind: JointKind) -> usize {
        self.index() * JOINTS_PER_ARM + kind.index()
    }

    /// This arm's four joint values out of a robot-wide vector.
    pub fn joints_of(self, q: &[f64; JOINT_COUNT]) -> Vector4<f64> {
        let o = self.index() * JOINTS_PER_ARM;
        Vector4::new(q[o], q[o + 1], q[o + 2], q[o + 3])
    }

    /// Writes this arm's four joint values into a robot-wide vector.
    pub fn set_joints(self, q: &mut [f64; JOINT_COUNT], arm_q: &Vector4<f64>) {
        let o = self.index() * JOINTS_PER_ARM;
        q[o..o + JOINTS_PER_ARM].copy_from_slice(arm_q.as_slice());
    }

    /// The sign that maps a right-arm value of joint `kind` to the mirrored left-arm value:
    /// −1 for roll and yaw on the left arm, +1 otherwise.
    pub const fn mirror_sign(self, kind: JointKind) -> f64 {
        match (self, kind) {
            (Arm::Left, JointKind::ShoulderRoll | JointKind::UpperArmYaw) => -1.0,
            _ => 1.0,
        }
    }
}

/// The four joints of an arm, proximal to distal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// J1, shoulder pitch: axis −y; positive raises the arm forwards.
    ShoulderPitch,
    /// J2, shoulder roll: axis +x after J1; positive swings the arm towards +y.
    ShoulderRoll,
    /// J3, upper-arm yaw: axis along the upper arm (+z at the zero configuration).
    UpperArmYaw,
    /// J4, elbow: axis +y after J1–J3; flexion is negative.
    Elbow,
}

impl JointKind {
    /// All four, in joint order.
    pub const ALL: [JointKind; JOINTS_PER_ARM] = [
        JointKind::ShoulderPitch,
        JointKind::ShoulderRoll,
        JointKind::UpperArmYaw,
        JointKind::Elbow,
    ];

    /// Position within the arm (0–3).
    pub const fn index(self) -> usize {
        match self {
            JointKind::ShoulderPitch => 0,
            JointKind::ShoulderRoll => 1,
            JointKind::UpperArmYaw => 2,
            JointKind::Elbow => 3,
        }
    }

    /// Name as used for the table key in the TOML file.
    pub const fn name(self) -> &'static str {
        match self {
            JointKind::ShoulderPitch => "shoulder_pitch",
            JointKind::ShoulderRoll => "shoulder_roll",
            JointKind::UpperArmYaw => "upper_arm_yaw",
            JointKind::Elbow => "elbow",
        }
    }
}

/// The limits of one joint. Every target this crate produces respects all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest position (rad).
    pub position_min: f64,
    /// Highest position (rad).
    pub position_max: f64,
    /// Largest speed in either direction (rad/s).
    pub velocity_max: f64,
    /// Largest acceleration magnitude of a commanded trajectory (rad/s²).
    pub acceleration_max: f64,
    /// Largest torque magnitude the servo may apply (N·m).
    pub torque_max: f64,
}

impl JointLimits {
    /// Whether `position` lies within `[position_min, position_max]` (false for NaN).
    pub fn contains(&self, position: f64) -> bool {
        position >= self.position_min && position <= self.position_max
    }

    /// The nearest position within the limits. A NaN has no nearest position; it maps to
    /// [`rest_position`](Self::rest_position).
    pub fn clamp_position(&self, position: f64) -> f64 {
        if position.is_nan() {
            self.rest_position()
        } else {
            position.clamp(self.position_min, self.position_max)
        }
    }

    /// The position within the limits nearest to zero (the hanging arm).
    pub fn rest_position(&self) -> f64 {
        0.0_f64.clamp(self.position_min, self.position_max)
    }

    /// The distance `v² / (2 a_max)` a joint moving at `velocity` needs to stop at the
    /// acceleration limit (rad).
    pub fn braking_distance(&self, velocity: f64) -> f64 {
        velocity * velocity / (2.0 * self.acceleration_max)
    }

    /// These limits for the mirrored joint when `sign` is −1: the range `[min, max]` becomes
    /// `[−max, −min]`. With `sign` +1 they are returned unchanged.
    pub fn mirrored(&self, sign: f64) -> Self {
        if sign < 0.0 {
            Self {
                position_min: -self.position_max,
                position_max: -self.position_min,
                ..*self
            }
        } else {
            *self
        }
    }
}

/// Servo plant and position-controller parameters of one joint, for the simulator.
///
/// All of these are estimates for a small humanoid servo (a coreless DC motor behind a
/// high-ratio gear train); Fujitsu does not publish them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// Rotor inertia on the motor side (kg·m²).
    pub rotor_inertia: f64,
    /// Gear ratio, motor turns per joint turn (dimensionless).
    pub gear_ratio: f64,
    /// Viscous friction at the joint (N·m·s/rad).
    pub viscous_friction: f64,
    /// Coulomb (dry) friction magnitude at the joint (N·m).
    pub coulomb_friction: f64,
    /// Proportional gain (N·m/rad).
    pub kp: f64,
    /// Integral gain (N·m/(rad·s)).
    pub ki: f64,
    /// Derivative gain on the velocity error (N·m·s/rad).
    pub kd: f64,
    /// Largest magnitude of the integral term's torque, for anti-windup (N·m).
    pub integral_limit: f64,
}

impl ServoParams {
    /// The rotor inertia seen at the joint, `rotor_inertia · gear_ratio²` (kg·m²).
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }
}

/// The link a joint moves, modelled as a point mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the joint's own frame (m): the frame of the crate documentation rotated
    /// by this joint and the ones before it, with its origin at the shoulder centre for J1–J3
    /// and at the elbow for J4. The arm points along −z of this frame.
    pub center_of_mass: [f64; 3],
}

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

/// Link lengths, the same for both arms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkLengths {
    /// Shoulder centre to elbow axis (m).
    pub upper_arm: f64,
    /// Elbow axis to the hand's reference point (m).
    pub forearm: f64,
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

/// A joint of the model, after mirroring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// The arm it belongs to.
    pub arm: Arm,
    /// Which of the arm's joints it is.
    pub kind: JointKind,
    /// Its limits (mirrored for the left arm's roll and yaw).
    pub limits: JointLimits,
    /// The link it moves (centre of mass mirrored for the left arm).
    pub link: LinkParams,
    /// Its servo.
    pub servo: ServoParams,
}

impl Joint {
    /// Robot-wide index (0–7).
    pub fn index(&self) -> usize {
        self.arm.joint_index(self.kind)
    }

    /// Name, e.g. `"left_elbow"`.
    pub fn name(&self) -> &'static str {
        JOINT_NAMES[self.index()]
    }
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
