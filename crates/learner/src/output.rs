//! The output dynamical system, eqs. (8)–(11): a periodic DMP whose forcing term is learned.
//!
//! ```text
//! ż = Ω (α_z (β_z (g − y) − z) + Σ Ψ_i w_i r / Σ Ψ_i)      (8)
//! ẏ = Ω z                                                  (9)
//! ```
//!
//! The kernels are the clock's: it evaluates Ψ once per tick at the tick's mid-phase
//! ([`crate::kernels::Activation`]) for every output system it drives.
//!
//! Integration: over one tick the forcing term f is held at its value at the tick's mid-phase, and
//! the remaining linear system is advanced by its exact propagator e^{A dt} (zero-order hold). This
//! is exact for constant f, unconditionally stable for any Ω·dt (explicit Euler at dt is unstable
//! for Ω > 2/(α_z dt) = 25 rad/s with the paper's gains, i.e. a modulated 4 Hz), and costs one `exp`.
//!
//! The slow-down feedback of eq. (16), ẏ = Ω (z + α_py (ỹ − y)), is linear in y and is part of the
//! same propagator.
//!
//! The limit repulsion of eqs. (18)–(19), ẏ = Ω (z + l(y)) with l singular at the limits, is applied
//! after the linear step as an implicit step: y' = y + Ω dt l(y'), solved by bisection inside the
//! limits. Its right-hand side decreases without bound towards each limit, so the root exists, is
//! unique, and lies strictly inside: y cannot cross a limit or become infinite, whatever γ and Ω·dt.

use crate::global_rls::GlobalRls;
use crate::kernels::Activation;
use crate::params::Fit;
use crate::rls::KernelRls;

/// Continuous-time gains of eq. (8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// α_z.
    pub alpha_z: f64,
    /// β_z.
    pub beta_z: f64,
}

impl Gains {
    /// The learning target of eq. (11): f_targ = ÿ/Ω² − α_z (β_z (g − y) − ẏ/Ω).
    pub fn target(&self, y: f64, yd: f64, ydd: f64, omega: f64, g: f64) -> f64 {
        ydd / (omega * omega) - self.alpha_z * (self.beta_z * (g - y) - yd / omega)
    }
}

/// One DOF's output system: state (y, z), modulation (g, r) and learned weights.
#[derive(Debug, Clone)]
pub struct OutputSystem {
    /// Position y.
    pub y: f64,
    /// Scaled velocity z = ẏ/Ω.
    pub z: f64,
    /// Anchor point g of the oscillation (baseline).
    pub g: f64,
    /// Amplitude parameter r.
    pub r: f64,
    /// The DOF's scale (RMS about its baseline): the unit of distances for the feedback gains.
    pub scale: f64,
    /// Limits (lo, hi) that y is repelled from, eqs. (18)–(19), and γ·scale⁴.
    limits: Option<(f64, f64)>,
    gamma: f64,
    gains: Gains,
    /// 1/(α_z β_z).
    inv_ab: f64,
    rls: Weights,
    /// Copies of the fit kept from earlier ([`OutputSystem::keep`]): the newer and the older.
    kept: Weights,
    older: Weights,
    propagator: Propagator,
}

/// The on-line fit of the weights: per kernel (the paper) or global.
#[derive(Debug, Clone)]
enum Weights {
    PerKernel(KernelRls),
    Global(GlobalRls),
}

impl Weights {
    /// Copies `other`'s fit, of the same kind and size, without allocating.
    fn copy_from(&mut self, other: &Self) {
        match (self, other) {
            (Weights::PerKernel(a), Weights::PerKernel(b)) => a.copy_from(b),
            (Weights::Global(a), Weights::Global(b)) => a.copy_from(b),
            (a, b) => a.clone_from(b),
        }
    }

    fn weights(&self) -> &[f64] {
        match self {
            Weights::PerKernel(r) => r.weights(),
            Weights::Global(r) => r.weights(),
        }
    }

    fn set_weights(&mut self, w: &[f64]) {
        match self {
            Weights::PerKernel(r) => r.set_weights(w),
            Weights::Global(r) => r.set_weights(w),
        }
    }

    fn reset_covariance(&mut self) {
        match self {
            Weights::PerKernel(r) => r.reset_covariance(),
            Weights::Global(r) => r.reset_covariance(),
        }
    }

    fn set_lambda(&mut self, lambda: f64) {
        match self {
            Weights::PerKernel(r) => r.set_lambda(lambda),
            Weights::Global(r) => r.set_lambda(lambda),
        }
    }

    fn update_active(&mut self, a: &Activation, f_targ: f64, r: f64) {
        match self {
            Weights::PerKernel(rls) => rls.update_active(a, f_targ, r),
            Weights::Global(rls) => rls.update_active(a, f_targ, r),
        }
    }
}

impl OutputSystem {
    /// An output system with N weights, RLS parameters (P₀, λ, P_max), at rest at y = g.
    pub fn new(n: usize, gains: Gains, p0: f64, lambda: f64, p_max: f64, g: f64, r: f64) -> Self {
        Self {
            y: g,
            z: 0.0,
            g,
            r,
            scale: 1.0,
            limits: None,
            gamma: 0.0,
            gains,
            inv_ab: 1.0 / (gains.alpha_z * gains.beta_z),
            rls: Weights::PerKernel(KernelRls::new(n, p0, lambda, p_max)),
            kept: Weights::PerKernel(KernelRls::new(n, p0, lambda, p_max)),
            older: Weights::PerKernel(KernelRls::new(n, p0, lambda, p_max)),
            propagator: Propagator::default(),
        }
    }

    /// The same system with its weights fitted by `fit` (a fresh fit with the same P₀, λ, P_max).
    pub fn with_fit(mut self, fit: Fit, p0: f64, lambda: f64, p_max: f64) -> Self {
        let n = self.rls.weights().len();
        self.rls = match fit {
            Fit::PerKernel => Weights::PerKernel(KernelRls::new(n, p0, lambda, p_max)),
            Fit::Global => Weights::Global(GlobalRls::new(n, p0, lambda, p_max)),
        };
        self.kept = self.rls.clone();
        self.older = self.rls.clone();
        self
    }

    /// Keeps a copy of the fit as it is now; the copy kept before becomes the older one
    /// (allocation-free).
    pub fn keep(&mut self) {
        std::mem::swap(&mut self.kept, &mut self.older);
        self.kept.copy_from(&self.rls);
    }

    /// Returns the fit to the older of the two copies kept (allocation-free).
    pub fn restore_older(&mut self) {
        self.rls.copy_from(&self.older);
    }

    /// The gains α_z, β_z.
    pub fn gains(&self) -> Gains {
        self.gains
    }

    /// The learned weights w_i.
    pub fn weights(&self) -> &[f64] {
        self.rls.weights()
    }

    /// Replaces the learned weights.
    pub fn set_weights(&mut self, w: &[f64]) {
        self.rls.set_weights(w);
    }

    /// Replaces the learned weights and restarts their inverse covariances at P₀.
    pub fn reset_weights(&mut self, w: &[f64]) {
        self.rls.set_weights(w);
        self.rls.reset_covariance();
    }

    /// The learned forcing term f = Σ Ψ_i w_i r / Σ Ψ_i at amplitude r, for activations `a`.
    pub fn forcing(&self, a: &Activation) -> f64 {
        a.mean(self.rls.weights()) * self.r
    }

    /// Sets the forgetting factor λ of the next RLS steps.
    pub fn set_lambda(&mut self, lambda: f64) {
        self.rls.set_lambda(lambda);
    }

    /// One RLS step, eqs. (13)–(15): the target `f_targ` observed at activations `a`, regressor r.
    pub fn learn(&mut self, a: &Activation, f_targ: f64, r: f64) {
        self.rls.update_active(a, f_targ, r);
    }

    /// Advances (y, z) by `dt` at frequency Ω with the forcing of the tick's mid-phase
    /// activations `a_mid` held over the step. `feedback` is (α_py, ỹ) of eq. (16), or None.
    pub fn step(&mut self, omega: f64, a_mid: &Activation, dt: f64, feedback: Option<(f64, f64)>) {
        let f = self.forcing(a_mid);
        self.advance(omega, f, dt, feedback);
        if let Some((lo, hi)) = self.limits {
            self.y = repel(self.y, lo, hi, self.gamma * self.scale.powi(4), omega * dt);
        }
    }

    /// Sets the limits y is repelled from (eqs. (18)–(19)) with strength γ, or removes them.
    pub fn set_limits(&mut self, limits: Option<(f64, f64)>, gamma: f64) {
        self.limits = limits;
        self.gamma = gamma;
    }

    /// The limits y is repelled from, if any.
    pub fn limits(&self) -> Option<(f64, f64)> {
        self.limits
    }

    /// Advances (y, z) by `dt` with a given forcing f held constant.
    pub fn advance(&mut self, omega: f64, f: f64, dt: f64, feedback: Option<(f64, f64)>) {
        let Gains {
            alpha_z: a,
            beta_z: b,
        } = self.gains;
        let (c, y_meas) = feedback.unwrap_or((0.0, 0.0));
        // Equilibrium of ẏ = Ω(z + c(ỹ − y)), ż = Ω(ab(g − y) − a z + f).
        let (y_star, z_star) = if c == 0.0 {
            (self.g + f * self.inv_ab, 0.0)
        } else {
            let y_star = (a * b * self.g + a * c * y_meas + f) / (a * b + a * c);
            (y_star, c * (y_star - y_meas))
        };
        let m = self.propagator.get(omega * dt, a, b, c);
        let (dy, dz) = (self.y - y_star, self.z - z_star);
        self.y = y_star + m[0] * dy + m[1] * dz;
        self.z = z_star + m[2] * dy + m[3] * dz;
    }
}

/// The implicit repulsion step: the y' in (lo, hi) with y' = y + h (A/(y' − lo)³ − A/(hi − y')³),
/// h = Ω·dt, A = γ·scale⁴ (eq. (19) at both limits). The left side minus the right increases
/// strictly from −∞ to +∞ over (lo, hi), so bisection finds the unique root; 60 halvings reach
/// the resolution of a double.
fn repel(y: f64, lo: f64, hi: f64, a: f64, h: f64) -> f64 {
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return y;
    }
    let residual = |v: f64| v - y - h * (a / (v - lo).powi(3) - a / (hi - v).powi(3));
    let (mut l, mut u) = (lo, hi);
    for _ in 0..60 {
        let m = 0.5 * (l + u);
        if m <= l || m >= u {
            break;
        }
        if residual(m) > 0.0 {
            u = m;
        } else {
            l = m;
        }
    }
    // Strictly inside, even when the limits are a few ulps apart.
    (0.5 * (l + u)).clamp(lo.next_up(), hi.next_down())
}

/// e^{A τ} for A = [[−c, 1], [−a b, −a]] and τ = Ω·dt, cached on its arguments.
#[derive(Debug, Clone, Default)]
struct Propagator {
    key: [f64; 4],
    m: [f64; 4],
}

impl Propagator {
    fn get(&mut self, tau: f64, a: f64, b: f64, c: f64) -> [f64; 4] {
        let key = [tau, a, b, c];
        if key != self.key {
            self.key = key;
            self.m = expm2(tau, a, b, c);
        }
        self.m
    }
}

/// e^{A τ}, A = [[−c, 1], [−ab, −a]], by e^{Aτ} = e^{μτ} (C(τ) I + S(τ) (A − μ I)), μ = tr A / 2,
/// where C, S are cosh/sinh, cos/sin or their limit by the sign of q = μ² − det A.
fn expm2(tau: f64, a: f64, b: f64, c: f64) -> [f64; 4] {
    let mu = -(a + c) / 2.0;
    let det = a * b + a * c;
    let q = mu * mu - det;
    let qt2 = q * tau * tau;
    let (cc, s) = if qt2.abs() < 1e-6 {
        // Series of cosh(ντ) and sinh(ντ)/ν in ν² = q: exact to O((qτ²)³).
        (
            1.0 + qt2 / 2.0 + qt2 * qt2 / 24.0,
            tau * (1.0 + qt2 / 6.0 + qt2 * qt2 / 120.0),
        )
    } else if q > 0.0 {
        let nu = q.sqrt();
        ((nu * tau).cosh(), (nu * tau).sinh() / nu)
    } else {
        let nu = (-q).sqrt();
        ((nu * tau).cos(), (nu * tau).sin() / nu)
    };
    let e = crate::fastmath::exp(mu * tau);
    // A − μI = [[−c − μ, 1], [−ab, −a − μ]].
    [
        e * (cc + s * (-c - mu)),
        e * s,
        e * s * (-a * b),
        e * (cc + s * (-a - mu)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAINS: Gains = Gains {
        alpha_z: 8.0,
        beta_z: 2.0,
    };

    fn system() -> OutputSystem {
        OutputSystem::new(25, GAINS, 1.0, 1.0, 1e6, 0.0, 1.0)
    }

    /// The continuous solution by RK4 at a tiny step, the reference for the propagator.
    #[allow(clippy::too_many_arguments)]
    fn rk4(
        mut y: f64,
        mut z: f64,
        omega: f64,
        f: f64,
        g: f64,
        c: f64,
        ym: f64,
        t: f64,
    ) -> (f64, f64) {
        let (a, b) = (GAINS.alpha_z, GAINS.beta_z);
        let rhs = |y: f64, z: f64| {
            (
                omega * (z + c * (ym - y)),
                omega * (a * (b * (g - y) - z) + f),
            )
        };
        let steps = 100_000;
        let h = t / steps as f64;
        for _ in 0..steps {
            let k1 = rhs(y, z);
            let k2 = rhs(y + h / 2.0 * k1.0, z + h / 2.0 * k1.1);
            let k3 = rhs(y + h / 2.0 * k2.0, z + h / 2.0 * k2.1);
            let k4 = rhs(y + h * k3.0, z + h * k3.1);
            y += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            z += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        (y, z)
    }

    #[test]
    fn propagator_is_exact_for_constant_forcing() {
        for &(omega, c) in &[
            (2.0 * std::f64::consts::PI, 0.0),
            (40.0, 0.0),
            (3.0, 0.7),
            (10.0, 5.0),
            (0.5, 0.0),
        ] {
            let mut s = system();
            s.y = 0.3;
            s.z = -1.2;
            s.g = 0.1;
            let feedback = (c > 0.0).then_some((c, 0.8));
            s.advance(omega, 2.5, 0.01, feedback);
            let (y, z) = rk4(0.3, -1.2, omega, 2.5, 0.1, c, 0.8, 0.01);
            assert!(
                (s.y - y).abs() < 1e-12 && (s.z - z).abs() < 1e-12,
                "Ω={omega} c={c}: {} {} vs {y} {z}",
                s.y,
                s.z
            );
        }
    }

    #[test]
    fn stable_at_any_frequency() {
        let mut s = system();
        s.y = 1.0;
        for _ in 0..1000 {
            s.advance(500.0, 0.0, 0.01, None);
        }
        assert!(s.y.abs() < 1e-12 && s.z.abs() < 1e-12);
    }

    #[test]
    fn rests_at_g_plus_f_over_alpha_beta() {
        let mut s = system();
        s.g = 2.0;
        for _ in 0..2000 {
            s.advance(6.0, 4.0, 0.01, None);
        }
        assert!((s.y - (2.0 + 4.0 / 16.0)).abs() < 1e-12);
    }

    #[test]
    fn repulsion_keeps_y_strictly_inside_its_limits() {
        for &a in &[1e-6, 1e-3, 1.0, 1e3] {
            for &y in &[-5.0, -1.0, -0.999_999, 0.0, 0.5, 1.0, 1.000_001, 7.0] {
                for &h in &[1e-4, 0.06, 1.0, 100.0] {
                    let v = repel(y, -1.0, 1.0, a, h);
                    assert!(
                        v > -1.0 && v < 1.0 && v.is_finite(),
                        "a={a} y={y} h={h}: {v}"
                    );
                    let rhs = y + h * (a / (v + 1.0).powi(3) - a / (1.0 - v).powi(3));
                    // The implicit equation holds to the bisection's resolution, where it can.
                    if (y > -0.9 && y < 0.9) && h <= 1.0 {
                        assert!(
                            (v - rhs).abs() < 1e-9 * (1.0 + rhs.abs()),
                            "a={a} y={y} h={h}"
                        );
                    }
                }
            }
        }
        // Far from the limits it barely acts.
        let v = repel(0.1, -1.0, 1.0, 1e-3, 0.06);
        assert!((v - 0.1).abs() < 1e-4);
    }

    #[test]
    fn target_inverts_the_dynamics() {
        // y = sin Ωt: ẏ = Ω cos, ÿ = −Ω² sin; eq. (8) with ż = ÿ/Ω and z = ẏ/Ω must give back f_targ.
        let (omega, t, g) = (5.0_f64, 0.3_f64, 0.2);
        let (y, yd, ydd) = (
            (omega * t).sin(),
            omega * (omega * t).cos(),
            -omega * omega * (omega * t).sin(),
        );
        let f = GAINS.target(y, yd, ydd, omega, g);
        let zdot = omega * (8.0 * (2.0 * (g - y) - yd / omega) + f);
        assert!((zdot - ydd / omega).abs() < 1e-12);
    }
}
