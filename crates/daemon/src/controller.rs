//! The loop's pure core: demonstration in, learner stepped, joint targets out, one call per tick.
//!
//! [`Controller`] holds no socket and reads no clock: the caller passes each input with the time
//! it arrived and each tick with its grid time ([`Wake`]), so tests drive it tick by tick on an
//! injected clock. Nothing here allocates after [`Controller::new`].
//!
//! **A tick.** (1) The learner catches up: every learner tick whose time (`grid time − delay`)
//! has come runs, in order, each with the demonstration interpolated at its own time from the
//! buffered samples ([`crate::input`]) and normalised by each DOF's range ([`crate::range`]:
//! configured, or learned from the demonstration; a tick with a value beyond
//! ±[`MAX_NORMALISED`] or not finite is not learned and is counted by reason); normally that is
//! one learner tick, after a host pause it is every tick the pause skipped (at most
//! `catch_up_max`; more are dropped and counted). In
//! replay the learner runs the same ticks with no input, so the movement keeps real time; in
//! hold it is frozen. (2) The learned y and ẏ are mapped onto joints ([`crate::mapping`]).
//! (3) The [`TargetShaper`] takes **one** step towards them, so however far the learner moved
//! during a pause the target moves at most `v_max·dt` per tick, within the acceleration limit.
//! (4) The result is checked against the model's position and velocity limits before it may
//! leave ([`RobotModel::clamp_step`]); a clamp there would be a bug and is counted.
//!
//! **Robot link.** No target is sent before the first `JointState`: the shaper starts from the
//! measured posture, so the first target is where the arm is. When the link comes back after
//! being lost, or while the robot reports a latched fault, the shaper is re-seeded from the
//! measured state, so the targets continue from where the arm really is. After a gap in the
//! targets (a pause of the loop) within 5 ms of the joint server's hold timeout, the arm may have
//! braked to a hold: no target is sent until a joint state arrives after the gap, and the shaper
//! restarts from it rather than continue a stream the braked arm cannot follow.
//!
//! **Modes** switch at a tick boundary: the learner's own switch leaves y, z and Φ where they
//! are, and the shaper carries the target on from its last command, so no target jumps.
//!
//! **Teach** (kinesthetic teaching, the arm guided by a hand): the learner learns from the
//! robot's measured joints, mapped back into the DOF's units by the mapping (ỹ; in joint space
//! `(q − offset) / scale`, no inverse kinematics), interpolated at each learner tick between the
//! joint states on either side of it by their arrival; the targets follow the measured posture,
//! so the joint server's watchdog keeps seeing a stream that goes where the arm is. Leaving
//! teach re-seeds the shaper from the measured state, so a replay starts from where the hand
//! left the arm.

use rhythm_learner::{Learner, LearnerMode};
use rhythm_robot::{JOINT_COUNT, RobotModel, TargetShaper};
use rhythm_wire::{
    FaultFlags, InputSample, JointState, JointTargets, Mode, Modulation, ReplyCode, StatusFlags,
};

use crate::config::{DaemonConfig, MAX_DOF};
use crate::input::{Inputs, Presence};
use crate::mapping::Mapping;
use crate::range::{AutoRange, AutoSettings, DofRange, Normalised};
use crate::schedule::Wake;
use rhythm_histogram::Histogram;

/// A normalised demonstration value beyond this is a broken reading (ten times the range away
/// from its centre): the tick gets no demonstration.
pub const MAX_NORMALISED: f64 = 10.0;

/// Settings of the core, derived from the configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Loop period and learner tick (ns).
    pub period_ns: u64,
    /// The learner runs this far behind the grid (ns).
    pub delay_ns: u64,
    /// A joint state older than this means the link is lost (ns).
    pub robot_timeout_ns: u64,
    /// After a gap this long in the targets the arm has braked to a hold (ns).
    pub robot_hold_ns: u64,
    /// Most learner ticks run in one loop tick.
    pub catch_up_max: u32,
    /// Learning ticks between checkpoints.
    pub checkpoint_ticks: u64,
    /// Send the shaped velocities as feed-forward.
    pub send_velocities: bool,
    /// Fraction of each velocity limit the shaper keeps in reserve.
    pub velocity_margin: f64,
    /// Distance (rad) the shaper keeps from each position limit.
    pub position_margin: f64,
    /// Feed ỹ and the followable range to the learner (slow-down feedback, limit repulsion).
    pub feedback: bool,
}

impl Settings {
    /// From a validated configuration and the learner's `dt` (s).
    pub fn new(config: &DaemonConfig, dt: f64) -> Self {
        Self {
            period_ns: (dt * 1e9).round() as u64,
            delay_ns: (config.input.delay_ms * 1e6).round() as u64,
            robot_timeout_ns: (config.robot.timeout_ms * 1e6).round() as u64,
            robot_hold_ns: (config.robot.hold_after_ms * 1e6).round() as u64,
            catch_up_max: config.timing.catch_up_max,
            checkpoint_ticks: ((config.store.checkpoint_interval_s / dt).round() as u64).max(1),
            send_velocities: config.robot.send_velocities,
            velocity_margin: config.robot.velocity_margin,
            position_margin: config.robot.position_margin,
            feedback: config.mapping.feedback,
        }
    }
}

/// The state of the robot link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkState {
    /// No joint state yet: no target is sent.
    Waiting,
    /// Joint states are fresh.
    Up,
    /// The newest joint state is older than the timeout.
    Lost,
}

impl LinkState {
    /// A short word for status.
    pub fn as_str(self) -> &'static str {
        match self {
            LinkState::Waiting => "waiting",
            LinkState::Up => "up",
            LinkState::Lost => "lost",
        }
    }
}

/// What the core counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Learner ticks run.
    pub learner_ticks: u64,
    /// Learner ticks run to catch up after a late wake-up (beyond one per loop tick).
    pub catch_up_ticks: u64,
    /// Learner ticks dropped because a pause exceeded `catch_up_max`.
    pub dropped_ticks: u64,
    /// Learner ticks with a demonstration, learning while locked.
    pub learned_ticks: u64,
    /// Ticks whose demonstration was refused, for any of the reasons below.
    pub rejected_samples: u64,
    /// Refused: a DOF's value was not a finite number.
    pub rejected_not_finite: u64,
    /// Refused: a DOF's normalised value was beyond ±`MAX_NORMALISED` (its range is wrong, or
    /// the reading is broken).
    pub rejected_beyond_range: u64,
    /// Refused by the learner itself.
    pub rejected_by_learner: u64,
    /// Ticks with a demonstration that a learned range was not ready for yet (not learned).
    pub settling_ticks: u64,
    /// Targets produced.
    pub targets: u64,
    /// Targets the final limit check had to change (0 unless the shaper is wrong).
    pub limit_clamps: u64,
    /// Task-space ticks whose IK did not reach the point.
    pub ik_unconverged: u64,
    /// Joint states taken.
    pub joint_states: u64,
    /// Joint states older than the newest taken (reordered or duplicated).
    pub joint_states_stale: u64,
    /// Times the shaper was re-seeded from the measured state.
    pub resyncs: u64,
}

/// What one tick produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// The targets to send, if the robot link is up.
    pub targets: Option<JointTargets>,
    /// A checkpoint is due (a second of learning has passed).
    pub checkpoint: bool,
    /// Learner ticks run in this tick.
    pub learner_steps: u32,
}

/// Everything recorded about one tick (a plain value, sent to the recorder).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Grid time of the tick (ns).
    pub time_ns: u64,
    /// Mode.
    pub mode: Mode,
    /// DOF in use.
    pub n_dof: u8,
    /// Clocks in use.
    pub n_clocks: u8,
    /// Demonstration at the last learner tick.
    pub presence: Presence,
    /// Its normalised values.
    pub demo: [f64; MAX_DOF],
    /// Age of the stalest device's newest sample (ns), `u64::MAX` before any.
    pub input_age_ns: u64,
    /// Ω per clock.
    pub omega: [f64; MAX_DOF],
    /// Φ per clock.
    pub phase: [f64; MAX_DOF],
    /// Lock per clock (bit per clock).
    pub locked: u8,
    /// y per DOF.
    pub y: [f64; MAX_DOF],
    /// ẏ per DOF.
    pub ydot: [f64; MAX_DOF],
    /// ỹ: the measured joints in the DOF's units (NaN without a joint state).
    pub measured: [f64; MAX_DOF],
    /// Targets sent, if any.
    pub targets: Option<[f64; JOINT_COUNT]>,
    /// Their velocities.
    pub target_velocities: [f64; JOINT_COUNT],
    /// The newest joint state's positions (rad), velocities (rad/s) and motor torques (N·m), if
    /// any.
    pub joint_state: Option<([f64; JOINT_COUNT], [f64; JOINT_COUNT], [f64; JOINT_COUNT])>,
    /// Robot link.
    pub link: LinkState,
    /// Learner ticks run.
    pub learner_steps: u32,
    /// Deadlines skipped before this tick.
    pub missed: u64,
    /// Wake-up lateness (ns).
    pub lateness_ns: u64,
    /// Time since the previous wake-up (ns).
    pub period_ns: u64,
    /// Execution time of the tick until the record was made (ns).
    pub exec_ns: u64,
}

/// The core's part of `rhythm ctl status`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreStatus {
    /// Mode.
    pub mode: Mode,
    /// DOF.
    pub n_dof: usize,
    /// Clocks.
    pub n_clocks: usize,
    /// Ω per clock (rad/s).
    pub omega: [f64; MAX_DOF],
    /// Lock per clock.
    pub locked: [bool; MAX_DOF],
    /// Learning error per DOF (RMS over ~1 s, normalised units).
    pub learning_error: [f64; MAX_DOF],
    /// Whether what was learned is usable: the name of its verdict (`rhythm_learner::Verdict`).
    pub verdict: &'static str,
    /// g per DOF: the replay's anchor in replay, the learning anchor otherwise.
    pub g: [f64; MAX_DOF],
    /// r per DOF, likewise.
    pub r: [f64; MAX_DOF],
    /// Demonstration at the last learner tick.
    pub presence: Presence,
    /// Input age (ns), if any input yet.
    pub input_age_ns: Option<u64>,
    /// Robot link.
    pub link: LinkState,
    /// Age of the newest joint state (ns).
    pub joint_state_age_ns: Option<u64>,
    /// The robot's status and fault bits from its newest state.
    pub robot_status: u32,
    /// Latched robot faults.
    pub robot_faults: u32,
    /// Whether anything has been learned or loaded (replay possible).
    pub learned: bool,
    /// Each DOF's range, (value at −1, value at +1) in its device's units, once known.
    pub range: [Option<(f64, f64)>; MAX_DOF],
    /// Counters.
    pub counters: Counters,
    /// Input counters.
    pub input: crate::input::InputCounters,
    /// Joint tracking error: |measured − applied target| over the driven joints (µrad).
    pub tracking_joint_urad: rhythm_histogram::Percentiles,
    /// Task space: hand distance measured − applied target (µm).
    pub tracking_hand_um: rhythm_histogram::Percentiles,
}

/// Result of a command applied at a tick boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// Reply code.
    pub code: ReplyCode,
    /// Reply text.
    pub message: &'static str,
    /// A checkpoint should be written (the primitive changed hands: mode switch, load).
    pub checkpoint: bool,
    /// The robot's latched faults when the command was applied (the arm does not follow while
    /// any is set).
    pub robot_faults: FaultFlags,
}

impl Outcome {
    fn ok(message: &'static str, checkpoint: bool) -> Self {
        Self {
            code: ReplyCode::Ok,
            message,
            checkpoint,
            robot_faults: FaultFlags::empty(),
        }
    }

    fn rejected(message: &'static str) -> Self {
        Self {
            code: ReplyCode::Rejected,
            message,
            checkpoint: false,
            robot_faults: FaultFlags::empty(),
        }
    }
}

const SENT: usize = 32;
/// Joint states kept for teach mode's interpolation (at 100 Hz, 80 ms: beyond `delay_ms`).
const TAUGHT: usize = 8;

/// The loop's pure core; see the module documentation.
#[derive(Debug)]
pub struct Controller {
    settings: Settings,
    learner: Box<Learner>,
    mode: Mode,
    inputs: Inputs,
    mapping: Mapping,
    model: RobotModel,
    shaper: TargetShaper,
    link: LinkState,
    joint_state: Option<(u64, JointState)>,
    /// The latest joint states' arrival times and positions, oldest overwritten first.
    taught: [(u64, [f64; JOINT_COUNT]); TAUGHT],
    taught_next: usize,
    resync: bool,
    /// When the last target was shaped (the wake-up's time, ns).
    last_target_at: Option<u64>,
    /// After a gap in the targets: no target until a joint state that arrived after this time.
    resync_after: Option<u64>,
    next_learner: Option<u64>,
    n_dof: usize,
    demo: [f64; MAX_DOF],
    /// The demonstration in the devices' units, before normalisation.
    raw: [f64; MAX_DOF],
    ranges: Vec<DofRange>,
    /// Device restarts seen (a restart forgets the learned ranges).
    restarts: u64,
    presence: Presence,
    y: [f64; MAX_DOF],
    ydot: [f64; MAX_DOF],
    base_r: [f64; MAX_DOF],
    base_omega: [f64; MAX_DOF],
    loaded: bool,
    since_checkpoint: u64,
    sequence: u64,
    last_sent: [f64; JOINT_COUNT],
    sent: [(u64, [f64; JOINT_COUNT]); SENT],
    tracking_joint: Histogram,
    tracking_hand: Histogram,
    counters: Counters,
}

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The learner's DOF do not match the configured input DOF.
    #[error("the learner has {learner} DOF but daemon.input.dofs lists {config}")]
    DofMismatch {
        /// The learner's.
        learner: usize,
        /// The configuration's.
        config: usize,
    },
    /// The learner's dt is not the loop's period.
    #[error("the learner's dt is {learner} s but the loop runs every {period} s")]
    PeriodMismatch {
        /// The learner's.
        learner: f64,
        /// The loop's.
        period: f64,
    },
    /// The shaper refused the model's limits.
    #[error(transparent)]
    Shaper(#[from] rhythm_robot::ShaperError),
}

impl Controller {
    /// A core for `learner` (in learn mode, or replaying a loaded primitive) on `model`.
    pub fn new(
        config: &DaemonConfig,
        settings: Settings,
        model: &RobotModel,
        learner: Box<Learner>,
    ) -> Result<Self, ControllerError> {
        let n_dof = config.input.dofs.len();
        check_learner(&learner, n_dof, settings.period_ns)?;
        let dt = settings.period_ns as f64 * 1e-9;
        let rest = model.rest_configuration();
        let mode = match learner.mode() {
            LearnerMode::Learn => Mode::Learn,
            LearnerMode::Replay => Mode::Replay,
        };
        let loaded = mode == Mode::Replay;
        let mut this = Self {
            shaper: TargetShaper::new(
                &derated(model, settings.velocity_margin, settings.position_margin),
                dt,
                &rest,
            )?,
            settings,
            mode,
            inputs: Inputs::new(&config.input),
            mapping: Mapping::new(&config.mapping, model),
            model: model.clone(),
            link: LinkState::Waiting,
            joint_state: None,
            taught: [(0, [f64::NAN; JOINT_COUNT]); TAUGHT],
            taught_next: 0,
            resync: false,
            last_target_at: None,
            resync_after: None,
            next_learner: None,
            n_dof,
            demo: [0.0; MAX_DOF],
            raw: [0.0; MAX_DOF],
            ranges: config
                .input
                .dofs
                .iter()
                .map(|d| match (d.min, d.max) {
                    (Some(min), Some(max)) => DofRange::Fixed { min, max },
                    _ => DofRange::Auto(Box::new(AutoRange::new(AutoSettings {
                        fill: config.input.fill,
                        settle_s: config.input.range_settle_s,
                        dt,
                    }))),
                })
                .collect(),
            restarts: 0,
            presence: Presence::NoData,
            y: [0.0; MAX_DOF],
            ydot: [0.0; MAX_DOF],
            base_r: [1.0; MAX_DOF],
            base_omega: [0.0; MAX_DOF],
            loaded,
            since_checkpoint: 0,
            sequence: 0,
            last_sent: rest,
            sent: [(0, rest); SENT],
            tracking_joint: Histogram::new(),
            tracking_hand: Histogram::new(),
            counters: Counters::default(),
            learner,
        };
        this.capture_base_r();
        this.set_learner_limits();
        this.read_learner();
        Ok(this)
    }

    /// The learned r of every DOF and Ω of every clock, at the start of a replay: what the
    /// modulation's factors and ratios refer to.
    fn capture_base_r(&mut self) {
        for d in 0..self.n_dof {
            self.base_r[d] = self.learner.replay_modulation(d).1;
        }
        for c in 0..self.learner.n_clocks().min(MAX_DOF) {
            self.base_omega[c] = self.learner.replay_omega(c);
        }
    }

    /// The range the robot can follow, for the learner's limit repulsion (eqs. (18)–(19)).
    fn set_learner_limits(&mut self) {
        for d in 0..self.n_dof {
            let limits = self
                .settings
                .feedback
                .then(|| self.mapping.dof_limits(d, self.settings.position_margin))
                .flatten();
            // Refused only for an invalid range, which dof_limits never gives.
            let _ = self.learner.set_limits(d, limits);
        }
    }

    /// The robot's measured position in each DOF's units (ỹ) for the learner's slow-down
    /// feedback (eqs. (16)–(17)), while the link is up; otherwise none.
    fn set_learner_measured(&mut self) {
        let n = self.n_dof;
        let mut measured = [f64::NAN; MAX_DOF];
        let fresh = self.settings.feedback && self.link == LinkState::Up;
        if let (true, Some((_, s))) = (fresh, &self.joint_state) {
            self.mapping.measured(&s.positions, &mut measured[..n]);
        }
        for (d, &m) in measured[..n].iter().enumerate() {
            let _ = self.learner.set_measured(d, m.is_finite().then_some(m));
        }
    }

    fn read_learner(&mut self) {
        for d in 0..self.n_dof {
            self.y[d] = self.learner.y(d);
            self.ydot[d] = self.learner.velocity(d);
        }
    }

    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }

    /// The loop's period (ns).
    pub fn period_ns(&self) -> u64 {
        self.settings.period_ns
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The robot link.
    pub fn link(&self) -> LinkState {
        self.link
    }

    /// Takes an input sample that arrived at `arrival` (ns).
    pub fn on_input(&mut self, arrival: u64, sample: &InputSample) {
        self.inputs.push(arrival, sample);
    }

    /// Takes a joint state that arrived at `arrival` (ns).
    pub fn on_joint_state(&mut self, arrival: u64, state: &JointState) {
        if let Some((_, newest)) = &self.joint_state
            && state.sequence <= newest.sequence
            && newest.sequence - state.sequence < 1000
        {
            self.counters.joint_states_stale += 1;
            return;
        }
        self.counters.joint_states += 1;
        self.joint_state = Some((arrival, *state));
        self.taught[self.taught_next] = (arrival, state.positions);
        self.taught_next = (self.taught_next + 1) % TAUGHT;
        if self.link == LinkState::Up && !matches!(self.mode, Mode::Hold | Mode::Teach) {
            self.record_tracking(state);
        }
    }

    fn record_tracking(&mut self, state: &JointState) {
        let (seq, target) = self.sent[(state.last_target % SENT as u64) as usize];
        if seq != state.last_target || seq == 0 {
            return;
        }
        let driven = self.mapping.driven();
        let error = driven
            .iter()
            .map(|i| (state.positions[i] - target[i]).abs())
            .fold(0.0, f64::max);
        self.tracking_joint.record((error * 1e6) as u64);
        if let (Some(a), Some(b)) = (
            self.mapping.hand(&state.positions),
            self.mapping.hand(&target),
        ) {
            self.tracking_hand.record(((a - b).norm() * 1e6) as u64);
        }
    }

    /// Applies a mode switch at the tick boundary.
    pub fn set_mode(&mut self, mode: Mode) -> Outcome {
        if mode == self.mode {
            return Outcome::ok("already in that mode", false);
        }
        match mode {
            Mode::Replay => {
                if !self.learned() {
                    return Outcome::rejected(
                        "nothing learned yet: learn from a demonstration (or load a primitive) first",
                    );
                }
                self.learner.set_mode(LearnerMode::Replay);
                self.capture_base_r();
            }
            Mode::Learn | Mode::Teach => self.learner.set_mode(LearnerMode::Learn),
            Mode::Hold => {}
        }
        if self.mode == Mode::Teach {
            // The hand moved the arm: the targets continue from where it is.
            self.resync = true;
        }
        self.mode = mode;
        Outcome::ok("switched", true)
    }

    /// Whether anything has been learned or loaded.
    pub fn learned(&self) -> bool {
        self.loaded || self.counters.learned_ticks > 0
    }

    /// Applies a modulation of the replay: Ω of the movement (the first clock's; further clocks
    /// keep their learned ratio to it), r as a factor of each DOF's learned amplitude, and g of
    /// every DOF.
    pub fn modulate(&mut self, m: &Modulation) -> Outcome {
        if self.mode != Mode::Replay {
            return Outcome::rejected("modulation applies in replay: switch to replay first");
        }
        if crate::modulation::check(m).is_err() {
            return Outcome::rejected(crate::modulation::REFUSED);
        }
        let learner = &mut self.learner;
        let mut result = Ok(());
        if let Some(omega) = m.omega {
            let base = self.base_omega[0];
            for c in 0..learner.n_clocks() {
                let ratio = match self.base_omega.get(c) {
                    Some(&w) if base > 0.0 && c > 0 => w / base,
                    _ => 1.0,
                };
                result = result.and(learner.set_omega(c, omega * ratio));
            }
        }
        for d in 0..self.n_dof {
            if let Some(r) = m.r {
                result = result.and(learner.set_amplitude(d, self.base_r[d] * r));
            }
            if let Some(g) = m.g {
                result = result.and(learner.set_goal(d, g));
            }
        }
        match result {
            Ok(()) => Outcome::ok("modulated", false),
            Err(_) => Outcome::rejected("a modulation value is out of range"),
        }
    }

    /// Re-seeds the shaper from the measured state at the next tick.
    pub fn reset_fault(&mut self) -> Outcome {
        self.resync = true;
        Outcome::ok("the targets restart from the measured posture", false)
    }

    /// Replaces the learner (a loaded primitive, already checked with
    /// [`check_learner`]) and replays it; returns the old one. No allocation.
    pub fn replace_learner(&mut self, learner: Box<Learner>) -> Box<Learner> {
        let old = std::mem::replace(&mut self.learner, learner);
        self.learner.set_mode(LearnerMode::Replay);
        self.mode = Mode::Replay;
        self.loaded = true;
        self.capture_base_r();
        self.set_learner_limits();
        old
    }

    /// One loop tick at `wake.tick_time`; see the module documentation.
    pub fn tick(&mut self, wake: &Wake) -> TickOutput {
        // The wake-up's own time: the deadline it slept for plus its lateness.
        let now = wake.tick_time - wake.missed * self.settings.period_ns + wake.lateness;
        // A gap in the targets that the joint server may have taken for the end of the stream:
        // within 5 ms of its hold timeout (the targets' transit jitter and its 1 ms tick add to
        // the gap it sees), it may have braked to a hold.
        let braking_gap = self.settings.robot_hold_ns.saturating_sub(5_000_000);
        if let Some(at) = self.last_target_at
            && self.resync_after.is_none()
            && now.saturating_sub(at) > braking_gap
        {
            self.resync_after = Some(now);
        }
        self.update_link(wake.tick_time);
        self.set_learner_measured();
        let steps = self.catch_up(wake.tick_time);
        self.read_learner();
        let checkpoint = if self.since_checkpoint >= self.settings.checkpoint_ticks {
            self.since_checkpoint = 0;
            true
        } else {
            false
        };
        let targets = match self.link {
            LinkState::Waiting => None,
            _ if self.resync_after.is_some() => None,
            LinkState::Up | LinkState::Lost => {
                self.last_target_at = Some(now);
                Some(self.shape(wake.tick_time))
            }
        };
        TickOutput {
            targets,
            checkpoint,
            learner_steps: steps,
        }
    }

    fn catch_up(&mut self, tick_time: u64) -> u32 {
        let period = self.settings.period_ns;
        let due = tick_time.saturating_sub(self.settings.delay_ns);
        let mut next = *self.next_learner.get_or_insert(due);
        let mut steps = 0u32;
        while next <= due {
            if steps == self.settings.catch_up_max {
                self.counters.dropped_ticks += (due - next) / period + 1;
                next = due + period;
                break;
            }
            self.learner_tick(next);
            next += period;
            steps += 1;
        }
        self.next_learner = Some(next);
        self.counters.catch_up_ticks += u64::from(steps.saturating_sub(1));
        steps
    }

    fn learner_tick(&mut self, t: u64) {
        let n = self.n_dof;
        match self.mode {
            Mode::Hold => return,
            Mode::Replay => {
                // The argument is ignored in replay.
                let _ = self.learner.step(None);
            }
            Mode::Teach => {
                let present = self.measured_at(t);
                self.presence = if present {
                    Presence::Interpolated
                } else {
                    Presence::NoData
                };
                self.step_learner(present);
            }
            Mode::Learn => {
                self.presence = self.inputs.sample_at(t, &mut self.raw[..n]);
                if self.inputs.counters.restarts != self.restarts {
                    self.restarts = self.inputs.counters.restarts;
                    self.ranges.iter_mut().for_each(DofRange::reset);
                }
                let present = self.presence.present() && self.normalise();
                self.step_learner(present);
            }
        }
        self.counters.learner_ticks += 1;
    }

    /// One learning step, on the demonstration in `demo` when `present`: a sample the learner
    /// refuses is counted and the step runs without it; a step on a sample with every DOF's
    /// clock locked counts as learned.
    fn step_learner(&mut self, present: bool) {
        let n = self.n_dof;
        let demo = present.then_some(&self.demo[..n]);
        if self.learner.step(demo).is_err() {
            self.counters.rejected_samples += 1;
            self.counters.rejected_by_learner += 1;
            let _ = self.learner.step(None);
        } else if present {
            self.since_checkpoint += 1;
            let learner = &self.learner;
            if (0..n).all(|d| learner.locked(learner.clock_of(d))) {
                self.counters.learned_ticks += 1;
            }
        }
    }

    /// Teach mode: the measured joints at daemon time `t`, interpolated between the joint
    /// states that arrived on either side of it, mapped into the DOF's units (ỹ) into `demo`.
    /// False without a fresh joint state, or with a value that is not finite.
    fn measured_at(&mut self, t: u64) -> bool {
        let n = self.n_dof;
        if self.link != LinkState::Up {
            return false;
        }
        let (mut before, mut after): (Option<usize>, Option<usize>) = (None, None);
        for (i, (arrival, q)) in self.taught.iter().enumerate() {
            if !q[0].is_finite() {
                continue;
            }
            if *arrival <= t && before.is_none_or(|b| self.taught[b].0 < *arrival) {
                before = Some(i);
            }
            if *arrival > t && after.is_none_or(|a| self.taught[a].0 > *arrival) {
                after = Some(i);
            }
        }
        let q: [f64; JOINT_COUNT] = match (before, after) {
            (Some(b), Some(a)) => {
                let ((ta, qa), (tb, qb)) = (self.taught[b], self.taught[a]);
                let s = (t - ta) as f64 / (tb - ta) as f64;
                std::array::from_fn(|j| qa[j] + s * (qb[j] - qa[j]))
            }
            (Some(b), None) => self.taught[b].1,
            (None, Some(a)) => self.taught[a].1,
            (None, None) => return false,
        };
        self.mapping.measured(&q, &mut self.demo[..n]);
        self.raw[..n].copy_from_slice(&self.demo[..n]);
        self.demo[..n].iter().all(|v| v.is_finite())
    }

    /// Normalises this tick's raw demonstration into `demo` by each DOF's range (every range
    /// sees the tick, whatever the others make of it); whether the learner may have it, and if
    /// not, why, counted.
    fn normalise(&mut self) -> bool {
        let (mut settling, mut not_finite, mut beyond) = (false, false, false);
        for d in 0..self.n_dof {
            match self.ranges[d].push(self.raw[d]) {
                Normalised::Value(u) if u.abs() <= MAX_NORMALISED => self.demo[d] = u,
                Normalised::Value(u) => {
                    self.demo[d] = u;
                    beyond = true;
                }
                Normalised::Settling => settling = true,
                Normalised::NotFinite => not_finite = true,
            }
        }
        let c = &mut self.counters;
        if not_finite || beyond {
            c.rejected_samples += 1;
            c.rejected_not_finite += u64::from(not_finite);
            c.rejected_beyond_range += u64::from(beyond && !not_finite);
            false
        } else if settling {
            c.settling_ticks += 1;
            false
        } else {
            true
        }
    }

    /// Each DOF's range as (value at −1, value at +1) in its device's units, once known.
    pub fn range(&self, dof: usize) -> Option<(f64, f64)> {
        self.ranges.get(dof).and_then(DofRange::bounds)
    }

    fn update_link(&mut self, now: u64) {
        let state = match &self.joint_state {
            None => LinkState::Waiting,
            Some((arrival, _))
                if now.saturating_sub(*arrival) <= self.settings.robot_timeout_ns =>
            {
                LinkState::Up
            }
            Some(_) => LinkState::Lost,
        };
        let faulted = self
            .joint_state
            .as_ref()
            .is_some_and(|(_, s)| !s.faults.is_empty());
        let came_up = state == LinkState::Up && self.link != LinkState::Up;
        let after_gap = self.resync_after.is_some_and(|t| {
            state == LinkState::Up && self.joint_state.as_ref().is_some_and(|(a, _)| *a > t)
        });
        if after_gap {
            self.resync_after = None;
        }
        if let Some((_, s)) = &self.joint_state
            && (came_up
                || after_gap
                || (faulted && state == LinkState::Up)
                || (self.resync && state == LinkState::Up))
        {
            self.shaper.reset(&s.positions, &s.velocities);
            self.mapping.set_hold(&s.positions);
            self.last_sent = self.shaper.positions();
            self.counters.resyncs += 1;
            self.resync = false;
        }
        self.link = state;
    }

    fn shape(&mut self, time_ns: u64) -> JointTargets {
        let n = self.n_dof;
        let positions = if self.mode == Mode::Hold {
            self.shaper.hold()
        } else if let (Mode::Teach, Some((_, s))) = (self.mode, &self.joint_state) {
            // The hand moves the arm: the targets follow where it is.
            self.shaper.step_tracking(&s.positions, &s.velocities)
        } else {
            let desired = self.mapping.desired(&self.y[..n], &self.ydot[..n]);
            if !desired.converged {
                self.counters.ik_unconverged += 1;
            }
            self.shaper
                .step_tracking(&desired.positions, &desired.velocities)
        };
        // The output invariant, checked on what is about to leave: within the position limits,
        // and no further from the previous target than the velocity limit allows in one period
        // (with a relative slack of 1e-9 for the rounding of p + v·dt).
        let mut checked = positions;
        let dt = self.settings.period_ns as f64 * 1e-9 * (1.0 + 1e-9);
        let clamp = self.model.clamp_step(&self.last_sent, &mut checked, dt);
        let mut velocities = self.shaper.velocities();
        if !clamp.changed().is_empty() {
            self.counters.limit_clamps += 1;
            for (i, v) in velocities.iter_mut().enumerate() {
                *v = (checked[i] - self.last_sent[i]) / dt;
            }
            self.shaper.reset(&checked, &velocities);
        }
        for (v, j) in velocities.iter_mut().zip(self.model.joints()) {
            *v = v.clamp(-j.limits.velocity_max, j.limits.velocity_max);
        }
        self.last_sent = checked;
        self.sequence += 1;
        self.sent[(self.sequence % SENT as u64) as usize] = (self.sequence, checked);
        self.counters.targets += 1;
        JointTargets {
            sequence: self.sequence,
            time_ns,
            positions: checked,
            velocities: self.settings.send_velocities.then_some(velocities),
        }
    }

    /// Fills `record` with this tick's state (no allocation).
    pub fn record(&self, wake: &Wake, out: &TickOutput, now: u64, record: &mut TickRecord) {
        let learner = &self.learner;
        let n = self.n_dof;
        record.time_ns = wake.tick_time;
        record.mode = self.mode;
        record.n_dof = n as u8;
        record.n_clocks = learner.n_clocks().min(MAX_DOF) as u8;
        record.presence = self.presence;
        record.demo = self.demo;
        record.input_age_ns = self.inputs.age(now).unwrap_or(u64::MAX);
        record.locked = 0;
        for c in 0..usize::from(record.n_clocks) {
            record.omega[c] = learner.omega(c);
            record.phase[c] = learner.phase(c);
            if learner.locked(c) {
                record.locked |= 1 << c;
            }
        }
        record.y = self.y;
        record.ydot = self.ydot;
        record.measured = [f64::NAN; MAX_DOF];
        record.joint_state = None;
        if let Some((_, s)) = &self.joint_state {
            self.mapping
                .measured(&s.positions, &mut record.measured[..n]);
            record.joint_state = Some((s.positions, s.velocities, s.torques));
        }
        record.targets = out.targets.map(|t| t.positions);
        record.target_velocities = out
            .targets
            .and_then(|t| t.velocities)
            .unwrap_or([0.0; JOINT_COUNT]);
        record.link = self.link;
        record.learner_steps = out.learner_steps;
        record.missed = wake.missed;
        record.lateness_ns = wake.lateness;
        record.period_ns = wake.period;
    }

    /// The core's status at daemon time `now`.
    pub fn status(&self, now: u64) -> CoreStatus {
        let learner = &self.learner;
        let n_clocks = learner.n_clocks().min(MAX_DOF);
        let mut s = CoreStatus {
            mode: self.mode,
            n_dof: self.n_dof,
            n_clocks,
            omega: [0.0; MAX_DOF],
            locked: [false; MAX_DOF],
            learning_error: [0.0; MAX_DOF],
            verdict: learner.verdict().kind(),
            g: [0.0; MAX_DOF],
            r: [0.0; MAX_DOF],
            presence: self.presence,
            input_age_ns: self.inputs.age(now),
            link: self.link,
            joint_state_age_ns: self.joint_state.map(|(a, _)| now.saturating_sub(a)),
            robot_status: self.joint_state.map_or(0, |(_, s)| s.status.bits()),
            robot_faults: self.joint_state.map_or(0, |(_, s)| s.faults.bits()),
            learned: self.learned(),
            range: [None; MAX_DOF],
            counters: self.counters,
            input: self.inputs.counters,
            tracking_joint_urad: self.tracking_joint.percentiles(),
            tracking_hand_um: self.tracking_hand.percentiles(),
        };
        for c in 0..n_clocks {
            s.omega[c] = learner.omega(c);
            s.locked[c] = learner.locked(c);
        }
        let replaying = learner.mode() == LearnerMode::Replay;
        for d in 0..self.n_dof {
            s.range[d] = self.range(d);
            s.learning_error[d] = learner.learning_error(d);
            (s.g[d], s.r[d]) = if replaying {
                learner.replay_modulation(d)
            } else {
                (learner.output(d).g, learner.output(d).r)
            };
        }
        s
    }

    /// The robot's status bits from its newest state.
    pub fn robot_status(&self) -> StatusFlags {
        self.joint_state
            .map_or(StatusFlags::empty(), |(_, s)| s.status)
    }

    /// Whether the robot reports a latched fault.
    pub fn robot_faults(&self) -> FaultFlags {
        self.joint_state
            .map_or(FaultFlags::empty(), |(_, s)| s.faults)
    }
}

impl Default for TickRecord {
    fn default() -> Self {
        Self {
            time_ns: 0,
            mode: Mode::Learn,
            n_dof: 0,
            n_clocks: 0,
            presence: Presence::NoData,
            demo: [0.0; MAX_DOF],
            input_age_ns: u64::MAX,
            omega: [0.0; MAX_DOF],
            phase: [0.0; MAX_DOF],
            locked: 0,
            y: [0.0; MAX_DOF],
            ydot: [0.0; MAX_DOF],
            measured: [f64::NAN; MAX_DOF],
            targets: None,
            target_velocities: [0.0; JOINT_COUNT],
            joint_state: None,
            link: LinkState::Waiting,
            learner_steps: 0,
            missed: 0,
            lateness_ns: 0,
            period_ns: 0,
            exec_ns: 0,
        }
    }
}

/// `model` with every velocity limit reduced by the fraction `margin` and every position range
/// narrowed by `position_margin` at both ends: the limits the shaper plans with.
pub fn derated(model: &RobotModel, margin: f64, position_margin: f64) -> RobotModel {
    let mut spec = model.spec().clone();
    let j = &mut spec.joints;
    for joint in [
        &mut j.shoulder_pitch,
        &mut j.shoulder_roll,
        &mut j.upper_arm_yaw,
        &mut j.elbow,
    ] {
        joint.velocity_max *= 1.0 - margin;
        if joint.position_max - joint.position_min > 4.0 * position_margin {
            joint.position_min += position_margin;
            joint.position_max -= position_margin;
        }
    }
    RobotModel::new(spec).unwrap_or_else(|_| model.clone())
}

/// Checks that `learner` can run in a daemon of `n_dof` DOF at `period_ns`.
pub fn check_learner(
    learner: &Learner,
    n_dof: usize,
    period_ns: u64,
) -> Result<(), ControllerError> {
    if learner.n_dof() != n_dof {
        return Err(ControllerError::DofMismatch {
            learner: learner.n_dof(),
            config: n_dof,
        });
    }
    let dt = learner.params().dt;
    let period = period_ns as f64 * 1e-9;
    if ((dt * 1e9).round() as u64) != period_ns {
        return Err(ControllerError::PeriodMismatch {
            learner: dt,
            period,
        });
    }
    Ok(())
}
