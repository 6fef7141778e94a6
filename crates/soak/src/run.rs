//! One soak from start to report: the load, the probe, `rhythm sim` and `rhythm daemon` as child
//! processes on loopback with the profile's faults on the robot link, the feeder with them on the
//! input link; a learning phase until every clock has locked, then replay with the seeded
//! schedule of hot switches and modulations to the end; then the last figures, a clean shutdown
//! of every process, and the report.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::status::Status;
use rhythm_learner::LearnerParams;
use rhythm_signals::{HandMotion, HandParams, Shape};
use rhythm_wire::{Command, Mode, Modulation, ReplyCode};
use serde_json::Value;

use crate::child::{Child, Log, Memory};
use crate::feeder::{FeedConfig, Feeder};
use crate::plan::{Action, Expect, Plan};
use crate::probe::{Probe, daemon_timing};
use crate::profile::{Profile, Seeds};
use crate::report::{
    Collected, CommandRecord, Commands, Growth, LearningPhase, Memories, Report, RunInfo,
};
use crate::rig::{self, Control, Ports};
/// A learning phase ends once every clock has stayed locked this long, after at least
/// [`MIN_LEARN`] of learning.
const STEADY: Duration = Duration::from_secs(3);
/// A demonstration of 15 s, as a person would give. The robust default locks (Ω within 2 %) in
/// 5–8 s on the soak's figure-8, but its Ω still settles after that: over 20 seeds its error
/// reached 1.40 % between 8 and 14 s and 0.61 % between 15 and 30 s.
const MIN_LEARN: Duration = Duration::from_secs(15);

/// What to run.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// How long, from the start of the first process to the final figures.
    pub duration: Duration,
    /// The faults of every link.
    pub profile: Profile,
    /// Seed of the schedule, the demonstration and the faults.
    pub seed: u64,
    /// Busy threads of the load process (0: no load).
    pub load_threads: usize,
    /// Directory for the configuration, the store, the logs and the joint server's report.
    pub out: PathBuf,
    /// The `rhythm` binary the processes are started from.
    pub exe: PathBuf,
    /// The daemon's configuration (its addresses, DOF, mapping and store are the soak's).
    pub daemon: DaemonConfig,
    /// The learner's parameters.
    pub learner: LearnerParams,
    /// The demonstration's frequency (Hz).
    pub demo_hz: f64,
    /// Longest wait for the clocks to lock in a learning phase.
    pub lock_timeout: Duration,
    /// Set (by a signal handler) to stop early.
    pub interrupt: Arc<AtomicBool>,
}

/// Why a soak could not be run at all. A soak that starts and then loses a process still
/// reports, with the bound `completed` broken.
#[derive(Debug, thiserror::Error)]
pub enum SoakError {
    /// A file or socket operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The error.
        source: std::io::Error,
    },
    /// `--duration` is shorter than a soak.
    #[error("--duration {0:?}: a soak needs at least 20 s (learning alone takes about 10 s)")]
    TooShort(Duration),
    /// `--frequency` is not one a demonstration can have.
    #[error("--frequency {0}: the demonstration must be 0.2 to 3 Hz")]
    Frequency(f64),
    /// The control key could not be read.
    #[error("control key: {0}")]
    Key(#[from] rhythm_daemon::control::KeyFileError),
    /// The hand motion's parameters are invalid.
    #[error(transparent)]
    Motion(#[from] rhythm_signals::SynthError),
    /// A process exited before the soak began.
    #[error("`rhythm {name}` exited at start ({status}); {}:\n{tail}", log.display())]
    Exited {
        /// The subcommand.
        name: &'static str,
        /// How it exited.
        status: std::process::ExitStatus,
        /// Its log.
        log: PathBuf,
        /// The log's last lines.
        tail: String,
    },
    /// The joint server's states did not reach the daemon.
    #[error("the daemon's robot link did not come up within 15 s; see {}", out.display())]
    LinkDown {
        /// The soak's output directory.
        out: PathBuf,
    },
    /// The timer probe was gone at the end.
    #[error("no probe")]
    NoProbe,
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> SoakError {
    let what = what.into();
    move |source| SoakError::Io { what, source }
}

/// The last lines of a log, for a process that failed to start.
fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(5)..].join("\n")
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The processes of a running soak, stopped in order however the soak ends.
struct Rig {
    load: Option<Child>,
    sim: Option<Child>,
    daemon: Option<Child>,
    feeder: Option<Feeder>,
    probe: Option<Probe>,
}

/// A soak in progress.
struct Soak<'a> {
    opts: &'a SoakOptions,
    control: Control,
    rig: Rig,
    started: Instant,
    end: Instant,
    commands: Commands,
    learning: Vec<LearningPhase>,
    /// The learned Ω and mean g of the latest learning phase: what modulation is relative to.
    reference: (f64, f64),
    mode: Mode,
    problem: Option<String>,
    last_progress: Instant,
}

impl Soak<'_> {
    fn seconds(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn stopped(&mut self) -> bool {
        if self.opts.interrupt.load(Ordering::Relaxed) {
            self.problem.get_or_insert_with(|| "interrupted".to_owned());
            return true;
        }
        for child in [&mut self.rig.daemon, &mut self.rig.sim]
            .into_iter()
            .flatten()
        {
            if let Some(status) = child.exited() {
                let name = child.name();
                self.problem
                    .get_or_insert_with(|| format!("`rhythm {name}` exited early: {status}"));
                return true;
            }
        }
        false
    }

    /// Sleeps until `until` (or the end), in steps, returning false if the run must stop.
    fn wait_until(&mut self, until: Instant) -> bool {
        let until = until.min(self.end);
        while Instant::now() < until {
            if self.stopped() {
                return false;
            }
            self.progress();
            let left = until.saturating_duration_since(Instant::now());
            std::thread::sleep(left.min(Duration::from_millis(100)));
        }
        !self.stopped()
    }

    fn progress(&mut self) {
        if self.last_progress.elapsed() < Duration::from_secs(30) {
            return;
        }
        self.last_progress = Instant::now();
        if let Some(s) = self.control.status() {
            eprintln!(
                "soak: {:>5.0} s  mode {}  ticks {}  missed {}  cpu_us p99.9 {}  late_us p99 {}  link {}",
                self.seconds(),
                s.mode,
                s.timing.ticks,
                s.timing.missed,
                s.timing.cpu_us.p999,
                s.timing.late_us.p99,
                s.link().unwrap_or("?"),
            );
        }
    }

    /// Sends one command of the schedule and checks the answer against the one owed.
    fn command(&mut self, action: Action) {
        let (omega, g) = self.reference;
        let command = match action {
            Action::Modulate { omega_factor, r, g } => Command::Modulate(Modulation {
                omega: Some(omega * omega_factor),
                r: Some(r),
                g: Some(g),
            }),
            Action::Unmodulate => Command::Modulate(Modulation {
                omega: Some(omega),
                r: Some(1.0),
                g: Some(g),
            }),
            Action::Hold => Command::SetMode(Mode::Hold),
            Action::Replay => Command::SetMode(Mode::Replay),
            Action::Learn => Command::SetMode(Mode::Learn),
        };
        let owed = action.expect(self.mode);
        let answer = self.control.ask(self.control.daemon, command);
        let as_owed = matches!(
            (&answer, owed),
            (Some((ReplyCode::Ok, _)), Expect::Ok)
                | (Some((ReplyCode::Rejected, _)), Expect::Rejected)
        );
        let c = &mut self.commands;
        c.sent += 1;
        match (&answer, as_owed) {
            (Some((ReplyCode::Ok, _)), true) => c.ok += 1,
            (_, true) => c.refused += 1,
            (_, false) => c.failed += 1,
        }
        c.log.push(CommandRecord {
            at_s: self.started.elapsed().as_secs_f64(),
            action,
            mode: self.mode.as_str(),
            answer: answer.map_or("no reply".to_owned(), |(code, text)| {
                format!("{code:?}: {text}")
            }),
            as_owed,
        });
        if as_owed {
            self.mode = action.mode_after(self.mode);
        }
    }

    /// Learns until every clock has stayed locked for [`STEADY`] (after [`MIN_LEARN`]) or the
    /// lock timeout; records the phase; returns whether it locked.
    fn learn(&mut self) -> bool {
        let from = Instant::now();
        let timeout = from + self.opts.lock_timeout;
        let demo_omega = std::f64::consts::TAU * self.opts.demo_hz;
        let mut locked_since: Option<Instant> = None;
        let mut last: Option<Status> = None;
        let locked = loop {
            if !self.wait_until(Instant::now() + Duration::from_millis(250)) {
                break false;
            }
            let Some(s) = self.control.status() else {
                continue;
            };
            let now = Instant::now();
            if s.all_locked() {
                locked_since.get_or_insert(now);
            } else {
                locked_since = None;
            }
            last = Some(s);
            if locked_since.is_some_and(|t| now - t >= STEADY) && now - from >= MIN_LEARN {
                break true;
            }
            if now >= timeout || now >= self.end {
                break false;
            }
        };
        let omega = last.as_ref().and_then(|s| s.omega.first().copied());
        let g = last
            .as_ref()
            .map_or(0.0, |s| s.g.iter().sum::<f64>() / s.g.len().max(1) as f64);
        if let (true, Some(w)) = (locked, omega) {
            self.reference = (w, g);
        }
        let start = from.duration_since(self.started).as_secs_f64();
        self.learning.push(LearningPhase {
            from_s: start,
            to_s: self.seconds(),
            locked,
            omega,
            error_pct: omega.map(|w| 100.0 * (w / demo_omega - 1.0)),
        });
        eprintln!(
            "soak: learning phase {} ({:.0}–{:.0} s): {}",
            self.learning.len(),
            start,
            self.seconds(),
            match omega {
                Some(w) if locked => format!(
                    "locked, Ω = {w:.4} rad/s ({:+.3} % off the demonstration's {demo_omega:.4})",
                    100.0 * (w / demo_omega - 1.0)
                ),
                _ => "the clocks did not lock".to_owned(),
            }
        );
        locked
    }

    /// The schedule: replay with switches and modulations at seeded random times, to the end.
    fn replay(&mut self, plan: &mut Plan) {
        self.command(Action::Replay);
        loop {
            let may_learn =
                self.end.saturating_duration_since(Instant::now()) > self.opts.lock_timeout * 2;
            let (gap, action) = plan.next(self.mode, may_learn);
            let at = Instant::now() + gap;
            // Leave a second at the end for the last figures.
            if at + Duration::from_secs(1) >= self.end || !self.wait_until(at) {
                return;
            }
            self.command(action);
            if action == Action::Learn && self.mode == Mode::Learn {
                self.learn();
                self.command(Action::Replay);
            }
        }
    }
}

fn check(opts: &SoakOptions) -> Result<(), SoakError> {
    if opts.duration < Duration::from_secs(20) {
        return Err(SoakError::TooShort(opts.duration));
    }
    if !(opts.demo_hz.is_finite() && (0.2..=3.0).contains(&opts.demo_hz)) {
        return Err(SoakError::Frequency(opts.demo_hz));
    }
    Ok(())
}

fn read_key(config: &DaemonConfig) -> Result<Option<rhythm_wire::ControlKey>, SoakError> {
    if config.control.key_file.as_os_str().is_empty() {
        return Ok(None);
    }
    rhythm_daemon::control::read_key(&config.control.key_file)
        .map(Some)
        .map_err(SoakError::Key)
}

/// Starts the load, the probe, the joint server and the daemon, in that order, so that the
/// probe's window covers the daemon's.
fn start(
    opts: &SoakOptions,
    out: &Path,
    daemon: &DaemonConfig,
    seeds: Seeds,
) -> Result<Rig, SoakError> {
    let mut rig = Rig {
        load: None,
        sim: None,
        daemon: None,
        feeder: None,
        probe: None,
    };
    if opts.load_threads > 0 {
        let args = [
            "soak".to_owned(),
            "--load-worker".to_owned(),
            "--load-threads".to_owned(),
            opts.load_threads.to_string(),
            "--duration".to_owned(),
            (opts.duration.as_secs() + 60).to_string(),
        ];
        let load = Child::spawn(
            "load",
            &opts.exe,
            &args,
            out,
            Log::Fresh(&out.join("load.log")),
        );
        rig.load = Some(load.map_err(io("cannot start the load"))?);
    }
    let timing = daemon_timing(daemon, opts.learner.dt);
    rig.probe = Some(Probe::start(timing).map_err(io("cannot start the timer probe"))?);
    let report = out.join("sim.json");
    let _ = std::fs::remove_file(&report);
    let link = opts.profile.link;
    let faults = [
        "--faults".to_owned(),
        format!(
            "{},pause_ms=0,pause_every_ms=0",
            link.sim_pairs(seeds.targets)
        ),
        "--state-faults".to_owned(),
        link.sim_pairs(seeds.states),
        "--report".to_owned(),
        report.display().to_string(),
    ];
    let sim = rig::start_sim(
        &opts.exe,
        out,
        daemon.net.robot,
        daemon.net.joint_state,
        &faults,
    );
    rig.sim = Some(sim.map_err(io("cannot start `rhythm sim`"))?);
    let d = rig::start_daemon(&opts.exe, out, daemon, &opts.learner, &[]);
    rig.daemon = Some(d.map_err(io("cannot start `rhythm daemon`"))?);
    Ok(rig)
}

/// Waits until the daemon answers and the joint server's states reach it.
fn wait_up(rig: &mut Rig, control: &Control, out: &Path) -> Result<(), SoakError> {
    let up_by = Instant::now() + Duration::from_secs(15);
    loop {
        for (child, log) in [(&mut rig.daemon, "daemon.log"), (&mut rig.sim, "sim.log")] {
            if let Some(c) = child
                && let Some(status) = c.exited()
            {
                let log = out.join(log);
                return Err(SoakError::Exited {
                    name: c.name(),
                    status,
                    tail: tail(&log),
                    log,
                });
            }
        }
        if control.status().is_some_and(|s| s.link_up()) {
            return Ok(());
        }
        if Instant::now() > up_by {
            return Err(SoakError::LinkDown {
                out: out.to_path_buf(),
            });
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Runs a soak and reports it; progress lines go to standard error.
pub fn run(opts: &SoakOptions) -> Result<Report, SoakError> {
    check(opts)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(io(format!("{}: cannot create", opts.out.display())))?;
    let out = opts
        .out
        .canonicalize()
        .map_err(io(format!("{}", opts.out.display())))?;
    let seeds = Seeds::from(opts.seed);
    let ports = Ports::free().map_err(io("cannot find free loopback ports"))?;
    let daemon_config = rig::figure8_daemon(&opts.daemon, ports, out.join("store"));
    let control = Control {
        daemon: daemon_config.net.control,
        sim: daemon_config.net.robot,
        key: read_key(&daemon_config)?,
    };
    let load_start = load_average();
    let started = Instant::now();
    let mut rig = start(opts, &out, &daemon_config, seeds)?;
    wait_up(&mut rig, &control, &out)?;
    let params = HandParams {
        frequency: opts.demo_hz,
        frequency_jitter: 0.0,
        ..HandParams::default()
    };
    let motion = HandMotion::new(Shape::Figure8, params, seeds.motion)?;
    rig.feeder = Some(
        Feeder::start(FeedConfig {
            to: daemon_config.net.input,
            device: 1,
            rate_hz: 100.0,
            motion,
            faults: opts.profile.link.injector(seeds.input),
        })
        .map_err(io("cannot start the feeder"))?,
    );
    let memory_start = (
        rig.daemon.as_ref().and_then(Child::memory),
        rig.sim.as_ref().and_then(Child::memory),
        Memory::own(),
    );
    eprintln!(
        "soak: {} s, faults `{}`, seed {}, load {} thread(s); daemon pid {}, sim pid {}; in {}",
        opts.duration.as_secs(),
        opts.profile.name,
        opts.seed,
        opts.load_threads,
        rig.daemon.as_ref().map_or(0, Child::pid),
        rig.sim.as_ref().map_or(0, Child::pid),
        out.display()
    );
    let mut soak = Soak {
        opts,
        control,
        rig,
        started,
        end: started + opts.duration,
        commands: Commands::default(),
        learning: Vec::new(),
        reference: (std::f64::consts::TAU * opts.demo_hz, 0.0),
        mode: Mode::Learn,
        problem: None,
        last_progress: Instant::now(),
    };
    let mut plan = Plan::new(seeds.plan);
    if soak.learn() {
        soak.replay(&mut plan);
    } else {
        soak.problem
            .get_or_insert_with(|| "the first learning phase did not lock".to_owned());
        let end = soak.end;
        soak.wait_until(end);
    }
    finish(soak, memory_start, seeds, load_start)
}

/// The last figures, a clean stop of every process, and the report.
fn finish(
    mut soak: Soak<'_>,
    memory_start: (Option<Memory>, Option<Memory>, Option<Memory>),
    seeds: Seeds,
    load_start: Option<f64>,
) -> Result<Report, SoakError> {
    let opts = soak.opts;
    let alive = !soak.stopped() || soak.problem.as_deref() == Some("interrupted");
    let status = (0..3).find_map(|_| soak.control.status());
    let ran_s = soak.seconds();
    let probe = soak
        .rig
        .probe
        .take()
        .map(Probe::stop)
        .ok_or(SoakError::NoProbe)?;
    let memory_end = (
        soak.rig.daemon.as_ref().and_then(Child::memory),
        soak.rig.sim.as_ref().and_then(Child::memory),
        Memory::own(),
    );
    let feed = match soak.rig.feeder.take().map(Feeder::stop) {
        Some(Ok(counts)) => counts,
        Some(Err(e)) => {
            soak.problem
                .get_or_insert_with(|| format!("the feeder failed: {e}"));
            Default::default()
        }
        None => Default::default(),
    };
    let mut clean = alive && status.is_some();
    if let Some(mut daemon) = soak.rig.daemon.take() {
        let answered = soak.control.ask(soak.control.daemon, Command::Shutdown);
        match daemon.wait_exit(Duration::from_secs(15)) {
            Some(s) if s.success() && answered.is_some() => {}
            other => {
                clean = false;
                soak.problem.get_or_insert_with(|| {
                    format!("the daemon did not stop cleanly on Shutdown: {other:?}")
                });
            }
        }
    }
    if let Some(mut sim) = soak.rig.sim.take() {
        let _ = soak.control.ask(soak.control.sim, Command::Shutdown);
        if !sim
            .wait_exit(Duration::from_secs(15))
            .is_some_and(|s| s.success())
        {
            clean = false;
            soak.problem
                .get_or_insert_with(|| "the joint server did not stop cleanly".to_owned());
        }
    }
    drop(soak.rig.load.take());
    let sim = std::fs::read_to_string(opts.out.join("sim.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    let interrupted = opts.interrupt.load(Ordering::Relaxed);
    let completed = clean && !interrupted && soak.problem.is_none() && !sim.is_null();
    let run = RunInfo {
        duration_s: opts.duration.as_secs_f64(),
        ran_s,
        profile: opts.profile,
        seed: opts.seed,
        seeds,
        load_threads: opts.load_threads,
        cpus: crate::load::cores(),
        load_average: [load_start, load_average()],
        demo_hz: opts.demo_hz,
        demo_omega: std::f64::consts::TAU * opts.demo_hz,
        interrupted,
        problem: soak.problem.clone(),
    };
    Ok(Report::new(Collected {
        run,
        status,
        sim,
        probe,
        feed,
        learning: soak.learning,
        commands: soak.commands,
        memory: Memories {
            daemon: Growth::between(memory_start.0, memory_end.0),
            sim: Growth::between(memory_start.1, memory_end.1),
            soak: Growth::between(memory_start.2, memory_end.2),
        },
        completed,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_short_a_soak_or_a_strange_demonstration_is_refused() {
        let opts = SoakOptions {
            duration: Duration::from_secs(10),
            profile: Profile::named("none").unwrap(),
            seed: 0,
            load_threads: 0,
            out: PathBuf::from("/nonexistent"),
            exe: PathBuf::from("/nonexistent"),
            daemon: DaemonConfig::default(),
            learner: LearnerParams::default(),
            demo_hz: 1.0,
            lock_timeout: Duration::from_secs(30),
            interrupt: Arc::default(),
        };
        let e = run(&opts).unwrap_err().to_string();
        assert!(e.contains("at least 20 s"), "{e}");
        let e = run(&SoakOptions {
            duration: Duration::from_secs(60),
            demo_hz: 9.0,
            ..opts
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("0.2 to 3 Hz"), "{e}");
    }
}
