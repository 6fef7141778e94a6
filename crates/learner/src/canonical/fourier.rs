//! The adaptive Fourier series canonical system of Petrič, Gams, Ijspeert and Žlajpah (2011): one
//! adaptive-frequency oscillator whose Fourier terms are locked to multiples of its frequency.
//!
//! ```text
//! φ̇   = ω − K e sin φ
//! ω̇   = −K e sin φ
//! e   = u − ŷ,   ŷ = Σ_{c=0}^{M} α_c cos cφ + β_c sin cφ
//! α̇_c = η e cos cφ,   β̇_c = η e sin cφ
//! ```
//!
//! There is no selection logic: the oscillator's frequency is the fundamental once it is locked,
//! and the harmonics absorb the waveform. It runs on the normalised input u, so K and η are
//! unit-free. cos cφ and sin cφ come from one `sin_cos` by the Chebyshev recurrence.
//! Integrated by explicit Euler at the tick.
//!
//! With equal K in both equations the oscillator is not invariant to the time scale: per cycle,
//! its phase coupling acts like K/ω and its frequency coupling like K/ω². [`AdaptiveFourier::learn`]
//! therefore takes a time scale s (the frequency in units of 2π rad/s) and uses K·s for the phase,
//! K·s² for the frequency and η·s for the coefficients, which is the same system at any frequency;
//! at s = 1 (1 Hz) it is Petrič's.

use crate::fastmath::sin_cos;
use crate::phase::wrap;

/// The most harmonics an adaptive Fourier series may have.
pub const MAX_HARMONICS: usize = 32;

/// One adaptive oscillator with M harmonics.
#[derive(Debug, Clone)]
pub struct AdaptiveFourier {
    phi: f64,
    omega: f64,
    alpha: [f64; MAX_HARMONICS + 1],
    beta: [f64; MAX_HARMONICS + 1],
    m: usize,
    k: f64,
    eta: f64,
    e: f64,
    /// Exponentially weighted power of e and of u: the part of the input not explained.
    residual: f64,
    power: f64,
}

impl AdaptiveFourier {
    /// An oscillator at ω0 (rad/s) with `m` harmonics, coupling K and learning constant η.
    pub fn new(omega0: f64, m: usize, k: f64, eta: f64) -> Self {
        assert!((1..=MAX_HARMONICS).contains(&m));
        Self {
            phi: 0.0,
            omega: omega0,
            alpha: [0.0; MAX_HARMONICS + 1],
            beta: [0.0; MAX_HARMONICS + 1],
            m,
            k,
            eta,
            e: 0.0,
            residual: 0.0,
            power: 0.0,
        }
    }

    /// One Euler step driven by the normalised sample u, with the gains scaled to time scale
    /// `scale` (the frequency in units of 2π rad/s).
    #[inline]
    pub fn learn(&mut self, u: f64, dt: f64, scale: f64) {
        let (s1, c1) = sin_cos(self.phi);
        // ŷ from the harmonics cos cφ, sin cφ (Chebyshev recurrence from c = 0, 1).
        let (mut c_prev, mut s_prev, mut c, mut s) = (1.0, 0.0, c1, s1);
        let mut y_hat = self.alpha[0];
        for h in 1..=self.m {
            y_hat += self.alpha[h] * c + self.beta[h] * s;
            let (c_next, s_next) = (2.0 * c1 * c - c_prev, 2.0 * c1 * s - s_prev);
            (c_prev, s_prev, c, s) = (c, s, c_next, s_next);
        }
        let e = u - y_hat;
        self.e = e;
        let g = dt * self.eta * scale * e;
        self.alpha[0] += g;
        let (mut c_prev, mut s_prev, mut c, mut s) = (1.0, 0.0, c1, s1);
        for h in 1..=self.m {
            self.alpha[h] += g * c;
            self.beta[h] += g * s;
            let (c_next, s_next) = (2.0 * c1 * c - c_prev, 2.0 * c1 * s - s_prev);
            (c_prev, s_prev, c, s) = (c, s, c_next, s_next);
        }
        let coupling = self.k * e * s1;
        self.phi = wrap(self.phi + dt * (self.omega - scale * coupling));
        self.omega -= dt * scale * scale * coupling;
        let a = 0.995;
        self.residual = a * self.residual + (1.0 - a) * e * e;
        self.power = a * self.power + (1.0 - a) * u * u;
    }

    /// One step without input: φ̇ = ω.
    pub fn free_run(&mut self, dt: f64) {
        self.phi = wrap(self.phi + dt * self.omega);
    }

    /// The frequency ω, rad/s (positive once locked onto a signal).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The phase φ in [0, 2π).
    pub fn phase(&self) -> f64 {
        self.phi
    }

    /// The feedback error of the last step.
    pub fn error(&self) -> f64 {
        self.e
    }

    /// The share of the input's power that the series does not explain (0: all; ~1: none).
    pub fn unexplained(&self) -> f64 {
        if self.power > 0.0 {
            (self.residual / self.power).min(1.0)
        } else {
            1.0
        }
    }

    /// Amplitude √(α_c² + β_c²) of harmonic c.
    pub fn amplitude(&self, c: usize) -> f64 {
        self.alpha[c].hypot(self.beta[c])
    }

    /// Re-seeds the frequency, keeping phase and harmonics (a frequency far from the oscillator's).
    pub fn set_omega(&mut self, omega: f64) {
        self.omega = omega;
    }

    /// Pulls ω towards `target` with rate `rate` (1/s) over `dt`: ω̇ += rate·(target − ω).
    #[inline]
    pub fn pull(&mut self, target: f64, rate: f64, dt: f64) {
        self.omega += (rate * dt).min(1.0) * (target - self.omega);
    }

    /// Re-expresses the oscillator on a fundamental `k` times lower (k ≥ 2): it was locked on the
    /// k-th harmonic. The phase becomes φ/k (one of the k equivalent choices) and harmonic c of
    /// the old series becomes harmonic c·k of the new one.
    pub fn divide(&mut self, k: usize) {
        assert!(k >= 2);
        self.omega /= k as f64;
        self.phi /= k as f64;
        let (alpha, beta) = (self.alpha, self.beta);
        self.alpha[1..].fill(0.0);
        self.beta[1..].fill(0.0);
        for c in 1..=self.m {
            if c * k > self.m {
                break;
            }
            self.alpha[c * k] = alpha[c];
            self.beta[c * k] = beta[c];
        }
    }

    /// Re-expresses the oscillator on a fundamental `k` times higher (k ≥ 2): harmonic c·k of the
    /// old series becomes harmonic c of the new one; the others are dropped.
    pub fn multiply(&mut self, k: usize) {
        assert!(k >= 2);
        self.omega *= k as f64;
        self.phi = wrap(self.phi * k as f64);
        let (alpha, beta) = (self.alpha, self.beta);
        self.alpha[1..].fill(0.0);
        self.beta[1..].fill(0.0);
        for c in 1..=self.m / k {
            self.alpha[c] = alpha[c * k];
            self.beta[c] = beta[c * k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn run(afs: &mut AdaptiveFourier, f: impl Fn(f64) -> f64, seconds: f64) {
        for k in 0..(seconds / 0.001) as usize {
            afs.learn(f(k as f64 * 0.001), 0.001, 1.0);
        }
    }

    #[test]
    fn locks_onto_the_fundamental_and_learns_its_harmonics() {
        let f = |t: f64| (TAU * t).sin() + 0.5 * (2.0 * TAU * t + 1.0).cos() + 0.2;
        let mut afs = AdaptiveFourier::new(5.0, 6, 20.0, 2.0);
        run(&mut afs, f, 30.0);
        assert!(
            (afs.omega() - TAU).abs() < 0.01 * TAU,
            "ω = {}",
            afs.omega()
        );
        assert!((afs.amplitude(1) - 1.0).abs() < 0.05 && (afs.amplitude(2) - 0.5).abs() < 0.05);
        assert!((afs.alpha[0] - 0.2).abs() < 0.05);
        assert!(afs.unexplained() < 0.01, "{}", afs.unexplained());
    }

    #[test]
    fn dividing_keeps_the_represented_waveform() {
        // Locked on 4π with the signal sin 4πt: seen as the 2nd harmonic of 2π after dividing.
        let mut afs = AdaptiveFourier::new(4.0 * std::f64::consts::PI, 6, 20.0, 2.0);
        run(&mut afs, |t| (2.0 * TAU * t).sin(), 20.0);
        let before = afs.clone();
        // Harmonics above M/k have nowhere to go: the waveform is kept up to their amplitude.
        let dropped: f64 = (4..=6).map(|c| before.amplitude(c)).sum();
        afs.divide(2);
        let y = |a: &AdaptiveFourier, phi: f64| -> f64 {
            (0..=a.m)
                .map(|c| a.alpha[c] * (c as f64 * phi).cos() + a.beta[c] * (c as f64 * phi).sin())
                .sum()
        };
        assert!((afs.omega() - TAU).abs() < 0.01 * TAU);
        assert!(dropped < 0.05, "{dropped}");
        for j in 0..20 {
            let phi_new = afs.phase() + 0.1 * j as f64;
            let phi_old = before.phase() + 0.2 * j as f64;
            assert!((y(&afs, phi_new) - y(&before, phi_old)).abs() <= dropped + 1e-12);
        }
    }
}
