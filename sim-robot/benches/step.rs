//! Cost of one 1 ms simulator step, all 8 joints: PID, plant, gravity and inertia of both arms.
//!
//! `cargo bench -p rhythm-sim --bench step`. The simulator follows a 1 Hz sine on every joint
//! (targets every ten steps, as at 100 Hz), so every iteration is a steady-state step; one
//! iteration in ten also takes a target.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rhythm_robot::RobotModel;
use rhythm_sim::{SimParams, Simulator};
use rhythm_wire::JointTargets;

fn targets(model: &RobotModel, k: u64) -> JointTargets {
    let t = k as f64 * 0.01;
    let w = std::f64::consts::TAU;
    let mut positions = [0.0; 8];
    let mut velocities = [0.0; 8];
    for (i, j) in model.joints().iter().enumerate() {
        let mid = 0.5 * (j.limits.position_min + j.limits.position_max);
        positions[i] = mid + 0.5 * (w * t).sin();
        velocities[i] = 0.5 * w * (w * t).cos();
    }
    JointTargets {
        sequence: k,
        time_ns: k * 10_000_000,
        positions,
        velocities: Some(velocities),
    }
}

fn bench_step(c: &mut Criterion) {
    let model = RobotModel::hoap2();
    let mut sim = Simulator::new(&model, SimParams::default()).unwrap();
    let mut k = 1u64;
    for _ in 0..2000 {
        if sim.stats().steps.is_multiple_of(10) {
            sim.on_targets(&targets(&model, k), sim.time());
            k += 1;
        }
        sim.step_1ms();
    }
    c.bench_function("step_1ms/8_joints", |b| {
        b.iter(|| {
            if sim.stats().steps.is_multiple_of(10) {
                let t = targets(&model, k);
                sim.on_targets(black_box(&t), sim.time());
                k += 1;
            }
            sim.step_1ms();
            black_box(sim.servos()[0].position())
        })
    });
    c.bench_function("step_1ms/8_joints_no_target", |b| {
        b.iter(|| {
            sim.step_1ms();
            black_box(sim.servos()[0].position())
        })
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
