//! Sensor drop-outs and spikes: samples far outside the range a DOF has recently moved in, which
//! the learner sets aside so that they neither break the clock's lock nor enter the weights.
//!
//! The rule is unit-free: a sample is an outlier when it lies beyond the envelope of the recently
//! accepted samples by more than [`REACH`] times the envelope's width. The envelope's top and
//! bottom are the extremes of the accepted samples, relaxing towards their running mean with a
//! time constant of [`ENVELOPE_PERIODS`] periods, so that a movement that grows is followed
//! within a cycle or two (each cycle may reach [`REACH`] further) while a sample that jumps by
//! several times the movement's size is refused. A run of outliers longer than
//! [`NEW_LEVEL_PERIODS`] periods is a new level, not a fault: the envelope starts again there.

/// How far beyond the envelope a sample may lie, in envelope widths, and still be a sample.
pub const REACH: f64 = 0.5;

/// The envelope relaxes towards the mean with this time constant, in periods.
pub const ENVELOPE_PERIODS: f64 = 3.0;

/// Samples accepted before the rule applies, in periods (the envelope must have seen a cycle).
pub const WARM_UP_PERIODS: f64 = 1.5;

/// A run of outliers up to this many periods is bridged by the last accepted sample (the clock
/// keeps its lock); a longer one is a gap in the input.
pub const HOLD_PERIODS: f64 = 0.125;

/// Outliers in a row beyond this many periods start the envelope again at the new level.
pub const NEW_LEVEL_PERIODS: f64 = 2.0;

/// The envelope of one DOF's accepted samples.
#[derive(Debug, Clone, Default)]
pub struct Envelope {
    mean: f64,
    hi: f64,
    lo: f64,
    /// Time accepted since the envelope (re)started, s.
    seen: f64,
    /// Time of the current run of outliers, s.
    run: f64,
    /// The last accepted sample.
    last: f64,
}

impl Envelope {
    /// Judges sample `y`, taken `dt` s after the previous one, of a movement with period
    /// `period` s: true if it is an outlier. Accepted samples widen or relax the envelope.
    pub fn is_outlier(&mut self, y: f64, dt: f64, period: f64) -> bool {
        if self.seen == 0.0 {
            self.restart(y);
        }
        let width = self.hi - self.lo;
        let warm = self.seen >= WARM_UP_PERIODS * period;
        let beyond = y > self.hi + REACH * width || y < self.lo - REACH * width;
        if warm && width > 0.0 && beyond {
            self.run += dt;
            if self.run > NEW_LEVEL_PERIODS * period {
                self.restart(y);
            } else {
                return true;
            }
        }
        self.run = 0.0;
        self.seen += dt;
        self.last = y;
        let a = (dt / (ENVELOPE_PERIODS * period)).min(1.0);
        self.mean += a * (y - self.mean);
        self.hi = y.max(self.hi + a * (self.mean - self.hi));
        self.lo = y.min(self.lo + a * (self.mean - self.lo));
        false
    }

    /// The last accepted sample: what stands in for an outlier.
    pub fn last(&self) -> f64 {
        self.last
    }

    fn restart(&mut self, y: f64) {
        *self = Self {
            mean: y,
            hi: y,
            lo: y,
            seen: f64::MIN_POSITIVE,
            run: 0.0,
            last: y,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn run(f: impl Fn(f64) -> f64, seconds: f64) -> Vec<usize> {
        let mut e = Envelope::default();
        (0..(seconds / 0.01) as usize)
            .filter(|&k| e.is_outlier(f(k as f64 * 0.01), 0.01, 1.0))
            .collect()
    }

    #[test]
    fn a_movement_and_its_growth_are_never_outliers() {
        // A pulse-like wave (peak 4 × its RMS), in any units, growing to three times its size
        // over ten seconds.
        for (scale, offset) in [(1.0, 0.0), (1e-3, 5.0), (400.0, 512.0)] {
            let pulse = |t: f64| {
                let grow = 1.0 + 2.0 * (t / 10.0).min(1.0);
                offset + scale * grow * (0.5 * (TAU * t).sin()).exp().powi(4)
            };
            assert!(run(pulse, 20.0).is_empty(), "scale {scale}");
        }
    }

    #[test]
    fn drop_outs_and_spikes_are_outliers_and_a_new_level_is_followed() {
        let spikes = [500, 733, 1210];
        let signal = |t: f64| {
            let k = (t / 0.01).round() as usize;
            if spikes.contains(&k) {
                if k == 733 { 0.0 } else { 2000.0 }
            } else {
                500.0 + 100.0 * (TAU * t).sin()
            }
        };
        assert_eq!(run(signal, 15.0), spikes);
        // A step to a level 10 widths away: outliers for two periods, then the new level.
        let step = |t: f64| {
            if t < 5.0 {
                (TAU * t).sin()
            } else {
                20.0 + (TAU * t).sin()
            }
        };
        let flagged = run(step, 12.0);
        assert!(
            flagged.len() > 150 && flagged.len() <= 201,
            "{}",
            flagged.len()
        );
        assert!(flagged.iter().all(|&k| (500..=701).contains(&k)));
    }
}
