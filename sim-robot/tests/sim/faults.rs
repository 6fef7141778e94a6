//! Fault injection between a sender and the simulator, on simulated time: what the injector
//! does shows up in the simulator's counts.

use rhythm_robot::RobotModel;
use rhythm_sim::{FaultInjector, FaultProfile};
use std::time::Duration;

use crate::{mid_range, sim_at, target};

/// Sends 2000 targets at 100 Hz through `profile` to a simulator; returns it and the injector.
fn run(
    profile: FaultProfile,
) -> (
    rhythm_sim::Simulator,
    FaultInjector<rhythm_wire::JointTargets>,
) {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    let mut link = FaultInjector::new(profile, 64, Duration::from_millis(50));
    for k in 1..=2000u64 {
        link.push(target(k, q, None), sim.time());
        for _ in 0..10 {
            while let Some((t, due)) = link.pop_due(sim.time()) {
                sim.on_targets(&t, due);
            }
            sim.step_1ms();
        }
    }
    // Whatever is still delayed arrives.
    for _ in 0..100 {
        while let Some((t, due)) = link.pop_due(sim.time()) {
            sim.on_targets(&t, due);
        }
        sim.step_1ms();
    }
    assert_eq!(link.pending(), 0);
    (sim, link)
}

#[test]
fn drops_duplicates_and_reorders_are_seen_as_such() {
    let profile = FaultProfile {
        seed: 7,
        drop: 0.05,
        duplicate: 0.03,
        reorder: 0.03,
        ..FaultProfile::default()
    };
    let (sim, link) = run(profile);
    let injected = *link.stats();
    let t = sim.stats().targets;
    assert_eq!(t.received, 2000 - injected.dropped + injected.duplicated);
    // Every reordered target arrives after its successor: out of order, not dropped.
    assert_eq!(t.out_of_order, injected.reordered);
    assert_eq!(t.dropped, injected.dropped);
    assert_eq!(t.duplicated, injected.duplicated);
    assert_eq!(t.applied, 2000 - injected.dropped - injected.reordered);
    let rate = sim.stats().success_rate(Duration::from_millis(10)).unwrap();
    let expected = t.on_time as f64 / (sim.stats().link_up_steps as f64 / 10.0);
    assert!((rate - expected).abs() < 1e-3, "{rate} vs {expected}");
    assert!(rate < 0.95 && rate > 0.85, "{rate}");
}

#[test]
fn a_fixed_delay_is_not_lateness_but_jitter_beyond_a_period_is() {
    let delayed = FaultProfile {
        delay: Duration::from_millis(40),
        ..FaultProfile::default()
    };
    let (sim, _) = run(delayed);
    let t = sim.stats().targets;
    assert_eq!((t.late, t.applied, t.out_of_order), (0, 2000, 0));
    assert!(sim.faults().is_empty());

    let jittery = FaultProfile {
        seed: 3,
        jitter: Duration::from_millis(25),
        ..FaultProfile::default()
    };
    let (sim, _) = run(jittery);
    let t = sim.stats().targets;
    // Uniform jitter of 0–25 ms: those more than 10 ms above the least-delayed are late, and
    // reordering happens (a target overtaken by its successor is out of order).
    assert!(t.late > 500 && t.late < 1500, "{t:?}");
    assert!(t.out_of_order > 0, "{t:?}");
    assert_eq!(t.applied + t.out_of_order, 2000);
}
