//! Two-handed drumming (Sect. 5.3): two hands (the synth's `drumming`, devices 1 and 2)
//! alternate on a vertical beat; four DOF in task space drive both arms (IK per arm) on one
//! common clock. Replay, Ω ×2, r ×1.3. Checks, per hand: frequency and amplitude of the vertical
//! beat against the demonstration's, the hands' phase difference π ± 0.15 rad in replay and after
//! Ω ×2, the frequency ×2 and the amplitude ×1.3, and that no target was clamped.

use crate::measure::{Wave, fundamental, phase_distance, series, wave};
use crate::report::{
    AMPLITUDE_TOLERANCE, Check, FREQUENCY_TOLERANCE, RATIO_TOLERANCE, ScenarioReport, all_ok,
    safety_checks,
};
use crate::rig::{Doubled, MIN_LEARN_S, Options, Setup, Started, Window, start};
use anyhow::Result;
use rhythm_daemon::config::{ArmName, DofSource, Space};
use rhythm_daemon::daemon::Addrs;
use rhythm_daemon::record::Recorded;
use rhythm_robot::Arm;
use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
use rhythm_sim::SimConfig;
use rhythm_wire::{Command, Modulation};
use serde::Serialize;
use std::f64::consts::{PI, TAU};
use std::time::Instant;

/// The hands' phase difference, rad.
const PHASE_TOLERANCE: f64 = 0.15;

/// The figures of a drumming run beside a scenario's own.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    /// Ω of each clock as the replay began, rad/s.
    pub omega_learned: Vec<f64>,
    /// Each hand's beat in replay, Ω ×2 and r ×1.3.
    pub hands: Vec<Hand>,
    /// The hands' phase difference in replay and after Ω ×2.
    pub phase_difference: Vec<PhaseDifference>,
    /// Where the learned primitive was saved.
    pub primitive: String,
}

/// A hand's vertical beat in each window.
#[derive(Debug, Clone, Serialize)]
pub struct Hand {
    /// `right` or `left`.
    pub hand: &'static str,
    /// The windows the figures are of, in order.
    pub windows: [&'static str; 3],
    /// The beat's frequency in each window, Hz.
    pub frequency_hz: [f64; 3],
    /// The beat's amplitude (its fundamental) in each window, mm.
    pub amplitude_mm: [f64; 3],
    /// The demonstration's beat.
    pub demonstration: Beat,
    /// The learned output's amplitude in replay, mm.
    pub learned_amplitude_mm: f64,
}

/// A beat's frequency and amplitude.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Beat {
    /// Hz.
    pub frequency_hz: f64,
    /// mm.
    pub amplitude_mm: f64,
}

/// The hands' phase difference in a window.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PhaseDifference {
    /// The window.
    pub window: &'static str,
    /// |right − left|, wrapped into [0, π], rad.
    pub rad: f64,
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

/// Runs the drumming demonstration of `params` on `setup` (its input and mapping set to both
/// hands); `started` is told the daemon's ports as soon as the feeder runs.
pub fn run(
    mut setup: Setup,
    options: &Options,
    params: HandParams,
    started: impl FnOnce(&Addrs),
) -> Result<ScenarioReport<Figures>> {
    let ranges = drumming_ranges(&params);
    let recording = setup.recording("drumming")?;
    let primitive = setup.store.join("drumming.json");
    let d = &mut setup.daemon;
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
        ..
    } = start(setup, SimConfig::default(), false)?;
    let motion = HandMotion::new(Shape::Drums, params, options.seed)?;
    let fed_at = Instant::now();
    rig.feed(addrs.input, Synth::Drumming(motion.clone()));
    started(&addrs);
    let settled = control.settle(fed_at, MIN_LEARN_S, options.lock_timeout_s, true)?;
    let first_lock = settled.lock_s;
    let switch_s = fed_at.elapsed().as_secs_f64();
    let Doubled {
        replaying,
        omega0,
        replay,
        fast,
    } = control.replay_and_double(options.phase_s)?;
    control.send(Command::Modulate(Modulation {
        omega: Some(omega0),
        r: Some(1.3),
        g: None,
    }))?;
    let wide = Window::hold("r ×1.3", options.phase_s);
    let finished = rig.finish(&control, "drumming", &recording)?;
    let ticks = &finished.ticks;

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
            waves[h][k] = wave(&series(ticks, from, to, |t| {
                t.measured.get(2 * h + 1).copied()
            }));
        }
        // The beat's amplitude: its fundamental over whole periods of the window.
        let beat = |k: usize, pick: &dyn Fn(&Recorded) -> Option<f64>| match waves[h][k] {
            Some(w) => {
                let (from, to) = windows[k].steady();
                let points = series(ticks, from, to, pick);
                let omega = TAU * w.frequency_hz;
                fundamental(&points, |t| omega * t, w.first, w.last).0 * mm
            }
            None => f64::NAN,
        };
        let learned = beat(0, &|t: &Recorded| t.y.get(2 * h + 1).copied());
        let hz = |k: usize| waves[h][k].map_or(f64::NAN, |w: Wave| w.frequency_hz);
        let half = |k: usize| beat(k, &|t: &Recorded| t.measured.get(2 * h + 1).copied());
        let asked_half = demo_half(h) * mm;
        checks.push(Check::new(
            format!("{name} hand: replayed beat frequency (Hz) against the demonstration's"),
            demo_hz,
            hz(0),
            FREQUENCY_TOLERANCE * demo_hz,
        ));
        checks.push(Check::new(
            format!(
                "{name} hand: replayed beat amplitude (mm, fundamental) against the \
                 demonstration's"
            ),
            asked_half,
            half(0),
            AMPLITUDE_TOLERANCE * asked_half,
        ));
        checks.push(Check::new(
            format!("{name} hand: Ω ×2, frequency ratio"),
            2.0,
            hz(1) / hz(0),
            2.0 * RATIO_TOLERANCE,
        ));
        checks.push(Check::new(
            format!("{name} hand: r ×1.3, amplitude ratio"),
            1.3,
            half(2) / half(0),
            1.3 * RATIO_TOLERANCE * 2.0,
        ));
        figures.push(Hand {
            hand: name,
            windows: [replay.name, fast.name, wide.name],
            frequency_hz: [hz(0), hz(1), hz(2)],
            amplitude_mm: [half(0), half(1), half(2)],
            demonstration: Beat {
                frequency_hz: demo_hz,
                amplitude_mm: asked_half,
            },
            learned_amplitude_mm: learned,
        });
    }
    let mut differences = Vec::new();
    for (k, w) in windows.iter().enumerate().take(2) {
        let (from, to) = w.steady();
        let difference = match waves[0][k] {
            Some(right) => {
                let omega = TAU * right.frequency_hz;
                let phase = |h: usize| {
                    let points = series(ticks, from, to, |t| t.measured.get(2 * h + 1).copied());
                    fundamental(&points, |t| omega * t, right.first, right.last).1
                };
                phase_distance(phase(0), phase(1))
            }
            None => f64::NAN,
        };
        differences.push(PhaseDifference {
            window: w.name,
            rad: difference,
        });
        checks.push(Check::new(
            format!("hands' phase difference (rad), {}", w.name),
            PI,
            difference,
            PHASE_TOLERANCE,
        ));
    }
    checks.extend(safety_checks(finished.simulator.as_ref(), &finished.last));
    Ok(ScenarioReport::new(
        "drumming",
        all_ok(&checks),
        checks,
        settled,
        finished,
        Figures {
            omega_learned: replaying.omega,
            hands: figures,
            phase_difference: differences,
            primitive: primitive.display().to_string(),
        },
    ))
}
