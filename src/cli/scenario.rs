//! `rhythm demo --scenario kinesthetic|drumming`: the paper's other two demonstrations
//! (Sect. 5.3), each one command that starts the simulated arms and the daemon in this process,
//! teaches, replays, modulates, measures the simulated joints and writes `report.json`.
//!
//! * **kinesthetic**: the daemon switches to teach; the joint server enters guided mode and a
//!   simulated hand (`[sim.teacher]`) moves the right arm's shoulder pitch and elbow so that the
//!   hand draws a vertical circle at 0.75 Hz with a human's tempo wander. The daemon learns the
//!   measured joints in joint space (no inverse kinematics) until every clock has locked, then
//!   replays on the same joints, stiff again, and doubles Ω. Checks, per taught joint: the
//!   replayed frequency and amplitude against the taught ones (measured on the joints), Ω ×2,
//!   and that the replay starts from the measured posture.
//! * **drumming**: two hands (the synth's `drumming`, devices 1 and 2) alternate on a vertical
//!   beat; four DOF in task space drive both arms (IK per arm) on one common clock. Replay, Ω ×2,
//!   r ×1.3. Checks, per hand: frequency and amplitude of the vertical beat against the
//!   demonstration's, the hands' phase difference π ± 0.15 rad in replay and after Ω ×2, the
//!   frequency ×2 and the amplitude ×1.3.
//!
//! Every scenario also checks that the joint server clamped no target (none beyond a limit).
//! The process exits non-zero when a check fails.

use super::daemon::init_logging;
use super::demo::{Control, DemoArgs, MIN_LEARN_S, Rig, STEADY_S, wall_ns};
use anyhow::{Context, Result, anyhow, bail};
use rhythm_daemon::config::{ArmName, DofSource, JointMap, LogConfig, Space};
use rhythm_daemon::daemon::Addrs;
use rhythm_daemon::record::Recorded;
use rhythm_daemon::status::Status;
use rhythm_daemon::{Daemon, Options};
use rhythm_feed::clock::MonotonicClock;
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::{SendConfig, SenderThread};
use rhythm_robot::{Arm, RobotModel};
use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
use rhythm_sim::{Runtime, SimConfig, TeacherConfig};
use rhythm_wire::{Command, Mode, Modulation, Name};
use serde_json::{Value, json};
use std::f64::consts::{PI, TAU};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Which demonstration `rhythm demo` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scenario {
    /// A mouse-like figure-8 in task space → the right hand.
    Figure8,
    /// Kinesthetic teaching: a simulated hand guides the arm; joint space.
    Kinesthetic,
    /// Two-handed drumming: both hands, task space, one common clock.
    Drumming,
}

impl Scenario {
    fn name(self) -> &'static str {
        match self {
            Scenario::Figure8 => "figure8",
            Scenario::Kinesthetic => "kinesthetic",
            Scenario::Drumming => "drumming",
        }
    }
}

/// One entry of a report's `checks`: ok when `measured` lies within `tolerance` of `asked`.
pub(super) fn check(what: &str, asked: f64, measured: f64, tolerance: f64) -> Value {
    let ok = measured.is_finite() && (measured - asked).abs() <= tolerance;
    json!({"what": what, "asked": asked, "measured": measured, "tolerance": tolerance, "ok": ok})
}

/// The first second and a half of a phase is its transition.
const TRANSITION_S: f64 = 1.5;
/// Replayed frequency against the taught one, relative.
const FREQUENCY_TOLERANCE: f64 = 0.04;
/// Replayed amplitude against the taught one, relative.
const AMPLITUDE_TOLERANCE: f64 = 0.12;
/// A modulation's ratio, relative.
const RATIO_TOLERANCE: f64 = 0.03;
/// The hands' phase difference, rad.
const PHASE_TOLERANCE: f64 = 0.15;
/// The first replayed target against the measured posture, rad.
const START_TOLERANCE: f64 = 0.05;

/// A periodic signal's figures over a window.
#[derive(Debug, Clone, Copy)]
pub(super) struct Wave {
    /// Frequency (Hz).
    pub(super) frequency_hz: f64,
    /// Half the 2nd-to-98th percentile span.
    pub(super) half_width: f64,
    /// The first and last upward crossing of the mean (s): whole periods between them.
    pub(super) first: f64,
    pub(super) last: f64,
}

/// Frequency (upward crossings of the mean, with hysteresis, timed by interpolation) and
/// half-width (half the 2nd-to-98th percentile span) of `(t, value)` points.
pub(super) fn wave(points: &[(f64, f64)]) -> Option<Wave> {
    if points.len() < 50 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p.1).sum::<f64>() / n;
    let mut v: Vec<f64> = points.iter().map(|p| p.1).collect();
    v.sort_by(f64::total_cmp);
    let pick = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    let half_width = 0.5 * (pick(0.98) - pick(0.02));
    let band = 0.2 * half_width;
    let mut armed = false;
    let mut crossings = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b.1 < mean - band {
            armed = true;
        }
        if armed && a.1 < mean && b.1 >= mean {
            let s = (mean - a.1) / (b.1 - a.1);
            crossings.push(a.0 + s * (b.0 - a.0));
            armed = false;
        }
    }
    match crossings.as_slice() {
        [first, .., last] => Some(Wave {
            frequency_hz: (crossings.len() - 1) as f64 / (last - first),
            half_width,
            first: *first,
            last: *last,
        }),
        _ => None,
    }
}

/// The fundamental of `(t, value)` points within `[from, to]` (whole periods) at the phase
/// `phi(t)`: its amplitude and phase, from Σ v·e^{−iφ(t)} (a sharp stroke's harmonics, which a
/// learned movement rounds off, do not count).
fn fundamental(points: &[(f64, f64)], phi: impl Fn(f64) -> f64, from: f64, to: f64) -> (f64, f64) {
    let (mut re, mut im, mut n) = (0.0f64, 0.0f64, 0.0f64);
    let inside: Vec<&(f64, f64)> = points.iter().filter(|p| p.0 >= from && p.0 <= to).collect();
    let mean = inside.iter().map(|p| p.1).sum::<f64>() / inside.len().max(1) as f64;
    for &&(t, v) in &inside {
        re += (v - mean) * phi(t).cos();
        im -= (v - mean) * phi(t).sin();
        n += 1.0;
    }
    (2.0 * re.hypot(im) / n.max(1.0), im.atan2(re))
}

/// |a − b| wrapped into [0, π].
fn phase_distance(a: f64, b: f64) -> f64 {
    (a - b).rem_euclid(TAU).min((b - a).rem_euclid(TAU))
}

/// The points of channel `pick` of the recorded ticks within `[from_ns, to_ns)`, t in s.
fn series(
    ticks: &[Recorded],
    from_ns: u64,
    to_ns: u64,
    pick: impl Fn(&Recorded) -> Option<f64>,
) -> Vec<(f64, f64)> {
    ticks
        .iter()
        .filter(|t| t.time_ns >= from_ns && t.time_ns < to_ns)
        .filter_map(|t| {
            pick(t)
                .filter(|v| v.is_finite())
                .map(|v| (t.time_ns as f64 * 1e-9, v))
        })
        .collect()
}

/// What a scenario started.
struct Started {
    rig: Rig,
    control: Control,
    addrs: Addrs,
    model: RobotModel,
    recording: PathBuf,
    store: PathBuf,
}

/// Starts the simulated arms (`sim_config`) and the daemon (`config`, on loopback, recording
/// into `--out`) in this process.
fn start(
    args: &DemoArgs,
    config: &mut crate::config::Config,
    sim_config: SimConfig,
    primitive: &str,
) -> Result<Started> {
    let store = args.out.join("store");
    let recording = args.out.join("demo.mcap");
    let outputs = [
        ("the recording", recording.clone()),
        ("the report", args.out.join("report.json")),
        ("the primitive", store.join(format!("{primitive}.json"))),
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
    let quiet = LogConfig {
        level: "warn".to_owned(),
        ..config.daemon.log.clone()
    };
    init_logging(&quiet)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create", args.out.display()))?;
    let loopback = SocketAddr::from(([127, 0, 0, 1], 0));
    let d = &mut config.daemon;
    d.net.input = loopback;
    d.net.control = loopback;
    d.net.joint_state = loopback;
    d.store.dir = store.clone();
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
        record: Some(recording.clone()),
        handle_signals: true,
    };
    let mut daemon = Daemon::bind(&config.daemon, &config.learner, options)?;
    let addrs = daemon.addrs();
    let mut sim_config = sim_config;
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
    let control = Control {
        to: addrs.control,
        key,
    };
    Ok(Started {
        rig,
        control,
        addrs,
        model,
        recording,
        store,
    })
}

/// Waits until every clock has locked and stayed so for [`STEADY_S`] (after at least
/// `min_s`) and what was learned is usable (its verdict), or `timeout_s`: the first lock and
/// the settling time, s since `since`.
fn settle(
    control: &Control,
    since: Instant,
    min_s: f64,
    timeout_s: f64,
) -> Result<(Option<f64>, Option<f64>)> {
    let mut first_lock = None;
    let mut locked_since: Option<f64> = None;
    loop {
        std::thread::sleep(Duration::from_millis(250));
        let t = since.elapsed().as_secs_f64();
        let s = control.status()?;
        if s.all_locked() {
            first_lock.get_or_insert(t);
            locked_since.get_or_insert(t);
        } else {
            locked_since = None;
        }
        let usable = s.verdict == "usable";
        if locked_since.is_some_and(|l| t - l >= STEADY_S) && t >= min_s && usable {
            return Ok((first_lock, Some(t)));
        }
        if t > timeout_s {
            return Ok((first_lock, None));
        }
    }
}

/// One timed phase of a scenario (wall clock, ns).
struct Window {
    name: &'static str,
    from_ns: u64,
    to_ns: u64,
}

impl Window {
    /// After its transition.
    fn steady(&self) -> (u64, u64) {
        (self.from_ns + (TRANSITION_S * 1e9) as u64, self.to_ns)
    }
}

/// Runs `phase_s` seconds of the current mode and returns its window.
fn hold_for(name: &'static str, phase_s: f64) -> Window {
    let from_ns = wall_ns();
    std::thread::sleep(Duration::from_secs_f64(phase_s));
    Window {
        name,
        from_ns,
        to_ns: wall_ns(),
    }
}

/// Checks that the joint server clamped no target: none was beyond a limit.
fn safety_checks(sim_report: &Option<Value>, last: &Status, checks: &mut Vec<Value>) {
    let targets = sim_report.as_ref().map(|r| &r["targets"]);
    let count = |key: &str| {
        targets
            .and_then(|t| t[key].as_u64())
            .map_or(f64::NAN, |n| n as f64)
    };
    checks.push(check(
        "targets the joint server clamped at a position limit",
        0.0,
        count("clamped_position"),
        0.0,
    ));
    checks.push(check(
        "targets the joint server clamped at a velocity limit",
        0.0,
        count("clamped_velocity"),
        0.0,
    ));
    checks.push(check(
        "targets the daemon's final limit check changed",
        0.0,
        last.targets.map_or(f64::NAN, |t| t.limit_clamps as f64),
        0.0,
    ));
}

/// Writes the report, prints the checks, and fails if one did.
fn finish(
    args: &DemoArgs,
    scenario: Scenario,
    checks: Vec<Value>,
    mut extra: serde_json::Map<String, Value>,
) -> Result<()> {
    let ok = checks.iter().all(|c| c["ok"].as_bool() == Some(true));
    println!("\nchecks, measured on the simulated joints:");
    for c in &checks {
        println!(
            "  {:<6} {}: asked {:.4}, measured {:.4} (± {:.4})",
            if c["ok"].as_bool() == Some(true) {
                "ok"
            } else {
                "FAILED"
            },
            c["what"].as_str().unwrap_or(""),
            c["asked"].as_f64().unwrap_or(f64::NAN),
            c["measured"].as_f64().unwrap_or(f64::NAN),
            c["tolerance"].as_f64().unwrap_or(f64::NAN),
        );
    }
    extra.insert("scenario".into(), json!(scenario.name()));
    extra.insert("ok".into(), json!(ok));
    extra.insert("checks".into(), Value::Array(checks));
    let path = args.out.join("report.json");
    rhythm_io::AtomicFile::write(&path, format!("{:#}\n", Value::Object(extra)).as_bytes())?;
    println!(
        "\nrecording: {}; report: {}",
        args.out.join("demo.mcap").display(),
        path.display()
    );
    if !ok {
        bail!("a check of the {} scenario failed", scenario.name());
    }
    Ok(())
}

/// Runs `--scenario kinesthetic` or `--scenario drumming`.
pub fn run(args: DemoArgs) -> Result<()> {
    match args.scenario {
        Scenario::Figure8 => super::demo::run(args),
        Scenario::Kinesthetic => kinesthetic(&args),
        Scenario::Drumming => drumming(&args),
    }
}

/// The taught joints: right shoulder pitch and elbow, as the default joint map.
const TAUGHT: [(usize, &str, f64, f64); 2] =
    [(0, "r_shoulder_pitch", 0.6, 0.6), (3, "r_elbow", 0.5, -0.8)];

fn kinesthetic(args: &DemoArgs) -> Result<()> {
    // Two cycles at the hand's 0.75 Hz after each phase's transition, to measure one.
    if args.phase_seconds < 5.0 {
        bail!(
            "--phase must be at least 5 s for the kinesthetic scenario (two cycles of the \
             0.75 Hz movement after each switch's {TRANSITION_S} s transition), got {}",
            args.phase_seconds
        );
    }
    let mut config = args.config.load()?;
    let d = &mut config.daemon;
    // In teach mode the DOF are the measured joints through the joint map; the input entries
    // only name them.
    d.input.dofs = TAUGHT
        .iter()
        .zip(0..)
        .map(|(&(_, name, _, _), channel)| DofSource {
            name: name.to_owned(),
            device: 1,
            channel,
            min: None,
            max: None,
        })
        .collect();
    d.mapping.space = Space::Joint;
    d.mapping.joints = TAUGHT
        .iter()
        .map(|&(joint, _, scale, offset)| JointMap {
            joint,
            scale,
            offset,
        })
        .collect();
    let teacher = TeacherConfig {
        enabled: true,
        seed: args.seed,
        ..TeacherConfig::default()
    };
    let sim_config = SimConfig {
        teacher: teacher.clone(),
        ..SimConfig::default()
    };
    let Started {
        mut rig,
        control,
        addrs,
        model: _,
        recording,
        store,
    } = start(args, &mut config, sim_config, "kinesthetic")?;
    println!(
        "rhythm demo --scenario kinesthetic: simulated HOAP-2, daemon (control {}); a simulated \
         hand guides the right arm (joints {:?}) at {} Hz ± {:.0} % tempo wander; the daemon \
         learns the measured joints in joint space",
        addrs.control,
        teacher.joints,
        teacher.frequency_hz,
        100.0 * teacher.wander
    );
    // The link must be up before teaching: the daemon learns from the joint states.
    let began = Instant::now();
    while !control.status()?.link_up() {
        if began.elapsed() > Duration::from_secs(5) {
            bail!("no joint state from the simulator within 5 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    control.send(Command::SetMode(Mode::Teach))?;
    let taught_at = Instant::now();
    let (first_lock, settled) = settle(
        &control,
        taught_at,
        MIN_LEARN_S + rhythm_sim::teacher::RAMP_S,
        args.lock_timeout,
    )?;
    let switch_ns = wall_ns();
    control.send(Command::SetMode(Mode::Replay))?;
    let replaying = control.status()?;
    let omega0 = replaying.omega.first().copied().unwrap_or(f64::NAN);
    let replay = hold_for("replay", args.phase_seconds);
    control.send(Command::Modulate(Modulation {
        omega: Some(2.0 * omega0),
        ..Modulation::default()
    }))?;
    let fast = hold_for("Ω ×2", args.phase_seconds);
    control.send(Command::Save(
        Name::new("kinesthetic").map_err(|e| anyhow!("{e}"))?,
    ))?;
    let last = control.status()?;
    let (summary, sim_report) = rig.stop();
    summary.ok_or_else(|| anyhow!("the daemon did not stop cleanly"))?;

    let ticks = rhythm_daemon::record::read(&recording)?;
    // What was taught: the measured joints over the last seconds of teaching.
    let taught_ns = (args.phase_seconds.min(4.0) * 1e9) as u64;
    let taught = Window {
        name: "teach",
        from_ns: switch_ns.saturating_sub(taught_ns),
        to_ns: switch_ns,
    };
    let mut checks = Vec::new();
    let mut figures = Vec::new();
    for &(joint, name, _, _) in &TAUGHT {
        let at = |w: (u64, u64)| {
            wave(&series(&ticks, w.0, w.1, |t| {
                t.joint_positions
                    .as_ref()
                    .and_then(|q| q.get(joint).copied())
            }))
        };
        let (t, r, f) = (
            at((taught.from_ns, taught.to_ns)),
            at(replay.steady()),
            at(fast.steady()),
        );
        let hz = |w: Option<Wave>| w.map_or(f64::NAN, |w| w.frequency_hz);
        let half = |w: Option<Wave>| w.map_or(f64::NAN, |w| w.half_width);
        checks.push(check(
            &format!("{name}: replayed frequency (Hz) against the taught"),
            hz(t),
            hz(r),
            FREQUENCY_TOLERANCE * hz(t),
        ));
        checks.push(check(
            &format!("{name}: replayed amplitude (rad) against the taught"),
            half(t),
            half(r),
            AMPLITUDE_TOLERANCE * half(t),
        ));
        checks.push(check(
            &format!("{name}: Ω ×2, frequency ratio"),
            2.0,
            hz(f) / hz(r),
            2.0 * RATIO_TOLERANCE,
        ));
        figures.push(json!({
            "joint": joint, "name": name,
            "windows": [taught.name, replay.name, fast.name],
            "frequency_hz": [hz(t), hz(r), hz(f)],
            "amplitude_rad": [half(t), half(r), half(f)],
        }));
    }
    // Teach → replay without a jump: the first replayed target is the measured posture.
    let start_gap = ticks
        .iter()
        .find(|t| t.mode == "replay" && t.targets.is_some() && t.joint_positions.is_some())
        .map_or(f64::NAN, |t| {
            let (q, target) = (
                t.joint_positions.as_deref().unwrap_or_default(),
                t.targets.as_deref().unwrap_or_default(),
            );
            TAUGHT
                .iter()
                .map(|&(j, ..)| (target[j] - q[j]).abs())
                .fold(0.0, f64::max)
        });
    checks.push(check(
        "teach → replay: first target from the measured posture (rad)",
        0.0,
        start_gap,
        START_TOLERANCE,
    ));
    safety_checks(&sim_report, &last, &mut checks);
    let mut extra = serde_json::Map::new();
    extra.insert("lock_s".into(), json!(first_lock));
    extra.insert("settled_s".into(), json!(settled));
    extra.insert("omega_learned".into(), json!(omega0));
    extra.insert("joints".into(), Value::Array(figures));
    extra.insert("status".into(), json!(last));
    extra.insert("simulator".into(), json!(sim_report));
    extra.insert(
        "primitive".into(),
        json!(store.join("kinesthetic.json").display().to_string()),
    );
    match (first_lock, settled) {
        (Some(l), Some(s)) => println!(
            "teaching: locked {l:.1} s after the hand took hold; settled at {s:.1} s; Ω learned \
             {omega0:.4} rad/s ({:.3} Hz)",
            omega0 / TAU
        ),
        _ => println!(
            "teaching: not settled within {:.0} s; replaying what was learned",
            args.lock_timeout
        ),
    }
    finish(args, Scenario::Kinesthetic, checks, extra)
}

/// The drumming demonstration's fixed ranges (px; the value at −1, at +1), per DOF: x spans
/// each hand's side, y is flipped (screen y is down) so that the robot's hands lift upwards.
fn drumming_ranges(p: &HandParams) -> [(f64, f64); 4] {
    let [cx, cy] = p.center;
    let a = p.amplitude;
    [
        (cx, cx + 1.5 * a),
        (cy + 1.2 * a, cy - 1.6 * a),
        (cx - 1.5 * a, cx),
        (cy + 1.2 * a, cy - 1.6 * a),
    ]
}

fn drumming(args: &DemoArgs) -> Result<()> {
    let params = HandParams::default();
    let ranges = drumming_ranges(&params);
    let mut config = args.config.load()?;
    let d = &mut config.daemon;
    d.input.dofs = ["right_x", "right_y", "left_x", "left_y"]
        .iter()
        .zip(ranges)
        .zip(0u8..)
        .map(|((name, (min, max)), k)| DofSource {
            name: (*name).to_owned(),
            device: 1 + u16::from(k / 2),
            channel: k % 2,
            min: Some(min),
            max: Some(max),
        })
        .collect();
    d.mapping.space = Space::Task;
    d.mapping.arm = ArmName::Both;
    let Started {
        mut rig,
        control,
        addrs,
        model,
        recording,
        store,
    } = start(args, &mut config, SimConfig::default(), "drumming")?;
    let motion = HandMotion::new(Shape::Drums, params, args.seed)?;
    let synth = Synth::Drumming(motion.clone());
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
        "rhythm demo --scenario drumming: simulated HOAP-2, daemon (control {}); two hands \
         (devices 1 and 2) alternate on a vertical beat at {} Hz ± {:.0} %, {} px ± {:.0} %; \
         4 DOF in task space → both hands, one common clock",
        addrs.control,
        params.frequency,
        100.0 * params.frequency_jitter,
        params.amplitude,
        100.0 * params.amplitude_jitter
    );
    let (first_lock, settled) = settle(&control, fed_at, MIN_LEARN_S, args.lock_timeout)?;
    let switch_s = fed_at.elapsed().as_secs_f64();
    control.send(Command::SetMode(Mode::Replay))?;
    let replaying = control.status()?;
    let omega0 = replaying.omega.first().copied().unwrap_or(f64::NAN);
    let replay = hold_for("replay", args.phase_seconds);
    control.send(Command::Modulate(Modulation {
        omega: Some(2.0 * omega0),
        ..Modulation::default()
    }))?;
    let fast = hold_for("Ω ×2", args.phase_seconds);
    control.send(Command::Modulate(Modulation {
        omega: Some(omega0),
        r: Some(1.3),
        g: None,
    }))?;
    let wide = hold_for("r ×1.3", args.phase_seconds);
    control.send(Command::Save(
        Name::new("drumming").map_err(|e| anyhow!("{e}"))?,
    ))?;
    let last = control.status()?;
    let (summary, sim_report) = rig.stop();
    summary.ok_or_else(|| anyhow!("the daemon did not stop cleanly"))?;
    let ticks = rhythm_daemon::record::read(&recording)?;

    // The demonstration, exactly (the synth is a pure function of time): its frequency over
    // the 2 s before the switch, and each hand's vertical half-width in DOF units over the
    // last seconds of learning.
    let demo_hz = (motion.phase(switch_s) - motion.phase(switch_s - 2.0)) / (2.0 * TAU);
    // Over the learning since the first lock: the amplitude wanders (± 10 %) over 4 to 20
    // cycles, and what is learned is its mean over the learner's memory.
    let taught_s = (switch_s - first_lock.unwrap_or(switch_s - 4.0)).max(2.0);
    let demo_half = |hand: usize| {
        let (min, max) = ranges[2 * hand + 1];
        let v: Vec<(f64, f64)> = (0..(taught_s * 100.0) as usize)
            .map(|k| {
                let t = switch_s - taught_s + 0.01 * k as f64;
                let y = rhythm_signals::drumming(&motion, t)[2 * hand + 1];
                (t, -1.0 + 2.0 * (y - min) / (max - min))
            })
            .collect();
        // Whole periods of the demonstration's own phase, ending at the switch.
        let cycles = ((motion.phase(switch_s) - motion.phase(switch_s - taught_s)) / TAU).floor();
        let mut from = switch_s;
        while motion.phase(switch_s) - motion.phase(from) < cycles * TAU {
            from -= 0.001;
        }
        fundamental(&v, |t| motion.phase(t), from, switch_s).0
    };
    let mut checks = Vec::new();
    let mut figures = Vec::new();
    let mut waves = [[None; 3]; 2];
    let windows = [&replay, &fast, &wide];
    let hands = [("right", Arm::Right), ("left", Arm::Left)];
    for (h, (name, arm)) in hands.into_iter().enumerate() {
        let mm = 500.0 * model.arm(arm).workspace().height();
        for (k, w) in windows.iter().enumerate() {
            let (from, to) = w.steady();
            waves[h][k] = wave(&series(&ticks, from, to, |t| {
                t.measured.get(2 * h + 1).copied()
            }));
        }
        // The beat's amplitude: its fundamental over whole periods of the window.
        let beat = |k: usize, pick: &dyn Fn(&Recorded) -> Option<f64>| match waves[h][k] {
            Some(w) => {
                let (from, to) = windows[k].steady();
                let points = series(&ticks, from, to, pick);
                let omega = TAU * w.frequency_hz;
                fundamental(&points, |t| omega * t, w.first, w.last).0 * mm
            }
            None => f64::NAN,
        };
        let learned = beat(0, &|t: &Recorded| t.y.get(2 * h + 1).copied());
        let hz = |k: usize| waves[h][k].map_or(f64::NAN, |w: Wave| w.frequency_hz);
        let half = |k: usize| beat(k, &|t: &Recorded| t.measured.get(2 * h + 1).copied());
        let asked_half = demo_half(h) * mm;
        checks.push(check(
            &format!("{name} hand: replayed beat frequency (Hz) against the demonstration's"),
            demo_hz,
            hz(0),
            FREQUENCY_TOLERANCE * demo_hz,
        ));
        checks.push(check(
            &format!(
                "{name} hand: replayed beat amplitude (mm, fundamental) against the \
                 demonstration's"
            ),
            asked_half,
            half(0),
            AMPLITUDE_TOLERANCE * asked_half,
        ));
        checks.push(check(
            &format!("{name} hand: Ω ×2, frequency ratio"),
            2.0,
            hz(1) / hz(0),
            2.0 * RATIO_TOLERANCE,
        ));
        checks.push(check(
            &format!("{name} hand: r ×1.3, amplitude ratio"),
            1.3,
            half(2) / half(0),
            1.3 * RATIO_TOLERANCE * 2.0,
        ));
        figures.push(json!({
            "hand": name, "windows": [replay.name, fast.name, wide.name],
            "frequency_hz": [hz(0), hz(1), hz(2)], "amplitude_mm": [half(0), half(1), half(2)],
            "demonstration": {"frequency_hz": demo_hz, "amplitude_mm": asked_half},
            "learned_amplitude_mm": learned,
        }));
    }
    let mut differences = Vec::new();
    for (k, w) in windows.iter().enumerate().take(2) {
        let (from, to) = w.steady();
        let difference = match waves[0][k] {
            Some(right) => {
                let omega = TAU * right.frequency_hz;
                let phase = |h: usize| {
                    let points = series(&ticks, from, to, |t| t.measured.get(2 * h + 1).copied());
                    fundamental(&points, |t| omega * t, right.first, right.last).1
                };
                phase_distance(phase(0), phase(1))
            }
            None => f64::NAN,
        };
        differences.push(json!({"window": w.name, "rad": difference}));
        checks.push(check(
            &format!("hands' phase difference (rad), {}", w.name),
            PI,
            difference,
            PHASE_TOLERANCE,
        ));
    }
    safety_checks(&sim_report, &last, &mut checks);
    let mut extra = serde_json::Map::new();
    extra.insert("lock_s".into(), json!(first_lock));
    extra.insert("settled_s".into(), json!(settled));
    extra.insert("omega_learned".into(), json!(replaying.omega));
    extra.insert("hands".into(), Value::Array(figures));
    extra.insert("phase_difference".into(), Value::Array(differences));
    extra.insert("status".into(), json!(last));
    extra.insert("simulator".into(), json!(sim_report));
    extra.insert(
        "primitive".into(),
        json!(store.join("drumming.json").display().to_string()),
    );
    match (first_lock, settled) {
        (Some(l), Some(s)) => println!(
            "learning: locked {l:.1} s after the first sample; settled at {s:.1} s; Ω learned \
             {omega0:.4} rad/s ({:.3} Hz), the demonstration's {demo_hz:.3} Hz",
            omega0 / TAU
        ),
        _ => println!(
            "learning: not settled within {:.0} s; replaying what was learned",
            args.lock_timeout
        ),
    }
    finish(args, Scenario::Drumming, checks, extra)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_has_its_frequency_half_width_and_phase() {
        let (f, a, p) = (0.8, 0.3, 1.1);
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                let t = 0.01 * k as f64;
                (t, a * (TAU * f * t + p).cos())
            })
            .collect();
        let w = wave(&points).unwrap();
        assert!((w.frequency_hz - f).abs() < 1e-3, "{w:?}");
        assert!((w.half_width - a).abs() < 0.01 * a, "{w:?}");
        let (amplitude, phase) = fundamental(&points, |t| TAU * f * t, w.first, w.last);
        assert!((amplitude - a).abs() < 0.01 * a, "{amplitude}");
        assert!(phase_distance(phase, p) < 0.01, "{phase}");
        assert!((phase_distance(0.1, 0.1 + PI) - PI).abs() < 1e-12);
        assert!((phase_distance(-3.0, 3.0) - (TAU - 6.0)).abs() < 1e-12);
    }

    #[test]
    fn a_check_is_ok_within_its_tolerance_and_never_for_nan() {
        assert_eq!(check("x", 1.0, 1.05, 0.1)["ok"], true);
        assert_eq!(check("x", 1.0, 1.2, 0.1)["ok"], false);
        assert_eq!(check("x", 1.0, f64::NAN, 0.1)["ok"], false);
    }
}
