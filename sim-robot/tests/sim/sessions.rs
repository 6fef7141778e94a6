//! Sessions and hostile sequences: no received number can crash, block or mislead the core. A
//! stateful property test drives the simulator with arbitrary valid targets (any sequence, time
//! stamp and arrival), commands and steps, and checks its invariants after every operation and
//! that the real sender is followed again afterwards.

use proptest::prelude::*;
use rhythm_robot::RobotModel;
use rhythm_sim::{SESSION_JUMP, SimTime, Simulator, TargetOutcome};
use rhythm_wire::{JointState, JointTargets, MAX_DATAGRAM, Message};
use std::time::Duration;

use crate::{mid_range, sim_at, steps, target};

const APPLIED: TargetOutcome = TargetOutcome::Applied { clamped: false };

#[test]
fn sequences_one_max_one_max_start_four_sessions_and_crash_nothing() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    for seq in [1, u64::MAX, 1, u64::MAX] {
        assert_eq!(sim.on_targets(&target(seq, q, None), sim.time()), APPLIED);
        sim.step_1ms();
    }
    let t = sim.stats().targets;
    assert_eq!((t.sessions, t.applied, t.dropped), (4, 4, 0), "{t:?}");
}

#[test]
fn a_jump_beyond_the_bound_starts_a_session_and_never_blocks_the_sender() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    let mut send = |seq: u64| {
        let outcome = sim.on_targets(&target(seq, q, None), sim.time());
        steps(&mut sim, 10);
        outcome
    };
    for seq in 1..=100 {
        assert_eq!(send(seq), APPLIED);
    }
    // A stray target far ahead, then the sender goes on where it was.
    assert_eq!(send(u64::MAX), APPLIED);
    for seq in 101..=110 {
        assert_eq!(send(seq), APPLIED, "sequence {seq}");
    }
    // A jump within the bound is a gap: counted as dropped, followed.
    assert_eq!(send(110 + SESSION_JUMP), APPLIED);
    // Going back by the bound exactly is old; beyond it, a new session.
    assert_eq!(send(110), TargetOutcome::OutOfOrder);
    assert_eq!(send(109), APPLIED);
    let t = sim.stats().targets;
    assert_eq!(t.sessions, 4, "{t:?}");
    assert_eq!(t.dropped, SESSION_JUMP - 1);
    assert_eq!(sim.joint_state().last_target, 109);
}

#[test]
fn a_sender_that_restarts_after_a_silence_is_followed_from_its_first_target() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    for seq in 1..=10 {
        assert_eq!(sim.on_targets(&target(seq, q, None), sim.time()), APPLIED);
        steps(&mut sim, 10);
    }
    // Silent for the hold timeout (30 ms from the last arrival), then 1, 2, 3 again.
    steps(&mut sim, 20);
    for seq in 1..=3 {
        assert_eq!(sim.on_targets(&target(seq, q, None), sim.time()), APPLIED);
        steps(&mut sim, 10);
    }
    let t = sim.stats().targets;
    assert_eq!((t.sessions, t.duplicated, t.applied), (2, 0, 13), "{t:?}");
    // Without the silence, sequence 2 again is a duplicate.
    assert_eq!(
        sim.on_targets(&target(2, q, None), sim.time()),
        TargetOutcome::Duplicate
    );
}

#[test]
fn a_new_session_after_a_watchdog_reset_is_followed_whatever_came_before() {
    let q = mid_range(&RobotModel::hoap2());
    let mut sim = sim_at(q);
    sim.on_targets(&target(u64::MAX, q, None), sim.time());
    steps(&mut sim, 600);
    assert!(sim.faults().contains(rhythm_wire::FaultFlags::WATCHDOG));
    sim.reset_faults();
    for seq in 1..=5 {
        assert_eq!(sim.on_targets(&target(seq, q, None), sim.time()), APPLIED);
        steps(&mut sim, 10);
    }
}

/// One thing that can happen to the simulator.
#[derive(Debug, Clone)]
enum Op {
    /// A target arriving `arrival_ms` after (or, negative, before) the simulator's time.
    Target {
        targets: JointTargets,
        arrival_ms: i64,
    },
    Steps(usize),
    ResetFault,
    BeginSession,
    Push {
        joint: usize,
        torque: f64,
        duration_ms: u64,
    },
}

fn sequence() -> impl Strategy<Value = u64> {
    prop_oneof![
        any::<u64>(),
        0..300u64,
        (u64::MAX - 300)..=u64::MAX,
        (SESSION_JUMP - 3)..(SESSION_JUMP + 3),
    ]
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0..3.0f64,
        1 => any::<f64>().prop_filter("finite", |x| x.is_finite()),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let targets = (
        sequence(),
        any::<u64>(),
        prop::array::uniform8(finite()),
        prop::option::of(prop::array::uniform8(finite())),
    )
        .prop_map(|(sequence, time_ns, positions, velocities)| JointTargets {
            sequence,
            time_ns,
            positions,
            velocities,
        });
    prop_oneof![
        6 => (targets, -1000..1000i64).prop_map(|(targets, arrival_ms)| Op::Target { targets, arrival_ms }),
        4 => (0..40usize).prop_map(Op::Steps),
        1 => Just(Op::ResetFault),
        1 => Just(Op::BeginSession),
        1 => (0..8usize, finite(), 1..=10_000u64)
            .prop_map(|(joint, torque, duration_ms)| Op::Push { joint, torque, duration_ms }),
    ]
}

fn apply(sim: &mut Simulator, op: &Op) {
    match op {
        Op::Target {
            targets,
            arrival_ms,
        } => {
            let now = sim.time().as_nanos();
            let shift = arrival_ms.unsigned_abs() * 1_000_000;
            let at = if *arrival_ms < 0 {
                now.saturating_sub(shift)
            } else {
                now.saturating_add(shift)
            };
            sim.on_targets(targets, SimTime::from_nanos(at));
        }
        Op::Steps(n) => steps(sim, *n),
        Op::ResetFault => sim.reset_faults(),
        Op::BeginSession => sim.begin_session(),
        Op::Push {
            joint,
            torque,
            duration_ms,
        } => {
            sim.push(
                *joint,
                *torque,
                Duration::from_millis(*duration_ms),
                sim.time(),
            );
        }
    }
}

/// What must hold after anything.
fn check(sim: &Simulator) -> Result<(), TestCaseError> {
    let t = sim.stats().targets;
    prop_assert_eq!(
        t.received,
        t.applied + t.duplicated + t.out_of_order + t.ignored_faulted
    );
    prop_assert_eq!(t.applied, t.on_time + t.late);
    prop_assert!(t.clamped_position <= t.applied && t.clamped_velocity <= t.applied);
    for (i, r) in sim.reference().iter().enumerate() {
        let l = sim.model().joint(i).limits;
        prop_assert!(l.contains(r.position), "joint {i}: reference {r:?}");
        prop_assert!(
            r.velocity.abs() <= l.velocity_max * (1.0 + 1e-6),
            "joint {i}: {r:?}"
        );
    }
    // What the simulator would report is a valid datagram that reads back the same.
    let state = sim.joint_state();
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = state
        .encode(&mut buf)
        .map_err(|e| TestCaseError::fail(format!("{e}: {state:?}")))?;
    prop_assert_eq!(JointState::decode(&buf[..n]).ok(), Some(state));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_valid_targets_never_crash_block_or_break_an_invariant(
        ops in prop::collection::vec(op(), 1..60),
        first in sequence(),
    ) {
        let model = RobotModel::hoap2();
        let q = mid_range(&model);
        let mut sim = sim_at(q);
        for op in &ops {
            apply(&mut sim, op);
            check(&sim)?;
        }
        // Afterwards the real sender, from any sequence, after a silence longer than the
        // watchdog's fault timeout (500 ms) from the latest arrival (which may lie up to 1 s
        // ahead: shorter, the watchdog may fire after the ResetFault, while a wrap's 0 is not
        // applied) and a ResetFault: every target but a wrap's 0 is applied, and the arm follows.
        steps(&mut sim, 1000 + 500 + 30);
        sim.reset_faults();
        let before = sim.stats().targets;
        let mut zeros = 0;
        let mut last = 0;
        for k in 0..20u64 {
            let seq = first.wrapping_add(k);
            zeros += u64::from(seq == 0);
            if seq != 0 {
                last = seq;
            }
            let t = JointTargets { sequence: seq, time_ns: k * 10_000_000, positions: q, velocities: None };
            let outcome = sim.on_targets(&t, sim.time());
            if seq != 0 {
                prop_assert!(matches!(outcome, TargetOutcome::Applied { .. }), "sequence {seq}: {outcome:?}");
            }
            steps(&mut sim, 10);
            check(&sim)?;
        }
        let after = sim.stats().targets;
        prop_assert_eq!(after.applied - before.applied, 20 - zeros);
        prop_assert_eq!(sim.joint_state().last_target, last);
    }
}
