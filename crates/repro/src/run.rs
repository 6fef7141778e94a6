//! Running a learner through a signal tick by tick and keeping what a trace of `rhythm learn`
//! keeps: per tick, every clock's (Ω, Φ, lock) and every DOF's (demonstration, y, ẏ), recorded
//! before the tick is stepped, as the CLI records them.

use crate::ReproError;
use rhythm_learner::{Learner, LearnerMode, LearnerParams, StepError};

/// Everything recorded of a run.
#[derive(Debug, Clone, Default)]
pub struct Run {
    /// Tick of the learner, s.
    pub dt: f64,
    /// Tick times, s.
    pub t: Vec<f64>,
    /// Ω per clock, per tick.
    pub omega: Vec<Vec<f64>>,
    /// Φ per clock, per tick.
    pub phase: Vec<Vec<f64>>,
    /// Lock per clock, per tick.
    pub locked: Vec<Vec<bool>>,
    /// y per DOF, per tick.
    pub y: Vec<Vec<f64>>,
    /// ẏ per DOF, per tick.
    pub velocity: Vec<Vec<f64>>,
    /// The demonstration per DOF, per tick (NaN where there was none).
    pub demo: Vec<Vec<f64>>,
}

impl Run {
    /// An empty record for `learner`'s clocks and DOF.
    pub fn new(learner: &Learner) -> Self {
        let (c, d) = (learner.n_clocks(), learner.n_dof());
        Self {
            dt: learner.params().dt,
            omega: vec![Vec::new(); c],
            phase: vec![Vec::new(); c],
            locked: vec![Vec::new(); c],
            y: vec![Vec::new(); d],
            velocity: vec![Vec::new(); d],
            demo: vec![Vec::new(); d],
            t: Vec::new(),
        }
    }

    /// The time of the next tick, s.
    pub fn now(&self) -> f64 {
        self.t.len() as f64 * self.dt
    }

    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The index of the first tick at or after `t`, s.
    pub fn at(&self, t: f64) -> usize {
        self.t.partition_point(|&x| x < t - 1e-9)
    }

    /// Records the learner's state at the next tick, with the sample it is about to get.
    pub fn record(&mut self, learner: &Learner, demo: Option<&[f64]>) {
        self.t.push(self.now());
        for c in 0..self.omega.len() {
            self.omega[c].push(learner.omega(c));
            self.phase[c].push(learner.phase(c));
            self.locked[c].push(learner.locked(c));
        }
        for d in 0..self.y.len() {
            self.y[d].push(learner.y(d));
            self.velocity[d].push(learner.velocity(d));
            self.demo[d].push(demo.map_or(f64::NAN, |s| s[d]));
        }
    }
}

/// Learns `signal` for `seconds` from the run's current time: each tick records, then steps.
/// `signal(t, out)` writes one value per DOF.
pub fn learn(
    learner: &mut Learner,
    run: &mut Run,
    seconds: f64,
    signal: impl Fn(f64, &mut [f64]),
) -> Result<(), StepError> {
    learner.set_mode(LearnerMode::Learn);
    let mut sample = vec![0.0; learner.n_dof()];
    for _ in 0..ticks(seconds, run.dt) {
        signal(run.now(), &mut sample);
        run.record(learner, Some(&sample));
        learner.step(Some(&sample))?;
    }
    Ok(())
}

/// A one-DOF learner with `params` that has learned the paper's `signal` for `seconds` from rest
/// (the run itself is not kept).
pub fn learned_from_rest(
    params: &LearnerParams,
    signal: rhythm_learner::signals::Signal,
    seconds: f64,
) -> Result<Learner, ReproError> {
    let mut learner = Learner::new(params, 1)?;
    let mut warmup = Run::new(&learner);
    learn(&mut learner, &mut warmup, seconds, |t, out| {
        out[0] = signal.value(t)
    })?;
    Ok(learner)
}

/// A signal: writes its value per DOF at time t into the slice.
pub type Signal<'a> = &'a dyn Fn(f64, &mut [f64]);

/// Replays for `seconds` from the run's current time; `reference` (the demonstration that goes
/// on, for comparison) is recorded as the demonstration. `before(t, learner)` runs before each
/// tick is recorded: a perturbation or a modulation at a given time.
pub fn replay(
    learner: &mut Learner,
    run: &mut Run,
    seconds: f64,
    reference: Option<Signal<'_>>,
    mut before: impl FnMut(f64, &mut Learner) -> Result<(), StepError>,
) -> Result<(), StepError> {
    learner.set_mode(LearnerMode::Replay);
    let mut sample = vec![0.0; learner.n_dof()];
    for _ in 0..ticks(seconds, run.dt) {
        let t = run.now();
        before(t, learner)?;
        let demo = reference.map(|f| {
            f(t, &mut sample);
            &sample[..]
        });
        run.record(learner, demo);
        learner.step(None)?;
    }
    Ok(())
}

/// A clone of `learner` replayed for `seconds` from its state, without a reference, `before` as
/// in [`replay`]; the run recorded.
pub fn replay_of(
    learner: &Learner,
    seconds: f64,
    before: impl FnMut(f64, &mut Learner) -> Result<(), StepError>,
) -> Result<Run, StepError> {
    let mut run = Run::new(learner);
    replay(&mut learner.clone(), &mut run, seconds, None, before)?;
    Ok(run)
}

/// Whole ticks in `seconds`.
pub fn ticks(seconds: f64, dt: f64) -> usize {
    (seconds / dt).round() as usize
}
