//! The two-layer dynamical system of Gams, Ijspeert, Schaal and Lenarčič (2009), "On-line learning
//! and modulation of periodic movements with nonlinear dynamical systems".
//!
//! * Layer 1, [`canonical`]: adaptive-frequency oscillators find the fundamental frequency Ω and a
//!   phase Φ of a periodic input on-line, eqs. (1)–(7).
//! * Layer 2, [`output`]: a periodic dynamic movement primitive whose kernel weights are learned
//!   by recursive least squares with forgetting, eqs. (8)–(15).
//! * [`Learner`] steps both layers for several DOF, tick by tick, in learn or replay mode;
//!   [`Primitive`] is what it learned, as a versioned document.
//!
//! The crate is pure: no I/O, no clock, and no allocation after a [`Learner`] is built.
//!
//! ```
//! use rhythm_learner::{Learner, LearnerParams, LearnerMode};
//! let mut learner = Learner::new(&LearnerParams::default(), 1).unwrap();
//! for k in 0..1000 {
//!     let t = k as f64 * 0.01;
//!     learner.step(Some(&[(std::f64::consts::TAU * t).sin()])).unwrap();
//! }
//! learner.set_mode(LearnerMode::Replay);
//! learner.step(None).unwrap();
//! assert!((learner.omega(0) - std::f64::consts::TAU).abs() < 0.1);
//! ```

pub mod anchor;
pub mod canonical;
pub mod derivative;
pub mod fastmath;
pub mod global_rls;
mod isa;
pub mod kernels;
pub mod learner;
pub mod lwr;
pub mod outlier;
pub mod output;
pub mod params;
pub mod phase;
pub mod primitive;
pub mod quality;
pub mod ratio;
pub mod recognize;
pub mod rls;
pub mod signals;
pub mod tempo;

pub use learner::{Learner, LearnerMode, StepError};
pub use params::{LearnerParams, ParamError};
pub use primitive::{Primitive, PrimitiveError};
pub use quality::{Quality, Verdict};
