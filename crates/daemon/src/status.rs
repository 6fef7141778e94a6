//! What `rhythm ctl status` reports: the loop's timing histograms, the datagram counters of every
//! port, the core's state, and the JSON they are printed as (at most one reply text, 1400 bytes).

use rhythm_wire::{DecodeError, ErrorCategory, FaultFlags, StatusFlags};
use serde_json::{Value, json};

use crate::controller::CoreStatus;
use rhythm_histogram::{Histogram, Percentiles};

/// What the numbers of a port in the status JSON are, in order (`refused` is the sum of every
/// refusal class; the classes are logged).
pub const PORT_FIELDS: &str = "rx,ok,refused,tx,tx_err";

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

    /// The counters in the order of [`PORT_FIELDS`].
    pub fn json(&self) -> Value {
        json!([
            self.received,
            self.accepted,
            self.refused(),
            self.sent,
            self.send_errors
        ])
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

/// How a DOF's range is shown: [value at −1, value at +1] to 4 significant digits, null
/// while a learned range settles.
fn range(r: Option<(f64, f64)>) -> Value {
    let sig = |x: f64| {
        format!("{x:.3e}")
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map_or(Value::Null, |x| json!(x))
    };
    r.map_or(Value::Null, |(lo, hi)| json!([sig(lo), sig(hi)]))
}

fn round(x: f64, digits: i32) -> Value {
    let scale = 10f64.powi(digits);
    let r = (x * scale).round() / scale;
    if r.is_finite() { json!(r) } else { Value::Null }
}

/// p50, p90, p99, p99.9 and max in whole µs.
fn us(p: &Percentiles) -> Value {
    let f = |ns: u64| ns.saturating_add(500) / 1000;
    json!([f(p.p50), f(p.p90), f(p.p99), f(p.p999), f(p.max)])
}

impl LoopReport {
    /// The status JSON; `control` and `checkpoints` are the I/O side's figures.
    pub fn to_json(&self, control: &PortCounters, checkpoints: u64) -> String {
        let c = &self.core;
        let ms = |ns: Option<u64>| ns.map_or(Value::Null, |ns| round(ns as f64 / 1e6, 1));
        let counters = &c.counters;
        let value = json!({
            "mode": c.mode.as_str(),
            "learned": c.learned,
            "omega": c.omega[..c.n_clocks].iter().map(|&w| round(w, 4)).collect::<Vec<_>>(),
            "locked": &c.locked[..c.n_clocks],
            "learning_error": c.learning_error[..c.n_dof].iter().map(|&e| round(e, 4)).collect::<Vec<_>>(),
            "verdict": c.verdict,
            "g": c.g[..c.n_dof].iter().map(|&g| round(g, 3)).collect::<Vec<_>>(),
            "r": c.r[..c.n_dof].iter().map(|&r| round(r, 3)).collect::<Vec<_>>(),
            "range": c.range[..c.n_dof].iter().map(|&r| range(r)).collect::<Vec<_>>(),
            "demo": c.presence.as_str(),
            "input_age_ms": ms(c.input_age_ns),
            "robot": {
                "link": c.link.as_str(), "age_ms": ms(c.joint_state_age_ns),
                "status": status_names(c.robot_status), "faults": fault_names(c.robot_faults),
            },
            "loop": {
                "ticks": self.timing.ticks, "overruns": self.timing.overruns,
                "missed": self.timing.missed, "fifo": self.fifo,
                "period_err_us": us(&self.timing.period_error), "late_us": us(&self.timing.lateness),
                "exec_us": us(&self.timing.exec), "cpu_us": us(&self.timing.exec_cpu),
            },
            "learner": {
                "ticks": counters.learner_ticks, "learned": counters.learned_ticks,
                "catch_up": counters.catch_up_ticks, "dropped": counters.dropped_ticks,
                "rejected": counters.rejected_samples, "settling": counters.settling_ticks,
                "why": {"nan": counters.rejected_not_finite, "range": counters.rejected_beyond_range,
                        "learner": counters.rejected_by_learner},
            },
            "targets": {
                "sent": counters.targets, "limit_clamps": counters.limit_clamps,
                "ik_failed": counters.ik_unconverged, "resyncs": counters.resyncs,
            },
            "tracking": {
                "joint_mrad": [round(c.tracking_joint_urad.p50 as f64 / 1e3, 2), round(c.tracking_joint_urad.p99 as f64 / 1e3, 2), round(c.tracking_joint_urad.max as f64 / 1e3, 2)],
                "hand_mm": [round(c.tracking_hand_um.p50 as f64 / 1e3, 2), round(c.tracking_hand_um.p99 as f64 / 1e3, 2), round(c.tracking_hand_um.max as f64 / 1e3, 2)],
            },
            "input": {
                "held": c.input.held, "dup": c.input.duplicates, "late": c.input.late,
                "unknown": c.input.unknown_device, "restarts": c.input.restarts,
                "foreign": self.input.foreign,
            },
            "ports": {
                "input": self.input.json(), "joint_state": self.robot.json(),
                "control": control.json(),
            },
            "record": {"ticks": self.record_sent, "dropped": self.record_dropped},
            "checkpoints": checkpoints,
        });
        let mut value = value;
        if let (Some(t), Some(object)) = (self.tap, value.as_object_mut()) {
            object.insert(
                "ros2".to_owned(),
                json!({"ticks": t.sent, "dropped": t.dropped, "samples": t.samples,
                       "commands": t.commands, "commands_refused": t.commands_refused}),
            );
        }
        fit(value)
    }
}

/// The JSON text of `value`, within one reply text: if it is too long, the least essential
/// sections are left out, in this order, and `"truncated": true` says so.
fn fit(mut value: Value) -> String {
    let mut text = value.to_string();
    for section in [
        "ros2", "input", "tracking", "learner", "targets", "record", "ports", "robot",
    ] {
        if text.len() <= rhythm_wire::TEXT_CAPACITY {
            break;
        }
        if let Some(object) = value.as_object_mut() {
            object.remove(section);
            object.insert("truncated".to_owned(), Value::Bool(true));
        }
        text = value.to_string();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MAX_DOF;
    use crate::controller::{Counters, LinkState};
    use crate::input::{InputCounters, Presence};

    fn report(n_dof: usize, big: u64, second: u64, bits: (u32, u32)) -> LoopReport {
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
        // field, durations of a second, every defined status and fault bit: everything fits
        // but the input section's details.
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
        assert_eq!(v["learner"]["why"]["range"], big);
        assert_eq!(v["tracking"]["hand_mm"][0], 1000.0);
        assert!(v["input"].is_null() && v["truncated"] == true, "{text}");
        // With ordinary counters, everything.
        let text = report(3, 99_999, 999_999_999, all).to_json(&PortCounters::default(), 99_999);
        let v: Value = serde_json::from_str(&text).unwrap();
        assert!(
            v.get("truncated").is_none() && v["input"]["foreign"] == 99_999,
            "{text}"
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
        assert!(v["loop"]["exec_us"].is_array());
    }
}
