//! The human-readable form of `rhythm ctl status`: the daemon's [`Status`] as aligned lines,
//! every figure by name and with its unit (`--json` prints the JSON itself).

use rhythm_daemon::status::{Micros, PortStatus, Status, TrackingError};
use std::fmt::Write as _;

/// The width of the label column.
const LABEL: usize = 12;

/// `status` as a few aligned lines, one per section the reply carried.
pub fn summary(status: &Status) -> String {
    let mut out = String::new();
    let mut line = |label: &str, text: String| {
        let _ = writeln!(out, "{label:<LABEL$}{text}");
    };
    let learned = if status.learned {
        "learned"
    } else {
        "nothing learned"
    };
    line("mode", format!("{}, {learned}", status.mode));
    let age = match status.input_age_ms {
        Some(ms) => format!(", newest sample {ms} ms ago"),
        None => String::new(),
    };
    line("demo", format!("{}{age}", status.demo));
    let clocks: Vec<String> = status
        .omega
        .iter()
        .zip(&status.locked)
        .map(|(&omega, &locked)| {
            let lock = if locked { "locked" } else { "not locked" };
            let hz = omega / std::f64::consts::TAU;
            format!("{omega:.3} rad/s ({hz:.3} Hz, {lock})")
        })
        .collect();
    line("Ω", list(&clocks, "no clock"));
    line("quality", status.verdict.clone());
    line("learn error", numbers(&status.learning_error, "per DOF"));
    line("goal g", numbers(&status.g, "per DOF"));
    line("amplitude r", numbers(&status.r, "per DOF"));
    let ranges: Vec<String> = status
        .range
        .iter()
        .map(|r| match r {
            Some([lo, hi]) => format!("[{lo}, {hi}]"),
            None => "settling".into(),
        })
        .collect();
    line("range", list(&ranges, "no DOF"));
    if let Some(robot) = &status.robot {
        let age = match robot.age_ms {
            Some(ms) => format!(", joint state {ms} ms ago"),
            None => String::new(),
        };
        line(
            "robot",
            format!(
                "{}{age}; status {}; faults {}",
                robot.link,
                list(&robot.status, "none"),
                list(&robot.faults, "none")
            ),
        );
    }
    let t = &status.timing;
    let scheduling = if t.fifo {
        "SCHED_FIFO"
    } else {
        "normal scheduling"
    };
    line(
        "loop",
        format!(
            "ticks {}, overruns {}, missed {}, {scheduling}",
            t.ticks, t.overruns, t.missed
        ),
    );
    line("  cpu", micros(&t.cpu_us));
    line("  exec", micros(&t.exec_us));
    line("  late", micros(&t.late_us));
    line("  period ±", micros(&t.period_err_us));
    if let Some(l) = &status.learner {
        let why = counters(&[
            ("nan", l.why.nan),
            ("range", l.why.range),
            ("learner", l.why.learner),
        ]);
        let steps = counters(&[
            ("ticks", l.ticks),
            ("learned", l.learned),
            ("catch_up", l.catch_up),
            ("dropped", l.dropped),
            ("settling", l.settling),
            ("rejected", l.rejected),
        ]);
        line("learner", format!("{steps} ({why})"));
    }
    if let Some(t) = &status.targets {
        line(
            "targets",
            counters(&[
                ("sent", t.sent),
                ("limit_clamps", t.limit_clamps),
                ("ik_failed", t.ik_failed),
                ("resyncs", t.resyncs),
            ]),
        );
    }
    if let Some(t) = &status.tracking {
        line("tracking", tracking("joint", &t.joint_mrad, "mrad"));
        line("", tracking("hand", &t.hand_mm, "mm"));
    }
    if let Some(i) = &status.input {
        line(
            "input",
            counters(&[
                ("held", i.held),
                ("dup", i.dup),
                ("late", i.late),
                ("unknown", i.unknown),
                ("restarts", i.restarts),
                ("foreign", i.foreign),
            ]),
        );
    }
    if let Some(p) = &status.ports {
        line("ports", port("input", &p.input));
        line("", port("joint_state", &p.joint_state));
        line("", port("control", &p.control));
    }
    if let Some(r) = &status.record {
        line(
            "record",
            counters(&[("ticks", r.ticks), ("dropped", r.dropped)]),
        );
    }
    if let Some(r) = &status.ros2 {
        line(
            "ros2",
            counters(&[
                ("ticks", r.ticks),
                ("dropped", r.dropped),
                ("samples", r.samples),
                ("commands", r.commands),
                ("commands_refused", r.commands_refused),
            ]),
        );
    }
    line("checkpoints", status.checkpoints.to_string());
    if status.truncated {
        line(
            "",
            "(sections left out to fit one reply; `--json` shows what came)".into(),
        );
    }
    out
}

/// `items` joined by `, `, or `empty`.
fn list(items: &[String], empty: &str) -> String {
    if items.is_empty() {
        empty.to_owned()
    } else {
        items.join(", ")
    }
}

/// Per-DOF figures joined by `, ` (`null` for a figure that is not a number).
fn numbers(xs: &[f64], what: &str) -> String {
    let shown: Vec<String> = xs
        .iter()
        .map(|x| match x.is_finite() {
            true => x.to_string(),
            false => "null".into(),
        })
        .collect();
    format!("{} ({what})", list(&shown, "none"))
}

/// Named counters, `name value` joined by `, `.
fn counters(named: &[(&str, u64)]) -> String {
    let shown: Vec<String> = named.iter().map(|(n, v)| format!("{n} {v}")).collect();
    shown.join(", ")
}

/// Percentiles of a duration with their unit.
fn micros(m: &Micros) -> String {
    format!(
        "p50 {} µs, p90 {} µs, p99 {} µs, p99.9 {} µs, max {} µs",
        m.p50, m.p90, m.p99, m.p999, m.max
    )
}

/// Percentiles of a tracking error with their unit.
fn tracking(what: &str, e: &TrackingError, unit: &str) -> String {
    format!(
        "{what} p50 {} {unit}, p99 {} {unit}, max {} {unit}",
        e.p50, e.p99, e.max
    )
}

/// One port's datagram counts.
fn port(name: &str, p: &PortStatus) -> String {
    format!(
        "{name}: {}",
        counters(&[
            ("received", p.rx),
            ("taken", p.ok),
            ("refused", p.refused),
            ("sent", p.tx),
            ("send errors", p.tx_err),
        ])
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A real daemon's status: one clock, two DOF, no robot yet.
    const SAMPLE: &str = r#"{"mode":"learn","learned":false,"omega":[6.2832],"locked":[false],
        "learning_error":[0.0,0.0],"verdict":"too_short","g":[0.0,0.0],"r":[1.0,1.0],
        "range":[null,[-0.5,0.5]],"demo":"none","input_age_ms":null,
        "robot":{"link":"waiting","age_ms":null,"status":[],"faults":["WATCHDOG"]},
        "loop":{"ticks":301,"fifo":true,"period_err_us":{"p50":0,"p90":0,"p99":90,"p999":880,"max":880},
        "late_us":{"p50":0,"p90":0,"p99":0,"p999":880,"max":880},
        "exec_us":{"p50":32,"p90":37,"p99":45,"p999":47,"max":47},
        "cpu_us":{"p50":29,"p90":33,"p99":41,"p999":42,"max":42}},
        "learner":{"ticks":300,"why":{"nan":2}},"targets":{},"input":{},
        "ports":{"input":{},"joint_state":{},"control":{"rx":3,"ok":3}},"record":{},"checkpoints":4}"#;

    #[test]
    fn every_figure_is_named_and_aligned() {
        let status: Status = serde_json::from_str(SAMPLE).unwrap();
        let text = summary(&status);
        let lines: Vec<&str> = text.lines().collect();
        for (label, shown) in [
            ("mode", "learn, nothing learned"),
            ("Ω", "6.283 rad/s (1.000 Hz, not locked)"),
            ("quality", "too_short"),
            ("range", "settling, [-0.5, 0.5]"),
            ("robot", "waiting; status none; faults WATCHDOG"),
            ("loop", "ticks 301, overruns 0, missed 0, SCHED_FIFO"),
            (
                "  cpu",
                "p50 29 µs, p90 33 µs, p99 41 µs, p99.9 42 µs, max 42 µs",
            ),
            ("learner", "ticks 300, learned 0"),
            ("learner", "(nan 2, range 0, learner 0)"),
            ("checkpoints", "4"),
        ] {
            let line = lines
                .iter()
                .find(|l| l.starts_with(label) && l.contains(shown))
                .unwrap_or_else(|| panic!("no `{label}` line with `{shown}` in\n{text}"));
            let value = line.chars().skip(LABEL).collect::<String>();
            assert!(value.starts_with(|c: char| !c.is_whitespace()), "{line}");
        }
        assert!(
            lines
                .iter()
                .any(|l| l.contains("control: received 3, taken 3"))
        );
        assert!(
            !text.contains("ros2") && !text.contains("left out"),
            "{text}"
        );
        let truncated = Status {
            truncated: true,
            ..status
        };
        assert!(summary(&truncated).contains("--json"));
    }
}
