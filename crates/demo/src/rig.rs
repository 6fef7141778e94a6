//! The in-process rig: the simulated arms and the daemon started as threads with every port on
//! loopback, the synthetic feeder thread, the control client, and the timed phases a
//! demonstration runs on them; everything started is stopped in order however the run ends.

use anyhow::{Context, Result, anyhow, bail};
use rhythm_daemon::config::{ArmName, DofSource, Space};
use rhythm_daemon::daemon::{Addrs, DaemonHandle, Summary};
use rhythm_daemon::record::Recorded;
use rhythm_daemon::status::Status;
use rhythm_daemon::{Daemon, DaemonConfig, TickRecord, client};
use rhythm_feed::clock::MonotonicClock;
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::{SendConfig, SenderThread};
use rhythm_learner::LearnerParams;
use rhythm_robot::RobotModel;
use rhythm_signals::Synth;
use rhythm_sim::{Runtime, SimConfig};
use rhythm_wire::{Command, ControlKey, Mode, Modulation, Name, ReplyCode};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// The learner counts as settled when every clock has stayed locked for [`STEADY_S`], after at
/// least [`MIN_LEARN_S`] of learning. (Ω itself wanders with the demonstration's tempo.)
pub const STEADY_S: f64 = 3.0;
/// See [`STEADY_S`].
pub const MIN_LEARN_S: f64 = 5.0;
/// The first second and a half of a phase is its transition.
pub const TRANSITION_S: f64 = 1.5;
/// The rate the synthetic feeder samples at, Hz.
pub const FEED_HZ: f64 = 100.0;

/// What a demonstration runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The seed of the demonstration's jitter and noise.
    pub seed: u64,
    /// Longest wait for the learner to settle, s.
    pub lock_timeout_s: f64,
    /// Seconds of each phase after learning.
    pub phase_s: f64,
}

/// The wall clock in ns since the Unix epoch: the recorded ticks' `time_ns`.
pub fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// What a rig runs: the daemon's configuration (its addresses and store are set by [`start`]),
/// the learner's, the arm, where the store and the recording go.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The daemon's configuration: input DOF, mapping, loop, control key, robot model.
    pub daemon: DaemonConfig,
    /// The learner's parameters.
    pub learner: LearnerParams,
    /// The arm (the daemon's `robot.model`).
    pub model: RobotModel,
    /// The daemon's store directory (primitives, checkpoint).
    pub store: PathBuf,
    /// The recording (MCAP), if any.
    pub recording: Option<PathBuf>,
}

impl Setup {
    /// The recording `scenario` is measured from: an error if none is set.
    pub fn recording(&self, scenario: &str) -> Result<PathBuf> {
        self.recording.clone().ok_or_else(|| {
            anyhow!("the {scenario} scenario is measured from its recording: none is set")
        })
    }
}

/// Sets `daemon`'s input to 2 DOF from device 1's channels 0 and 1, with ranges learned from the
/// demonstration, in task space on the right hand: the mouse-like figure-8 of `rhythm demo` and
/// the page of `rhythm web`.
pub fn hand_dofs(daemon: &mut DaemonConfig) {
    daemon.input.dofs = ["x", "y"]
        .iter()
        .zip(0..)
        .map(|(name, channel)| DofSource {
            name: (*name).to_owned(),
            device: 1,
            channel,
            min: None,
            max: None,
        })
        .collect();
    daemon.mapping.space = Space::Task;
    daemon.mapping.arm = ArmName::Right;
}

/// Everything a run started, stopped in order however the run ends.
pub struct Rig {
    daemon: Option<DaemonHandle>,
    sim_stop: Arc<AtomicBool>,
    sim: Option<JoinHandle<Result<rhythm_sim::Report, rhythm_sim::RuntimeError>>>,
    feed_stop: Arc<AtomicBool>,
    feed: Option<JoinHandle<Result<u64>>>,
}

/// What a run left when its rig stopped: the last status, the daemon's summary, the joint
/// server's report and the recorded ticks.
pub struct Finished {
    /// The daemon's status just before it stopped.
    pub last: Status,
    /// The daemon's summary (checkpoints, the recording).
    pub summary: Summary,
    /// The joint server's report, if it stopped cleanly.
    pub simulator: Option<rhythm_sim::Report>,
    /// The recording's ticks.
    pub ticks: Vec<Recorded>,
}

impl Rig {
    /// Whether the daemon still runs (it stops on SIGINT, SIGTERM or `rhythm ctl shutdown`).
    pub fn running(&self) -> bool {
        self.daemon.as_ref().is_some_and(|d| !d.is_finished())
    }

    /// Feeds `synth` to `input` at [`FEED_HZ`] from device 1 on a thread, until the rig stops.
    pub fn feed(&mut self, input: SocketAddr, synth: Synth) {
        let stop = self.feed_stop.clone();
        self.feed = Some(std::thread::spawn(move || -> Result<u64> {
            let (queue, feeder) =
                SenderThread::start(&SendConfig::new(input, Overflow::DropOldest))?;
            {
                let mut out = Outlet::new(1, &queue, feeder.counters(), &stop);
                rhythm_feed::source::synth::run_synth(
                    &synth,
                    FEED_HZ,
                    None,
                    &mut out,
                    &MonotonicClock::new(),
                )?;
            }
            drop(queue);
            Ok(feeder.finish().sent)
        }));
    }

    /// Stops the feeder, the daemon and the joint server, in that order: the daemon's summary
    /// and the joint server's report, for those that stopped cleanly.
    pub fn stop(&mut self) -> (Option<Summary>, Option<rhythm_sim::Report>) {
        self.feed_stop.store(true, Ordering::SeqCst);
        if let Some(f) = self.feed.take() {
            let _ = f.join();
        }
        let summary = self.daemon.take().and_then(|d| {
            d.shutdown();
            d.join().ok()
        });
        self.sim_stop.store(true, Ordering::SeqCst);
        let report = self
            .sim
            .take()
            .and_then(|s| s.join().ok())
            .and_then(|r| r.ok());
        (summary, report)
    }

    /// Saves what was learned as `name`, takes the last status, stops the rig and reads the
    /// recording back.
    pub fn finish(&mut self, control: &Control, name: &str, recording: &Path) -> Result<Finished> {
        control.send(Command::Save(Name::new(name).map_err(|e| anyhow!("{e}"))?))?;
        let last = control.status()?;
        let (summary, simulator) = self.stop();
        let summary = summary.ok_or_else(|| anyhow!("the daemon did not stop cleanly"))?;
        let ticks = rhythm_daemon::record::read(recording)?;
        Ok(Finished {
            last,
            summary,
            simulator,
            ticks,
        })
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The simulated arms and the daemon, running in this process over loopback UDP.
pub struct Started {
    /// What to stop.
    pub rig: Rig,
    /// The daemon's ports.
    pub addrs: Addrs,
    /// The joint server's.
    pub sim_addr: SocketAddr,
    /// The daemon's control client (with its key, if configured).
    pub control: Control,
    /// The arm.
    pub model: RobotModel,
    /// The daemon's live tick records, when asked for.
    pub tap: Option<crossbeam_channel::Receiver<TickRecord>>,
}

/// Starts the simulated arms (`sim`) and the daemon of `setup` in this process: every port on
/// loopback (port 0), the joint server's states to the daemon and its targets back; `tap` asks
/// for the daemon's tick records.
pub fn start(setup: Setup, sim: SimConfig, tap: bool) -> Result<Started> {
    let Setup {
        mut daemon,
        learner,
        model,
        store,
        recording,
    } = setup;
    let loopback = SocketAddr::from(([127, 0, 0, 1], 0));
    daemon.net.input = loopback;
    daemon.net.control = loopback;
    daemon.net.joint_state = loopback;
    daemon.store.dir = store;
    let key = if daemon.control.key_file.as_os_str().is_empty() {
        None
    } else {
        Some(rhythm_daemon::control::read_key(&daemon.control.key_file).map_err(|e| anyhow!(e))?)
    };
    let options = rhythm_daemon::Options {
        resume: false,
        record: recording,
        handle_signals: true,
    };
    let mut daemon = Daemon::bind(&daemon, &learner, options)?;
    let tap = tap.then(|| daemon.watch(256));
    let addrs = daemon.addrs();
    let mut sim_config = sim;
    sim_config.network.listen = loopback;
    sim_config.network.peer = loopback;
    sim_config.network.state_to = addrs.joint_state.to_string();
    let sim = Runtime::bind(&model, &sim_config)?;
    let sim_addr = sim.local_addr()?;
    daemon.set_robot(sim_addr);
    let mut rig = Rig {
        daemon: None,
        sim_stop: Arc::new(AtomicBool::new(false)),
        sim: None,
        feed_stop: Arc::new(AtomicBool::new(false)),
        feed: None,
    };
    rig.sim = Some(sim.spawn(rig.sim_stop.clone())?);
    rig.daemon = Some(daemon.spawn()?);
    Ok(Started {
        rig,
        control: Control {
            to: addrs.control,
            key,
        },
        addrs,
        sim_addr,
        model,
        tap,
    })
}

/// Commands to the daemon as `rhythm ctl` gives them, signed with its key if it has one.
#[derive(Debug, Clone)]
pub struct Control {
    /// The daemon's control address.
    pub to: SocketAddr,
    /// Its key.
    pub key: Option<ControlKey>,
}

impl Control {
    /// Sends `command` and waits for the reply's text; an error unless the daemon answered Ok.
    pub fn send(&self, command: Command) -> Result<String> {
        let reply = client::request(self.to, self.key.as_ref(), command, Duration::from_secs(2))?;
        if reply.code != ReplyCode::Ok {
            bail!(
                "the daemon refused {command:?}: {:?} {}",
                reply.code,
                reply.text.as_str()
            );
        }
        Ok(reply.text.as_str().to_owned())
    }

    /// The daemon's status.
    pub fn status(&self) -> Result<Status> {
        let text = self.send(Command::Status)?;
        serde_json::from_str(&text).context("the daemon's status does not read")
    }

    /// Waits until every clock has locked and stayed so for [`STEADY_S`] (after at least
    /// `min_s`) and, with `usable`, what was learned is usable (its verdict), or `timeout_s`:
    /// the first lock and the settling time, s since `since`.
    pub fn settle(
        &self,
        since: Instant,
        min_s: f64,
        timeout_s: f64,
        usable: bool,
    ) -> Result<Settled> {
        let mut lock_s = None;
        let mut locked_since: Option<f64> = None;
        loop {
            std::thread::sleep(Duration::from_millis(250));
            let t = since.elapsed().as_secs_f64();
            let s = self.status()?;
            if s.all_locked() {
                lock_s.get_or_insert(t);
                locked_since.get_or_insert(t);
            } else {
                locked_since = None;
            }
            let steady = locked_since.is_some_and(|l| t - l >= STEADY_S) && t >= min_s;
            if steady && (!usable || s.verdict == "usable") {
                return Ok(Settled {
                    lock_s,
                    settled_s: Some(t),
                });
            }
            if t > timeout_s {
                return Ok(Settled {
                    lock_s,
                    settled_s: None,
                });
            }
        }
    }
}

/// The first two phases of a scenario's replay.
#[derive(Debug, Clone)]
pub struct Doubled {
    /// The daemon's status as the replay began.
    pub replaying: Status,
    /// Ω of clock 0 then, rad/s (NaN without a clock).
    pub omega0: f64,
    /// The replay as learned.
    pub replay: Window,
    /// The replay at Ω ×2.
    pub fast: Window,
}

impl Control {
    /// Switches to replay and holds it for `phase_s`, then doubles Ω and holds that as long.
    pub fn replay_and_double(&self, phase_s: f64) -> Result<Doubled> {
        self.send(Command::SetMode(Mode::Replay))?;
        let replaying = self.status()?;
        let omega0 = replaying.omega.first().copied().unwrap_or(f64::NAN);
        let replay = Window::hold("replay", phase_s);
        self.send(Command::Modulate(Modulation {
            omega: Some(2.0 * omega0),
            ..Modulation::default()
        }))?;
        let fast = Window::hold("Ω ×2", phase_s);
        Ok(Doubled {
            replaying,
            omega0,
            replay,
            fast,
        })
    }
}

/// When the learner locked and settled, s since it began.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// Every clock locked for the first time.
    pub lock_s: Option<f64>,
    /// Settled (see [`Control::settle`]); `None` if not within the timeout.
    pub settled_s: Option<f64>,
}

/// One timed phase of a run (wall clock, ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// What the phase ran.
    pub name: &'static str,
    /// Its start.
    pub from_ns: u64,
    /// Its end.
    pub to_ns: u64,
}

impl Window {
    /// Runs `phase_s` seconds of the current mode and returns its window.
    pub fn hold(name: &'static str, phase_s: f64) -> Window {
        let from_ns = wall_ns();
        std::thread::sleep(Duration::from_secs_f64(phase_s));
        Window {
            name,
            from_ns,
            to_ns: wall_ns(),
        }
    }

    /// The window after its transition ([`TRANSITION_S`]).
    pub fn steady(&self) -> (u64, u64) {
        (self.from_ns + (TRANSITION_S * 1e9) as u64, self.to_ns)
    }
}
