//! 10 000 malformed datagrams on every port — random bytes, and valid datagrams truncated,
//! oversized or of another protocol version — to the daemon's input, joint-state and control
//! ports and to the joint server: every one is counted and refused, none is acted on, and both
//! processes go on and stop cleanly.
//!
//! The datagrams go in batches, each one sent once the receiver has counted the last, so that
//! none is lost in a full socket buffer before it could be counted.

use super::{Run, port};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rhythm_robot::RobotModel;
use rhythm_wire::{
    Command, Control, FaultFlags, InputSample, JointState, JointTargets, MAX_DATAGRAM, Message,
    Mode, StatusFlags,
};
use serde_json::Value;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

const PER_PORT: u64 = 10_000;
const BATCH: u64 = 25;

/// The `i`-th malformed variant of `valid`: random bytes, truncated, oversized, wrong version.
fn malformed(rng: &mut ChaCha8Rng, valid: &[u8], i: u64) -> Vec<u8> {
    match i % 4 {
        0 => {
            let mut bytes: Vec<u8> = (0..rng.random_range(0..=1500))
                .map(|_| rng.random())
                .collect();
            if bytes.starts_with(b"RHYM") {
                bytes[0] = b'X';
            }
            bytes
        }
        1 => valid[..rng.random_range(0..valid.len())].to_vec(),
        2 => {
            let mut bytes = valid.to_vec();
            bytes.extend((0..rng.random_range(1..=1400)).map(|_| rng.random::<u8>()));
            bytes
        }
        _ => {
            let mut bytes = valid.to_vec();
            let version = loop {
                let v: u16 = rng.random();
                if v != 1 {
                    break v;
                }
            };
            bytes[4..6].copy_from_slice(&version.to_le_bytes());
            bytes
        }
    }
}

fn encoded(message: &impl Message) -> Vec<u8> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = message.encode(&mut buf).unwrap();
    buf[..n].to_vec()
}

/// Polls `counted` until it reaches `target`; fails naming `what` after 10 s.
fn until_counted(what: &str, target: u64, mut counted: impl FnMut() -> u64) {
    let start = Instant::now();
    loop {
        let n = counted();
        if n >= target {
            assert_eq!(n, target, "{what}: more counted than sent");
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{what}: {n} of {target} counted"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The sum of the joint server's refusal counters.
fn sim_rejected(report: &Value) -> u64 {
    report["rejected"]
        .as_object()
        .map_or(0, |r| r.values().filter_map(Value::as_u64).sum())
}

#[test]
fn malformed_datagrams_on_every_port_are_counted_refused_and_never_acted_on() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let model = RobotModel::hoap2();
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();

    // The daemon alone: no joint server answers, so nothing it does comes from the robot.
    let mut run = Run::new(|_| {});
    run.start_daemon(&[]);
    let sample = encoded(&InputSample::new(1, 1, 1_000, &[10.0, -5.0]).unwrap());
    let state = encoded(&JointState {
        sequence: 1,
        last_target: 0,
        time_ns: 1_000,
        positions: model.rest_configuration(),
        velocities: [0.0; 8],
        torques: [0.0; 8],
        status: StatusFlags::empty(),
        faults: FaultFlags::empty(),
    });
    let mut buf = [0u8; MAX_DATAGRAM];
    let hold = Control {
        counter: rhythm_daemon::client::next_counter(),
        command: Command::SetMode(Mode::Hold),
    };
    let n = hold.encode(&mut buf, None).unwrap();
    let control = buf[..n].to_vec();
    let c = &run.config.net;
    let ports: [(&str, SocketAddr, &[u8]); 3] = [
        ("input", c.input, &sample),
        ("joint_state", c.joint_state, &state),
        ("control", c.control, &control),
    ];
    let before = run.control.status().unwrap();
    let mut statuses = 0u64;
    let mut sent = 0u64;
    while sent < PER_PORT {
        for _ in 0..BATCH {
            for (_, to, valid) in &ports {
                sender
                    .send_to(&malformed(&mut rng, valid, sent), to)
                    .unwrap();
            }
            sent += 1;
        }
        until_counted("the daemon's ports", 3 * sent, || {
            statuses += 1;
            let s = run.control.status().unwrap();
            ports
                .iter()
                .map(|(name, ..)| port(&s, name).refused - port(&before, name).refused)
                .sum()
        });
    }
    let after = run.control.status().unwrap();
    statuses += 1;
    for (name, ..) in &ports {
        let (b, a) = (port(&before, name), port(&after, name));
        assert_eq!(a.refused - b.refused, PER_PORT, "{name}: refused");
        let accepted = if *name == "control" { statuses } else { 0 };
        assert_eq!(a.ok - b.ok, accepted, "{name}: accepted");
        assert_eq!(a.rx - b.rx, PER_PORT + accepted, "{name}: received");
    }
    // None acted on: still learning nothing, no robot, no target, no switch to hold.
    assert_eq!(after.mode, "learn", "{after:?}");
    assert_eq!(after.link(), Some("waiting"));
    assert_eq!(after.targets.map(|t| t.sent), Some(0));
    assert_eq!(after.learner.map(|l| l.learned), Some(0));
    run.shutdown();

    // The joint server alone.
    run.start_sim();
    let targets = encoded(&JointTargets {
        sequence: 1,
        time_ns: 1_000,
        positions: model.rest_configuration(),
        velocities: None,
    });
    let before = run.sim_status();
    let mut sent = 0u64;
    while sent < PER_PORT {
        for _ in 0..BATCH {
            sender
                .send_to(&malformed(&mut rng, &targets, sent), run.control.sim)
                .unwrap();
            sent += 1;
        }
        until_counted("the joint server", sent, || {
            sim_rejected(&run.sim_status()) - sim_rejected(&before)
        });
    }
    let after = run.sim_status();
    assert_eq!(after["targets"]["received"], 0, "{after}");
    assert_eq!(after["phase"], "awaiting");
    run.shutdown();
}
