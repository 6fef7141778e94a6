//! Fig. 15: a hand-generated 2-D movement (a horizontal figure-8: x at the hand's tempo, y at
//! twice it, with the tempo and size wandering by 5 % and 10 %) learned continuously, one clock
//! per DOF (Fig. 17, centre): each clock finds its own DOF's frequency, in a ratio of 2.

use super::{PAPER, ROBUST, num, reference, relative_error, slice, time_panel};
use crate::measure::{mean, peak, spectrum, within};
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::params::ClockMode;
use rhythm_plot::figure::{Axis, Color, Figure, Line, Panel, Series};
use rhythm_signals::{HandMotion, HandParams, Shape};
use std::f64::consts::TAU;

const SECONDS: f64 = 30.0;
/// The seed of the hand's jitter and noise.
pub const SEED: u64 = 15;
/// The window drawn, s, as the paper's "two seconds".
const SHOWN: f64 = 2.0;

/// Regenerates Fig. 15.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let params = HandParams::default();
    let hand = HandMotion::new(Shape::Figure8, params, SEED)?;
    // In units of the amplitude about the centre, as the daemon's input normalisation feeds it.
    let scale = params.amplitude;
    let signal = |t: f64, out: &mut [f64]| {
        let [x, y] = hand.sample(t);
        out[0] = (x - params.center[0]) / scale;
        out[1] = (y - params.center[1]) / scale;
    };
    // The same figure-8 without the hand's wander and noise: what the wander costs.
    let steady = HandMotion::new(Shape::Figure8, params.exact(), SEED)?;
    let steady_signal = |t: f64, out: &mut [f64]| {
        let [x, y] = steady.sample(t);
        out[0] = (x - params.center[0]) / scale;
        out[1] = (y - params.center[1]) / scale;
    };
    let mut runs = Vec::new();
    for (name, mut p, exact) in [
        ("paper's pool", paper(), false),
        ("robust default", robust(), false),
        (
            "robust default, the same figure-8 without wander or noise",
            robust(),
            true,
        ),
    ] {
        p.clock.mode = ClockMode::PerDof;
        let mut learner = Learner::new(&p, 2)?;
        let mut run = Run::new(&learner);
        if exact {
            learn(&mut learner, &mut run, SECONDS, steady_signal)?;
        } else {
            learn(&mut learner, &mut run, SECONDS, signal)?;
        }
        runs.push((name, run, exact));
    }
    let pool = &runs[0].1;
    let t = &pool.t;
    let from = SECONDS - SHOWN;
    let w = pool.at(from);
    let plane = |v: &[Vec<f64>]| -> Vec<(f64, f64)> {
        v[0][w..]
            .iter()
            .zip(&v[1][w..])
            .map(|(&x, &y)| (x, y))
            .collect()
    };
    let truth_x: Vec<(f64, f64)> = t.iter().map(|&t| (t, TAU * hand.frequency(t))).collect();
    let truth_y: Vec<(f64, f64)> = truth_x.iter().map(|&(t, w)| (t, 2.0 * w)).collect();
    let mut frequencies = time_panel("learned frequencies Ω_x and Ω_y", "Ω [rad/s]")
        .y_range(0.0, 25.0)
        .series(reference("2π f(t), 4π f(t) of the hand", truth_x))
        .series(reference("", truth_y));
    for ((name, run, _), color) in runs.iter().zip([PAPER, ROBUST]) {
        frequencies = frequencies
            .series(
                Series::line(format!("{name}: Ω_x"), Series::zip(&run.t, &run.omega[0]))
                    .color(color),
            )
            .series(
                Series::line(format!("{name}: Ω_y"), Series::zip(&run.t, &run.omega[1]))
                    .color(color)
                    .style(Line::Dotted),
            );
    }
    let freqs: Vec<f64> = (1..=500).map(|k| k as f64 * 0.01).collect();
    let mut power = Panel::new("power spectrum of the input, 0–30 s")
        .x_label("f [Hz]")
        .y_label("power");
    let mut peaks = [0.0; 2];
    for (d, (name, color)) in [("x", Color::nth(0)), ("y", Color::nth(1))]
        .into_iter()
        .enumerate()
    {
        let p = spectrum(t, &pool.demo[d], 0.0, SECONDS, &freqs);
        peaks[d] = peak(&freqs, &p);
        power = power
            .series(Series::line(format!("input {name}"), Series::zip(&freqs, &p)).color(color));
    }
    let mut time = Panel::new(format!(
        "input (dashed) and learned (solid), last {SHOWN} s, paper's pool"
    ))
    .x_label("t [s]")
    .y_label("position [amplitudes]");
    for (d, name) in ["x", "y"].into_iter().enumerate() {
        time = time
            .series(Series::demo(
                if d == 0 { "input" } else { "" },
                slice(t, &pool.demo[d], from, SECONDS),
            ))
            .series(
                Series::line(
                    format!("learned {name}"),
                    slice(t, &pool.y[d], from, SECONDS),
                )
                .color(Color::nth(d)),
            );
    }
    let figure = Figure::new(
        "Fig. 15: a hand-generated figure-8, learned continuously with a clock per DOF",
    )
    .panel(
        Panel::new(format!(
            "x–y: input (dashed) and learned (solid), last {SHOWN} s, paper's pool"
        ))
        .x_label("x [amplitudes]")
        .y_label("y [amplitudes]")
        .equal_aspect()
        .series(Series::demo("input", plane(&pool.demo)))
        .series(Series::line("learned", plane(&pool.y)).color(PAPER)),
    )
    .panel(frequencies)
    .panel(time)
    .panel(power.marker(Axis::X, peaks[0], Color::GREY, "").marker(
        Axis::X,
        peaks[1],
        Color::GREY,
        "",
    ));
    let true_omega = mean(t, &truth(&hand, t), SECONDS - 10.0, SECONDS);
    let mut claims = vec![Claim::reported(
        "the input's spectral peaks, x and y (the hand's mean tempo over the last 10 s)",
        "the power spectrum, bottom right",
        format!(
            "{} and {} ({})",
            num(peaks[0], 3, "Hz"),
            num(peaks[1], 3, "Hz"),
            num(true_omega / TAU, 3, "Hz")
        ),
    )];
    for (name, run, exact) in &runs {
        let tempo = if *exact {
            TAU * params.frequency
        } else {
            true_omega
        };
        let (wx, wy) = (
            mean(&run.t, &run.omega[0], SECONDS - 10.0, SECONDS),
            mean(&run.t, &run.omega[1], SECONDS - 10.0, SECONDS),
        );
        claims.push(Claim::judged(
            format!("{name}: Ω_y / Ω_x, means over the last 10 s (2 within 2 %)"),
            "\"the system has found that Ω_x ≅ 2Ω_y\" (the paper's x is our y)",
            format!(
                "{} / {} = {:.4}",
                num(wy, 3, ""),
                num(wx, 3, "rad/s"),
                wy / wx
            ),
            within(wy / wx, 2.0, 0.02),
        ));
        claims.push(Claim::judged(
            format!("{name}: Ω_x against the hand's tempo 2π f(t), means over the last 10 s (within 2 %)"),
            "\"the top-right plot shows the learned frequencies\"",
            format!("{} vs {}", num(wx, 3, ""), num(tempo, 3, "rad/s")),
            within(wx, tempo, 0.02),
        ));
        let (ex, ey) = (
            relative_error(run, 0, SECONDS - 10.0, SECONDS),
            relative_error(run, 1, SECONDS - 10.0, SECONDS),
        );
        claims.push(Claim::reported(
            format!("{name}: RMS of input − learned over the last 10 s, x and y, relative to each's spread"),
            "\"as the signal is constantly adapting, the reproduced trajectory is not stationary\"",
            format!("{:.2} % and {:.2} %", 100.0 * ex, 100.0 * ey),
        ));
    }
    Ok(Reproduction {
        id: "fig15",
        title: format!(
            "Fig. 15: a hand-like figure-8 (seed {SEED}), a clock per DOF (paper's pool; robust default beside, with and without the hand's wander)"
        ),
        figure,
        claims,
    })
}

/// 2π f(t) of the hand at each tick.
fn truth(hand: &HandMotion, t: &[f64]) -> Vec<f64> {
    t.iter().map(|&t| TAU * hand.frequency(t)).collect()
}
