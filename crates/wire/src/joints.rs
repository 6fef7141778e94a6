//! [`JointTargets`] (daemon → joint server) and [`JointState`] (joint server → daemon).
//!
//! Joint order, both arms: right shoulder pitch, right shoulder roll, right upper-arm yaw, right
//! elbow, then the same four for the left arm. The wire checks that values are finite; joint
//! limits are the robot model's business, not the protocol's.

use crate::JOINTS;
use crate::check;
use crate::codec::{RawJointState, RawJointTargets};
use crate::error::{Field, ValueError};
use crate::flags::{FaultFlags, StatusFlags};

/// `JointTargets.flags` bit: the velocities are present.
const HAS_VELOCITIES: u32 = 1;

/// The joint positions the robot should reach next, sent at the control rate (100 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTargets {
    /// Increments by one per target, starting at 1; [`JointState::last_target`] echoes it.
    pub sequence: u64,
    /// The sender's clock for the instant the positions are meant for, in nanoseconds.
    pub time_ns: u64,
    /// Target joint angles in rad; finite.
    pub positions: [f64; JOINTS],
    /// Target joint velocities in rad/s for velocity feed-forward, if the sender has them;
    /// finite.
    pub velocities: Option<[f64; JOINTS]>,
}

impl JointTargets {
    /// Checks that every value is finite.
    pub fn validate(&self) -> Result<(), ValueError> {
        check::finite_all("positions", &self.positions)?;
        match &self.velocities {
            Some(v) => check::finite_all("velocities", v),
            None => Ok(()),
        }
    }

    pub(crate) fn to_raw(self) -> RawJointTargets {
        RawJointTargets {
            flags: if self.velocities.is_some() {
                HAS_VELOCITIES
            } else {
                0
            },
            sequence: self.sequence,
            time_ns: self.time_ns,
            positions: self.positions,
            velocities: self.velocities.unwrap_or([0.0; JOINTS]),
        }
    }

    pub(crate) fn from_raw(raw: RawJointTargets) -> Result<Self, ValueError> {
        let stray = raw.flags & !HAS_VELOCITIES;
        if stray != 0 {
            return Err(ValueError::UndefinedBits {
                field: Field::new("flags"),
                bits: stray,
            });
        }
        let velocities = if raw.flags & HAS_VELOCITIES != 0 {
            Some(raw.velocities)
        } else {
            check::zero_from("velocities", &raw.velocities, 0)?;
            None
        };
        Ok(Self {
            sequence: raw.sequence,
            time_ns: raw.time_ns,
            positions: raw.positions,
            velocities,
        })
    }
}

/// What the robot is doing: measured joint state and the server's status, sent at 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Increments by one per report, starting at 1.
    pub sequence: u64,
    /// The sequence of the last [`JointTargets`] the server applied; 0 before the first.
    pub last_target: u64,
    /// The server's clock when it measured the state, in nanoseconds.
    pub time_ns: u64,
    /// Joint angles in rad; finite.
    pub positions: [f64; JOINTS],
    /// Joint velocities in rad/s; finite.
    pub velocities: [f64; JOINTS],
    /// Joint torques applied by the motors in N·m; finite.
    pub torques: [f64; JOINTS],
    /// What the server is doing now.
    pub status: StatusFlags,
    /// Latched faults, until a `ResetFault` command.
    pub faults: FaultFlags,
}

impl JointState {
    /// Checks that every value is finite.
    pub fn validate(&self) -> Result<(), ValueError> {
        check::finite_all("positions", &self.positions)?;
        check::finite_all("velocities", &self.velocities)?;
        check::finite_all("torques", &self.torques)
    }

    pub(crate) fn to_raw(self) -> RawJointState {
        RawJointState {
            status: self.status.bits(),
            sequence: self.sequence,
            last_target: self.last_target,
            time_ns: self.time_ns,
            positions: self.positions,
            velocities: self.velocities,
            torques: self.torques,
            faults: self.faults.bits(),
        }
    }

    pub(crate) fn from_raw(raw: RawJointState) -> Result<Self, ValueError> {
        let status = StatusFlags::from_bits(raw.status).ok_or(ValueError::UndefinedBits {
            field: Field::new("status"),
            bits: raw.status & !StatusFlags::ALL.bits(),
        })?;
        let faults = FaultFlags::from_bits(raw.faults).ok_or(ValueError::UndefinedBits {
            field: Field::new("faults"),
            bits: raw.faults & !FaultFlags::ALL.bits(),
        })?;
        Ok(Self {
            sequence: raw.sequence,
            last_target: raw.last_target,
            time_ns: raw.time_ns,
            positions: raw.positions,
            velocities: raw.velocities,
            torques: raw.torques,
            status,
            faults,
        })
    }
}
