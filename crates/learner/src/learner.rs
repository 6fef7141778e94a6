//! The learner: canonical systems and output systems of several DOF, stepped together tick by tick.
//!
//! One [`Learner::step`] is one tick of dt. In [`LearnerMode::Learn`] with a demonstration sample, each
//! clock's canonical system adapts to its DOF's sample and each output system learns its weights;
//! without a sample (no demonstration) the clocks run free and learning pauses. In
//! [`LearnerMode::Replay`] each clock is the phase oscillator of eqs. (6)–(7) at a modulable Ω.
//!
//! Within a tick, the order is: step each canonical system and record the tick's (Ω, Φ at the
//! tick's middle, kernel activations there), once per clock; learn each DOF's weights from its
//! derivative estimates, which are of the middle of the tick L/2 ticks back, paired with that
//! tick's record; advance every (y, z) over the tick with the forcing of the tick's mid-phase.
//!
//! Switching modes never moves y, z or Φ: they are states that only integrate.
//! Nothing here allocates after [`Learner::new`].

use crate::anchor::PeriodMean;
use crate::canonical::Canonical;
use crate::canonical::normalize::Normalizer;
use crate::canonical::period::PeriodSupervisor;
use crate::canonical::robust::Remap;
use crate::derivative::SavitzkyGolay;
use crate::kernels::{Activation, Kernels};
use crate::outlier::{Envelope, HOLD_PERIODS};
use crate::output::{Gains, OutputSystem};
use crate::params::{Anchor, LearnerParams, ParamError};
use crate::phase::{ClockSample, History, wrap, wrap_pi};
use crate::quality::{
    ClockRecord, DofQuality, DofRecord, MIN_LOCKED_PERIODS, MIN_SECONDS, Quality, Verdict,
};
use crate::ratio::Ratio;
use crate::tempo::Tempo;

/// What the learner does with each tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LearnerMode {
    /// Adapt Ω and Φ to the demonstration and learn the weights.
    Learn,
    /// Reproduce the learned movement (e(t) = 0, Φ̇ = Ω).
    Replay,
}

/// A step or a modulation that was refused; the learner is unchanged.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The sample has the wrong number of values.
    #[error("expected {expected} values, one per DOF, got {got}")]
    WrongLength {
        /// Number of DOF.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A sample value is NaN or infinite.
    #[error("value for DOF {dof} is not finite ({value})")]
    NotFinite {
        /// Index of the DOF.
        dof: usize,
        /// The value.
        value: f64,
    },
    /// No such DOF or clock.
    #[error("index {index} out of range (there are {count})")]
    OutOfRange {
        /// The index given.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// A modulation value outside its domain.
    #[error("{what} must be finite{}", if *.non_negative { " and ≥ 0" } else { "" })]
    BadValue {
        /// Which parameter.
        what: &'static str,
        /// Whether it must also be non-negative.
        non_negative: bool,
    },
}

/// What a clock recorded of one tick: its (Φ, Ω, locked) and the kernel activations at the
/// tick's mid-phase, shared by every output system it drives.
#[derive(Debug, Clone)]
pub(crate) struct Tick {
    sample: ClockSample,
    act: Activation,
}

/// One clock: a canonical system and the (Ω, Φ) it hands to its output systems.
#[derive(Debug, Clone)]
pub(crate) struct Clock {
    pub(crate) canonical: Canonical,
    pub(crate) omega: f64,
    pub(crate) phase: f64,
    pub(crate) locked: bool,
    /// Whether Φ followed the canonical system's phase this tick.
    tracking: bool,
    /// Φ − (the canonical system's phase): set when learning resumes so that Φ does not jump,
    /// while the canonical system itself is left undisturbed.
    pub(crate) offset: f64,
    /// Ω of replay, modulable.
    pub(crate) replay_omega: f64,
    /// The tempo of the last locked periods, which a replay starts at.
    tempo: Tempo,
    /// Figures of the learning so far, for the primitive's quality.
    figures: ClockRecord,
    /// Whether the canonical system has reported a period since learning began.
    saw_period: bool,
    /// Whether the clock was locked at the previous learning tick.
    was_locked: bool,
    /// Locked ticks since its DOF last kept a copy of their fits, and whether each of the two
    /// copies (newer, older) was kept while locked without a break since.
    since_keep: usize,
    kept: [bool; 2],
    /// Whether the fits were returned to a kept copy at the last loss of lock (then g and the
    /// scale stay as kept until the clock locks again).
    restored: bool,
    /// The coupling term b Σ_j sin(Φ_j − Φ_i) of this replay tick, eqs. (20)–(21), computed from
    /// every clock's phase at the tick's start before any clock advances.
    pull: f64,
    /// Ticks of replay not yet applied to the canonical system: with e(t) = 0 its oscillators
    /// only run free (eqs. (6)–(7)), so they are advanced in one step when learning resumes.
    idle_ticks: u64,
    kernels: Kernels,
    ticks: History<Tick>,
    /// A re-mapping of the fundamental this tick, to be applied to every DOF of the clock.
    remap: Option<Remap>,
    /// Ticks during which learning waits after a re-mapping (the delayed targets straddle it).
    settle: usize,
    /// The DOF this clock drives. With several, the canonical system takes the sum of their
    /// normalised signals (whose period is the common one), and each member has its own period
    /// supervisor for its frequency ratio to the common fundamental.
    members: Box<[usize]>,
    norms: Box<[Normalizer]>,
    member_periods: Box<[PeriodSupervisor]>,
}

impl Clock {
    /// Records the tick that took Φ from `before` to the current Φ at Ω `omega`.
    fn record(&mut self, before: f64, omega: f64) {
        let mid = wrap(before + 0.5 * wrap_pi(self.phase - before));
        let tick = self.ticks.advance();
        tick.sample = ClockSample {
            phase: mid,
            omega,
            locked: self.locked,
            tracking: self.tracking,
        };
        self.kernels.activate(mid, &mut tick.act);
    }

    /// The tick being stepped.
    fn current(&self) -> &Tick {
        self.ticks.get(0)
    }

    /// Ω that a replay starts at: the tempo of the last locked periods, or the canonical
    /// system's Ω before a whole period was locked.
    pub(crate) fn learned_omega(&self) -> f64 {
        self.tempo.mean(self.omega).unwrap_or(self.omega)
    }
}

/// One degree of freedom: its derivative filter and output system.
#[derive(Debug, Clone)]
pub(crate) struct Dof {
    pub(crate) clock: usize,
    sg: SavitzkyGolay,
    pub(crate) out: OutputSystem,
    /// g and r of replay, modulable.
    pub(crate) replay_g: f64,
    pub(crate) replay_r: f64,
    /// Mean square of y_demo − y, exponentially weighted over about one second.
    error_ms: f64,
    demo: f64,
    /// The demonstration's mean over its last period (the anchor with `Anchor::Offset`).
    mean: PeriodMean,
    /// Mean square of y_demo − g while learning (for the DOF's scale), and its weight.
    scale_ms: f64,
    scale_weight: f64,
    /// The measured position ỹ for slow-down feedback, eqs. (16)–(17), if any.
    measured: Option<f64>,
    /// y of the last ⌊`feedback.delay`⌋ + 2 ticks (newest: the current y), for comparing with ỹ.
    past_y: History<f64>,
    /// Figures of the fit so far, for the primitive's quality.
    figures: DofRecord,
    /// The envelope that tells a sensor's drop-outs and spikes apart.
    envelope: Envelope,
    /// (g, scale) when the fit's copies were kept: newer, older.
    kept_gs: [(f64, f64); 2],
    /// Scratch for re-mapping the weights.
    scratch: Box<[f64]>,
    scratch_act: Activation,
}

impl Dof {
    /// The y sent `delay` ticks ago, linearly interpolated between ticks.
    fn sent(&self, delay: f64) -> f64 {
        let whole = delay.floor();
        let (newer, older) = (
            *self.past_y.get(whole as usize),
            *self.past_y.get(whole as usize + 1),
        );
        newer + (delay - whole) * (older - newer)
    }

    /// Carries the learned forcing term over a change of the fundamental: the new weights sample
    /// the old forcing term at Φ_sw + factor·(c_i − Φ_sw), and z = ẏ/Ω is rescaled so that ẏ does
    /// not jump. P is reset so that fresh data quickly refine the carried-over shape.
    fn remap(&mut self, remap: Remap, kernels: &Kernels) {
        for (i, w) in self.scratch.iter_mut().enumerate() {
            let old_phase = remap.pivot + remap.factor * wrap_pi(kernels.centre(i) - remap.pivot);
            kernels.activate(wrap(old_phase), &mut self.scratch_act);
            *w = self.scratch_act.mean(self.out.weights());
        }
        self.out.reset_weights(&self.scratch);
        self.out.z *= remap.factor;
    }
}

/// The two-layer system for several DOF.
#[derive(Debug, Clone)]
pub struct Learner {
    params: LearnerParams,
    gains: Gains,
    pub(crate) clocks: Box<[Clock]>,
    pub(crate) dofs: Box<[Dof]>,
    mode: LearnerMode,
    ticks: u64,
    /// Ticks learned from a demonstration sample.
    learn_ticks: u64,
    /// The quality a loaded primitive carried, while nothing has been learned since.
    pub(crate) loaded_quality: Option<Quality>,
    /// The sample learned from, outliers replaced by their DOF's last accepted sample.
    clean: Box<[f64]>,
    /// How long the current run of ticks with an outlier has lasted, s.
    outlier_run: f64,
    /// Ticks during which no weight is learned, after an outlier was bridged (the derivative
    /// window still holds the stand-in).
    bridged: usize,
    /// The derivative estimates are of the middle of the tick this many ticks back.
    delay: usize,
    error_decay: f64,
}

impl Learner {
    /// A learner for `n_dof` DOF, each with its own clock, in [`LearnerMode::Learn`], at rest at y = g.
    pub fn new(params: &LearnerParams, n_dof: usize) -> Result<Self, ParamError> {
        params.validate()?;
        if !(1..=256).contains(&n_dof) {
            return Err(ParamError::new(
                "dofs",
                format!("need 1..=256 DOF, got {n_dof}"),
            ));
        }
        let out = &params.output;
        let gains = Gains {
            alpha_z: out.alpha_z,
            beta_z: out.beta_z,
        };
        let delay = params.derivative.window / 2;
        // The longest period any clock may report, in ticks (for the anchor's window).
        let longest_period =
            (1.0 / params.canonical.robust.min_frequency / params.dt).ceil() as usize + 1;
        let blank = Tick {
            sample: ClockSample::default(),
            act: Activation::new(out.n),
        };
        let assignment = params.clock.assignment(n_dof)?;
        let mut clock_of = vec![0; n_dof];
        for (c, members) in assignment.iter().enumerate() {
            for &d in members {
                clock_of[d] = c;
            }
        }
        let robust = &params.canonical.robust;
        let clocks = assignment
            .iter()
            .map(|members| {
                let canonical = Canonical::new(params);
                let several = members.len() > 1;
                let window = (1.0 / robust.min_frequency).max(2.0);
                Clock {
                    members: members.clone().into(),
                    norms: if several {
                        members
                            .iter()
                            .map(|_| Normalizer::new(params.dt, window))
                            .collect()
                    } else {
                        Box::new([])
                    },
                    member_periods: if several {
                        members
                            .iter()
                            .map(|_| {
                                PeriodSupervisor::new(
                                    params.dt,
                                    4,
                                    1.0 / robust.max_frequency,
                                    1.0 / robust.min_frequency,
                                    window,
                                    robust.yin_threshold,
                                )
                            })
                            .collect()
                    } else {
                        Box::new([])
                    },
                    omega: canonical.omega(),
                    phase: canonical.phase(),
                    locked: canonical.locked(),
                    tracking: canonical.tracking(),
                    offset: 0.0,
                    replay_omega: canonical.omega(),
                    tempo: Tempo::new(1.0 / robust.min_frequency, params.dt),
                    figures: ClockRecord::default(),
                    saw_period: false,
                    was_locked: false,
                    since_keep: 0,
                    kept: [false; 2],
                    restored: false,
                    pull: 0.0,
                    idle_ticks: 0,
                    canonical,
                    kernels: Kernels::new(out.n, out.width()),
                    ticks: History::new(delay + 1, blank.clone()),
                    remap: None,
                    settle: 0,
                }
            })
            .collect();
        let dofs = (0..n_dof)
            .map(|i| Dof {
                clock: clock_of[i],
                sg: SavitzkyGolay::new(
                    params.derivative.window,
                    params.derivative.degree,
                    params.dt,
                ),
                out: OutputSystem::new(out.n, gains, out.p0, out.lambda, out.p_max, out.g, out.r)
                    .with_fit(out.fit, out.p0, out.lambda, out.p_max),
                replay_g: out.g,
                replay_r: out.r,
                error_ms: 0.0,
                demo: out.g,
                mean: PeriodMean::new(longest_period),
                scale_ms: 0.0,
                scale_weight: 0.0,
                measured: None,
                past_y: History::new(params.feedback.delay.floor() as usize + 2, out.g),
                figures: DofRecord::default(),
                envelope: Envelope::default(),
                kept_gs: [(out.g, 1.0); 2],
                scratch: vec![0.0; out.n].into(),
                scratch_act: Activation::new(out.n),
            })
            .collect();
        Ok(Self {
            params: params.clone(),
            gains,
            clocks,
            dofs,
            mode: LearnerMode::Learn,
            ticks: 0,
            learn_ticks: 0,
            loaded_quality: None,
            clean: vec![0.0; n_dof].into(),
            outlier_run: 0.0,
            bridged: 0,
            delay,
            error_decay: (-params.dt / 1.0).exp(),
        })
    }

    /// The parameters the learner was built with.
    pub fn params(&self) -> &LearnerParams {
        &self.params
    }

    /// Number of DOF.
    pub fn n_dof(&self) -> usize {
        self.dofs.len()
    }

    /// Number of clocks.
    pub fn n_clocks(&self) -> usize {
        self.clocks.len()
    }

    /// The clock that drives DOF `dof`.
    pub fn clock_of(&self, dof: usize) -> usize {
        self.dofs[dof].clock
    }

    /// The current mode.
    pub fn mode(&self) -> LearnerMode {
        self.mode
    }

    /// Ticks stepped since construction.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Switches mode at a tick boundary; y, z and Φ do not move.
    ///
    /// Entering replay freezes Ω at its learned value and restores the learned g and r; entering
    /// learning offsets each clock's Φ from its canonical system so that Φ continues where it is,
    /// and restarts the derivative window.
    pub fn set_mode(&mut self, mode: LearnerMode) {
        if mode == self.mode {
            return;
        }
        match mode {
            LearnerMode::Replay => {
                for c in self.clocks.iter_mut() {
                    c.replay_omega = c.learned_omega();
                }
                for d in self.dofs.iter_mut() {
                    d.replay_g = d.out.g;
                    d.replay_r = d.out.r;
                }
            }
            LearnerMode::Learn => {
                for c in self.clocks.iter_mut() {
                    c.canonical.free_run(c.idle_ticks as f64 * self.params.dt);
                    c.idle_ticks = 0;
                    c.offset = wrap(c.phase - c.canonical.phase());
                    c.omega = c.canonical.omega();
                }
                let out = &self.params.output;
                for d in self.dofs.iter_mut() {
                    d.sg.reset();
                    d.out.g = out.g;
                    d.out.r = out.r;
                }
            }
        }
        self.mode = mode;
    }

    /// One tick. `demo` holds one sample per DOF at this tick, or None when there is no
    /// demonstration. A sample of the wrong length or with a non-finite value is refused and
    /// nothing changes. In replay the sample is ignored.
    pub fn step(&mut self, demo: Option<&[f64]>) -> Result<(), StepError> {
        if let Some(d) = demo {
            if d.len() != self.dofs.len() {
                return Err(StepError::WrongLength {
                    expected: self.dofs.len(),
                    got: d.len(),
                });
            }
            if let Some((dof, &value)) = d.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(StepError::NotFinite { dof, value });
            }
        }
        let dt = self.params.dt;
        match (self.mode, demo) {
            (LearnerMode::Learn, Some(d)) => self.learn_or_bridge(d, dt),
            (LearnerMode::Learn, None) => self.pause_tick(dt),
            (LearnerMode::Replay, _) => self.replay_tick(dt),
        }
        for d in self.dofs.iter_mut() {
            *d.past_y.advance() = d.out.y;
        }
        self.ticks += 1;
        Ok(())
    }

    /// A learning tick, with drop-outs and spikes ([`crate::outlier`]) set aside: each outlier
    /// is counted and replaced by its DOF's last accepted sample, and no weight is learned until
    /// the derivative window is clear of it; a run of outliers longer than [`HOLD_PERIODS`] of
    /// the fastest clock is a tick without input instead.
    fn learn_or_bridge(&mut self, demo: &[f64], dt: f64) {
        let (lo, hi) = (
            1.0 / self.params.canonical.robust.max_frequency,
            1.0 / self.params.canonical.robust.min_frequency,
        );
        let mut clean = std::mem::take(&mut self.clean);
        let mut any = false;
        let mut shortest = hi;
        for ((d, &y), out) in self.dofs.iter_mut().zip(demo).zip(clean.iter_mut()) {
            let omega = self.clocks[d.clock].omega;
            let period = if omega > 0.0 {
                (std::f64::consts::TAU / omega).clamp(lo, hi)
            } else {
                hi
            };
            shortest = shortest.min(period);
            if d.envelope.is_outlier(y, dt, period) {
                d.figures.outliers += 1;
                any = true;
                *out = d.envelope.last();
            } else {
                *out = y;
            }
        }
        self.outlier_run = if any { self.outlier_run + dt } else { 0.0 };
        if any && self.outlier_run > HOLD_PERIODS * shortest {
            self.pause_tick(dt);
        } else {
            if any {
                self.bridged = self.params.derivative.window + 1;
            }
            self.learn_tick(&clean, dt);
        }
        self.clean = clean;
    }

    fn learn_tick(&mut self, demo: &[f64], dt: f64) {
        self.learn_ticks += 1;
        for c in self.clocks.iter_mut() {
            let (before, omega) = (c.phase, c.omega);
            let sample = if c.members.len() == 1 {
                demo[c.members[0]]
            } else {
                let mut sum = 0.0;
                for ((&d, norm), period) in c
                    .members
                    .iter()
                    .zip(c.norms.iter_mut())
                    .zip(c.member_periods.iter_mut())
                {
                    sum += norm.push(demo[d]);
                    period.push(demo[d]);
                }
                sum
            };
            c.canonical.learn(sample, dt);
            c.omega = c.canonical.omega();
            c.phase = wrap(c.canonical.phase() + c.offset);
            c.locked = c.canonical.locked();
            c.tracking = c.canonical.tracking();
            c.remap = c.canonical.take_remap();
            if c.remap.is_some() {
                // The tempo's cycles and the fits' kept copies are of the old fundamental.
                c.tempo.clear();
                c.kept = [false; 2];
                c.since_keep = 0;
                c.settle = self.delay + 1;
            } else {
                c.settle = c.settle.saturating_sub(1);
            }
            c.tempo.push(c.phase, c.locked);
            c.figures.push(self.learn_ticks, c.omega, c.locked, dt);
            c.saw_period |= c.canonical.period().is_some();
            c.record(before, omega);
        }
        let out = &self.params.output;
        let bridged = self.bridged;
        self.bridged = self.bridged.saturating_sub(1);
        for (d, &y_demo) in self.dofs.iter_mut().zip(demo) {
            let c = &self.clocks[d.clock];
            if let Some(remap) = c.remap {
                d.remap(remap, &c.kernels);
            }
            let e = y_demo - d.out.y;
            d.error_ms = self.error_decay * d.error_ms + (1.0 - self.error_decay) * e * e;
            d.demo = y_demo;
            d.mean.push(y_demo);
            let g = match out.anchor {
                Anchor::Fixed => out.g,
                Anchor::Offset => d.mean.mean(std::f64::consts::TAU / (c.omega * dt)),
            };
            // The scale: RMS about the baseline over about the memory of the fit.
            let a = self.error_decay;
            d.scale_ms = a * d.scale_ms + (1.0 - a) * (y_demo - g) * (y_demo - g);
            d.scale_weight = a * d.scale_weight + (1.0 - a);
            if !c.restored {
                d.out.g = g;
                d.out.scale = (d.scale_ms / d.scale_weight).sqrt().max(1e-300);
            }
            if let Some(est) = d.sg.push(y_demo) {
                let then = c.ticks.get(self.delay);
                if c.settle == 0
                    && bridged == 0
                    && then.sample.locked
                    && then.sample.tracking
                    && then.sample.omega > 0.0
                {
                    if let Some(periods) = out.memory_periods {
                        d.out.set_lambda(crate::fastmath::exp(
                            -then.sample.omega * dt / (std::f64::consts::TAU * periods),
                        ));
                    }
                    let f_targ = self
                        .gains
                        .target(est.y, est.yd, est.ydd, then.sample.omega, g); // (11)
                    // The residual's running mean over about the fit's memory of five periods.
                    let a = then.sample.omega * dt / (std::f64::consts::TAU * 5.0);
                    d.figures.push(f_targ, d.out.forcing(&then.act), a.min(1.0));
                    d.out.learn(&then.act, f_targ, out.r);
                }
            }
            let now = c.current();
            d.out.step(now.sample.omega, &now.act, dt, None);
        }
        self.keep_or_restore(dt);
    }

    /// What was learned while the demonstration moved is kept: every period of lock each DOF
    /// keeps a copy of its fit (two are held), and when its clock loses the lock, the fit
    /// returns to the older copy, taken one to two periods before, while the lock still held
    /// and before the loss could be noticed (a stopped hand is noticed within a period). g and
    /// the scale stay as they were then until the clock locks again.
    fn keep_or_restore(&mut self, dt: f64) {
        for c in self.clocks.iter_mut() {
            if c.was_locked && !c.locked {
                if c.kept[1] {
                    for &m in c.members.iter() {
                        let d = &mut self.dofs[m];
                        d.out.restore_older();
                        (d.out.g, d.out.scale) = d.kept_gs[1];
                    }
                    c.restored = true;
                }
                c.kept = [false; 2];
                c.since_keep = 0;
            }
            if c.locked {
                c.restored = false;
                c.since_keep += 1;
                let period = (std::f64::consts::TAU / (c.omega.max(1e-3) * dt)).round() as usize;
                if c.since_keep >= period.max(1) {
                    c.since_keep = 0;
                    c.kept = [true, c.kept[0]];
                    for &m in c.members.iter() {
                        let d = &mut self.dofs[m];
                        d.out.keep();
                        d.kept_gs = [(d.out.g, d.out.scale), d.kept_gs[0]];
                    }
                }
            }
            c.was_locked = c.locked;
        }
    }

    fn pause_tick(&mut self, dt: f64) {
        for c in self.clocks.iter_mut() {
            let (before, omega) = (c.phase, c.omega);
            c.canonical.free_run(dt);
            c.omega = c.canonical.omega();
            c.phase = wrap(c.canonical.phase() + c.offset);
            c.locked = false;
            c.record(before, omega);
        }
        for d in self.dofs.iter_mut() {
            d.sg.reset();
            let now = self.clocks[d.clock].current();
            d.out.step(now.sample.omega, &now.act, dt, None);
        }
    }

    fn replay_tick(&mut self, dt: f64) {
        let fb = &self.params.feedback;
        let b = self.params.clock.coupling;
        let n_clocks = self.clocks.len();
        // Coupling, eqs. (20)–(21): b Σ_j sin(Φ_j − Φ_i), from the phases at the tick's start.
        if b > 0.0 {
            for i in 0..n_clocks {
                let own = self.clocks[i].phase;
                let pull = b * self
                    .clocks
                    .iter()
                    .map(|o| (o.phase - own).sin())
                    .sum::<f64>();
                self.clocks[i].pull = pull;
            }
        }
        for i in 0..n_clocks {
            // Slow-down, eq. (17): the largest |ỹ − y| among the clock's DOF, in scales.
            let c = &self.clocks[i];
            let lag = c
                .members
                .iter()
                .filter_map(|&d| {
                    let dof = &self.dofs[d];
                    let sent = dof.sent(fb.delay);
                    dof.measured
                        .map(|m| ((m - sent).abs() / dof.out.scale - fb.tolerance).max(0.0))
                })
                .fold(0.0f64, f64::max);
            let pull = if b > 0.0 { c.pull } else { 0.0 };
            let rate = c.replay_omega / (1.0 + fb.alpha_pphi * lag) + pull;
            let c = &mut self.clocks[i];
            let before = c.phase;
            c.omega = c.replay_omega;
            c.idle_ticks += 1;
            c.phase = wrap(before + dt * rate); // (6), (17), (20)–(21)
            c.record(before, rate);
        }
        for d in self.dofs.iter_mut() {
            d.out.g = d.replay_g;
            d.out.r = d.replay_r;
            let now = self.clocks[d.clock].current();
            // (16): held when ỹ is off the y it answers (sent `delay` ticks ago) by more than the
            // tolerance; then y is pulled towards ỹ itself (to within the tolerance). Pulling by
            // the delayed error instead would close a loop through the delay, which oscillates.
            let band = fb.tolerance * d.out.scale;
            let feedback = d.measured.and_then(|m| {
                let error = m - d.sent(fb.delay);
                (error.abs() > band).then(|| (fb.alpha_py, m - band * error.signum()))
            });
            d.out
                .step(self.clocks[d.clock].replay_omega, &now.act, dt, feedback);
        }
    }

    /// Position y of DOF `dof`.
    pub fn y(&self, dof: usize) -> f64 {
        self.dofs[dof].out.y
    }

    /// Scaled velocity z of DOF `dof`.
    pub fn z(&self, dof: usize) -> f64 {
        self.dofs[dof].out.z
    }

    /// Velocity ẏ = Ω z of DOF `dof`.
    pub fn velocity(&self, dof: usize) -> f64 {
        self.dofs[dof].out.z * self.omega(self.dofs[dof].clock)
    }

    /// The last demonstration sample of DOF `dof`.
    pub fn demo(&self, dof: usize) -> f64 {
        self.dofs[dof].demo
    }

    /// RMS of y_demo − y over about the last second of learning.
    pub fn learning_error(&self, dof: usize) -> f64 {
        self.dofs[dof].error_ms.sqrt()
    }

    /// Samples of DOF `dof` set aside as outliers so far ([`crate::outlier`]).
    pub fn outliers(&self, dof: usize) -> u64 {
        self.dofs[dof].figures.outliers
    }

    /// The learned weights w_i of DOF `dof`.
    pub fn weights(&self, dof: usize) -> &[f64] {
        self.dofs[dof].out.weights()
    }

    /// The output system of DOF `dof`.
    pub fn output(&self, dof: usize) -> &OutputSystem {
        &self.dofs[dof].out
    }

    /// Ω of clock `clock`, rad/s: in replay, the (modulable) replay frequency.
    pub fn omega(&self, clock: usize) -> f64 {
        let c = &self.clocks[clock];
        if self.mode == LearnerMode::Replay {
            c.replay_omega
        } else {
            c.omega
        }
    }

    /// Φ of clock `clock`, in [0, 2π).
    pub fn phase(&self, clock: usize) -> f64 {
        self.clocks[clock].phase
    }

    /// Whether clock `clock` is locked onto its input.
    pub fn locked(&self, clock: usize) -> bool {
        self.clocks[clock].locked
    }

    /// The canonical system of clock `clock`. During replay it is advanced only when learning
    /// resumes.
    pub fn canonical(&self, clock: usize) -> &Canonical {
        &self.clocks[clock].canonical
    }

    /// Sets Ω of replay for clock `clock` (takes effect in replay).
    pub fn set_omega(&mut self, clock: usize, omega: f64) -> Result<(), StepError> {
        check_index(clock, self.clocks.len())?;
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(StepError::BadValue {
                what: "omega",
                non_negative: true,
            });
        }
        self.clocks[clock].replay_omega = omega;
        Ok(())
    }

    /// Sets the anchor g of replay for DOF `dof` (takes effect in replay).
    pub fn set_goal(&mut self, dof: usize, g: f64) -> Result<(), StepError> {
        check_index(dof, self.dofs.len())?;
        if !g.is_finite() {
            return Err(StepError::BadValue {
                what: "g",
                non_negative: false,
            });
        }
        self.dofs[dof].replay_g = g;
        Ok(())
    }

    /// Sets the amplitude r of replay for DOF `dof` (takes effect in replay).
    pub fn set_amplitude(&mut self, dof: usize, r: f64) -> Result<(), StepError> {
        check_index(dof, self.dofs.len())?;
        if !r.is_finite() {
            return Err(StepError::BadValue {
                what: "r",
                non_negative: false,
            });
        }
        self.dofs[dof].replay_r = r;
        Ok(())
    }

    /// Sets the measured position ỹ of DOF `dof` (for example the robot's joint, mapped back)
    /// for the slow-down feedback of eqs. (16)–(17) in replay; None switches it off.
    pub fn set_measured(&mut self, dof: usize, measured: Option<f64>) -> Result<(), StepError> {
        check_index(dof, self.dofs.len())?;
        if measured.is_some_and(|m| !m.is_finite()) {
            return Err(StepError::BadValue {
                what: "measured position",
                non_negative: false,
            });
        }
        self.dofs[dof].measured = measured;
        Ok(())
    }

    /// Sets the limits (lo, hi) that y of DOF `dof` is repelled from, eqs. (18)–(19), or removes
    /// them. y stays strictly inside them from the next tick on.
    pub fn set_limits(&mut self, dof: usize, limits: Option<(f64, f64)>) -> Result<(), StepError> {
        check_index(dof, self.dofs.len())?;
        if limits.is_some_and(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo < hi)) {
            return Err(StepError::BadValue {
                what: "limits (finite, lo < hi)",
                non_negative: false,
            });
        }
        let gamma = self.params.feedback.gamma;
        self.dofs[dof].out.set_limits(limits, gamma);
        Ok(())
    }

    /// Sets the state (y, z) of DOF `dof`: a perturbation (Fig. 12).
    pub fn set_state(&mut self, dof: usize, y: f64, z: f64) -> Result<(), StepError> {
        check_index(dof, self.dofs.len())?;
        if !(y.is_finite() && z.is_finite()) {
            return Err(StepError::BadValue {
                what: "state (y, z)",
                non_negative: false,
            });
        }
        self.dofs[dof].out.y = y;
        self.dofs[dof].out.z = z;
        Ok(())
    }

    /// Sets the phase Φ of clock `clock`: a perturbation (Fig. 12).
    pub fn set_phase(&mut self, clock: usize, phase: f64) -> Result<(), StepError> {
        check_index(clock, self.clocks.len())?;
        if !phase.is_finite() {
            return Err(StepError::BadValue {
                what: "phase",
                non_negative: false,
            });
        }
        let c = &mut self.clocks[clock];
        c.phase = wrap(phase);
        c.offset = wrap(c.phase - c.canonical.phase());
        Ok(())
    }

    /// The scale of DOF `dof`: its RMS about its baseline while it was demonstrated.
    pub fn scale(&self, dof: usize) -> f64 {
        self.dofs[dof].out.scale
    }

    /// DOF `dof`'s frequency as a ratio of its clock's fundamental (e.g. 2:1 for the y of a
    /// figure-8 on a common clock): its own period against the clock's, read as the nearest
    /// small fraction ([`Ratio::nearest`]). None while either period is unknown, when the ratio
    /// is no small fraction, and for a DOF alone on its clock (where it is 1:1).
    pub fn ratio(&self, dof: usize) -> Option<Ratio> {
        let c = &self.clocks[self.dofs[dof].clock];
        let k = c.members.iter().position(|&m| m == dof)?;
        let own = c.member_periods.get(k)?.estimate().period?;
        let fundamental = c
            .canonical
            .period()
            .or_else(|| (c.omega > 0.0).then(|| std::f64::consts::TAU / c.omega))?;
        Ratio::nearest(fundamental / own)
    }

    /// Ω that a replay of clock `clock` starts at: the tempo of its last
    /// [`crate::tempo::TEMPO_PERIODS`] locked periods (the canonical system's Ω before a whole
    /// period was locked).
    pub fn learned_omega(&self, clock: usize) -> f64 {
        self.clocks[clock].learned_omega()
    }

    /// How good what was learned is, and whether it is usable ([`Quality`]). For a learner made
    /// from a primitive, the primitive's quality until it learns again.
    pub fn quality(&self) -> Quality {
        let mut q = Quality::blank(self.n_dof());
        self.quality_into(&mut q);
        q
    }

    /// [`Learner::quality`] written into `q`, without allocating when `q` has one entry per DOF.
    pub fn quality_into(&self, q: &mut Quality) {
        if self.learn_ticks == 0
            && let Some(loaded) = &self.loaded_quality
        {
            q.clone_from(loaded);
            return;
        }
        let dt = self.params.dt;
        let seconds = self.learn_ticks as f64 * dt;
        q.verdict = self.verdict();
        q.seconds = seconds;
        q.time_to_lock = self.time_to_lock();
        q.periods_locked = self.periods_locked();
        q.omega_spread = self
            .clocks
            .iter()
            .map(|c| c.figures.spread())
            .fold(0.0, f64::max);
        q.dofs.resize(self.n_dof(), DofQuality::default());
        for (out, d) in q.dofs.iter_mut().zip(self.dofs.iter()) {
            *out = DofQuality {
                residual: d.figures.residual(),
                outliers: d.figures.outliers,
            };
        }
    }

    /// Seconds of demonstration before every clock had locked; None if one never did.
    fn time_to_lock(&self) -> Option<f64> {
        let dt = self.params.dt;
        self.clocks
            .iter()
            .map(|c| c.figures.first_lock.map(|t| t as f64 * dt))
            .try_fold(0.0f64, |worst, t| t.map(|t| worst.max(t)))
    }

    /// Periods learned while locked, of the clock with the fewest.
    pub fn periods_locked(&self) -> f64 {
        self.clocks
            .iter()
            .map(|c| c.figures.cycles)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether what was learned is usable, and if not, why ([`Quality::verdict`]), without
    /// allocating. For a learner made from a primitive, the primitive's verdict until it learns
    /// again.
    pub fn verdict(&self) -> Verdict {
        if self.learn_ticks == 0
            && let Some(loaded) = &self.loaded_quality
        {
            return loaded.verdict;
        }
        let robust = &self.params.canonical.robust;
        let seconds = self.learn_ticks as f64 * self.params.dt;
        let periods_locked = self.periods_locked();
        let above = self
            .clocks
            .iter()
            .filter(|c| c.figures.first_lock.is_none())
            .find_map(|c| c.canonical.above_range());
        if seconds < MIN_SECONDS {
            Verdict::TooShort {
                seconds,
                minimum: MIN_SECONDS,
            }
        } else if let Some(hz) = above {
            Verdict::AboveRange {
                hz,
                max_hz: robust.max_frequency,
            }
        } else if self.time_to_lock().is_none() {
            if self.clocks.iter().any(|c| !c.saw_period) {
                Verdict::Aperiodic {
                    min_hz: robust.min_frequency,
                }
            } else {
                Verdict::NeverLocked
            }
        } else if periods_locked < MIN_LOCKED_PERIODS {
            Verdict::LockedTooShort {
                periods: periods_locked,
                minimum: MIN_LOCKED_PERIODS,
            }
        } else {
            Verdict::Usable
        }
    }

    /// Ω of replay for clock `clock`.
    pub fn replay_omega(&self, clock: usize) -> f64 {
        self.clocks[clock].replay_omega
    }

    /// (g, r) of replay for DOF `dof`.
    pub fn replay_modulation(&self, dof: usize) -> (f64, f64) {
        (self.dofs[dof].replay_g, self.dofs[dof].replay_r)
    }
}

fn check_index(index: usize, count: usize) -> Result<(), StepError> {
    if index < count {
        Ok(())
    } else {
        Err(StepError::OutOfRange { index, count })
    }
}
