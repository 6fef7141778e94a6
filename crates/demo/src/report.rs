//! The reports the demonstrations write as `report.json`: every one has its `scenario`, `ok` and
//! `checks` (what, asked, measured, tolerance, ok), beside the figures of its own.

use crate::rig::{Finished, Settled};
use rhythm_daemon::status::Status;
use serde::Serialize;

/// A replayed frequency against the taught or demonstrated one, relative.
pub const FREQUENCY_TOLERANCE: f64 = 0.04;
/// A replayed amplitude against the taught or demonstrated one, relative.
pub const AMPLITUDE_TOLERANCE: f64 = 0.12;
/// A modulation's ratio (Ω ×2, r ×1.3), relative.
pub const RATIO_TOLERANCE: f64 = 0.03;

/// One entry of a report's `checks`: ok when `measured` lies within `tolerance` of `asked`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// What is checked, with its unit.
    pub what: String,
    /// The value asked for.
    pub asked: f64,
    /// The value measured (NaN, written as null, when it could not be).
    pub measured: f64,
    /// How far `measured` may lie from `asked`.
    pub tolerance: f64,
    /// Whether it does.
    pub ok: bool,
}

impl Check {
    /// `measured` against `asked` ± `tolerance`; never ok when `measured` is not finite.
    pub fn new(what: impl Into<String>, asked: f64, measured: f64, tolerance: f64) -> Check {
        let ok = measured.is_finite() && (measured - asked).abs() <= tolerance;
        Check {
            what: what.into(),
            asked,
            measured,
            tolerance,
            ok,
        }
    }
}

/// The report of a scenario: what every one has, and its own figures `F` beside them.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport<F> {
    /// The scenario's name (`figure8`, `kinesthetic`, `drumming`).
    pub scenario: &'static str,
    /// Whether every check passed.
    pub ok: bool,
    /// The checks.
    pub checks: Vec<Check>,
    /// When every clock locked first, s after learning began.
    pub lock_s: Option<f64>,
    /// When the learner settled, s after learning began.
    pub settled_s: Option<f64>,
    /// The daemon's last status.
    pub status: Status,
    /// The joint server's report.
    pub simulator: Option<rhythm_sim::Report>,
    /// The scenario's own figures.
    #[serde(flatten)]
    pub figures: F,
}

impl<F> ScenarioReport<F> {
    /// The report of `scenario` from its verdict `ok`, its checks, when it settled, what the
    /// run left, and its own figures.
    pub fn new(
        scenario: &'static str,
        ok: bool,
        checks: Vec<Check>,
        settled: Settled,
        finished: Finished,
        figures: F,
    ) -> Self {
        ScenarioReport {
            scenario,
            ok,
            checks,
            lock_s: settled.lock_s,
            settled_s: settled.settled_s,
            status: finished.last,
            simulator: finished.simulator,
            figures,
        }
    }
}

impl<F: Serialize> ScenarioReport<F> {
    /// The report as written to `report.json`: pretty JSON, its keys in alphabetical order.
    pub fn to_json(&self) -> serde_json::Result<String> {
        Ok(format!("{:#}\n", serde_json::to_value(self)?))
    }
}

/// Whether every check passed.
pub fn all_ok(checks: &[Check]) -> bool {
    checks.iter().all(|c| c.ok)
}

/// Checks that the joint server clamped no target (none was beyond a limit) and that the
/// daemon's final limit check changed none.
pub fn safety_checks(simulator: Option<&rhythm_sim::Report>, last: &Status) -> [Check; 3] {
    let count = |n: Option<u64>| n.map_or(f64::NAN, |n| n as f64);
    [
        Check::new(
            "targets the joint server clamped at a position limit",
            0.0,
            count(simulator.map(|r| r.targets.clamped_position)),
            0.0,
        ),
        Check::new(
            "targets the joint server clamped at a velocity limit",
            0.0,
            count(simulator.map(|r| r.targets.clamped_velocity)),
            0.0,
        ),
        Check::new(
            "targets the daemon's final limit check changed",
            0.0,
            count(last.targets.map(|t| t.limit_clamps)),
            0.0,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_is_ok_within_its_tolerance_and_never_for_nan() {
        assert!(Check::new("x", 1.0, 1.05, 0.1).ok);
        assert!(!Check::new("x", 1.0, 1.2, 0.1).ok);
        assert!(!Check::new("x", 1.0, f64::NAN, 0.1).ok);
        let json = serde_json::to_value(Check::new("x", 1.0, f64::NAN, 0.1)).unwrap();
        assert_eq!(json["measured"], serde_json::Value::Null);
        assert_eq!(json["what"], "x");
    }
}
