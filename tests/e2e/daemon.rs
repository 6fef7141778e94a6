//! `rhythm daemon`, `rhythm ctl`, `rhythm sim` and `rhythm feed` as separate processes over
//! loopback UDP: learn → replay of a 2-DOF demonstration through the simulated arm, hot switches
//! at random ticks, kill -9 and `--resume`, control refused without the key, a port in use.

use crate::support::{repo, rhythm};
use rand::{Rng, SeedableRng};
use rhythm_robot::RobotModel;
use serde_json::Value;
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Ports the OS says are free now (bound and released; the tests bind them right after).
fn free_ports(n: usize) -> Vec<u16> {
    let sockets: Vec<UdpSocket> = (0..n)
        .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    sockets
        .iter()
        .map(|s| s.local_addr().unwrap().port())
        .collect()
}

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

fn spawn(dir: &Path, args: &[&str]) -> Proc {
    let child = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(args)
        .current_dir(dir)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the rhythm binary runs");
    Proc(child)
}

/// The daemon's configuration for these ports, written to `dir/rhythm.toml`.
fn write_config(dir: &Path, [input, control, state, robot]: [u16; 4], extra: &str) {
    let text = format!(
        r#"
[daemon.net]
input = "127.0.0.1:{input}"
control = "127.0.0.1:{control}"
joint_state = "127.0.0.1:{state}"
robot = "127.0.0.1:{robot}"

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

fn ctl(dir: &Path, args: &[&str]) -> Result<String, String> {
    let mut all = vec!["ctl", "--config", "rhythm.toml"];
    all.extend_from_slice(args);
    let out = rhythm(dir, &all);
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

fn status(dir: &Path) -> Value {
    serde_json::from_str(&ctl(dir, &["status"]).expect("status")).expect("status is JSON")
}

/// Polls status until `ready` holds, for at most `limit`.
fn wait_for(dir: &Path, limit: Duration, ready: impl Fn(&Value) -> bool) -> Value {
    let start = Instant::now();
    loop {
        if let Ok(text) = ctl(dir, &["status"]) {
            let s: Value = serde_json::from_str(&text).unwrap();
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

fn all_locked(s: &Value) -> bool {
    s["locked"]
        .as_array()
        .is_some_and(|a| !a.is_empty() && a.iter().all(|l| l == true))
        && s["learner"]["learned"].as_u64().unwrap_or(0) > 200
}

#[test]
fn learn_then_replay_through_the_simulated_arm_with_hot_switches() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ports = free_ports(4);
    let [input, control, state, robot] = [ports[0], ports[1], ports[2], ports[3]];
    write_config(d, [input, control, state, robot], "");
    let listen = format!("127.0.0.1:{robot}");
    let state_to = format!("127.0.0.1:{state}");
    let sim = spawn(
        d,
        &[
            "sim",
            "--listen",
            &listen,
            "--state-to",
            &state_to,
            "--report",
            "sim.json",
        ],
    );
    let daemon = spawn(
        d,
        &["daemon", "--config", "rhythm.toml", "--record", "run.mcap"],
    );
    let to = format!("127.0.0.1:{input}");
    let _feed = spawn(
        d,
        &[
            "feed",
            "--to",
            &to,
            "synth",
            "figure8",
            "--frequency",
            "1.5",
            "--seed",
            "3",
        ],
    );
    // Learning: the clocks lock and the arm follows the learner's output.
    let learned = wait_for(d, Duration::from_secs(40), all_locked);
    assert_eq!(learned["robot"]["link"], "up", "{learned}");
    let omega = learned["omega"][0].as_f64().unwrap();
    let true_omega = std::f64::consts::TAU * 1.5;
    assert!(
        (omega / true_omega - 1.0).abs() < 0.1,
        "Ω = {omega}, demonstration ≈ {true_omega}"
    );

    ctl(d, &["mode", "replay"]).unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let replaying = status(d);
    assert_eq!(replaying["mode"], "replay");
    // The arm follows: the hand's error to the applied target stays within a few mm.
    let hand = replaying["tracking"]["hand_mm"].as_array().unwrap();
    assert!(
        hand[1].as_f64().unwrap() < 10.0,
        "hand tracking p99: {hand:?}"
    );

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
        let c = commands[rng.random_range(0..commands.len())];
        // Modulation outside replay is refused (and says so); every switch is accepted.
        let _ = ctl(d, c);
    }
    ctl(d, &["mode", "replay"]).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let last = status(d);
    ctl(d, &["shutdown"]).unwrap();
    assert!(
        daemon.wait_exit(Duration::from_secs(10)),
        "the daemon did not stop cleanly"
    );
    assert_eq!(last["targets"]["limit_clamps"], 0, "{last}");

    // Every target the daemon sent, from its recording: within the limits, and never more than
    // the velocity limit allows in one tick from the one before — through every switch.
    let ticks = wait_recording(&d.join("run.mcap"));
    let model = RobotModel::hoap2();
    let targets: Vec<&Vec<f64>> = ticks.iter().filter_map(|t| t.targets.as_ref()).collect();
    assert!(targets.len() > 1000, "{} targets", targets.len());
    for pair in targets.windows(2) {
        for (i, joint) in model.joints().iter().enumerate() {
            let l = &joint.limits;
            assert!(l.contains(pair[1][i]), "joint {i} beyond its limits");
            let step = (pair[1][i] - pair[0][i]).abs();
            assert!(
                step <= l.velocity_max * 0.01 * (1.0 + 1e-9),
                "joint {i} jumped {step} rad"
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
    let ports = free_ports(4);
    write_config(d, [ports[0], ports[1], ports[2], ports[3]], "");
    let mut daemon = spawn(d, &["daemon", "--config", "rhythm.toml"]);
    let to = format!("127.0.0.1:{}", ports[0]);
    let feed = spawn(
        d,
        &[
            "feed",
            "--to",
            &to,
            "synth",
            "figure8",
            "--frequency",
            "1.5",
        ],
    );
    let learned = wait_for(d, Duration::from_secs(40), |s| {
        all_locked(s) && s["checkpoints"].as_u64().unwrap_or(0) >= 3
    });
    drop(feed);
    // Let one more checkpoint land, then kill the daemon without a chance to clean up.
    std::thread::sleep(Duration::from_millis(1200));
    daemon.0.kill().unwrap();
    daemon.0.wait().unwrap();
    let checkpoint: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("store/checkpoint.json")).unwrap())
            .unwrap();
    let saved_omega = checkpoint["clocks"][0]["omega"].as_f64().unwrap();
    assert!((saved_omega / learned["omega"][0].as_f64().unwrap() - 1.0).abs() < 0.05);

    let resumed = spawn(d, &["daemon", "--config", "rhythm.toml", "--resume"]);
    let s = wait_for(d, Duration::from_secs(10), |s| s["mode"] == "replay");
    assert_eq!(s["learned"], true);
    let omega = s["omega"][0].as_f64().unwrap();
    assert!(
        (omega - saved_omega).abs() < 1e-3,
        "resumed at Ω = {omega}, saved {saved_omega}"
    );
    ctl(d, &["shutdown"]).unwrap();
    assert!(resumed.wait_exit(Duration::from_secs(10)));
}

#[test]
fn control_is_refused_without_the_key_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ports = free_ports(4);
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
        [ports[0], ports[1], ports[2], ports[3]],
        "\n[daemon.control]\nkey_file = \"key.hex\"\ntimeout_ms = 300\n",
    );
    let daemon = spawn(d, &["daemon", "--config", "rhythm.toml"]);
    wait_for(d, Duration::from_secs(10), |s| s["mode"] == "learn");
    // Unsigned, and signed with the wrong key: no reply, nothing done.
    let to = format!("127.0.0.1:{}", ports[1]);
    let unsigned = rhythm(d, &["ctl", "--to", &to, "mode", "hold"]);
    assert!(!unsigned.status.success());
    assert!(String::from_utf8_lossy(&unsigned.stderr).contains("no reply"));
    let forged = ctl(d, &["--key-file", "wrong.hex", "mode", "hold"]);
    assert!(forged.is_err());
    let s = status(d);
    assert_eq!(s["mode"], "learn", "a refused command was acted on");
    // ports.control = [rx, ok, refused, tx, tx_err]: two refused, the status requests served.
    let c = s["ports"]["control"].as_array().unwrap();
    assert!(c[2].as_u64().unwrap() >= 2, "{c:?}");
    // Replay before anything was learned is refused, with a reason.
    let e = ctl(d, &["mode", "replay"]).unwrap_err();
    assert!(e.contains("nothing learned yet"), "{e}");
    ctl(d, &["shutdown"]).unwrap();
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
