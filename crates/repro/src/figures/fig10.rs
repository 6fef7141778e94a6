//! Fig. 10: the waveform changes under the learner: sin 4πt, then from t₀ = 10 s a component at
//! half the frequency fades in, sin 4πt + (1 − e^{−0.085 (t − t₀)}) sin 2πt, so the fundamental
//! halves from 4π to 2π rad/s.

use super::{
    CLOSE, PAPER, ROBUST, num, reference, relative_error, slice, time_or_never, time_panel,
};
use crate::measure::{mean, settle_time, within};
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::signals::{FIG10_ONSET, Signal};
use rhythm_plot::figure::{Figure, Line, Panel, Series};
use std::f64::consts::{PI, TAU};

const SECONDS: f64 = 50.0;
/// From when the paper says input and output are almost identical, s.
const MATCHED: f64 = 32.0;

/// Regenerates Fig. 10.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let signal = |t: f64, out: &mut [f64]| out[0] = Signal::Fig10.value(t);
    let mut runs = Vec::new();
    for (name, params) in [("paper's pool", paper()), ("robust default", robust())] {
        let mut learner = Learner::new(&params, 1)?;
        let mut run = Run::new(&learner);
        learn(&mut learner, &mut run, SECONDS, signal)?;
        runs.push((name, run));
    }
    let pool = &runs[0].1;
    let t = &pool.t;
    let truth: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, Signal::Fig10.fundamental(t)))
        .collect();
    let mut omega = time_panel("frequency adaptation: the fundamental Ω", "Ω [rad/s]")
        .y_range(0.0, 16.0)
        .series(reference("fundamental of the signal", truth));
    for ((name, run), color) in runs.iter().zip([PAPER, ROBUST]) {
        omega = omega.series(Series::line(*name, Series::zip(&run.t, &run.omega[0])).color(color));
    }
    let close = |from: f64, name: &str, run: &Run, color| {
        Panel::new(format!("{name}, {from}–{} s", from + 3.0))
            .x_label("t [s]")
            .y_label("y")
            .series(Series::demo(
                "y_demo",
                slice(&run.t, &run.demo[0], from, from + 3.0),
            ))
            .series(Series::line("y", slice(&run.t, &run.y[0], from, from + 3.0)).color(color))
    };
    let figure =
        Figure::new("Fig. 10: the fundamental halves as a lower component fades in (t₀ = 10 s)")
            .panel(close(
                14.0,
                "paper's pool: close-up while the new component grows",
                pool,
                PAPER,
            ))
            .panel(close(
                MATCHED,
                "paper's pool: close-up after the adaptation",
                pool,
                PAPER,
            ))
            .panel(
                time_panel("input y_demo", "y_demo")
                    .series(Series::demo("", Series::zip(t, &pool.demo[0])).style(Line::Solid)),
            )
            .panel(omega)
            .columns(2);
    let mut claims = Vec::new();
    for (name, run) in &runs {
        let before = mean(&run.t, &run.omega[0], FIG10_ONSET - 3.0, FIG10_ONSET);
        claims.push(Claim::judged(
            format!("{name}: Ω over the 3 s before the onset, within 2 % of 4π"),
            "the figure: Ω at 4π rad/s before the change",
            num(before, 3, "rad/s"),
            within(before, 4.0 * PI, 0.02),
        ));
        let settled = settle_time(&run.t, &run.omega[0], FIG10_ONSET, SECONDS, 0.02, |_| TAU);
        claims.push(Claim::reported(
            format!("{name}: Ω within 2 % of 2π from (the new component's amplitude is 1 − e^(−0.085 (t − 10)))"),
            "\"one of the oscillators 'jumps' into another basin of attraction, adapting to a new frequency (2π)\"",
            time_or_never(settled, 1),
        ));
        let e = relative_error(run, 0, MATCHED, SECONDS);
        claims.push(Claim::judged(
            format!("{name}: RMS of y_demo − y after 32 s, relative to the signal's spread (close: below 10 %)"),
            "\"the learned and the demonstration signal are almost identical after t = 32 s\"",
            format!("{:.2} %", 100.0 * e),
            e < CLOSE,
        ));
    }
    Ok(Reproduction {
        id: "fig10",
        title: "Fig. 10: frequency halving as a lower component fades in (paper's pool; robust default beside)".into(),
        figure,
        claims,
    })
}
