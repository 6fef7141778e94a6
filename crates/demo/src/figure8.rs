//! The figure-8 demonstration: a hand-like, mouse-like figure-8 (2 DOF, task space → the right
//! hand) is fed until the learner has settled; then replay, Ω ×2, r ×1.5 and g moved, each for a
//! phase, measured at the hand from the recording and judged: frequency ×2 ± 2 %, half-width
//! ×1.5 ± 5 %, centre moved ± 3 mm.
//!
//! The daemon learns each DOF's range from the demonstration (the default, as for any user's
//! feeder in pixels): the figure-8 spans half the arm's workspace rectangle, so that the
//! half-width ×1.5 and the centre shift stay inside it. A movement asked beyond the rectangle
//! is clamped at its edge, where the joints' velocity limits also bend the hand's path.

use crate::measure::wave;
use crate::report::{Check, ScenarioReport};
use crate::rig::{MIN_LEARN_S, Options, Setup, Started, Window, hand_dofs, start};
use anyhow::Result;
use rhythm_daemon::daemon::Addrs;
use rhythm_daemon::record::Recorded;
use rhythm_robot::Arm;
use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
use rhythm_sim::SimConfig;
use rhythm_wire::{Command, Mode, Modulation};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Instant;

/// How far the frequency ratio may land from ×2, relative.
pub const FREQUENCY_TOLERANCE: f64 = 0.02;
/// How far the half-width ratio may land from ×1.5, relative.
pub const HALF_WIDTH_TOLERANCE: f64 = 0.05;
/// How far the centre's shift may land from the one asked, mm.
pub const CENTRE_TOLERANCE_MM: f64 = 3.0;
/// The anchor's shift of the last phase, in DOF units.
const G_SHIFT: f64 = 0.3;

/// The figures of a figure-8 run beside a scenario's own.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    /// Ω of each clock as the replay began, rad/s.
    pub omega_learned: Vec<f64>,
    /// The demonstration's mean Ω over the 2 s before the switch to replay, rad/s.
    pub omega_true: f64,
    /// The demonstration's nominal Ω, rad/s.
    pub omega_nominal: f64,
    /// The learning error per DOF as the replay began (RMS over 1 s, normalised units).
    pub learning_error: Vec<f64>,
    /// What the hand did in each phase.
    pub phases: Vec<Phase>,
    /// Checkpoints the daemon wrote.
    pub checkpoints: u64,
    /// The modulations' verdict, unless a phase had too little data.
    pub modulation: Option<Modulated>,
    /// Whether the modulations landed as asked (the same as `ok`).
    pub passed: bool,
}

/// One phase of the replay: what was commanded, and what the hand did after its transition.
#[derive(Debug, Clone, Serialize)]
pub struct Phase {
    /// The phase.
    pub name: &'static str,
    /// Its command, as `rhythm ctl` writes it.
    pub command: String,
    /// The hand's x frequency, Hz.
    pub frequency_hz: Option<f64>,
    /// The hand's x half-width, mm.
    pub half_width_mm: Option<f64>,
    /// The centre of the hand's path (y, z), mm.
    pub centre_mm: Option<[f64; 2]>,
}

/// The modulations measured against what was asked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Modulated {
    /// x frequency in the Ω ×2 phase over that in replay.
    pub frequency_ratio: f64,
    /// Within [`FREQUENCY_TOLERANCE`] of 2.
    pub frequency_ok: bool,
    /// x half-width in the r ×1.5 phase over that in replay.
    pub half_width_ratio: f64,
    /// Within [`HALF_WIDTH_TOLERANCE`] of 1.5.
    pub half_width_ok: bool,
    /// The centre's shift in the g phase from replay (y, z), mm.
    pub centre_moved_mm: [f64; 2],
    /// The shift asked (y, z), mm.
    pub centre_asked_mm: [f64; 2],
    /// Within [`CENTRE_TOLERANCE_MM`] on both axes.
    pub centre_ok: bool,
}

impl Modulated {
    /// Whether every modulation landed.
    pub fn ok(&self) -> bool {
        self.frequency_ok && self.half_width_ok && self.centre_ok
    }
}

/// A figure-8 run: its report and the recording's path and ticks.
#[derive(Debug, Clone)]
pub struct Run {
    /// The report.
    pub report: ScenarioReport<Figures>,
    /// The recording and its tick count, if the daemon recorded.
    pub recorded: Option<(PathBuf, u64)>,
}

/// Runs the figure-8 demonstration of `params` on `setup` (its input set to [`hand_dofs`]);
/// `started` is told the daemon's ports and the joint server's as soon as the feeder runs.
pub fn run(
    mut setup: Setup,
    options: &Options,
    params: HandParams,
    started: impl FnOnce(&Addrs, SocketAddr),
) -> Result<Run> {
    hand_dofs(&mut setup.daemon);
    let recording = setup.recording("figure8")?;
    let Started {
        mut rig,
        addrs,
        sim_addr,
        control,
        model,
        ..
    } = start(setup, SimConfig::default(), false)?;

    let motion = HandMotion::new(Shape::Figure8, params, options.seed)?;
    let fed_at = Instant::now();
    rig.feed(addrs.input, Synth::Hand(motion.clone()));
    started(&addrs, sim_addr);

    // Learn until locked: every clock locked, and staying so.
    let settled = control.settle(fed_at, MIN_LEARN_S, options.lock_timeout_s, false)?;
    let learned = control.status()?;
    let switch_feed_s = fed_at.elapsed().as_secs_f64();
    control.send(Command::SetMode(Mode::Replay))?;
    // What the replay runs at: Ω is the tempo of the last locked periods (the learner follows the
    // hand's wander while learning, and a replay continues at its mean), and the anchors are the
    // learned g of each DOF: `g` of a modulation is one anchor for every DOF, so each DOF's centre
    // moves by the new anchor less its own.
    let replaying = control.status()?;
    let omega0 = replaying.omega[0];
    let g_base = &replaying.g;
    let g0 = g_base.iter().sum::<f64>() / g_base.len().max(1) as f64;
    let moved = |d: usize| g0 + G_SHIFT - g_base.get(d).copied().unwrap_or(g0);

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
                g: Some(g0 + G_SHIFT),
            }),
            format!("set r=1 g={:.3}", g0 + G_SHIFT),
        ),
    ];
    let mut windows = Vec::new();
    for (name, modulation, command) in plan {
        if let Some(m) = modulation {
            control.send(Command::Modulate(m))?;
        }
        windows.push((Window::hold(name, options.phase_s), command));
    }
    let finished = rig.finish(&control, "figure8", &recording)?;

    // What the arm did, from the recording.
    let plane = model.arm(Arm::Right).workspace();
    let scale_mm = (500.0 * plane.width(), 500.0 * plane.height());
    let motions: Vec<Option<Motion>> = windows
        .iter()
        .map(|(w, _)| measure(&finished.ticks, w, scale_mm))
        .collect();
    let shift_mm = (moved(0) * scale_mm.0, moved(1) * scale_mm.1);
    let modulation = modulated(&motions, shift_mm);
    let passed = modulation.is_some_and(|m| m.ok());
    let phases = windows
        .into_iter()
        .zip(&motions)
        .map(|((w, command), m)| Phase {
            name: w.name,
            command,
            frequency_hz: m.map(|m| m.frequency_hz),
            half_width_mm: m.map(|m| m.half_width_mm),
            centre_mm: m.map(|m| [m.centre_mm.0, m.centre_mm.1]),
        })
        .collect();
    // The demonstration's mean Ω over the last 2 s before the switch (its tempo wanders by ± 5 %
    // over 4 to 20 cycles, and the learner follows it).
    let omega_true = (motion.phase(switch_feed_s) - motion.phase(switch_feed_s - 2.0)) / 2.0;
    let checkpoints = finished.summary.checkpoints;
    let recorded = finished.summary.recorded.clone();
    let checks = checks(&motions, shift_mm);
    let report = ScenarioReport::new(
        "figure8",
        passed,
        checks,
        settled,
        finished,
        Figures {
            omega_learned: replaying.omega,
            omega_true,
            omega_nominal: std::f64::consts::TAU * params.frequency,
            learning_error: learned.learning_error,
            phases,
            checkpoints,
            modulation,
            passed,
        },
    );
    Ok(Run { report, recorded })
}

/// What the arm did in a phase, from the recorded ỹ (the measured hand in DOF units).
#[derive(Debug, Clone, Copy)]
struct Motion {
    frequency_hz: f64,
    half_width_mm: f64,
    centre_mm: (f64, f64),
}

fn measure(ticks: &[Recorded], window: &Window, scale_mm: (f64, f64)) -> Option<Motion> {
    let (from, to) = window.steady();
    let points: Vec<(f64, f64, f64)> = ticks
        .iter()
        .filter(|t| t.time_ns >= from && t.time_ns < to)
        .filter_map(|t| match t.measured.as_slice() {
            [u, v, ..] if u.is_finite() && v.is_finite() => Some((t.time_ns as f64 * 1e-9, *u, *v)),
            _ => None,
        })
        .collect();
    let uw: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
    let w = wave(&uw)?;
    // The centre over whole periods (between the first and the last crossing): a window's
    // partial period would move the mean by a part of the amplitude.
    let whole: Vec<&(f64, f64, f64)> = points
        .iter()
        .filter(|p| p.0 >= w.first && p.0 <= w.last)
        .collect();
    let k = whole.len().max(1) as f64;
    let centre_u = whole.iter().map(|p| p.1).sum::<f64>() / k;
    let centre_v = whole.iter().map(|p| p.2).sum::<f64>() / k;
    Some(Motion {
        frequency_hz: w.frequency_hz,
        half_width_mm: w.half_width * scale_mm.0,
        centre_mm: (centre_u * scale_mm.0, centre_v * scale_mm.1),
    })
}

/// The hand in the four phases: replay, Ω ×2, r ×1.5, g moved.
type Measured = (Motion, Motion, Motion, Motion);

/// The four phases, unless one had too little data.
fn measured(motions: &[Option<Motion>]) -> Option<Measured> {
    match motions {
        [Some(base), Some(fast), Some(wide), Some(moved), ..] => {
            Some((*base, *fast, *wide, *moved))
        }
        _ => None,
    }
}

/// The modulations measured against what was asked, unless a phase had too little data.
fn modulated(motions: &[Option<Motion>], shift_mm: (f64, f64)) -> Option<Modulated> {
    let (base, fast, wide, moved) = measured(motions)?;
    let frequency_ratio = fast.frequency_hz / base.frequency_hz;
    let half_width_ratio = wide.half_width_mm / base.half_width_mm;
    let moved_mm = [
        moved.centre_mm.0 - base.centre_mm.0,
        moved.centre_mm.1 - base.centre_mm.1,
    ];
    Some(Modulated {
        frequency_ratio,
        frequency_ok: (frequency_ratio / 2.0 - 1.0).abs() <= FREQUENCY_TOLERANCE,
        half_width_ratio,
        half_width_ok: (half_width_ratio / 1.5 - 1.0).abs() <= HALF_WIDTH_TOLERANCE,
        centre_moved_mm: moved_mm,
        centre_asked_mm: [shift_mm.0, shift_mm.1],
        centre_ok: (moved_mm[0] - shift_mm.0).abs() <= CENTRE_TOLERANCE_MM
            && (moved_mm[1] - shift_mm.1).abs() <= CENTRE_TOLERANCE_MM,
    })
}

/// The modulation check as the scenarios' `checks`.
fn checks(motions: &[Option<Motion>], shift_mm: (f64, f64)) -> Vec<Check> {
    let Some((base, fast, wide, moved)) = measured(motions) else {
        return vec![Check::new(
            "every phase measured",
            4.0,
            motions.iter().filter(|m| m.is_some()).count() as f64,
            0.0,
        )];
    };
    vec![
        Check::new(
            "Ω ×2: x frequency ratio",
            2.0,
            fast.frequency_hz / base.frequency_hz,
            2.0 * FREQUENCY_TOLERANCE,
        ),
        Check::new(
            "r ×1.5: x half-width ratio",
            1.5,
            wide.half_width_mm / base.half_width_mm,
            1.5 * HALF_WIDTH_TOLERANCE,
        ),
        Check::new(
            "g: centre moved along y, mm",
            shift_mm.0,
            moved.centre_mm.0 - base.centre_mm.0,
            CENTRE_TOLERANCE_MM,
        ),
        Check::new(
            "g: centre moved along z, mm",
            shift_mm.1,
            moved.centre_mm.1 - base.centre_mm.1,
            CENTRE_TOLERANCE_MM,
        ),
    ]
}
