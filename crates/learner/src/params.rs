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
    /// Feedback terms of replay: slow-down (eqs. (16)–(17)) and limit repulsion (eqs. (18)–(19)).
    pub feedback: FeedbackParams,
}

impl Default for LearnerParams {
    /// The robust default: the PLL canonical system under its period supervisor, the global fit
    /// of the weights, the anchor at the demonstration's offset and a memory of five periods.
    /// Works on any units and frequencies from 0.25 to 6 Hz without tuning (`docs/LEARNER.md`).
    /// Every part is its own struct's `Default`, so a partial table never resets its siblings.
    fn default() -> Self {
        Self {
            dt: 0.01,
            canonical: CanonicalParams::default(),
            output: OutputParams::default(),
            derivative: DerivativeParams::default(),
            clock: ClockParams::default(),
            feedback: FeedbackParams::default(),
        }
    }
}

impl LearnerParams {
    /// The paper's system exactly: the pool of eqs. (1)–(5) with its logic block, the per-kernel
    /// fit of eqs. (12)–(15), g fixed and a fixed forgetting factor (for reproducing the paper's
    /// figures). Everything else is the default.
    pub fn paper() -> Self {
        let mut p = Self::default();
        p.canonical.system = CanonicalKind::Pool;
        p.output.fit = Fit::PerKernel;
        p.output.anchor = Anchor::Fixed;
        p.output.memory_periods = None;
        p
    }

    /// The parameters a preset starts from.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Default => Self::default(),
            Preset::Paper => Self::paper(),
        }
    }
}

/// A named starting point for the parameters (`learner.preset`), which the other keys then
/// override.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// [`LearnerParams::default`]: the robust system with the global fit.
    Default,
    /// [`LearnerParams::paper`]: the paper's pool, per-kernel fit, fixed anchor and fixed λ.
    Paper,
}

/// Gains of the feedback terms. Distances are measured in units of each DOF's scale (its RMS
/// about its baseline, as demonstrated), so the gains are unit-free.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedbackParams {
    /// α_py of eq. (16): how strongly y is pulled towards the measured ỹ while it is held away.
    pub alpha_py: f64,
    /// α_pΦ of eq. (17): how strongly the phase slows down with |ỹ − y| (in scales).
    pub alpha_pphi: f64,
    /// The part of |ỹ − y| (in scales) that eqs. (16)–(17) ignore: a robot's ordinary tracking
    /// error (a servo lags its target) must neither slow the phase nor pull y back.
    pub tolerance: f64,
    /// Ticks between sending y and measuring the ỹ that answers it (the servo's and the link's
    /// latency, fractions allowed): ỹ is compared with y of that long ago, interpolated, so that
    /// a servo that simply follows late does not read as being held. 0..=50.
    pub delay: f64,
    /// γ of eq. (19): strength of the repulsion from a DOF's limits (distances in scales).
    /// Documented range 1e-6 ..= 1.
    pub gamma: f64,
}

impl Default for FeedbackParams {
    fn default() -> Self {
        Self {
            alpha_py: 25.0,
            alpha_pphi: 500.0,
            tolerance: 0.1,
            delay: 0.0,
            gamma: 1e-3,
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
    /// Parameters of the robust canonical systems (normalisation, supervisor, lock, phase).
    pub robust: RobustParams,
}

impl Default for CanonicalParams {
    fn default() -> Self {
        Self {
            system: CanonicalKind::Pll,
            pool: PoolParams::default(),
            fixed: FixedParams::default(),
            robust: RobustParams::default(),
        }
    }
}

/// Parameters of the robust canonical systems: the oscillator runs on normalised input under a
/// period supervisor, with lock hysteresis and a phase whose step per tick is bounded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustParams {
    /// Harmonics M of the adaptive Fourier series.
    pub harmonics: usize,
    /// Coupling K of the adaptive oscillator, on the normalised input (unit-free), 1/s.
    pub k: f64,
    /// Learning constant η of the Fourier coefficients (unit-free), 1/s.
    pub eta: f64,
    /// Initial frequency ω0 of the adaptive oscillator, rad/s.
    pub omega0: f64,
    /// Lowest fundamental the supervisor looks for, Hz.
    pub min_frequency: f64,
    /// Highest fundamental the supervisor looks for, Hz.
    pub max_frequency: f64,
    /// YIN threshold on the normalised difference d': the first lag below it is the period.
    pub yin_threshold: f64,
    /// The input counts as periodic while d' at the period is below this.
    pub lock_aperiodicity: f64,
    /// A wandering input (a person's tempo, a heart's rate: no two cycles alike) counts as
    /// periodic while d' at its mean period, over a few periods, is below this.
    pub wander_aperiodicity: f64,
    /// Relative disagreement between oscillator and supervisor tolerated while locked.
    pub lock_tolerance: f64,
    /// Supervisor evaluations (5 per second) that a correction must persist before it is applied.
    pub confirm: usize,
    /// Largest extra phase step per tick, as a fraction of Ω·dt: Φ never moves by more than
    /// (1 + phase_margin)·Ω·dt in one tick.
    pub phase_margin: f64,
}

impl Default for RobustParams {
    fn default() -> Self {
        Self {
            harmonics: 8,
            k: 10.0,
            eta: 0.5,
            omega0: 2.0 * PI,
            min_frequency: 0.25,
            max_frequency: 6.0,
            yin_threshold: 0.2,
            lock_aperiodicity: 0.3,
            wander_aperiodicity: 0.55,
            lock_tolerance: 0.08,
            confirm: 3,
            phase_margin: 0.2,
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
    /// The adaptive Fourier series of Petrič et al. (2011) on normalised input, under a period
    /// supervisor, with lock detection and a continuous phase.
    Fourier,
    /// A phase-locked loop on the period supervisor: the fundamental's phase fitted over the last
    /// whole periods, with lock detection and a continuous phase.
    Pll,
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
    /// If set, λ follows the frequency so that the memory is this many periods:
    /// λ = exp(−Ω·dt / (2π·memory_periods)); `lambda` is then unused. Written `"off"` when
    /// unset (TOML has no null), and read from `"off"` or null.
    #[serde(with = "number_or_off")]
    pub memory_periods: Option<f64>,
    /// Initial P_i of eq. (14). The paper: 1.
    pub p0: f64,
    /// Upper bound on P_i: a guard against wind-up of a kernel not visited for a long time.
    pub p_max: f64,
    /// How the weights are fitted on-line.
    pub fit: Fit,
    /// How the anchor g of eq. (8) is set while learning.
    pub anchor: Anchor,
    /// Anchor point g of eq. (8) used while learning with `anchor = "fixed"`, in the
    /// demonstration's units.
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
            memory_periods: Some(5.0),
            p0: 1.0,
            p_max: 1.0e6,
            fit: Fit::Global,
            anchor: Anchor::Offset,
            g: 0.0,
            r: 1.0,
        }
    }
}

/// An optional number written as the number or as the string `"off"`.
mod number_or_off {
    use serde::de::{self, Deserializer, Visitor};
    use serde::ser::Serializer;
    use std::fmt;

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => s.serialize_f64(*x),
            None => s.serialize_str("off"),
        }
    }

    struct NumberOrOff;

    impl<'de> Visitor<'de> for NumberOrOff {
        type Value = Option<f64>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number or \"off\"")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
            Ok(Some(v))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
            Ok(Some(v as f64))
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
            Ok(Some(v as f64))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            if v == "off" {
                Ok(None)
            } else {
                Err(E::invalid_value(de::Unexpected::Str(v), &self))
            }
        }
        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            d.deserialize_any(self)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        d.deserialize_option(NumberOrOff)
    }
}

/// How the weights are fitted on-line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fit {
    /// The paper's per-kernel RLS, eqs. (12)–(15): N scalar regressions, O(active kernels) a tick.
    PerKernel,
    /// RLS over all N weights at once (one N×N covariance), fitting the normalised sum of eq. (8)
    /// itself: better on waveforms with several harmonics, O(N²) a tick.
    Global,
}

/// How the anchor g is set while learning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Anchor {
    /// g = `output.g` (the paper): the weights also encode the demonstration's offset.
    Fixed,
    /// g = the demonstration's mean over its last period: the weights encode the shape about its
    /// baseline, and g in replay is the baseline in the demonstration's units.
    Offset,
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
    /// With `mode = "groups"`: the DOF indices of each group; every DOF in exactly one.
    pub groups: Vec<Vec<usize>>,
    /// b of eqs. (20)–(21): coupling between the clocks during replay, rad/s (0: none).
    pub coupling: f64,
}

impl Default for ClockParams {
    fn default() -> Self {
        Self {
            mode: ClockMode::Common,
            groups: Vec::new(),
            coupling: 0.0,
        }
    }
}

/// The arrangement of clocks over degrees of freedom (Sect. 4.3, Fig. 17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// One clock for every DOF (Fig. 17, left): the DOF's common fundamental, found from the sum
    /// of their normalised signals, with each DOF's frequency ratio to it.
    Common,
    /// Each DOF has its own canonical system (Fig. 17, centre).
    PerDof,
    /// One common clock per group of DOF (Fig. 17, right), optionally coupled in replay.
    Groups,
}

impl ClockParams {
    /// The DOF of each clock for `n_dof` DOF, or why the arrangement does not fit.
    pub fn assignment(&self, n_dof: usize) -> Result<Vec<Vec<usize>>, ParamError> {
        match self.mode {
            ClockMode::Common => Ok(vec![(0..n_dof).collect()]),
            ClockMode::PerDof => Ok((0..n_dof).map(|d| vec![d]).collect()),
            ClockMode::Groups => {
                let mut seen = vec![false; n_dof];
                for g in &self.groups {
                    if g.is_empty() {
                        return Err(ParamError::new("clock.groups", "a group is empty"));
                    }
                    for &d in g {
                        if d >= n_dof {
                            return Err(ParamError::new(
                                "clock.groups",
                                format!("DOF {d} does not exist ({n_dof} DOF)"),
                            ));
                        }
                        if std::mem::replace(&mut seen[d], true) {
                            return Err(ParamError::new(
                                "clock.groups",
                                format!("DOF {d} is in two groups"),
                            ));
                        }
                    }
                }
                if let Some(d) = seen.iter().position(|s| !s) {
                    return Err(ParamError::new(
                        "clock.groups",
                        format!("DOF {d} is in no group"),
                    ));
                }
                Ok(self.groups.clone())
            }
        }
    }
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
        if self.canonical.fixed.omega >= PI / self.dt {
            return Err(ParamError::new(
                "canonical.fixed.omega",
                format!(
                    "{} rad/s is not below the loop's Nyquist rate π/dt = {} rad/s",
                    self.canonical.fixed.omega,
                    PI / self.dt
                ),
            ));
        }
        let r = &self.canonical.robust;
        if !(1..=crate::canonical::fourier::MAX_HARMONICS).contains(&r.harmonics) {
            return Err(ParamError::new(
                "canonical.robust.harmonics",
                format!(
                    "must be in 1..={}, got {}",
                    crate::canonical::fourier::MAX_HARMONICS,
                    r.harmonics
                ),
            ));
        }
        finite_non_negative("canonical.robust.k", r.k)?;
        finite_non_negative("canonical.robust.eta", r.eta)?;
        finite_positive("canonical.robust.omega0", r.omega0)?;
        finite_positive("canonical.robust.min_frequency", r.min_frequency)?;
        finite_positive("canonical.robust.max_frequency", r.max_frequency)?;
        if r.max_frequency <= r.min_frequency {
            return Err(ParamError::new(
                "canonical.robust.max_frequency",
                "must be above min_frequency",
            ));
        }
        if r.max_frequency * 4.0 * self.dt > 0.5 {
            return Err(ParamError::new(
                "canonical.robust.max_frequency",
                format!(
                    "{} Hz is beyond what the supervisor sees at dt = {} s",
                    r.max_frequency, self.dt
                ),
            ));
        }
        for (key, v) in [
            ("canonical.robust.yin_threshold", r.yin_threshold),
            ("canonical.robust.lock_aperiodicity", r.lock_aperiodicity),
            (
                "canonical.robust.wander_aperiodicity",
                r.wander_aperiodicity,
            ),
            ("canonical.robust.lock_tolerance", r.lock_tolerance),
            ("canonical.robust.phase_margin", r.phase_margin),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(ParamError::new(key, format!("must be in (0, 1), got {v}")));
            }
        }
        if r.confirm == 0 || r.confirm > 50 {
            return Err(ParamError::new(
                "canonical.robust.confirm",
                format!("must be in 1..=50, got {}", r.confirm),
            ));
        }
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
        if let Some(m) = out.memory_periods
            && !(m.is_finite() && (0.5..=1000.0).contains(&m))
        {
            return Err(ParamError::new(
                "output.memory_periods",
                format!("must be in [0.5, 1000], got {m}"),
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
        finite_non_negative("clock.coupling", self.clock.coupling)?;
        let f = &self.feedback;
        finite_non_negative("feedback.alpha_py", f.alpha_py)?;
        finite_non_negative("feedback.alpha_pphi", f.alpha_pphi)?;
        finite_non_negative("feedback.tolerance", f.tolerance)?;
        if !(f.delay.is_finite() && (0.0..=50.0).contains(&f.delay)) {
            return Err(ParamError::new(
                "feedback.delay",
                format!("must be in [0, 50] ticks, got {}", f.delay),
            ));
        }
        if !(f.gamma.is_finite() && (1e-6..=1.0).contains(&f.gamma)) {
            return Err(ParamError::new(
                "feedback.gamma",
                format!("must be in [1e-6, 1], got {}", f.gamma),
            ));
        }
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
    fn the_default_is_the_robust_system_and_valid() {
        let p = LearnerParams::default();
        p.validate().unwrap();
        assert_eq!(p.canonical.system, CanonicalKind::Pll);
        assert_eq!(p.output.anchor, Anchor::Offset);
        assert_eq!(p.output.fit, Fit::Global);
        assert_eq!(p.output.memory_periods, Some(5.0));
        assert_eq!(LearnerParams::preset(Preset::Default), p);
    }

    #[test]
    fn a_partial_table_keeps_its_siblings_at_the_default() {
        for text in [
            r#"{"output": {"n": 25}}"#,
            r#"{"canonical": {"pool": {"m": 5}}}"#,
            r#"{"canonical": {"robust": {"yin_threshold": 0.2}}}"#,
            r#"{"clock": {}, "feedback": {}, "derivative": {"window": 10}}"#,
        ] {
            let p: LearnerParams = serde_json::from_str(text).unwrap();
            assert_eq!(p, LearnerParams::default(), "{text}");
        }
    }

    #[test]
    fn the_paper_preset_is_the_papers_whole_system() {
        let p = LearnerParams::preset(Preset::Paper);
        assert_eq!(p, LearnerParams::paper());
        assert_eq!(p.canonical.system, CanonicalKind::Pool);
        assert_eq!(p.output.fit, Fit::PerKernel);
        assert_eq!(p.output.anchor, Anchor::Fixed);
        assert_eq!(p.output.memory_periods, None);
        assert_eq!(p.output.lambda, 0.995);
    }

    #[test]
    fn an_unset_memory_is_written_off_and_read_back() {
        let paper = LearnerParams::paper();
        let json = serde_json::to_string(&paper).unwrap();
        assert!(json.contains(r#""memory_periods":"off""#), "{json}");
        assert_eq!(serde_json::from_str::<LearnerParams>(&json).unwrap(), paper);
        let null: LearnerParams =
            serde_json::from_str(r#"{"output": {"memory_periods": null}}"#).unwrap();
        assert_eq!(null.output.memory_periods, None);
        let int: LearnerParams =
            serde_json::from_str(r#"{"output": {"memory_periods": 7}}"#).unwrap();
        assert_eq!(int.output.memory_periods, Some(7.0));
        let err = serde_json::from_str::<LearnerParams>(r#"{"output": {"memory_periods": "of"}}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("\"off\""), "{err}");
    }

    #[test]
    fn a_fixed_clock_at_or_above_nyquist_is_refused() {
        let mut p = LearnerParams::default();
        p.canonical.fixed.omega = PI / p.dt;
        assert_eq!(p.validate().unwrap_err().key, "canonical.fixed.omega");
        p.canonical.fixed.omega = 0.99 * PI / p.dt;
        p.validate().unwrap();
    }

    #[test]
    fn the_paper_configuration_has_the_papers_values() {
        let p = LearnerParams::paper();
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
