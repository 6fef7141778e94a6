//! The HOAP-2 joint table's vocabulary: the arms, the joints of an arm in order, their limits,
//! links and servo parameters, and the index of each joint in a robot-wide configuration.

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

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

/// Link lengths, the same for both arms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkLengths {
    /// Shoulder centre to elbow axis (m).
    pub upper_arm: f64,
    /// Elbow axis to the hand's reference point (m).
    pub forearm: f64,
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
