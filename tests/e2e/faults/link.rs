//! The robot link lost and restored: cut for a second between the daemon and the joint server,
//! and the daemon killed with SIGKILL and resumed from its checkpoint, while the arm replays. In
//! both the daemon notices, restarts its targets from the measured posture (no jump: every target
//! it recorded is within one velocity step of the last, or of the measured joints after a gap),
//! and nothing is clamped at a limit, by the daemon or the joint server.
//!
//! That a resumed daemon replays the checkpoint's primitive (Ω as saved) without an arm is
//! `daemon::kill_9_then_resume_continues_replay_from_the_checkpoint`; here the arm is attached.

use super::{Run, no_jump, port, recording, sim_clamps};
use rhythm_daemon::status::Status;
use rhythm_soak::rig::loopback;
use rhythm_wire::{Command, Mode, ReplyCode};
use serde_json::Value;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A UDP relay between the daemon and the joint server that can be cut: targets from the
/// daemon's side go on to the joint server, states from the joint server back to the daemon.
struct Relay {
    cut: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    dropped: Arc<AtomicU64>,
    threads: Vec<JoinHandle<()>>,
}

impl Relay {
    /// Relays between `daemon_side` (bound; the daemon sends its targets here) and a new socket
    /// that the joint server at `sim` sees as its peer; returns the relay and that socket's
    /// address (the joint server's `--state-to`).
    fn start(daemon_side: UdpSocket, daemon: SocketAddr, sim: SocketAddr) -> (Relay, SocketAddr) {
        let sim_side = UdpSocket::bind("127.0.0.1:0").unwrap();
        let sim_side_addr = sim_side.local_addr().unwrap();
        let cut = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let dropped = Arc::new(AtomicU64::new(0));
        let forward = |from: UdpSocket, to: UdpSocket, dest: SocketAddr| {
            let (cut, stop, dropped) = (cut.clone(), Arc::clone(&stop), dropped.clone());
            from.set_read_timeout(Some(Duration::from_millis(50)))
                .unwrap();
            std::thread::spawn(move || {
                let mut buf = [0u8; 2048];
                while !stop.load(Ordering::Relaxed) {
                    let Ok(n) = from.recv(&mut buf) else { continue };
                    if cut.load(Ordering::Relaxed) {
                        dropped.fetch_add(1, Ordering::Relaxed);
                    } else {
                        let _ = to.send_to(&buf[..n], dest);
                    }
                }
            })
        };
        let threads = vec![
            forward(
                daemon_side.try_clone().unwrap(),
                sim_side.try_clone().unwrap(),
                sim,
            ),
            forward(sim_side, daemon_side, daemon),
        ];
        let relay = Relay {
            cut,
            stop: Arc::clone(&stop),
            dropped,
            threads,
        };
        (relay, sim_side_addr)
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn watchdog(status: &Status) -> bool {
    status
        .robot
        .as_ref()
        .is_some_and(|r| r.faults.iter().any(|n| n == "WATCHDOG"))
}

fn resyncs(status: &Status) -> u64 {
    status.targets.expect("the status has its targets").resyncs
}

fn limit_clamps(status: &Status) -> u64 {
    status
        .targets
        .expect("the status has its targets")
        .limit_clamps
}

/// After a fault of the robot link: the joint server latched WATCHDOG and the daemon restarted
/// its targets from the measured posture; `ResetFault` (at the joint server, or `via_daemon`
/// through the daemon, which forwards it and says in every reply meanwhile that the robot is
/// faulted) lets the arm follow again, and nothing anywhere was clamped at a limit.
fn recovers(run: &Run, resyncs_before: u64, via_daemon: bool) {
    let back = run.wait(Duration::from_secs(5), "the link back, faulted", |s| {
        s.link_up() && watchdog(s)
    });
    assert!(resyncs(&back) > resyncs_before, "{back:?}");
    assert_eq!(back.mode, "replay");
    // While faulted the joint server ignores the targets, which hold the measured posture.
    let faulted = run.sim_status();
    assert!(faulted["targets"]["ignored_faulted"].as_u64().unwrap() > 0);
    if via_daemon {
        let (code, text) = run
            .control
            .ask(run.control.daemon, Command::SetMode(Mode::Replay))
            .expect("an answer");
        assert_eq!(code, ReplyCode::Ok);
        assert!(
            text.contains("WATCHDOG") && text.contains("rhythm ctl reset-fault"),
            "{text}"
        );
        let (code, text) = run
            .control
            .ask(run.control.daemon, Command::ResetFault)
            .expect("an answer");
        assert!(
            code == ReplyCode::Ok && text.contains("robot: cleared") && text.contains("WATCHDOG"),
            "{code:?} {text}"
        );
    } else {
        let reset = run.control.ask(run.control.sim, Command::ResetFault);
        assert!(matches!(reset, Some((ReplyCode::Ok, _))));
    }
    run.wait(Duration::from_secs(5), "the fault reset", |s| !watchdog(s));
    std::thread::sleep(Duration::from_secs(1));
    let following = run.sim_status();
    assert_eq!(following["phase"], "following", "{following}");
    assert!(
        following["targets"]["applied"].as_u64() > faulted["targets"]["applied"].as_u64(),
        "the arm follows again: {following}"
    );
    assert_eq!(sim_clamps(&following), 0, "{following}");
    let last = run.control.status().unwrap();
    assert_eq!(limit_clamps(&last), 0, "{last:?}");
}

#[test]
fn the_robot_link_cut_for_a_second_and_restored() {
    let mut run = Run::new(|_| {});
    let daemon_side = UdpSocket::bind(loopback(run.ports.robot)).unwrap();
    let sim_addr = loopback(rhythm_soak::rig::free_ports::<1>().unwrap()[0]);
    let (relay, relay_addr) = Relay::start(daemon_side, run.config.net.joint_state, sim_addr);
    run.start_sim_at(sim_addr, relay_addr);
    run.start_daemon(&["--record", "run.mcap"]);
    let feeder = run.feed();
    let learned = run.learned();
    run.replay_slowly(&learned);
    std::thread::sleep(Duration::from_secs(2));
    let before = run.control.status().unwrap();

    let cut = Instant::now();
    relay.cut.store(true, Ordering::Relaxed);
    let lost = run.wait(Duration::from_secs(2), "the link lost", |s| {
        s.link() == Some("lost")
    });
    std::thread::sleep(Duration::from_secs(1).saturating_sub(cut.elapsed()));
    let still = run.control.status().unwrap();
    relay.cut.store(false, Ordering::Relaxed);
    assert_eq!(still.link(), Some("lost"), "{still:?}");
    // The loop goes on while the link is lost: it keeps shaping targets (within the limits,
    // from the last one sent) for an arm that may come back, and the cut link drops them.
    let ticks = |s: &Status| s.timing.ticks;
    let sent = |s: &Status| port(s, "joint_state").tx;
    assert!(
        sent(&still) - sent(&lost) + 2 >= ticks(&still) - ticks(&lost),
        "lost: {lost:?}; still: {still:?}"
    );
    assert!(relay.dropped.load(Ordering::Relaxed) > 50);
    assert_eq!(limit_clamps(&still), 0, "{still:?}");

    recovers(&run, resyncs(&before), false);
    drop(feeder);
    run.shutdown();
    // The targets stopped while the link was lost and restarted from where the arm stood.
    let restarts = no_jump(&recording(&run, "run.mcap"));
    assert!(restarts >= 2, "{restarts} restarts of the targets");
}

#[test]
fn the_daemon_killed_and_resumed_drives_the_arm_on_from_where_it_stands() {
    let mut run = Run::new(|_| {});
    run.start_sim();
    run.start_daemon(&[]);
    let feeder = run.feed();
    let learned = run.learned();
    run.replay_slowly(&learned);
    // The switch to replay wrote a checkpoint.
    run.wait(Duration::from_secs(5), "a checkpoint", |s| {
        s.checkpoints > learned.checkpoints
    });
    std::thread::sleep(Duration::from_secs(1));
    drop(feeder);
    run.daemon.as_mut().unwrap().kill();
    let text = std::fs::read_to_string(run.path().join("store/checkpoint.json")).unwrap();
    let checkpoint: Value = serde_json::from_str(&text).unwrap();
    let saved = checkpoint["clocks"][0]["omega"].as_f64().unwrap();
    // The arm, without targets, holds and then latches WATCHDOG.
    std::thread::sleep(Duration::from_secs(1));

    run.start_daemon(&["--resume", "--record", "resumed.mcap"]);
    let resumed = run.wait(Duration::from_secs(10), "the resumed replay", |s| {
        s.mode == "replay" && s.link_up()
    });
    let omega = resumed.omega[0];
    assert!(
        (omega - saved).abs() < 1e-3,
        "resumed at Ω {omega}, saved {saved}"
    );
    run.slow_down(omega);
    recovers(&run, 0, true);
    // At start the resumed daemon found the robot faulted, and said so and how to clear it.
    let log = std::fs::read_to_string(run.path().join("daemon.log")).unwrap();
    assert!(
        log.contains("robot link up: the robot reports a latched fault")
            && log.contains("WATCHDOG"),
        "{log}"
    );
    run.shutdown();
    // The resumed daemon's first target was one step from the arm's posture, and none jumped.
    let ticks = recording(&run, "resumed.mcap");
    assert!(
        ticks
            .iter()
            .any(|t| t.targets.is_some() && t.mode == "replay")
    );
    assert!(no_jump(&ticks) >= 1);
}
