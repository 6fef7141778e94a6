//! Fault tests: `rhythm daemon` and `rhythm sim` as processes on loopback, with the
//! robot link cut, the daemon killed, floods, malformed datagrams, bad values and forged control.
//! No test asserts a wall-clock duration: timing is judged against a bare timer probe of the
//! same run, and everything else by the processes' own counters and the daemon's recording.
//!
//! Covered elsewhere, and not repeated here: kill -9 and `--resume` without an arm
//! (`daemon::kill_9_then_resume_continues_replay_from_the_checkpoint`), unsigned and wrong-key
//! control through `rhythm ctl` (`daemon::control_is_refused_without_the_key_and_counted`), the
//! control gate's classes (`crates/daemon/src/control.rs`), a host pause in the loop's core
//! (`crates/daemon/tests/core/pauses.rs`) and all of it together under load (`rhythm soak`).

mod control;
mod flood;
mod garbage;
mod link;
mod values;

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::record::Recorded;
use rhythm_daemon::status::{PortStatus, Status};
use rhythm_learner::LearnerParams;
use rhythm_robot::RobotModel;
use rhythm_signals::{HandMotion, HandParams, Shape};
use rhythm_sim::FaultProfile;
use rhythm_soak::child::Child;
use rhythm_soak::feeder::{FeedConfig, Feeder};
use rhythm_soak::rig::{self, Control, Ports};
use rhythm_wire::{Command, Modulation};
use serde_json::Value;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The `rhythm` binary under test.
fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_rhythm"))
}

/// How long the clocks may take to lock on a busy 2-core machine.
const LOCK: Duration = Duration::from_secs(60);

/// A daemon and (usually) a joint server of one test, in a temporary directory; both are killed
/// when it is dropped.
struct Run {
    dir: tempfile::TempDir,
    ports: Ports,
    config: DaemonConfig,
    control: Control,
    daemon: Option<Child>,
    sim: Option<Child>,
}

impl Run {
    /// The figure-8 daemon on free ports, with `customize` applied to its configuration.
    fn new(customize: impl FnOnce(&mut DaemonConfig)) -> Run {
        let dir = tempfile::tempdir().unwrap();
        let ports = Ports::free().unwrap();
        let mut config =
            rig::figure8_daemon(&DaemonConfig::default(), ports, dir.path().join("store"));
        config.log.level = "warn".to_owned();
        customize(&mut config);
        let key = (!config.control.key_file.as_os_str().is_empty())
            .then(|| rhythm_daemon::control::read_key(&config.control.key_file).unwrap());
        let control = Control {
            daemon: config.net.control,
            sim: config.net.robot,
            key,
        };
        Run {
            dir,
            ports,
            config,
            control,
            daemon: None,
            sim: None,
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Starts the joint server on the daemon's robot address, its states to the daemon.
    fn start_sim(&mut self) {
        let (listen, to) = (self.config.net.robot, self.config.net.joint_state);
        self.start_sim_at(listen, to);
    }

    /// Starts the joint server on `listen`, its states to `state_to`, and waits until it answers.
    fn start_sim_at(&mut self, listen: SocketAddr, state_to: SocketAddr) {
        let child = rig::start_sim(&exe(), self.path(), listen, state_to, &[]).unwrap();
        self.sim = Some(child);
        self.control.sim = listen;
        let until = std::time::Instant::now() + Duration::from_secs(15);
        while self.control.status_of(listen).is_none() {
            assert!(
                std::time::Instant::now() < until,
                "the joint server does not answer; its log: {}",
                std::fs::read_to_string(self.path().join("sim.log")).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Starts the daemon with `extra` arguments and waits until it answers.
    fn start_daemon(&mut self, extra: &[&str]) {
        let extra: Vec<String> = extra.iter().map(|s| (*s).to_owned()).collect();
        let child = rig::start_daemon(
            &exe(),
            self.path(),
            &self.config,
            &LearnerParams::default(),
            &extra,
        )
        .unwrap();
        self.daemon = Some(child);
        self.wait(Duration::from_secs(15), "the daemon to answer", |_| true);
    }

    /// The daemon's status once `ready` holds; fails the test, naming `what`, after `limit`.
    fn wait(&self, limit: Duration, what: &str, ready: impl Fn(&Status) -> bool) -> Status {
        match self.control.wait_for(limit, ready) {
            Some(s) => s,
            None => panic!(
                "waited {limit:?} for {what}; last status: {:?}; daemon log: {}",
                self.control.status(),
                std::fs::read_to_string(self.path().join("daemon.log")).unwrap_or_default()
            ),
        }
    }

    /// A hand-like figure-8 at 1 Hz into the daemon's input, without faults.
    fn feed(&self) -> Feeder {
        let params = HandParams {
            frequency_jitter: 0.0,
            ..HandParams::default()
        };
        Feeder::start(FeedConfig {
            to: self.config.net.input,
            device: 1,
            rate_hz: 100.0,
            motion: HandMotion::new(Shape::Figure8, params, 3).unwrap(),
            faults: FaultProfile::default(),
        })
        .unwrap()
    }

    /// Waits until every clock has locked and learned for 2 s, with the robot link up.
    fn learned(&self) -> Status {
        self.wait(LOCK, "the clocks to lock", |s| {
            s.all_locked() && s.link_up() && s.learner.is_some_and(|l| l.learned > 200)
        })
    }

    /// Replays the learned movement at half its Ω. A slow arm keeps the tests clear of what a
    /// host pause of 30 ms or more can do to a fast one (`rhythm soak` reports that), so that
    /// each test judges its own fault.
    fn replay_slowly(&self, status: &Status) {
        let omega = status.omega[0];
        assert!(
            self.control
                .daemon_ok(Command::SetMode(rhythm_wire::Mode::Replay))
        );
        self.slow_down(omega);
    }

    /// Modulates the replay to half of `omega`.
    fn slow_down(&self, omega: f64) {
        let slow = Modulation {
            omega: Some(0.5 * omega),
            ..Modulation::default()
        };
        assert!(self.control.daemon_ok(Command::Modulate(slow)));
    }

    /// The joint server's status (its report).
    fn sim_status(&self) -> Value {
        self.control
            .status_of(self.control.sim)
            .expect("the joint server answers")
    }

    /// Stops both processes with `Shutdown`; asserts that they exit cleanly (no panic).
    fn shutdown(&mut self) {
        if let Some(mut d) = self.daemon.take() {
            assert!(self.control.daemon_ok(Command::Shutdown));
            let status = d.wait_exit(Duration::from_secs(15));
            assert!(status.is_some_and(|s| s.success()), "daemon: {status:?}");
        }
        if let Some(mut s) = self.sim.take() {
            let _ = self.control.ask(self.control.sim, Command::Shutdown);
            let status = s.wait_exit(Duration::from_secs(15));
            assert!(status.is_some_and(|s| s.success()), "sim: {status:?}");
        }
    }
}

/// The counts of the daemon's port `name` (`input`, `joint_state` or `control`).
fn port(status: &Status, name: &str) -> PortStatus {
    let p = status.ports.as_ref().expect("the status has its ports");
    match name {
        "input" => p.input,
        "joint_state" => p.joint_state,
        "control" => p.control,
        _ => panic!("no port {name}"),
    }
}

/// Targets the joint server clamped at a limit: beyond a position limit, or a step from the
/// previous target (from the held reference after a gap) beyond a velocity limit — the sender's
/// doing. Targets that the reference could not reach in one period because of when they arrived
/// (a pause of the VM delays a datagram by up to 110 ms here) are counted apart as `slowed`.
fn sim_clamps(report: &Value) -> u64 {
    let t = &report["targets"];
    let count = |k: &str| t[k].as_u64().unwrap();
    count("clamped_position") + count("clamped_velocity")
}

/// Checks every target of a recording: within the joint limits, and within one velocity step
/// of the target before it or, where the daemon restarted its targets (the first after ticks
/// without one, or after a resync), of the joints measured at that tick: the arm never has to
/// jump. Returns how many restarts there were.
fn no_jump(ticks: &[Recorded]) -> usize {
    let model = RobotModel::hoap2();
    let step = |from: &[f64], to: &[f64]| {
        model
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| (to[i] - from[i]).abs() / (j.limits.velocity_max * 0.01))
            .fold(0.0f64, f64::max)
    };
    let mut restarts = 0;
    let mut last: Option<&Vec<f64>> = None;
    for (k, tick) in ticks.iter().enumerate() {
        let Some(targets) = &tick.targets else {
            last = None;
            continue;
        };
        for (i, joint) in model.joints().iter().enumerate() {
            assert!(
                joint.limits.contains(targets[i]),
                "tick {k}: joint {i} beyond its limits"
            );
        }
        // Steps in units of one tick at the velocity limit.
        let from_last = last.map_or(f64::INFINITY, |l| step(l, targets));
        if from_last > 1.0 + 1e-6 {
            let measured = tick.joint_positions.as_ref().expect("a joint state");
            let from_arm = step(measured, targets);
            assert!(
                from_arm <= 1.0 + 1e-6,
                "tick {k}: a target {from_last:.2} steps from the last and {from_arm:.2} from the arm"
            );
            restarts += 1;
        }
        last = Some(targets);
    }
    restarts
}

/// The daemon's recording `name`, read back after a clean shutdown.
fn recording(run: &Run, name: &str) -> Vec<Recorded> {
    rhythm_daemon::record::read(&run.path().join(name)).expect("the recording reads back")
}
