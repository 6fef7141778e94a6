//! Fig. 9: a complex signal with six components, 3 + 2 sin πt + sin 2πt + sin(4πt + π/3) +
//! 0.5 sin 6πt + cos 8πt, fundamental π rad/s, learned with M = 5 oscillators, then replayed
//! (the vertical line marks the switch).

use super::{CLOSE, PAPER, ROBUST, num, reference, relative_error, slice, time_panel};
use crate::measure::{best_lag, mean, std_dev, within};
use crate::run::{Run, learn, replay};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Axis, Color, Figure, Panel, Series};
use std::f64::consts::PI;

const LEARN: f64 = 40.0;
const REPLAY: f64 = 10.0;

/// Regenerates Fig. 9.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let signal = |t: f64, out: &mut [f64]| out[0] = Signal::Fig9.value(t);
    let mut runs = Vec::new();
    let mut fine = robust();
    fine.output.n = 100;
    for (name, params) in [
        ("paper's pool", paper()),
        ("robust default", robust()),
        ("robust default, N = 100", fine),
    ] {
        let mut learner = Learner::new(&params, 1)?;
        let mut run = Run::new(&learner);
        learn(&mut learner, &mut run, LEARN, signal)?;
        replay(&mut learner, &mut run, REPLAY, Some(&signal), |_, _| Ok(()))?;
        runs.push((name, run));
    }
    let end = LEARN + REPLAY;
    let from = LEARN - 6.0;
    let mut figure = Figure::new("Fig. 9: a six-component signal learned, then reproduced")
        .columns(1)
        .panel_size(1100, 260);
    for ((name, run), color) in runs.iter().zip([PAPER, ROBUST, Color::nth(2)]) {
        figure = figure.panel(
            Panel::new(format!(
                "{name}: input (dashed) and output (solid); learning until {LEARN} s, then replay"
            ))
            .x_label("t [s]")
            .y_label("y")
            .marker(Axis::X, LEARN, Color::GREY, "learn → replay")
            .series(Series::demo(
                "y_demo",
                slice(&run.t, &run.demo[0], from, end),
            ))
            .series(Series::line("y", slice(&run.t, &run.y[0], from, end)).color(color)),
        );
    }
    let mut omega = time_panel("fundamental frequency Ω", "Ω [rad/s]")
        .y_range(0.0, 8.0)
        .marker(Axis::X, LEARN, Color::GREY, "")
        .series(reference("π", vec![(0.0, PI), (end, PI)]));
    for ((name, run), color) in runs.iter().zip([PAPER, ROBUST, Color::nth(2)]) {
        omega = omega.series(Series::line(*name, Series::zip(&run.t, &run.omega[0])).color(color));
    }
    figure = figure.panel(omega);
    let mut claims = Vec::new();
    for (name, run) in &runs {
        let (t, w) = (&run.t, &run.omega[0]);
        let (m, s) = (
            mean(t, w, LEARN - 10.0, LEARN),
            std_dev(t, w, LEARN - 10.0, LEARN),
        );
        claims.push(Claim::judged(
            format!("{name}: Ω over the last 10 s of learning, within 2 % of π"),
            "\"the fundamental frequency Ω = π rad/s extracted using M = 5 oscillators\"",
            format!("{} ± {} (std)", num(m, 4, ""), num(s, 4, "rad/s")),
            within(m, PI, 0.02),
        ));
        let at_switch = run.omega[0][run.at(LEARN)];
        claims.push(Claim::reported(
            format!("{name}: Ω at the switch, and its error"),
            "\"at the time of the switching ... it was not exactly at π, thus the slight delay\"",
            format!(
                "{} ({:+.2} %)",
                num(at_switch, 4, "rad/s"),
                100.0 * (at_switch - PI) / PI
            ),
        ));
        let learning = relative_error(run, 0, LEARN - 10.0, LEARN);
        let replaying = relative_error(run, 0, LEARN, end);
        let (lag, _) = best_lag(t, &run.demo[0], &run.y[0], end - 2.0, end, 100);
        claims.push(Claim::judged(
            format!("{name}: RMS of y_demo − y, last 10 s of learning / 10 s of replay, relative to the signal's spread (close: below 10 %)"),
            "\"the input and output signal are almost identical for both cases; a slight shift is present\"",
            format!(
                "{:.1} % / {:.1} %; the shift after 10 s of replay: {}",
                100.0 * learning,
                100.0 * replaying,
                num(lag as f64 * run.dt, 2, "s")
            ),
            learning < CLOSE && replaying < CLOSE,
        ));
    }
    Ok(Reproduction {
        id: "fig9",
        title: "Fig. 9: six components with M = 5, learned then replayed (paper's pool; robust default with N = 25 and 100 beside)".into(),
        figure,
        claims,
    })
}
