//! The demonstration's mean over its last period: the anchor g when `output.anchor = "offset"`.
//!
//! A mean over exactly one period contains no trace of the oscillation, whatever its waveform, so
//! the baseline follows a drifting offset without rippling at the fundamental. The period comes
//! from the clock; its fractional part is interpolated. A running sum over a window that grows or
//! shrinks by whole samples costs O(1) per tick; it is recomputed from the samples once per lap
//! of the ring so that rounding cannot accumulate.

/// Mean over the last period of one DOF's samples.
#[derive(Debug, Clone)]
pub struct PeriodMean {
    ring: Box<[f64]>,
    head: usize,
    count: usize,
    /// Σ of the last `len` samples.
    sum: f64,
    len: usize,
    since_recompute: usize,
}

impl PeriodMean {
    /// Room for periods up to `max_ticks` ticks.
    pub fn new(max_ticks: usize) -> Self {
        Self {
            ring: vec![0.0; max_ticks.max(2) + 2].into(),
            head: 0,
            count: 0,
            sum: 0.0,
            len: 0,
            since_recompute: 0,
        }
    }

    /// The sample `ago` ticks before the newest (0: newest).
    #[inline]
    fn at(&self, ago: usize) -> f64 {
        let n = self.ring.len();
        let i = self.head + n - 1 - ago;
        self.ring[if i >= n { i - n } else { i }]
    }

    /// Adds the newest sample.
    pub fn push(&mut self, y: f64) {
        let n = self.ring.len();
        if self.len > 0 && self.len == self.count.min(n - 1) && self.count >= n - 1 {
            // The window is as long as the ring allows: its oldest sample is about to go.
            self.sum -= self.at(self.len - 1);
            self.len -= 1;
        }
        self.ring[self.head] = y;
        self.head += 1;
        if self.head == n {
            self.head = 0;
        }
        self.count += 1;
        self.sum += y;
        self.len += 1;
        self.since_recompute += 1;
        if self.since_recompute >= n {
            self.since_recompute = 0;
            self.sum = (0..self.len).map(|k| self.at(k)).sum();
        }
    }

    /// The mean over the last `period` ticks (fractional), or over all samples if fewer.
    pub fn mean(&mut self, period: f64) -> f64 {
        let n = self.ring.len();
        let available = self.count.min(n - 1);
        if available == 0 {
            return 0.0;
        }
        let period = period.clamp(1.0, (available - 1).max(1) as f64);
        // A truncating cast is the floor of a positive number (no library call).
        let whole = (period as usize).clamp(1, available);
        while self.len > whole {
            self.sum -= self.at(self.len - 1);
            self.len -= 1;
        }
        while self.len < whole {
            self.sum += self.at(self.len);
            self.len += 1;
        }
        let frac = period - whole as f64;
        if frac > 0.0 && whole < available {
            (self.sum + frac * self.at(whole)) / period
        } else {
            self.sum / whole as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn the_mean_over_a_period_has_no_ripple() {
        let mut m = PeriodMean::new(400);
        let period = 73.4; // ticks
        let mut worst = 0.0f64;
        for k in 0..5000 {
            let phase = TAU * k as f64 / period;
            m.push(2.5 + phase.sin() + 0.5 * (2.0 * phase).cos() + 0.2 * (5.0 * phase).sin());
            if k > 200 {
                worst = worst.max((m.mean(period) - 2.5).abs());
            }
        }
        assert!(worst < 2e-3, "ripple {worst}");
    }

    #[test]
    fn follows_a_changing_period_and_stays_exact() {
        let mut m = PeriodMean::new(100);
        for k in 0..10_000 {
            m.push(k as f64 % 7.0);
            let period = 7.0 * (1 + (k / 1000) % 5) as f64;
            if k > 100 {
                let exact = m.mean(period);
                assert!((exact - 3.0).abs() < 1e-9, "k={k}: {exact}");
            }
        }
    }
}
