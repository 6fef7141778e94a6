//! Batch locally weighted regression, eq. (12): the closed-form answer the on-line RLS must equal.
//!
//! For kernel i and samples t = 1..n with forgetting weights λ^(n−t), the minimiser of
//! λⁿ (w − w₀)²/P₀ + Σ_t λ^(n−t) Ψ_i(t) (f(t) − w r)² is
//!
//! w_i = (λⁿ w₀/P₀ + Σ_t λ^(n−t) Ψ_i(t) f(t) r) / (λⁿ/P₀ + Σ_t λ^(n−t) Ψ_i(t) r²).
//!
//! With no prior (P₀ → ∞) it is the plain weighted mean the paper calls batch regression. Used as
//! the oracle for [`crate::rls::KernelRls`] and, replayed ([`reference_replay`]), as the reference
//! that the on-line learner's replays are measured against.

use crate::derivative::SavitzkyGolay;
use crate::global_rls::GlobalRls;
use crate::kernels::{Activation, Kernels};
use crate::output::{Gains, OutputSystem};
use crate::params::{Fit, LearnerParams};
use crate::phase::wrap;

/// The prior that the recursion starts from: w₀ and P₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Initial weight.
    pub w0: f64,
    /// Initial inverse covariance.
    pub p0: f64,
}

/// Batch fit of every kernel's weight to `targets` at `phases`, regressor `r`, forgetting λ.
///
/// Kernels that no sample activates keep w₀ (or 0 without a prior).
pub fn fit(
    kernels: &Kernels,
    phases: &[f64],
    targets: &[f64],
    r: f64,
    lambda: f64,
    prior: Option<Prior>,
) -> Vec<f64> {
    assert_eq!(phases.len(), targets.len(), "one target per phase");
    let n = kernels.len();
    let mut num = vec![0.0; n];
    let mut den = vec![0.0; n];
    let mut psi = vec![0.0; n];
    let count = phases.len();
    for (t, (&phase, &f)) in phases.iter().zip(targets).enumerate() {
        let decay = lambda.powi((count - 1 - t) as i32);
        kernels.eval(phase, &mut psi);
        for i in 0..n {
            num[i] += decay * psi[i] * f * r;
            den[i] += decay * psi[i] * r * r;
        }
    }
    let decay_prior = lambda.powi(count as i32);
    (0..n)
        .map(|i| match prior {
            Some(Prior { w0, p0 }) => {
                (decay_prior * w0 / p0 + num[i]) / (decay_prior / p0 + den[i])
            }
            None if den[i] > 0.0 => num[i] / den[i],
            None => 0.0,
        })
        .collect()
}

/// What the demonstration truly is, for [`reference_replay`]: its fundamental's phase (rad,
/// unwrapped) and frequency (rad/s) at time t, s.
pub struct Truth<P: Fn(f64) -> f64, W: Fn(f64) -> f64> {
    /// Φ(t).
    pub phase: P,
    /// Ω(t).
    pub omega: W,
}

/// The replay a batch fit gives: the targets of eq. (11) from `samples` (one every `params.dt`
/// from t = 0) through the learner's derivative filter, at the true phase and frequency, g = `g`,
/// over the last `periods` periods before the end; the weights fitted to them at once, by `fit`:
/// per kernel by eq. (12) without a prior, or globally by least squares (the global RLS without
/// forgetting from P₀ = 10⁶, which equals the batch solution); the output system started at
/// `y_end` and the true phase at the end, stepped at the end's frequency for one period of
/// settling, then one period returned (one value a tick).
pub fn reference_replay<P: Fn(f64) -> f64, W: Fn(f64) -> f64>(
    params: &LearnerParams,
    fit_kind: Fit,
    samples: &[f64],
    truth: &Truth<P, W>,
    g: f64,
    periods: f64,
    y_end: f64,
) -> Vec<f64> {
    let (dt, out) = (params.dt, &params.output);
    let end = samples.len() as f64 * dt;
    let omega = (truth.omega)(end);
    let period = std::f64::consts::TAU / omega;
    let gains = Gains {
        alpha_z: out.alpha_z,
        beta_z: out.beta_z,
    };
    let mut sg = SavitzkyGolay::new(params.derivative.window, params.derivative.degree, dt);
    let delay = sg.delay();
    let from = (end - periods * period).max(0.0);
    let (mut phases, mut targets) = (Vec::new(), Vec::new());
    for (k, &y) in samples.iter().enumerate() {
        if let Some(d) = sg.push(y) {
            let t = (k as f64 - delay) * dt;
            if t >= from {
                phases.push((truth.phase)(t));
                targets.push(gains.target(d.y, d.yd, d.ydd, (truth.omega)(t), g));
            }
        }
    }
    let kernels = Kernels::new(out.n, out.width());
    let w = match fit_kind {
        Fit::PerKernel => fit(&kernels, &phases, &targets, 1.0, 1.0, None),
        Fit::Global => {
            let mut rls = GlobalRls::new(out.n, 1e6, 1.0, 1e6);
            let mut act = Activation::new(out.n);
            for (&phase, &f) in phases.iter().zip(&targets) {
                kernels.activate(wrap(phase), &mut act);
                rls.update_active(&act, f, 1.0);
            }
            rls.weights().to_vec()
        }
    };
    let mut sys = OutputSystem::new(out.n, gains, out.p0, out.lambda, out.p_max, g, 1.0);
    sys.set_weights(&w);
    sys.y = y_end;
    let mut act = Activation::new(out.n);
    let span = (period / dt).round() as usize;
    let mut phase = (truth.phase)(end);
    (0..2 * span)
        .map(|_| {
            kernels.activate(wrap(phase + 0.5 * omega * dt), &mut act);
            sys.step(omega, &act, dt, None);
            phase += omega * dt;
            sys.y
        })
        .skip(span)
        .collect()
}
