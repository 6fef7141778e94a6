//! The watchdog on simulated time: extrapolate a missed target, decelerate to a hold within the
//! acceleration limit after 30 ms, latch WATCHDOG after 500 ms, ignore targets until reset.

use rhythm_robot::RobotModel;
use rhythm_sim::{Phase, SimParams, Simulator, TargetOutcome};
use rhythm_wire::{FaultFlags, StatusFlags};
use std::time::Duration;

use crate::{mid_range, sim_at, steps, target};

/// A simulator that has followed a ramp at 1 rad/s on every joint for 200 ms, its last target
/// just applied; returns it and the last target's positions.
fn ramping() -> (Simulator, [f64; 8], u64) {
    let q0 = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q0);
    let mut last = q0;
    for k in 1..=20u64 {
        last = q0.map(|q| q + 0.01 * k as f64);
        sim.on_targets(&target(k, last, Some([1.0; 8])), sim.time());
        if k < 20 {
            steps(&mut sim, 10);
        }
    }
    (sim, last, 20)
}

#[test]
fn a_missed_target_is_extrapolated_then_the_reference_brakes_to_a_hold() {
    let (mut sim, last, _) = ramping();
    let a_max = sim.model().joint(0).limits.acceleration_max;
    // The segment to the last target lasts one period.
    steps(&mut sim, 11);
    assert_eq!(sim.phase(), Phase::Following);
    assert!((sim.reference()[0].position - last[0]).abs() < 1e-12);
    steps(&mut sim, 1);
    assert_eq!(sim.phase(), Phase::Extrapolating);
    assert!(
        sim.joint_state()
            .status
            .contains(StatusFlags::EXTRAPOLATING)
    );
    // Straight on at the last velocity.
    steps(&mut sim, 5);
    let r = sim.reference()[0];
    assert!(
        (r.velocity - 1.0).abs() < 1e-12 && (r.position - (last[0] + 0.006)).abs() < 1e-12,
        "{r:?}"
    );
    // 30 ms after the last target: holding, braking at no more than a_max.
    steps(&mut sim, 30 - 16);
    assert_eq!(sim.phase(), Phase::Holding);
    let status = sim.joint_state().status;
    assert!(status.contains(StatusFlags::HOLDING) && !status.contains(StatusFlags::EXTRAPOLATING));
    let mut v = sim.reference()[0].velocity;
    let mut stopped_after = None;
    for k in 0..100 {
        sim.step_1ms();
        let r = sim.reference()[0];
        assert!(
            (r.velocity - v).abs() <= a_max * 1e-3 + 1e-9,
            "decelerates within the limit"
        );
        assert!(r.velocity >= 0.0, "never reverses");
        if r.velocity == 0.0 && stopped_after.is_none() {
            stopped_after = Some(k);
        }
        v = r.velocity;
    }
    // 1 rad/s at 50 rad/s² stops in 20 ms.
    let stopped_after = stopped_after.expect("comes to rest");
    assert!((19..=22).contains(&stopped_after), "{stopped_after}");
    let held = sim.reference()[0].position;
    steps(&mut sim, 200);
    assert_eq!(sim.reference()[0].position, held);
    assert!((sim.joint_state().positions[0] - held).abs() < 1e-3);
    assert_eq!(sim.stats().extrapolations, 1);
    assert_eq!(sim.stats().holds, 1);
}

#[test]
fn after_the_fault_timeout_the_watchdog_latches_and_targets_are_ignored_until_reset() {
    let (mut sim, last, seq) = ramping();
    steps(&mut sim, 500);
    assert_eq!(sim.phase(), Phase::Holding);
    assert!(sim.faults().is_empty());
    steps(&mut sim, 1);
    assert_eq!(sim.phase(), Phase::Faulted);
    let state = sim.joint_state();
    assert!(state.faults.contains(FaultFlags::WATCHDOG));
    assert!(state.status.contains(StatusFlags::HOLDING));
    assert_eq!(sim.stats().faults.watchdog, 1);

    // Targets are counted and ignored; the arm keeps holding.
    let held = sim.reference()[0].position;
    let mut moved = last;
    moved[0] += 0.3;
    for k in 1..=50 {
        assert_eq!(
            sim.on_targets(&target(seq + k, moved, None), sim.time()),
            TargetOutcome::IgnoredFaulted
        );
        steps(&mut sim, 10);
    }
    assert_eq!(sim.stats().targets.ignored_faulted, 50);
    assert_eq!(sim.joint_state().last_target, seq);
    assert_eq!(sim.reference()[0].position, held);
    assert!(
        sim.joint_state().faults.contains(FaultFlags::WATCHDOG),
        "latched"
    );

    // Reset: awaiting, still holding; the next target is followed.
    sim.reset_faults();
    assert_eq!(sim.phase(), Phase::Awaiting);
    let state = sim.joint_state();
    assert!(state.faults.is_empty());
    assert!(
        state
            .status
            .contains(StatusFlags::AWAITING_TARGET | StatusFlags::HOLDING)
    );
    steps(&mut sim, 100);
    assert_eq!(sim.reference()[0].position, held);
    let next = seq + 51;
    assert_eq!(
        sim.on_targets(&target(next, moved, None), sim.time()),
        TargetOutcome::Applied { clamped: true },
        "0.3 rad in one period is beyond the velocity limit"
    );
    assert_eq!(sim.phase(), Phase::Following);
    for k in 1..=100 {
        sim.on_targets(&target(next + k, moved, None), sim.time());
        steps(&mut sim, 10);
    }
    assert!((sim.joint_state().positions[0] - moved[0]).abs() < 1e-4);
    assert_eq!(sim.joint_state().last_target, next + 100);
    assert_eq!(sim.stats().faults.resets, 1);
}

#[test]
fn before_the_first_target_the_simulator_awaits_and_holds_without_a_fault() {
    let mut sim = sim_at(RobotModel::hoap2().rest_configuration());
    steps(&mut sim, 2000);
    assert_eq!(sim.phase(), Phase::Awaiting);
    let s = sim.joint_state();
    assert!(s.status.contains(StatusFlags::AWAITING_TARGET));
    assert!(s.faults.is_empty());
    assert_eq!(s.last_target, 0);
    assert_eq!(sim.stats().link_up_steps, 0);
    assert_eq!(sim.stats().success_rate(Duration::from_millis(10)), None);
}

#[test]
fn the_thresholds_are_configurable() {
    let model = RobotModel::hoap2();
    let params = SimParams {
        hold_after: Duration::from_millis(100),
        fault_after: Duration::from_millis(150),
        ..SimParams::default()
    };
    let mut sim = Simulator::new(&model, params).unwrap();
    sim.on_targets(&target(1, model.rest_configuration(), None), sim.time());
    steps(&mut sim, 100);
    assert_eq!(sim.phase(), Phase::Extrapolating);
    steps(&mut sim, 1);
    assert_eq!(sim.phase(), Phase::Holding);
    steps(&mut sim, 50);
    assert_eq!(sim.phase(), Phase::Faulted);
    let bad = SimParams {
        hold_after: Duration::from_millis(600),
        ..SimParams::default()
    };
    assert!(Simulator::new(&model, bad).is_err());
}
