//! `rhythm daemon --ros2` with `rhythm sim` on one machine, every DDS packet on loopback: a ROS 2
//! participant sees the robot's joints on /joint_states and teaches the daemon a figure-8 on
//! /rhythm/demonstration — a RustDDS participant in this process (always), and Cyclone DDS, an
//! independent implementation, through its Python binding (`RHYTHM_PYTHON`, from `.ci/run`). The
//! daemon takes control over ROS 2 (`daemon.ros2.control`): the RustDDS participant switches it
//! to replay and modulates Ω.

use crate::live::{Addrs, Proc, learner, logged_line, sim_for_daemon, start_daemon, wait_for};
use crate::support::field;
use rhythm_daemon::status::Status;
use rhythm_ros2::msg::{
    Float64MultiArray, JointState, StringMsg, float64_multi_array_type, joint_state_type,
    string_type,
};
use rhythm_ros2::node::{context, topic, topic_name};
use ros2_client::{NodeName, NodeOptions, QosProfile};
use serde_json::Value;
use std::path::Path;
use std::time::{Duration, Instant};

/// A DDS domain of this test's own, so that tests running at once never hear each other.
fn domain(offset: u16) -> u16 {
    100 + (std::process::id() % 50) as u16 * 2 + offset
}

/// `rhythm sim` on port 0 and `rhythm daemon --ros2` on `domain`, loopback only, targets to the
/// sim; no UDP feeder: the demonstration comes over ROS 2.
fn start(dir: &Path, domain: u16, launcher: &[&str]) -> (Addrs, [Proc; 2]) {
    for _ in 0..5 {
        let extra =
            format!("[daemon.ros2]\ndomain_id = {domain}\nloopback_only = true\ncontrol = true\n");
        let sim = sim_for_daemon(dir, &extra);
        let daemon = if launcher.is_empty() {
            start_daemon(dir, &["--ros2"])
        } else {
            start_traced_daemon(dir, launcher)
        };
        let Some((daemon, addrs)) = daemon else {
            let log = std::fs::read_to_string(dir.join("daemon.log")).unwrap_or_default();
            assert!(
                log.contains("daemon.net.joint_state"),
                "the daemon exited: {log}"
            );
            continue;
        };
        return (addrs, [sim, daemon]);
    }
    panic!("the daemon could not bind a free joint-state port in five tries");
}

/// `LAUNCHER rhythm daemon --config rhythm.toml --ros2` (the daemon under strace), its log in
/// `dir/daemon.log`; `None` if it exited first.
fn start_traced_daemon(dir: &Path, launcher: &[&str]) -> Option<(Proc, Addrs)> {
    let child = std::process::Command::new(launcher[0])
        .args(&launcher[1..])
        .args([
            env!("CARGO_BIN_EXE_rhythm"),
            "daemon",
            "--config",
            "rhythm.toml",
            "--ros2",
        ])
        .current_dir(dir)
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join("daemon.log")).unwrap())
        .spawn()
        .expect("strace runs");
    let mut daemon = Proc(child);
    let line = logged_line(dir, "daemon.log", &mut daemon, "daemon running")?;
    let addr = |key| field(&line, key).parse().unwrap();
    let addrs = Addrs {
        input: addr("input"),
        control: addr("control"),
    };
    Some((daemon, addrs))
}

/// The figure-8 of `rhythm feed synth figure8` in pixels: x = 150 sin φ, y = 75 sin 2φ, at 1 Hz.
fn figure8(t: f64) -> [f64; 2] {
    let phi = 2.0 * std::f64::consts::PI * t;
    [150.0 * phi.sin(), 75.0 * (2.0 * phi).sin()]
}

fn all_locked_and_learned(s: &Status) -> bool {
    s.all_locked() && learner(s).learned > 200 && s.link_up()
}

/// Samples taken over ROS 2, from a status that has the bridge's counters.
fn ros2_samples(s: &Status) -> u64 {
    s.ros2
        .unwrap_or_else(|| panic!("no ROS 2 counters in {s}"))
        .samples
}

/// Datagrams read on the UDP input port.
fn udp_input(s: &Status) -> u64 {
    s.ports
        .unwrap_or_else(|| panic!("no port counts in {s}"))
        .input
        .rx
}

#[test]
fn a_ros2_participant_on_loopback_sees_the_joints_and_teaches_a_figure8() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let domain = domain(0);
    let (addrs, _procs) = start(d, domain, &[]);

    let ctx = context(domain, true).expect("a loopback participant");
    let mut node = ctx
        .new_node(
            NodeName::new("/", "rhythm_test").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let qos = QosProfile::publisher_default();
    let states = node
        .create_topic(
            &topic_name("/", topic::JOINT_STATES).unwrap(),
            joint_state_type(),
            &qos,
        )
        .unwrap();
    let demo = node
        .create_topic(
            &topic_name("/", topic::DEMONSTRATION).unwrap(),
            float64_multi_array_type(),
            &qos,
        )
        .unwrap();
    let states = node
        .create_subscription::<JointState>(&states, None)
        .unwrap();
    let demo = node
        .create_publisher::<Float64MultiArray>(&demo, None)
        .unwrap();

    // The joints, by the robot model's names, with finite positions within the HOAP-2's limits.
    let model = rhythm_robot::RobotModel::hoap2();
    let start = Instant::now();
    let state = loop {
        if let Ok(Some((msg, _))) = states.take() {
            break msg;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no /joint_states within 30 s; daemon log: {}",
            std::fs::read_to_string(d.join("daemon.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(state.name, rhythm_robot::JOINT_NAMES);
    assert_eq!((state.position.len(), state.velocity.len()), (8, 8));
    for (i, q) in state.position.iter().enumerate() {
        let limits = model.joint(i).limits;
        assert!(
            q.is_finite() && *q >= limits.position_min - 0.01 && *q <= limits.position_max + 0.01,
            "joint {i} at {q}"
        );
    }
    let stamp = state.header.stamp.to_ns() as f64 / 1e9;
    let wall = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    assert!((wall - stamp).abs() < 5.0, "stamp {stamp} against {wall}");

    // A figure-8 at 100 Hz, until the daemon has locked and learned it.
    let t0 = Instant::now();
    let mut next = t0;
    let mut last_check = t0;
    let learned = loop {
        let t = t0.elapsed().as_secs_f64();
        let msg = Float64MultiArray {
            data: figure8(t).to_vec(),
            ..Float64MultiArray::default()
        };
        demo.publish(msg).expect("a demonstration is published");
        if last_check.elapsed() > Duration::from_millis(500) {
            last_check = Instant::now();
            if let Some(s) = crate::live::status(d, addrs.control)
                && all_locked_and_learned(&s)
            {
                break s;
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(90),
            "not locked within 90 s; last status {:?}",
            crate::live::status(d, addrs.control)
        );
        next += Duration::from_millis(10);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    };
    assert_eq!(learner(&learned).rejected, 0, "{learned}");
    assert!(ros2_samples(&learned) > 200, "{learned}");
    // Nothing came over the UDP input port: all of it over ROS 2.
    assert_eq!(udp_input(&learned), 0, "{learned}");
    // Ω of the x clock near 2π rad/s (1 Hz).
    let omega = learned.omega[0];
    assert!(
        (omega / std::f64::consts::TAU - 1.0).abs() < 0.1,
        "{learned}"
    );

    // Control over ROS 2: replay, then Ω × 1.5 with r and g left as they are (NaN).
    let topic_of = |name, ty| {
        node.create_topic(&topic_name("/", name).unwrap(), ty, &qos)
            .unwrap()
    };
    let t_mode = topic_of(topic::SET_MODE, string_type());
    let t_modulation = topic_of(topic::SET_MODULATION, float64_multi_array_type());
    let set_mode = node.create_publisher::<StringMsg>(&t_mode, None).unwrap();
    let set_modulation = node
        .create_publisher::<Float64MultiArray>(&t_modulation, None)
        .unwrap();
    // Until discovery has matched the new publishers, a message may be lost: repeat it.
    let until = |what: &str, publish: &dyn Fn(), done: &dyn Fn(&Status) -> bool| -> Status {
        let start = Instant::now();
        loop {
            publish();
            std::thread::sleep(Duration::from_millis(200));
            if let Some(s) = crate::live::status(d, addrs.control)
                && done(&s)
            {
                return s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "{what} not applied within 20 s; last status {:?}",
                crate::live::status(d, addrs.control)
            );
        }
    };
    until(
        "replay",
        &|| {
            let word = StringMsg {
                data: "replay".to_owned(),
            };
            set_mode.publish(word).unwrap();
        },
        &|s| s.mode == "replay",
    );
    let faster = 1.5 * omega;
    let modulated = until(
        "Ω × 1.5",
        &|| {
            let m = Float64MultiArray {
                data: vec![faster, f64::NAN, f64::NAN],
                ..Float64MultiArray::default()
            };
            set_modulation.publish(m).unwrap();
        },
        // The status rounds Ω to 4 decimals.
        &|s| s.omega.first().is_some_and(|w| (w - faster).abs() < 1e-4),
    );
    let commands = modulated.ros2.map_or(0, |r| r.commands);
    assert!(commands >= 2, "{modulated}");
}

/// The python of the environment `.ci/run` makes with `cyclonedds` in it.
fn python() -> String {
    std::env::var("RHYTHM_PYTHON").unwrap_or_else(|_| {
        panic!(
            "RHYTHM_PYTHON is not set: it names a python with the `cyclonedds` package of \
             .ci/requirements.txt (`.ci/run` makes target/ci-venv; locally: python3 -m venv \
             /tmp/venv && /tmp/venv/bin/pip install -r .ci/requirements.txt, then \
             RHYTHM_PYTHON=/tmp/venv/bin/python)"
        )
    })
}

#[test]
#[ignore = "needs cyclonedds (Python); .ci/run provides it"]
fn cyclone_dds_on_loopback_sees_the_joints_and_teaches_a_figure8() {
    let python = python();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let domain = domain(1);
    // Every send of the daemon recorded, to check that none leaves loopback.
    let trace = d.join("sends.strace");
    let strace = which("strace");
    let trace_arg = trace.display().to_string();
    let launcher: Vec<&str> = match &strace {
        Some(s) => vec![
            s.as_str(),
            "-f",
            "-qq",
            "-e",
            "trace=sendto,sendmsg,sendmmsg,connect,setsockopt",
            "-o",
            &trace_arg,
        ],
        None => Vec::new(),
    };
    let (addrs, _procs) = start(d, domain, &launcher);
    let peer = crate::support::repo().join("tests/e2e/ros2_cyclone_peer.py");
    // The peer's sends are traced too, into their own file.
    let peer_trace = d.join("peer-sends.strace").display().to_string();
    let (program, mut args) = match &strace {
        Some(s) => (
            s.clone(),
            [
                "-f",
                "-qq",
                "-e",
                "trace=sendto,sendmsg,sendmmsg,connect,setsockopt",
                "-o",
                &peer_trace,
            ]
            .map(String::from)
            .to_vec(),
        ),
        None => (python.clone(), Vec::new()),
    };
    if strace.is_some() {
        args.push(python.clone());
    }
    let child = std::process::Command::new(program)
        .args(&args)
        .arg(&peer)
        .args(["--domain", &domain.to_string(), "--seconds", "60"])
        .current_dir(d)
        .stdout(std::process::Stdio::piped())
        .stderr(std::fs::File::create(d.join("peer.log")).unwrap())
        .spawn()
        .expect("the Cyclone DDS peer runs");
    let mut peer_proc = Proc(child);
    let learned = wait_for(
        d,
        addrs.control,
        Duration::from_secs(90),
        "the clocks to lock on Cyclone DDS's figure-8",
        all_locked_and_learned,
    );
    assert!(ros2_samples(&learned) > 200, "{learned}");
    // Nothing came over the UDP input port: all of it over ROS 2.
    assert_eq!(udp_input(&learned), 0, "{learned}");
    // The peer stops publishing once it has seen this file, and reports what it received.
    std::fs::write(d.join("learned"), learned.to_string()).unwrap();
    let mut out = String::new();
    std::io::Read::read_to_string(&mut peer_proc.0.stdout.take().unwrap(), &mut out).unwrap();
    let report: Value = serde_json::from_str(out.trim()).unwrap_or_else(|e| {
        panic!(
            "the peer's report `{out}`: {e}; its log: {}",
            std::fs::read_to_string(d.join("peer.log")).unwrap_or_default()
        )
    });
    let names: Vec<String> = serde_json::from_value(report["names"].clone()).unwrap();
    assert_eq!(names, rhythm_robot::JOINT_NAMES, "{report}");
    assert!(report["joint_states"].as_u64() > Some(100), "{report}");
    assert!(report["published"].as_u64() > Some(200), "{report}");
    if strace.is_some() {
        // Stop the daemon (strace ends with it), then read every send it made.
        let to = addrs.control.to_string();
        let stop = crate::support::rhythm(
            d,
            &["ctl", "--config", "rhythm.toml", "--to", &to, "shutdown"],
        );
        assert!(stop.status.success(), "{stop:?}");
        let mut procs = _procs;
        let start = Instant::now();
        while procs[1].0.try_wait().unwrap().is_none() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "the daemon did not stop"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        for (who, path) in [
            ("the daemon", trace.as_path()),
            ("the peer", Path::new(&peer_trace)),
        ] {
            let text = std::fs::read_to_string(path).unwrap();
            let foreign = non_loopback_sends(&text);
            assert!(
                foreign.is_empty(),
                "{who} sent beyond loopback: {foreign:?}"
            );
            assert!(
                text.contains("127.0.0.1"),
                "no send of {who} traced: {text:.2000}"
            );
        }
    }
}

fn which(program: &str) -> Option<String> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|p| Path::new(p).join(program))
        .find(|p| p.is_file())
        .map(|p| p.display().to_string())
}

/// The sends in an strace (`-f`, of sends and `setsockopt`) to an address that is not loopback.
/// A multicast send counts as loopback only from a socket whose multicast interface was set to
/// 127.0.0.1 with a TTL of 0: such a datagram never leaves the host (Cyclone DDS probes its
/// loopback interface's multicast that way when it starts).
fn non_loopback_sends(trace: &str) -> Vec<String> {
    use std::collections::HashSet;
    // (pid, fd) of sockets with multicast pinned to 127.0.0.1, and of those with TTL 0.
    let (mut lo_if, mut ttl0) = (HashSet::new(), HashSet::new());
    let mut foreign = Vec::new();
    for line in trace.lines() {
        let pid = line.split_whitespace().next().unwrap_or("");
        let call = line[pid.len()..].trim_start();
        let fd = call
            .split_once('(')
            .and_then(|(_, rest)| rest.split(',').next())
            .unwrap_or("");
        let key = (pid.to_owned(), fd.to_owned());
        if call.starts_with("setsockopt(") {
            // 16777343 is 127.0.0.1 as the kernel's in_addr in host order.
            if call.contains("IP_MULTICAST_IF, [16777343]") {
                lo_if.insert(key.clone());
            }
            if call.contains("IP_MULTICAST_TTL, \"\\0\"") || call.contains("IP_MULTICAST_TTL, [0]")
            {
                ttl0.insert(key);
            }
            continue;
        }
        for (prefix, end) in [("inet_addr(\"", '"'), ("inet_pton(AF_INET6, \"", '"')] {
            let mut rest = call;
            while let Some(at) = rest.find(prefix) {
                let addr = &rest[at + prefix.len()..];
                let addr = &addr[..addr.find(end).unwrap_or(addr.len())];
                let ok = match addr.parse::<std::net::IpAddr>() {
                    Ok(a) if a.is_loopback() || a.is_unspecified() => true,
                    Ok(a) if a.is_multicast() => lo_if.contains(&key) && ttl0.contains(&key),
                    _ => false,
                };
                if !ok {
                    foreign.push(line.to_owned());
                }
                rest = &rest[at + prefix.len()..];
            }
        }
    }
    foreign
}

#[test]
fn the_strace_reader_finds_a_send_beyond_loopback() {
    let send = |pid: u32, fd: u32, addr: &str| {
        format!(
            "{pid} sendmsg({fd}, {{msg_name={{sa_family=AF_INET, sin_port=htons(7400), \
             sin_addr=inet_addr(\"{addr}\")}}, msg_namelen=16}}, 0) = 72\n"
        )
    };
    let pin = |pid: u32, fd: u32| {
        format!(
            "{pid} setsockopt({fd}, SOL_IP, IP_MULTICAST_IF, [16777343], 4) = 0\n\
             {pid} setsockopt({fd}, SOL_IP, IP_MULTICAST_TTL, \"\\0\", 1) = 0\n"
        )
    };
    let unicast = "12 sendto(5, \"RTPS\", 72, 0, {sa_family=AF_INET, sin_port=htons(7410), \
                   sin_addr=inet_addr(\"127.0.0.1\")}, 16) = 72\n";
    assert!(non_loopback_sends(unicast).is_empty());
    // Multicast: host-local only from a socket pinned to loopback with TTL 0.
    assert!(non_loopback_sends(&(pin(12, 6) + &send(12, 6, "239.255.0.1"))).is_empty());
    assert_eq!(non_loopback_sends(&send(12, 6, "239.255.0.1")).len(), 1);
    assert_eq!(
        non_loopback_sends(&(pin(12, 7) + &send(12, 6, "239.255.0.1"))).len(),
        1
    );
    assert_eq!(
        non_loopback_sends(&(pin(13, 6) + &send(12, 6, "239.255.0.1"))).len(),
        1
    );
    // Any other address.
    let lan = non_loopback_sends(&send(12, 5, "192.0.2.7"));
    assert!(lan.len() == 1 && lan[0].contains("192.0.2.7"), "{lan:?}");
}
