//! A controller driven tick by tick: a hand-like 2-DOF feeder on its own clock, a robot that is
//! exactly where it was last told to be, and a schedule whose wake-ups the test can delay.

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::controller::{Controller, Settings};
use rhythm_daemon::schedule::{Schedule, Wake};
use rhythm_learner::{Learner, LearnerParams};
use rhythm_robot::{JOINT_COUNT, RobotModel};
use rhythm_wire::{FaultFlags, InputSample, JointState, JointTargets, StatusFlags};

pub const MS: u64 = 1_000_000;
/// The daemon's clock at the start of a run.
pub const START: u64 = 50_000 * MS;
/// The feeder's clock reads this much less than the daemon's.
pub const DEVICE_BEHIND: u64 = 7_000 * MS;
/// Feeder period: 125 Hz, like a USB mouse.
pub const SAMPLE_NS: u64 = 8 * MS;
/// Transit time of an input datagram.
pub const LATENCY_NS: u64 = 400_000;
/// The figure-8's fundamental, rad/s.
pub const OMEGA: f64 = std::f64::consts::TAU * 0.8;

/// The demonstration in the feeder's units (pixels, like a mouse), at device time `t` (s).
pub fn figure8(t: f64) -> [f64; 2] {
    [
        960.0 + 300.0 * (OMEGA * t).sin(),
        540.0 + 180.0 * (2.0 * OMEGA * t).sin(),
    ]
}

/// The default configuration with the feeder's pixel ranges.
pub fn config() -> DaemonConfig {
    let mut c = DaemonConfig::default();
    c.input.dofs[0].min = Some(560.0);
    c.input.dofs[0].max = Some(1360.0);
    c.input.dofs[1].min = Some(290.0);
    c.input.dofs[1].max = Some(790.0);
    c
}

/// A run's record of what left the controller.
#[derive(Debug, Default)]
pub struct Trace {
    /// (tick time, targets) of every target sent.
    pub targets: Vec<(u64, JointTargets)>,
    /// Wake-ups.
    pub wakes: u64,
}

/// The controller and its surroundings.
pub struct Bench {
    pub controller: Controller,
    pub schedule: Schedule,
    pub model: RobotModel,
    /// The next sample's device time.
    next_sample: u64,
    sequence: u64,
    /// The feeder sends nothing for device times in these ranges.
    pub silent: Vec<(u64, u64)>,
    /// Extra transit time per sample, by sample sequence (jitter).
    pub jitter: fn(u64) -> u64,
    robot_sequence: u64,
    pub robot_q: [f64; JOINT_COUNT],
    /// The robot is held where it is: it reports the same posture whatever it is told.
    pub held: bool,
    /// The robot sends no joint state (its datagrams are late or lost).
    pub silent_robot: bool,
    last_target: u64,
    pub trace: Trace,
}

impl Bench {
    pub fn new(config: &DaemonConfig) -> Self {
        let params = LearnerParams::default();
        let model = RobotModel::hoap2();
        let learner = Box::new(Learner::new(&params, config.input.dofs.len()).unwrap());
        let controller =
            Controller::new(config, Settings::new(config, params.dt), &model, learner).unwrap();
        Self {
            controller,
            schedule: Schedule::new(10 * MS, 370_000, START),
            robot_q: model.rest_configuration(),
            model,
            next_sample: START - DEVICE_BEHIND,
            sequence: 0,
            silent: Vec::new(),
            jitter: |_| 0,
            robot_sequence: 0,
            held: false,
            silent_robot: false,
            last_target: 0,
            trace: Trace::default(),
        }
    }

    /// Every sample that has arrived by daemon time `now`, with its arrival time.
    fn feed(&mut self, now: u64) {
        loop {
            let device = self.next_sample;
            let arrival = device + DEVICE_BEHIND + LATENCY_NS + (self.jitter)(self.sequence + 1);
            if arrival > now {
                return;
            }
            self.next_sample += SAMPLE_NS;
            if self.silent.iter().any(|&(a, b)| device >= a && device < b) {
                continue;
            }
            self.sequence += 1;
            let t = (device - (START - DEVICE_BEHIND)) as f64 * 1e-9;
            let sample = InputSample::new(1, self.sequence, device, &figure8(t)).unwrap();
            self.controller.on_input(arrival, &sample);
        }
    }

    /// One wake-up `late` ns after the deadline: inputs, the robot's state, a tick.
    pub fn wake(&mut self, late: u64) -> Wake {
        let now = self.schedule.deadline() + late;
        self.feed(now);
        self.robot_sequence += 1;
        let state = JointState {
            sequence: self.robot_sequence,
            last_target: self.last_target,
            time_ns: now,
            positions: self.robot_q,
            velocities: [0.0; JOINT_COUNT],
            torques: [0.0; JOINT_COUNT],
            status: StatusFlags::empty(),
            faults: FaultFlags::empty(),
        };
        if !self.silent_robot {
            self.controller.on_joint_state(now - 300_000, &state);
        }
        let wake = self.schedule.wake(now);
        let out = self.controller.tick(&wake);
        self.trace.wakes += 1;
        if let Some(t) = out.targets {
            // The robot is exactly where it was told to be, unless it is held.
            if !self.held {
                self.robot_q = t.positions;
            }
            self.last_target = t.sequence;
            self.trace.targets.push((wake.tick_time, t));
        }
        wake
    }

    /// Wake-ups on time (30 µs late) for `seconds`.
    pub fn run(&mut self, seconds: f64) {
        for _ in 0..(seconds * 100.0).round() as usize {
            self.wake(30_000);
        }
    }

    /// The learned primitive.
    pub fn primitive(&self) -> rhythm_learner::Primitive {
        self.controller
            .learner()
            .primitive(&["x".to_owned(), "y".to_owned()])
    }
}

/// Asserts the output invariant over a trace: within the position limits, no step beyond
/// `v_max·dt`, no change of the commanded velocity beyond `a_max·dt`. After a gap in the targets
/// long enough for the joint server to brake, the targets restart from the measured state, and
/// the bench's robot measures zero velocity: the first velocity after such a gap is held to
/// `a_max·dt` from rest.
pub fn assert_smooth(model: &RobotModel, trace: &Trace) {
    let dt = 0.01;
    let braking_gap = Settings::new(&config(), dt).robot_hold_ns - 5 * MS;
    for (t, targets) in &trace.targets {
        assert!(
            model.within_limits(&targets.positions),
            "beyond a limit at {t}"
        );
    }
    for pair in trace.targets.windows(2) {
        let ((ta, a), (t, b)) = (&pair[0], &pair[1]);
        let vb = b.velocities.unwrap();
        let va = if t - ta > braking_gap {
            [0.0; JOINT_COUNT]
        } else {
            a.velocities.unwrap()
        };
        for (i, joint) in model.joints().iter().enumerate() {
            let l = &joint.limits;
            let step = (b.positions[i] - a.positions[i]).abs();
            assert!(
                step <= l.velocity_max * dt * (1.0 + 1e-9),
                "joint {i} moved {step} rad in one tick at {t}"
            );
            assert!(vb[i].abs() <= l.velocity_max);
            let dv = (vb[i] - va[i]).abs();
            assert!(
                dv <= l.acceleration_max * dt * (1.0 + 1e-6) + 1e-9,
                "joint {i} velocity changed by {dv} rad/s in one tick at {t}"
            );
        }
    }
}
