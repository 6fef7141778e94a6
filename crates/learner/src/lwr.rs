//! Batch locally weighted regression, eq. (12): the closed-form answer the on-line RLS must equal.
//!
//! For kernel i and samples t = 1..n with forgetting weights λ^(n−t), the minimiser of
//! λⁿ (w − w₀)²/P₀ + Σ_t λ^(n−t) Ψ_i(t) (f(t) − w r)² is
//!
//! w_i = (λⁿ w₀/P₀ + Σ_t λ^(n−t) Ψ_i(t) f(t) r) / (λⁿ/P₀ + Σ_t λ^(n−t) Ψ_i(t) r²).
//!
//! With no prior (P₀ → ∞) it is the plain weighted mean the paper calls batch regression. Used as
//! the oracle for [`crate::rls::KernelRls`] and as the reference fit of the reproduction tests.

use crate::kernels::Kernels;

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
