//! The paper's canonical system: a feedback pool of adaptive-frequency phase oscillators, eqs. (1)–(5),
//! and the logic block that picks the lowest non-zero frequency.
//!
//! ```text
//! φ̇_i = ω_i − K e sin φ_i        (1)
//! ω̇_i = −K e sin φ_i             (2)
//! e   = y_demo − ŷ                (3)
//! ŷ   = Σ_i α_i cos φ_i           (4)
//! α̇_i = η cos φ_i e               (5)
//! ```
//!
//! Integrated by explicit Euler at the learner's tick, as the paper's Simulink model;
//! `tests/faithful.rs` (`euler_at_the_tick_reaches_the_frequencies_of_a_hundredfold_finer_step`)
//! checks that this reaches the same frequencies as a step a hundred times finer.
//! Ω is |ω| of the chosen oscillator, and Φ its phase, taken with the sign of ω so that Φ always
//! advances. This is the faithful system, fragile in the ways the robust default fixes: it will
//! pick an oscillator whose α is near zero, and Φ jumps when the choice flips. It reports lock
//! while the chosen frequency is a frequency the loop can represent: above the offset threshold
//! and below the Nyquist rate π/dt of the learning step (an oscillator driven beyond it follows
//! an alias, not the input).

use crate::fastmath::sin_cos;
use crate::phase::wrap;
use std::f64::consts::{PI, TAU};

/// M oscillators, their amplitudes, and the logic block's current choice.
#[derive(Debug, Clone)]
pub struct Pool {
    phi: Box<[f64]>,
    omega: Box<[f64]>,
    alpha: Box<[f64]>,
    /// sin φ_i and cos φ_i of the current phases, valid unless `trig_stale`.
    sin_phi: Box<[f64]>,
    cos_phi: Box<[f64]>,
    trig_stale: bool,
    k: f64,
    eta: f64,
    omega_zero: f64,
    /// π/dt of the learning step, rad/s.
    nyquist: f64,
    chosen: usize,
    e: f64,
}

impl Pool {
    /// A pool started at phases 0, amplitudes 0 and the given initial frequencies ω0 (rad/s),
    /// stepped every `dt` s.
    pub fn new(omega0: &[f64], k: f64, eta: f64, omega_zero: f64, dt: f64) -> Self {
        let m = omega0.len();
        assert!(m >= 1, "the pool needs at least one oscillator");
        let mut pool = Self {
            phi: vec![0.0; m].into(),
            omega: omega0.into(),
            alpha: vec![0.0; m].into(),
            sin_phi: vec![0.0; m].into(),
            cos_phi: vec![1.0; m].into(),
            trig_stale: false,
            k,
            eta,
            omega_zero,
            nyquist: PI / dt,
            chosen: 0,
            e: 0.0,
        };
        pool.chosen = pool.lowest_non_zero().unwrap_or(0);
        pool
    }

    /// One Euler step of eqs. (1)–(5) driven by the demonstration sample `y_demo`, then the logic block.
    pub fn learn(&mut self, y_demo: f64, dt: f64) {
        if self.trig_stale {
            self.refresh_trig();
        }
        let y_hat: f64 = self
            .cos_phi
            .iter()
            .zip(self.alpha.iter())
            .map(|(c, a)| a * c)
            .sum(); // (4)
        let e = y_demo - y_hat; // (3)
        self.e = e;
        for i in 0..self.phi.len() {
            let (s, c) = (self.sin_phi[i], self.cos_phi[i]);
            let coupling = self.k * e * s;
            self.phi[i] = wrap(self.phi[i] + dt * (self.omega[i] - coupling)); // (1)
            self.omega[i] -= dt * coupling; // (2)
            self.alpha[i] += dt * self.eta * c * e; // (5)
            (self.sin_phi[i], self.cos_phi[i]) = sin_cos(self.phi[i]);
        }
        if let Some(i) = self.lowest_non_zero() {
            self.chosen = i;
        }
    }

    /// One step without input, e(t) = 0: every oscillator keeps its frequency, eqs. (6)–(7).
    pub fn free_run(&mut self, dt: f64) {
        self.e = 0.0;
        for (phi, omega) in self.phi.iter_mut().zip(self.omega.iter()) {
            *phi = wrap(*phi + dt * omega);
        }
        // The sines are only needed when learning resumes.
        self.trig_stale = true;
    }

    fn refresh_trig(&mut self) {
        for i in 0..self.phi.len() {
            (self.sin_phi[i], self.cos_phi[i]) = sin_cos(self.phi[i]);
        }
        self.trig_stale = false;
    }

    /// The logic block: the oscillator with the lowest |ω| above the offset threshold.
    fn lowest_non_zero(&self) -> Option<usize> {
        self.omega
            .iter()
            .enumerate()
            .filter(|(_, w)| w.abs() > self.omega_zero)
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, _)| i)
    }

    /// The fundamental frequency Ω, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega[self.chosen].abs()
    }

    /// The phase Φ of the chosen oscillator, in [0, 2π), advancing with time.
    pub fn phase(&self) -> f64 {
        let phi = self.phi[self.chosen];
        if self.omega[self.chosen] >= 0.0 {
            phi
        } else {
            wrap(TAU - phi)
        }
    }

    /// Whether Ω is a frequency of the input: above the offset threshold and below the Nyquist
    /// rate π/dt.
    pub fn locked(&self) -> bool {
        let omega = self.omega();
        omega > self.omega_zero && omega < self.nyquist
    }

    /// Index of the chosen oscillator.
    pub fn chosen(&self) -> usize {
        self.chosen
    }

    /// The frequencies ω_i, rad/s.
    pub fn frequencies(&self) -> &[f64] {
        &self.omega
    }

    /// The amplitudes α_i.
    pub fn amplitudes(&self) -> &[f64] {
        &self.alpha
    }

    /// The phases φ_i.
    pub fn phases(&self) -> &[f64] {
        &self.phi
    }

    /// The feedback error e of the last step, eq. (3).
    pub fn error(&self) -> f64 {
        self.e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logic_block_picks_the_lowest_non_zero_frequency() {
        let pool = Pool::new(&[0.1, 9.0, -3.0, 7.0], 20.0, 1.0, 0.5, 0.01);
        assert_eq!(pool.chosen(), 2);
        assert_eq!(pool.omega(), 3.0);
    }

    #[test]
    fn phase_advances_for_a_negative_frequency() {
        let mut pool = Pool::new(&[-3.0], 20.0, 1.0, 0.5, 0.01);
        let before = pool.phase();
        pool.free_run(0.01);
        assert!((wrap(pool.phase() - before) - 0.03).abs() < 1e-12);
    }

    #[test]
    fn no_lock_at_or_beyond_the_nyquist_rate() {
        let dt = 0.01;
        assert!(Pool::new(&[3.0], 20.0, 1.0, 0.5, dt).locked());
        assert!(Pool::new(&[0.99 * PI / dt], 20.0, 1.0, 0.5, dt).locked());
        assert!(!Pool::new(&[PI / dt], 20.0, 1.0, 0.5, dt).locked());
        assert!(!Pool::new(&[1939.0], 20.0, 1.0, 0.5, dt).locked());
        // Only the offset: nothing above the threshold to lock on.
        assert!(!Pool::new(&[0.1], 20.0, 1.0, 0.5, dt).locked());
    }

    #[test]
    fn free_run_is_eq_6() {
        let mut pool = Pool::new(&[2.0], 20.0, 1.0, 0.5, 0.01);
        for _ in 0..100 {
            pool.free_run(0.01);
        }
        assert!((pool.phase() - 2.0).abs() < 1e-12);
        assert_eq!(pool.omega(), 2.0);
    }
}
