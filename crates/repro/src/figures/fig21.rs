//! Fig. 21: two generated 2-D patterns with several frequency components each, learned with
//! N = 100 kernels and a clock per DOF (the middle scheme of Fig. 17), then drawn from replay.
//!
//! The paper does not give its patterns' formulas; these two are chosen to have several
//! components in each DOF with the fundamental in both, at f₀ = 1 Hz (φ = 2π t):
//!
//! * rosette: x = cos φ + 0.5 cos 4φ, y = sin φ − 0.5 sin 4φ (components 1 and 4);
//! * trefoil: x = (sin φ + 2 sin 2φ)/3, y = (cos φ − 2 cos 2φ)/3 (components 1 and 2).

use super::{PAPER, ROBUST, num, time_or_never};
use crate::measure::{mean, settle_time, within};
use crate::run::{Run, learn, replay};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::params::ClockMode;
use rhythm_plot::figure::{Figure, Panel, Series};
use std::f64::consts::TAU;

const LEARN: f64 = 40.0;
const REPLAY: f64 = 3.0;
/// Kernels, as the paper's Fig. 21.
const KERNELS: usize = 100;

/// A pattern: its name and its position at phase φ.
struct Pattern {
    name: &'static str,
    at: fn(f64) -> [f64; 2],
}

const PATTERNS: [Pattern; 2] = [
    Pattern {
        name: "rosette",
        at: |p| {
            [
                p.cos() + 0.5 * (4.0 * p).cos(),
                p.sin() - 0.5 * (4.0 * p).sin(),
            ]
        },
    },
    Pattern {
        name: "trefoil",
        at: |p| {
            [
                (p.sin() + 2.0 * (2.0 * p).sin()) / 3.0,
                (p.cos() - 2.0 * (2.0 * p).cos()) / 3.0,
            ]
        },
    },
];

/// The smallest RMS distance between the replayed curve and the pattern over any phase shift,
/// relative to the pattern's RMS radius.
fn shape_error(run: &Run, from: usize, pattern: &Pattern) -> f64 {
    let radius = (0..1000)
        .map(|k| {
            let [x, y] = (pattern.at)(TAU * k as f64 / 1000.0);
            x * x + y * y
        })
        .sum::<f64>()
        / 1000.0;
    let best = (0..1000)
        .map(|k| {
            let shift = TAU * k as f64 / 1000.0;
            let sq: f64 = (from..run.len())
                .map(|i| {
                    let [x, y] = (pattern.at)(TAU * run.t[i] + shift);
                    (run.y[0][i] - x).powi(2) + (run.y[1][i] - y).powi(2)
                })
                .sum();
            sq / (run.len() - from) as f64
        })
        .fold(f64::INFINITY, f64::min);
    (best / radius).sqrt()
}

/// Regenerates Fig. 21.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut figure = Figure::new("Fig. 21: two 2-D patterns with several components, N = 100, a clock per DOF; drawn from replay")
        .panel_size(560, 340);
    let mut frequency_panels = Vec::new();
    let mut claims = Vec::new();
    for pattern in &PATTERNS {
        let signal = |t: f64, out: &mut [f64]| out.copy_from_slice(&(pattern.at)(TAU * t));
        let mut runs = Vec::new();
        for (name, mut p) in [("paper's pool", paper()), ("robust default", robust())] {
            p.clock.mode = ClockMode::PerDof;
            p.output.n = KERNELS;
            let mut learner = Learner::new(&p, 2)?;
            let mut run = Run::new(&learner);
            learn(&mut learner, &mut run, LEARN, signal)?;
            replay(&mut learner, &mut run, REPLAY, None, |_, _| Ok(()))?;
            runs.push((name, run));
        }
        let outline: Vec<(f64, f64)> = (0..=400)
            .map(|k| {
                let [x, y] = (pattern.at)(TAU * k as f64 / 400.0);
                (x, y)
            })
            .collect();
        let mut plane = Panel::new(format!(
            "{}: the pattern (dashed) and the replay (solid)",
            pattern.name
        ))
        .x_label("x")
        .y_label("y")
        .equal_aspect()
        .series(Series::demo("pattern", outline));
        let mut omega = Panel::new(format!("{}: the chosen fundamental Ω_x, Ω_y", pattern.name))
            .x_label("t [s]")
            .y_label("Ω [rad/s]")
            .y_range(0.0, 20.0);
        for ((name, run), color) in runs.iter().zip([PAPER, ROBUST]) {
            let from = run.at(LEARN);
            let replayed: Vec<(f64, f64)> = (from..run.len())
                .map(|i| (run.y[0][i], run.y[1][i]))
                .collect();
            plane = plane.series(Series::line(format!("{name}, replay"), replayed).color(color));
            for d in 0..2 {
                omega = omega.series(
                    Series::line(
                        if d == 0 {
                            name.to_string()
                        } else {
                            String::new()
                        },
                        Series::zip(&run.t[..from], &run.omega[d][..from]),
                    )
                    .color(color),
                );
            }
            let finals: Vec<f64> = (0..2)
                .map(|d| mean(&run.t, &run.omega[d], LEARN - 10.0, LEARN))
                .collect();
            let settled: Option<f64> = (0..2)
                .map(|d| settle_time(&run.t, &run.omega[d], 0.0, LEARN, 0.02, |_| TAU))
                .try_fold(0.0f64, |a, s| s.map(|s| a.max(s)));
            claims.push(Claim::judged(
                format!(
                    "{}, {name}: Ω_x and Ω_y over the last 10 s of learning (2π within 2 %)",
                    pattern.name
                ),
                "\"the system successfully learned both patterns\"",
                format!(
                    "{} and {} rad/s",
                    num(finals[0], 3, ""),
                    num(finals[1], 3, "")
                ),
                finals.iter().all(|&w| within(w, TAU, 0.02)),
            ));
            claims.push(Claim::reported(
                format!("{}, {name}: both Ω within 2 % of 2π from", pattern.name),
                "\"the frequency adaptation took longer due to the increased complexity of the signal\"",
                time_or_never(settled, 1),
            ));
            let e = shape_error(run, from, pattern);
            claims.push(Claim::judged(
                format!("{}, {name}: replayed shape against the pattern, RMS distance at the best phase over the pattern's RMS radius (below 10 %)", pattern.name),
                "the figure: the replayed patterns match the generated ones",
                format!("{:.2} %", 100.0 * e),
                e < 0.10,
            ));
        }
        figure = figure.panel(plane);
        frequency_panels.push(omega);
    }
    for p in frequency_panels {
        figure = figure.panel(p);
    }
    Ok(Reproduction {
        id: "fig21",
        title: "Fig. 21: two generated 2-D patterns, N = 100, a clock per DOF (paper's pool; robust default beside)".into(),
        figure,
        claims,
    })
}
