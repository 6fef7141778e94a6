//! What `rhythm ctl status` reports: the loop's timing histograms, the datagram counters of every
//! port, the core's state, and the JSON they are printed as (at most one reply text, 1400 bytes).

use rhythm_wire::{DecodeError, ErrorCategory, FaultFlags, StatusFlags};
use serde::{Deserialize, Serialize};

use rhythm_io::nullable;

use crate::controller::CoreStatus;
use rhythm_histogram::{Histogram, Percentiles};

/// Counts of one UDP port's datagrams.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PortCounters {
    /// Datagrams received.
    pub received: u64,
    /// Decoded and taken.
    pub accepted: u64,
    /// Refused: not a well-formed rhythm datagram of the expected kind.
    pub framing: u64,
    /// Refused: another protocol version.
    pub version: u64,
    /// Refused: missing or bad signature.
    pub auth: u64,
    /// Refused: a value out of range.
    pub value: u64,
    /// Refused: from a sender that is not allowed.
    pub foreign: u64,
    /// Refused: a replayed control counter.
    pub replayed: u64,
    /// Datagrams sent from this port.
    pub sent: u64,
    /// Sends that failed (the socket's buffer was full, or the peer unreachable).
    pub send_errors: u64,
}

impl PortCounters {
    /// Counts a decode error by its class.
    pub fn refuse(&mut self, e: &DecodeError) {
        match e.category() {
            ErrorCategory::Framing => self.framing += 1,
            ErrorCategory::Version => self.version += 1,
            ErrorCategory::Auth => self.auth += 1,
            ErrorCategory::Value => self.value += 1,
        }
    }

    /// Datagrams refused for any reason.
    pub fn refused(&self) -> u64 {
        [
            self.version,
            self.auth,
            self.value,
            self.foreign,
            self.replayed,
        ]
        .into_iter()
        .fold(self.framing, u64::saturating_add)
    }
}

/// The loop's timing: histograms of period, lateness and execution time, overruns, missed ticks.
#[derive(Debug, Clone, Default)]
pub struct LoopStats {
    /// Wake-ups.
    pub ticks: u64,
    /// Wake-ups that found later deadlines already passed.
    pub overruns: u64,
    /// Deadlines skipped.
    pub missed: u64,
    /// The nominal period (ns).
    pub nominal_ns: u64,
    /// |time between wake-ups − the nominal period| (ns).
    pub period_error: Histogram,
    /// Wake-up after the deadline (ns).
    pub lateness: Histogram,
    /// Wall time of a tick's work (ns).
    pub exec: Histogram,
    /// CPU time of a tick's work (ns).
    pub exec_cpu: Histogram,
}

impl LoopStats {
    /// Empty statistics of a loop with period `nominal_ns`.
    pub fn new(nominal_ns: u64) -> Self {
        Self {
            nominal_ns,
            ..Self::default()
        }
    }

    /// Records a wake-up; never allocates.
    pub fn wake(&mut self, wake: &crate::schedule::Wake) {
        self.ticks += 1;
        if wake.missed > 0 {
            self.overruns += 1;
            self.missed += wake.missed;
        }
        if wake.period > 0 {
            self.period_error
                .record(wake.period.abs_diff(self.nominal_ns));
        }
        self.lateness.record(wake.lateness);
    }

    /// Records a tick's work; never allocates.
    pub fn work(&mut self, wall_ns: u64, cpu_ns: u64) {
        self.exec.record(wall_ns);
        self.exec_cpu.record(cpu_ns);
    }

    /// The figures, for status.
    pub fn summary(&self) -> LoopSummary {
        LoopSummary {
            ticks: self.ticks,
            overruns: self.overruns,
            missed: self.missed,
            period_error: self.period_error.percentiles(),
            lateness: self.lateness.percentiles(),
            exec: self.exec.percentiles(),
            exec_cpu: self.exec_cpu.percentiles(),
        }
    }
}

/// [`LoopStats`] reduced to percentiles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopSummary {
    /// Wake-ups.
    pub ticks: u64,
    /// Overruns.
    pub overruns: u64,
    /// Missed ticks.
    pub missed: u64,
    /// |Period − nominal| (ns).
    pub period_error: Percentiles,
    /// Lateness (ns).
    pub lateness: Percentiles,
    /// Execution wall time (ns).
    pub exec: Percentiles,
    /// Execution CPU time (ns).
    pub exec_cpu: Percentiles,
}

/// Everything the loop reports for status; a plain value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopReport {
    /// The core's state.
    pub core: CoreStatus,
    /// Timing.
    pub timing: LoopSummary,
    /// Input port.
    pub input: PortCounters,
    /// Joint-state port (also sends the targets).
    pub robot: PortCounters,
    /// Ticks offered to the recorder and dropped because its queue was full.
    pub record_sent: u64,
    /// Dropped ticks.
    pub record_dropped: u64,
    /// The side link to a bridge (the ROS 2 node), when there is one.
    pub tap: Option<crate::tap::TapCounters>,
    /// Whether the loop runs SCHED_FIFO.
    pub fifo: bool,
    /// Time since the loop started (ns).
    pub uptime_ns: u64,
}

/// The names of the robot's status bits that are set (an undefined bit by its number).
pub fn status_names(bits: u32) -> Vec<String> {
    names(
        bits,
        &[
            (StatusFlags::HOLDING.bits(), "HOLDING"),
            (StatusFlags::EXTRAPOLATING.bits(), "EXTRAPOLATING"),
            (StatusFlags::LIMIT_CLAMPED.bits(), "LIMIT_CLAMPED"),
            (StatusFlags::TORQUE_SATURATED.bits(), "TORQUE_SATURATED"),
            (StatusFlags::PUSH_ACTIVE.bits(), "PUSH_ACTIVE"),
            (StatusFlags::AWAITING_TARGET.bits(), "AWAITING_TARGET"),
        ],
    )
}

/// The names of the robot's latched faults that are set (an undefined bit by its number).
pub fn fault_names(bits: u32) -> Vec<String> {
    names(
        bits,
        &[
            (FaultFlags::WATCHDOG.bits(), "WATCHDOG"),
            (FaultFlags::HARD_STOP.bits(), "HARD_STOP"),
            (FaultFlags::CLOCK_SLIP.bits(), "CLOCK_SLIP"),
        ],
    )
}

fn names(bits: u32, table: &[(u32, &str)]) -> Vec<String> {
    (0..32)
        .map(|b| 1u32 << b)
        .filter(|bit| bits & bit != 0)
        .map(|bit| match table.iter().find(|(b, _)| *b == bit) {
            Some((_, name)) => (*name).to_owned(),
            None => format!("bit{}", bit.trailing_zeros()),
        })
        .collect()
}

/// What a reply adds while the robot reports latched faults: the arm does not follow, and how
/// to clear them. Empty without a fault.
pub fn fault_note(bits: u32) -> String {
    if bits == 0 {
        return String::new();
    }
    format!(
        "; but the robot reports a latched fault ({}): it ignores the targets and the arm does \
         not move until it is cleared with `rhythm ctl reset-fault`",
        fault_names(bits).join(", ")
    )
}

/// A number rounded to `digits` decimals; NaN (shown as `null`) when it is not finite.
fn round(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits);
    (x * scale).round() / scale
}

/// A number to 4 significant digits; NaN (shown as `null`) when it is not finite.
fn significant(x: f64) -> f64 {
    format!("{x:.3e}").parse::<f64>().unwrap_or(f64::NAN)
}

/// Nanoseconds as milliseconds to 0.1 ms.
fn ms(ns: Option<u64>) -> Option<f64> {
    ns.map(|ns| round(ns as f64 / 1e6, 1))
}

/// The status of the daemon as `rhythm ctl status --json` prints it: the JSON text on the control
/// socket is this struct, and every reader deserialises it. Counters that are zero are left
/// out of the text; sections are left out (`None`) when the text would not fit one reply, and
/// `truncated` says so.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// The mode (`wire::Mode`'s word).
    pub mode: String,
    /// Whether a primitive is learned.
    pub learned: bool,
    /// Each clock's frequency (rad/s).
    #[serde(with = "nullable::seq")]
    pub omega: Vec<f64>,
    /// Whether each clock is locked.
    pub locked: Vec<bool>,
    /// Each DOF's learning error.
    #[serde(with = "nullable::seq")]
    pub learning_error: Vec<f64>,
    /// Why the learner does or does not consider the movement learned.
    pub verdict: String,
    /// Each DOF's goal (the movement's centre).
    #[serde(with = "nullable::seq")]
    pub g: Vec<f64>,
    /// Each DOF's amplitude.
    #[serde(with = "nullable::seq")]
    pub r: Vec<f64>,
    /// Each DOF's range as [value at −1, value at +1] to 4 significant digits; `None` while
    /// a learned range settles.
    #[serde(with = "nullable::ranges")]
    pub range: Vec<Option<[f64; 2]>>,
    /// Whether the demonstration is present (the input's presence word).
    pub demo: String,
    /// Age of the newest input sample (ms).
    pub input_age_ms: Option<f64>,
    /// The robot link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotStatus>,
    /// The loop's timing.
    #[serde(rename = "loop")]
    pub timing: LoopStatus,
    /// The learner's counters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learner: Option<LearnerStatus>,
    /// The targets sent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub targets: Option<TargetStatus>,
    /// How closely the robot follows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackingStatus>,
    /// The input's counters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<InputStatus>,
    /// Each port's datagram counts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ports: Option<PortsStatus>,
    /// The recorder's queue.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<RecordStatus>,
    /// Checkpoints written.
    pub checkpoints: u64,
    /// The side link to a bridge (the ROS 2 node), when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros2: Option<Ros2Status>,
    /// Whether sections were left out to fit one reply.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub truncated: bool,
}

/// The robot link in [`Status`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotStatus {
    /// The link's state word (`up`, `waiting`, ...).
    pub link: String,
    /// Age of the newest joint state (ms).
    pub age_ms: Option<f64>,
    /// The robot's status bits that are set, by name.
    pub status: Vec<String>,
    /// The robot's latched faults, by name.
    pub faults: Vec<String>,
}

/// Percentiles of a duration in whole µs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Micros {
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest.
    pub max: u64,
}

impl From<&Percentiles> for Micros {
    fn from(p: &Percentiles) -> Self {
        let f = |ns: u64| ns.saturating_add(500) / 1000;
        Self {
            p50: f(p.p50),
            p90: f(p.p90),
            p99: f(p.p99),
            p999: f(p.p999),
            max: f(p.max),
        }
    }
}

impl Micros {
    /// p50, p90, p99, p99.9 and max, in that order.
    pub fn five(&self) -> [u64; 5] {
        [self.p50, self.p90, self.p99, self.p999, self.max]
    }
}

/// The loop's timing in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LoopStatus {
    /// Wake-ups.
    pub ticks: u64,
    /// Wake-ups that found later deadlines already passed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub overruns: u64,
    /// Deadlines skipped.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub missed: u64,
    /// Whether the loop runs SCHED_FIFO.
    pub fifo: bool,
    /// |Period − nominal|.
    pub period_err_us: Micros,
    /// Wake-up after the deadline.
    pub late_us: Micros,
    /// Wall time of a tick's work.
    pub exec_us: Micros,
    /// CPU time of a tick's work.
    pub cpu_us: Micros,
}

/// Why samples were rejected, in [`LearnerStatus`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectedStatus {
    /// Not finite.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub nan: u64,
    /// Beyond the DOF's range.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub range: u64,
    /// Refused by the learner.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub learner: u64,
}

/// The learner's counters in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LearnerStatus {
    /// Learner steps.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ticks: u64,
    /// Steps that learned.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub learned: u64,
    /// Steps run to catch up.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub catch_up: u64,
    /// Steps dropped.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dropped: u64,
    /// Samples rejected.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected: u64,
    /// Steps while a learned range settles.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub settling: u64,
    /// The rejections by class.
    pub why: RejectedStatus,
}

/// The targets in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TargetStatus {
    /// Targets sent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub sent: u64,
    /// Targets clamped to a joint's limits.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub limit_clamps: u64,
    /// Inverse kinematics that did not converge.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ik_failed: u64,
    /// Resynchronisations to the robot's position.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub resyncs: u64,
}

/// Percentiles of a tracking error, in [`TrackingStatus`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingError {
    /// Median.
    #[serde(with = "nullable")]
    pub p50: f64,
    /// 99th percentile.
    #[serde(with = "nullable")]
    pub p99: f64,
    /// Largest.
    #[serde(with = "nullable")]
    pub max: f64,
}

impl TrackingError {
    /// Percentiles in thousandths of the unit shown, to 0.01.
    fn thousandths(p: &Percentiles) -> Self {
        let f = |x: u64| round(x as f64 / 1e3, 2);
        Self {
            p50: f(p.p50),
            p99: f(p.p99),
            max: f(p.max),
        }
    }
}

/// How closely the robot follows, in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingStatus {
    /// Joint-space error (mrad).
    pub joint_mrad: TrackingError,
    /// Hand error (mm).
    pub hand_mm: TrackingError,
}

/// The input's counters in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputStatus {
    /// Ticks that held the last sample.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub held: u64,
    /// Duplicate samples.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dup: u64,
    /// Late samples.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub late: u64,
    /// Samples of an unknown device.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub unknown: u64,
    /// Restarts of the input's stream.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub restarts: u64,
    /// Datagrams from a sender that is not allowed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub foreign: u64,
}

/// One port's datagram counts in [`PortsStatus`] (`refused` is the sum of every refusal
/// class; the classes are logged).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PortStatus {
    /// Received.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rx: u64,
    /// Decoded and taken.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ok: u64,
    /// Refused.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub refused: u64,
    /// Sent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tx: u64,
    /// Sends that failed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tx_err: u64,
}

impl From<&PortCounters> for PortStatus {
    fn from(c: &PortCounters) -> Self {
        Self {
            rx: c.received,
            ok: c.accepted,
            refused: c.refused(),
            tx: c.sent,
            tx_err: c.send_errors,
        }
    }
}

/// Every port's datagram counts in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PortsStatus {
    /// The input port.
    pub input: PortStatus,
    /// The joint-state port.
    pub joint_state: PortStatus,
    /// The control port.
    pub control: PortStatus,
}

/// The recorder's queue in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordStatus {
    /// Ticks offered.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ticks: u64,
    /// Ticks dropped.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dropped: u64,
}

/// The bridge's side link in [`Status`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ros2Status {
    /// Tick records sent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ticks: u64,
    /// Tick records dropped.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dropped: u64,
    /// Samples taken.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub samples: u64,
    /// Commands (mode switches and modulations) applied.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub commands: u64,
    /// Commands the loop refused.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub commands_refused: u64,
}

/// Counters that are zero are left out of the text (and read back as zero), to keep the
/// status within one reply.
fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl Status {
    /// Whether every clock is locked (false without clocks).
    pub fn all_locked(&self) -> bool {
        !self.locked.is_empty() && self.locked.iter().all(|&l| l)
    }

    /// The robot link's word, when the section is there.
    pub fn link(&self) -> Option<&str> {
        self.robot.as_ref().map(|r| r.link.as_str())
    }

    /// Whether the robot link is up.
    pub fn link_up(&self) -> bool {
        self.link() == Some("up")
    }

    /// The JSON text, within one reply text: if it is too long, the least essential sections
    /// are left out, in this order, and `truncated` says so.
    pub fn to_text(&self) -> String {
        let mut status = self.clone();
        let mut text = status.json();
        let drops: [fn(&mut Status); 8] = [
            |s| s.ros2 = None,
            |s| s.input = None,
            |s| s.tracking = None,
            |s| s.learner = None,
            |s| s.targets = None,
            |s| s.record = None,
            |s| s.ports = None,
            |s| s.robot = None,
        ];
        for drop in drops {
            if text.len() <= rhythm_wire::TEXT_CAPACITY {
                break;
            }
            drop(&mut status);
            status.truncated = true;
            text = status.json();
        }
        text
    }

    fn json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }
}

/// The JSON text, whole (`to_text` is the one that fits a reply).
impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.json())
    }
}

impl LoopReport {
    /// The status; `control` and `checkpoints` are the I/O side's figures.
    pub fn status(&self, control: &PortCounters, checkpoints: u64) -> Status {
        let c = &self.core;
        let counters = &c.counters;
        let rounded = |xs: &[f64], digits| xs.iter().map(|&x| round(x, digits)).collect();
        Status {
            mode: c.mode.as_str().to_owned(),
            learned: c.learned,
            omega: rounded(&c.omega[..c.n_clocks], 4),
            locked: c.locked[..c.n_clocks].to_vec(),
            learning_error: rounded(&c.learning_error[..c.n_dof], 4),
            verdict: c.verdict.to_owned(),
            g: rounded(&c.g[..c.n_dof], 3),
            r: rounded(&c.r[..c.n_dof], 3),
            range: c.range[..c.n_dof]
                .iter()
                .map(|r| r.map(|(lo, hi)| [significant(lo), significant(hi)]))
                .collect(),
            demo: c.presence.as_str().to_owned(),
            input_age_ms: ms(c.input_age_ns),
            robot: Some(RobotStatus {
                link: c.link.as_str().to_owned(),
                age_ms: ms(c.joint_state_age_ns),
                status: status_names(c.robot_status),
                faults: fault_names(c.robot_faults),
            }),
            timing: LoopStatus {
                ticks: self.timing.ticks,
                overruns: self.timing.overruns,
                missed: self.timing.missed,
                fifo: self.fifo,
                period_err_us: (&self.timing.period_error).into(),
                late_us: (&self.timing.lateness).into(),
                exec_us: (&self.timing.exec).into(),
                cpu_us: (&self.timing.exec_cpu).into(),
            },
            learner: Some(LearnerStatus {
                ticks: counters.learner_ticks,
                learned: counters.learned_ticks,
                catch_up: counters.catch_up_ticks,
                dropped: counters.dropped_ticks,
                rejected: counters.rejected_samples,
                settling: counters.settling_ticks,
                why: RejectedStatus {
                    nan: counters.rejected_not_finite,
                    range: counters.rejected_beyond_range,
                    learner: counters.rejected_by_learner,
                },
            }),
            targets: Some(TargetStatus {
                sent: counters.targets,
                limit_clamps: counters.limit_clamps,
                ik_failed: counters.ik_unconverged,
                resyncs: counters.resyncs,
            }),
            tracking: Some(TrackingStatus {
                joint_mrad: TrackingError::thousandths(&c.tracking_joint_urad),
                hand_mm: TrackingError::thousandths(&c.tracking_hand_um),
            }),
            input: Some(InputStatus {
                held: c.input.held,
                dup: c.input.duplicates,
                late: c.input.late,
                unknown: c.input.unknown_device,
                restarts: c.input.restarts,
                foreign: self.input.foreign,
            }),
            ports: Some(PortsStatus {
                input: (&self.input).into(),
                joint_state: (&self.robot).into(),
                control: control.into(),
            }),
            record: Some(RecordStatus {
                ticks: self.record_sent,
                dropped: self.record_dropped,
            }),
            checkpoints,
            ros2: self.tap.map(|t| Ros2Status {
                ticks: t.sent,
                dropped: t.dropped,
                samples: t.samples,
                commands: t.commands,
                commands_refused: t.commands_refused,
            }),
            truncated: false,
        }
    }

    /// The status JSON text, within one reply; see [`Status::to_text`].
    pub fn to_json(&self, control: &PortCounters, checkpoints: u64) -> String {
        self.status(control, checkpoints).to_text()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MAX_DOF;
    use crate::controller::{Counters, LinkState};
    use crate::input::{InputCounters, Presence};
    use serde_json::{Value, json};

    pub(super) fn report(n_dof: usize, big: u64, second: u64, bits: (u32, u32)) -> LoopReport {
        let pct = Percentiles {
            count: big,
            p50: second,
            p90: second,
            p99: second,
            p999: second,
            max: second,
        };
        let core = CoreStatus {
            mode: rhythm_wire::Mode::Replay,
            n_dof,
            n_clocks: n_dof,
            omega: [123.4567; MAX_DOF],
            locked: [false; MAX_DOF],
            learning_error: [0.123_456; MAX_DOF],
            verdict: "locked_too_short",
            g: [-0.123_456; MAX_DOF],
            r: [1.123_456; MAX_DOF],
            presence: Presence::Interpolated,
            input_age_ns: Some(big),
            link: LinkState::Waiting,
            joint_state_age_ns: Some(big),
            robot_status: bits.0,
            robot_faults: bits.1,
            learned: true,
            range: [Some((-32768.0, 32767.0)); MAX_DOF],
            counters: Counters {
                learner_ticks: big,
                catch_up_ticks: big,
                dropped_ticks: big,
                learned_ticks: big,
                rejected_samples: big,
                rejected_not_finite: big,
                rejected_beyond_range: big,
                rejected_by_learner: big,
                settling_ticks: big,
                targets: big,
                limit_clamps: big,
                ik_unconverged: big,
                joint_states: big,
                joint_states_stale: big,
                resyncs: big,
            },
            input: InputCounters {
                accepted: big,
                unknown_device: big,
                duplicates: big,
                late: big,
                restarts: big,
                held: big,
            },
            tracking_joint_urad: Percentiles {
                p50: 999_999,
                p99: 999_999,
                max: 999_999,
                ..pct
            },
            tracking_hand_um: Percentiles {
                p50: 999_999,
                p99: 999_999,
                max: 999_999,
                ..pct
            },
        };
        let port = PortCounters {
            received: big,
            accepted: big,
            framing: big,
            version: big,
            auth: big,
            value: big,
            foreign: big,
            replayed: big,
            sent: big,
            send_errors: big,
        };
        LoopReport {
            tap: None,
            core,
            timing: LoopSummary {
                ticks: big,
                overruns: big,
                missed: big,
                period_error: pct,
                lateness: pct,
                exec: pct,
                exec_cpu: pct,
            },
            input: port,
            robot: port,
            record_sent: big,
            record_dropped: big,
            fifo: true,
            uptime_ns: big,
        }
    }

    #[test]
    fn flags_read_by_name_and_a_fault_says_how_to_clear_it() {
        let status = (StatusFlags::HOLDING | StatusFlags::AWAITING_TARGET).bits();
        assert_eq!(status_names(status), ["HOLDING", "AWAITING_TARGET"]);
        assert_eq!(
            fault_names(FaultFlags::WATCHDOG.bits() | 1 << 9),
            ["WATCHDOG", "bit9"]
        );
        assert!(fault_names(0).is_empty());
        assert_eq!(fault_note(0), "");
        let note = fault_note((FaultFlags::WATCHDOG | FaultFlags::HARD_STOP).bits());
        assert!(
            note.contains("WATCHDOG, HARD_STOP") && note.contains("`rhythm ctl reset-fault`"),
            "{note}"
        );
    }

    #[test]
    fn the_largest_status_fits_one_reply() {
        // Two DOF (the default task space), nine-digit counters (115 days at 100 Hz) in every
        // field, durations of a second, every defined status and fault bit: the details give
        // way, the robot's faults and the loop's timing stay.
        let big = 999_999_999u64;
        let all = (StatusFlags::ALL.bits(), FaultFlags::ALL.bits());
        let text = report(2, big, 999_999_999, all).to_json(&PortCounters::default(), big);
        assert!(
            text.len() <= rhythm_wire::TEXT_CAPACITY,
            "{} bytes: {text}",
            text.len()
        );
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["mode"], "replay");
        assert_eq!(v["robot"]["faults"][2], "CLOCK_SLIP");
        assert_eq!(v["robot"]["status"][5], "AWAITING_TARGET");
        assert_eq!(v["range"][1], json!([-32770.0, 32770.0]));
        assert_eq!(v["loop"]["late_us"]["p999"], 1_000_000);
        assert!(v["input"].is_null() && v["truncated"] == true, "{text}");
        // A quarter of an hour at 100 Hz with millisecond durations and a fault: everything.
        let fault = (0, FaultFlags::WATCHDOG.bits());
        let text = report(2, 99_999, 1_234_567, fault).to_json(&PortCounters::default(), 99);
        let v: Value = serde_json::from_str(&text).unwrap();
        assert!(
            v.get("truncated").is_none() && v["input"]["foreign"] == 99_999,
            "{} bytes: {text}",
            text.len()
        );
        // Eight DOF: the least essential details give way, never the robot's faults.
        let text = report(MAX_DOF, big, 999_999_999, all).to_json(&PortCounters::default(), big);
        assert!(text.len() <= rhythm_wire::TEXT_CAPACITY, "{text}");
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["omega"].as_array().unwrap().len(), MAX_DOF);
        assert_eq!(v["robot"]["faults"][0], "WATCHDOG");
        assert_eq!(v["range"].as_array().unwrap().len(), MAX_DOF);
        // Absurd figures still fit: the details give way to the essentials.
        let text = report(MAX_DOF, u64::MAX, u64::MAX, (u32::MAX, u32::MAX))
            .to_json(&PortCounters::default(), u64::MAX);
        assert!(
            text.len() <= rhythm_wire::TEXT_CAPACITY,
            "{} bytes: {text}",
            text.len()
        );
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            (v["truncated"].as_bool(), v["mode"].as_str()),
            (Some(true), Some("replay"))
        );
        assert!(v["loop"]["exec_us"].is_object());
        let back: Status = serde_json::from_str(&text).unwrap();
        assert!(back.truncated && back.robot.is_none() && back.timing.exec_us.max > 0);
    }

    #[test]
    fn the_status_reads_back_as_it_was_sent() {
        let mut r = report(2, 99_999, 1_234_567, (0, FaultFlags::WATCHDOG.bits()));
        r.core.g[1] = f64::NAN;
        r.core.range[0] = None;
        let status = r.status(&PortCounters::default(), 7);
        let back: Status = serde_json::from_str(&status.to_text()).unwrap();
        assert!(back.g[1].is_nan() && back.range[0].is_none(), "{back:?}");
        assert_eq!(back.timing.late_us.five(), [1235; 5]);
        assert_eq!(back.robot.as_ref().unwrap().faults, ["WATCHDOG"]);
        assert_eq!(back.ports.unwrap().input.refused, 6 * 99_999);
        assert_eq!((back.checkpoints, back.link()), (7, Some("waiting")));
        assert!(!back.truncated && !back.all_locked());
    }
}
