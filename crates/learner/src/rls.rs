//! Per-kernel recursive least squares with forgetting, eqs. (12)–(15).
//!
//! Each kernel i has a scalar weight w_i and a scalar P_i. Eq. (14),
//! P ← (1/λ)(P − P² r² / (λ/Ψ + P r²)), is used in the algebraically equal form
//! P ← P' / (1 + Ψ r² P') with P' = P/λ, which has no division by Ψ: a kernel with Ψ = 0 only
//! forgets (P ← P/λ), as the original does in the limit. Eq. (13) then updates
//! w ← w + Ψ P r (f − w r) with the new P and the error of eq. (15).
//!
//! With λ = 1 the weights equal the batch solution of eq. (12) with the prior of the start values,
//! w_i = (w₀/P₀ + Σ Ψ_i f r) / (1/P₀ + Σ Ψ_i r²), see [`crate::lwr::fit`].
//!
//! Forgetting is applied lazily: P_i = min(Q_i·S, P_max) with one scale S that every tick
//! multiplies by 1/λ, so a tick costs only the kernels that are active. This is the same
//! arithmetic as dividing every P_i by λ each tick and capping it, as an idle kernel's P grows
//! monotonically until its next visit.

use crate::kernels::Activation;

/// Renormalise Q and S when S exceeds this (after ~10⁵ ticks at λ = 0.995).
const SCALE_LIMIT: f64 = 1e150;

/// Weights and inverse covariances of N independent locally weighted regressions.
#[derive(Debug, Clone)]
pub struct KernelRls {
    w: Box<[f64]>,
    /// P_i / S.
    q: Box<[f64]>,
    /// The forgetting accumulated by every kernel since the last renormalisation, λ^{−ticks}.
    scale: f64,
    inv_lambda: f64,
    p0: f64,
    p_max: f64,
}

impl KernelRls {
    /// N regressions started at w = 0 and P = `p0`, forgetting factor λ, P bounded by `p_max`.
    pub fn new(n: usize, p0: f64, lambda: f64, p_max: f64) -> Self {
        assert!(lambda > 0.0 && lambda <= 1.0, "λ must be in (0, 1]");
        Self {
            w: vec![0.0; n].into(),
            q: vec![p0; n].into(),
            scale: 1.0,
            inv_lambda: 1.0 / lambda,
            p0,
            p_max,
        }
    }

    /// Copies `other`'s weights, covariances and forgetting (of the same N) without allocating.
    pub fn copy_from(&mut self, other: &Self) {
        self.w.copy_from_slice(&other.w);
        self.q.copy_from_slice(&other.q);
        self.scale = other.scale;
        self.inv_lambda = other.inv_lambda;
    }

    /// One step of eqs. (13)–(15) for every kernel: activations Ψ (all N), target f_targ, regressor r.
    pub fn update(&mut self, psi: &[f64], f_targ: f64, r: f64) {
        debug_assert_eq!(psi.len(), self.w.len());
        self.forget();
        self.update_run(0, psi, f_targ, r);
    }

    /// The same step for activations that are non-zero only in their window.
    pub fn update_active(&mut self, a: &Activation, f_targ: f64, r: f64) {
        self.forget();
        a.for_each_run(|run, first| self.update_run(first, run, f_targ, r));
    }

    /// One tick of forgetting for every kernel: P ← P/λ, as S ← S/λ.
    fn forget(&mut self) {
        self.scale *= self.inv_lambda;
        if self.scale > SCALE_LIMIT {
            let s = self.scale;
            self.q
                .iter_mut()
                .for_each(|q| *q = (*q * s).min(self.p_max));
            self.scale = 1.0;
        }
    }

    /// Updates kernels first.. with the activations `psi` of a contiguous run.
    #[inline]
    fn update_run(&mut self, first: usize, psi: &[f64], f_targ: f64, r: f64) {
        let r2 = r * r;
        let (s, inv_s) = (self.scale, 1.0 / self.scale);
        let range = first..first + psi.len();
        let rows = self.w[range.clone()]
            .iter_mut()
            .zip(self.q[range].iter_mut());
        for ((w, q), &psi) in rows.zip(psi) {
            if psi > 0.0 {
                let p_forget = (*q * s).min(self.p_max);
                let p_new = p_forget / (1.0 + psi * r2 * p_forget); // eq. (14)
                let e_r = f_targ - *w * r; // eq. (15)
                *w += psi * p_new * r * e_r; // eq. (13)
                *q = p_new * inv_s;
            }
        }
    }

    /// The weights w_i.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// Replaces the weights (a loaded primitive); P is kept.
    pub fn set_weights(&mut self, w: &[f64]) {
        self.w.copy_from_slice(w);
    }

    /// Sets the forgetting factor λ for the next updates (it may change every tick).
    pub fn set_lambda(&mut self, lambda: f64) {
        debug_assert!(lambda > 0.0 && lambda <= 1.0);
        self.inv_lambda = 1.0 / lambda;
    }

    /// Restarts every P_i at P₀.
    pub fn reset_covariance(&mut self) {
        self.q.fill(self.p0);
        self.scale = 1.0;
    }

    /// The inverse covariance P_i of kernel i.
    pub fn p(&self, i: usize) -> f64 {
        (self.q[i] * self.scale).min(self.p_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kernel_with_zero_activation_only_forgets() {
        let mut rls = KernelRls::new(2, 1.0, 0.5, 1e6);
        rls.update(&[0.0, 1.0], 3.0, 1.0);
        assert_eq!(rls.weights()[0], 0.0);
        assert_eq!(rls.p(0), 2.0);
        // Kernel 1: P' = 2, P = 2/3, w = 1·(2/3)·3 = 2.
        assert!((rls.p(1) - 2.0 / 3.0).abs() < 1e-15);
        assert!((rls.weights()[1] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn matches_the_papers_form_of_eq_14() {
        let (lambda, mut p, r, psi) = (0.97, 0.8, 1.3, 0.42);
        let mut rls = KernelRls::new(1, p, lambda, 1e9);
        for _ in 0..50 {
            let paper = (p - p * p * r * r / (lambda / psi + p * r * r)) / lambda;
            rls.update(&[psi], 0.0, r);
            assert!((rls.p(0) - paper).abs() < 1e-14 * paper);
            p = paper;
        }
    }

    #[test]
    fn p_is_bounded() {
        let mut rls = KernelRls::new(1, 1.0, 0.5, 100.0);
        for _ in 0..100 {
            rls.update(&[0.0], 1.0, 1.0);
        }
        assert_eq!(rls.p(0), 100.0);
    }

    #[test]
    fn lazy_forgetting_equals_eager_forgetting_with_the_cap() {
        // Eager reference: every P_i divided by λ and capped every tick.
        let (lambda, p_max) = (0.9, 50.0);
        let mut rls = KernelRls::new(3, 1.0, lambda, p_max);
        let (mut w, mut p) = ([0.0f64; 3], [1.0f64; 3]);
        for t in 0..5000 {
            // Kernel 2 is idle for long stretches, so its P reaches the cap; the scale renormalises.
            let psi = [
                ((t % 7) as f64) / 7.0,
                0.3,
                if t % 1000 < 5 { 0.8 } else { 0.0 },
            ];
            let f = (t as f64 * 0.37).sin();
            rls.update(&psi, f, 1.2);
            for i in 0..3 {
                let pf = (p[i] / lambda).min(p_max);
                let pn = pf / (1.0 + psi[i] * 1.44 * pf);
                w[i] += psi[i] * pn * 1.2 * (f - w[i] * 1.2);
                p[i] = pn.min(p_max);
            }
            for i in 0..3 {
                assert!(
                    (rls.weights()[i] - w[i]).abs() <= 1e-12 * w[i].abs().max(1.0),
                    "t={t} i={i}"
                );
                assert!(
                    (rls.p(i) - p[i]).abs() <= 1e-12 * p[i],
                    "t={t} i={i}: {} vs {}",
                    rls.p(i),
                    p[i]
                );
            }
        }
    }
}
