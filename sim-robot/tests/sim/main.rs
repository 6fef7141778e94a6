//! Integration tests of the simulated joint server: one binary, a module per area. The core is
//! driven on simulated time (step counts); the runtime over real loopback UDP, or on a scripted
//! clock. No test asserts wall-clock timing.

mod faults;
mod guided;
mod sessions;
mod targets;
mod tracking;
mod udp;
mod watchdog;

use rhythm_robot::RobotModel;
use rhythm_sim::{SimParams, Simulator};
use rhythm_wire::JointTargets;

/// The middle of each joint's range.
pub fn mid_range(model: &RobotModel) -> [f64; 8] {
    std::array::from_fn(|i| {
        let l = model.joint(i).limits;
        0.5 * (l.position_min + l.position_max)
    })
}

/// A simulator of the shipped HOAP-2 model starting at rest at `q0`.
pub fn sim_at(q0: [f64; 8]) -> Simulator {
    Simulator::new(
        &RobotModel::hoap2(),
        SimParams {
            initial_positions: Some(q0),
            ..SimParams::default()
        },
    )
    .unwrap()
}

/// A target of sequence `k`, sent at `k · 10 ms` (wrapping).
pub fn target(k: u64, positions: [f64; 8], velocities: Option<[f64; 8]>) -> JointTargets {
    JointTargets {
        sequence: k,
        time_ns: k.wrapping_mul(10_000_000),
        positions,
        velocities,
    }
}

/// Runs `n` 1 ms steps.
pub fn steps(sim: &mut Simulator, n: usize) {
    for _ in 0..n {
        sim.step_1ms();
    }
}
