//! A phase detector for a known fundamental: a least-squares fit of y ≈ a + b cos ψ + c sin ψ over
//! the last whole periods, where ψ is a phase accumulator at the supervisor's frequency.
//!
//! For y = m + A cos(ψ + δ) + harmonics, b = A cos δ and c = −A sin δ: the fundamental's phase is
//! ψ + δ with δ = atan2(−c, b), its amplitude A = √(b² + c²), whatever the offset m and the units.
//! Over whole periods the harmonics are orthogonal to cos ψ and sin ψ and drop out. If ω is a little
//! off, δ drifts at the difference, so Ω = ω + δ̇ is the frequency the signal actually has.
//!
//! The window's sums (Σy, Σ y cos ψ, Σ cos²ψ, …) are kept in a ring and updated in O(1) per tick;
//! they are recomputed from the ring once per lap so that rounding cannot accumulate. δ̇ is the
//! change of the unwrapped δ over the window's length, which cancels any ripple that repeats
//! within it.

use crate::fastmath::sin_cos;
use crate::phase::{wrap, wrap_pi};

/// Indices of the running sums: y, y·cos, y·sin, cos, sin, cos², sin², cos·sin, y².
const SUMS: usize = 9;

/// The fit is refreshed every this many ticks (δ changes over a window, not a tick).
const FIT_EVERY: usize = 4;

/// The fundamental's phase, amplitude and frequency from the last whole periods of input.
#[derive(Debug, Clone)]
pub struct Demodulator {
    /// Phase accumulator ψ and its rate ω.
    psi: f64,
    omega: f64,
    /// Ring of (y, cos ψ, sin ψ, unwrapped δ after that sample).
    ring: Box<[[f64; 4]]>,
    head: usize,
    count: usize,
    /// Running sums over the last `len` samples.
    sums: [f64; SUMS],
    len: usize,
    since_recompute: usize,
    /// Result of the last fit.
    delta: f64,
    amplitude: f64,
    share: f64,
    /// δ̇ estimate, rad/s, the same smoothed over a window, and δ unwrapped.
    delta_rate: f64,
    delta_rate_smooth: f64,
    delta_unwrapped: f64,
    dt: f64,
    /// The window spans whole periods, about this long, s.
    min_window: f64,
    /// The window's planned length, samples (whole periods of ψ).
    want: usize,
    /// Samples since the reference was last re-seeded.
    fresh: usize,
    since_fit: usize,
}

fn terms(y: f64, c: f64, s: f64) -> [f64; SUMS] {
    [y, y * c, y * s, c, s, c * c, s * s, c * s, y * y]
}

impl Demodulator {
    /// A detector at ω (rad/s) for samples every `dt`, with room for windows up to `max_window` s.
    pub fn new(omega: f64, dt: f64, max_window: f64) -> Self {
        Self {
            psi: 0.0,
            omega,
            ring: vec![[0.0; 4]; (max_window / dt).ceil() as usize + 2].into(),
            head: 0,
            count: 0,
            sums: [0.0; SUMS],
            len: 0,
            since_recompute: 0,
            delta: 0.0,
            amplitude: 0.0,
            share: 0.0,
            delta_rate: 0.0,
            delta_rate_smooth: 0.0,
            delta_unwrapped: 0.0,
            dt,
            min_window: 1.0,
            want: usize::MAX,
            fresh: usize::MAX / 2,
            since_fit: 0,
        }
    }

    #[inline]
    fn at(&self, ago: usize) -> [f64; 4] {
        let n = self.ring.len();
        let i = self.head + n - 1 - ago;
        self.ring[if i >= n { i - n } else { i }]
    }

    fn add(&mut self, sample: [f64; 4], sign: f64) {
        for (s, t) in self.sums.iter_mut().zip(terms(sample[0], sample[1], sample[2])) {
            *s += sign * t;
        }
    }

    /// Adds a sample of the input and refits; `ω` may have changed since the last call.
    #[inline]
    pub fn push(&mut self, y: f64, omega: f64) {
        self.omega = omega;
        let (s, c) = sin_cos(self.psi);
        let n = self.ring.len();
        if self.count >= n - 1 && self.len >= n - 1 {
            // The oldest sample of the window is about to be overwritten.
            let old = self.at(self.len - 1);
            self.add(old, -1.0);
            self.len -= 1;
        }
        self.ring[self.head] = [y, c, s, self.delta_unwrapped];
        self.head += 1;
        if self.head == n {
            self.head = 0;
        }
        self.count += 1;
        self.fresh = self.fresh.saturating_add(1);
        self.add([y, c, s, 0.0], 1.0);
        self.len += 1;
        // The window: whole periods, about `min_window` long (rounded, so that it does not flip
        // between two lengths when the period is near a divisor of it), within the ring.
        let period = std::f64::consts::TAU / omega.max(1e-3);
        // Rounding by a cast of the value plus ½ (positive; no library call).
        let periods = ((self.min_window / period + 0.5) as usize).max(1) as f64;
        self.want = ((periods * period / self.dt + 0.5) as usize).min(n - 1).max(1);
        let want = self.want.min(self.count);
        while self.len > want {
            let old = self.at(self.len - 1);
            self.add(old, -1.0);
            self.len -= 1;
        }
        while self.len < want {
            let older = self.at(self.len);
            self.add(older, 1.0);
            self.len += 1;
        }
        self.since_recompute += 1;
        if self.since_recompute >= n {
            self.since_recompute = 0;
            self.sums = [0.0; SUMS];
            for k in 0..self.len {
                let v = self.at(k);
                for (s, t) in self.sums.iter_mut().zip(terms(v[0], v[1], v[2])) {
                    *s += t;
                }
            }
        }
        // δ moves slowly: refit every few ticks (ψ advances every tick).
        self.since_fit += 1;
        if self.since_fit >= FIT_EVERY {
            self.since_fit = 0;
            self.fit();
        } else {
            let newest = if self.head == 0 { n - 1 } else { self.head - 1 };
            self.ring[newest][3] = self.delta_unwrapped;
        }
        self.psi = wrap(self.psi + omega * self.dt);
    }

    /// Solves the 3×3 normal equations of y ≈ a + b cos ψ + c sin ψ over the window for b and c
    /// (the offset a is fitted but not needed).
    fn fit(&mut self) {
        let [sy, syc, sys, sc, ss, scc, sss, scs, syy] = self.sums;
        let n = self.len as f64;
        // [n sc ss; sc scc scs; ss scs sss] [a b c]ᵀ = [sy syc sys]ᵀ, by Cramer's rule.
        let det = n * (scc * sss - scs * scs) - sc * (sc * sss - scs * ss) + ss * (sc * scs - scc * ss);
        if det.abs() <= 1e-9 * n * n * n {
            return;
        }
        let b = (n * (syc * sss - scs * sys) - sy * (sc * sss - scs * ss) + ss * (sc * sys - syc * ss)) / det;
        let c = (n * (scc * sys - syc * scs) - sc * (sc * sys - syc * ss) + sy * (sc * scs - scc * ss)) / det;
        let delta = (-c).atan2(b);
        self.delta_unwrapped += wrap_pi(delta - self.delta);
        self.delta = delta;
        // δ̇ over the window: the oldest sample carries δ as it was one window ago.
        let then = self.at(self.len - 1)[3];
        self.delta_rate = if self.fresh > 2 * self.len {
            (self.delta_unwrapped - then) / (self.len as f64 * self.dt)
        } else {
            0.0
        };
        let a = (FIT_EVERY as f64 / self.len.max(1) as f64).min(1.0);
        self.delta_rate_smooth += a * (self.delta_rate - self.delta_rate_smooth);
        // Store δ after this sample with it, for the next windows.
        let ring = self.ring.len();
        let newest = if self.head == 0 { ring - 1 } else { self.head - 1 };
        self.ring[newest][3] = self.delta_unwrapped;
        self.amplitude = (b * b + c * c).sqrt();
        let mean = sy / n;
        let variance = (syy / n - mean * mean).max(0.0);
        self.share = if variance > 0.0 { (0.5 * self.amplitude * self.amplitude / variance).min(1.0) } else { 0.0 };
    }

    /// The fundamental's phase ψ + δ at the newest sample, in [0, 2π).
    pub fn phase(&self) -> f64 {
        wrap(self.psi - self.omega * self.dt + self.delta)
    }

    /// The frequency the signal has: ω + δ̇, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega + self.delta_rate
    }

    /// The fundamental's amplitude, in the input's units.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The share of the window's variance at the fundamental (0..1).
    pub fn share(&self) -> f64 {
        self.share
    }

    /// The window's length, s.
    pub fn window(&self) -> f64 {
        self.len as f64 * self.dt
    }

    /// Forgets the measured frequency error (after the reference was re-seeded): until a whole
    /// window has passed at the new reference, δ̇ is taken as zero.
    pub fn reseeded(&mut self) {
        self.fresh = 0;
        self.delta_rate = 0.0;
        self.delta_rate_smooth = 0.0;
    }

    /// δ̇ smoothed over a window, rad/s.
    pub fn smoothed_drift(&self) -> f64 {
        self.delta_rate_smooth
    }

    /// Whether δ̇ is measured entirely after the last re-seed: its two ends are δ values fitted
    /// over windows taken after it, which needs two windows.
    pub fn settled(&self) -> bool {
        self.ready() && self.fresh > 2 * self.len
    }

    /// Whether the window holds enough samples for a fit.
    pub fn ready(&self) -> bool {
        self.len >= self.want
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn reads_the_fundamentals_phase_whatever_the_offset_units_and_harmonics() {
        for (scale, offset) in [(1.0, 0.0), (1e-3, 5e-2), (1e3, -3e4)] {
            let mut d = Demodulator::new(TAU, 0.01, 4.0);
            let theta = 0.7;
            for k in 0..400 {
                let t = k as f64 * 0.01;
                let y = offset + scale * ((TAU * t + theta).cos() + 0.8 * (2.0 * TAU * t).sin() + 0.3 * (3.0 * TAU * t + 1.0).cos());
                d.push(y, TAU);
            }
            let t_last = 399.0 * 0.01;
            let want = wrap(TAU * t_last + theta);
            assert!(wrap_pi(d.phase() - want).abs() < 1e-6, "scale {scale}: {} vs {want}", d.phase());
            assert!((d.amplitude() / scale - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_slightly_wrong_frequency_is_seen_as_a_drift_of_delta() {
        let mut d = Demodulator::new(TAU, 0.01, 4.0);
        let true_omega = TAU * 1.01;
        let mut mean = 0.0;
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            d.push((true_omega * t).sin(), TAU);
            if k >= 900 {
                mean += d.omega() / 100.0;
            }
        }
        // Over the last period the estimate's ripple averages out.
        assert!((mean - true_omega).abs() < 0.002 * true_omega, "{mean} vs {true_omega}");
    }
}
