//! The simulation core allocates nothing after construction: targets, steps, pushes, faults,
//! resets, reports and the Status JSON, under a counting global allocator.

use std::time::Duration;

use rhythm_histogram::Histogram;
use rhythm_robot::RobotModel;
use rhythm_sim::{FaultInjector, FaultProfile, SimParams, Simulator};
use rhythm_testkit::alloc::{Counting, allocations_in, assert_counting};
use rhythm_wire::{JointState, JointTargets, MAX_DATAGRAM, Message};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn no_allocation_per_step_after_construction() {
    assert_counting();

    let model = RobotModel::hoap2();
    let mut sim = Simulator::new(&model, SimParams::default()).unwrap();
    let faults = FaultProfile {
        seed: 5,
        drop: 0.1,
        duplicate: 0.1,
        reorder: 0.1,
        delay: Duration::from_millis(5),
        jitter: Duration::from_millis(5),
    };
    let mut link: FaultInjector<JointTargets> =
        FaultInjector::new(faults, 64, Duration::from_millis(50));
    let mut lateness = Histogram::new();
    let mut buf = [0u8; MAX_DATAGRAM];
    let rest = model.rest_configuration();

    let ((), allocated) = allocations_in(|| {
        for k in 1..=3000u64 {
            let mut q = rest;
            q[0] = 0.5 * (k as f64 * 0.01).sin();
            // Targets stop for a while every 10 s, to go through hold and fault.
            if k % 1000 < 900 {
                link.push(
                    JointTargets {
                        sequence: k,
                        time_ns: k * 10_000_000,
                        positions: q,
                        velocities: None,
                    },
                    sim.time(),
                );
            }
            if k % 1000 == 999 {
                sim.reset_faults();
            }
            if k % 300 == 0 {
                sim.push(2, 0.5, Duration::from_millis(50), sim.time());
            }
            for _ in 0..10 {
                while let Some((t, due)) = link.pop_due(sim.time()) {
                    sim.on_targets(&t, due);
                }
                sim.step_1ms();
                lateness.record(k * 7);
            }
            let state = sim.next_state();
            let len = state.encode(&mut buf).unwrap();
            assert_eq!(JointState::decode(&buf[..len]).unwrap().sequence, k);
        }
    });
    assert_eq!(allocated, 0, "allocations in the loop");
    assert!(
        sim.stats().faults.watchdog > 0 && sim.stats().holds > 0,
        "{:?}",
        sim.stats()
    );
}
