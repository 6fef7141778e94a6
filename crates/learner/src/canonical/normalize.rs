//! On-line normalisation of the input, so that the canonical system's gains are unit-free:
//! u = (y − m)/s with a running offset m and scale s, and a measure of whether the input still moves.
//!
//! m and s² are exponential moving averages with a time constant of a few periods of the
//! fundamental (set by the caller as its estimate improves), so a slow drift of the offset or the
//! amplitude is followed while the oscillation itself is not averaged away. They are corrected
//! for their start from zero (divided by the weight accumulated so far), so u is of unit size
//! from the first period on rather than after a few windows. "Still moving" compares
//! the power of the sample-to-sample increments over the last tenth of the window with its
//! long-term level: a hand that stops is noticed within that fraction of a period.

/// Running offset, scale and motion of one input signal.
#[derive(Debug, Clone)]
pub struct Normalizer {
    dt: f64,
    started: bool,
    /// Raw (uncorrected) averages of y and of (y − m)², and the weight they have accumulated.
    sum_mean: f64,
    sum_var: f64,
    weight: f64,
    mean: f64,
    var: f64,
    last: f64,
    /// Increment power over a short and a long window.
    motion_short: f64,
    motion_long: f64,
    /// Per-tick decay factors of the averages.
    a_mean: f64,
    a_short: f64,
    a_long: f64,
}

impl Normalizer {
    /// A normaliser for samples every `dt` s, averaging over `window` s.
    pub fn new(dt: f64, window: f64) -> Self {
        let mut n = Self {
            dt,
            started: false,
            sum_mean: 0.0,
            sum_var: 0.0,
            weight: 0.0,
            mean: 0.0,
            var: 0.0,
            last: 0.0,
            motion_short: 0.0,
            motion_long: 0.0,
            a_mean: 0.0,
            a_short: 0.0,
            a_long: 0.0,
        };
        n.set_window(window);
        n
    }

    /// Sets the averaging window, s: a few periods of the fundamental.
    pub fn set_window(&mut self, window: f64) {
        self.a_mean = (-self.dt / window).exp();
        self.a_long = self.a_mean;
        // The motion check looks at the last tenth of the window (a fraction of a period).
        self.a_short = (-self.dt * 10.0 / window).exp();
    }

    /// Adds a sample and returns it normalised.
    #[inline]
    pub fn push(&mut self, y: f64) -> f64 {
        if !self.started {
            self.started = true;
            self.last = y;
        }
        let a = self.a_mean;
        self.weight = a * self.weight + (1.0 - a);
        self.sum_mean = a * self.sum_mean + (1.0 - a) * y;
        self.mean = self.sum_mean / self.weight;
        let d = y - self.mean;
        self.sum_var = a * self.sum_var + (1.0 - a) * d * d;
        self.var = self.sum_var / self.weight;
        let step = y - self.last;
        self.last = y;
        let p = step * step;
        self.motion_short = self.a_short * self.motion_short + (1.0 - self.a_short) * p;
        self.motion_long = self.a_long * self.motion_long + (1.0 - self.a_long) * p;
        let s = self.var.sqrt();
        // A scale of exactly zero (a constant) gives u = 0, not a division by zero.
        if s > f64::MIN_POSITIVE * 1e6 && s > 1e-12 * self.mean.abs() {
            d / s
        } else {
            0.0
        }
    }

    /// The running offset m, in the input's units.
    pub fn offset(&self) -> f64 {
        self.mean
    }

    /// The running scale s (RMS about the offset), in the input's units.
    pub fn scale(&self) -> f64 {
        self.var.sqrt()
    }

    /// Recent motion relative to the long-term level: about 1 while moving, → 0 once stopped.
    pub fn motion(&self) -> f64 {
        if self.motion_long > 0.0 {
            self.motion_short / self.motion_long
        } else {
            0.0
        }
    }

    /// Forgets everything (a gap in the input).
    pub fn reset(&mut self) {
        self.started = false;
        self.sum_mean = 0.0;
        self.sum_var = 0.0;
        self.weight = 0.0;
        self.var = 0.0;
        self.motion_short = 0.0;
        self.motion_long = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn the_output_is_the_same_in_any_units() {
        let signal = |t: f64| (TAU * t).sin() + 0.3 * (2.0 * TAU * t).cos();
        let run = |scale: f64, offset: f64| -> Vec<f64> {
            let mut n = Normalizer::new(0.01, 3.0);
            (0..2000)
                .map(|k| n.push(offset + scale * signal(k as f64 * 0.01)))
                .collect()
        };
        let reference = run(1.0, 0.0);
        for (scale, offset) in [(1e-3, 10e-3), (1e3, -1e4), (640.0, 480.0)] {
            let u = run(scale, offset);
            for (a, b) in u.iter().zip(&reference).skip(500) {
                assert!(
                    (a - b).abs() < 1e-6,
                    "scale {scale}, offset {offset}: {a} vs {b}"
                );
            }
        }
        let mut n = Normalizer::new(0.01, 3.0);
        let u: Vec<f64> = (0..3000).map(|k| n.push(signal(k as f64 * 0.01))).collect();
        let rms = (u[1000..].iter().map(|x| x * x).sum::<f64>() / 2000.0).sqrt();
        assert!((rms - 1.0).abs() < 0.1, "rms {rms}");
    }

    #[test]
    fn a_constant_gives_zero_and_a_stop_is_noticed() {
        let mut n = Normalizer::new(0.01, 3.0);
        for _ in 0..500 {
            assert_eq!(n.push(42.0), 0.0);
        }
        let mut n = Normalizer::new(0.01, 3.0);
        for k in 0..1000 {
            n.push((TAU * k as f64 * 0.01).sin());
        }
        assert!(n.motion() > 0.5);
        for _ in 0..100 {
            n.push(0.0);
        }
        // One period after the stop (the window is three periods).
        assert!(n.motion() < 0.1, "{}", n.motion());
    }
}
