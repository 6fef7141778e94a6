//! Fig. 13: the slow-down feedback of eqs. (16)–(17) in replay. The robot follows y exactly
//! (ỹ = y), except from 22.2 s to 23.9 s, when it is held where it was: the phase slows almost
//! to a stop, y stays by ỹ, and after the release the movement goes on from where it stopped,
//! late, without jumping to the unperturbed trajectory. Same movement as Figs. 11–12.

use super::{PAPER, num};
use crate::measure::{extent, largest_step, rms_diff, std_dev};
use crate::run::{Run, learned_from_rest, replay_of};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::phase::wrap_pi;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Color, Figure, Line, Panel, Series};
use std::f64::consts::TAU;

const LEARN: f64 = 20.0;
const REPLAY: f64 = 30.0;
/// The span the robot is held, s of replay (the paper's).
const HELD: (f64, f64) = (22.2, 23.9);
/// The window drawn, s.
const SHOWN: (f64, f64) = (20.0, 27.0);

/// Regenerates Fig. 13.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let params = paper();
    let learned = learned_from_rest(&params, Signal::Fig8, LEARN)?;
    // ỹ of each tick, as the robot reports it.
    let measured = std::cell::RefCell::new(Vec::new());
    let mut held_at = None;
    let perturbed = replay_of(&learned, REPLAY, |t, l| {
        let held = t >= HELD.0 && t < HELD.1;
        let y_tilde = if held {
            *held_at.get_or_insert(l.y(0))
        } else {
            l.y(0)
        };
        measured.borrow_mut().push(y_tilde);
        l.set_measured(0, Some(y_tilde))
    })?;
    let measured = measured.into_inner();
    let free = replay_of(&learned, REPLAY, |_, _| Ok(()))?;
    let t = &perturbed.t;
    let window = |v: &[f64]| super::slice(t, v, SHOWN.0, SHOWN.1);
    let omega = learned.omega(0);
    let figure = Figure::new("Fig. 13: a perturbation with the slow-down feedback (the robot held from 22.2 s to 23.9 s)")
        .columns(1)
        .panel_size(1000, 260)
        .panel(
            Panel::new("desired y, actual ỹ, and the unperturbed trajectory (dotted)")
                .x_label("t [s] of replay")
                .y_label("y")
                .band(HELD.0, HELD.1, Color::UNLOCKED, "held")
                .series(Series::line("unperturbed", window(&free.y[0])).style(Line::Dotted).color(Color::GREY))
                .series(Series::line("actual ỹ", window(&measured)).style(Line::Dashed).color(Color::BLACK))
                .series(Series::line("desired y", window(&perturbed.y[0])).color(PAPER)),
        )
        .panel(
            Panel::new("phase Φ")
                .x_label("t [s] of replay")
                .y_label("Φ [rad]")
                .y_range(0.0, TAU)
                .band(HELD.0, HELD.1, Color::UNLOCKED, "")
                .series(Series::line("unperturbed", {
                    let (a, b) = (free.at(SHOWN.0), free.at(SHOWN.1));
                    Series::wrapped(&t[a..b], &free.phase[0][a..b])
                }).style(Line::Dotted).color(Color::GREY))
                .series(Series::line("with the feedback", {
                    let (a, b) = (perturbed.at(SHOWN.0), perturbed.at(SHOWN.1));
                    Series::wrapped(&t[a..b], &perturbed.phase[0][a..b])
                }).color(PAPER)),
        );
    let (a, b) = (perturbed.at(HELD.0), perturbed.at(HELD.1));
    let advance = |r: &Run| {
        (a..b)
            .map(|i| wrap_pi(r.phase[0][i + 1] - r.phase[0][i]))
            .sum::<f64>()
    };
    let (slowed, unperturbed) = (advance(&perturbed), advance(&free));
    let gap = (a..b)
        .map(|i| (perturbed.y[0][i] - measured[i]).abs())
        .fold(0.0, f64::max);
    let (lo, hi) = extent(&free.t, &free.y[0], 0.0, REPLAY);
    let spread = std_dev(&free.t, &free.y[0], 0.0, REPLAY);
    // After the release: the same movement, late by the phase it lost. Compare with the
    // unperturbed one delayed by that much (whole ticks), once the release transient is over.
    let lost = unperturbed - slowed;
    let late = (lost / omega / params.dt).round() as usize;
    let after = perturbed.at(HELD.1 + 1.0);
    let delayed: Vec<f64> = (0..t.len())
        .map(|i| {
            if i >= late {
                free.y[0][i - late]
            } else {
                f64::NAN
            }
        })
        .collect();
    let resumed = rms_diff(
        &t[after..],
        &perturbed.y[0][after..],
        &delayed[after..],
        0.0,
        REPLAY,
    );
    let straight = rms_diff(
        &t[after..],
        &perturbed.y[0][after..],
        &free.y[0][after..],
        0.0,
        REPLAY,
    );
    let (steady, release) = (
        largest_step(t, &free.y[0], 0.0, REPLAY),
        largest_step(t, &perturbed.y[0], HELD.1 - 0.1, HELD.1 + 1.0),
    );
    let claims = vec![
        Claim::judged(
            "largest |y − ỹ| while held, against the movement's range (below 10 %)",
            "\"the desired position y and the actual position ỹ are the same except for the short interval\"; y \"is modified to remain close to the actual position\"",
            format!("{} of a range {}", num(gap, 3, ""), num(hi - lo, 3, "")),
            gap < 0.1 * (hi - lo),
        ),
        Claim::judged(
            "phase advance while held (1.7 s), with the feedback / without (halted: below a quarter)",
            "\"the time evolution of the states is gradually halted during the perturbation\"",
            format!(
                "{} / {} rad ({:.1} %)",
                num(slowed, 3, ""),
                num(unperturbed, 3, ""),
                100.0 * slowed / unperturbed
            ),
            slowed < 0.25 * unperturbed,
        ),
        Claim::judged(
            "from 1 s after the release: RMS of y against the unperturbed movement delayed by the lost phase / not delayed, relative to the spread (resumes late: the first below 10 %, the second not)",
            "\"the desired trajectory continues from the point of perturbation and does not jump to the unperturbed desired trajectory\"",
            format!(
                "{:.1} % / {:.1} % (delay {})",
                100.0 * resumed / spread,
                100.0 * straight / spread,
                num(late as f64 * params.dt, 2, "s")
            ),
            resumed < 0.1 * spread && straight > 0.1 * spread,
        ),
        Claim::reported(
            "largest change of y in one tick around the release, against the unperturbed movement's",
            "\"as soon as the perturbation stops, rapidly resumes performing the time-delayed planned trajectory\"",
            format!("{} vs {}", num(release, 4, ""), num(steady, 4, "")),
        ),
    ];
    Ok(Reproduction {
        id: "fig13",
        title: "Fig. 13: slow-down feedback, eqs. (16)–(17), the robot held for 1.7 s (paper's pool; the feedback's default gains)".into(),
        figure,
        claims,
    })
}
