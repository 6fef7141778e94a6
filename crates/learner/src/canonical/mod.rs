//! Layer 1, the canonical dynamical system: finds the fundamental frequency Ω and a phase Φ on-line.
//!
//! [`Canonical`] is a closed set of systems behind one interface (an enum, so a step is a direct
//! call): the paper's [`pool::Pool`], the known-frequency [`fixed::Fixed`], and the robust
//! [`robust::Robust`] (an adaptive Fourier series under a period supervisor).

pub mod demod;
pub mod fixed;
pub mod fourier;
pub mod normalize;
pub mod period;
pub mod pool;
pub mod robust;

use crate::params::{CanonicalKind, LearnerParams};

/// A canonical system of any kind.
#[derive(Debug, Clone)]
pub enum Canonical {
    /// The paper's oscillator pool, eqs. (1)–(5).
    Pool(pool::Pool),
    /// A clock at a known frequency.
    Fixed(fixed::Fixed),
    /// A robust system: the adaptive Fourier series or the PLL under a period supervisor.
    Robust(Box<robust::Robust>),
}

impl Canonical {
    /// The canonical system the parameters select.
    pub fn new(params: &LearnerParams) -> Self {
        match params.canonical.system {
            CanonicalKind::Pool => {
                let p = &params.canonical.pool;
                Canonical::Pool(pool::Pool::new(
                    &params.omega0(),
                    p.k,
                    p.eta,
                    p.omega_zero,
                    params.dt,
                ))
            }
            CanonicalKind::Fixed => {
                let f = &params.canonical.fixed;
                Canonical::Fixed(fixed::Fixed::new(f.omega, f.phase))
            }
            CanonicalKind::Fourier => Canonical::Robust(Box::new(robust::Robust::new(
                &params.canonical.robust,
                params.dt,
                false,
            ))),
            CanonicalKind::Pll => Canonical::Robust(Box::new(robust::Robust::new(
                &params.canonical.robust,
                params.dt,
                true,
            ))),
        }
    }

    /// One learning step driven by the demonstration sample `y`.
    pub fn learn(&mut self, y: f64, dt: f64) {
        match self {
            Canonical::Pool(p) => p.learn(y, dt),
            Canonical::Fixed(f) => f.advance(dt),
            Canonical::Robust(r) => r.learn(y, dt),
        }
    }

    /// One step without input, e(t) = 0 (eqs. (6)–(7)).
    pub fn free_run(&mut self, dt: f64) {
        match self {
            Canonical::Pool(p) => p.free_run(dt),
            Canonical::Fixed(f) => f.advance(dt),
            Canonical::Robust(r) => r.free_run(dt),
        }
    }

    /// The fundamental frequency Ω, rad/s.
    pub fn omega(&self) -> f64 {
        match self {
            Canonical::Pool(p) => p.omega(),
            Canonical::Fixed(f) => f.omega(),
            Canonical::Robust(r) => r.omega(),
        }
    }

    /// The fundamental period the system's own supervisor measures, s, if it has one.
    pub fn period(&self) -> Option<f64> {
        match self {
            Canonical::Robust(r) => r.period(),
            Canonical::Pool(_) | Canonical::Fixed(_) => None,
        }
    }

    /// The frequency the input repeats at when that is above the range the system looks in, Hz.
    pub fn above_range(&self) -> Option<f64> {
        match self {
            Canonical::Robust(r) => r.above_range(),
            Canonical::Pool(_) | Canonical::Fixed(_) => None,
        }
    }

    /// The phase Φ in [0, 2π).
    pub fn phase(&self) -> f64 {
        match self {
            Canonical::Pool(p) => p.phase(),
            Canonical::Fixed(f) => f.phase(),
            Canonical::Robust(r) => r.phase(),
        }
    }

    /// Whether Ω and Φ can be trusted; weight learning pauses while not locked.
    /// The paper's pool has no such notion: it counts as locked while its Ω is above the offset
    /// and below the Nyquist rate; the fixed clock (validated below it) always is.
    pub fn locked(&self) -> bool {
        match self {
            Canonical::Pool(p) => p.locked(),
            Canonical::Fixed(_) => true,
            Canonical::Robust(r) => r.locked(),
        }
    }

    /// Whether Φ follows the canonical system's own phase estimate rather than catching up with it
    /// (always, but for the robust systems).
    pub fn tracking(&self) -> bool {
        match self {
            Canonical::Pool(_) | Canonical::Fixed(_) => true,
            Canonical::Robust(r) => r.tracking(),
        }
    }

    /// A change of the fundamental by an integer ratio since the last call, for the learner to
    /// re-map the weights onto the new phase.
    pub fn take_remap(&mut self) -> Option<robust::Remap> {
        match self {
            Canonical::Robust(r) => r.take_remap(),
            Canonical::Pool(_) | Canonical::Fixed(_) => None,
        }
    }
}
