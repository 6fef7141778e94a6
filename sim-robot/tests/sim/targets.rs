//! What happens to each target: sequence bookkeeping, lateness, limit clamping, the success
//! rate.

use rhythm_robot::RobotModel;
use rhythm_sim::{SimTime, TargetOutcome};
use rhythm_wire::StatusFlags;
use std::time::Duration;

use crate::{mid_range, sim_at, steps, target};

#[test]
fn sequences_count_drops_duplicates_reordering_and_restarts() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    let mut send = |seq: u64| {
        let outcome = sim.on_targets(&target(seq, q, None), sim.time());
        sim.step_1ms();
        outcome
    };
    let applied = TargetOutcome::Applied { clamped: false };
    assert_eq!(send(1), applied);
    assert_eq!(send(2), applied);
    assert_eq!(send(2), TargetOutcome::Duplicate);
    assert_eq!(send(6), applied); // 3, 4, 5 missing
    assert_eq!(send(4), TargetOutcome::OutOfOrder); // 4 was only late
    assert_eq!(send(4), TargetOutcome::Duplicate);
    assert_eq!(send(0), TargetOutcome::OutOfOrder);
    assert_eq!(send(7), applied);
    assert_eq!(
        send(1),
        TargetOutcome::Duplicate,
        "sequence 1 of this session was seen"
    );
    let t = sim.stats().targets;
    assert_eq!(t.received, 9);
    assert_eq!(t.applied, 4);
    assert_eq!(t.duplicated, 3);
    assert_eq!(t.dropped, 2, "3 and 5 never came");
    assert_eq!(t.out_of_order, 2);
    assert_eq!(t.sessions, 1);
    assert_eq!(sim.joint_state().last_target, 7);

    // A sender that restarts far from the start of its old session.
    for seq in 8..=200 {
        sim.on_targets(&target(seq, q, None), sim.time());
    }
    assert_eq!(sim.on_targets(&target(1, q, None), sim.time()), applied);
    assert_eq!(sim.stats().targets.sessions, 2);
    assert_eq!(sim.joint_state().last_target, 1);
}

#[test]
fn a_target_delayed_beyond_one_period_is_late() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    // Sent every 10 ms; arrivals 2 ms after sending, except the fifth (15 ms) and the
    // seventh (12 ms, within the tolerance of one period).
    for k in 1..=10u64 {
        let delay = match k {
            5 => 15,
            7 => 12,
            _ => 2,
        };
        let arrival = SimTime::from_millis(10 * k + delay);
        while sim.time() < arrival {
            sim.step_1ms();
        }
        sim.on_targets(&target(k, q, None), arrival);
    }
    let t = sim.stats().targets;
    assert_eq!((t.late, t.on_time), (1, 9));
}

#[test]
fn targets_beyond_a_limit_are_clamped_counted_and_never_followed() {
    let model = RobotModel::hoap2();
    let lim = model.joint(0).limits;
    let mut q = mid_range(&model);
    q[0] = lim.position_max - 0.02;
    let mut sim = sim_at(q);
    let mut beyond = q;
    beyond[0] = lim.position_max + 0.5;
    let mut k = 0;
    for _ in 0..100 {
        k += 1;
        sim.on_targets(&target(k, beyond, Some([20.0; 8])), sim.time());
        for _ in 0..10 {
            sim.step_1ms();
            assert!(sim.reference()[0].position <= lim.position_max);
            assert!(sim.servos()[0].position() <= lim.position_max);
        }
    }
    let t = sim.stats().targets;
    assert_eq!(t.clamped_position, 100);
    assert_eq!(t.clamped_velocity, 100, "20 rad/s is beyond the limit");
    assert!(sim.next_state().status.contains(StatusFlags::LIMIT_CLAMPED));
    assert!(
        !sim.next_state().status.contains(StatusFlags::LIMIT_CLAMPED),
        "the bit means: since the previous report"
    );
    assert!((sim.joint_state().positions[0] - lim.position_max).abs() < 1e-3);

    // A jump that implies more than 5 rad/s is cut to what 5 rad/s reaches in one period.
    let mut far = q;
    far[0] = lim.position_max - 1.0;
    k += 1;
    assert_eq!(
        sim.on_targets(&target(k, far, None), sim.time()),
        TargetOutcome::Applied { clamped: true }
    );
    let from = sim.reference()[0].position;
    steps(&mut sim, 11);
    let moved = from - sim.reference()[0].position;
    assert!((moved - 0.05).abs() < 1e-9, "moved {moved}");
    assert_eq!(sim.stats().targets.clamped_velocity, 101);
}

#[test]
fn the_success_rate_is_targets_on_time_over_targets_expected_while_the_link_is_up() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    // 1 s of link, one target in ten lost.
    for k in 1..=100u64 {
        if k % 10 != 5 {
            sim.on_targets(&target(k, q, None), sim.time());
        }
        steps(&mut sim, 10);
    }
    let s = sim.stats();
    assert_eq!(s.link_up_steps, 1000);
    assert_eq!(s.targets.dropped, 10);
    let rate = s.success_rate(Duration::from_millis(10)).unwrap();
    assert!((rate - 0.9).abs() < 1e-12, "{rate}");
    // Time awaiting the first target does not count; time faulted does not either.
    steps(&mut sim, 2000);
    let s = sim.stats();
    // The last target came at 990 ms: up until the WATCHDOG fault at 1490 ms.
    assert_eq!(s.link_up_steps, 1490);
    let rate = s.success_rate(Duration::from_millis(10)).unwrap();
    assert!((rate - 90.0 / 149.0).abs() < 1e-12, "{rate}");
}

#[test]
fn a_target_slowed_by_its_arrival_is_not_a_limit_clamp_but_a_step_beyond_the_limit_is() {
    let model = RobotModel::hoap2();
    let q = mid_range(&model);
    let v_max = model.joint(0).limits.velocity_max;
    let mut sim = sim_at(q);
    // A ramp on joint 0 at 95 % of the velocity limit, one target per period.
    let at = |k: u64| {
        let mut p = q;
        p[0] = q[0] + 0.95 * v_max * 0.01 * k as f64;
        p
    };
    let mut k = 0;
    for _ in 0..5 {
        k += 1;
        sim.on_targets(&target(k, at(k), None), sim.time());
        steps(&mut sim, 10);
    }
    // One target 3 ms late, its successor on time: the reference is 3 ms behind the ramp and
    // cannot catch up in one period within the limit.
    steps(&mut sim, 3);
    k += 1;
    sim.on_targets(&target(k, at(k), None), sim.time());
    steps(&mut sim, 7);
    k += 1;
    assert_eq!(
        sim.on_targets(&target(k, at(k), None), sim.time()),
        TargetOutcome::Applied { clamped: false }
    );
    let t = sim.stats().targets;
    assert_eq!((t.clamped_velocity, t.clamped_position), (0, 0), "{t:?}");
    assert_eq!(t.slowed, 1);
    // A step of 1.5 periods' reach in one period is the sender's: a clamp.
    steps(&mut sim, 10);
    let mut jump = at(k);
    jump[0] += 1.5 * v_max * 0.01;
    k += 1;
    assert_eq!(
        sim.on_targets(&target(k, jump, None), sim.time()),
        TargetOutcome::Applied { clamped: true }
    );
    assert_eq!(sim.stats().targets.clamped_velocity, 1);
    // After a lost target the step is judged over both periods.
    steps(&mut sim, 20);
    let mut two = jump;
    two[0] += 1.5 * v_max * 0.01;
    k += 2;
    sim.on_targets(&target(k, two, None), sim.time());
    assert_eq!(sim.stats().targets.clamped_velocity, 1);
    // A sender that paused for 20 ms between two sequences: its stamps say so.
    steps(&mut sim, 10);
    let mut late = two;
    late[0] += 2.5 * v_max * 0.01;
    let mut stamped = target(k + 1, late, None);
    stamped.time_ns += 20_000_000;
    k += 1;
    sim.on_targets(&stamped, sim.time());
    assert_eq!(sim.stats().targets.clamped_velocity, 1);
    // And a step beyond what its stamps allow is still the sender's.
    steps(&mut sim, 10);
    let mut far = late;
    far[0] += 1.5 * v_max * 0.01;
    let mut next = target(k + 1, far, None);
    next.time_ns = stamped.time_ns + 10_000_000;
    sim.on_targets(&next, sim.time());
    assert_eq!(sim.stats().targets.clamped_velocity, 2);
}
