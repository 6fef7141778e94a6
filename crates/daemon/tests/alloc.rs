//! The loop's hot path allocates nothing: 10 000 wake-ups of the real shell — real loopback
//! sockets carrying input samples and joint states, targets sent, commands applied (status, mode
//! switches, modulation, snapshots), ticks recorded — under a counting global allocator.

use std::net::UdpSocket;

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::controller::{Controller, Settings};
use rhythm_daemon::runtime::{LoopCommand, LoopEvent, LoopShell, Purpose, ShellParts};
use rhythm_daemon::schedule::Schedule;
use rhythm_daemon::snapshot::Snapshot;
use rhythm_learner::{Learner, LearnerParams};
use rhythm_robot::{JOINT_COUNT, RobotModel};
use rhythm_testkit::alloc::{Counting, allocations_in, assert_counting};
use rhythm_wire::{
    FaultFlags, InputSample, JointState, JointTargets, MAX_DATAGRAM, Message, Mode, Modulation,
    Name, StatusFlags,
};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const MS: u64 = 1_000_000;

#[test]
fn ten_thousand_wake_ups_allocate_nothing() {
    assert_counting();
    let mut allocated = 0;
    let config = DaemonConfig::default();
    let params = LearnerParams::default();
    let model = RobotModel::hoap2();
    let learner = Box::new(Learner::new(&params, 2).unwrap());
    let pool: Vec<Snapshot> = (0..4).map(|_| Snapshot::for_learner(&learner)).collect();
    let controller =
        Controller::new(&config, Settings::new(&config, params.dt), &model, learner).unwrap();

    let input = UdpSocket::bind("127.0.0.1:0").unwrap();
    let robot_link = UdpSocket::bind("127.0.0.1:0").unwrap();
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    let feeder = UdpSocket::bind("127.0.0.1:0").unwrap();
    for s in [&input, &robot_link, &robot] {
        s.set_nonblocking(true).unwrap();
    }
    let (command_tx, command_rx) = crossbeam_channel::bounded(64);
    let (event_tx, event_rx) = crossbeam_channel::bounded(256);
    let (record_tx, record_rx) = crossbeam_channel::bounded(64);
    let mut shell = LoopShell::new(ShellParts {
        controller,
        input: input.try_clone().unwrap(),
        robot: robot_link.try_clone().unwrap(),
        robot_addr: robot.local_addr().unwrap(),
        input_allow: rhythm_daemon::DaemonConfig::default().input_allowlist(),
        max_per_tick: 256,
        commands: command_rx,
        events: event_tx,
        record: Some(record_tx),
        snapshots: pool,
        kernel_timestamps: false,
    });
    // A tap nobody reads (a live view that stopped): full after 8 ticks, never waited for.
    let (tap_tx, tap_rx) = crossbeam_channel::bounded(8);
    shell.set_watch(tap_tx);

    let mut schedule = Schedule::new(10 * MS, 370_000, 1_000 * MS);
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut q = model.rest_configuration();
    let mut last_target = 0;
    let w = std::f64::consts::TAU * 0.9;
    let mut targets_seen = 0;
    let mut learned_before = 0;
    for k in 1..=12_000u64 {
        let now = schedule.deadline() + 20_000;
        let t = k as f64 * 0.01;
        let sample =
            InputSample::new(1, k, now, &[0.6 * (w * t).sin(), 0.4 * (2.0 * w * t).sin()]).unwrap();
        let n = sample.encode(&mut buf).unwrap();
        feeder
            .send_to(&buf[..n], input.local_addr().unwrap())
            .unwrap();
        let state = JointState {
            sequence: k,
            last_target,
            time_ns: now,
            positions: q,
            velocities: [0.0; JOINT_COUNT],
            torques: [0.0; JOINT_COUNT],
            status: StatusFlags::empty(),
            faults: FaultFlags::empty(),
        };
        let n = state.encode(&mut buf).unwrap();
        robot
            .send_to(&buf[..n], robot_link.local_addr().unwrap())
            .unwrap();
        // Commands of every kind, as the control side sends them.
        let command = match k % 1000 {
            100 => Some(LoopCommand::Status { id: k }),
            300 => Some(LoopCommand::SetMode {
                id: k,
                mode: Mode::Replay,
            }),
            400 => Some(LoopCommand::Modulate {
                id: k,
                modulation: Modulation {
                    omega: Some(7.0),
                    r: Some(1.2),
                    g: Some(0.1),
                },
            }),
            500 => Some(LoopCommand::SetMode {
                id: k,
                mode: Mode::Hold,
            }),
            600 => Some(LoopCommand::Snapshot {
                id: k,
                purpose: Purpose::Save(Name::new("x").unwrap()),
            }),
            700 => Some(LoopCommand::SetMode {
                id: k,
                mode: Mode::Learn,
            }),
            800 => Some(LoopCommand::ResetFault { id: k }),
            _ => None,
        };
        if let Some(c) = command {
            command_tx.send(c).unwrap();
        }
        // The first 2000 wake-ups warm up (learning locks, the link comes up); then count.
        let measured = k > 2000;
        if k == 2000 {
            learned_before = shell.report(0).core.counters.learned_ticks;
        }
        let wake = schedule.wake(now);
        let ((), n) = allocations_in(|| {
            shell.iteration(now, wake, || now + 50_000);
        });
        if measured {
            allocated += n;
        }
        // Off the loop: what the I/O side and the robot do.
        for event in event_rx.try_iter() {
            if let LoopEvent::Snapshot { snapshot, .. } = event {
                command_tx
                    .send(LoopCommand::ReturnSnapshot(snapshot))
                    .unwrap();
            }
        }
        record_rx.try_iter().for_each(drop);
        while let Ok(n) = robot.recv(&mut buf) {
            let targets = JointTargets::decode(&buf[..n]).unwrap();
            q = targets.positions;
            last_target = targets.sequence;
            targets_seen += 1;
        }
    }
    assert_eq!(allocated, 0, "the hot path allocated");
    let report = shell.report(schedule.deadline());
    // The counted wake-ups learned (locked, with a demonstration), replayed and held.
    let learned = report.core.counters.learned_ticks - learned_before;
    assert!(learned > 100, "{learned} {:?}", report.core.counters);
    assert!(targets_seen > 11_000, "{targets_seen}");
    assert_eq!(report.input.accepted, 12_000);
    assert!(report.record_sent > 11_000);
    assert_eq!(tap_rx.len(), 8);
}
