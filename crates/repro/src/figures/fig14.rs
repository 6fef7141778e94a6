//! Fig. 14: the repulsive force of eqs. (18)–(19) keeps y within limits y_l = [−1, 1] for
//! y_demo = cos 2πt + sin 4πt, whose own range is about ±1.76. Learned by the paper's system,
//! replayed with the limits and without.

use super::{PAPER, num};
use crate::measure::extent;
use crate::run::{learned_from_rest, replay_of};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Axis, Color, Figure, Line, Panel, Series};

const LEARN: f64 = 20.0;
const REPLAY: f64 = 5.0;
const LIMITS: (f64, f64) = (-1.0, 1.0);

/// Regenerates Fig. 14.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let params = paper();
    let learned = learned_from_rest(&params, Signal::Fig14, LEARN)?;
    let free = replay_of(&learned, REPLAY, |_, _| Ok(()))?;
    let mut limited_learner = learned.clone();
    limited_learner.set_limits(0, Some(LIMITS))?;
    let limited = replay_of(&limited_learner, REPLAY, |_, _| Ok(()))?;
    let t = &limited.t;
    let figure =
        Figure::new("Fig. 14: output with the limits y_l = [−1, 1], y_demo = cos 2πt + sin 4πt")
            .columns(1)
            .panel_size(1000, 320)
            .panel(
                Panel::new(
                    "replay with the repulsive force of eq. (19) (solid) and without it (dotted)",
                )
                .x_label("t [s] of replay")
                .y_label("y")
                .marker(Axis::Y, LIMITS.0, Color::UNLOCKED, "limits")
                .marker(Axis::Y, LIMITS.1, Color::UNLOCKED, "")
                .series(
                    Series::line("without limits", Series::zip(&free.t, &free.y[0]))
                        .style(Line::Dotted)
                        .color(Color::GREY),
                )
                .series(Series::line("with limits", Series::zip(t, &limited.y[0])).color(PAPER)),
            );
    let (free_lo, free_hi) = extent(&free.t, &free.y[0], 1.0, REPLAY);
    let (lo, hi) = extent(t, &limited.y[0], 0.0, REPLAY);
    // Away from the limits the shape is kept: compare where the free movement is well inside.
    let inside: Vec<usize> = (0..t.len()).filter(|&i| free.y[0][i].abs() < 0.5).collect();
    let kept = (inside
        .iter()
        .map(|&i| (limited.y[0][i] - free.y[0][i]).powi(2))
        .sum::<f64>()
        / inside.len().max(1) as f64)
        .sqrt();
    let claims = vec![
        Claim::reported(
            "range of y replayed without limits",
            "y_demo = cos 2πt + sin 4πt reaches about ±1.76",
            format!("{} … {}", num(free_lo, 3, ""), num(free_hi, 3, "")),
        ),
        Claim::judged(
            "range of y replayed with the limits (strictly inside [−1, 1])",
            "\"a repulsive force l(y) at the limit\" keeps y from \"going beyond a position\"",
            format!("{} … {}", num(lo, 4, ""), num(hi, 4, "")),
            lo > LIMITS.0 && hi < LIMITS.1,
        ),
        Claim::judged(
            "RMS change of y where the free movement is within ±0.5 (below 0.05: the shape away from the limits is kept)",
            "Fig. 14: the output follows the learned shape except near the limits",
            num(kept, 4, ""),
            kept < 0.05,
        ),
    ];
    Ok(Reproduction {
        id: "fig14",
        title: "Fig. 14: joint-limit repulsion, eqs. (18)–(19), limits [−1, 1] (paper's pool; the feedback's default γ)".into(),
        figure,
        claims,
    })
}
