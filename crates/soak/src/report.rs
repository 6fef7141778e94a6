//! The soak's report: every figure of the run, gathered from the daemon's last status, the
//! joint server's final report, the probe, the feeder and `/proc`, as one JSON document, with the
//! bounds it was judged by.

use rhythm_daemon::status::{Micros, PortStatus, Status, TrackingError};
use serde::Serialize;
use serde_json::Value;

use crate::bounds::{Bound, Figures};
use crate::child::Memory;
use crate::feeder::FeedCounts;
use crate::plan::Action;
use crate::probe::ProbeReport;
use crate::profile::{Profile, Seeds};

/// How the run was set up.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    /// Asked duration (s).
    pub duration_s: f64,
    /// Time actually run, from the first child's start to the final status (s).
    pub ran_s: f64,
    /// The fault profile.
    pub profile: Profile,
    /// `--seed`, and the streams derived from it.
    pub seed: u64,
    /// The streams.
    pub seeds: Seeds,
    /// Whether the load process kept every core busy, and with how many threads.
    pub load_threads: usize,
    /// CPUs of the machine.
    pub cpus: usize,
    /// The 1-minute load average at the start and at the end (`/proc/loadavg`).
    pub load_average: [Option<f64>; 2],
    /// The demonstration's frequency (Hz) and Ω (rad/s).
    pub demo_hz: f64,
    /// Ω of the demonstration (rad/s).
    pub demo_omega: f64,
    /// Stopped early by a signal.
    pub interrupted: bool,
    /// Why the run ended early, if it did.
    pub problem: Option<String>,
}

/// The daemon's 100 Hz loop, from its status (µs: p50, p90, p99, p99.9, max).
#[derive(Debug, Clone, Serialize)]
pub struct LoopFigures {
    /// Wake-ups.
    pub ticks: u64,
    /// Wake-ups that found later deadlines passed.
    pub overruns: u64,
    /// Deadlines skipped.
    pub missed: u64,
    /// missed / (ticks + missed).
    pub missed_fraction: f64,
    /// SCHED_FIFO.
    pub fifo: bool,
    /// |period − 10 ms|.
    pub period_err_us: [f64; 5],
    /// Wake-up after the deadline.
    pub late_us: [f64; 5],
    /// Wall time of a tick's work.
    pub exec_us: [f64; 5],
    /// CPU time of a tick's work.
    pub cpu_us: [f64; 5],
}

/// The bare timer probe (µs: p50, p90, p99, p99.9, max).
#[derive(Debug, Clone, Serialize)]
pub struct ProbeFigures {
    /// Wake-ups.
    pub ticks: u64,
    /// Wake-ups that found later deadlines passed.
    pub overruns: u64,
    /// Deadlines skipped.
    pub missed: u64,
    /// missed / (ticks + missed).
    pub missed_fraction: f64,
    /// SCHED_FIFO granted.
    pub fifo: bool,
    /// mlockall granted.
    pub mlock: bool,
    /// |period − 10 ms|.
    pub period_err_us: [f64; 5],
    /// Wake-up after the deadline.
    pub late_us: [f64; 5],
    /// CPU time of the fixed workload after each wake-up (calibrated to about
    /// `probe::WORK_NS`): its tail is what the host adds to any tick of that length.
    pub work_cpu_us: [f64; 5],
    /// Steps of the fixed workload per wake-up.
    pub work_steps: u64,
}

/// One link's datagrams. `None`: not counted by either end.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Link {
    /// Sent by the sender (duplicates included).
    pub sent: u64,
    /// Read off the socket by the receiver.
    pub received: u64,
    /// Taken by the receiver (decoded, new).
    pub accepted: Option<u64>,
    /// Arrived too late to be used as meant (input: after its learner tick; targets: more than
    /// a period later than the least delayed).
    pub late: Option<u64>,
    /// Lost: dropped by the injector, or sent and never read.
    pub dropped: u64,
    /// Refused by the receiver (malformed, wrong peer, bad value).
    pub rejected: u64,
    /// Duplicates the receiver noticed.
    pub duplicates: Option<u64>,
    /// Out of order at the receiver (not applied).
    pub out_of_order: Option<u64>,
    /// What the fault injector did (offered, dropped, duplicated, reordered, overflow).
    pub injected: Option<Value>,
}

/// The three links.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Links {
    /// Feeder → daemon.
    pub input: Link,
    /// Daemon → joint server.
    pub targets: Link,
    /// Joint server → daemon.
    pub states: Link,
    /// Sampling instants the feeder skipped after a late wake-up.
    pub input_skipped: u64,
}

/// What the arm did.
#[derive(Debug, Clone, Serialize)]
pub struct Robot {
    /// Targets on time / targets expected while the link was up (the joint server's figure).
    pub success_rate: Option<f64>,
    /// Targets the joint server clamped at a position limit.
    pub clamped_position: u64,
    /// Targets the joint server clamped at a velocity limit.
    pub clamped_velocity: u64,
    /// Targets the daemon's final limit check changed.
    pub daemon_limit_clamps: u64,
    /// The daemon's tracking error: joint (mrad), p50, p99, max.
    pub tracking_joint_mrad: Option<TrackingError>,
    /// Hand error (mm), p50, p99, max.
    pub tracking_hand_mm: Option<TrackingError>,
    /// The joint server's largest per-joint RMS and maximum error (mrad).
    pub servo_error_mrad: [f64; 2],
    /// Contacts with a hard stop.
    pub hard_stop_hits: u64,
    /// Latched faults at the end.
    pub faults: Value,
    /// How often each fault latched.
    pub fault_counts: Value,
}

/// A learning phase.
#[derive(Debug, Clone, Serialize)]
pub struct LearningPhase {
    /// Start, seconds into the run.
    pub from_s: f64,
    /// End.
    pub to_s: f64,
    /// Whether every clock locked and stayed locked.
    pub locked: bool,
    /// Clock 0's Ω at the end (rad/s).
    pub omega: Option<f64>,
    /// (Ω / the demonstration's Ω − 1), %.
    pub error_pct: Option<f64>,
}

/// One command of the schedule and its answer.
#[derive(Debug, Clone, Serialize)]
pub struct CommandRecord {
    /// Seconds into the run.
    pub at_s: f64,
    /// What was asked.
    #[serde(flatten)]
    pub action: Action,
    /// The daemon's mode before.
    pub mode: &'static str,
    /// Its answer: `Ok`, `Rejected`, … or `no reply`.
    pub answer: String,
    /// Whether it was the answer owed.
    pub as_owed: bool,
}

/// The commands.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Commands {
    /// Sent.
    pub sent: u64,
    /// Answered Ok.
    pub ok: u64,
    /// Refused, as owed (modulation outside replay).
    pub refused: u64,
    /// Not answered as owed.
    pub failed: u64,
    /// Every one.
    pub log: Vec<CommandRecord>,
}

/// Resident memory of one process over the run.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Growth {
    /// At the start (KiB).
    pub start_kib: Option<u64>,
    /// At the end.
    pub end_kib: Option<u64>,
    /// The largest seen by the kernel (VmHWM).
    pub hwm_kib: Option<u64>,
    /// end − start.
    pub growth_kib: Option<i64>,
}

impl Growth {
    /// From the two readings.
    pub fn between(start: Option<Memory>, end: Option<Memory>) -> Growth {
        Growth {
            start_kib: start.map(|m| m.rss_kib),
            end_kib: end.map(|m| m.rss_kib),
            hwm_kib: end.map(|m| m.hwm_kib),
            growth_kib: start
                .zip(end)
                .map(|(s, e)| e.rss_kib as i64 - s.rss_kib as i64),
        }
    }
}

/// Resident memory of every process.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Memories {
    /// `rhythm daemon`.
    pub daemon: Growth,
    /// `rhythm sim`.
    pub sim: Growth,
    /// The soak itself (probe, feeder).
    pub soak: Growth,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Every bound held.
    pub pass: bool,
    /// The names of the broken bounds.
    pub broken: Vec<String>,
    /// How the run was set up.
    pub run: RunInfo,
    /// Every bound.
    pub bounds: Vec<Bound>,
    /// The daemon's loop.
    #[serde(rename = "loop")]
    pub daemon_loop: LoopFigures,
    /// The probe.
    pub probe: ProbeFigures,
    /// The joint server's 1 kHz loop (its report's `loop` section).
    pub sim_loop: Value,
    /// The links.
    pub links: Links,
    /// The arm.
    pub robot: Robot,
    /// The learning phases.
    pub learning: Vec<LearningPhase>,
    /// The schedule's commands.
    pub commands: Commands,
    /// Resident memory.
    pub memory: Memories,
    /// Checkpoints the daemon wrote.
    pub checkpoints: u64,
    /// The daemon's last status, as it gave it.
    pub daemon_status: Option<Status>,
    /// The joint server's final report, as it gave it.
    pub sim_report: Value,
}

/// What a run hands over to be reported.
#[derive(Debug, Clone)]
pub struct Collected {
    /// Set-up.
    pub run: RunInfo,
    /// The daemon's last status (`None` if it did not answer).
    pub status: Option<Status>,
    /// The joint server's final report (`Null` if there is none).
    pub sim: Value,
    /// The probe.
    pub probe: ProbeReport,
    /// The feeder.
    pub feed: FeedCounts,
    /// Learning phases.
    pub learning: Vec<LearningPhase>,
    /// Commands.
    pub commands: Commands,
    /// Memory.
    pub memory: Memories,
    /// Whether the run reached its end with every process.
    pub completed: bool,
}

fn at<'a>(v: &'a Value, path: &str) -> &'a Value {
    path.split('.').fold(v, |v, key| &v[key])
}

fn count(v: &Value, path: &str) -> u64 {
    at(v, path).as_u64().unwrap_or(0)
}

/// A port's counts in the daemon's status (zero when the status or its section is missing).
fn port(
    status: Option<&Status>,
    pick: fn(&rhythm_daemon::status::PortsStatus) -> PortStatus,
) -> PortStatus {
    status
        .and_then(|s| s.ports.as_ref())
        .map(pick)
        .unwrap_or_default()
}

/// Percentiles as figures (NaN when the status is missing).
fn five(m: Option<&Micros>) -> [f64; 5] {
    m.map_or([f64::NAN; 5], |m| m.five().map(|x| x as f64))
}

fn us(ns: u64) -> f64 {
    (ns.saturating_add(500) / 1000) as f64
}

fn fraction(part: u64, all: u64) -> f64 {
    if all == 0 {
        0.0
    } else {
        part as f64 / all as f64
    }
}

fn loop_figures(status: Option<&Status>) -> LoopFigures {
    let t = status.map(|s| &s.timing);
    let (ticks, missed) = (t.map_or(0, |t| t.ticks), t.map_or(0, |t| t.missed));
    LoopFigures {
        ticks,
        overruns: t.map_or(0, |t| t.overruns),
        missed,
        missed_fraction: fraction(missed, ticks + missed),
        fifo: t.is_some_and(|t| t.fifo),
        period_err_us: five(t.map(|t| &t.period_err_us)),
        late_us: five(t.map(|t| &t.late_us)),
        exec_us: five(t.map(|t| &t.exec_us)),
        cpu_us: five(t.map(|t| &t.cpu_us)),
    }
}

fn probe_figures(p: &ProbeReport) -> ProbeFigures {
    let t = &p.timing;
    let five = |q: &rhythm_histogram::Percentiles| {
        [us(q.p50), us(q.p90), us(q.p99), us(q.p999), us(q.max)]
    };
    ProbeFigures {
        ticks: t.ticks,
        overruns: t.overruns,
        missed: t.missed,
        missed_fraction: p.missed_fraction(),
        fifo: p.fifo,
        mlock: p.mlock,
        period_err_us: five(&t.period_error),
        late_us: five(&t.lateness),
        work_cpu_us: five(&t.exec_cpu),
        work_steps: p.work_steps,
    }
}

fn links(status: Option<&Status>, sim: &Value, feed: &FeedCounts) -> Links {
    let sim_rejected = ["framing", "version", "value", "wrong_peer", "wrong_kind"]
        .iter()
        .map(|k| count(sim, &format!("rejected.{k}")))
        .sum::<u64>();
    let injected = |side: &str| {
        let v = at(sim, &format!("injected.{side}"));
        (!v.is_null()).then(|| v.clone())
    };
    let input_port = port(status, |p| p.input);
    let counters = status.and_then(|s| s.input);
    let rejected = status.and_then(|s| s.learner).map_or(0, |l| l.rejected);
    let input = Link {
        sent: feed.sent,
        received: input_port.rx,
        accepted: Some(input_port.ok),
        late: Some(counters.map_or(0, |i| i.late)),
        dropped: feed.injected.dropped + feed.sent.saturating_sub(input_port.rx),
        rejected: input_port.refused + rejected,
        duplicates: Some(counters.map_or(0, |i| i.dup)),
        out_of_order: None,
        injected: serde_json::to_value(feed.injected).ok(),
    };
    let targets_in = injected("targets");
    let joint_port = port(status, |p| p.joint_state);
    let targets_sent = joint_port.tx;
    let targets_received = targets_in
        .as_ref()
        .map_or(count(sim, "targets.received"), |v| count(v, "offered"))
        + sim_rejected;
    let targets = Link {
        sent: targets_sent,
        received: targets_received,
        accepted: Some(count(sim, "targets.applied")),
        late: Some(count(sim, "targets.late")),
        dropped: count(sim, "targets.dropped") + count(sim, "targets.out_of_order"),
        rejected: sim_rejected,
        duplicates: Some(count(sim, "targets.duplicated")),
        out_of_order: Some(count(sim, "targets.out_of_order")),
        injected: targets_in,
    };
    let states_in = injected("states");
    let states_sent = count(sim, "states_sent");
    let states_received = joint_port.rx;
    let states = Link {
        sent: states_sent,
        received: states_received,
        accepted: Some(joint_port.ok),
        // The daemon counts stale states (reordered or duplicated) but its status has no room
        // to report them.
        late: None,
        dropped: states_in.as_ref().map_or(0, |v| count(v, "dropped"))
            + states_sent.saturating_sub(states_received),
        rejected: joint_port.refused,
        duplicates: None,
        out_of_order: None,
        injected: states_in,
    };
    Links {
        input,
        targets,
        states,
        input_skipped: feed.skipped,
    }
}

fn robot(status: Option<&Status>, sim: &Value) -> Robot {
    let worst = |key: &str| {
        at(sim, key)
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_f64).fold(0.0, f64::max) * 1e3)
            .unwrap_or(f64::NAN)
    };
    Robot {
        success_rate: at(sim, "success_rate").as_f64(),
        clamped_position: count(sim, "targets.clamped_position"),
        clamped_velocity: count(sim, "targets.clamped_velocity"),
        daemon_limit_clamps: status.and_then(|s| s.targets).map_or(0, |t| t.limit_clamps),
        tracking_joint_mrad: status.and_then(|s| s.tracking).map(|t| t.joint_mrad),
        tracking_hand_mm: status.and_then(|s| s.tracking).map(|t| t.hand_mm),
        servo_error_mrad: [worst("tracking_rms"), worst("tracking_max")],
        hard_stop_hits: count(sim, "hard_stop_hits"),
        faults: at(sim, "faults").clone(),
        fault_counts: at(sim, "fault_counts").clone(),
    }
}

impl Report {
    /// The report of a run, judged.
    pub fn new(c: Collected) -> Report {
        let daemon_loop = loop_figures(c.status.as_ref());
        let probe = probe_figures(&c.probe);
        let links = links(c.status.as_ref(), &c.sim, &c.feed);
        let robot = robot(c.status.as_ref(), &c.sim);
        let target_drop_ratio = links
            .targets
            .injected
            .as_ref()
            .map_or(0.0, |v| fraction(count(v, "dropped"), count(v, "offered")));
        let target_reorder_ratio = links.targets.injected.as_ref().map_or(0.0, |v| {
            fraction(count(v, "reordered"), count(v, "offered"))
        });
        let figures = Figures {
            loop_late_us: [
                daemon_loop.late_us[0],
                daemon_loop.late_us[1],
                daemon_loop.late_us[2],
            ],
            probe_late_us: [probe.late_us[0], probe.late_us[1], probe.late_us[2]],
            loop_missed: (daemon_loop.missed, daemon_loop.ticks + daemon_loop.missed),
            probe_missed: (probe.missed, probe.ticks + probe.missed),
            cpu_p999_us: daemon_loop.cpu_us[3],
            probe_work_cpu_us: [probe.work_cpu_us[0], probe.work_cpu_us[3]],
            success_rate: robot.success_rate,
            target_drop_ratio,
            target_reorder_ratio,
            faults_injected: c.run.profile.is_active(),
            robot_clamps: robot.clamped_position + robot.clamped_velocity,
            daemon_clamps: robot.daemon_limit_clamps,
            memory_growth_kib: [
                ("daemon", c.memory.daemon.growth_kib),
                ("sim", c.memory.sim.growth_kib),
            ],
            omegas: c
                .learning
                .iter()
                .map(|p| p.omega.filter(|_| p.locked).map(|w| (w, c.run.demo_omega)))
                .collect(),
            commands_failed: c.commands.failed,
            completed: c.completed,
        };
        let bounds = crate::bounds::judge(&figures);
        let broken: Vec<String> = bounds
            .iter()
            .filter(|b| !b.pass)
            .map(|b| b.name.clone())
            .collect();
        Report {
            pass: broken.is_empty(),
            broken,
            run: c.run,
            bounds,
            daemon_loop,
            probe,
            sim_loop: at(&c.sim, "loop").clone(),
            links,
            robot,
            learning: c.learning,
            commands: c.commands,
            memory: c.memory,
            checkpoints: c.status.as_ref().map_or(0, |s| s.checkpoints),
            daemon_status: c.status,
            sim_report: c.sim,
        }
    }

    /// The bounds as lines for a terminal: `ok`/`BROKEN`, name, measured, limit, rule.
    pub fn bound_lines(&self) -> Vec<String> {
        self.bounds
            .iter()
            .map(|b| {
                format!(
                    "{:<6} {:<20} {:>12} vs {:>12}  {}",
                    if b.pass { "ok" } else { "BROKEN" },
                    b.name,
                    short(b.measured),
                    short(b.limit),
                    b.rule
                )
            })
            .collect()
    }
}

fn short(x: f64) -> String {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e12 {
        format!("{x:.0}")
    } else if x.is_finite() && x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::PROFILES;
    use rhythm_daemon::status::LoopSummary;
    use rhythm_histogram::Percentiles;
    use serde_json::json;

    fn status() -> Option<Status> {
        let us = |[p50, p90, p99, p999, max]: [u64; 5]| json!({"p50": p50, "p90": p90, "p99": p99, "p999": p999, "max": max});
        let port = |[rx, ok, refused, tx, tx_err]: [u64; 5]| json!({"rx": rx, "ok": ok, "refused": refused, "tx": tx, "tx_err": tx_err});
        let s = json!({
            "mode": "learn", "learned": true, "omega": [6.3], "locked": [true],
            "learning_error": [0.01], "verdict": "locked", "g": [0.0], "r": [1.0], "range": [null],
            "demo": "present", "input_age_ms": 1.0,
            "loop": {"ticks": 5990, "overruns": 7, "missed": 10, "fifo": true,
                     "period_err_us": us([1, 20, 900, 9000, 30000]), "late_us": us([1, 30, 800, 9000, 30000]),
                     "exec_us": us([60, 90, 150, 190, 400]), "cpu_us": us([55, 85, 140, 180, 390])},
            "learner": {"rejected": 1, "why": {}},
            "targets": {"sent": 5990},
            "tracking": {"joint_mrad": {"p50": 3.0, "p99": 8.0, "max": 20.0},
                         "hand_mm": {"p50": 0.5, "p99": 1.0, "max": 4.0}},
            "input": {"late": 3, "dup": 60},
            "ports": {"input": port([5700, 5699, 1, 0, 0]), "joint_state": port([5600, 5598, 2, 5990, 0]),
                      "control": port([30, 30, 0, 0, 0])},
            "robot": {"link": "up", "age_ms": 1.0, "status": [], "faults": []},
            "checkpoints": 14,
        });
        Some(serde_json::from_value(s).unwrap())
    }

    fn sim() -> Value {
        json!({
            "success_rate": 0.925,
            "targets": {"received": 5750, "applied": 5640, "late": 2, "dropped": 290,
                        "out_of_order": 56, "duplicated": 57, "clamped_position": 0, "clamped_velocity": 0},
            "rejected": {"framing": 0, "version": 0, "value": 0, "wrong_peer": 0, "wrong_kind": 0, "auth": 0, "control": 0},
            "injected": {"targets": {"offered": 5990, "dropped": 299, "duplicated": 57, "reordered": 57, "overflow": 0},
                         "states": {"offered": 6000, "dropped": 300, "duplicated": 58, "reordered": 57, "overflow": 0}},
            "states_sent": 5758,
            "tracking_rms": [0.002, 0.004, 0.0], "tracking_max": [0.009, 0.006, 0.0],
            "hard_stop_hits": 0, "faults": [], "fault_counts": {"watchdog": 0},
            "loop": {"late_p99_us": 70.0},
        })
    }

    fn collected() -> Collected {
        let pct = |p50, p90, p99| Percentiles {
            count: 6000,
            p50,
            p90,
            p99,
            p999: p99,
            max: p99,
        };
        Collected {
            run: RunInfo {
                duration_s: 60.0,
                ran_s: 60.0,
                profile: PROFILES[1],
                seed: 1,
                seeds: Seeds::from(1),
                load_threads: 0,
                cpus: 2,
                load_average: [None, None],
                demo_hz: 1.0,
                demo_omega: std::f64::consts::TAU,
                interrupted: false,
                problem: None,
            },
            status: status(),
            sim: sim(),
            probe: ProbeReport {
                timing: LoopSummary {
                    ticks: 5995,
                    overruns: 4,
                    missed: 5,
                    period_error: pct(1_000, 20_000, 900_000),
                    lateness: pct(900, 25_000, 700_000),
                    exec_cpu: pct(60_000, 70_000, 150_000),
                    ..LoopSummary::default()
                },
                work_steps: 4_000,
                fifo: true,
                mlock: true,
            },
            feed: FeedCounts {
                generated: 6000,
                skipped: 0,
                sent: 5760,
                send_errors: 0,
                injected: rhythm_sim::faults::InjectorStats {
                    offered: 6000,
                    dropped: 300,
                    duplicated: 60,
                    reordered: 60,
                    overflow: 0,
                },
            },
            learning: vec![LearningPhase {
                from_s: 1.0,
                to_s: 12.0,
                locked: true,
                omega: Some(6.3),
                error_pct: Some(-0.05),
            }],
            commands: Commands::default(),
            memory: Memories {
                daemon: Growth::between(
                    Some(Memory {
                        rss_kib: 40_000,
                        hwm_kib: 40_000,
                    }),
                    Some(Memory {
                        rss_kib: 40_100,
                        hwm_kib: 40_200,
                    }),
                ),
                sim: Growth::between(
                    Some(Memory {
                        rss_kib: 9_000,
                        hwm_kib: 9_000,
                    }),
                    Some(Memory {
                        rss_kib: 9_000,
                        hwm_kib: 9_000,
                    }),
                ),
                soak: Growth::default(),
            },
            completed: true,
        }
    }

    #[test]
    fn figures_come_from_the_status_the_sim_report_and_the_probe() {
        let r = Report::new(collected());
        assert_eq!(r.daemon_loop.late_us, [1.0, 30.0, 800.0, 9000.0, 30000.0]);
        assert_eq!(r.probe.late_us[..3], [1.0, 25.0, 700.0]);
        assert_eq!(r.links.input.dropped, 300 + (5760 - 5700));
        assert_eq!(r.links.input.rejected, 2);
        assert_eq!(r.links.targets.received, 5990);
        assert_eq!(r.links.targets.dropped, 290 + 56);
        assert_eq!(r.links.states.dropped, 300 + (5758 - 5600));
        assert_eq!(r.links.states.late, None);
        assert_eq!(r.robot.servo_error_mrad, [4.0, 9.0]);
        assert_eq!(r.memory.daemon.growth_kib, Some(100));
        assert_eq!(r.checkpoints, 14);
        // 0.925 < (1 − (299 + 57)/5990)(1 − 5/6000) − 0.01 = 0.9298 (57 held behind their
        // successor): the success bound is broken, and only it.
        assert_eq!(r.broken, vec!["success_rate".to_owned()]);
        assert!(!r.pass);
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains("\"loop\":{\"ticks\":5990"), "{text}");
        assert_eq!(r.bound_lines().len(), r.bounds.len());
    }

    #[test]
    fn a_run_without_figures_breaks_its_bounds() {
        let mut c = collected();
        c.status = None;
        c.sim = Value::Null;
        c.completed = false;
        let r = Report::new(c);
        for name in ["late_p50", "cpu_p999", "success_rate", "completed"] {
            assert!(r.broken.iter().any(|b| b == name), "{name}: {:?}", r.broken);
        }
    }
}
