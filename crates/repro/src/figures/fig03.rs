//! Fig. 3: one adaptive-frequency oscillator in the feedback loop follows a chirp (20 → 10 rad/s
//! over 16 s), then steps to 22 rad/s at 20 s and to 17 rad/s at 30 s, from ω₀ = 2π.

use super::{PAPER, ROBUST, num, reference, time_or_never, time_panel};
use crate::measure::{extent, settle_time};
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::Learner;
use rhythm_learner::signals::{Signal, fig3_omega};
use rhythm_plot::figure::{Figure, Line, Series};
use std::f64::consts::TAU;

/// Seconds the signal lasts.
const SECONDS: f64 = 40.0;
/// The changes of ω_t and the end of each stretch that follows.
const CHANGES: [(f64, f64, &str); 3] = [
    (16.0, 20.0, "end of the chirp (16 s, → 10 rad/s)"),
    (20.0, 30.0, "step 10 → 22 rad/s (20 s)"),
    (30.0, 40.0, "step 22 → 17 rad/s (30 s)"),
];

/// Regenerates Fig. 3.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut one = paper();
    one.canonical.pool.m = 1;
    one.canonical.pool.omega0 = vec![TAU];
    let signal = |t: f64, out: &mut [f64]| out[0] = Signal::Fig3.value(t);
    let mut runs = Vec::new();
    for (name, params) in [("paper's pool, M = 1", one), ("robust default", robust())] {
        let mut learner = Learner::new(&params, 1)?;
        let mut run = Run::new(&learner);
        learn(&mut learner, &mut run, SECONDS, signal)?;
        runs.push((name, run));
    }
    let t = &runs[0].1.t;
    let omega_t: Vec<(f64, f64)> = t.iter().map(|&t| (t, fig3_omega(t))).collect();
    let mut adaptation = time_panel("frequency adaptation", "ω [rad/s]")
        .series(reference("ω_t of the signal", omega_t));
    for ((name, run), color) in runs.iter().zip([PAPER, ROBUST]) {
        adaptation =
            adaptation.series(Series::line(*name, Series::zip(&run.t, &run.omega[0])).color(color));
    }
    let figure = Figure::new(
        "Fig. 3: frequency adaptation to a chirp and two steps (one oscillator, ω₀ = 2π)",
    )
    .columns(1)
    .panel_size(1100, 280)
    .panel(
        time_panel("input y_demo = sin(∫ω_t dt)", "y_demo").series(
            Series::demo("", Series::zip(t, &runs[0].1.demo[0]))
                .width(1)
                .style(Line::Solid),
        ),
    )
    .panel(adaptation);
    let mut claims = Vec::new();
    for (name, run) in &runs {
        let omega = &run.omega[0];
        for (change, until, what) in CHANGES {
            let settled =
                settle_time(&run.t, omega, change, until, 0.02, fig3_omega).map(|s| s - change);
            claims.push(Claim::judged(
                format!("{name}: Ω within 2 % of ω_t after the {what}, within 5 s"),
                "\"the output frequency stabilizes very quickly at the (changing) target frequency\"",
                format!("after {}", time_or_never(settled, 2)),
                settled.is_some_and(|s| s <= 5.0),
            ));
        }
        let (lo, hi) = extent(
            &run.t,
            &omega
                .iter()
                .zip(&run.t)
                .map(|(w, &t)| w - fig3_omega(t))
                .collect::<Vec<_>>(),
            8.0,
            16.0,
        );
        claims.push(Claim::reported(
            format!("{name}: Ω − ω_t on the chirp, 8–16 s (a ramp of −0.625 rad/s²)"),
            "\"the adaptation is successful for non-stationary signals\"",
            format!("{} … {}", num(lo, 3, ""), num(hi, 3, "rad/s")),
        ));
    }
    Ok(Reproduction {
        id: "fig3",
        title: "Fig. 3: one adaptive oscillator follows a chirp and frequency steps (paper's pool, M = 1; robust default beside)".into(),
        figure,
        claims,
    })
}
