//! Joint-limit checks and the target shaper that owns the invariant "no target beyond a joint's
//! position, velocity or acceleration limit".
//!
//! # Checks
//!
//! [`RobotModel::within_limits`], [`RobotModel::clamp_to_limits`] and [`RobotModel::clamp_step`]
//! are the pure checks behind the simulator's rule that a target beyond a position limit, or one
//! implying a speed beyond the velocity limit, is clamped and counted, never followed.
//!
//! # Shaping
//!
//! [`JointShaper`] turns any stream of desired positions into a command trajectory that a servo
//! can follow. With period `dt`, limits `[lo, hi]`, `v_max`, `a_max`, and the previous command
//! `(p, v)`, each step chooses a new velocity `v'` and position `p' = p + v'·dt`, so the velocity a
//! command reports is exactly the one its positions imply (up to rounding). The constraints are
//!
//! ```text
//! |v'| ≤ v_max                                   velocity limit
//! |v' − v| ≤ a_max·dt                            acceleration limit
//! lo ≤ p' + v'|v'| / (2 a_max) ≤ hi              can still stop before either limit
//! ```
//!
//! The last one is the braking-distance rule: from every command, braking at `a_max` stops the
//! joint within the position limits (the continuous braking distance `v²/(2 a_max)` bounds the
//! discrete one). Writing `φ(d) = 2d / (dt + √(dt² + 2|d|/a_max))` for the velocity `v'` at which
//! `v'·dt + v'|v'|/(2 a_max) = d`, it reads `φ(lo − p) ≤ v' ≤ φ(hi − p)`.
//!
//! **The set is never empty.** If the previous command satisfied the three constraints, then so
//! does the full brake `v' = v − a_max·dt` (if `v > a_max·dt`: `p' + v'²/(2 a_max) =
//! p + v²/(2 a_max) − a_max·dt²/2 ≤ hi`; otherwise `v' = 0` is in the window), and likewise
//! towards `lo`. Every command the shaper emits satisfies them, so by induction the shaper never
//! needs more than `a_max` to stay within the position limits.
//!
//! **Choice within the set.** The shaper aims at `v_goal = v_d + φ(x_d − v_d·dt − p)`: the desired
//! velocity `v_d` (0 when not given) plus the fastest approach to the desired position `x_d`
//! that can still stop there, relative to a target moving at `v_d`. Then `v' = clamp(v_goal,
//! window)`. From rest with a constant `x_d`, the command approaches `x_d` monotonically, reaching
//! it without overshoot (it accelerates at `a_max`, cruises at `v_max`, and brakes on the curve
//! `p + v²/(2 a_max) = x_d`); a moving `x_d` with its `v_d` is tracked without lag.
//!
//! **Bad input.** A desired position that is NaN or ±∞ means "hold": the joint brakes at `a_max`
//! to rest. A desired position beyond a limit is replaced by the limit. A non-finite desired
//! velocity counts as 0. A previous command that breaks the constraints (only possible when the
//! caller supplies it, e.g. from a measured state) is first projected: position clamped, speed
//! clamped to `v_max`, NaN velocity taken as 0; if braking in time is then impossible within
//! `a_max`, the shaper keeps the position limits and the velocity limit and brakes harder than
//! `a_max` (position before velocity before acceleration).

use crate::joints::{JOINT_COUNT, JointLimits};
use crate::model::RobotModel;

/// A set of joints, by joint index: bit `i` is joint `i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct JointMask(u8);

impl JointMask {
    /// No joint.
    pub const EMPTY: JointMask = JointMask(0);

    /// The mask with the given bits.
    pub const fn from_bits(bits: u8) -> Self {
        Self(bits)
    }

    /// Bit `i` is joint `i`.
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Whether joint `index` is in the set.
    pub const fn contains(self, index: usize) -> bool {
        index < JOINT_COUNT && self.0 & (1 << index) != 0
    }

    /// Adds joint `index` (ignored if `index >= JOINT_COUNT`).
    pub fn insert(&mut self, index: usize) {
        if index < JOINT_COUNT {
            self.0 |= 1 << index;
        }
    }

    /// How many joints are in the set.
    pub const fn count(self) -> u32 {
        self.0.count_ones()
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The joints in the set, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..JOINT_COUNT).filter(move |&i| self.contains(i))
    }

    /// Joints in either set.
    pub const fn union(self, other: JointMask) -> JointMask {
        JointMask(self.0 | other.0)
    }
}

/// What [`RobotModel::clamp_step`] changed, per joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepClamp {
    /// Joints whose target was NaN or infinite, replaced by the previous target (hold).
    pub non_finite: JointMask,
    /// Joints whose target was beyond a position limit, moved onto the limit.
    pub position: JointMask,
    /// Joints whose target implied a speed beyond the velocity limit, moved closer.
    pub velocity: JointMask,
}

impl StepClamp {
    /// Joints changed for any reason.
    pub fn changed(&self) -> JointMask {
        self.non_finite.union(self.position).union(self.velocity)
    }
}

impl RobotModel {
    /// Whether every joint of `q` is within its position limits (false if any is NaN).
    pub fn within_limits(&self, q: &[f64; JOINT_COUNT]) -> bool {
        self.limit_violations(q).is_empty()
    }

    /// The joints of `q` outside their position limits, NaN included.
    pub fn limit_violations(&self, q: &[f64; JOINT_COUNT]) -> JointMask {
        let mut mask = JointMask::EMPTY;
        for (i, joint) in self.joints().iter().enumerate() {
            if !joint.limits.contains(q[i]) {
                mask.insert(i);
            }
        }
        mask
    }

    /// Clamps each joint of `q` into its position limits and returns the joints it changed. A NaN
    /// joint has no nearest limit and becomes [`JointLimits::rest_position`]; a caller that can
    /// hold the previous target instead should use [`clamp_step`](Self::clamp_step).
    pub fn clamp_to_limits(&self, q: &mut [f64; JOINT_COUNT]) -> JointMask {
        let mut mask = JointMask::EMPTY;
        for (i, joint) in self.joints().iter().enumerate() {
            if !joint.limits.contains(q[i]) {
                q[i] = joint.limits.clamp_position(q[i]);
                mask.insert(i);
            }
        }
        mask
    }

    /// Makes `target` a safe successor of `previous`, `dt` seconds later: a non-finite joint
    /// holds `previous`; then each joint is clamped into its position limits, then into
    /// `previous ± velocity_max·dt`. `previous` is itself first clamped into the limits. A `dt`
    /// that is not finite and positive allows no motion.
    pub fn clamp_step(
        &self,
        previous: &[f64; JOINT_COUNT],
        target: &mut [f64; JOINT_COUNT],
        dt: f64,
    ) -> StepClamp {
        let mut report = StepClamp::default();
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        for (i, joint) in self.joints().iter().enumerate() {
            let limits = &joint.limits;
            let prev = limits.clamp_position(previous[i]);
            let mut x = target[i];
            if !x.is_finite() {
                x = prev;
                report.non_finite.insert(i);
            }
            if !limits.contains(x) {
                x = limits.clamp_position(x);
                report.position.insert(i);
            }
            let reach = limits.velocity_max * dt;
            if (x - prev).abs() > reach {
                x = x.clamp(prev - reach, prev + reach);
                report.velocity.insert(i);
            }
            target[i] = x;
        }
        report
    }
}

/// A commanded joint state: the position to be at after a step and the velocity over the step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointCommand {
    /// Position (rad).
    pub position: f64,
    /// Velocity (rad/s): the position change of the step that led here, divided by the period.
    pub velocity: f64,
}

impl JointCommand {
    /// At rest at `position`.
    pub const fn at_rest(position: f64) -> Self {
        Self {
            position,
            velocity: 0.0,
        }
    }
}

/// Why a shaper could not be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ShaperError {
    /// The period is not finite and positive.
    #[error("target shaper: the period must be finite and > 0 s, got {0}")]
    InvalidPeriod(f64),
    /// The limits cannot be met: what is wrong with them.
    #[error("target shaper: {0}")]
    InvalidLimits(&'static str),
}

/// The limit-respecting second-order filter of one joint at a fixed period (see the module
/// documentation for the constraints and their proof). Stateless: the caller passes the previous
/// command; [`TargetShaper`] keeps it for all eight joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointShaper {
    limits: JointLimits,
    dt: f64,
}

impl JointShaper {
    /// A shaper for `limits` stepping every `dt` seconds.
    pub fn new(limits: JointLimits, dt: f64) -> Result<Self, ShaperError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ShaperError::InvalidPeriod(dt));
        }
        let l = &limits;
        if !(l.position_min.is_finite()
            && l.position_max.is_finite()
            && l.position_min < l.position_max)
        {
            return Err(ShaperError::InvalidLimits(
                "position limits must be finite with min < max",
            ));
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(l.velocity_max) && positive(l.acceleration_max)) {
            return Err(ShaperError::InvalidLimits(
                "velocity and acceleration limits must be finite and > 0",
            ));
        }
        Ok(Self { limits, dt })
    }

    /// The limits it enforces.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The period (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// `φ(d)`: the velocity `v` with `v·dt + v|v|/(2 a_max) = d`, the fastest one-step velocity
    /// towards a point at signed distance `d` from which braking at `a_max` still stops there.
    fn braking_velocity(&self, d: f64) -> f64 {
        let dt = self.dt;
        2.0 * d / (dt + (dt * dt + 2.0 * d.abs() / self.limits.acceleration_max).sqrt())
    }

    /// Whether `command` satisfies all three constraints: within the position limits, within the
    /// velocity limit, and able to stop before either position limit at `a_max`.
    pub fn is_admissible(&self, command: JointCommand) -> bool {
        let l = &self.limits;
        let JointCommand {
            position: p,
            velocity: v,
        } = command;
        let stop = p + v * v.abs() / (2.0 * l.acceleration_max);
        l.contains(p)
            && v.abs() <= l.velocity_max
            && stop >= l.position_min
            && stop <= l.position_max
    }

    /// The next command after `previous`, heading for `desired_position` (NaN or ±∞: hold) with
    /// `desired_velocity` (NaN or ±∞: 0) at the end of the step.
    pub fn step(
        &self,
        previous: JointCommand,
        desired_position: f64,
        desired_velocity: f64,
    ) -> JointCommand {
        let JointLimits {
            position_min: lo,
            position_max: hi,
            velocity_max: v_max,
            acceleration_max: a_max,
            ..
        } = self.limits;
        let dt = self.dt;

        let p = if previous.position.is_finite() {
            previous.position.clamp(lo, hi)
        } else if desired_position.is_finite() {
            desired_position.clamp(lo, hi)
        } else {
            self.limits.rest_position()
        };
        let v = if previous.velocity.is_finite() {
            previous.velocity.clamp(-v_max, v_max)
        } else {
            0.0
        };

        let v_goal = if desired_position.is_finite() {
            let x = desired_position.clamp(lo, hi);
            let v_d = if desired_velocity.is_finite() {
                desired_velocity.clamp(-v_max, v_max)
            } else {
                0.0
            };
            v_d + self.braking_velocity(x - v_d * dt - p)
        } else {
            0.0
        };

        // φ(lo − p) ≤ 0 ≤ φ(hi − p) because lo ≤ p ≤ hi, so this window always holds 0.
        let safe_lo = self.braking_velocity(lo - p).max(-v_max);
        let safe_hi = self.braking_velocity(hi - p).min(v_max);
        let lower = (v - a_max * dt).max(safe_lo);
        let upper = (v + a_max * dt).min(safe_hi);
        let velocity = if lower <= upper {
            v_goal.clamp(lower, upper)
        } else {
            // Only reachable from a previous command that was not admissible: keep the position
            // and velocity limits, and change the velocity as little as they allow.
            v.clamp(safe_lo, safe_hi)
        };
        // The clamp only ever removes rounding: φ keeps p + v'·dt within [lo, hi].
        let position = (p + velocity * dt).clamp(lo, hi);
        JointCommand { position, velocity }
    }

    /// The next command after `previous` when there is nothing to follow: brake at `a_max` to
    /// rest, within the limits.
    pub fn hold(&self, previous: JointCommand) -> JointCommand {
        self.step(previous, f64::NAN, 0.0)
    }
}

/// The [`JointShaper`]s of all eight joints with their last commands: the stage every joint
/// target passes through before it leaves the daemon.
///
/// [`step`](Self::step) treats each desired position as a point to come to rest at; following a
/// moving target that way lags it by about `v²/(2 a_max) + v·dt`. For a stream of targets (the
/// learner's output), pass the stream's velocity to [`step_tracking`](Self::step_tracking),
/// which follows it without lag wherever the limits allow.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetShaper {
    shapers: [JointShaper; JOINT_COUNT],
    commands: [JointCommand; JOINT_COUNT],
}

impl TargetShaper {
    /// A shaper for `model`'s limits at period `dt`, at rest at `positions` (each clamped into
    /// its limits; NaN becomes the rest position).
    pub fn new(
        model: &RobotModel,
        dt: f64,
        positions: &[f64; JOINT_COUNT],
    ) -> Result<Self, ShaperError> {
        let limits = model.limits();
        for l in limits {
            JointShaper::new(l, dt)?;
        }
        let mut this = Self {
            shapers: limits.map(|limits| JointShaper { limits, dt }),
            commands: [JointCommand::default(); JOINT_COUNT],
        };
        this.reset(positions, &[0.0; JOINT_COUNT]);
        Ok(this)
    }

    /// Restarts from a known state, e.g. the measured one after a fault: positions are clamped
    /// into the limits (NaN becomes the rest position), velocities to `±velocity_max` (NaN
    /// becomes 0). If such a state cannot stop before a limit at `a_max`, the next steps brake
    /// harder than `a_max` rather than pass the limit.
    pub fn reset(&mut self, positions: &[f64; JOINT_COUNT], velocities: &[f64; JOINT_COUNT]) {
        for (i, (s, c)) in self.shapers.iter().zip(&mut self.commands).enumerate() {
            let l = s.limits();
            let v = if velocities[i].is_finite() {
                velocities[i].clamp(-l.velocity_max, l.velocity_max)
            } else {
                0.0
            };
            *c = JointCommand {
                position: l.clamp_position(positions[i]),
                velocity: v,
            };
        }
    }

    /// One period towards `desired` positions (NaN or ±∞ on a joint: hold that joint); returns
    /// the commanded positions.
    pub fn step(&mut self, desired: &[f64; JOINT_COUNT]) -> [f64; JOINT_COUNT] {
        self.step_tracking(desired, &[0.0; JOINT_COUNT])
    }

    /// One period towards `desired` positions moving at `desired_velocity`; returns the commanded
    /// positions. Giving the velocity removes the lag of [`step`](Self::step) on a moving target.
    pub fn step_tracking(
        &mut self,
        desired: &[f64; JOINT_COUNT],
        desired_velocity: &[f64; JOINT_COUNT],
    ) -> [f64; JOINT_COUNT] {
        for (i, (s, c)) in self.shapers.iter().zip(&mut self.commands).enumerate() {
            *c = s.step(*c, desired[i], desired_velocity[i]);
        }
        self.positions()
    }

    /// One period braking every joint to rest; returns the commanded positions.
    pub fn hold(&mut self) -> [f64; JOINT_COUNT] {
        self.step(&[f64::NAN; JOINT_COUNT])
    }

    /// The last commands, by joint index.
    pub fn commands(&self) -> &[JointCommand; JOINT_COUNT] {
        &self.commands
    }

    /// The last commanded positions (rad).
    pub fn positions(&self) -> [f64; JOINT_COUNT] {
        self.commands.map(|c| c.position)
    }

    /// The last commanded velocities (rad/s).
    pub fn velocities(&self) -> [f64; JOINT_COUNT] {
        self.commands.map(|c| c.velocity)
    }

    /// The per-joint shapers, by joint index.
    pub fn shapers(&self) -> &[JointShaper; JOINT_COUNT] {
        &self.shapers
    }
}
