//! Benchmarks of the per-tick kinematics: forward kinematics, the Jacobian and inverse kinematics.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rhythm_robot::nalgebra::{Point3, Vector4};
use rhythm_robot::{Arm, IkOptions, RobotModel};

fn kinematics(c: &mut Criterion) {
    let model = RobotModel::hoap2();
    let arm = model.arm(Arm::Right);
    let q = Vector4::new(0.9, -0.4, 0.3, -1.1);

    c.bench_function("fk/hand_position", |b| {
        b.iter(|| arm.hand_position(black_box(&q)))
    });
    c.bench_function("fk/jacobian", |b| b.iter(|| arm.jacobian(black_box(&q))));
    c.bench_function("dynamics/gravity_torques", |b| {
        b.iter(|| arm.gravity_torques(black_box(&q)))
    });

    let options = IkOptions::default();
    // The daemon's case: warm start from the previous tick's answer, target moved by ~1 cm.
    let seed = q;
    let target = arm.hand_position(&q) + rhythm_robot::nalgebra::Vector3::new(0.006, -0.005, 0.004);
    c.bench_function("ik/warm_start_1cm", |b| {
        b.iter(|| {
            arm.solve_ik(black_box(&target), black_box(&seed), &options)
                .expect("finite input")
        })
    });
    // A cold solve: from the zero pose to a point of the workspace rectangle.
    let far = arm.workspace().point(0.5, -0.5).expect("finite input");
    let zero = Vector4::zeros();
    c.bench_function("ik/cold_start_workspace", |b| {
        b.iter(|| {
            arm.solve_ik(black_box(&far), black_box(&zero), &options)
                .expect("finite input")
        })
    });
    // Beyond full reach, in a direction the straight arm can point: ends at the distance bound.
    let away = Point3::new(2.0, -1.0, 1.0);
    c.bench_function("ik/beyond_reach", |b| {
        b.iter(|| {
            arm.solve_ik(black_box(&away), black_box(&seed), &options)
                .expect("finite input")
        })
    });
    // Behind the torso: within reach, but the joint limits keep the hand away, so no bound
    // ends the search and every restart runs until it stalls (the worst case).
    let behind = Point3::new(-0.3, 0.0, 0.0);
    c.bench_function("ik/blocked_by_limits", |b| {
        b.iter(|| {
            arm.solve_ik(black_box(&behind), black_box(&seed), &options)
                .expect("finite input")
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
