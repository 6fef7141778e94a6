//! Layer 1, the canonical dynamical system: finds the fundamental frequency Ω and a phase Φ on-line.
//!
//! [`Canonical`] is a closed set of systems behind one interface (an enum, so a step is a direct
//! call and nothing is boxed): the paper's [`pool::Pool`] and the known-frequency [`fixed::Fixed`].

pub mod fixed;
pub mod pool;

use crate::params::{CanonicalKind, LearnerParams};

/// A canonical system of any kind.
#[derive(Debug, Clone)]
pub enum Canonical {
    /// The paper's oscillator pool, eqs. (1)–(5).
    Pool(pool::Pool),
    /// A clock at a known frequency.
    Fixed(fixed::Fixed),
}

impl Canonical {
    /// The canonical system the parameters select.
    pub fn new(params: &LearnerParams) -> Self {
        match params.canonical.system {
            CanonicalKind::Pool => {
                let p = &params.canonical.pool;
                Canonical::Pool(pool::Pool::new(&params.omega0(), p.k, p.eta, p.omega_zero))
            }
            CanonicalKind::Fixed => {
                let f = &params.canonical.fixed;
                Canonical::Fixed(fixed::Fixed::new(f.omega, f.phase))
            }
        }
    }

    /// One learning step driven by the demonstration sample `y`.
    pub fn learn(&mut self, y: f64, dt: f64) {
        match self {
            Canonical::Pool(p) => p.learn(y, dt),
            Canonical::Fixed(f) => f.advance(dt),
        }
    }

    /// One step without input, e(t) = 0 (eqs. (6)–(7)).
    pub fn free_run(&mut self, dt: f64) {
        match self {
            Canonical::Pool(p) => p.free_run(dt),
            Canonical::Fixed(f) => f.advance(dt),
        }
    }

    /// The fundamental frequency Ω, rad/s.
    pub fn omega(&self) -> f64 {
        match self {
            Canonical::Pool(p) => p.omega(),
            Canonical::Fixed(f) => f.omega(),
        }
    }

    /// The phase Φ in [0, 2π).
    pub fn phase(&self) -> f64 {
        match self {
            Canonical::Pool(p) => p.phase(),
            Canonical::Fixed(f) => f.phase(),
        }
    }

    /// Whether Ω and Φ can be trusted; weight learning pauses while not locked.
    /// The paper's pool has no such notion and is always locked.
    pub fn locked(&self) -> bool {
        match self {
            Canonical::Pool(_) | Canonical::Fixed(_) => true,
        }
    }
}
