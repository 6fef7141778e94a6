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
//! averaging over its width) at O(N²) per tick instead of O(active kernels). With λ = 1 it equals
//! the batch ridge solution w = (I/P₀ + Σ φφᵀ)⁻¹ (w₀/P₀ + Σ φ f_targ) (the test's oracle).
//!
//! Forgetting stops while the trace of P exceeds N·P_max, so that directions the data do not
//! visit (a replay, a pause) cannot wind P up without bound.

use crate::kernels::Activation;

/// The weights and their joint inverse covariance.
#[derive(Debug, Clone)]
pub struct GlobalRls {
    n: usize,
    w: Box<[f64]>,
    /// P, row-major, symmetric.
    p: Box<[f64]>,
    /// Scratch: φ of the active kernels (indices, values), and g = Pφ.
    active: Box<[usize]>,
    phi: Box<[f64]>,
    g: Box<[f64]>,
    lambda: f64,
    p0: f64,
    p_max: f64,
}

impl GlobalRls {
    /// N weights started at w = 0, P = P₀·I, forgetting factor λ, trace(P) kept below N·P_max.
    pub fn new(n: usize, p0: f64, lambda: f64, p_max: f64) -> Self {
        assert!(lambda > 0.0 && lambda <= 1.0, "λ must be in (0, 1]");
        let mut rls = Self {
            n,
            w: vec![0.0; n].into(),
            p: vec![0.0; n * n].into(),
            active: vec![0; n].into(),
            phi: vec![0.0; n].into(),
            g: vec![0.0; n].into(),
            lambda,
            p0,
            p_max,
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
        let (active, phi) = (&self.active[..m], &self.phi[..m]);
        let n = self.n;
        // g = P φ, and φᵀ g, φᵀ w.
        let mut phi_g = 0.0;
        let mut prediction = 0.0;
        for i in 0..n {
            let row = &self.p[i * n..(i + 1) * n];
            self.g[i] = active.iter().zip(phi).map(|(&j, &v)| row[j] * v).sum();
        }
        for (&j, &v) in active.iter().zip(phi) {
            phi_g += v * self.g[j];
            prediction += v * self.w[j];
        }
        let denominator = self.lambda + phi_g;
        let error = f_targ - prediction;
        let mut trace = 0.0;
        for i in 0..n {
            trace += self.p[i * n + i];
        }
        let forget = if trace > n as f64 * self.p_max {
            1.0
        } else {
            1.0 / self.lambda
        };
        // w ← w + k e and P ← (P − g gᵀ/denominator)/λ, the upper triangle mirrored.
        for i in 0..n {
            let k_i = self.g[i] / denominator;
            self.w[i] += k_i * error;
            for j in i..n {
                let v = (self.p[i * n + j] - k_i * self.g[j]) * forget;
                self.p[i * n + j] = v;
                self.p[j * n + i] = v;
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

    /// Sets the forgetting factor λ for the next updates.
    pub fn set_lambda(&mut self, lambda: f64) {
        debug_assert!(lambda > 0.0 && lambda <= 1.0);
        self.lambda = lambda;
    }

    /// Restarts P at P₀·I.
    pub fn reset_covariance(&mut self) {
        self.p.fill(0.0);
        for i in 0..self.n {
            self.p[i * self.n + i] = self.p0;
        }
    }

    /// Entry (i, j) of P.
    pub fn p(&self, i: usize, j: usize) -> f64 {
        self.p[i * self.n + j]
    }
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
