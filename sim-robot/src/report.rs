//! The simulator's statistics as JSON: the `Status` reply and the report printed on exit.
//!
//! One [`Report`] serves both. It is built from plain numbers and fixed arrays, and
//! [`Report::write_json`] serialises it into a caller's buffer, so answering `Status` from the
//! 1 kHz loop allocates nothing. Angles are rounded to 1 µrad and rates to 10⁻⁶ so that the
//! report of a long run still fits the 1400-byte reply text.

use serde::{Serialize, Serializer};

use rhythm_robot::JOINT_COUNT;
use rhythm_wire::FaultFlags;

use crate::faults::InjectorStats;
use crate::simulator::{FaultCounts, Phase, TargetStats};

/// A float written with at most 6 decimals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rounded(pub f64);

impl Serialize for Rounded {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64((self.0 * 1e6).round() / 1e6)
    }
}

/// Latched faults, written as a list of names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaultNames(pub FaultFlags);

impl Serialize for FaultNames {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let names = [
            (FaultFlags::WATCHDOG, "WATCHDOG"),
            (FaultFlags::HARD_STOP, "HARD_STOP"),
            (FaultFlags::CLOCK_SLIP, "CLOCK_SLIP"),
        ];
        let mut seq = s.serialize_seq(None)?;
        for (flag, name) in names {
            if self.0.contains(flag) {
                seq.serialize_element(name)?;
            }
        }
        seq.end()
    }
}

/// How the loop thread is scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheduling {
    /// SCHED_FIFO, memory locked.
    Fifo,
    /// SCHED_FIFO, but mlockall was refused.
    FifoUnlocked,
    /// Normal scheduling with 1 ns timer slack (real time not permitted, or not asked for).
    Normal,
}

/// Datagrams refused before they reached the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Rejected {
    /// Not a well-formed rhythm datagram (length, magic, kind, flags).
    pub framing: u64,
    /// Another protocol version.
    pub version: u64,
    /// A command with a missing or wrong signature.
    pub auth: u64,
    /// A value out of range.
    pub value: u64,
    /// Targets from an address the peer setting does not admit.
    pub wrong_peer: u64,
    /// Targets from an admitted address while another sender was followed (heard from within
    /// the hold timeout).
    pub other_sender: u64,
    /// Valid datagrams of a kind the simulator does not take (InputSample, JointState, Reply).
    pub wrong_kind: u64,
    /// Signed commands whose counter the replay guard refused (not above the sender's last, or
    /// more than 60 s ahead of the simulator's clock).
    pub control: u64,
    /// Commands from a source not on `network.control_allow`.
    pub control_source: u64,
}

/// The loop's timing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LoopReport {
    /// Wake-ups.
    pub wakeups: u64,
    /// Wake-up lateness after the deadline, 50th percentile (µs).
    pub late_p50_us: Rounded,
    /// 90th percentile (µs).
    pub late_p90_us: Rounded,
    /// 99th percentile (µs).
    pub late_p99_us: Rounded,
    /// Largest (µs).
    pub late_max_us: Rounded,
    /// Wake-ups 1 ms or more late, whose missed steps were integrated.
    pub pauses_integrated: u64,
    /// Steps integrated after late wake-ups (beyond the one due).
    pub steps_caught_up: u64,
    /// Pauses longer than the catch-up cap.
    pub pauses_beyond_cap: u64,
    /// Time those pauses lost: the simulated clock's lag behind the wall clock (ms).
    pub lost_ms: u64,
    /// Pauses injected by the fault profile.
    pub pauses_injected: u64,
}

/// Everything the simulator reports; `docs/SIM.md` defines each figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Simulated time since start (s).
    pub time_s: Rounded,
    /// The watchdog phase.
    pub phase: Phase,
    /// Latched faults.
    pub faults: FaultNames,
    /// The loop thread's scheduling.
    pub scheduling: Scheduling,
    /// About targets.
    pub targets: TargetStats,
    /// Targets on time / targets expected at the target period while the link was up.
    pub success_rate: Option<Rounded>,
    /// Time the link was up (s).
    pub link_up_s: Rounded,
    /// Datagrams refused before the simulator.
    pub rejected: Rejected,
    /// Per joint RMS tracking error (rad).
    pub tracking_rms: [Rounded; JOINT_COUNT],
    /// Per joint largest tracking error (rad).
    pub tracking_max: [Rounded; JOINT_COUNT],
    /// Contacts with a hard stop, all joints.
    pub hard_stop_hits: u64,
    /// Joint-steps at the torque limit.
    pub torque_saturated_steps: u64,
    /// Times each fault latched, and resets.
    pub fault_counts: FaultCounts,
    /// Pushes started (commands and schedule).
    pub pushes: u64,
    /// The loop's timing.
    #[serde(rename = "loop")]
    pub loop_timing: LoopReport,
    /// States sent.
    pub states_sent: u64,
    /// States that could not be sent.
    pub send_errors: u64,
    /// Commands served.
    pub commands: u64,
    /// What the fault injectors did; absent when no fault is configured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub injected: Option<Injected>,
}

/// What the fault injectors did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Injected {
    /// To received targets.
    pub targets: InjectorStats,
    /// To sent states.
    pub states: InjectorStats,
}

/// The part of a [`Report`] that always fits a reply, for when the whole does not.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct Summary<'a> {
    truncated: bool,
    time_s: Rounded,
    phase: Phase,
    faults: FaultNames,
    targets: &'a TargetStats,
    success_rate: Option<Rounded>,
    tracking_rms: &'a [Rounded; JOINT_COUNT],
    tracking_max: &'a [Rounded; JOINT_COUNT],
    hard_stop_hits: u64,
    late_p50_us: Rounded,
    late_p90_us: Rounded,
    late_p99_us: Rounded,
    late_max_us: Rounded,
    pauses_beyond_cap: u64,
}

/// A `std::io::Write` into a fixed buffer that fails when full, without allocating.
struct FixedWriter<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl std::io::Write for FixedWriter<'_> {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        let end = self.len + data.len();
        if end > self.buf.len() {
            return Err(std::io::ErrorKind::WriteZero.into());
        }
        self.buf[self.len..end].copy_from_slice(data);
        self.len = end;
        Ok(data.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn write_into<T: Serialize>(value: &T, buf: &mut [u8]) -> Option<usize> {
    let mut w = FixedWriter { buf, len: 0 };
    serde_json::to_writer(&mut w, value).ok()?;
    Some(w.len)
}

impl Report {
    /// Writes the report as compact JSON into `buf`; returns the length, or `None` if it does
    /// not fit. Allocates nothing.
    pub fn write_json(&self, buf: &mut [u8]) -> Option<usize> {
        write_into(self, buf)
    }

    /// Writes the report as compact JSON into `buf` (a reply's 1400 bytes), or if it does not
    /// fit, a summary marked `"truncated": true` (time, phase, faults, targets, success rate,
    /// tracking, hard-stop hits, lateness), which always fits 1400 bytes. Allocates nothing.
    pub fn write_reply_json(&self, buf: &mut [u8]) -> Option<usize> {
        self.write_json(buf).or_else(|| {
            let l = &self.loop_timing;
            let summary = Summary {
                truncated: true,
                time_s: self.time_s,
                phase: self.phase,
                faults: self.faults,
                targets: &self.targets,
                success_rate: self.success_rate,
                tracking_rms: &self.tracking_rms,
                tracking_max: &self.tracking_max,
                hard_stop_hits: self.hard_stop_hits,
                late_p50_us: l.late_p50_us,
                late_p90_us: l.late_p90_us,
                late_p99_us: l.late_p99_us,
                late_max_us: l.late_max_us,
                pauses_beyond_cap: l.pauses_beyond_cap,
            };
            write_into(&summary, buf)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A report whose counters all have `digits` digits.
    fn report_with(digits: u32, injected: bool) -> Report {
        let big = 10u64.pow(digits - 1) + 23_456_789 % 10u64.pow(digits - 1);
        let stats = TargetStats {
            received: big,
            applied: big,
            on_time: big,
            late: big,
            dropped: big,
            duplicated: big,
            out_of_order: big,
            ignored_faulted: big,
            clamped_position: big,
            clamped_velocity: big,
            slowed: big,
            sessions: big,
        };
        let inj = InjectorStats {
            offered: big,
            dropped: big,
            duplicated: big,
            reordered: big,
            overflow: big,
        };
        Report {
            time_s: Rounded(1_234_567.123_456_789),
            phase: Phase::Extrapolating,
            faults: FaultNames(FaultFlags::ALL),
            scheduling: Scheduling::FifoUnlocked,
            targets: stats,
            success_rate: Some(Rounded(0.987_654_321)),
            link_up_s: Rounded(1_234_567.123_456_789),
            rejected: Rejected {
                framing: big,
                version: big,
                auth: big,
                value: big,
                wrong_peer: big,
                other_sender: big,
                wrong_kind: big,
                control: big,
                control_source: big,
            },
            tracking_rms: [Rounded(-0.123_456_789); JOINT_COUNT],
            tracking_max: [Rounded(-1.123_456_789); JOINT_COUNT],
            hard_stop_hits: big,
            torque_saturated_steps: big,
            fault_counts: FaultCounts {
                watchdog: big,
                hard_stop: big,
                clock_slip: big,
                resets: big,
            },
            pushes: big,
            loop_timing: LoopReport {
                wakeups: big,
                late_p50_us: Rounded(12_345.678_9),
                late_p90_us: Rounded(12_345.678_9),
                late_p99_us: Rounded(12_345.678_9),
                late_max_us: Rounded(123_456.789),
                pauses_integrated: big,
                steps_caught_up: big,
                pauses_beyond_cap: big,
                lost_ms: big,
                pauses_injected: big,
            },
            states_sent: big,
            send_errors: big,
            commands: big,
            injected: injected.then_some(Injected {
                targets: inj,
                states: inj,
            }),
        }
    }

    fn reply_json(report: &Report) -> serde_json::Value {
        let mut buf = [0u8; rhythm_wire::TEXT_CAPACITY];
        let len = report
            .write_reply_json(&mut buf)
            .expect("a reply always fits");
        serde_json::from_str(std::str::from_utf8(&buf[..len]).unwrap()).unwrap()
    }

    #[test]
    fn a_day_long_troubled_run_reports_in_full_in_one_reply() {
        // A day at 1 kHz is 8.6e7 steps: eight-digit counters, every one of them non-zero.
        let v = reply_json(&report_with(8, false));
        assert!(v.get("truncated").is_none(), "{v}");
        assert_eq!(v["faults"][2], "CLOCK_SLIP");
        assert_eq!(v["tracking_rms"][7], -0.123457);
        assert_eq!(v["loop"]["late_max_us"], 123456.789);
        assert_eq!(v["phase"], "extrapolating");
        assert!(v.get("injected").is_none());
    }

    #[test]
    fn a_report_too_large_for_a_reply_falls_back_to_the_summary() {
        for (digits, injected) in [(8, true), (20, true)] {
            let v = reply_json(&report_with(digits, injected));
            assert_eq!(v["truncated"], true, "{digits}");
            assert_eq!(v["tracking_max"][0], -1.123457);
            assert_eq!(
                v["targets"]["sessions"].as_u64().unwrap().to_string().len(),
                digits as usize
            );
        }
    }

    #[test]
    fn a_buffer_too_small_is_refused() {
        let mut buf = [0u8; 100];
        assert_eq!(report_with(3, false).write_json(&mut buf), None);
    }
}
