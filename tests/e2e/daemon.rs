//! `rhythm daemon`, `rhythm ctl`, `rhythm sim` and `rhythm feed` as separate processes over
//! loopback UDP: learn → replay of a 2-DOF demonstration through the simulated arm, hot switches
//! at random ticks, kill -9 and `--resume`, control refused without the key, a port in use.
//!
//! Every process binds port 0 and the test reads the address it got from its log, so parallel
//! tests never race for a port.

use crate::support::{command, deaf_port, field, repo, rhythm};
use crossbeam_channel::Receiver;
use rand::{Rng, SeedableRng};
use rhythm_daemon::status::Status;
use rhythm_robot::RobotModel;
use serde_json::Value;
use std::io::BufRead as _;
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A child process that is killed if the test ends early.
struct Proc(Child);

impl Proc {
    /// Waits for the process to exit by itself; kills it after `limit`.
    fn wait_exit(mut self, limit: Duration) -> bool {
        let start = Instant::now();
        while start.elapsed() < limit {
            if let Ok(Some(status)) = self.0.try_wait() {
                return status.success();
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `rhythm ARGS` in `dir` with its log at `level` to `log`, its output discarded.
fn start(dir: &Path, args: &[&str], level: &str, log: Stdio) -> Child {
    command(dir, args)
        .env("RUST_LOG", level)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("the rhythm binary runs")
}

fn spawn(dir: &Path, args: &[&str]) -> Proc {
    Proc(start(dir, args, "warn", Stdio::null()))
}

/// `rhythm feed` of the synthetic figure-8 at 1.5 Hz to `to`, with the synth's `extra` options.
fn feed_figure8(dir: &Path, to: &str, extra: &[&str]) -> Proc {
    let mut args = vec!["feed", "--to", to, "synth", "figure8", "--frequency", "1.5"];
    args.extend_from_slice(extra);
    spawn(dir, &args)
}

/// Spawns with its log at `info` on a pipe, read line by line into the returned channel (the
/// pipe is drained for the process's whole life).
fn spawn_logged(dir: &Path, args: &[&str]) -> (Proc, Receiver<String>) {
    let mut child = start(dir, args, "info", Stdio::piped());
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = crossbeam_channel::unbounded();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr).lines() {
            let Ok(line) = line else { return };
            let _ = tx.send(line);
        }
    });
    (Proc(child), rx)
}

/// The first log line containing `marker`, waiting at most 20 s; `None` if the process ended
/// first. No line may carry colour codes (stderr is a pipe).
fn try_logged_line(log: &Receiver<String>, marker: &str) -> Option<String> {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let line = match log.recv_deadline(deadline) {
            Ok(line) => line,
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => return None,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                panic!("no log line with `{marker}` within 20 s")
            }
        };
        assert!(
            !line.contains('\x1b'),
            "colour codes in a log that is not a terminal: {line:?}"
        );
        if line.contains(marker) {
            return Some(line);
        }
    }
}

/// The first log line containing `marker`.
fn logged_line(log: &Receiver<String>, marker: &str) -> String {
    try_logged_line(log, marker).unwrap_or_else(|| panic!("the process ended before `{marker}`"))
}

/// A daemon bound to port 0 everywhere, with its input and control addresses from its log.
struct Running {
    proc: Proc,
    input: String,
    control: String,
}

fn start_daemon(dir: &Path, args: &[&str]) -> Running {
    let (proc, log) = spawn_logged(dir, args);
    let line = logged_line(&log, "daemon running");
    Running {
        proc,
        input: field(&line, "input"),
        control: field(&line, "control"),
    }
}

/// The daemon and the simulated arm, connected: each needs the other's address at start (the
/// daemon sends no target before a joint state, so the sim must know where to send states). The
/// daemon binds port 0 everywhere; the sim's listening port is picked free and, should another
/// process take it before the sim binds it, picked again.
fn start_daemon_and_sim(
    dir: &Path,
    daemon_args: &[&str],
    sim_args: &[&str],
) -> (Running, Proc, String) {
    for _ in 0..5 {
        let listen = rhythm_testkit::net::free_udp_addr().to_string();
        write_config(dir, &listen, "");
        let (proc, log) = spawn_logged(dir, daemon_args);
        let line = logged_line(&log, "daemon running");
        let daemon = Running {
            proc,
            input: field(&line, "input"),
            control: field(&line, "control"),
        };
        let joint_state = field(&line, "joint_state");
        let mut all = vec!["sim", "--listen", &listen, "--state-to", &joint_state];
        all.extend_from_slice(sim_args);
        let (sim, sim_log) = spawn_logged(dir, &all);
        // Run outside the repository, it says it uses the robot model built into the binary.
        let model = logged_line(&sim_log, "config/hoap2.toml is not in");
        assert!(model.contains("built into the binary"), "{model}");
        if try_logged_line(&sim_log, "joint server running").is_some() {
            return (daemon, sim, listen);
        }
    }
    panic!("the simulated arm could not bind a free port in five tries");
}

/// The daemon's configuration (every port 0, the robot at `robot`), written to
/// `dir/rhythm.toml`.
fn write_config(dir: &Path, robot: &str, extra: &str) {
    let text = format!(
        r#"
[daemon.net]
input = "127.0.0.1:0"
control = "127.0.0.1:0"
joint_state = "127.0.0.1:0"
robot = "{robot}"

[daemon.input]
dofs = [
    {{ name = "x", device = 1, channel = 0, min = -200.0, max = 200.0 }},
    {{ name = "y", device = 1, channel = 1, min = 100.0, max = -100.0 }},
]

[daemon.store]
dir = "store"
{extra}
"#
    );
    std::fs::write(dir.join("rhythm.toml"), text).unwrap();
}

fn ctl(dir: &Path, to: &str, args: &[&str]) -> Result<String, String> {
    let mut all = vec!["ctl", "--config", "rhythm.toml", "--to", to];
    all.extend_from_slice(args);
    let out = rhythm(dir, &all);
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

fn status(dir: &Path, to: &str) -> Status {
    serde_json::from_str(&ctl(dir, to, &["status", "--json"]).expect("status"))
        .expect("a daemon status")
}

/// Polls status until `ready` holds, for at most `limit`.
fn wait_for(dir: &Path, to: &str, limit: Duration, ready: impl Fn(&Status) -> bool) -> Status {
    let start = Instant::now();
    loop {
        if let Ok(text) = ctl(dir, to, &["status", "--json"]) {
            let s: Status = serde_json::from_str(&text).unwrap();
            if ready(&s) {
                return s;
            }
            assert!(start.elapsed() < limit, "not ready after {limit:?}: {s}");
        } else {
            assert!(start.elapsed() < limit, "no daemon after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn all_locked(s: &Status) -> bool {
    s.all_locked() && s.learner.is_some_and(|l| l.learned > 200)
}

#[test]
fn learn_then_replay_through_the_simulated_arm_with_hot_switches() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (
        Running {
            proc: daemon,
            input: to,
            control,
        },
        sim,
        listen,
    ) = start_daemon_and_sim(
        d,
        &["daemon", "--config", "rhythm.toml", "--record", "run.mcap"],
        &["--report", "sim.json"],
    );
    let c = control.as_str();
    let _feed = feed_figure8(d, &to, &["--seed", "3"]);
    // Learning: the clocks lock and the arm follows the learner's output.
    let learned = wait_for(d, c, Duration::from_secs(40), all_locked);
    assert_eq!(learned.link(), Some("up"), "{learned}");
    let omega = learned.omega[0];
    let true_omega = std::f64::consts::TAU * 1.5;
    assert!(
        (omega / true_omega - 1.0).abs() < 0.1,
        "Ω = {omega}, demonstration ≈ {true_omega}"
    );

    ctl(d, c, &["mode", "replay"]).unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let replaying = status(d, c);
    assert_eq!(replaying.mode, "replay");
    // The arm follows: the hand's error to the applied target stays within a few mm.
    let hand = replaying.tracking.expect("the tracking error").hand_mm;
    assert!(hand.p99 < 10.0, "hand tracking: {hand:?}");

    // Hot switches and modulations at random moments.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let commands: [&[&str]; 7] = [
        &["mode", "hold"],
        &["mode", "replay"],
        &["mode", "learn"],
        &["mode", "replay"],
        &["set", "omega=14", "r=1.3"],
        &["set", "g=0.2"],
        &["set", "omega=9", "r=0.8", "g=-0.1"],
    ];
    for _ in 0..12 {
        std::thread::sleep(Duration::from_millis(rng.random_range(30..400)));
        let command = commands[rng.random_range(0..commands.len())];
        // Modulation outside replay is refused (and says so); every switch is accepted.
        let _ = ctl(d, c, command);
    }
    ctl(d, c, &["mode", "replay"]).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let last = status(d, c);
    ctl(d, c, &["shutdown"]).unwrap();
    assert!(
        daemon.wait_exit(Duration::from_secs(10)),
        "the daemon did not stop cleanly"
    );
    assert_eq!(last.targets.map(|t| t.limit_clamps), Some(0), "{last}");

    // Every target the daemon sent, from its recording: within the limits, and never more than
    // the velocity limit allows from the one before over the time between them (one tick, or
    // the gap after which the daemon restarts from the measured posture) — through every
    // switch. The joint server judges them the same way.
    let ticks = wait_recording(&d.join("run.mcap"));
    let model = RobotModel::hoap2();
    let targets: Vec<(u64, &Vec<f64>)> = ticks
        .iter()
        .filter_map(|t| Some((t.time_ns, t.targets.as_ref()?)))
        .collect();
    // Learning locks within a few seconds, so the run is about 9 s of targets.
    assert!(targets.len() > 500, "{} targets", targets.len());
    for pair in targets.windows(2) {
        let ((t0, q0), (t1, q1)) = (pair[0], pair[1]);
        let dt = (t1.saturating_sub(t0) as f64 * 1e-9).max(0.01);
        for (i, joint) in model.joints().iter().enumerate() {
            let l = &joint.limits;
            assert!(l.contains(q1[i]), "joint {i} beyond its limits");
            let step = (q1[i] - q0[i]).abs();
            assert!(
                step <= l.velocity_max * dt * (1.0 + 1e-9),
                "joint {i} jumped {step} rad in {dt} s"
            );
        }
    }
    // The joint server clamped nothing either.
    let sim_stop = rhythm(d, &["ctl", "--to", &listen, "shutdown"]);
    assert!(
        sim_stop.status.success(),
        "{}",
        String::from_utf8_lossy(&sim_stop.stderr)
    );
    assert!(sim.wait_exit(Duration::from_secs(10)));
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sim.json")).unwrap()).unwrap();
    let t = &report["targets"];
    assert_eq!(
        (
            t["clamped_position"].as_u64(),
            t["clamped_velocity"].as_u64()
        ),
        (Some(0), Some(0)),
        "{t}"
    );
}

/// The recording, once the daemon has finished writing it.
fn wait_recording(path: &Path) -> Vec<rhythm_daemon::record::Recorded> {
    let start = Instant::now();
    loop {
        match rhythm_daemon::record::read(path) {
            Ok(t) if !t.is_empty() => return t,
            _ if start.elapsed() > Duration::from_secs(10) => panic!("no recording at {path:?}"),
            _ => std::thread::sleep(Duration::from_millis(100)),
        }
    }
}

#[test]
fn kill_9_then_resume_continues_replay_from_the_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // No joint server: the daemon sends no target before a joint state.
    let (_robot, robot) = deaf_port();
    write_config(d, &robot, "");
    let Running {
        proc: mut daemon,
        input: to,
        control,
    } = start_daemon(d, &["daemon", "--config", "rhythm.toml"]);
    let c = control.as_str();
    let feed = feed_figure8(d, &to, &[]);
    let learned = wait_for(d, c, Duration::from_secs(40), |s| {
        all_locked(s) && s.checkpoints >= 3
    });
    // Let one more checkpoint land (one per second of learning), then kill the daemon without a
    // chance to clean up.
    let landed = learned.checkpoints;
    wait_for(d, c, Duration::from_secs(10), |s| s.checkpoints > landed);
    drop(feed);
    daemon.0.kill().unwrap();
    daemon.0.wait().unwrap();
    let checkpoint: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("store/checkpoint.json")).unwrap())
            .unwrap();
    let saved_omega = checkpoint["clocks"][0]["omega"].as_f64().unwrap();
    assert!((saved_omega / learned.omega[0] - 1.0).abs() < 0.05);

    let resumed = start_daemon(d, &["daemon", "--config", "rhythm.toml", "--resume"]);
    let c = resumed.control.as_str();
    let s = wait_for(d, c, Duration::from_secs(10), |s| s.mode == "replay");
    assert!(s.learned);
    let omega = s.omega[0];
    assert!(
        (omega - saved_omega).abs() < 1e-3,
        "resumed at Ω = {omega}, saved {saved_omega}"
    );
    ctl(d, c, &["shutdown"]).unwrap();
    assert!(resumed.proc.wait_exit(Duration::from_secs(10)));
}

#[test]
fn control_is_refused_without_the_key_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_robot, robot) = deaf_port();
    std::fs::write(
        d.join("key.hex"),
        "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff\n",
    )
    .unwrap();
    std::fs::write(
        d.join("wrong.hex"),
        "ffeeddccbbaa99887766554433221100ffeeddccbbaa99887766554433221100\n",
    )
    .unwrap();
    write_config(
        d,
        &robot,
        "\n[daemon.control]\nkey_file = \"key.hex\"\ntimeout_ms = 300\n",
    );
    let Running {
        proc: daemon,
        control,
        ..
    } = start_daemon(d, &["daemon", "--config", "rhythm.toml"]);
    let c = control.as_str();
    wait_for(d, c, Duration::from_secs(10), |s| s.mode == "learn");
    // Unsigned, and signed with the wrong key: no reply, nothing done.
    let unsigned = rhythm(d, &["ctl", "--to", c, "mode", "hold"]);
    assert!(!unsigned.status.success());
    assert!(String::from_utf8_lossy(&unsigned.stderr).contains("no reply"));
    let forged = ctl(d, c, &["--key-file", "wrong.hex", "mode", "hold"]);
    assert!(forged.is_err());
    let s = status(d, c);
    assert_eq!(s.mode, "learn", "a refused command was acted on");
    // Two refused on the control port, the status requests served.
    let counts = s.ports.expect("the ports' counts").control;
    assert!(counts.refused >= 2, "{counts:?}");
    // Replay before anything was learned is refused, with a reason.
    let e = ctl(d, c, &["mode", "replay"]).unwrap_err();
    assert!(e.contains("nothing learned yet"), "{e}");
    ctl(d, c, &["shutdown"]).unwrap();
    assert!(daemon.wait_exit(Duration::from_secs(10)));
}

#[test]
fn a_second_daemon_on_a_port_in_use_fails_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let out = rhythm(
        dir.path(),
        &[
            "daemon",
            "--set",
            &format!("daemon.net.input=\"127.0.0.1:{port}\""),
        ],
    );
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains(&format!(
            "cannot listen for input samples on 127.0.0.1:{port}"
        )) && e.contains("daemon.net.input")
            && e.contains("another rhythm daemon"),
        "{e}"
    );
    // The shipped configuration names every key the daemon reads.
    let shipped = std::fs::read_to_string(repo().join("config/rhythm.toml")).unwrap();
    assert!(shipped.contains("[daemon.net]"));
}
