//! The periodic Gaussian-like kernels Ψ_i of eq. (10), evaluated only where they are not negligible.
//!
//! Ψ_i(Φ) = exp(h (cos(Φ − c_i) − 1)), c_i = 2π i / N. The cosine is expanded as
//! cos Φ cos c_i + sin Φ sin c_i, so one `sin_cos` per evaluation serves every kernel. Only the
//! window of kernels that can be above the cut-off is evaluated (with the paper's h = 2.5 N, 9 of
//! the 25), with a branch-free `exp` on vectors; those whose exponent is below −[`CUTOFF`]
//! (Ψ < 7·10⁻¹³, relative to the nearest kernel's Ψ ≥ e^{−h π²/2N²}) are then set to exactly zero.

use crate::isa::{Isa, dispatch};
use std::f64::consts::TAU;

/// Exponents below −CUTOFF give Ψ = 0 exactly (e^−28 ≈ 6.9·10⁻¹³).
pub const CUTOFF: f64 = 28.0;

/// Ψ_i at one phase: the values of the window of consecutive kernels (wrapping around N) that
/// are above the cut-off, stored contiguously, and their sum. Every other Ψ_i is zero.
#[derive(Debug, Clone)]
pub struct Activation {
    n: usize,
    first: usize,
    window: Box<[f64]>,
    len: usize,
    sum: f64,
}

impl Activation {
    /// All-zero activations of N kernels (sum 1, so that a forcing term read from it is 0).
    pub fn new(n: usize) -> Self {
        Self {
            n,
            first: 0,
            window: vec![0.0; n].into(),
            len: 0,
            sum: 1.0,
        }
    }

    /// Σ Ψ_i (never zero: the nearest kernel is at most half a spacing away).
    pub fn sum(&self) -> f64 {
        self.sum
    }

    /// The window as (kernel index, Ψ) runs: `window[..split]` are kernels first.., the rest 0...
    #[inline]
    fn split(&self) -> usize {
        self.len.min(self.n - self.first)
    }

    /// Calls `f(run, first_kernel)` for the one or two contiguous runs of the window.
    #[inline]
    pub fn for_each_run(&self, mut f: impl FnMut(&[f64], usize)) {
        let split = self.split();
        f(&self.window[..split], self.first);
        if split < self.len {
            f(&self.window[split..self.len], 0);
        }
    }

    /// Every Ψ_i, zeros included.
    pub fn to_dense(&self) -> Vec<f64> {
        let mut psi = vec![0.0; self.n];
        self.for_each_run(|run, first| psi[first..first + run.len()].copy_from_slice(run));
        psi
    }

    /// The normalised weighted sum Σ Ψ_i w_i / Σ Ψ_i of eq. (8).
    #[inline]
    pub fn mean(&self, w: &[f64]) -> f64 {
        let mut weighted = 0.0;
        self.for_each_run(|run, first| {
            weighted += run.iter().zip(&w[first..]).map(|(p, w)| p * w).sum::<f64>()
        });
        weighted / self.sum
    }
}

/// The N kernels of one output system, with their centres precomputed.
#[derive(Debug, Clone)]
pub struct Kernels {
    h: f64,
    /// h cos c_i and h sin c_i, so that the exponent is cos Φ · hc_i + sin Φ · hs_i − h; stored
    /// for i = 0..N + span (indices mod N) so that a window never wraps.
    h_cos_c: Box<[f64]>,
    h_sin_c: Box<[f64]>,
    n: usize,
    /// Kernels farther than `reach` indices from the nearest centre are below the cut-off.
    reach: usize,
    span: usize,
    /// The instruction set the kernels are evaluated on.
    isa: Isa,
}

impl Kernels {
    /// N kernels of width h, centres equally spaced on [0, 2π).
    pub fn new(n: usize, h: f64) -> Self {
        assert!(
            n >= 1 && h > 0.0 && h.is_finite(),
            "kernels need n ≥ 1 and finite h > 0"
        );
        let spacing = TAU / n as f64;
        // A kernel d indices from the nearest centre is at least (d − ½)·spacing away in phase.
        let cos_limit = 1.0 - CUTOFF / h;
        let reach = if cos_limit <= -1.0 {
            n
        } else {
            let max_distance = cos_limit.acos();
            ((max_distance / spacing + 0.5).floor() as usize).min(n)
        };
        let span = (2 * reach + 1).min(n);
        let (h_sin_c, h_cos_c): (Vec<f64>, Vec<f64>) = (0..n + span)
            .map(|i| {
                let (s, c) = ((i % n) as f64 * spacing).sin_cos();
                (h * s, h * c)
            })
            .unzip();
        Self {
            h,
            h_cos_c: h_cos_c.into(),
            h_sin_c: h_sin_c.into(),
            n,
            reach,
            span,
            isa: Isa::detect(),
        }
    }

    /// Number of kernels N.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: there is at least one kernel.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Kernel width h.
    pub fn width(&self) -> f64 {
        self.h
    }

    /// Centre c_i of kernel i, rad.
    pub fn centre(&self, i: usize) -> f64 {
        TAU * i as f64 / self.n as f64
    }

    /// Number of kernels evaluated per phase.
    pub fn span(&self) -> usize {
        self.span
    }

    /// Evaluates the kernels at Φ into `a`.
    #[inline]
    pub fn activate(&self, phase: f64, a: &mut Activation) {
        debug_assert_eq!(a.n, self.n);
        let n = self.n;
        let (s, c) = crate::fastmath::sin_cos(phase);
        // Index of the nearest centre: a truncating cast of a non-negative value, as `round` is a
        // library call on baseline x86-64.
        let mut nearest = (crate::phase::wrap(phase) * (n as f64 / TAU) + 0.5) as usize;
        if nearest >= n {
            nearest -= n;
        }
        let back = self.reach.min(n / 2);
        let first = if nearest >= back {
            nearest - back
        } else {
            nearest + n - back
        };
        let range = first..first + self.span;
        let sum = evaluate(
            self.isa,
            &mut a.window[..self.span],
            &self.h_cos_c[range.clone()],
            &self.h_sin_c[range],
            (c, s),
            self.h,
        );
        (a.first, a.len, a.sum) = (first, self.span, sum);
    }

    /// Writes Ψ_i(Φ) for every kernel into `psi` (length N) and returns Σ Ψ_i.
    pub fn eval(&self, phase: f64, psi: &mut [f64]) -> f64 {
        let mut a = Activation::new(self.n);
        self.activate(phase, &mut a);
        psi.copy_from_slice(&a.to_dense());
        a.sum
    }
}

dispatch! {
    /// Ψ of a window of kernels at (cos Φ, sin Φ) into `window`, zero below the cut-off; returns
    /// their sum.
    fn evaluate = evaluate_body(
        window: &mut [f64],
        h_cos_c: &[f64],
        h_sin_c: &[f64],
        cos_sin: (f64, f64),
        h: f64,
    ) -> f64
}

#[inline(always)]
fn evaluate_body(
    window: &mut [f64],
    h_cos_c: &[f64],
    h_sin_c: &[f64],
    (c, s): (f64, f64),
    h: f64,
) -> f64 {
    // Every kernel of the window is evaluated (at no less than the cut-off) and then selected:
    // no branch, so the window runs on vectors.
    for ((p, &hc), &hs) in window.iter_mut().zip(h_cos_c).zip(h_sin_c) {
        let arg = c * hc + s * hs - h;
        let v = crate::fastmath::exp_branchless(arg.max(-CUTOFF));
        *p = if arg > -CUTOFF { v } else { 0.0 };
    }
    window.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(n: usize, h: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (h * ((phase - TAU * i as f64 / n as f64).cos() - 1.0)).exp())
            .collect()
    }

    #[test]
    fn equals_eq_10_wherever_not_negligible() {
        for &n in &[2usize, 3, 10, 25, 50, 100, 200] {
            let h = 2.5 * n as f64;
            let k = Kernels::new(n, h);
            let mut psi = vec![0.0; n];
            for j in 0..997 {
                let phase = -7.0 + 0.0311 * j as f64;
                let sum = k.eval(phase, &mut psi);
                let want = direct(n, h, phase);
                for i in 0..n {
                    assert!(
                        (psi[i] - want[i]).abs()
                            <= 7e-13 + 1e-15 * h * (1.0 + phase.abs()) * want[i],
                        "n={n} i={i} phase={phase}: {} vs {}",
                        psi[i],
                        want[i]
                    );
                }
                let want_sum: f64 = want.iter().sum();
                assert!((sum - want_sum).abs() <= 7e-13 * n as f64 + 1e-13 * want_sum);
            }
        }
    }

    #[test]
    fn activation_windows_hold_exactly_the_non_zero_kernels() {
        let k = Kernels::new(25, 62.5);
        let mut a = Activation::new(25);
        let mut full = vec![0.0; 25];
        for j in 0..500 {
            let phase = 0.0131 * j as f64;
            k.activate(phase, &mut a);
            let sum = k.eval(phase, &mut full);
            assert_eq!(a.to_dense(), full);
            assert_eq!(a.sum(), sum);
            let mut inside = 0;
            a.for_each_run(|run, _| inside += run.len());
            assert_eq!(inside, 9);
            let w: Vec<f64> = (0..25).map(|i| i as f64).collect();
            let direct: f64 = full.iter().zip(&w).map(|(p, w)| p * w).sum::<f64>() / sum;
            assert!((a.mean(&w) - direct).abs() < 1e-12);
        }
    }

    #[test]
    fn the_avx2_build_gives_the_baseline_builds_bits() {
        // Where the CPU has no AVX2 both run the baseline build and the test holds trivially.
        let fast = Kernels::new(25, 62.5);
        let mut baseline = fast.clone();
        baseline.isa = Isa::Baseline;
        let (mut a, mut b) = (Activation::new(25), Activation::new(25));
        for j in 0..5000 {
            let phase = 0.00731 * j as f64;
            fast.activate(phase, &mut a);
            baseline.activate(phase, &mut b);
            assert_eq!(a.to_dense(), b.to_dense());
            assert_eq!(a.sum(), b.sum());
        }
    }

    #[test]
    fn kernels_peak_at_their_centres() {
        let k = Kernels::new(25, 62.5);
        let mut psi = vec![0.0; 25];
        for i in 0..25 {
            k.eval(k.centre(i), &mut psi);
            assert!((psi[i] - 1.0).abs() < 1e-15 * 62.5);
            let max = psi.iter().cloned().fold(0.0, f64::max);
            assert_eq!(max, psi[i]);
        }
    }

    #[test]
    fn only_a_few_kernels_are_evaluated_at_the_papers_width() {
        let k = Kernels::new(25, 62.5);
        assert_eq!(k.span(), 9, "reach {}", k.reach);
    }
}
