//! Fig. 6: the output dynamical system alone, anchored to a clock at the known Ω = 2π rad/s,
//! learning y_demo = sin 2πt + cos 4πt + 0.4 sin 6πt continuously from rest.

use super::{CLOSE, PAPER, num, relative_error, slice, time_panel};
use crate::measure::{best_lag, std_dev};
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::Learner;
use rhythm_learner::kernels::Kernels;
use rhythm_learner::params::CanonicalKind;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Color, Figure, Line, Panel, Series};
use std::f64::consts::{PI, TAU};

const SECONDS: f64 = 20.0;
/// The window drawn, s: learning from rest.
const SHOWN: f64 = 4.0;

/// ẏ_demo of the Fig. 6 signal, exactly.
fn velocity(t: f64) -> f64 {
    TAU * (TAU * t).cos() - 4.0 * PI * (4.0 * PI * t).sin() + 0.4 * 6.0 * PI * (6.0 * PI * t).cos()
}

/// Regenerates Fig. 6.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut params = paper();
    params.canonical.system = CanonicalKind::Fixed;
    params.canonical.fixed.omega = TAU;
    let mut learner = Learner::new(&params, 1)?;
    let mut run = Run::new(&learner);
    learn(&mut learner, &mut run, SECONDS, |t, out| {
        out[0] = Signal::Fig6.value(t)
    })?;
    let t = &run.t;
    let (demo, y) = (&run.demo[0], &run.y[0]);
    let demo_velocity: Vec<f64> = t.iter().map(|&t| velocity(t)).collect();
    let error: Vec<f64> = demo.iter().zip(y).map(|(a, b)| a - b).collect();
    let n = params.output.n;
    let kernels = Kernels::new(n, params.output.width());
    let mut psi = vec![0.0; n];
    let mut activations = vec![Vec::new(); n];
    for (&time, &phase) in t.iter().zip(&run.phase[0]).filter(|(t, _)| **t < 2.0) {
        kernels.eval(phase, &mut psi);
        for (a, &v) in activations.iter_mut().zip(&psi) {
            a.push((time, v));
        }
    }
    let mut kernel_panel = time_panel("kernel functions Ψ_i(Φ(t)), N = 25", "Ψ_i")
        .y_range(0.0, 1.05)
        .no_legend();
    for (i, a) in activations.into_iter().enumerate() {
        kernel_panel = kernel_panel.series(Series::line("", a).color(Color::nth(i)));
    }
    let weights: Vec<(f64, f64)> = learner
        .weights(0)
        .iter()
        .enumerate()
        .map(|(i, &w)| (i as f64 + 1.0, w))
        .collect();
    let r: Vec<(f64, f64)> = slice(t, &vec![learner.output(0).r; t.len()], 0.0, SHOWN);
    let figure = Figure::new("Fig. 6: the output system learning at a known Ω = 2π rad/s")
        .panel(
            time_panel("y: input (dashed) and learned (solid)", "y")
                .series(Series::demo("y_demo", slice(t, demo, 0.0, SHOWN)))
                .series(Series::line("y", slice(t, y, 0.0, SHOWN)).color(PAPER)),
        )
        .panel(
            time_panel("ẏ: input (dashed) and learned (solid)", "ẏ [1/s]")
                .series(Series::demo("ẏ_demo", slice(t, &demo_velocity, 0.0, SHOWN)))
                .series(Series::line("ẏ", slice(t, &run.velocity[0], 0.0, SHOWN)).color(PAPER)),
        )
        .panel(
            time_panel("learning error y_demo − y", "error")
                .series(Series::line("", slice(t, &error, 0.0, SHOWN)).color(PAPER)),
        )
        .panel(kernel_panel)
        .panel(
            time_panel("amplitude parameter r", "r")
                .y_range(0.0, 2.0)
                .series(Series::line("", r).color(PAPER)),
        )
        .panel(
            time_panel("phase Φ", "Φ [rad]").y_range(0.0, TAU).series(
                Series::line(
                    "",
                    Series::wrapped(&t[..run.at(SHOWN)], &run.phase[0][..run.at(SHOWN)]),
                )
                .color(PAPER),
            ),
        )
        .panel(
            Panel::new(format!("learned weights w_i at {SECONDS} s"))
                .x_label("kernel i")
                .y_label("w_i")
                .series(Series::line("", weights.clone()).color(Color::GREY))
                .series(Series::line("", weights).style(Line::Dots).color(PAPER)),
        );
    let signal_rms = std_dev(t, demo, 10.0, SECONDS);
    let e = relative_error(&run, 0, 10.0, SECONDS);
    let (lag, lagged) = best_lag(t, demo, y, 10.0, SECONDS, 10);
    let first = t
        .iter()
        .zip(&error)
        .rev()
        .find(|(_, e)| e.abs() > 0.05 * signal_rms * 2f64.sqrt())
        .map(|(t, _)| *t);
    let claims = vec![
        Claim::judged(
            "RMS of y_demo − y over 10–20 s, relative to the signal's spread (close: below 10 %)",
            "\"the input signal and the reconstructed signal match closely\"",
            format!("{:.2} %", 100.0 * e),
            e < CLOSE,
        ),
        Claim::reported(
            "last time |y_demo − y| exceeds 5 % of the signal's amplitude, learning from rest",
            "the figure shows the match within the first period",
            first.map_or("never".into(), |t| num(t, 2, "s")),
        ),
        Claim::reported(
            "delay of y behind y_demo that fits best, and the RMS left at that delay",
            "(Fig. 7) \"mainly due to a very slight (one or two sample times) delay\"",
            format!(
                "{lag} ticks ({}): RMS {}",
                num(lag as f64 * params.dt * 1e3, 0, "ms"),
                num(lagged, 4, "")
            ),
        ),
    ];
    Ok(Reproduction {
        id: "fig6",
        title: "Fig. 6: the output system at a known Ω = 2π (fixed clock, N = 25, paper's gains)"
            .into(),
        figure,
        claims,
    })
}
