//! Fig. 12: a perturbation of the state in replay: at t = 30 s, y, z and Φ are moved at once;
//! the output system returns to the learned limit cycle by itself. The movement is
//! sin 2πt + cos 4πt learned by the paper's system, replayed at its learned 1 Hz.
//!
//! The paper's perturbation is random; this one is fixed (Δy = +1.5, Δz = −3, ΔΦ = +2 rad) so
//! that the run repeats. A phase oscillator has no preferred phase, so the movement returns to
//! the learned cycle shifted by ΔΦ: the reference is the replay with only Φ moved.

use super::{PAPER, num, time_or_never};
use crate::measure::{largest_step, settle_where, std_dev};
use crate::run::{Run, learned_from_rest, replay_of};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::Learner;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Axis, Color, Figure, Line, Panel, Series};
use std::f64::consts::TAU;

const LEARN: f64 = 20.0;
const REPLAY: f64 = 40.0;
/// When the state is perturbed, s of replay.
const AT: f64 = 30.0;
/// The perturbation.
const DY: f64 = 1.5;
const DZ: f64 = -3.0;
const DPHI: f64 = 2.0;
/// The window drawn, s.
const SHOWN: (f64, f64) = (28.0, 34.0);

/// Regenerates Fig. 12.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let params = paper();
    let learned = learned_from_rest(&params, Signal::Fig8, LEARN)?;
    let dt = params.dt;
    let at = |t: f64| (t - AT).abs() < 0.5 * dt;
    let perturb = |state: bool| {
        move |t: f64, l: &mut Learner| {
            if at(t) {
                if state {
                    let (y, z) = (l.y(0), l.z(0));
                    l.set_state(0, y + DY, z + DZ)?;
                }
                let phase = l.phase(0);
                l.set_phase(0, phase + DPHI)?;
            }
            Ok(())
        }
    };
    let perturbed = replay_of(&learned, REPLAY, perturb(true))?;
    let reference = replay_of(&learned, REPLAY, perturb(false))?;
    let t = &perturbed.t;
    let window = |v: &[f64]| super::slice(t, v, SHOWN.0, SHOWN.1);
    let z_of = |r: &Run| -> Vec<f64> {
        r.velocity[0]
            .iter()
            .zip(&r.omega[0])
            .map(|(v, w)| v / w)
            .collect()
    };
    let panel = |title: &str, label: &str, mine: Vec<(f64, f64)>, theirs: Vec<(f64, f64)>| {
        Panel::new(title)
            .x_label("t [s] of replay")
            .y_label(label)
            .marker(Axis::X, AT, Color::GREY, "perturbation")
            .series(Series::line("perturbed", mine).color(PAPER))
            .series(
                Series::line("learned cycle, Φ shifted alike", theirs)
                    .style(Line::Dotted)
                    .color(Color::GREY),
            )
    };
    let figure =
        Figure::new("Fig. 12: a perturbation of y, z and Φ at t = 30 s, in replay at 1 Hz")
            .columns(1)
            .panel_size(1000, 230)
            .panel(panel(
                "y",
                "y",
                window(&perturbed.y[0]),
                window(&reference.y[0]),
            ))
            .panel(
                panel(
                    "z = ẏ/Ω",
                    "z",
                    window(&z_of(&perturbed)),
                    window(&z_of(&reference)),
                )
                .no_legend(),
            )
            .panel(
                panel(
                    "Φ",
                    "Φ [rad]",
                    Series::wrapped(
                        &t[perturbed.at(SHOWN.0)..perturbed.at(SHOWN.1)],
                        &perturbed.phase[0][perturbed.at(SHOWN.0)..perturbed.at(SHOWN.1)],
                    ),
                    Series::wrapped(
                        &t[reference.at(SHOWN.0)..reference.at(SHOWN.1)],
                        &reference.phase[0][reference.at(SHOWN.0)..reference.at(SHOWN.1)],
                    ),
                )
                .y_range(0.0, TAU)
                .no_legend(),
            );
    let spread = std_dev(&reference.t, &reference.y[0], AT - 5.0, AT);
    let error: Vec<f64> = perturbed.y[0]
        .iter()
        .zip(&reference.y[0])
        .map(|(a, b)| (a - b).abs())
        .collect();
    let back =
        |tol: f64| settle_where(t, AT + dt, REPLAY, |i| error[i] <= tol * spread).map(|s| s - AT);
    let omega = learned.omega(0);
    let (steady, after) = (
        largest_step(t, &reference.y[0], AT - 5.0, AT),
        largest_step(t, &perturbed.y[0], AT + 1.5 * dt, REPLAY),
    );
    let claims = vec![
        Claim::judged(
            "time until y stays within 1 % of the signal's spread of the learned cycle (within 1 s)",
            "\"the output of the system reverts smoothly to the learned trajectory\"",
            format!(
                "{} (10 %: {})",
                time_or_never(back(0.01), 2),
                time_or_never(back(0.10), 2)
            ),
            back(0.01).is_some_and(|s| s <= 1.0),
        ),
        Claim::reported(
            "the output system's time constant at the replay frequency, 1/(α_z Ω/2) (critically damped)",
            "α_z = 4 β_z: \"critical damping so that the system monotonically varies to the trajectory\"",
            format!(
                "{} at Ω = {}",
                num(2.0 / (params.output.alpha_z * omega), 3, "s"),
                num(omega, 3, "rad/s")
            ),
        ),
        Claim::reported(
            "largest change of y in one tick after the injected jump, against the unperturbed replay's",
            "\"reverts smoothly\"",
            format!("{} vs {}", num(after, 4, ""), num(steady, 4, "")),
        ),
    ];
    Ok(Reproduction {
        id: "fig12",
        title: "Fig. 12: perturbing y, z and Φ in replay (sin 2πt + cos 4πt learned by the paper's pool)".into(),
        figure,
        claims,
    })
}
