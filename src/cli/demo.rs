//! `rhythm demo`: the whole system in one command. It starts the simulated HOAP-2 arms and the
//! daemon in this process (threads, real UDP on loopback between them), feeds a hand-like,
//! mouse-like figure-8 (2 DOF, task space → the right arm's hand), waits until the learner has
//! locked, switches to replay, modulates Ω ×2, r ×1.5 and g in turn through the control port
//! like `rhythm ctl`, and prints what happened — Ω learned against the true one, the lock time,
//! what the arm did in each phase (measured from the recording), the tracking error, the loop's
//! timing — and where the recording is. It fails (exit status 1) unless the modulations landed
//! at the hand as asked: frequency ×2 ± 2 %, half-width ×1.5 ± 5 %, centre moved ± 3 mm.
//!
//! `--scenario kinesthetic` and `--scenario drumming` are the paper's other demonstrations
//! (Sect. 5.3), in `super::scenario`; every scenario writes `report.json` with `scenario`, `ok`
//! and its `checks` (what, asked, measured, tolerance, ok).
//!
//! The daemon learns each DOF's range from the demonstration (the default, as for any user's
//! feeder in pixels): the figure-8 spans half the arm's workspace rectangle, so that the
//! half-width ×1.5 and the centre shift stay inside it. A movement asked beyond the rectangle
//! is clamped at its edge, where the joints' velocity limits also bend the hand's path.

use super::ConfigArgs;
use super::daemon::init_logging;
use anyhow::{Context, Result, anyhow, bail};
use rhythm_daemon::config::{ArmName, DofSource, LogConfig, Space};
use rhythm_daemon::daemon::{DaemonHandle, Summary};
use rhythm_daemon::status::Status;
use rhythm_daemon::{Daemon, Options, client};
use rhythm_feed::clock::MonotonicClock;
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::{SendConfig, SenderThread};
use rhythm_robot::{Arm, RobotModel};
use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
use rhythm_sim::{Runtime, SimConfig};
use rhythm_wire::{Command, ControlKey, Mode, Modulation, Name, ReplyCode};
use serde_json::{Value, json};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Arguments of `rhythm demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Directory for the recording, the store (the learned primitive, the checkpoint) and
    /// report.json.
    #[arg(long, default_value = "out/demo", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of the figure-8's jitter and noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Longest wait for the learner to lock, s.
    #[arg(long = "lock-timeout", default_value_t = 30.0, value_name = "S")]
    pub lock_timeout: f64,
    /// Seconds of each phase after learning: replay, Ω ×2, r ×1.5, g.
    #[arg(long = "phase", default_value_t = 5.0, value_name = "S")]
    pub phase_seconds: f64,
    /// Which demonstration: figure8 (a mouse-like figure-8 → the right hand), kinesthetic (a
    /// simulated hand guides the arm; the daemon learns its joints) or drumming (two hands
    /// alternating on a vertical beat → both arms).
    #[arg(long, value_enum, default_value_t = super::scenario::Scenario::Figure8)]
    pub scenario: super::scenario::Scenario,
    /// Serve the demo live to Foxglove on this address (the Foxglove WebSocket protocol, the
    /// recording's channels), e.g. 127.0.0.1:8765.
    #[arg(long, value_name = "HOST:PORT")]
    pub foxglove: Option<String>,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// How far the modulations may land from what was asked: frequency and half-width as a
/// relative error of the ratio, the centre's shift in mm.
const FREQUENCY_TOLERANCE: f64 = 0.02;
const HALF_WIDTH_TOLERANCE: f64 = 0.05;
const CENTRE_TOLERANCE_MM: f64 = 3.0;
/// The learner counts as settled when every clock has stayed locked for [`STEADY_S`], after at
/// least [`MIN_LEARN_S`] of learning. (Ω itself wanders with the demonstration's tempo.)
pub(super) const STEADY_S: f64 = 3.0;
pub(super) const MIN_LEARN_S: f64 = 5.0;

pub(super) fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Everything the demo started, stopped in order however the demo ends.
pub(crate) struct Rig {
    pub(crate) daemon: Option<DaemonHandle>,
    pub(crate) sim_stop: Arc<AtomicBool>,
    pub(crate) sim: Option<JoinHandle<Result<rhythm_sim::Report, rhythm_sim::RuntimeError>>>,
    pub(crate) feed_stop: Arc<AtomicBool>,
    pub(crate) feed: Option<JoinHandle<Result<u64>>>,
}

impl Rig {
    /// Whether the daemon still runs (it stops on SIGINT, SIGTERM or `rhythm ctl shutdown`).
    pub(crate) fn running(&self) -> bool {
        self.daemon.as_ref().is_some_and(|d| !d.is_finished())
    }

    pub(crate) fn stop(&mut self) -> (Option<Summary>, Option<Value>) {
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
            .and_then(|r| r.ok())
            .and_then(|r| serde_json::to_value(&r).ok());
        (summary, report)
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The simulated arm and the daemon, started in this process over loopback UDP.
pub(crate) struct Started {
    /// What to stop.
    pub rig: Rig,
    /// The daemon's ports.
    pub addrs: rhythm_daemon::daemon::Addrs,
    /// The joint server's.
    pub sim_addr: SocketAddr,
    /// The daemon's control key, if configured.
    pub key: Option<ControlKey>,
    /// The arm.
    pub model: RobotModel,
    /// The daemon's live tick records, when asked for.
    pub tap: Option<crossbeam_channel::Receiver<rhythm_daemon::TickRecord>>,
}

/// Starts the simulated HOAP-2 arms and the daemon as `rhythm demo` and `rhythm web` run them:
/// every port on loopback (port 0), 2 DOF from device 1's channels 0 and 1 with ranges learned
/// from the demonstration, task space on the right hand, the store in `store`, the recording
/// in `recording`; `tap` asks for the daemon's tick records.
pub(crate) fn start(
    config: &mut crate::config::Config,
    store: PathBuf,
    recording: Option<PathBuf>,
    tap: bool,
) -> Result<Started> {
    let loopback = SocketAddr::from(([127, 0, 0, 1], 0));
    let d = &mut config.daemon;
    d.net.input = loopback;
    d.net.control = loopback;
    d.net.joint_state = loopback;
    d.store.dir = store;
    // Ranges learned from the demonstration (pixels).
    d.input.dofs = ["x", "y"]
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
    d.mapping.space = Space::Task;
    d.mapping.arm = ArmName::Right;
    let key = if d.control.key_file.as_os_str().is_empty() {
        None
    } else {
        Some(rhythm_daemon::control::read_key(&d.control.key_file).map_err(|e| anyhow!(e))?)
    };
    let model = if d.robot.model.as_os_str().is_empty() {
        RobotModel::hoap2()
    } else {
        let text = crate::bundled::read(&d.robot.model)
            .with_context(|| format!("{}: cannot read", d.robot.model.display()))?;
        RobotModel::from_toml_str(&text)?
    };

    let options = Options {
        resume: false,
        record: recording,
        handle_signals: true,
    };
    let mut daemon = Daemon::bind(&config.daemon, &config.learner, options)?;
    let tap = tap.then(|| daemon.watch(256));
    let addrs = daemon.addrs();
    let mut sim_config = SimConfig::default();
    sim_config.network.listen = loopback;
    sim_config.network.peer = SocketAddr::from(([127, 0, 0, 1], 0));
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
        addrs,
        sim_addr,
        key,
        model,
        tap,
    })
}

pub(crate) struct Control {
    pub(crate) to: SocketAddr,
    pub(crate) key: Option<ControlKey>,
}

impl Control {
    pub(super) fn send(&self, command: Command) -> Result<String> {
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

    pub(super) fn status(&self) -> Result<Status> {
        let text = self.send(Command::Status)?;
        serde_json::from_str(&text).context("the daemon's status does not read")
    }
}

/// One phase of the replay: what was commanded, and when (wall clock, ns).
struct Phase {
    name: &'static str,
    command: String,
    from_ns: u64,
    to_ns: u64,
}

/// What the arm did in a phase, from the recorded ỹ (the measured hand in DOF units).
#[derive(Debug, Clone, Copy)]
struct Motion {
    frequency_hz: f64,
    half_width_mm: f64,
    centre_mm: (f64, f64),
}

fn measure(
    ticks: &[rhythm_daemon::record::Recorded],
    phase: &Phase,
    scale_mm: (f64, f64),
) -> Option<Motion> {
    // The first 1.5 s of a phase are the transition.
    let from = phase.from_ns + 1_500_000_000;
    let points: Vec<(f64, f64, f64)> = ticks
        .iter()
        .filter(|t| t.time_ns >= from && t.time_ns < phase.to_ns)
        .filter_map(|t| match t.measured.as_slice() {
            [u, v, ..] if u.is_finite() && v.is_finite() => Some((t.time_ns as f64 * 1e-9, *u, *v)),
            _ => None,
        })
        .collect();
    let uw: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
    let super::scenario::Wave {
        frequency_hz,
        half_width: half,
        first,
        last,
    } = super::scenario::wave(&uw)?;
    // The centre over whole periods (between the first and the last crossing): a window's
    // partial period would move the mean by a part of the amplitude.
    let whole: Vec<&(f64, f64, f64)> = points
        .iter()
        .filter(|p| p.0 >= first && p.0 <= last)
        .collect();
    let k = whole.len().max(1) as f64;
    let centre_u = whole.iter().map(|p| p.1).sum::<f64>() / k;
    let centre_v = whole.iter().map(|p| p.2).sum::<f64>() / k;
    Some(Motion {
        frequency_hz,
        half_width_mm: half * scale_mm.0,
        centre_mm: (centre_u * scale_mm.0, centre_v * scale_mm.1),
    })
}

/// Runs the demo and prints its report.
pub fn run(args: DemoArgs) -> Result<()> {
    if !(args.phase_seconds.is_finite() && (2.0..=60.0).contains(&args.phase_seconds)) {
        bail!("--phase must be 2 to 60 s, got {}", args.phase_seconds);
    }
    if args.scenario != super::scenario::Scenario::Figure8 {
        return super::scenario::run(args);
    }
    let mut config = args.config.load()?;
    let store = args.out.join("store");
    let outputs = [
        ("the recording", args.out.join("demo.mcap")),
        ("the report", args.out.join("report.json")),
        ("the primitive", store.join("figure8.json")),
        (
            "the checkpoint",
            store.join(rhythm_daemon::daemon::CHECKPOINT),
        ),
    ];
    rhythm_io::distinct(
        &super::daemon_inputs(&args.config, &config.daemon),
        &outputs
            .iter()
            .map(|(role, p)| (*role, p.as_path()))
            .collect::<Vec<_>>(),
    )
    .context("--out")?;
    // Quiet unless asked (RUST_LOG): the report is the output.
    let quiet = LogConfig {
        level: "warn".to_owned(),
        ..config.daemon.log.clone()
    };
    init_logging(&quiet)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create", args.out.display()))?;
    let recording = args.out.join("demo.mcap");
    if let Some(address) = &args.foxglove {
        config.daemon.foxglove.address = address.clone();
    }
    let Started {
        mut rig,
        addrs,
        sim_addr,
        key,
        model,
        ..
    } = start(&mut config, store, Some(recording.clone()), false)?;
    if let Some(foxglove) = addrs.foxglove {
        eprintln!("Foxglove: open a connection to ws://{foxglove}");
    }
    let control = Control {
        to: addrs.control,
        key,
    };

    // The demonstration: a hand-like figure-8 at 1 Hz ± 5 %, 150 px ± 10 %, 0.5 px of noise.
    let params = HandParams::default();
    let motion = HandMotion::new(Shape::Figure8, params, args.seed)?;
    let synth = Synth::Hand(motion.clone());
    let stop = rig.feed_stop.clone();
    let input = addrs.input;
    let fed_at = Instant::now();
    rig.feed = Some(std::thread::spawn(move || -> Result<u64> {
        let (queue, feeder) = SenderThread::start(&SendConfig::new(input, Overflow::DropOldest))?;
        {
            let mut out = Outlet::new(1, &queue, feeder.counters(), &stop);
            rhythm_feed::source::synth::run_synth(
                &synth,
                100.0,
                None,
                &mut out,
                &MonotonicClock::new(),
            )?;
        }
        drop(queue);
        Ok(feeder.finish().sent)
    }));
    println!(
        "rhythm demo: simulated HOAP-2 (joint server {sim_addr}), daemon (input {}, control {}), \
         a hand-like figure-8 fed at 100 Hz: {} Hz ± {:.0} %, {} px ± {:.0} %, mouse-like, \
         2 DOF in task space → the right hand",
        addrs.input,
        addrs.control,
        params.frequency,
        100.0 * params.frequency_jitter,
        params.amplitude,
        100.0 * params.amplitude_jitter
    );

    // Learn until locked: every clock locked, and staying so.
    let mut first_lock: Option<f64> = None;
    let mut locked_since: Option<f64> = None;
    let settled = loop {
        std::thread::sleep(Duration::from_millis(250));
        let t = fed_at.elapsed().as_secs_f64();
        if control.status()?.all_locked() {
            first_lock.get_or_insert(t);
            locked_since.get_or_insert(t);
        } else {
            locked_since = None;
        }
        if locked_since.is_some_and(|since| t - since >= STEADY_S) && t >= MIN_LEARN_S {
            break Some(t);
        }
        if t > args.lock_timeout {
            break None;
        }
    };
    let learned = control.status()?;
    let switch_feed_s = fed_at.elapsed().as_secs_f64();
    let error_learned = learned.learning_error;
    control.send(Command::SetMode(Mode::Replay))?;
    // What the replay runs at: Ω is the tempo of the last locked periods (the learner follows the
    // hand's wander while learning, and a replay continues at its mean), and the anchors are the
    // learned g of each DOF: `g` of a modulation is one anchor for every DOF, so each DOF's centre
    // moves by the new anchor less its own.
    let replaying = control.status()?;
    let omega_learned = replaying.omega;
    let omega0 = omega_learned[0];
    let g_base = replaying.g;
    let g0 = g_base.iter().sum::<f64>() / g_base.len().max(1) as f64;
    let g_shift = 0.3;
    let moved = |d: usize| g0 + g_shift - g_base.get(d).copied().unwrap_or(g0);

    let mut phases: Vec<Phase> = Vec::new();
    let plan: [(&'static str, Option<Modulation>, String); 4] = [
        ("replay", None, "mode replay".to_owned()),
        (
            "Ω ×2",
            Some(Modulation {
                omega: Some(2.0 * omega0),
                ..Modulation::default()
            }),
            format!("set omega={:.3}", 2.0 * omega0),
        ),
        (
            "r ×1.5",
            Some(Modulation {
                omega: Some(omega0),
                r: Some(1.5),
                g: None,
            }),
            format!("set omega={omega0:.3} r=1.5"),
        ),
        (
            "g +0.3",
            Some(Modulation {
                omega: None,
                r: Some(1.0),
                g: Some(g0 + g_shift),
            }),
            format!("set r=1 g={:.3}", g0 + g_shift),
        ),
    ];
    for (name, modulation, command) in plan {
        if let Some(m) = modulation {
            control.send(Command::Modulate(m))?;
        }
        let from_ns = wall_ns();
        std::thread::sleep(Duration::from_secs_f64(args.phase_seconds));
        phases.push(Phase {
            name,
            command,
            from_ns,
            to_ns: wall_ns(),
        });
    }
    control.send(Command::Save(
        Name::new("figure8").map_err(|e| anyhow!("{e}"))?,
    ))?;
    let last = control.status()?;
    let (summary, sim_report) = rig.stop();
    let summary = summary.ok_or_else(|| anyhow!("the daemon did not stop cleanly"))?;

    // What the arm did, from the recording.
    let ticks = rhythm_daemon::record::read(&recording)?;
    let plane = model.arm(Arm::Right).workspace();
    let scale_mm = (500.0 * plane.width(), 500.0 * plane.height());
    let motions: Vec<Option<Motion>> = phases
        .iter()
        .map(|p| measure(&ticks, p, scale_mm))
        .collect();

    let true_omega = std::f64::consts::TAU * params.frequency;
    // The demonstration's mean Ω over the last 2 s before the switch (its tempo wanders by ± 5 %
    // over 4 to 20 cycles, and the learner follows it).
    let now_omega = (motion.phase(switch_feed_s) - motion.phase(switch_feed_s - 2.0)) / 2.0;
    println!();
    match (first_lock, settled) {
        (Some(l), Some(s)) => println!(
            "learning: locked {l:.1} s after the first sample; settled at {s:.1} s (every clock \
             locked for {STEADY_S:.0} s)"
        ),
        (Some(l), None) => println!(
            "learning: locked {l:.1} s after the first sample, but not settled within {:.0} s; \
             replaying what was learned",
            args.lock_timeout
        ),
        (None, _) => println!(
            "learning: not locked within {:.0} s; replaying what was learned",
            args.lock_timeout
        ),
    }
    println!(
        "Ω learned: {:.4} rad/s ({:.4} Hz); the demonstration's: {:.4} rad/s nominal ({} Hz), \
         {:.4} rad/s over the 2 s before the switch: {:+.2} % off",
        omega0,
        omega0 / std::f64::consts::TAU,
        true_omega,
        params.frequency,
        now_omega,
        100.0 * (omega0 / now_omega - 1.0)
    );
    for (c, w) in omega_learned.iter().enumerate().skip(1) {
        println!(
            "  clock {c}: {w:.4} rad/s = {:.3} × clock 0 (the figure-8's y moves at 2f)",
            w / omega0
        );
    }
    println!(
        "learning error (RMS over 1 s, normalised units): {}",
        error_learned
            .iter()
            .map(|e| format!("{e:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "\nthe arm, measured (the simulated joints through forward kinematics), 1.5 s after each switch:"
    );
    println!(
        "  {:<8} {:<24} {:>12} {:>14} {:>22}",
        "phase", "command", "x frequency", "x half-width", "centre (y, z)"
    );
    for (p, m) in phases.iter().zip(&motions) {
        match m {
            Some(m) => println!(
                "  {:<8} {:<24} {:>9.3} Hz {:>11.1} mm {:>9.1}, {:>5.1} mm",
                p.name, p.command, m.frequency_hz, m.half_width_mm, m.centre_mm.0, m.centre_mm.1
            ),
            None => println!("  {:<8} {:<24} (too little data)", p.name, p.command),
        }
    }
    let checks = check(&motions, (moved(0) * scale_mm.0, moved(1) * scale_mm.1));
    match &checks {
        Ok(c) | Err(c) => println!("  → {}", c.text),
    }
    if let Some(t) = &last.tracking {
        let (hand, joint) = (t.hand_mm, t.joint_mrad);
        println!(
            "\ntracking error (measured against the applied target, over the run): hand p50 {:.2} mm, \
             p99 {:.2} mm, max {:.2} mm; joints p50 {:.1} mrad, p99 {:.1} mrad, max {:.1} mrad",
            hand.p50, hand.p99, hand.max, joint.p50, joint.p99, joint.max
        );
    }
    let l = &last.timing;
    let us = |p: &rhythm_daemon::status::Micros| {
        format!(
            "p50 {} µs, p99 {} µs, p99.9 {} µs, max {} µs",
            p.p50, p.p99, p.p999, p.max
        )
    };
    println!(
        "the 100 Hz loop ({}, {} ticks): wake-up lateness {}; period error {}; execution {}; \
         overruns {}, missed ticks {}",
        if l.fifo {
            "SCHED_FIFO"
        } else {
            "normal scheduling"
        },
        l.ticks,
        us(&l.late_us),
        us(&l.period_err_us),
        us(&l.exec_us),
        l.overruns,
        l.missed
    );
    if let Some(r) = &sim_report {
        let t = &r["targets"];
        println!(
            "the joint server: {} targets received, {} clamped at a limit, command success rate {}",
            t["received"],
            t["clamped_position"].as_u64().unwrap_or(0)
                + t["clamped_velocity"].as_u64().unwrap_or(0),
            r["success_rate"]
        );
    }
    let report_path = args.out.join("report.json");
    let report = json!({
        "lock_s": first_lock, "settled_s": settled,
        "omega_learned": omega_learned, "omega_true": now_omega, "omega_nominal": true_omega,
        "learning_error": error_learned,
        "phases": phases.iter().zip(&motions).map(|(p, m)| json!({
            "name": p.name, "command": p.command,
            "frequency_hz": m.map(|m| m.frequency_hz), "half_width_mm": m.map(|m| m.half_width_mm),
            "centre_mm": m.map(|m| [m.centre_mm.0, m.centre_mm.1]),
        })).collect::<Vec<_>>(),
        "status": last, "simulator": sim_report, "checkpoints": summary.checkpoints,
        "modulation": match &checks { Ok(c) | Err(c) => c.json.clone() },
        "passed": checks.is_ok(),
        "scenario": "figure8", "ok": checks.is_ok(),
        "checks": figure8_checks(&motions, (moved(0) * scale_mm.0, moved(1) * scale_mm.1)),
    });
    rhythm_io::AtomicFile::write(&report_path, format!("{report:#}\n").as_bytes())?;
    match &summary.recorded {
        Some((path, n)) => println!(
            "\nrecording: {} ({n} ticks; open it in Foxglove); primitive: {}; report: {}",
            path.display(),
            config.daemon.store.dir.join("figure8.json").display(),
            report_path.display()
        ),
        None => println!("\nreport: {}", report_path.display()),
    }
    match checks {
        Ok(_) => Ok(()),
        Err(c) => bail!(
            "the modulations did not land as asked at the hand: {}",
            c.text
        ),
    }
}

/// The modulation check as the scenarios' `checks`: what, asked, measured, tolerance, ok.
fn figure8_checks(motions: &[Option<Motion>], shift_mm: (f64, f64)) -> Value {
    let get = |i: usize| motions.get(i).copied().flatten();
    let mut checks = Vec::new();
    if let (Some(base), Some(fast), Some(wide), Some(moved)) = (get(0), get(1), get(2), get(3)) {
        let frequency = fast.frequency_hz / base.frequency_hz;
        let half_width = wide.half_width_mm / base.half_width_mm;
        checks.push(super::scenario::check(
            "Ω ×2: x frequency ratio",
            2.0,
            frequency,
            2.0 * FREQUENCY_TOLERANCE,
        ));
        checks.push(super::scenario::check(
            "r ×1.5: x half-width ratio",
            1.5,
            half_width,
            1.5 * HALF_WIDTH_TOLERANCE,
        ));
        for (k, axis) in ["y", "z"].into_iter().enumerate() {
            let (asked, measured) = if k == 0 {
                (shift_mm.0, moved.centre_mm.0 - base.centre_mm.0)
            } else {
                (shift_mm.1, moved.centre_mm.1 - base.centre_mm.1)
            };
            checks.push(super::scenario::check(
                if axis == "y" {
                    "g: centre moved along y, mm"
                } else {
                    "g: centre moved along z, mm"
                },
                asked,
                measured,
                CENTRE_TOLERANCE_MM,
            ));
        }
    } else {
        checks.push(super::scenario::check(
            "every phase measured",
            4.0,
            motions.iter().filter(|m| m.is_some()).count() as f64,
            0.0,
        ));
    }
    Value::Array(checks)
}

/// The modulation check's verdict: a line for the report and its figures.
struct Checked {
    text: String,
    json: Value,
}

/// Judges the phases (replay, Ω ×2, r ×1.5, g shifted by `shift_mm`) against what was asked.
fn check(motions: &[Option<Motion>], shift_mm: (f64, f64)) -> Result<Checked, Checked> {
    let (Some(Some(base)), Some(Some(fast)), Some(Some(wide)), Some(Some(moved))) = (
        motions.first(),
        motions.get(1),
        motions.get(2),
        motions.get(3),
    ) else {
        return Err(Checked {
            text: "a phase had too little data to measure".to_owned(),
            json: Value::Null,
        });
    };
    let frequency = fast.frequency_hz / base.frequency_hz;
    let half_width = wide.half_width_mm / base.half_width_mm;
    let moved_mm = (
        moved.centre_mm.0 - base.centre_mm.0,
        moved.centre_mm.1 - base.centre_mm.1,
    );
    let frequency_ok = (frequency / 2.0 - 1.0).abs() <= FREQUENCY_TOLERANCE;
    let half_width_ok = (half_width / 1.5 - 1.0).abs() <= HALF_WIDTH_TOLERANCE;
    let centre_ok = (moved_mm.0 - shift_mm.0).abs() <= CENTRE_TOLERANCE_MM
        && (moved_mm.1 - shift_mm.1).abs() <= CENTRE_TOLERANCE_MM;
    let mark = |ok: bool| if ok { "ok" } else { "FAILED" };
    let checked = Checked {
        text: format!(
            "frequency ×{frequency:.3} (asked ×2 ± {:.0} %: {}), half-width ×{half_width:.3} \
             (asked ×1.5 ± {:.0} %: {}), centre moved by ({:+.1}, {:+.1}) mm (asked {:+.1}, \
             {:+.1} ± {CENTRE_TOLERANCE_MM:.0} mm: {})",
            100.0 * FREQUENCY_TOLERANCE,
            mark(frequency_ok),
            100.0 * HALF_WIDTH_TOLERANCE,
            mark(half_width_ok),
            moved_mm.0,
            moved_mm.1,
            shift_mm.0,
            shift_mm.1,
            mark(centre_ok)
        ),
        json: json!({
            "frequency_ratio": frequency, "frequency_ok": frequency_ok,
            "half_width_ratio": half_width, "half_width_ok": half_width_ok,
            "centre_moved_mm": [moved_mm.0, moved_mm.1], "centre_asked_mm": [shift_mm.0, shift_mm.1],
            "centre_ok": centre_ok,
        }),
    };
    if frequency_ok && half_width_ok && centre_ok {
        Ok(checked)
    } else {
        Err(checked)
    }
}
