//! A phase oscillator at a known frequency: Φ̇ = Ω, Ω̇ = 0 (eqs. (6)–(7)), whatever the input.
//!
//! This is learning with the frequency given, the setting of the DMPs that preceded adaptive
//! oscillators; the tests use it as the reference that adaptive canonical systems are judged by.

use crate::phase::wrap;

/// A clock at a fixed Ω.
#[derive(Debug, Clone)]
pub struct Fixed {
    omega: f64,
    phi: f64,
}

impl Fixed {
    /// A clock at Ω (rad/s) starting at phase Φ₀.
    pub fn new(omega: f64, phase: f64) -> Self {
        Self {
            omega,
            phi: wrap(phase),
        }
    }

    /// Advances Φ by Ω·dt.
    pub fn advance(&mut self, dt: f64) {
        self.phi = wrap(self.phi + self.omega * dt);
    }

    /// Ω, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Φ in [0, 2π).
    pub fn phase(&self) -> f64 {
        self.phi
    }
}
