//! Kinesthetic teaching (Sect. 5.3): the daemon switches to teach; the joint server enters guided
//! mode and a simulated hand (`[sim.teacher]`) moves the right arm's shoulder pitch and elbow so
//! that the hand draws a vertical circle at 0.75 Hz with a human's tempo wander. The daemon
//! learns the measured joints in joint space (no inverse kinematics) until every clock has
//! locked, then replays on the same joints, stiff again, and doubles Ω. Checks, per taught joint:
//! the replayed frequency and amplitude against the taught ones (measured on the joints), Ω ×2,
//! that the replay starts from the measured posture, and that no target was clamped.

use crate::measure::{Wave, series, wave};
use crate::report::{
    AMPLITUDE_TOLERANCE, Check, FREQUENCY_TOLERANCE, RATIO_TOLERANCE, ScenarioReport, all_ok,
    safety_checks,
};
use crate::rig::{Doubled, MIN_LEARN_S, Options, Setup, Started, TRANSITION_S, Window, start};
use anyhow::{Result, bail};
use rhythm_daemon::config::{DofSource, JointMap, Space};
use rhythm_daemon::daemon::Addrs;
use rhythm_sim::{SimConfig, TeacherConfig};
use rhythm_wire::{Command, Mode};
use serde::Serialize;
use std::time::{Duration, Instant};

/// The first replayed target against the measured posture, rad.
const START_TOLERANCE: f64 = 0.05;

/// The taught joints (index, name, the joint map's scale and offset): right shoulder pitch and
/// elbow, as the default joint map.
const TAUGHT: [(usize, &str, f64, f64); 2] =
    [(0, "r_shoulder_pitch", 0.6, 0.6), (3, "r_elbow", 0.5, -0.8)];

/// An error unless each of `options`' phases holds two cycles of the 0.75 Hz movement after its
/// transition, to measure one.
pub fn check(options: &Options) -> Result<()> {
    if options.phase_s < 5.0 {
        bail!(
            "--phase must be at least 5 s for the kinesthetic scenario (two cycles of the \
             0.75 Hz movement after each switch's {TRANSITION_S} s transition), got {}",
            options.phase_s
        );
    }
    Ok(())
}

/// The simulated hand that guides the arm.
pub fn teacher(seed: u64) -> TeacherConfig {
    TeacherConfig {
        enabled: true,
        seed,
        ..TeacherConfig::default()
    }
}

/// The figures of a kinesthetic run beside a scenario's own.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    /// Ω of clock 0 as the replay began, rad/s.
    pub omega_learned: f64,
    /// Each taught joint in teach, replay and Ω ×2.
    pub joints: Vec<Joint>,
    /// Where the learned primitive was saved.
    pub primitive: String,
}

/// A taught joint's figures in each window.
#[derive(Debug, Clone, Serialize)]
pub struct Joint {
    /// The joint's index.
    pub joint: usize,
    /// Its name.
    pub name: &'static str,
    /// The windows the figures are of, in order.
    pub windows: [&'static str; 3],
    /// Its frequency in each window, Hz.
    pub frequency_hz: [f64; 3],
    /// Its half-width in each window, rad.
    pub amplitude_rad: [f64; 3],
}

/// Runs the kinesthetic demonstration on `setup` (its input and mapping set to the taught
/// joints); `started` is told the daemon's ports as soon as they run.
pub fn run(
    mut setup: Setup,
    options: &Options,
    started: impl FnOnce(&Addrs),
) -> Result<ScenarioReport<Figures>> {
    check(options)?;
    let recording = setup.recording("kinesthetic")?;
    let primitive = setup.store.join("kinesthetic.json");
    let d = &mut setup.daemon;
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
    let sim_config = SimConfig {
        teacher: teacher(options.seed),
        ..SimConfig::default()
    };
    let Started {
        mut rig,
        control,
        addrs,
        ..
    } = start(setup, sim_config, false)?;
    started(&addrs);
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
    let settled = control.settle(
        taught_at,
        MIN_LEARN_S + rhythm_sim::teacher::RAMP_S,
        options.lock_timeout_s,
        true,
    )?;
    let switch_ns = crate::rig::wall_ns();
    let Doubled {
        omega0,
        replay,
        fast,
        ..
    } = control.replay_and_double(options.phase_s)?;
    let finished = rig.finish(&control, "kinesthetic", &recording)?;
    let ticks = &finished.ticks;

    // What was taught: the measured joints over the last seconds of teaching.
    let taught_ns = (options.phase_s.min(4.0) * 1e9) as u64;
    let taught = Window {
        name: "teach",
        from_ns: switch_ns.saturating_sub(taught_ns),
        to_ns: switch_ns,
    };
    let mut checks = Vec::new();
    let mut joints = Vec::new();
    for &(joint, name, _, _) in &TAUGHT {
        let at = |w: (u64, u64)| {
            wave(&series(ticks, w.0, w.1, |t| {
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
        checks.push(Check::new(
            format!("{name}: replayed frequency (Hz) against the taught"),
            hz(t),
            hz(r),
            FREQUENCY_TOLERANCE * hz(t),
        ));
        checks.push(Check::new(
            format!("{name}: replayed amplitude (rad) against the taught"),
            half(t),
            half(r),
            AMPLITUDE_TOLERANCE * half(t),
        ));
        checks.push(Check::new(
            format!("{name}: Ω ×2, frequency ratio"),
            2.0,
            hz(f) / hz(r),
            2.0 * RATIO_TOLERANCE,
        ));
        joints.push(Joint {
            joint,
            name,
            windows: [taught.name, replay.name, fast.name],
            frequency_hz: [hz(t), hz(r), hz(f)],
            amplitude_rad: [half(t), half(r), half(f)],
        });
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
    checks.push(Check::new(
        "teach → replay: first target from the measured posture (rad)",
        0.0,
        start_gap,
        START_TOLERANCE,
    ));
    checks.extend(safety_checks(finished.simulator.as_ref(), &finished.last));
    Ok(ScenarioReport::new(
        "kinesthetic",
        all_ok(&checks),
        checks,
        settled,
        finished,
        Figures {
            omega_learned: omega0,
            joints,
            primitive: primitive.display().to_string(),
        },
    ))
}
