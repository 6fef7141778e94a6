//! How good a learned movement is, and whether it is usable: the figures a primitive carries
//! (time to lock, periods learned while locked, Ω's spread, the fit's residual, outliers) and the
//! verdict on them.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A demonstration shorter than this, s, is not enough to find a period and learn a shape.
pub const MIN_SECONDS: f64 = 3.0;

/// A primitive is usable once its clocks have been locked for at least this many periods.
pub const MIN_LOCKED_PERIODS: f64 = 3.0;

/// What was learned, measured while learning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quality {
    /// Seconds of demonstration learned from.
    pub seconds: f64,
    /// Seconds of demonstration before every clock had locked; None if one never did.
    pub time_to_lock: Option<f64>,
    /// Periods learned while locked (of the clock with the fewest).
    pub periods_locked: f64,
    /// Ω's standard deviation over its mean while locked (of the clock with the largest).
    pub omega_spread: f64,
    /// Per DOF, in order.
    pub dofs: Vec<DofQuality>,
    /// Whether the primitive can be used, and if not, why.
    pub verdict: Verdict,
}

/// What was learned of one DOF.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofQuality {
    /// RMS of the on-line fit's residual (the forcing target less the learned forcing term
    /// before each update) over about the last memory of the fit, as a share of the target's
    /// RMS: 0 is a perfect fit, 1 is no fit at all.
    pub residual: f64,
    /// Samples set aside as outliers (drop-outs and spikes), neither learned nor seen by the
    /// clock.
    pub outliers: u64,
}

/// Whether a learned primitive can be used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Verdict {
    /// Locked for long enough: the primitive replays the demonstration.
    Usable,
    /// The demonstration is shorter than [`MIN_SECONDS`].
    TooShort {
        /// Its length, s.
        seconds: f64,
        /// The minimum, s.
        minimum: f64,
    },
    /// The input repeats, but faster than the range the clock looks in.
    AboveRange {
        /// The frequency it repeats at, Hz.
        hz: f64,
        /// The highest fundamental looked for, Hz.
        max_hz: f64,
    },
    /// No period was found: noise, a constant, a drift, or a movement slower than the range.
    Aperiodic {
        /// The lowest fundamental looked for, Hz.
        min_hz: f64,
    },
    /// A period was found, but the clock never agreed with it for long enough to lock.
    NeverLocked,
    /// Locked, but for fewer than [`MIN_LOCKED_PERIODS`] periods.
    LockedTooShort {
        /// Periods learned while locked.
        periods: f64,
        /// The minimum.
        minimum: f64,
    },
}

impl Quality {
    /// The quality of nothing learned yet, for `n_dof` DOF (a buffer to fill).
    pub fn blank(n_dof: usize) -> Self {
        Self {
            seconds: 0.0,
            time_to_lock: None,
            periods_locked: 0.0,
            omega_spread: 0.0,
            dofs: vec![DofQuality::default(); n_dof],
            verdict: Verdict::TooShort {
                seconds: 0.0,
                minimum: MIN_SECONDS,
            },
        }
    }
}

impl Verdict {
    /// The verdict's name, as in its JSON (`"usable"`, `"never_locked"`, …).
    pub fn kind(&self) -> &'static str {
        match self {
            Verdict::Usable => "usable",
            Verdict::TooShort { .. } => "too_short",
            Verdict::AboveRange { .. } => "above_range",
            Verdict::Aperiodic { .. } => "aperiodic",
            Verdict::NeverLocked => "never_locked",
            Verdict::LockedTooShort { .. } => "locked_too_short",
        }
    }

    /// Whether the primitive can be used.
    pub fn usable(&self) -> bool {
        *self == Verdict::Usable
    }
}

impl fmt::Display for Verdict {
    /// One line: what is wrong, or "usable".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Verdict::Usable => write!(f, "usable"),
            Verdict::TooShort { seconds, minimum } => write!(
                f,
                "the demonstration is {seconds:.2} s long, shorter than the {minimum} s needed"
            ),
            Verdict::AboveRange { hz, max_hz } => write!(
                f,
                "the input repeats at {hz:.2} Hz, above the highest fundamental looked for \
                 ({max_hz} Hz, learner.canonical.robust.max_frequency)"
            ),
            Verdict::Aperiodic { min_hz } => write!(
                f,
                "aperiodic: no period found (noise, a constant, a drift, or a movement slower \
                 than {min_hz} Hz, learner.canonical.robust.min_frequency)"
            ),
            Verdict::NeverLocked => write!(
                f,
                "never locked: a period was seen, but the clock never agreed with it for long \
                 enough"
            ),
            Verdict::LockedTooShort { periods, minimum } => write!(
                f,
                "locked for only {periods:.1} periods (at least {minimum} are needed)"
            ),
        }
    }
}

impl fmt::Display for Quality {
    /// One line of figures.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.time_to_lock {
            Some(t) => write!(f, "locked after {t:.1} s")?,
            None => write!(f, "never locked")?,
        }
        write!(
            f,
            ", {:.1} periods learned while locked, Ω spread {:.1} %",
            self.periods_locked,
            100.0 * self.omega_spread
        )?;
        let residual = self
            .dofs
            .iter()
            .map(|d| format!("{:.1}", 100.0 * d.residual))
            .collect::<Vec<_>>()
            .join("/");
        let outliers: u64 = self.dofs.iter().map(|d| d.outliers).sum();
        write!(
            f,
            ", fit residual {residual} % of the target, {outliers} outliers ignored"
        )
    }
}

/// The running figures of one clock while learning.
#[derive(Debug, Clone, Default)]
pub(crate) struct ClockRecord {
    /// Learning ticks before the first lock, if it came.
    pub(crate) first_lock: Option<u64>,
    /// Periods learned while locked: Σ Ω·dt/2π over locked ticks.
    pub(crate) cycles: f64,
    /// Welford's running mean and sum of squared deviations of Ω over locked ticks.
    count: u64,
    mean: f64,
    m2: f64,
}

impl ClockRecord {
    /// Records one learning tick: the tick's index among learning ticks, Ω and the lock.
    pub(crate) fn push(&mut self, tick: u64, omega: f64, locked: bool, dt: f64) {
        if !locked {
            return;
        }
        self.first_lock.get_or_insert(tick);
        self.cycles += omega * dt / std::f64::consts::TAU;
        self.count += 1;
        let d = omega - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (omega - self.mean);
    }

    /// Ω's standard deviation over its mean while locked.
    pub(crate) fn spread(&self) -> f64 {
        if self.count < 2 || self.mean <= 0.0 {
            return 0.0;
        }
        (self.m2 / (self.count - 1) as f64).sqrt() / self.mean
    }
}

/// The running figures of one DOF's fit.
#[derive(Debug, Clone, Default)]
pub(crate) struct DofRecord {
    /// Exponentially weighted mean squares of the residual and of the target.
    residual_ms: f64,
    target_ms: f64,
    pub(crate) outliers: u64,
}

impl DofRecord {
    /// Records one update of the fit: the target and the prediction before it, weighted into the
    /// running means with `a` (the weight of the new term).
    pub(crate) fn push(&mut self, target: f64, predicted: f64, a: f64) {
        let e = target - predicted;
        self.residual_ms += a * (e * e - self.residual_ms);
        self.target_ms += a * (target * target - self.target_ms);
    }

    /// The residual's RMS over the target's (1 before anything was fitted).
    pub(crate) fn residual(&self) -> f64 {
        if self.target_ms > 0.0 {
            (self.residual_ms / self.target_ms).sqrt()
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_is_the_standard_deviation_over_the_mean() {
        let mut c = ClockRecord::default();
        // Ω alternating 9 and 11 while locked: mean 10, standard deviation (n − 1) ≈ 1.
        for k in 0..1000 {
            c.push(k, if k % 2 == 0 { 9.0 } else { 11.0 }, true, 0.01);
        }
        c.push(1000, 100.0, false, 0.01);
        assert!((c.spread() - 0.1).abs() < 1e-3, "{}", c.spread());
        assert_eq!(c.first_lock, Some(0));
        assert!((c.cycles - 1000.0 * 10.0 * 0.01 / std::f64::consts::TAU).abs() < 1e-9);
    }

    #[test]
    fn verdicts_read_as_one_line_and_round_trip() {
        let v = Verdict::AboveRange {
            hz: 20.0,
            max_hz: 6.0,
        };
        assert!(v.to_string().contains("20.00 Hz"), "{v}");
        let json = serde_json::to_string(&v).unwrap();
        assert_eq!(serde_json::from_str::<Verdict>(&json).unwrap(), v);
        assert!(Verdict::Usable.usable() && !Verdict::NeverLocked.usable());
    }
}
