//! The simulation core: targets in, 1 ms steps, joint states out. Pure: no socket, no clock,
//! no allocation after [`Simulator::new`].
//!
//! # One step
//!
//! [`Simulator::step_1ms`] advances simulated time by 1 ms. At the start of the step (the sample
//! instant `t`) it updates the watchdog phase, computes each joint's reference `(r, ṙ)` (from the
//! current interpolation segment, or the hold trajectory), then runs each joint's PID and plant
//! ([`crate::servo`]) over the step with the gravity torque and effective inertia of the arm at
//! `t` (`rhythm_robot::dynamics`) and any active push.
//!
//! # Targets
//!
//! [`Simulator::on_targets`] takes one decoded [`JointTargets`] with its arrival time:
//!
//! 1. **Sequence.** Targets belong to a session of one sender (the runtime calls
//!    [`Simulator::begin_session`] when it follows another sender). A sequence above the
//!    newest, by at most [`SESSION_JUMP`], is new; the skipped sequences are counted as dropped.
//!    A sequence seen before (within the last 64) is a duplicate; an older one not seen before
//!    arrived out of order (it was counted as dropped, and is moved from dropped to
//!    out-of-order). Neither is applied: the reference never goes back to an older target. A new
//!    session starts (counted in `sessions`, and the target is applied) with the first target,
//!    and when the sender evidently started over: a sequence more than [`SESSION_JUMP`] above
//!    or below the newest (a jump, or a wrap past 2⁶⁴ − 1), sequence 1 after a higher one (unless
//!    this session's sequence 1 was seen within the window: then it is a duplicate), or a
//!    sequence not above the newest after the sender was silent for `hold_after` (a sender that
//!    restarted its count). Sequence 0 (which the protocol reserves for "none") is out of order.
//!    Every count saturates: no sequence can overflow, block or crash the bookkeeping.
//! 2. **Lateness.** `a − t_send` (arrival on our clock minus the sender's `time_ns`) is the
//!    one-way delay plus an unknown clock offset; relative to the smallest value seen in the
//!    session it is the target's extra delay. A target more than `late_after` (one period) later
//!    than the least-delayed one is late; the others are on time.
//! 3. **Watchdog fault.** While the WATCHDOG fault is latched the target is counted and ignored.
//! 4. **Limits.** The target is clamped with `RobotModel::clamp_step` from the current
//!    reference over one target period: a joint beyond a position limit is put on the limit,
//!    and a joint that would need more than `velocity_max` to get there in one period is
//!    brought closer. A velocity beyond `velocity_max` is clamped. Each clamped target is
//!    counted and sets `LIMIT_CLAMPED` in the next state; the clamped value, not the target, is
//!    followed.
//! 5. **Segment.** A new interpolation segment starts now from the current reference
//!    ([`crate::interp`]): the reference reaches the target one period later. A joint whose
//!    cubic would exceed `velocity_max` inside the segment gets the straight segment instead.
//!
//! # Watchdog
//!
//! With `a` the arrival of the last accepted target, at each step:
//!
//! | time since `a` | phase | reference |
//! |---|---|---|
//! | within the segment (one period) | following | the segment |
//! | past the segment, < `hold_after` (30 ms) | extrapolating (`EXTRAPOLATING`) | straight line at the last velocity |
//! | ≥ `hold_after`, < `fault_after` (500 ms) | holding (`HOLDING`) | brakes from the extrapolated reference to rest at `acceleration_max` (`rhythm_robot::JointShaper::hold`), then stays |
//! | ≥ `fault_after` | faulted (`WATCHDOG` latched, `HOLDING`) | keeps holding; targets are ignored until `ResetFault` |
//!
//! Before the first target, and after a reset of the WATCHDOG fault, the phase is awaiting
//! (`AWAITING_TARGET`, `HOLDING`): the reference holds. A new target in any phase but faulted
//! starts a segment from wherever the reference is. References are always clamped into the
//! position limits.
//!
//! # Guided mode
//!
//! [`Simulator::set_guided`] makes the joints yield to an external hand (kinesthetic teaching):
//! each joint compensates gravity and follows the reference with the low stiffness of
//! `guided` only, its position, velocity and torque limits still enforced
//! ([`crate::servo`]); the watchdog, the limit checks on targets and the fault latches work as
//! in normal mode. The simulated [`Teacher`], if configured, guides the joints it names while
//! guided mode lasts. Leaving guided mode is bumpless: the reference restarts from the measured
//! position and velocity of each joint and the integral holds its gravity torque.
//!
//! # Hard stops
//!
//! Every contact with a stop is counted. An impact at `hard_stop_fault_speed` or faster latches
//! the `HARD_STOP` fault; slower contacts (a joint overshooting a target on its limit by a
//! hair, or resting on the stop) are counted but are not faults. `HARD_STOP` is a report, not an
//! interlock: the simulator keeps following targets, as the stop itself protects the joint.
//!
//! # Statistics
//!
//! * **Link up**: simulated time from the first target of a session (or after a reset) until
//!   the WATCHDOG fault, counted per step in phases following, extrapolating and holding.
//! * **Command success rate** = targets on time / targets expected, where targets expected =
//!   link-up time / target period. A target is on time if it was applied (not a duplicate, not
//!   out of order, not ignored while faulted) and not late. Holds and pauses inside a link-up
//!   interval count against it; it is capped at 1. As with libfranka's, a rate below 0.95 means
//!   the link cannot control the robot well.
//! * **Tracking error** per joint: `r − q` at every step while the link is up, with `r` the
//!   interpolated reference (so it excludes the interpolation's fixed delay of one period): RMS
//!   and largest magnitude.

use std::time::Duration;

use rhythm_robot::{JOINT_COUNT, JointCommand, JointShaper, RobotModel, ShaperError};
use rhythm_wire::{FaultFlags, JointState, JointTargets, StatusFlags};
use serde::{Deserialize, Serialize};

use crate::interp::{Interpolation, Segment};
use crate::servo::{GuidedGains, HardStops, JointServo, Load, SetPoint};
use crate::teacher::Teacher;
use crate::time::{DT, STEP, SimTime};

/// How far back duplicate and reorder detection remembers sequences.
const SEQUENCE_WINDOW: u64 = 64;

/// A sequence more than this far above or below the newest of the session starts a new session:
/// 1024 targets are 10 s at 100 Hz, far beyond any reordering and twenty times the watchdog's
/// fault timeout.
pub const SESSION_JUMP: u64 = 1024;

/// The simulator's behaviour; [`crate::config::SimConfig`] is where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    /// How targets are interpolated.
    pub interpolation: Interpolation,
    /// The period at which targets are expected (10 ms): the duration of one interpolation
    /// segment and the unit of the success rate.
    pub target_period: Duration,
    /// A target delayed more than this beyond the least-delayed one is late.
    pub late_after: Duration,
    /// No target for this long: decelerate to a hold.
    pub hold_after: Duration,
    /// No target for this long: latch the WATCHDOG fault.
    pub fault_after: Duration,
    /// The stops are this far beyond the position limits (rad, ≥ 0).
    pub hard_stop_margin: f64,
    /// Impacts at this speed or faster latch HARD_STOP (rad/s).
    pub hard_stop_fault_speed: f64,
    /// Where the joints start, at rest; `None`: the rest configuration (arms hanging).
    pub initial_positions: Option<[f64; JOINT_COUNT]>,
    /// The stiffness and damping the joints keep in guided mode.
    pub guided: GuidedGains,
    /// The simulated hand that guides the arm in guided mode, if any.
    pub teacher: Option<Teacher>,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            interpolation: Interpolation::Hermite,
            target_period: Duration::from_millis(10),
            late_after: Duration::from_millis(10),
            hold_after: Duration::from_millis(30),
            fault_after: Duration::from_millis(500),
            hard_stop_margin: 0.0,
            hard_stop_fault_speed: 0.5,
            initial_positions: None,
            guided: GuidedGains {
                stiffness: 0.3,
                damping: 0.05,
            },
            teacher: None,
        }
    }
}

/// Why a simulator could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A parameter is out of range.
    #[error("simulator: {0}")]
    InvalidParams(&'static str),
    /// The robot model's limits do not admit a hold trajectory.
    #[error("simulator: {0}")]
    Shaper(#[from] ShaperError),
}

/// What the watchdog says the simulator is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// No target since start or since the WATCHDOG fault was reset; holding.
    Awaiting,
    /// Interpolating towards the last target.
    Following,
    /// Past the last target's segment: continuing at its velocity.
    Extrapolating,
    /// No target for the hold timeout: braking to, or holding, a position.
    Holding,
    /// No target for the fault timeout: WATCHDOG latched, holding, ignoring targets.
    Faulted,
}

impl Phase {
    /// Whether the link counts as up (for the success rate and the tracking error).
    pub fn link_up(self) -> bool {
        matches!(
            self,
            Phase::Following | Phase::Extrapolating | Phase::Holding
        )
    }

    fn holds(self) -> bool {
        matches!(self, Phase::Awaiting | Phase::Holding | Phase::Faulted)
    }
}

/// What [`Simulator::on_targets`] did with a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetOutcome {
    /// Applied; `clamped` if a limit changed it.
    Applied {
        /// Whether a position or velocity limit changed it.
        clamped: bool,
    },
    /// A sequence seen before: not applied.
    Duplicate,
    /// Older than the newest sequence: not applied.
    OutOfOrder,
    /// The WATCHDOG fault is latched: not applied.
    IgnoredFaulted,
}

/// Counts about targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TargetStats {
    /// Targets handed to the simulator.
    pub received: u64,
    /// Applied (new, and not ignored while faulted).
    pub applied: u64,
    /// Applied and not late.
    pub on_time: u64,
    /// New, but delayed more than `late_after` beyond the least-delayed target.
    pub late: u64,
    /// Sequences never received (gaps), less those that turned up out of order.
    pub dropped: u64,
    /// Sequences received more than once.
    pub duplicated: u64,
    /// Older than the newest sequence when they arrived.
    pub out_of_order: u64,
    /// New, but ignored because the WATCHDOG fault was latched.
    pub ignored_faulted: u64,
    /// Applied targets changed by a position limit.
    pub clamped_position: u64,
    /// Applied targets beyond a velocity limit: a given velocity beyond it, or a step from the
    /// previous applied target (over the periods between their sequences) faster than it. The
    /// sender's doing, as `clamped_position` is.
    pub clamped_velocity: u64,
    /// Applied targets within the limits that the reference could not reach in one period
    /// without exceeding a joint's velocity limit, because of when they arrived (a predecessor
    /// late or lost, a successor early): the reference moves at the limit and gets there later.
    /// The link's doing, not the sender's.
    pub slowed: u64,
    /// Sender sessions seen: the first target, a change of sender, and a sender that started
    /// over (sequence 1 again, a jump beyond [`SESSION_JUMP`], or an old sequence after a
    /// silence of `hold_after`).
    pub sessions: u64,
}

/// How often each fault was latched (set while clear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FaultCounts {
    /// WATCHDOG.
    pub watchdog: u64,
    /// HARD_STOP.
    pub hard_stop: u64,
    /// CLOCK_SLIP.
    pub clock_slip: u64,
    /// ResetFault commands served.
    pub resets: u64,
}

/// Tracking error of one joint: `r − q` sampled every step while the link is up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tracking {
    sum_squares: f64,
    samples: u64,
    max_abs: f64,
}

impl Tracking {
    fn record(&mut self, error: f64) {
        self.sum_squares += error * error;
        self.samples += 1;
        self.max_abs = self.max_abs.max(error.abs());
    }

    /// Root-mean-square error (rad); 0 with no samples.
    pub fn rms(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            (self.sum_squares / self.samples as f64).sqrt()
        }
    }

    /// Largest error magnitude (rad).
    pub fn max(&self) -> f64 {
        self.max_abs
    }

    /// Samples taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}

/// Everything the simulator counts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimStats {
    /// About targets.
    pub targets: TargetStats,
    /// 1 ms steps taken.
    pub steps: u64,
    /// Steps with the link up.
    pub link_up_steps: u64,
    /// Steps spent extrapolating.
    pub extrapolating_steps: u64,
    /// Times the phase went from following to extrapolating.
    pub extrapolations: u64,
    /// Times the phase entered holding.
    pub holds: u64,
    /// Per joint tracking error.
    pub tracking: [Tracking; JOINT_COUNT],
    /// Per joint contacts with a hard stop.
    pub hard_stop_hits: [u64; JOINT_COUNT],
    /// Joint-steps at the torque limit.
    pub torque_saturated_steps: u64,
    /// Faults latched.
    pub faults: FaultCounts,
    /// Pushes started.
    pub pushes: u64,
}

impl SimStats {
    /// Targets expected at the target period during the link-up time.
    pub fn targets_expected(&self, target_period: Duration) -> f64 {
        let period_steps = target_period.as_secs_f64() / DT;
        self.link_up_steps as f64 / period_steps
    }

    /// Targets on time / targets expected, capped at 1; `None` before the link was ever up.
    pub fn success_rate(&self, target_period: Duration) -> Option<f64> {
        let expected = self.targets_expected(target_period);
        (expected > 0.0).then(|| (self.targets.on_time as f64 / expected).min(1.0))
    }

    /// Hard-stop contacts of all joints.
    pub fn hard_stop_hits_total(&self) -> u64 {
        self.hard_stop_hits.iter().sum()
    }
}

/// The sequence bookkeeping of one sender session.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sequences {
    /// Newest sequence seen; 0 before the first.
    newest: u64,
    /// Bit i: sequence `newest − i` was seen.
    seen: u64,
    /// Smallest `arrival − time_ns` of the session (ns).
    min_offset: Option<i128>,
    /// Arrival of the session's latest target, whatever became of it.
    last_seen: Option<SimTime>,
}

/// Guided mode since `since`, entered with the joints at `held`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Guided {
    since: SimTime,
    held: [f64; JOINT_COUNT],
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ActivePush {
    torque: f64,
    start: SimTime,
    end: SimTime,
}

/// The simulated HOAP-2: eight servoed joints following targets; see the module
/// documentation.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: RobotModel,
    params: SimParams,
    period_s: f64,
    time: SimTime,
    servos: [JointServo; JOINT_COUNT],
    hold_shapers: [JointShaper; JOINT_COUNT],
    phase: Phase,
    segments: [Segment; JOINT_COUNT],
    segment_start: SimTime,
    hold: [JointCommand; JOINT_COUNT],
    reference: [SetPoint; JOINT_COUNT],
    last_arrival: Option<SimTime>,
    sequences: Sequences,
    /// The last applied target's sequence and clamped positions, for backward differences.
    last_applied: Option<(u64, [f64; JOINT_COUNT])>,
    /// The last applied target's sequence, time stamp and positions as sent, to judge the
    /// sender's steps.
    last_sent: Option<(u64, u64, [f64; JOINT_COUNT])>,
    pushes: [Option<ActivePush>; JOINT_COUNT],
    guided: Option<Guided>,
    faults: FaultFlags,
    /// Status bits that mean "since the previous report".
    since_report: StatusFlags,
    state_sequence: u64,
    stats: SimStats,
}

impl Simulator {
    /// A simulator of `model` at rest at `params.initial_positions` (or the rest
    /// configuration), awaiting its first target, at time zero.
    pub fn new(model: &RobotModel, params: SimParams) -> Result<Self, SimError> {
        if params.target_period < STEP {
            return Err(SimError::InvalidParams(
                "target_period must be at least 1 ms",
            ));
        }
        if params.hold_after >= params.fault_after {
            return Err(SimError::InvalidParams(
                "hold_after must be shorter than fault_after",
            ));
        }
        if !(params.hard_stop_margin.is_finite() && params.hard_stop_margin >= 0.0) {
            return Err(SimError::InvalidParams(
                "hard_stop_margin must be finite and >= 0",
            ));
        }
        let g = params.guided;
        if !(g.stiffness.is_finite()
            && g.stiffness >= 0.0
            && g.damping.is_finite()
            && g.damping >= 0.0)
        {
            return Err(SimError::InvalidParams(
                "guided stiffness and damping must be finite and >= 0",
            ));
        }
        if !(params.hard_stop_fault_speed.is_finite() && params.hard_stop_fault_speed >= 0.0) {
            return Err(SimError::InvalidParams(
                "hard_stop_fault_speed must be finite and >= 0",
            ));
        }
        let start = match params.initial_positions {
            Some(q) if q.iter().all(|x| x.is_finite()) => q,
            Some(_) => {
                return Err(SimError::InvalidParams("initial_positions must be finite"));
            }
            None => model.rest_configuration(),
        };
        let mut hold_shapers = [JointShaper::new(model.joint(0).limits, DT)?; JOINT_COUNT];
        for (i, joint) in model.joints().iter().enumerate() {
            hold_shapers[i] = JointShaper::new(joint.limits, DT)?;
        }
        let servos = std::array::from_fn(|i| {
            let j = model.joint(i);
            let q0 = j.limits.clamp_position(start[i]);
            JointServo::new(
                j.servo,
                &j.limits,
                HardStops::around(&j.limits, params.hard_stop_margin),
                q0,
            )
        });
        let hold: [JointCommand; JOINT_COUNT] = std::array::from_fn(|i| {
            JointCommand::at_rest(model.joint(i).limits.clamp_position(start[i]))
        });
        let reference = hold.map(|c| SetPoint {
            position: c.position,
            velocity: 0.0,
        });
        Ok(Self {
            model: model.clone(),
            period_s: params.target_period.as_secs_f64(),
            params,
            time: SimTime::ZERO,
            servos,
            hold_shapers,
            phase: Phase::Awaiting,
            segments: hold.map(|c| Segment::hold(c.position)),
            segment_start: SimTime::ZERO,
            hold,
            reference,
            last_arrival: None,
            sequences: Sequences::default(),
            last_applied: None,
            last_sent: None,
            pushes: [None; JOINT_COUNT],
            guided: None,
            faults: FaultFlags::empty(),
            since_report: StatusFlags::empty(),
            state_sequence: 0,
            stats: SimStats::default(),
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// Simulated time: the start of the next step.
    pub fn time(&self) -> SimTime {
        self.time
    }

    /// The watchdog phase of the last step.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The latched faults.
    pub fn faults(&self) -> FaultFlags {
        self.faults
    }

    /// The counts so far.
    pub fn stats(&self) -> &SimStats {
        &self.stats
    }

    /// The joints.
    pub fn servos(&self) -> &[JointServo; JOINT_COUNT] {
        &self.servos
    }

    /// The reference the last step's controllers used.
    pub fn reference(&self) -> &[SetPoint; JOINT_COUNT] {
        &self.reference
    }

    /// The sequence of the last applied target (0 before the first).
    pub fn last_target(&self) -> u64 {
        self.last_applied.map_or(0, |(s, _)| s)
    }

    /// The reference at the start of the next step, for the phase the simulator is in.
    fn reference_now(&self) -> [SetPoint; JOINT_COUNT] {
        if self.phase.holds() {
            self.hold.map(|c| SetPoint {
                position: c.position,
                velocity: c.velocity,
            })
        } else {
            self.sample_segments(self.time)
        }
    }

    fn sample_segments(&self, t: SimTime) -> [SetPoint; JOINT_COUNT] {
        let elapsed = t.saturating_since(self.segment_start).as_secs_f64();
        std::array::from_fn(|i| {
            let s = self.segments[i].sample(elapsed);
            let limits = &self.model.joint(i).limits;
            if limits.contains(s.position) {
                s
            } else {
                SetPoint {
                    position: limits.clamp_position(s.position),
                    velocity: 0.0,
                }
            }
        })
    }

    /// Takes one target that arrived at `arrival` (simulated time; the runtime passes the time
    /// it took the datagram off the socket). The segment it starts begins at the simulator's
    /// current time. See the module documentation for what is checked and counted.
    pub fn on_targets(&mut self, targets: &JointTargets, arrival: SimTime) -> TargetOutcome {
        self.stats.targets.received += 1;
        if let Some(outcome) = self.check_sequence(targets.sequence, arrival) {
            return outcome;
        }
        let offset = i128::from(arrival.as_nanos()) - i128::from(targets.time_ns);
        let min = self.sequences.min_offset.map_or(offset, |m| m.min(offset));
        self.sequences.min_offset = Some(min);
        let late = u128::try_from(offset - min).unwrap_or(0) > self.params.late_after.as_nanos();

        if self.faults.contains(FaultFlags::WATCHDOG) {
            self.stats.targets.ignored_faulted += 1;
            return TargetOutcome::IgnoredFaulted;
        }
        let t = &mut self.stats.targets;
        t.applied += 1;
        if late {
            t.late += 1;
        } else {
            t.on_time += 1;
        }

        let from = self.reference_now();
        let from_positions = from.map(|s| s.position);
        let mut positions = targets.positions;
        let clamp = self
            .model
            .clamp_step(&from_positions, &mut positions, self.period_s);
        // The sender's step: from its previous applied target, over the periods between them (a
        // target lost on the way, or a hold the reference braked to because targets were lost,
        // is the link's doing, not the sender's); from where the reference holds when it awaits
        // a first target (after a start or a reset).
        let beyond_step = match self.last_sent {
            Some((seq, time_ns, previous)) if self.phase != Phase::Awaiting => {
                // Over the periods between their sequences, or the time between their stamps
                // when the sender paused between them.
                let stamped = targets.time_ns.saturating_sub(time_ns) as f64 * 1e-9 / self.period_s;
                let periods = (targets.sequence.saturating_sub(seq).max(1) as f64).max(stamped);
                (0..JOINT_COUNT).any(|i| {
                    let reach = self.model.joint(i).limits.velocity_max * periods * self.period_s;
                    (targets.positions[i] - previous[i]).abs() > reach * (1.0 + 1e-9)
                })
            }
            _ => !clamp.velocity.is_empty(),
        };
        let mut velocity_clamped = beyond_step;
        if !clamp.velocity.is_empty() && !beyond_step {
            self.stats.targets.slowed += 1;
        }
        let mut end_velocity = match (targets.velocities, self.last_applied) {
            (Some(v), _) => v,
            (None, Some((seq, previous))) if self.phase != Phase::Awaiting => {
                let periods = targets.sequence.saturating_sub(seq).max(1) as f64;
                std::array::from_fn(|i| (positions[i] - previous[i]) / (periods * self.period_s))
            }
            (None, _) => [0.0; JOINT_COUNT],
        };
        for (i, v) in end_velocity.iter_mut().enumerate() {
            let limits = &self.model.joint(i).limits;
            if clamp.position.contains(i) {
                // Arriving on a limit: arrive at rest.
                *v = 0.0;
            } else if v.abs() > limits.velocity_max {
                *v = v.clamp(-limits.velocity_max, limits.velocity_max);
                velocity_clamped |= targets.velocities.is_some();
            }
        }
        if !clamp.position.is_empty() {
            self.stats.targets.clamped_position += 1;
        }
        if velocity_clamped {
            self.stats.targets.clamped_velocity += 1;
        }
        let clamped = !clamp.position.is_empty() || velocity_clamped;
        if clamped {
            self.since_report.insert(StatusFlags::LIMIT_CLAMPED);
        }

        for i in 0..JOINT_COUNT {
            let v_max = self.model.joint(i).limits.velocity_max;
            let segment = Segment::new(
                self.params.interpolation,
                self.period_s,
                from[i],
                positions[i],
                end_velocity[i],
            );
            // A cubic can be faster inside than at its ends; where it would exceed the velocity
            // limit, the straight segment (whose speed clamp_step has bounded) is used instead.
            self.segments[i] = if segment.max_speed() > v_max * (1.0 + 1e-9) {
                Segment::new(
                    Interpolation::Linear,
                    self.period_s,
                    from[i],
                    positions[i],
                    0.0,
                )
            } else {
                segment
            };
        }
        self.segment_start = self.time;
        self.last_arrival = Some(arrival);
        self.last_applied = Some((targets.sequence, positions));
        self.last_sent = Some((targets.sequence, targets.time_ns, targets.positions));
        self.phase = Phase::Following;
        TargetOutcome::Applied { clamped }
    }

    /// Makes the next target the first of a new session: the runtime follows another sender.
    pub fn begin_session(&mut self) {
        self.sequences = Sequences::default();
    }

    /// Sequence bookkeeping; `Some` if the target must not be applied.
    fn check_sequence(&mut self, sequence: u64, arrival: SimTime) -> Option<TargetOutcome> {
        let s = &mut self.sequences;
        let stats = &mut self.stats.targets;
        if sequence == 0 {
            stats.out_of_order += 1;
            return Some(TargetOutcome::OutOfOrder);
        }
        let silent = s
            .last_seen
            .is_some_and(|last| arrival.saturating_since(last) >= self.params.hold_after);
        s.last_seen = Some(arrival.max(s.last_seen.unwrap_or(arrival)));
        // How far the sequence lies below the newest; `None` above it.
        let age = s.newest.checked_sub(sequence);
        let restarted = match age {
            None => sequence - s.newest > SESSION_JUMP,
            Some(age) => {
                age > SESSION_JUMP
                    || silent
                    || (sequence == 1
                        && age > 0
                        && (age >= SEQUENCE_WINDOW || s.seen & (1 << age) == 0))
            }
        };
        if s.newest == 0 || restarted {
            // The first target, or a sender that started over.
            stats.sessions += 1;
            *s = Sequences {
                newest: sequence,
                seen: 1,
                min_offset: None,
                last_seen: Some(arrival),
            };
            self.last_applied = None;
            self.last_sent = None;
            return None;
        }
        let Some(age) = age else {
            // New, within SESSION_JUMP of the newest.
            let gap = sequence - s.newest;
            stats.dropped = stats.dropped.saturating_add(gap - 1);
            s.seen = if gap >= SEQUENCE_WINDOW {
                1
            } else {
                (s.seen << gap) | 1
            };
            s.newest = sequence;
            return None;
        };
        if age < SEQUENCE_WINDOW && s.seen & (1 << age) != 0 {
            stats.duplicated += 1;
            return Some(TargetOutcome::Duplicate);
        }
        if age < SEQUENCE_WINDOW {
            // Counted as dropped when its successor came: it was only late.
            s.seen |= 1 << age;
            stats.dropped = stats.dropped.saturating_sub(1);
        }
        stats.out_of_order += 1;
        Some(TargetOutcome::OutOfOrder)
    }

    /// Starts an external torque of `torque` N·m on `joint` (0–7) from `start` for `duration`,
    /// replacing any push on that joint. Returns false (and does nothing) for a joint out of
    /// range or a torque that is not finite.
    pub fn push(&mut self, joint: usize, torque: f64, duration: Duration, start: SimTime) -> bool {
        if joint >= JOINT_COUNT || !torque.is_finite() {
            return false;
        }
        self.pushes[joint] = Some(ActivePush {
            torque,
            start,
            end: start + duration,
        });
        self.stats.pushes += 1;
        true
    }

    /// Whether a push acts at `t`.
    fn push_torque(&self, joint: usize, t: SimTime) -> f64 {
        match self.pushes[joint] {
            Some(p) if p.start <= t && t < p.end => p.torque,
            _ => 0.0,
        }
    }

    /// Whether the joints are in guided mode.
    pub fn guided(&self) -> bool {
        self.guided.is_some()
    }

    /// Enters (`true`) or leaves guided mode (see the module documentation); returns whether
    /// the mode changed.
    pub fn set_guided(&mut self, on: bool) -> bool {
        if on == self.guided.is_some() {
            return false;
        }
        if on {
            self.guided = Some(Guided {
                since: self.time,
                held: self.servos.each_ref().map(|s| s.position()),
            });
            return true;
        }
        self.guided = None;
        // Bumpless: the reference continues from where each joint is and how it moves, and the
        // integral holds the gravity torque.
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| self.servos[i].position());
        let gravity = self.model.gravity_torques(&q);
        for i in 0..JOINT_COUNT {
            let limits = self.model.joint(i).limits;
            let position = limits.clamp_position(q[i]);
            let velocity = self.servos[i]
                .velocity()
                .clamp(-limits.velocity_max, limits.velocity_max);
            self.servos[i].set_integral(gravity[i]);
            let from = SetPoint { position, velocity };
            let end = limits.clamp_position(position + velocity * self.period_s);
            self.segments[i] =
                Segment::new(Interpolation::Linear, self.period_s, from, end, velocity);
            self.hold[i] = JointCommand { position, velocity };
        }
        self.segment_start = self.time;
        true
    }

    /// Clears every latched fault (the `ResetFault` command). After a WATCHDOG fault the
    /// simulator awaits a new target, holding where it is.
    pub fn reset_faults(&mut self) {
        if self.phase == Phase::Faulted {
            self.phase = Phase::Awaiting;
            self.last_arrival = None;
        }
        self.faults = FaultFlags::empty();
        self.stats.faults.resets += 1;
    }

    /// Latches CLOCK_SLIP: the runtime could not integrate all the time a pause cost.
    pub fn latch_clock_slip(&mut self) {
        self.latch(FaultFlags::CLOCK_SLIP);
    }

    fn latch(&mut self, fault: FaultFlags) {
        if !self.faults.contains(fault) {
            self.faults.insert(fault);
            let c = &mut self.stats.faults;
            if fault == FaultFlags::WATCHDOG {
                c.watchdog += 1;
            } else if fault == FaultFlags::HARD_STOP {
                c.hard_stop += 1;
            } else {
                c.clock_slip += 1;
            }
        }
    }

    /// The phase at the sample instant `t`, with the transitions' side effects.
    fn update_phase(&mut self, t: SimTime) {
        let next = match (self.phase, self.last_arrival) {
            (Phase::Faulted, _) => Phase::Faulted,
            (_, None) => Phase::Awaiting,
            (_, Some(arrival)) => {
                let since = t.saturating_since(arrival);
                if since >= self.params.fault_after {
                    Phase::Faulted
                } else if since >= self.params.hold_after {
                    Phase::Holding
                } else if t > self.segment_start + self.params.target_period {
                    Phase::Extrapolating
                } else {
                    Phase::Following
                }
            }
        };
        if next != self.phase {
            if !self.phase.holds() && next.holds() {
                // Brake from the reference the segment gives now.
                let from = self.sample_segments(t);
                self.hold = from.map(|s| JointCommand {
                    position: s.position,
                    velocity: s.velocity,
                });
            }
            match next {
                Phase::Extrapolating => self.stats.extrapolations += 1,
                Phase::Holding => self.stats.holds += 1,
                Phase::Faulted => self.latch(FaultFlags::WATCHDOG),
                Phase::Awaiting | Phase::Following => {}
            }
            self.phase = next;
        }
    }

    /// Advances simulated time by one 1 ms step; see the module documentation.
    pub fn step_1ms(&mut self) {
        let t = self.time;
        self.update_phase(t);
        let reference = if self.phase.holds() {
            self.reference_now()
        } else {
            self.sample_segments(t)
        };
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|i| self.servos[i].position());
        let gravity = self.model.gravity_torques(&q);
        let inertia = self.model.effective_inertia(&q);
        let link_up = self.phase.link_up();
        let guided = self.guided;
        for i in 0..JOINT_COUNT {
            let mut load = Load {
                inertia: inertia[i],
                gravity: gravity[i],
                external: self.push_torque(i, t),
            };
            let report = match (&guided, &self.params.teacher) {
                (Some(g), teacher) => {
                    if let Some(hand) = teacher {
                        let now = t.as_nanos() as f64 * 1e-9;
                        let since = t.saturating_since(g.since).as_secs_f64();
                        if let Some(aim) = hand.aim(i, now, since, g.held[i]) {
                            let s = &self.servos[i];
                            load.external += hand.torque(aim, s.position(), s.velocity());
                        }
                    }
                    self.servos[i].step_guided(reference[i], load, self.params.guided, DT)
                }
                (None, _) => self.servos[i].step(reference[i], load, DT),
            };
            if link_up && guided.is_none() {
                self.stats.tracking[i].record(report.error);
            }
            if report.saturated {
                self.stats.torque_saturated_steps += 1;
                self.since_report.insert(StatusFlags::TORQUE_SATURATED);
            }
            if let Some(speed) = report.impact_speed {
                self.stats.hard_stop_hits[i] += 1;
                if speed >= self.params.hard_stop_fault_speed {
                    self.latch(FaultFlags::HARD_STOP);
                }
            }
        }
        if self.phase.holds() {
            for i in 0..JOINT_COUNT {
                self.hold[i] = self.hold_shapers[i].hold(self.hold[i]);
            }
        }
        self.reference = reference;
        self.stats.steps += 1;
        if link_up {
            self.stats.link_up_steps += 1;
        }
        if self.phase == Phase::Extrapolating {
            self.stats.extrapolating_steps += 1;
        }
        self.time += STEP;
    }

    /// The status bits at the current time (including the since-report ones gathered so far).
    pub fn status(&self) -> StatusFlags {
        let mut s = self.since_report;
        s.set(StatusFlags::HOLDING, self.phase.holds());
        s.set(
            StatusFlags::EXTRAPOLATING,
            self.phase == Phase::Extrapolating,
        );
        s.set(StatusFlags::AWAITING_TARGET, self.phase == Phase::Awaiting);
        s.set(
            StatusFlags::PUSH_ACTIVE,
            (0..JOINT_COUNT).any(|i| self.push_torque(i, self.time) != 0.0),
        );
        s
    }

    /// The state as the next report would give it, without taking the report.
    pub fn joint_state(&self) -> JointState {
        JointState {
            sequence: self.state_sequence + 1,
            last_target: self.last_target(),
            time_ns: self.time.as_nanos(),
            positions: self.servos.each_ref().map(|s| s.position()),
            velocities: self.servos.each_ref().map(|s| s.velocity()),
            torques: self.servos.each_ref().map(|s| s.torque()),
            status: self.status(),
            faults: self.faults,
        }
    }

    /// Takes the next report: the state with the next sequence number; the "since the previous
    /// report" status bits start over.
    pub fn next_state(&mut self) -> JointState {
        let state = self.joint_state();
        self.state_sequence += 1;
        self.since_report = StatusFlags::empty();
        state
    }
}
