//! `rhythm demo`: the whole system in one command. It starts the simulated HOAP-2 arms and the
//! daemon in this process (threads, real UDP on loopback between them), feeds a hand-like,
//! mouse-like figure-8 (2 DOF, task space → the right arm's hand), waits until the learner has
//! locked, switches to replay, modulates Ω ×2, r ×1.5 and g in turn through the control port
//! like `rhythm ctl`, and prints what happened — Ω learned against the true one, the lock time,
//! what the arm did in each phase (measured from the recording), the tracking error, the loop's
//! timing — and where the recording is. It fails (exit status 1) unless the modulations landed
//! at the hand as asked: frequency ×2 ± 2 %, half-width ×1.5 ± 5 %, centre moved ± 3 mm.
//! The run, its measuring and its report are `rhythm_demo::figure8`'s; this module reads the
//! arguments, prints the report and writes it.
//!
//! `--scenario kinesthetic` and `--scenario drumming` are the paper's other demonstrations
//! (Sect. 5.3), in `super::scenario`; every scenario writes `report.json` with `scenario`, `ok`
//! and its `checks` (what, asked, measured, tolerance, ok).

use super::ConfigArgs;
use super::daemon::init_logging;
use anyhow::{Context, Result, bail};
use rhythm_daemon::config::LogConfig;
use rhythm_demo::figure8::{self, CENTRE_TOLERANCE_MM, FREQUENCY_TOLERANCE, HALF_WIDTH_TOLERANCE};
use rhythm_demo::rig::{STEADY_S, Setup};
use rhythm_robot::RobotModel;
use rhythm_signals::HandParams;
use std::path::PathBuf;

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

/// The arm of the daemon's `robot.model` (the bundled HOAP-2 when unset).
pub(crate) fn model(d: &rhythm_daemon::DaemonConfig) -> Result<RobotModel> {
    if d.robot.model.as_os_str().is_empty() {
        return Ok(RobotModel::hoap2());
    }
    let text = crate::bundled::read(&d.robot.model)
        .with_context(|| format!("{}: cannot read", d.robot.model.display()))?;
    Ok(RobotModel::from_toml_str(&text)?)
}

/// Checks that `--out`'s files (the recording, the report, the primitive `primitive`, the
/// checkpoint) are none of the inputs, quiets the log unless asked (RUST_LOG: the report is the
/// output), creates `--out` and returns the rig's setup: the store in `--out/store`, the
/// recording in `--out/demo.mcap`.
pub(super) fn prepare(
    args: &DemoArgs,
    config: &crate::config::Config,
    primitive: &str,
) -> Result<Setup> {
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
    Ok(Setup {
        daemon: config.daemon.clone(),
        learner: config.learner.clone(),
        model: model(&config.daemon)?,
        store,
        recording: Some(recording),
    })
}

/// The run's seed, lock timeout and phases.
pub(super) fn options(args: &DemoArgs) -> rhythm_demo::Options {
    rhythm_demo::Options {
        seed: args.seed,
        lock_timeout_s: args.lock_timeout,
        phase_s: args.phase_seconds,
    }
}

/// A hand's movement as the demo's first line describes it: frequency and size with their
/// wander.
pub(super) fn hand_text(p: &HandParams) -> String {
    format!(
        "{} Hz ± {:.0} %, {} px ± {:.0} %",
        p.frequency,
        100.0 * p.frequency_jitter,
        p.amplitude,
        100.0 * p.amplitude_jitter
    )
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
    if let Some(address) = &args.foxglove {
        config.daemon.foxglove.address = address.clone();
    }
    let setup = prepare(&args, &config, "figure8")?;
    let primitive = setup.store.join("figure8.json");
    // The demonstration: a hand-like figure-8 at 1 Hz ± 5 %, 150 px ± 10 %, 0.5 px of noise.
    let params = HandParams::default();
    let figure8::Run { report, recorded } = figure8::run(
        setup,
        &options(&args),
        params,
        |addrs, sim_addr| {
            if let Some(foxglove) = addrs.foxglove {
                eprintln!("Foxglove: open a connection to ws://{foxglove}");
            }
            println!(
                "rhythm demo: simulated HOAP-2 (joint server {sim_addr}), daemon (input {}, control \
             {}), a hand-like figure-8 fed at 100 Hz: {}, mouse-like, 2 DOF in task space → \
             the right hand",
                addrs.input,
                addrs.control,
                hand_text(&params)
            );
        },
    )?;
    let f = &report.figures;

    println!();
    match (report.lock_s, report.settled_s) {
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
    let omega0 = f.omega_learned[0];
    println!(
        "Ω learned: {:.4} rad/s ({:.4} Hz); the demonstration's: {:.4} rad/s nominal ({} Hz), \
         {:.4} rad/s over the 2 s before the switch: {:+.2} % off",
        omega0,
        omega0 / std::f64::consts::TAU,
        f.omega_nominal,
        params.frequency,
        f.omega_true,
        100.0 * (omega0 / f.omega_true - 1.0)
    );
    for (c, w) in f.omega_learned.iter().enumerate().skip(1) {
        println!(
            "  clock {c}: {w:.4} rad/s = {:.3} × clock 0 (the figure-8's y moves at 2f)",
            w / omega0
        );
    }
    println!(
        "learning error (RMS over 1 s, normalised units): {}",
        f.learning_error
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
    for p in &f.phases {
        match (p.frequency_hz, p.half_width_mm, p.centre_mm) {
            (Some(hz), Some(mm), Some([y, z])) => println!(
                "  {:<8} {:<24} {:>9.3} Hz {:>11.1} mm {:>9.1}, {:>5.1} mm",
                p.name, p.command, hz, mm, y, z
            ),
            _ => println!("  {:<8} {:<24} (too little data)", p.name, p.command),
        }
    }
    let verdict = modulation_text(f.modulation.as_ref());
    println!("  → {verdict}");
    let last = &report.status;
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
    if let Some(r) = &report.simulator {
        println!(
            "the joint server: {} targets received, {} clamped at a limit, command success rate {}",
            r.targets.received,
            r.targets.clamped_position + r.targets.clamped_velocity,
            serde_json::to_value(r.success_rate)?
        );
    }
    let report_path = args.out.join("report.json");
    rhythm_io::AtomicFile::write(&report_path, report.to_json()?.as_bytes())?;
    match &recorded {
        Some((path, n)) => println!(
            "\nrecording: {} ({n} ticks; open it in Foxglove); primitive: {}; report: {}",
            path.display(),
            primitive.display(),
            report_path.display()
        ),
        None => println!("\nreport: {}", report_path.display()),
    }
    if !report.ok {
        bail!("the modulations did not land as asked at the hand: {verdict}");
    }
    Ok(())
}

/// The modulations' verdict as one line.
fn modulation_text(modulation: Option<&figure8::Modulated>) -> String {
    let Some(m) = modulation else {
        return "a phase had too little data to measure".to_owned();
    };
    let mark = |ok: bool| if ok { "ok" } else { "FAILED" };
    format!(
        "frequency ×{:.3} (asked ×2 ± {:.0} %: {}), half-width ×{:.3} (asked ×1.5 ± {:.0} %: {}), \
         centre moved by ({:+.1}, {:+.1}) mm (asked {:+.1}, {:+.1} ± {CENTRE_TOLERANCE_MM:.0} mm: \
         {})",
        m.frequency_ratio,
        100.0 * FREQUENCY_TOLERANCE,
        mark(m.frequency_ok),
        m.half_width_ratio,
        100.0 * HALF_WIDTH_TOLERANCE,
        mark(m.half_width_ok),
        m.centre_moved_mm[0],
        m.centre_moved_mm[1],
        m.centre_asked_mm[0],
        m.centre_asked_mm[1],
        mark(m.centre_ok)
    )
}
