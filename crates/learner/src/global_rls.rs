//! Recursive least squares over all N weights at once: one N×N covariance P instead of N scalars.
//!
//! The per-kernel fit of eqs. (12)–(15) makes each w_i the best *local* constant near c_i: kernel i
//! explains the target on its own, as if its neighbours did not exist. The forcing term is the
//! normalised sum of eq. (8), f(Φ) = Σ_i φ_i(Φ) w_i with φ_i = Ψ_i r / Σ_j Ψ_j, and the weights that
//! make that *sum* closest to the target are the global least-squares ones,
//!
//! w = argmin λⁿ |w − w₀|²/P₀ + Σ_t λ^{n−t} (f_targ(t) − φ(t)ᵀ w)²,
//!
//! found recursively by the standard update with forgetting λ:
//!
//! ```text
//! g = P φ,   k = g / (λ + φᵀ g),   w ← w + k (f_targ − φᵀ w),   P ← (P − k gᵀ) / λ
//! ```
//!
//! It fits waveforms with several harmonics better (the kernels share the work instead of each
//! averaging over its width). With λ = 1 it equals the batch ridge solution
//! w = (I/P₀ + Σ φφᵀ)⁻¹ (w₀/P₀ + Σ φ f_targ) (the test's oracle).
//!
//! The update is arranged for its cost. φ is sparse (the kernels below the activation's cut-off
//! are exactly 0, about 9 of 25 active), and P is kept as P = s·Q with a scalar s that carries
//! every 1/λ, so that the update of Q is a pure symmetric rank-one downdate:
//!
//! ```text
//! h = Q φ (a sum of the active rows of Q),   c = s / (λ + s φᵀh),   k = c h,
//! w ← w + k (f_targ − φᵀ w),   Q ← Q − u uᵀ with u = √c h,   s ← s / λ
//! ```
//!
//! Both loops run over whole contiguous rows, and u_i u_j = u_j u_i keeps Q exactly symmetric.
//! When s leaves [2⁻⁶⁴, 2⁶⁴] its power of two moves into Q, which is exact.
//!
//! Forgetting stops while the trace of P exceeds N·P_max, so that directions the data do not
//! visit (a replay, a pause) cannot wind P up without bound.

use crate::isa::{Isa, dispatch};
use crate::kernels::Activation;

/// Bounds of the scale s before its power of two moves into Q.
const SCALE_RANGE: (f64, f64) = (
    1.0 / 18_446_744_073_709_551_616.0,
    18_446_744_073_709_551_616.0,
);

/// The weights and their joint inverse covariance.
#[derive(Debug, Clone)]
pub struct GlobalRls {
    n: usize,
    w: Box<[f64]>,
    /// Q, row-major, symmetric: P = s·Q.
    q: Box<[f64]>,
    /// The scale s of P = s·Q.
    s: f64,
    /// Scratch: φ of the active kernels (indices, values), h = Qφ and u = √c·h.
    active: Box<[usize]>,
    phi: Box<[f64]>,
    h: Box<[f64]>,
    u: Box<[f64]>,
    lambda: f64,
    p0: f64,
    p_max: f64,
    /// The instruction set the update runs on.
    isa: Isa,
}

impl GlobalRls {
    /// Copies `other`'s weights, covariance and forgetting (of the same N) without allocating.
    pub fn copy_from(&mut self, other: &Self) {
        self.w.copy_from_slice(&other.w);
        self.q.copy_from_slice(&other.q);
        self.s = other.s;
        self.lambda = other.lambda;
    }

    /// N weights started at w = 0, P = P₀·I, forgetting factor λ, trace(P) kept below N·P_max.
    pub fn new(n: usize, p0: f64, lambda: f64, p_max: f64) -> Self {
        assert!(lambda > 0.0 && lambda <= 1.0, "λ must be in (0, 1]");
        let mut rls = Self {
            n,
            w: vec![0.0; n].into(),
            q: vec![0.0; n * n].into(),
            s: 1.0,
            active: vec![0; n].into(),
            phi: vec![0.0; n].into(),
            h: vec![0.0; n].into(),
            u: vec![0.0; n].into(),
            lambda,
            p0,
            p_max,
            isa: Isa::detect(),
        };
        rls.reset_covariance();
        rls
    }

    /// One update with the target `f_targ` observed at activations `a` and amplitude r: the
    /// regressor is φ_i = Ψ_i r / Σ Ψ (non-zero only in the activation's window).
    pub fn update_active(&mut self, a: &Activation, f_targ: f64, r: f64) {
        let scale = r / a.sum();
        let mut m = 0;
        a.for_each_run(|run, first| {
            for (j, &psi) in run.iter().enumerate() {
                if psi > 0.0 {
                    self.active[m] = first + j;
                    self.phi[m] = psi * scale;
                    m += 1;
                }
            }
        });
        let Some(trace) = update(
            self.isa,
            &mut self.q,
            self.s,
            self.lambda,
            &self.active[..m],
            &self.phi[..m],
            f_targ,
            &mut self.w,
            &mut self.h,
            &mut self.u,
        ) else {
            // Q is no longer positive definite (rounding over a very long run): start P afresh.
            self.reset_covariance();
            return;
        };
        if trace <= self.n as f64 * self.p_max {
            self.s /= self.lambda;
        }
        if !(SCALE_RANGE.0..=SCALE_RANGE.1).contains(&self.s) {
            self.renormalise();
        }
    }

    /// Moves the power of two of s into Q (exact: a change of exponent only).
    fn renormalise(&mut self) {
        let exponent = self.s.log2().floor() as i32;
        let power = 2f64.powi(exponent);
        for q in self.q.iter_mut() {
            *q *= power;
        }
        self.s /= power;
    }

    /// The weights w_i.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// Replaces the weights (a loaded primitive); P is kept.
    pub fn set_weights(&mut self, w: &[f64]) {
        self.w.copy_from_slice(w);
    }

    /// Sets the forgetting factor λ for the next updates.
    pub fn set_lambda(&mut self, lambda: f64) {
        debug_assert!(lambda > 0.0 && lambda <= 1.0);
        self.lambda = lambda;
    }

    /// Restarts P at P₀·I.
    pub fn reset_covariance(&mut self) {
        self.q.fill(0.0);
        self.s = 1.0;
        for i in 0..self.n {
            self.q[i * self.n + i] = self.p0;
        }
    }

    /// Entry (i, j) of P.
    pub fn p(&self, i: usize, j: usize) -> f64 {
        self.s * self.q[i * self.n + j]
    }
}

dispatch! {
    /// One update's arithmetic, for φ non-zero at the indices `active`: h = Qφ, then (unless
    /// λ + s φᵀh is not a positive number, when nothing changes and None is returned) w and Q.
    /// Returns the trace of P before the update.
    fn update = update_body(
        q: &mut [f64],
        s: f64,
        lambda: f64,
        active: &[usize],
        phi: &[f64],
        f_targ: f64,
        w: &mut [f64],
        h: &mut [f64],
        u: &mut [f64],
    ) -> Option<f64>
}

#[inline(always)]
#[expect(
    clippy::too_many_arguments,
    reason = "the update's state, borrowed field by field"
)]
fn update_body(
    q: &mut [f64],
    s: f64,
    lambda: f64,
    active: &[usize],
    phi: &[f64],
    f_targ: f64,
    w: &mut [f64],
    h: &mut [f64],
    u: &mut [f64],
) -> Option<f64> {
    let n = w.len();
    // h = Q φ = Σ_j φ_j Q[j, ·] over the active j (Q is symmetric), three rows a pass (the same
    // sums in the same order as row by row, with a third of the loads and stores of h).
    h.fill(0.0);
    let row = |j: usize| &q[j * n..(j + 1) * n];
    let (mut rows, mut values) = (active.chunks_exact(3), phi.chunks_exact(3));
    for (j, v) in (&mut rows).zip(&mut values) {
        let (q0, q1, q2) = (row(j[0]), row(j[1]), row(j[2]));
        for (((h, &a), &b), &c) in h.iter_mut().zip(q0).zip(q1).zip(q2) {
            *h = ((*h + v[0] * a) + v[1] * b) + v[2] * c;
        }
    }
    for (&j, &v) in rows.remainder().iter().zip(values.remainder()) {
        for (h, &q) in h.iter_mut().zip(row(j)) {
            *h += v * q;
        }
    }
    let mut phi_h = 0.0;
    let mut prediction = 0.0;
    for (&j, &v) in active.iter().zip(phi) {
        phi_h += v * h[j];
        prediction += v * w[j];
    }
    let trace = s * (0..n).map(|i| q[i * n + i]).sum::<f64>();
    let denominator = lambda + s * phi_h;
    if !(denominator > 0.0 && denominator.is_finite()) {
        return None;
    }
    let c = s / denominator;
    let error = f_targ - prediction;
    // w ← w + c h e, and u = √c h.
    let (ce, root_c) = (c * error, c.sqrt());
    for ((w, u), &h) in w.iter_mut().zip(u.iter_mut()).zip(h.iter()) {
        *w += ce * h;
        *u = root_c * h;
    }
    // Q ← Q − u uᵀ, row by row.
    for (row, &u_i) in q.chunks_exact_mut(n).zip(u.iter()) {
        for (q, &u_j) in row.iter_mut().zip(u.iter()) {
            *q -= u_i * u_j;
        }
    }
    Some(trace)
}

#[cfg(test)]
#[expect(
    clippy::needless_range_loop,
    reason = "dense linear algebra reads best with its indices"
)]
mod tests {
    use super::*;
    use crate::kernels::Kernels;
    use std::f64::consts::TAU;

    /// Solves A x = b by Gaussian elimination with partial pivoting (A small and well posed).
    fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for c in 0..n {
            let pivot = (c..n)
                .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
                .unwrap();
            a.swap(c, pivot);
            b.swap(c, pivot);
            for i in c + 1..n {
                let f = a[i][c] / a[c][c];
                for j in c..n {
                    a[i][j] -= f * a[c][j];
                }
                b[i] -= f * b[c];
            }
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
            x[i] = (b[i] - s) / a[i][i];
        }
        x
    }

    #[test]
    fn without_forgetting_it_equals_the_batch_ridge_solution() {
        let n = 25;
        let kernels = Kernels::new(n, 2.5 * n as f64);
        let (p0, r) = (1.0, 1.3);
        let mut rls = GlobalRls::new(n, p0, 1.0, 1e6);
        let mut a = Activation::new(n);
        // Normal equations of the same problem, accumulated densely.
        let mut ata = vec![vec![0.0; n]; n];
        let mut atb = vec![0.0; n];
        for i in 0..n {
            ata[i][i] = 1.0 / p0;
        }
        for t in 0..700 {
            let phase = (0.037 * t as f64 * TAU).rem_euclid(TAU);
            let target = phase.sin() + 0.5 * (3.0 * phase).cos() + 0.2 * (7.0 * phase).sin();
            kernels.activate(phase, &mut a);
            rls.update_active(&a, target, r);
            let psi = a.to_dense();
            let phi: Vec<f64> = psi.iter().map(|p| p * r / a.sum()).collect();
            for i in 0..n {
                atb[i] += phi[i] * target;
                for j in 0..n {
                    ata[i][j] += phi[i] * phi[j];
                }
            }
        }
        let batch = solve(ata, atb);
        for (i, (w, b)) in rls.weights().iter().zip(&batch).enumerate() {
            assert!(
                (w - b).abs() < 1e-9 * (1.0 + b.abs()),
                "w[{i}] = {w}, batch {b}"
            );
        }
        // P stays symmetric.
        for i in 0..n {
            for j in 0..n {
                assert_eq!(rls.p(i, j), rls.p(j, i));
            }
        }
    }

    /// The textbook update of P itself, dense: g = Pφ, k = g/(λ + φᵀg), P ← (P − k gᵀ)/λ, its
    /// upper triangle mirrored (without, rounding makes P unsymmetric and this form diverges).
    struct Dense {
        w: Vec<f64>,
        p: Vec<Vec<f64>>,
    }

    impl Dense {
        fn update(&mut self, phi: &[f64], target: f64, lambda: f64) {
            let n = phi.len();
            let g: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| self.p[i][j] * phi[j]).sum())
                .collect();
            let phi_g: f64 = (0..n).map(|i| phi[i] * g[i]).sum();
            let e = target - (0..n).map(|i| phi[i] * self.w[i]).sum::<f64>();
            for i in 0..n {
                let k = g[i] / (lambda + phi_g);
                self.w[i] += k * e;
                for j in i..n {
                    self.p[i][j] = (self.p[i][j] - k * g[j]) / lambda;
                    self.p[j][i] = self.p[i][j];
                }
            }
        }
    }

    #[test]
    fn with_forgetting_it_equals_the_textbook_update_across_renormalisations() {
        // λ = 0.99 carries s past 2⁶⁴ every ~4400 ticks; 20 000 ticks cross it four times. The
        // frequency changes halfway so that old data must be forgotten.
        let n = 25;
        let kernels = Kernels::new(n, 2.5 * n as f64);
        let lambda = 0.99;
        let mut rls = GlobalRls::new(n, 1.0, lambda, 1e6);
        let mut dense = Dense {
            w: vec![0.0; n],
            p: (0..n)
                .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
                .collect(),
        };
        let mut a = Activation::new(n);
        let mut renormalised = 0;
        for t in 0..20_000 {
            let phase = (0.0131 * t as f64 * TAU).rem_euclid(TAU);
            let target = if t < 10_000 {
                phase.sin() + 0.4 * (5.0 * phase).cos()
            } else {
                (2.0 * phase).cos() - 0.3 * (3.0 * phase).sin()
            };
            kernels.activate(phase, &mut a);
            let before = rls.s;
            rls.update_active(&a, target, 0.8);
            renormalised += usize::from(rls.s < before);
            let phi: Vec<f64> = a.to_dense().iter().map(|p| p * 0.8 / a.sum()).collect();
            dense.update(&phi, target, lambda);
        }
        assert!(renormalised >= 4, "{renormalised} renormalisations");
        // The forcing term f = φᵀw and its variance φᵀPφ over the circle (the weights themselves
        // are ill-determined along the kernels' alternating combinations, which φ barely sees).
        let (mut worst_f, mut worst_v) = (0.0f64, 0.0f64);
        for k in 0..200 {
            let phase = TAU * k as f64 / 200.0;
            kernels.activate(phase, &mut a);
            let phi: Vec<f64> = a.to_dense().iter().map(|p| p * 0.8 / a.sum()).collect();
            let f = |w: &[f64]| (0..n).map(|i| phi[i] * w[i]).sum::<f64>();
            let v = |p: &dyn Fn(usize, usize) -> f64| {
                (0..n)
                    .map(|i| (0..n).map(|j| phi[i] * p(i, j) * phi[j]).sum::<f64>())
                    .sum::<f64>()
            };
            let (fr, fd) = (f(rls.weights()), f(&dense.w));
            let (vr, vd) = (v(&|i, j| rls.p(i, j)), v(&|i, j| dense.p[i][j]));
            worst_f = worst_f.max((fr - fd).abs());
            worst_v = worst_v.max((vr - vd).abs() / vd.abs());
        }
        assert!(worst_f < 1e-9, "f differs by {worst_f:e}");
        assert!(worst_v < 1e-9, "φᵀPφ differs by {worst_v:e} of itself");
    }

    #[test]
    fn the_avx2_build_gives_the_baseline_builds_bits() {
        // Where the CPU has no AVX2 both run the baseline build and the test holds trivially.
        let n = 25;
        let kernels = Kernels::new(n, 2.5 * n as f64);
        let mut fast = GlobalRls::new(n, 1.0, 0.995, 1e6);
        let mut baseline = fast.clone();
        baseline.isa = Isa::Baseline;
        let mut a = Activation::new(n);
        for t in 0..20_000 {
            let phase = (0.0137 * t as f64 * TAU).rem_euclid(TAU);
            kernels.activate(phase, &mut a);
            let target = phase.sin() + 0.3 * (4.0 * phase).cos();
            fast.update_active(&a, target, 1.1);
            baseline.update_active(&a, target, 1.1);
        }
        assert_eq!(fast.weights(), baseline.weights());
        assert_eq!(fast.q, baseline.q);
        assert_eq!(fast.s, baseline.s);
    }

    #[test]
    fn its_sum_fits_a_sharp_waveform_better_than_per_kernel_weights() {
        // A waveform with a 7th harmonic: each per-kernel weight averages it over the kernel's
        // width; the global fit lets neighbouring kernels share it.
        let n = 25;
        let kernels = Kernels::new(n, 2.5 * n as f64);
        let f = |phase: f64| phase.sin() + 0.5 * (3.0 * phase).cos() + 0.3 * (7.0 * phase).sin();
        let mut global = GlobalRls::new(n, 1.0, 1.0, 1e6);
        let mut local = crate::rls::KernelRls::new(n, 1.0, 1.0, 1e6);
        let mut a = Activation::new(n);
        for t in 0..5000 {
            let phase = (0.0113 * t as f64 * TAU).rem_euclid(TAU);
            kernels.activate(phase, &mut a);
            global.update_active(&a, f(phase), 1.0);
            local.update_active(&a, f(phase), 1.0);
        }
        let mut rms = |w: &[f64]| {
            let mut sum = 0.0;
            for k in 0..1000 {
                let phase = TAU * k as f64 / 1000.0;
                kernels.activate(phase, &mut a);
                sum += (a.mean(w) - f(phase)).powi(2);
            }
            (sum / 1000.0).sqrt()
        };
        let (g, l) = (rms(global.weights()), rms(local.weights()));
        assert!(g < 0.5 * l, "global {g}, per kernel {l}");
    }

    #[test]
    fn forgetting_cannot_wind_p_up_where_the_data_do_not_reach() {
        // Only half the circle is ever visited, for a long time, with fast forgetting.
        let n = 25;
        let kernels = Kernels::new(n, 2.5 * n as f64);
        let p_max = 1e3;
        let mut rls = GlobalRls::new(n, 1.0, 0.99, p_max);
        let mut a = Activation::new(n);
        for t in 0..200_000 {
            let phase = (0.013 * t as f64 * TAU).rem_euclid(TAU) / 2.0;
            kernels.activate(phase, &mut a);
            rls.update_active(&a, phase.sin(), 1.0);
        }
        let trace: f64 = (0..n).map(|i| rls.p(i, i)).sum();
        assert!(
            trace.is_finite() && trace <= n as f64 * p_max / 0.99,
            "trace {trace}"
        );
        assert!(rls.weights().iter().all(|w| w.is_finite()));
    }
}
