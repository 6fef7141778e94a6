//! The live path as a new user meets it: `rhythm sim`, `rhythm daemon` with nothing but its
//! ports configured, and `rhythm feed synth` in pixels; a range that does not fit the units,
//! logged and counted; who may command and feed the daemon; and `rhythm demo`'s modulation check.

use crate::support::{deaf_port, field, rhythm};
use rhythm_daemon::status::{LearnerStatus, Status};
use rhythm_wire::InputSample;
use serde_json::Value;
use std::fs::File;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A child process, killed if the test ends early.
pub(crate) struct Proc(pub(crate) Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `rhythm ARGS` in `dir`, its stderr to `dir/LOG` (with RUST_LOG=info, for the addresses the
/// processes bound).
pub(crate) fn spawn(dir: &Path, log: &str, args: &[&str]) -> Proc {
    let child = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(args)
        .current_dir(dir)
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(File::create(dir.join(log)).unwrap())
        .spawn()
        .expect("the rhythm binary runs");
    Proc(child)
}

/// The first line of `dir/LOG` containing `marker`, waiting at most 20 s; `None` if `proc`
/// ended without writing one.
pub(crate) fn logged_line(dir: &Path, log: &str, proc: &mut Proc, marker: &str) -> Option<String> {
    let find = || {
        let text = std::fs::read_to_string(dir.join(log)).unwrap_or_default();
        let line = text.lines().find(|l| l.contains(marker)).map(str::to_owned);
        (line, text)
    };
    let start = Instant::now();
    loop {
        let ended = proc.0.try_wait().unwrap().is_some();
        let (line, text) = find();
        if line.is_some() || ended {
            return line;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no `{marker}` in {log} within 20 s: {text}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The addresses a daemon bound (port 0 in its configuration), from its log.
pub(crate) struct Addrs {
    pub(crate) input: SocketAddr,
    pub(crate) control: SocketAddr,
}

/// `rhythm daemon --config rhythm.toml ARGS` with its log in `dir/daemon.log`, and the
/// addresses it bound; `None` if it exited first.
pub(crate) fn start_daemon(dir: &Path, args: &[&str]) -> Option<(Proc, Addrs)> {
    let mut all = vec!["daemon", "--config", "rhythm.toml"];
    all.extend_from_slice(args);
    let mut daemon = spawn(dir, "daemon.log", &all);
    let line = logged_line(dir, "daemon.log", &mut daemon, "daemon running")?;
    let addr = |key| field(&line, key).parse::<SocketAddr>().unwrap();
    let addrs = Addrs {
        input: addr("input"),
        control: addr("control"),
    };
    Some((daemon, addrs))
}

/// A configuration of nothing but the daemon's ports (input and control on port 0, joint states
/// on `joint_state`, targets to `robot`), its store, and `extra`.
pub(crate) fn write_config(dir: &Path, joint_state: &str, robot: &str, extra: &str) {
    let text = format!(
        r#"
[daemon.net]
input = "127.0.0.1:0"
control = "127.0.0.1:0"
joint_state = "{joint_state}"
robot = "{robot}"

[daemon.store]
dir = "store"
{extra}
"#
    );
    std::fs::write(dir.join("rhythm.toml"), text).unwrap();
}

pub(crate) fn status(dir: &Path, control: SocketAddr) -> Option<Status> {
    let to = control.to_string();
    let out = rhythm(
        dir,
        &[
            "ctl",
            "--config",
            "rhythm.toml",
            "--to",
            &to,
            "status",
            "--json",
        ],
    );
    out.status
        .success()
        .then(|| serde_json::from_slice(&out.stdout).ok())
        .flatten()
}

/// Polls status every 200 ms until `ready` holds; fails after `limit` naming `what`.
pub(crate) fn wait_for(
    dir: &Path,
    control: SocketAddr,
    limit: Duration,
    what: &str,
    ready: impl Fn(&Status) -> bool,
) -> Status {
    let start = Instant::now();
    loop {
        let s = status(dir, control);
        if let Some(s) = &s
            && ready(s)
        {
            return s.clone();
        }
        assert!(
            start.elapsed() < limit,
            "waited {limit:?} for {what}; last status {s:?}; daemon log: {}",
            std::fs::read_to_string(dir.join("daemon.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// `rhythm sim` on port 0, sending its joint states to a port picked free, and `rhythm.toml`
/// (written with `extra`) for a daemon on that port that sends its targets to the sim.
pub(crate) fn sim_for_daemon(dir: &Path, extra: &str) -> Proc {
    let joint_state = rhythm_testkit::net::free_udp_addr().to_string();
    let mut sim = spawn(
        dir,
        "sim.log",
        &["sim", "--listen", "127.0.0.1:0", "--state-to", &joint_state],
    );
    let line = logged_line(dir, "sim.log", &mut sim, "joint server running")
        .expect("the simulated arm runs on port 0");
    let robot = field(&line, "listen");
    write_config(dir, &joint_state, &robot, extra);
    sim
}

/// `rhythm sim` on port 0; `rhythm daemon --config rhythm.toml` (written with `extra`) sending
/// to the address the sim reports; and a figure-8 of ±150 px from `rhythm feed synth` into the
/// input the daemon reports. The sim must know where to send states before the daemon exists
/// (the daemon sends no target before a joint state), so the daemon's joint-state port is
/// picked free and, should another process take it before the daemon binds it, picked again.
fn start(dir: &Path, extra: &str) -> (Addrs, [Proc; 3]) {
    for _ in 0..5 {
        let sim = sim_for_daemon(dir, extra);
        let Some((daemon, addrs)) = start_daemon(dir, &[]) else {
            let log = std::fs::read_to_string(dir.join("daemon.log")).unwrap_or_default();
            assert!(
                log.contains("daemon.net.joint_state"),
                "the daemon exited: {log}"
            );
            continue;
        };
        let to = addrs.input.to_string();
        let feed = spawn(
            dir,
            "feed.log",
            &["feed", "--to", &to, "synth", "figure8", "--seed", "5"],
        );
        return (addrs, [sim, daemon, feed]);
    }
    panic!("the daemon could not bind a free joint-state port in five tries");
}

/// The learner's counters of a status that has them.
pub(crate) fn learner(s: &Status) -> LearnerStatus {
    s.learner
        .unwrap_or_else(|| panic!("no learner's counters in {s}"))
}

#[test]
fn the_default_configuration_learns_a_demonstration_in_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (addrs, _procs) = start(d, "");
    let learned = wait_for(
        d,
        addrs.control,
        Duration::from_secs(60),
        "the clocks to lock",
        |s| s.all_locked() && learner(s).learned > 200 && s.link_up(),
    );
    assert_eq!(learner(&learned).rejected, 0, "{learned}");
    // Each range was learned from the pixels: the synth's figure-8 of ±150 px by ±75 px
    // (± 10 %) about 0 spans half of the normalised range, so the ranges are about ±300 px
    // and ±150 px.
    for (r, half) in learned.range.iter().zip([300.0, 150.0]) {
        let [lo, hi] = r.expect("a learned range");
        assert!(
            (0.5 * (hi - lo) / half - 1.0).abs() < 0.2 && (0.5 * (lo + hi)).abs() < 0.1 * half,
            "range {r:?} in {learned}"
        );
    }
    assert!(learner(&learned).settling > 0, "{learned}");
    // The robot's state by name.
    assert!(
        learned.robot.as_ref().unwrap().faults.is_empty(),
        "{learned}"
    );
}

#[test]
fn a_range_that_does_not_fit_the_units_is_counted_and_logged_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (addrs, _procs) = start(
        d,
        r#"
[daemon.input]
dofs = [
    { name = "x", device = 1, channel = 0, min = -1.0, max = 1.0 },
    { name = "y", device = 1, channel = 1, min = -1.0, max = 1.0 },
]
"#,
    );
    let s = wait_for(
        d,
        addrs.control,
        Duration::from_secs(30),
        "refused ticks",
        |s| s.learner.is_some_and(|l| l.why.range > 100),
    );
    let l = learner(&s);
    assert_eq!(l.learned, 0, "{s}");
    assert_eq!(l.rejected, l.why.range + l.why.nan);
    // The log says why and what to do, within a few seconds (it looks every second).
    let start = Instant::now();
    loop {
        let log = std::fs::read_to_string(d.join("daemon.log")).unwrap();
        if log.contains("demonstration refused") {
            assert!(log.contains("remove `min` and `max`"), "{log}");
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no log line: {log}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn a_control_port_beyond_loopback_needs_a_key_or_an_explicit_opt_out() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Nothing takes the targets: the robot's address is held by a socket that never reads.
    let (_robot, robot) = deaf_port();
    write_config(d, "127.0.0.1:0", &robot, "");
    let args = [
        "daemon",
        "--config",
        "rhythm.toml",
        "--set",
        "daemon.net.control=\"0.0.0.0:0\"",
        "--set",
        "daemon.control.allow=[\"0.0.0.0/0\"]",
    ];
    let out = rhythm(d, &args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("daemon.control.key_file") && err.contains("daemon.control.insecure = true"),
        "{err}"
    );
    // With the opt-out it starts (and answers on loopback, which 0.0.0.0 includes).
    let mut insecure = args[3..].to_vec();
    insecure.extend(["--set", "daemon.control.insecure=true"]);
    let (_daemon, addrs) = start_daemon(d, &insecure).expect("the daemon starts");
    assert!(addrs.control.ip().is_unspecified(), "{}", addrs.control);
    let on_loopback = SocketAddr::from(([127, 0, 0, 1], addrs.control.port()));
    wait_for(
        d,
        on_loopback,
        Duration::from_secs(15),
        "the daemon to answer",
        |_| true,
    );
}

#[test]
fn input_from_a_source_not_allowed_is_refused_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_robot, robot) = deaf_port();
    write_config(
        d,
        "127.0.0.1:0",
        &robot,
        "[daemon.input]\nallow = [\"10.0.0.0/8\"]\n",
    );
    let (_daemon, addrs) = start_daemon(d, &[]).expect("the daemon starts");
    wait_for(
        d,
        addrs.control,
        Duration::from_secs(15),
        "the daemon to answer",
        |_| true,
    );
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = [0u8; rhythm_wire::MAX_DATAGRAM];
    for k in 1..=50u64 {
        let sample = InputSample::new(1, k, k * 10_000_000, &[10.0, 20.0]).unwrap();
        let n = rhythm_wire::Message::encode(&sample, &mut buf).unwrap();
        socket.send_to(&buf[..n], addrs.input).unwrap();
    }
    let s = wait_for(
        d,
        addrs.control,
        Duration::from_secs(10),
        "the samples refused",
        |s| s.input.is_some_and(|i| i.foreign == 50),
    );
    let input = s.ports.expect("the ports' counts").input;
    assert_eq!((input.rx, input.ok), (50, 0));
    assert_eq!(s.demo, "none", "{s}");
}

#[test]
fn the_demo_lands_its_modulations_at_the_hand_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = rhythm(d, &["demo", "--out", "demo", "--seed", "7"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("demo/report.json")).unwrap())
            .unwrap();
    assert_eq!(report["passed"], true, "{stdout}");
    assert_eq!(report["scenario"], "figure8");
    assert_eq!(report["ok"], true, "{stdout}");
    let checks = report["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 4, "{stdout}");
    assert!(checks.iter().all(|c| c["ok"] == true), "{stdout}");
    let phases = report["phases"].as_array().unwrap();
    assert_eq!(phases.len(), 4);
    for p in phases {
        assert!(
            p["name"].is_string()
                && p["frequency_hz"].is_f64()
                && p["half_width_mm"].is_f64()
                && p["centre_mm"].is_array(),
            "{p}"
        );
    }
    // The verdict is the measured figures' (the report's phases), within the tolerances.
    let hz = |i: usize| phases[i]["frequency_hz"].as_f64().unwrap();
    let mm = |i: usize| phases[i]["half_width_mm"].as_f64().unwrap();
    let centre = |i: usize, k: usize| phases[i]["centre_mm"][k].as_f64().unwrap();
    assert!((hz(1) / hz(0) / 2.0 - 1.0).abs() <= 0.02, "{stdout}");
    assert!((mm(2) / mm(0) / 1.5 - 1.0).abs() <= 0.05, "{stdout}");
    let asked = &report["modulation"]["centre_asked_mm"];
    for k in 0..2 {
        let moved = centre(3, k) - centre(0, k);
        assert!(
            (moved - asked[k].as_f64().unwrap()).abs() <= 3.0,
            "{stdout}"
        );
    }
}

/// Runs `rhythm demo --scenario NAME` (shorter phases, seeded) and returns its report.
fn scenario(name: &str, seed: &str, phase: &str) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = rhythm(
        d,
        &[
            "demo",
            "--scenario",
            name,
            "--out",
            "out",
            "--seed",
            seed,
            "--phase",
            phase,
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/report.json")).unwrap()).unwrap();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(report["scenario"], name);
    assert_eq!(report["ok"], true, "{stdout}");
    for c in report["checks"].as_array().unwrap() {
        assert!(
            c["what"].is_string()
                && c["asked"].is_number()
                && c["measured"].is_number()
                && c["tolerance"].is_number()
                && c["ok"] == true,
            "{c}\n{stdout}"
        );
    }
    (report, stdout)
}

#[test]
fn kinesthetic_teaching_replays_the_taught_joints_from_where_the_hand_left_the_arm() {
    // 6 s a phase: more than 3 cycles at 0.75 Hz after each transition.
    let (report, stdout) = scenario("kinesthetic", "3", "6");
    let joints = report["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 2, "{stdout}");
    // The teacher's hand moves each joint by 0.35 rad at 0.75 Hz ± 4 %: the taught figures,
    // measured on the arm in guided mode, are the hand's movement.
    for j in joints {
        let taught_hz = j["frequency_hz"][0].as_f64().unwrap();
        let taught_rad = j["amplitude_rad"][0].as_f64().unwrap();
        assert!((taught_hz / 0.75 - 1.0).abs() < 0.05, "{j}");
        assert!((taught_rad / 0.35 - 1.0).abs() < 0.1, "{j}");
    }
    let checks = report["checks"].as_array().unwrap();
    assert!(
        checks
            .iter()
            .any(|c| c["what"].as_str().unwrap().starts_with("teach → replay")),
        "{stdout}"
    );
}

#[test]
fn two_handed_drumming_holds_the_hands_in_anti_phase_through_a_tempo_change() {
    let (report, stdout) = scenario("drumming", "5", "4");
    let differences = report["phase_difference"].as_array().unwrap();
    assert_eq!(differences.len(), 2, "{stdout}");
    for d in differences {
        let rad = d["rad"].as_f64().unwrap();
        assert!((rad - std::f64::consts::PI).abs() <= 0.15, "{d}");
    }
    let hands = report["hands"].as_array().unwrap();
    assert_eq!(hands.len(), 2);
    for h in hands {
        let hz = h["frequency_hz"].as_array().unwrap();
        let ratio = hz[1].as_f64().unwrap() / hz[0].as_f64().unwrap();
        assert!((ratio / 2.0 - 1.0).abs() < 0.03, "{h}");
    }
}
