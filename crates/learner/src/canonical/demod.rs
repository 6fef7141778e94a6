//! A phase detector for a known fundamental: a least-squares fit of y ≈ a + b cos ψ + c sin ψ over
//! the last whole periods, where ψ is a phase accumulator at the supervisor's frequency.
//!
//! For y = m + A cos(ψ + δ) + harmonics, b = A cos δ and c = −A sin δ: the fundamental's phase is
//! ψ + δ with δ = atan2(−c, b), its amplitude A = √(b² + c²), whatever the offset m and the units.
//! Over whole periods the harmonics are orthogonal to cos ψ and sin ψ and drop out. If ω is a little
//! off, δ drifts at the difference, so Ω = ω + δ̇ is the frequency the signal actually has.
//!
//! A signal may have no fundamental at all (x at 3Ω plus y at 4Ω on a common clock; a waveform of
//! only odd harmonics with the first cancelled). Then the detector reads harmonic k instead: it
//! fits cos kψ and sin kψ, and the fundamental's phase is ψ + δ_k/k, on the branch that continues
//! the previous phase. When asked (by a caller that knows ψ runs at the fundamental) it measures
//! the share of the variance at harmonics 1..=4 and moves to the lowest harmonic that carries the
//! signal; once per window it checks whether the fundamental carries it again, and returns to it.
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

/// The highest harmonic the detector may read the phase from.
const MAX_HARMONIC: usize = 4;

/// A harmonic carries the signal when it holds at least this share of the window's variance; the
/// detector leaves its harmonic only when that holds less than [`LOST_SHARE`].
const CARRY_SHARE: f64 = 0.1;
const LOST_SHARE: f64 = 0.02;

/// cos kψ and sin kψ from cos ψ and sin ψ (k − 1 rotations).
#[inline]
fn harmonic_of(c: f64, s: f64, k: usize) -> (f64, f64) {
    let (mut ck, mut sk) = (c, s);
    for _ in 1..k {
        (ck, sk) = (ck * c - sk * s, sk * c + ck * s);
    }
    (ck, sk)
}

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
    /// The harmonic k read (1: the fundamental), and ticks since its shares were last measured.
    harmonic: usize,
    since_scan: usize,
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
            harmonic: 1,
            since_scan: 0,
        }
    }

    #[inline]
    fn at(&self, ago: usize) -> [f64; 4] {
        let n = self.ring.len();
        let i = self.head + n - 1 - ago;
        self.ring[if i >= n { i - n } else { i }]
    }

    fn add(&mut self, sample: [f64; 4], sign: f64) {
        let (c, s) = harmonic_of(sample[1], sample[2], self.harmonic);
        for (sum, t) in self.sums.iter_mut().zip(terms(sample[0], c, s)) {
            *sum += sign * t;
        }
    }

    /// Recomputes the window's sums from the ring (for the current harmonic).
    fn recompute(&mut self) {
        self.sums = [0.0; SUMS];
        for k in 0..self.len {
            let v = self.at(k);
            let (c, s) = harmonic_of(v[1], v[2], self.harmonic);
            for (sum, t) in self.sums.iter_mut().zip(terms(v[0], c, s)) {
                *sum += t;
            }
        }
    }

    /// The share of the window's variance at each harmonic 1..=MAX_HARMONIC (index k − 1), by
    /// projection (the window spans whole periods of ψ, over which they are orthogonal).
    fn harmonic_shares(&self) -> [f64; MAX_HARMONIC] {
        let n = self.len as f64;
        let mean = self.sums[0] / n;
        let variance = (self.sums[8] / n - mean * mean).max(0.0);
        let mut proj = [[0.0; 2]; MAX_HARMONIC];
        for i in 0..self.len {
            let v = self.at(i);
            let (c, s) = (v[1], v[2]);
            let (mut ck, mut sk) = (c, s);
            let y = v[0] - mean;
            for p in proj.iter_mut() {
                p[0] += y * ck;
                p[1] += y * sk;
                (ck, sk) = (ck * c - sk * s, sk * c + ck * s);
            }
        }
        // Amplitude² = (2/n)² (Σ y cos² + Σ y sin²); its variance is half of that.
        proj.map(|[a, b]| {
            if variance > 0.0 {
                (2.0 * (a * a + b * b) / (n * n * variance)).min(1.0)
            } else {
                0.0
            }
        })
    }

    /// Moves to the lowest harmonic that carries the signal if the current one does not: for the
    /// caller to ask when it knows that ψ runs at the signal's fundamental (the shares mean
    /// nothing at a wrong frequency). Returns whether it moved.
    pub fn seek_harmonic(&mut self) -> bool {
        self.ready() && self.choose_harmonic(true)
    }

    /// Moves to another harmonic on the branch of δ_k/k that continues the phase: back to the
    /// fundamental when it carries the signal again (checked once per window), or, with
    /// `higher`, to the lowest harmonic that carries it when the current one does not.
    fn choose_harmonic(&mut self, higher: bool) -> bool {
        let shares = self.harmonic_shares();
        let current = shares[self.harmonic - 1];
        let lowest = (1..=MAX_HARMONIC).find(|&k| shares[k - 1] >= CARRY_SHARE);
        let next = match lowest {
            Some(1) if self.harmonic != 1 => 1,
            Some(k) if higher && k != self.harmonic && current < LOST_SHARE => k,
            _ => return false,
        };
        let before = self.delta_unwrapped / self.harmonic as f64;
        self.harmonic = next;
        self.recompute();
        self.fit();
        // The new fit's δ_k is only known mod 2π: take the branch whose δ_k/k is nearest the old
        // phase correction, so that the phase moves by at most π/k.
        let k = next as f64;
        let m = ((before * k - self.delta) / std::f64::consts::TAU).round();
        self.delta_unwrapped = self.delta + std::f64::consts::TAU * m;
        for i in 0..self.len {
            let n = self.ring.len();
            let j = self.head + n - 1 - i;
            self.ring[if j >= n { j - n } else { j }][3] = self.delta_unwrapped;
        }
        self.reseeded();
        true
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
        self.want = ((periods * period / self.dt + 0.5) as usize)
            .min(n - 1)
            .max(1);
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
            self.recompute();
        }
        self.since_scan += 1;
        if self.harmonic != 1 && self.since_scan >= self.want && self.ready() {
            self.since_scan = 0;
            self.choose_harmonic(false);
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
        let det =
            n * (scc * sss - scs * scs) - sc * (sc * sss - scs * ss) + ss * (sc * scs - scc * ss);
        if det.abs() <= 1e-9 * n * n * n {
            return;
        }
        let b = (n * (syc * sss - scs * sys) - sy * (sc * sss - scs * ss)
            + ss * (sc * sys - syc * ss))
            / det;
        let c = (n * (scc * sys - syc * scs) - sc * (sc * sys - syc * ss)
            + sy * (sc * scs - scc * ss))
            / det;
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
        let newest = if self.head == 0 {
            ring - 1
        } else {
            self.head - 1
        };
        self.ring[newest][3] = self.delta_unwrapped;
        self.amplitude = (b * b + c * c).sqrt();
        let mean = sy / n;
        let variance = (syy / n - mean * mean).max(0.0);
        self.share = if variance > 0.0 {
            (0.5 * self.amplitude * self.amplitude / variance).min(1.0)
        } else {
            0.0
        };
    }

    /// The fundamental's phase ψ + δ_k/k at the newest sample, in [0, 2π).
    pub fn phase(&self) -> f64 {
        let correction = if self.harmonic == 1 {
            self.delta
        } else {
            wrap(self.delta_unwrapped / self.harmonic as f64)
        };
        wrap(self.psi - self.omega * self.dt + correction)
    }

    /// The frequency the signal has: ω + δ̇_k/k, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega + self.delta_rate / self.harmonic as f64
    }

    /// The amplitude of the harmonic read, in the input's units.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The share of the window's variance at the harmonic read (0..1).
    pub fn share(&self) -> f64 {
        self.share
    }

    /// The harmonic k the phase is read from (1: the fundamental).
    pub fn harmonic(&self) -> usize {
        self.harmonic
    }

    /// The window's length, s.
    pub fn window(&self) -> f64 {
        self.len as f64 * self.dt
    }

    /// Starts the window afresh after the input stopped for a while (the samples before and after
    /// a gap do not make one signal): ψ advances by `advance` (the reference's phase over the
    /// gap, rad), the window empties, and the frequency error is forgotten as after a re-seed.
    /// δ is kept, so the phase read stays continuous until the new window's first fit.
    pub fn restart(&mut self, advance: f64) {
        self.psi = wrap(self.psi + advance);
        self.count = 0;
        self.len = 0;
        self.sums = [0.0; SUMS];
        self.since_recompute = 0;
        self.since_fit = 0;
        self.reseeded();
    }

    /// Forgets the measured frequency error (after the reference was re-seeded): until a whole
    /// window has passed at the new reference, δ̇ is taken as zero.
    pub fn reseeded(&mut self) {
        self.fresh = 0;
        self.delta_rate = 0.0;
        self.delta_rate_smooth = 0.0;
    }

    /// δ̇_k/k smoothed over a window, rad/s.
    pub fn smoothed_drift(&self) -> f64 {
        self.delta_rate_smooth / self.harmonic as f64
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
                let y = offset
                    + scale
                        * ((TAU * t + theta).cos()
                            + 0.8 * (2.0 * TAU * t).sin()
                            + 0.3 * (3.0 * TAU * t + 1.0).cos());
                d.push(y, TAU);
            }
            let t_last = 399.0 * 0.01;
            let want = wrap(TAU * t_last + theta);
            assert!(
                wrap_pi(d.phase() - want).abs() < 1e-6,
                "scale {scale}: {} vs {want}",
                d.phase()
            );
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
        assert!(
            (mean - true_omega).abs() < 0.002 * true_omega,
            "{mean} vs {true_omega}"
        );
    }

    #[test]
    fn without_a_fundamental_it_reads_a_harmonic_and_the_phase_stays_continuous() {
        // 3 and 4 times a 0.5 Hz fundamental, which itself is absent.
        let omega = 0.5 * TAU;
        let mut d = Demodulator::new(omega, 0.01, 7.0);
        let mut last = None;
        let mut switched = None;
        let mut worst_step = 0.0f64;
        for k in 0..3000 {
            let t = k as f64 * 0.01;
            d.push(
                (3.0 * omega * t).sin() + (4.0 * omega * t + 1.0).cos(),
                omega,
            );
            // Asked every 0.2 s, as the robust system's supervisor does when the period agrees.
            if k % 20 == 19 && d.share() <= LOST_SHARE {
                d.seek_harmonic();
            }
            if switched.is_none() && d.harmonic() != 1 {
                switched = Some(k);
            }
            // Once on harmonic 3 the phase advances by exactly Ω·dt every tick.
            if let (Some(p), Some(_)) = (last, switched) {
                worst_step = worst_step.max(wrap_pi(d.phase() - p - omega * 0.01).abs());
            }
            last = switched.map(|_| d.phase());
        }
        // It moved within the first two windows (2 s each).
        assert!(
            switched.is_some_and(|k| k <= 400),
            "switched at tick {switched:?}"
        );
        assert_eq!(d.harmonic(), 3);
        assert!((d.share() - 0.5).abs() < 0.01, "share {}", d.share());
        assert!(worst_step < 1e-6, "{worst_step}");
        // The phase read is the fundamental's: 3Φ is harmonic 3's phase, whatever branch.
        let t = 2999.0 * 0.01;
        let third = wrap_pi(3.0 * d.phase() - (3.0 * omega * t - std::f64::consts::FRAC_PI_2));
        assert!(third.abs() < 1e-6, "3Φ off by {third}");
        // With the fundamental back, it reads the fundamental again.
        for k in 3000..4000 {
            let t = k as f64 * 0.01;
            d.push((omega * t).cos() + (3.0 * omega * t).sin(), omega);
        }
        assert_eq!(d.harmonic(), 1);
    }
}
