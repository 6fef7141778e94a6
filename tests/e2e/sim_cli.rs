//! `rhythm sim`: the real binary with the shipped configuration, driven over loopback UDP until
//! a `Shutdown` command; the report it prints on exit.

use crate::support::{repo, rhythm};
use rhythm_wire::{
    Command as Cmd, Control, JointState, JointTargets, MAX_DATAGRAM, Message, Reply, ReplyCode,
};
use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn sim_follows_targets_answers_commands_and_reports_on_shutdown() {
    // States come to this test's socket (by default they go to the daemon's joint-state port).
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let state_to = socket.local_addr().unwrap().to_string();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args([
            "sim",
            "--listen",
            "127.0.0.1:0",
            "--no-realtime",
            "--state-to",
            &state_to,
        ])
        .current_dir(repo())
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the rhythm binary runs");
    // The bound address is in the first log line.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let addr: SocketAddr = loop {
        line.clear();
        assert!(
            stderr.read_line(&mut line).unwrap() > 0,
            "rhythm sim ended early"
        );
        if let Some(rest) = line.split("listen=").nth(1) {
            break rest.split_whitespace().next().unwrap().parse().unwrap();
        }
    };
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut q = [0.0; 8];
    q[0] = 0.2;
    for k in 1..=50u64 {
        let t = JointTargets {
            sequence: k,
            time_ns: k * 10_000_000,
            positions: q,
            velocities: None,
        };
        let len = t.encode(&mut buf).unwrap();
        socket.send_to(&buf[..len], addr).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    // States come back (liveness only).
    let start = Instant::now();
    let state = loop {
        assert!(start.elapsed() < Duration::from_secs(20), "no JointState");
        if let Ok((len, _)) = socket.recv_from(&mut buf)
            && let Ok(s) = JointState::decode(&buf[..len])
            && s.last_target == 50
        {
            break s;
        }
    };
    assert!(state.positions[0] > 0.0);

    let len = Control {
        counter: 1,
        command: Cmd::Shutdown,
    }
    .encode(&mut buf, None)
    .unwrap();
    socket.send_to(&buf[..len], addr).unwrap();
    let start = Instant::now();
    let reply = loop {
        assert!(start.elapsed() < Duration::from_secs(20), "no Reply");
        if let Ok((len, _)) = socket.recv_from(&mut buf)
            && let Ok(r) = Reply::decode(&buf[..len])
        {
            break r;
        }
    };
    assert_eq!(reply.code, ReplyCode::Ok);
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    assert!(child.wait().unwrap().success());
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["targets"]["received"], 50);
    assert_eq!(report["targets"]["applied"], 50);
    assert_eq!(report["commands"], 1);
    assert_eq!(report["scheduling"], "normal");
}

#[test]
fn sim_refuses_an_unknown_setting_by_name() {
    let out = rhythm(repo(), &["sim", "--set", "watchdog.hold_after=3"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("watchdog.hold_after"), "{err}");
}
