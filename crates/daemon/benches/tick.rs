//! Cost of one controller tick: 2 DOF in task space (input interpolation, learner step, IK on the
//! right arm, velocity pseudo-inverse, target shaping and the limit check), learning and
//! replaying, in steady state.
//!
//! `cargo bench -p rhythm-daemon --bench tick`.

use criterion::{Criterion, criterion_group, criterion_main};
use rhythm_daemon::DaemonConfig;
use rhythm_daemon::controller::{Controller, Settings};
use rhythm_daemon::schedule::Wake;
use rhythm_learner::{Learner, LearnerParams};
use rhythm_robot::{JOINT_COUNT, RobotModel};
use rhythm_wire::{FaultFlags, InputSample, JointState, Mode, StatusFlags};
use std::hint::black_box;

const PERIOD: u64 = 10_000_000;

/// A controller with `seconds` of a figure-8 learned, and the state of its surroundings.
fn warmed(seconds: u64) -> (Controller, u64, u64, [f64; JOINT_COUNT], u64) {
    let config = DaemonConfig::default();
    let params = LearnerParams::default();
    let model = RobotModel::hoap2();
    let learner = Box::new(Learner::new(&params, 2).unwrap());
    let mut c =
        Controller::new(&config, Settings::new(&config, params.dt), &model, learner).unwrap();
    let (mut k, mut seq, mut q, mut last) = (0, 0, model.rest_configuration(), 0);
    for _ in 0..seconds * 100 {
        step(&mut c, &mut k, &mut seq, &mut q, &mut last);
    }
    (c, k, seq, q, last)
}

/// One tick; the robot is where the previous target told it to be (`q`, `last`).
fn step(
    c: &mut Controller,
    k: &mut u64,
    seq: &mut u64,
    q: &mut [f64; JOINT_COUNT],
    last: &mut u64,
) {
    *k += 1;
    *seq += 1;
    let now = 1_000_000_000 + *k * PERIOD;
    let t = *k as f64 * 0.01;
    let w = std::f64::consts::TAU * 0.8;
    let sample = InputSample::new(
        1,
        *seq,
        now,
        &[0.6 * (w * t).sin(), 0.4 * (2.0 * w * t).sin()],
    )
    .unwrap();
    c.on_input(now, &sample);
    let state = JointState {
        sequence: *seq,
        last_target: *last,
        time_ns: now,
        positions: *q,
        velocities: [0.0; JOINT_COUNT],
        torques: [0.0; JOINT_COUNT],
        status: StatusFlags::empty(),
        faults: FaultFlags::empty(),
    };
    c.on_joint_state(now, &state);
    let wake = Wake {
        tick_time: now,
        missed: 0,
        lateness: 0,
        period: PERIOD,
    };
    if let Some(t) = black_box(c.tick(&wake)).targets {
        *q = t.positions;
        *last = t.sequence;
    }
}

fn bench(crit: &mut Criterion) {
    let (mut c, mut k, mut seq, mut q, mut last) = warmed(10);
    crit.bench_function("tick/learn/2dof-task-ik", |b| {
        b.iter(|| step(&mut c, &mut k, &mut seq, &mut q, &mut last))
    });
    c.set_mode(Mode::Replay);
    crit.bench_function("tick/replay/2dof-task-ik", |b| {
        b.iter(|| step(&mut c, &mut k, &mut seq, &mut q, &mut last))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
