//! Fig. 8: learning while the frequency is still adapting: the paper's pool of five oscillators
//! and the output system together, from rest, on a two-component signal (2π and 4π rad/s).

use super::{
    CLOSE, PAPER, ROBUST, num, reference, relative_error, slice, time_or_never, time_panel,
};
use crate::measure::settle_time;
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::canonical::Canonical;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Figure, Series};
use std::f64::consts::TAU;

const SECONDS: f64 = 30.0;
/// The window drawn, s.
const SHOWN: f64 = 10.0;

/// Regenerates Fig. 8.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let signal = |t: f64, out: &mut [f64]| out[0] = Signal::Fig8.value(t);
    let mut runs = Vec::new();
    let mut pool_frequencies = Vec::new();
    for (name, params) in [("paper's pool", paper()), ("robust default", robust())] {
        let mut learner = Learner::new(&params, 1)?;
        let mut run = Run::new(&learner);
        learn(&mut learner, &mut run, SECONDS, signal)?;
        if let Canonical::Pool(p) = learner.canonical(0) {
            pool_frequencies = p.frequencies().iter().map(|w| w.abs()).collect();
        }
        runs.push((name, run));
    }
    let pool = &runs[0].1;
    let t = &pool.t;
    let squared: Vec<f64> = pool.demo[0]
        .iter()
        .zip(&pool.y[0])
        .map(|(a, b)| (a - b).powi(2))
        .collect();
    let mut omega = time_panel("fundamental frequency Ω", "Ω [rad/s]")
        .y_range(0.0, 15.0)
        .series(reference("2π", vec![(0.0, TAU), (SHOWN, TAU)]));
    for ((name, run), color) in runs.iter().zip([PAPER, ROBUST]) {
        omega = omega
            .series(Series::line(*name, slice(&run.t, &run.omega[0], 0.0, SHOWN)).color(color));
    }
    let figure = Figure::new("Fig. 8: learning combined with frequency adaptation, from rest")
        .panel(
            time_panel("input (dashed) and learned (solid), paper's pool", "y")
                .series(Series::demo("y_demo", slice(t, &pool.demo[0], 0.0, SHOWN)))
                .series(Series::line("y", slice(t, &pool.y[0], 0.0, SHOWN)).color(PAPER)),
        )
        .panel(
            time_panel("squared error (y_demo − y)², paper's pool", "error²")
                .series(Series::line("", slice(t, &squared, 0.0, SHOWN)).color(PAPER)),
        )
        .panel(omega)
        .panel(
            time_panel("phase Φ, paper's pool", "Φ [rad]")
                .y_range(0.0, TAU)
                .series(
                    Series::line(
                        "",
                        Series::wrapped(&t[..pool.at(SHOWN)], &pool.phase[0][..pool.at(SHOWN)]),
                    )
                    .color(PAPER),
                ),
        );
    let mut claims = Vec::new();
    for (name, run) in &runs {
        let settled = settle_time(&run.t, &run.omega[0], 0.0, SECONDS, 0.05, |_| TAU);
        claims.push(Claim::judged(
            format!("{name}: Ω stays within 5 % of 2π from (by 3 s)"),
            "\"the frequency roughly stabilizes within 3 seconds\"",
            time_or_never(settled, 2),
            settled.is_some_and(|s| s <= 3.0),
        ));
        let settled2 = settle_time(&run.t, &run.omega[0], 0.0, SECONDS, 0.02, |_| TAU);
        claims.push(Claim::reported(
            format!("{name}: Ω stays within 2 % of 2π from"),
            "\"roughly ... within 3 seconds\"",
            time_or_never(settled2, 2),
        ));
        let e = relative_error(run, 0, 20.0, SECONDS);
        claims.push(Claim::judged(
            format!("{name}: RMS of y_demo − y over 20–30 s, relative to the signal's spread (close: below 10 %)"),
            "\"the matching of the input and output signal is even faster\"",
            format!("{:.2} %", 100.0 * e),
            e < CLOSE,
        ));
    }
    let mut sorted = pool_frequencies.clone();
    sorted.sort_by(f64::total_cmp);
    claims.push(Claim::reported(
        "paper's pool: the five |ω_i| at 30 s",
        "2π, 4π (the other component) and 22.994 rad/s (an idle oscillator); two on the same component",
        sorted.iter().map(|w| num(*w, 3, "")).collect::<Vec<_>>().join(", ") + " rad/s",
    ));
    Ok(Reproduction {
        id: "fig8",
        title: "Fig. 8: learning while Ω adapts, sin 2πt + cos 4πt (paper's pool, M = 5; robust default beside)".into(),
        figure,
        claims,
    })
}
