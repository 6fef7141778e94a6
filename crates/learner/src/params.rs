//! Parameters of the learner, with the paper's defaults, as read from the `[learner]` config section.
//!
//! Every struct rejects unknown keys (`deny_unknown_fields`) so that a typo in a config file is an
//! error naming the key, never a silently ignored setting. [`LearnerParams::validate`] checks the
//! values; nothing is built from parameters that did not pass it.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An invalid parameter: which key, and what was wrong with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("learner parameter `{key}`: {message}")]
pub struct ParamError {
    /// Dotted key of the offending parameter, relative to `[learner]`.
    pub key: &'static str,
    /// What was expected.
    pub message: String,
}

impl ParamError {
    pub(crate) fn new(key: &'static str, message: impl Into<String>) -> Self {
        Self {
            key,
            message: message.into(),
        }
    }
}

/// All parameters of a [`crate::Learner`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnerParams {
    /// Integration step and learning tick, s. The paper's 100 Hz loop: 0.01 s.
    pub dt: f64,
    /// Layer 1: the canonical dynamical system that finds Ω and Φ.
    pub canonical: CanonicalParams,
    /// Layer 2: the output dynamical system and its weight learning.
    pub output: OutputParams,
    /// The causal estimate of ẏ and ÿ of the demonstration.
    pub derivative: DerivativeParams,
    /// How the degrees of freedom share clocks.
    pub clock: ClockParams,
}

impl Default for LearnerParams {
    fn default() -> Self {
        Self {
            dt: 0.01,
            canonical: CanonicalParams::default(),
            output: OutputParams::default(),
            derivative: DerivativeParams::default(),
            clock: ClockParams::default(),
        }
    }
}

/// Which canonical system runs, and the parameters of each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CanonicalParams {
    /// The canonical system in use.
    pub system: CanonicalKind,
    /// Parameters of the paper's pool of adaptive-frequency oscillators, eqs. (1)–(5).
    pub pool: PoolParams,
    /// Parameters of the fixed-frequency clock.
    pub fixed: FixedParams,
}

impl Default for CanonicalParams {
    fn default() -> Self {
        Self {
            system: CanonicalKind::Pool,
            pool: PoolParams::default(),
            fixed: FixedParams::default(),
        }
    }
}

/// The available canonical systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CanonicalKind {
    /// The paper's feedback pool of M adaptive-frequency phase oscillators with the logic block
    /// choosing the lowest non-zero frequency, eqs. (1)–(5), exactly as written.
    Pool,
    /// A phase oscillator at a known, fixed frequency (learning with the frequency given, as
    /// before adaptive oscillators; the baseline the adaptive systems are measured against).
    Fixed,
}

/// Parameters of the fixed-frequency clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FixedParams {
    /// The frequency Ω, rad/s.
    pub omega: f64,
    /// The phase Φ at t = 0, rad.
    pub phase: f64,
}

impl Default for FixedParams {
    fn default() -> Self {
        Self {
            omega: 2.0 * PI,
            phase: 0.0,
        }
    }
}

/// Parameters of the paper's oscillator pool, eqs. (1)–(5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoolParams {
    /// Number of oscillators M. The paper: 5.
    pub m: usize,
    /// Coupling strength K of eqs. (1)–(2). The paper: 20.
    pub k: f64,
    /// Learning constant η of the amplitudes, eq. (5). The paper: 1.
    pub eta: f64,
    /// Initial frequencies ω0, rad/s, one per oscillator. Empty: [`default_omega0`].
    pub omega0: Vec<f64>,
    /// The logic block treats |ω| at or below this as the offset (0 Hz), rad/s.
    pub omega_zero: f64,
}

impl Default for PoolParams {
    fn default() -> Self {
        Self {
            m: 5,
            k: 20.0,
            eta: 1.0,
            omega0: Vec::new(),
            omega_zero: 0.5,
        }
    }
}

/// The default spread of initial frequencies for `m` oscillators, rad/s.
///
/// Geometric between π and 12π rad/s (0.5–6 Hz), following the paper's advice for Fig. 4: the
/// lowest one goes for the offset, the highest for the highest component, the others stay between.
/// Of the spreads measured (`docs/LEARNER.md`), this one settles fastest on the paper's
/// two-component signals (Figs. 8 and 14). For m = 1 it is the 2π rad/s of Fig. 3.
pub fn default_omega0(m: usize) -> Vec<f64> {
    match m {
        0 => Vec::new(),
        1 => vec![2.0 * PI],
        _ => {
            let (lo, hi): (f64, f64) = (PI, 12.0 * PI);
            let ratio = (hi / lo).powf(1.0 / (m - 1) as f64);
            (0..m).map(|i| lo * ratio.powi(i as i32)).collect()
        }
    }
}

/// Parameters of the output dynamical system, eqs. (8)–(15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Number of kernels N, centres c_i equally spaced on [0, 2π). The paper: 25.
    pub n: usize,
    /// Kernel width h of eq. (10). Absent: 2.5·N, as the paper.
    pub h: Option<f64>,
    /// α_z of eq. (8). The paper: 8.
    pub alpha_z: f64,
    /// β_z of eq. (8). The paper: 2 (α_z = 4 β_z is critical damping).
    pub beta_z: f64,
    /// Forgetting factor λ of eq. (14), per tick, in (0, 1]. Memory time constant dt/(1 − λ).
    pub lambda: f64,
    /// Initial P_i of eq. (14). The paper: 1.
    pub p0: f64,
    /// Upper bound on P_i: a guard against wind-up of a kernel not visited for a long time.
    pub p_max: f64,
    /// Anchor point g of eq. (8) used while learning, in the demonstration's units.
    pub g: f64,
    /// Amplitude parameter r of eq. (8) used while learning. The paper: 1.
    pub r: f64,
}

impl Default for OutputParams {
    fn default() -> Self {
        Self {
            n: 25,
            h: None,
            alpha_z: 8.0,
            beta_z: 2.0,
            lambda: 0.995,
            p0: 1.0,
            p_max: 1.0e6,
            g: 0.0,
            r: 1.0,
        }
    }
}

impl OutputParams {
    /// The kernel width in use: `h`, or 2.5·N when absent.
    pub fn width(&self) -> f64 {
        self.h.unwrap_or(2.5 * self.n as f64)
    }
}

/// Parameters of the causal Savitzky–Golay estimate of y, ẏ, ÿ of the demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DerivativeParams {
    /// Window L, even: a polynomial is fitted to the last L samples and evaluated at its centre, so
    /// the estimates are of the middle of the tick L/2 ticks back (a delay of (L − 1)/2 ticks).
    pub window: usize,
    /// Degree of the local polynomial, 2 ≤ degree < L.
    pub degree: usize,
}

impl Default for DerivativeParams {
    fn default() -> Self {
        Self {
            window: 10,
            degree: 4,
        }
    }
}

/// How the degrees of freedom are clocked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClockParams {
    /// The arrangement of clocks.
    pub mode: ClockMode,
}

impl Default for ClockParams {
    fn default() -> Self {
        Self {
            mode: ClockMode::PerDof,
        }
    }
}

/// The arrangement of clocks over degrees of freedom (Sect. 4.3, Fig. 17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// Each DOF has its own canonical system (Fig. 17, centre).
    PerDof,
}

fn finite_positive(key: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

fn finite_non_negative(key: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("must be finite and ≥ 0, got {v}"),
        ))
    }
}

fn finite(key: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParamError::new(key, format!("must be finite, got {v}")))
    }
}

impl LearnerParams {
    /// Checks every value; the learner is only ever built from parameters that pass.
    pub fn validate(&self) -> Result<(), ParamError> {
        finite_positive("dt", self.dt)?;
        if self.dt > 0.1 {
            return Err(ParamError::new(
                "dt",
                format!("must be ≤ 0.1 s, got {}", self.dt),
            ));
        }
        let pool = &self.canonical.pool;
        if !(1..=64).contains(&pool.m) {
            return Err(ParamError::new(
                "canonical.pool.m",
                format!("must be in 1..=64, got {}", pool.m),
            ));
        }
        finite_non_negative("canonical.pool.k", pool.k)?;
        finite_non_negative("canonical.pool.eta", pool.eta)?;
        finite_non_negative("canonical.pool.omega_zero", pool.omega_zero)?;
        finite_positive("canonical.fixed.omega", self.canonical.fixed.omega)?;
        finite("canonical.fixed.phase", self.canonical.fixed.phase)?;
        if !pool.omega0.is_empty() {
            if pool.omega0.len() != pool.m {
                return Err(ParamError::new(
                    "canonical.pool.omega0",
                    format!(
                        "has {} values but canonical.pool.m is {}",
                        pool.omega0.len(),
                        pool.m
                    ),
                ));
            }
            if let Some(bad) = pool.omega0.iter().find(|w| !w.is_finite()) {
                return Err(ParamError::new(
                    "canonical.pool.omega0",
                    format!("must be finite, got {bad}"),
                ));
            }
        }
        let out = &self.output;
        if !(2..=1000).contains(&out.n) {
            return Err(ParamError::new(
                "output.n",
                format!("must be in 2..=1000, got {}", out.n),
            ));
        }
        finite_positive("output.h", out.width())?;
        // The nearest kernel is at most half a spacing away: keep it above the cut-off.
        let nearest_exponent = out.width() * ((std::f64::consts::PI / out.n as f64).cos() - 1.0);
        if nearest_exponent < -crate::kernels::CUTOFF / 2.0 {
            return Err(ParamError::new(
                "output.h",
                format!(
                    "{} is too narrow for {} kernels: they would not overlap",
                    out.width(),
                    out.n
                ),
            ));
        }
        finite_positive("output.alpha_z", out.alpha_z)?;
        finite_positive("output.beta_z", out.beta_z)?;
        if !(out.lambda.is_finite() && out.lambda > 0.0 && out.lambda <= 1.0) {
            return Err(ParamError::new(
                "output.lambda",
                format!("must be in (0, 1], got {}", out.lambda),
            ));
        }
        finite_positive("output.p0", out.p0)?;
        finite_positive("output.p_max", out.p_max)?;
        if out.p_max < out.p0 {
            return Err(ParamError::new(
                "output.p_max",
                format!("must be ≥ output.p0 = {}", out.p0),
            ));
        }
        finite("output.g", out.g)?;
        finite("output.r", out.r)?;
        let d = &self.derivative;
        if !(4..=100).contains(&d.window) || !d.window.is_multiple_of(2) {
            return Err(ParamError::new(
                "derivative.window",
                format!("must be even and in 4..=100, got {}", d.window),
            ));
        }
        if !(2..=6).contains(&d.degree) || d.degree >= d.window {
            return Err(ParamError::new(
                "derivative.degree",
                format!(
                    "must be in 2..=6 and below derivative.window, got {}",
                    d.degree
                ),
            ));
        }
        Ok(())
    }

    /// The initial frequencies of the pool: the configured ones, or [`default_omega0`].
    pub fn omega0(&self) -> Vec<f64> {
        let pool = &self.canonical.pool;
        if pool.omega0.is_empty() {
            default_omega0(pool.m)
        } else {
            pool.omega0.clone()
        }
    }
}

#[cfg(test)]
#[allow(clippy::field_reassign_with_default)] // one changed field per case reads best
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let p = LearnerParams::default();
        p.validate().unwrap();
        assert_eq!(p.canonical.pool.m, 5);
        assert_eq!(p.canonical.pool.k, 20.0);
        assert_eq!(p.canonical.pool.eta, 1.0);
        assert_eq!(p.output.n, 25);
        assert_eq!(p.output.width(), 62.5);
        assert_eq!((p.output.alpha_z, p.output.beta_z), (8.0, 2.0));
        assert_eq!(p.dt, 0.01);
    }

    #[test]
    fn default_spread_is_increasing_and_spans_the_range() {
        let w = default_omega0(5);
        assert_eq!(w.len(), 5);
        assert!((w[0] - PI).abs() < 1e-12 && (w[4] - 12.0 * PI).abs() < 1e-9);
        assert!(w.windows(2).all(|p| p[1] > p[0]));
        assert_eq!(default_omega0(1), vec![2.0 * PI]);
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut p = LearnerParams::default();
        p.output.lambda = 1.5;
        assert_eq!(p.validate().unwrap_err().key, "output.lambda");
        let mut p = LearnerParams::default();
        p.canonical.pool.omega0 = vec![1.0, 2.0];
        assert_eq!(p.validate().unwrap_err().key, "canonical.pool.omega0");
        let mut p = LearnerParams::default();
        p.dt = f64::NAN;
        assert_eq!(p.validate().unwrap_err().key, "dt");
        let mut p = LearnerParams::default();
        p.derivative.degree = 8;
        assert_eq!(p.validate().unwrap_err().key, "derivative.degree");
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err =
            serde_json::from_str::<LearnerParams>(r#"{"output": {"lamda": 0.9}}"#).unwrap_err();
        assert!(err.to_string().contains("lamda"), "{err}");
    }
}
