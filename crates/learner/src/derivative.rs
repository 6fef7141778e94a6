//! Causal estimates of y, ẏ and ÿ of the demonstration by a Savitzky–Golay filter.
//!
//! A polynomial of degree p is fitted by least squares to the last L samples and evaluated at the
//! centre of the window. The three estimates are therefore all of the same instant, (L − 1)/2
//! ticks before the newest sample. The learner uses an even L, so that this instant is the middle
//! of a tick, (L − 1)/2 = L/2 − ½ ticks back, and pairs the estimates with that tick's Ω, Φ and
//! kernel activations. The filter is exact for polynomials of degree ≤ p; for a sinusoid of
//! frequency ω its gain is [`SavitzkyGolay::gain`], which tends to 1 as ω·dt → 0.

/// Estimates of one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivatives {
    /// Smoothed position.
    pub y: f64,
    /// Velocity, units per second.
    pub yd: f64,
    /// Acceleration, units per second².
    pub ydd: f64,
}

/// A fixed-window Savitzky–Golay differentiator over a ring buffer.
///
/// The ring is stored twice over (each sample written at i and i + L), so that the window is
/// always one contiguous slice and the three estimates are plain dot products.
#[derive(Debug, Clone)]
pub struct SavitzkyGolay {
    ring: Box<[f64]>,
    window: usize,
    head: usize,
    filled: usize,
    /// Coefficients for value, first and second derivative, oldest sample first, scaled by dt.
    c0: Box<[f64]>,
    c1: Box<[f64]>,
    c2: Box<[f64]>,
}

impl SavitzkyGolay {
    /// Window of `window` samples, polynomial degree `degree` (2 ≤ degree < window), interval `dt`.
    pub fn new(window: usize, degree: usize, dt: f64) -> Self {
        assert!(degree >= 2 && degree < window, "need 2 ≤ degree < window");
        let [c0, c1, c2] = coefficients(window, degree);
        let scale = |c: Vec<f64>, s: f64| -> Box<[f64]> { c.into_iter().map(|v| v * s).collect() };
        Self {
            ring: vec![0.0; 2 * window].into(),
            window,
            head: 0,
            filled: 0,
            c0: scale(c0, 1.0),
            c1: scale(c1, 1.0 / dt),
            c2: scale(c2, 1.0 / (dt * dt)),
        }
    }

    /// The delay (L − 1)/2 of the estimates behind the newest sample, in ticks.
    pub fn delay(&self) -> f64 {
        (self.window - 1) as f64 / 2.0
    }

    /// Forgets the window (a gap in the demonstration); estimates resume after L new samples.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.head = 0;
    }

    /// Adds the newest sample; returns the estimates of the window's centre once the window is full.
    pub fn push(&mut self, y: f64) -> Option<Derivatives> {
        let len = self.window;
        self.ring[self.head] = y;
        self.ring[self.head + len] = y;
        self.head += 1;
        if self.head == len {
            self.head = 0;
        }
        self.filled = (self.filled + 1).min(len);
        if self.filled < len {
            return None;
        }
        // The oldest sample is at `head`; the window is ring[head..head + L].
        let window = &self.ring[self.head..self.head + len];
        let dot = |c: &[f64]| -> f64 { c.iter().zip(window).map(|(c, v)| c * v).sum() };
        Some(Derivatives {
            y: dot(&self.c0),
            yd: dot(&self.c1),
            ydd: dot(&self.c2),
        })
    }

    /// Complex gain of the (value, first, second derivative) estimates for e^{iωt}, relative to the
    /// exact (1, iω, −ω²) at the centre instant: real, as the window is symmetric.
    pub fn gain(&self, omega: f64, dt: f64) -> [f64; 3] {
        let centre = self.delay();
        let mut g = [0.0; 3];
        for k in 0..self.window {
            let theta = omega * dt * (k as f64 - centre);
            g[0] += self.c0[k] * theta.cos();
            g[1] += self.c1[k] * theta.sin();
            g[2] += self.c2[k] * theta.cos();
        }
        [g[0], g[1] / omega, -g[2] / (omega * omega)]
    }
}

/// Least-squares polynomial coefficients at the window centre, oldest sample first, for the
/// normalised positions x = (k − c)/c, c = (L − 1)/2; derivative coefficients are per tick (the
/// caller divides by dt^d).
fn coefficients(window: usize, degree: usize) -> [Vec<f64>; 3] {
    let p = degree + 1;
    let c = (window - 1) as f64 / 2.0;
    let xs: Vec<f64> = (0..window).map(|k| (k as f64 - c) / c).collect();
    // Normal equations A a = Vᵀ e_j solved once for all samples: G = (VᵀV)⁻¹ Vᵀ.
    let mut a = vec![vec![0.0; p]; p];
    for x in &xs {
        for (r, row) in a.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v += x.powi((r + c) as i32);
            }
        }
    }
    let inv = invert(a);
    let mut out = [
        vec![0.0; xs.len()],
        vec![0.0; xs.len()],
        vec![0.0; xs.len()],
    ];
    for (k, x) in xs.iter().enumerate() {
        // Row d of G times d! is the d-th derivative at x = 0, in units of x.
        for (d, o) in out.iter_mut().enumerate() {
            let factorial = [1.0, 1.0, 2.0][d];
            let g: f64 = (0..p).map(|c| inv[d][c] * x.powi(c as i32)).sum();
            // x = (k − c)/c: d/dk = (1/c) d/dx.
            o[k] = factorial * g / c.powi(d as i32);
        }
    }
    out
}

/// Gauss–Jordan inverse with partial pivoting of a small symmetric positive definite matrix.
fn invert(mut a: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let d = a[col][col];
        for c in 0..n {
            a[col][c] /= d;
            inv[col][c] /= d;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                for c in 0..n {
                    a[r][c] -= f * a[col][c];
                    inv[r][c] -= f * inv[col][c];
                }
            }
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_its_degree() {
        let dt = 0.01;
        for (window, degree) in [(5, 2), (7, 3), (8, 3), (7, 4), (11, 4), (12, 6)] {
            let mut sg = SavitzkyGolay::new(window, degree, dt);
            let poly = |t: f64| -> [f64; 3] {
                let mut v = [0.0; 3];
                for k in 0..=degree {
                    let c = 0.3 + 0.7 * k as f64;
                    v[0] += c * t.powi(k as i32);
                    if k >= 1 {
                        v[1] += c * k as f64 * t.powi(k as i32 - 1);
                    }
                    if k >= 2 {
                        v[2] += c * (k * (k - 1)) as f64 * t.powi(k as i32 - 2);
                    }
                }
                v
            };
            let mut last = None;
            for i in 0..40 {
                last = sg.push(poly(i as f64 * dt)[0]);
            }
            let d = last.unwrap();
            let want = poly((39.0 - sg.delay()) * dt);
            assert!((d.y - want[0]).abs() < 1e-9, "L={window} p={degree}");
            assert!(
                (d.yd - want[1]).abs() < 1e-6 * want[1].abs().max(1.0),
                "L={window} p={degree}"
            );
            assert!(
                (d.ydd - want[2]).abs() < 1e-4 * want[2].abs().max(1.0),
                "L={window} p={degree}"
            );
        }
    }

    #[test]
    fn sine_estimates_match_the_stated_gain() {
        let (dt, omega) = (0.01, 6.0 * std::f64::consts::PI);
        let mut sg = SavitzkyGolay::new(10, 4, dt);
        let gain = sg.gain(omega, dt);
        let mut last = None;
        for i in 0..100 {
            last = sg.push((omega * i as f64 * dt).sin());
        }
        let d = last.unwrap();
        let t = (99.0 - 4.5) * dt;
        assert!((d.y - gain[0] * (omega * t).sin()).abs() < 1e-12);
        assert!((d.yd - gain[1] * omega * (omega * t).cos()).abs() < 1e-9);
        assert!((d.ydd + gain[2] * omega * omega * (omega * t).sin()).abs() < 1e-7);
        // At 3 Hz the default filter loses less than 0.1 % of ẏ and ÿ.
        assert!(gain.iter().all(|g| *g > 0.998 && *g <= 1.0), "{gain:?}");
    }

    #[test]
    fn needs_a_full_window_and_reset_empties_it() {
        let mut sg = SavitzkyGolay::new(5, 2, 0.01);
        for _ in 0..4 {
            assert!(sg.push(1.0).is_none());
        }
        assert!(sg.push(1.0).is_some());
        sg.reset();
        assert!(sg.push(1.0).is_none());
    }
}
