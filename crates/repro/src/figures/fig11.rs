//! Fig. 11: modulation of a learned movement in replay: the baseline g, the frequency Ω and the
//! amplitude r, each changed abruptly, each changing y smoothly (the output system is second
//! order). The movement is sin 2πt + cos 4πt learned by the paper's system for 20 s.

use super::{PAPER, num};
use crate::measure::{extent, largest_step, mean, period, within};
use crate::run::{Run, learned_from_rest, replay};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::Learner;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Axis, Color, Figure, Line, Panel, Series};

const LEARN: f64 = 20.0;
/// Seconds of replay before and after the change.
const BEFORE: f64 = 3.0;
const AFTER: f64 = 5.0;

/// One modulation: its name, and what it does at the change.
struct Modulation {
    name: &'static str,
    apply: fn(&mut Learner) -> Result<(), rhythm_learner::StepError>,
}

/// Regenerates Fig. 11.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let params = paper();
    let learned = learned_from_rest(&params, Signal::Fig8, LEARN)?;
    let omega0 = learned.omega(0);
    let modulations = [
        Modulation {
            name: "the learned signal",
            apply: |_| Ok(()),
        },
        Modulation {
            name: "baseline g: 0 → 1",
            apply: |l| l.set_goal(0, 1.0),
        },
        Modulation {
            name: "frequency Ω doubled",
            apply: |l| l.set_omega(0, 2.0 * l.omega(0)),
        },
        Modulation {
            name: "amplitude r: 1 → 2",
            apply: |l| l.set_amplitude(0, 2.0),
        },
    ];
    let mut runs = Vec::new();
    for m in &modulations {
        let mut learner = learned.clone();
        let mut run = Run::new(&learner);
        let change = BEFORE;
        replay(&mut learner, &mut run, BEFORE + AFTER, None, |t, l| {
            if (t - change).abs() < 0.5 * params.dt {
                (m.apply)(l)
            } else {
                Ok(())
            }
        })?;
        runs.push(run);
    }
    let end = BEFORE + AFTER;
    let mut figure = Figure::new(
        "Fig. 11: modulations of the learned signal in replay (change at the dashed line)",
    )
    .columns(1)
    .panel_size(1000, 200);
    for (m, run) in modulations.iter().zip(&runs) {
        let mut p = Panel::new(m.name)
            .x_label("t [s] of replay")
            .y_label("y")
            .no_legend()
            .series(Series::line("", Series::zip(&run.t, &run.y[0])).color(PAPER));
        if m.name != modulations[0].name {
            p = p.marker(Axis::X, BEFORE, Color::GREY, "").series(
                Series::line("", Series::zip(&runs[0].t, &runs[0].y[0]))
                    .style(Line::Dotted)
                    .color(Color::GREY),
            );
        }
        figure = figure.panel(p);
    }
    let base = &runs[0];
    let t = &base.t;
    let (settled, dt) = (BEFORE + 2.0, params.dt);
    let mut claims = Vec::new();
    let (g, w, r) = (&runs[1], &runs[2], &runs[3]);
    let period_of = |run: &Run| period(&run.t, &run.y[0], settled, end, dt, 0.2, 1.5);
    let two_periods = 2.0 * std::f64::consts::TAU / omega0;
    let shift = mean(t, &g.y[0], settled, settled + two_periods)
        - mean(t, &base.y[0], settled, settled + two_periods);
    claims.push(Claim::judged(
        "g: 0 → 1: shift of the mean of y over two periods, 2 s after the change (1 within 2 %)",
        "\"changing the parameter g ... will smoothly shift the oscillation without modifying the signal shape\"",
        num(shift, 4, ""),
        within(shift, 1.0, 0.02),
    ));
    let (p0, p1) = (period_of(base), period_of(w));
    claims.push(Claim::judged(
        "Ω doubled: period of y before / after (ratio 2 within 1 %)",
        "\"modifying Ω ... corresponds to the changing of the frequency\"",
        format!(
            "{} / {} (ratio {:.4})",
            num(p0, 4, "s"),
            num(p1, 4, "s"),
            p0 / p1
        ),
        within(p0 / p1, 2.0, 0.01),
    ));
    let span = |run: &Run| {
        let (lo, hi) = extent(&run.t, &run.y[0], settled, end);
        hi - lo
    };
    let ratio = span(r) / span(base);
    claims.push(Claim::judged(
        "r: 1 → 2: peak-to-peak of y after / before (2 within 1 %)",
        "\"modifying ... r corresponds to the changing of ... the amplitude of the oscillations\"",
        format!("{ratio:.4}"),
        within(ratio, 2.0, 0.01),
    ));
    for (m, run) in modulations.iter().zip(&runs).skip(1) {
        // The transition is no faster than the new steady movement: no jump, no overshoot of
        // speed (doubling Ω or r doubles the steady speed itself).
        let transition = largest_step(&run.t, &run.y[0], BEFORE - dt, BEFORE + 1.0);
        let modulated = largest_step(&run.t, &run.y[0], end - 2.0, end);
        let steady = modulated.max(largest_step(t, &base.y[0], 0.0, end));
        claims.push(Claim::judged(
            format!("{}: largest change of y in one tick in the second after the change, against the steady movement's largest (no jump)", m.name),
            "\"since our differential equations are of second order, these abrupt changes of parameters result in smooth variations of the trajectory y\"",
            format!("{} vs {}", num(transition, 4, ""), num(steady, 4, "")),
            transition <= 1.01 * steady,
        ));
    }
    Ok(Reproduction {
        id: "fig11",
        title: "Fig. 11: modulating g, Ω and r in replay (sin 2πt + cos 4πt learned by the paper's pool)".into(),
        figure,
        claims,
    })
}
