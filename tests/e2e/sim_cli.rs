//! `rhythm sim`: the real binary with the shipped configuration, driven over loopback UDP until
//! a `Shutdown` command; the report it prints on exit.

use crate::support::{repo, rhythm};
use rhythm_wire::{
    Command as Cmd, Control, ControlKey, JointState, JointTargets, MAX_DATAGRAM, Message, Reply,
    ReplyCode,
};
use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// Starts `rhythm sim` on port 0 of loopback without real-time scheduling, with `extra`
/// arguments; returns the child and the address it reports having bound.
fn start_sim(extra: &[&str]) -> (Child, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(["sim", "--listen", "127.0.0.1:0", "--no-realtime"])
        .args(extra)
        .current_dir(repo())
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the rhythm binary runs");
    // The bound address is in the first log line; the rest of the log is drained by a thread
    // so that the child never blocks on a full pipe.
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
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    (child, addr)
}

/// Sends `control` (signed with `key` if given) and waits up to `wait` for its reply.
fn request(
    socket: &UdpSocket,
    to: SocketAddr,
    control: Control,
    key: Option<&ControlKey>,
    wait: Duration,
) -> Option<Reply> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = control.encode(&mut buf, key).unwrap();
    socket.send_to(&buf[..len], to).unwrap();
    let start = Instant::now();
    while start.elapsed() < wait {
        if let Ok((len, _)) = socket.recv_from(&mut buf)
            && let Ok(r) = Reply::decode(&buf[..len])
            && r.counter == control.counter
        {
            return Some(r);
        }
    }
    None
}

/// Waits for the child to end and reads the report it printed.
fn report(mut child: Child) -> serde_json::Value {
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    assert!(child.wait().unwrap().success());
    serde_json::from_str(&out).unwrap()
}

fn now_us() -> u64 {
    let since = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH);
    u64::try_from(since.unwrap().as_micros()).unwrap()
}

#[test]
fn sim_follows_targets_answers_commands_and_reports_on_shutdown() {
    // States come to this test's socket (by default they go to the daemon's joint-state port).
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let state_to = socket.local_addr().unwrap().to_string();
    let (child, addr) = start_sim(&["--state-to", &state_to]);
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
    let report = report(child);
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

#[test]
fn sim_survives_sequences_one_max_one_max_and_follows_each() {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let state_to = socket.local_addr().unwrap().to_string();
    let (child, addr) = start_sim(&["--state-to", &state_to]);
    let mut buf = [0u8; MAX_DATAGRAM];
    for sequence in [1, u64::MAX, 1, u64::MAX] {
        let t = JointTargets {
            sequence,
            time_ns: 0,
            positions: [0.0; 8],
            velocities: None,
        };
        let len = t.encode(&mut buf).unwrap();
        socket.send_to(&buf[..len], addr).unwrap();
    }
    let wait = Duration::from_secs(20);
    let status = |counter| {
        let c = Control {
            counter,
            command: Cmd::Status,
        };
        let r = request(&socket, addr, c, None, wait).expect("a Status reply");
        serde_json::from_str::<serde_json::Value>(r.text.as_str()).unwrap()
    };
    let mut counter = 1;
    let v = loop {
        let v = status(counter);
        if v["targets"]["received"] == 4 {
            break v;
        }
        counter += 1;
        assert!(counter < 1000, "the targets never arrived: {v}");
    };
    assert_eq!(v["targets"]["applied"], 4, "{v}");
    assert_eq!(v["targets"]["sessions"], 4, "{v}");
    let c = Control {
        counter: counter + 1,
        command: Cmd::Shutdown,
    };
    assert_eq!(
        request(&socket, addr, c, None, wait).unwrap().code,
        ReplyCode::Ok
    );
    assert_eq!(report(child)["targets"]["applied"], 4);
}

#[test]
fn sim_with_a_key_is_not_locked_out_by_a_counter_far_ahead() {
    let dir = tempfile::tempdir().unwrap();
    let hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
    let key_file = dir.path().join("sim.key");
    std::fs::write(&key_file, format!("{hex}\n")).unwrap();
    let key = ControlKey::from_hex(hex).unwrap();
    let setting = format!("network.control_key_file={}", key_file.display());
    let (child, addr) = start_sim(&["--set", &setting]);
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let signed = |counter, command| Control { counter, command };
    let short = Duration::from_secs(1);
    assert!(
        request(
            &socket,
            addr,
            signed(u64::MAX, Cmd::Status),
            Some(&key),
            short
        )
        .is_none(),
        "a counter of 2^64 - 1 is refused"
    );
    assert!(
        request(&socket, addr, signed(now_us(), Cmd::Status), None, short).is_none(),
        "unsigned"
    );
    let reply = request(
        &socket,
        addr,
        signed(now_us(), Cmd::Shutdown),
        Some(&key),
        Duration::from_secs(20),
    )
    .expect("Shutdown is served after the refused counter");
    assert_eq!(reply.code, ReplyCode::Ok);
    let report = report(child);
    assert_eq!(report["rejected"]["control"], 1, "{report}");
    assert_eq!(report["rejected"]["auth"], 1, "{report}");
}

#[test]
fn sim_refuses_to_start_with_unauthenticated_control_beyond_loopback() {
    let out = rhythm(
        repo(),
        &[
            "sim",
            "--listen",
            "127.0.0.1:0",
            "--no-realtime",
            "--set",
            "network.control_allow=[\"0.0.0.0/0\"]",
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    for needed in [
        "network.control_allow",
        "network.control_key_file",
        "network.insecure = true",
    ] {
        assert!(err.contains(needed), "{needed} missing from: {err}");
    }
}

#[test]
fn sim_follows_one_sender_and_a_foreign_high_sequence_blocks_nothing() {
    let daemon = UdpSocket::bind("127.0.0.1:0").unwrap();
    daemon
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let intruder = UdpSocket::bind("127.0.0.1:0").unwrap();
    let state_to = daemon.local_addr().unwrap().to_string();
    // A hold timeout far beyond any pause of the host, so that the followed sender is never
    // silent by accident while it streams.
    let (child, addr) = start_sim(&[
        "--state-to",
        &state_to,
        "--set",
        "watchdog.hold_after_ms=400",
        "--set",
        "watchdog.fault_after_ms=5000",
    ]);
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut send = |socket: &UdpSocket, sequence: u64| {
        let t = JointTargets {
            sequence,
            time_ns: sequence.wrapping_mul(10_000_000),
            positions: [0.0; 8],
            velocities: None,
        };
        let len = t.encode(&mut buf).unwrap();
        socket.send_to(&buf[..len], addr).unwrap();
    };
    for k in 1..=30 {
        send(&daemon, k);
        send(&intruder, u64::MAX);
        std::thread::sleep(Duration::from_millis(5));
    }
    let wait = Duration::from_secs(20);
    let mut counter = 1;
    let v = loop {
        let c = Control {
            counter,
            command: Cmd::Status,
        };
        let r = request(&daemon, addr, c, None, wait).expect("a Status reply");
        let v: serde_json::Value = serde_json::from_str(r.text.as_str()).unwrap();
        if v["targets"]["received"] == 30 && v["rejected"]["other_sender"] == 30 {
            break v;
        }
        counter += 1;
        assert!(counter < 1000, "the targets never arrived: {v}");
    };
    assert_eq!(v["targets"]["applied"], 30, "{v}");
    assert_eq!(v["targets"]["sessions"], 1, "{v}");
    let c = Control {
        counter: counter + 1,
        command: Cmd::Shutdown,
    };
    assert_eq!(
        request(&daemon, addr, c, None, wait).unwrap().code,
        ReplyCode::Ok
    );
    assert_eq!(report(child)["rejected"]["other_sender"], 30);
}
