//! Fig. 4: five adaptive-frequency oscillators in the feedback loop, started at the paper's ω₀,
//! each find one of the five components of 0.5 + 0.8 sin 2πt + 2 sin 4πt + sin 6πt + sin 12πt
//! (the offset counts as the 0 rad/s component).

use super::{num, time_or_never, time_panel};
use crate::measure::{extent, mean, settle_abs, settle_time, within};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::Learner;
use rhythm_learner::canonical::Canonical;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Axis, Color, Figure, Series};
use std::f64::consts::PI;

/// The initial frequencies printed in the paper's caption, rad/s (3.14 as printed, not π).
#[allow(clippy::approx_constant)]
pub const OMEGA0: [f64; 5] = [3.14, 6.59, 8.17, 31.41, 43.98];
/// The components (rad/s) and their amplitudes.
const COMPONENTS: [(f64, f64, &str); 5] = [
    (0.0, 0.5, "offset 0.5"),
    (2.0 * PI, 0.8, "0.8 sin 2πt"),
    (4.0 * PI, 2.0, "2 sin 4πt"),
    (6.0 * PI, 1.0, "sin 6πt"),
    (12.0 * PI, 1.0, "sin 12πt"),
];
const SECONDS: f64 = 40.0;

/// Regenerates Fig. 4.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut params = paper();
    params.canonical.pool.omega0 = OMEGA0.to_vec();
    let mut learner = Learner::new(&params, 1)?;
    let dt = params.dt;
    let ticks = (SECONDS / dt).round() as usize;
    let mut t = Vec::with_capacity(ticks);
    let mut omega: Vec<Vec<f64>> = vec![Vec::with_capacity(ticks); OMEGA0.len()];
    let mut alpha = vec![0.0; OMEGA0.len()];
    for k in 0..ticks {
        let time = k as f64 * dt;
        learner.step(Some(&[Signal::Fig4.value(time)]))?;
        t.push(time + dt);
        if let Canonical::Pool(p) = learner.canonical(0) {
            for (w, &f) in omega.iter_mut().zip(p.frequencies()) {
                w.push(f.abs());
            }
            alpha.copy_from_slice(p.amplitudes());
        }
    }
    let mut panel = time_panel("frequencies ω_i of the five oscillators", "|ω_i| [rad/s]");
    for (c, &(w, _, _)) in COMPONENTS.iter().enumerate() {
        panel = panel.marker(
            Axis::Y,
            w,
            Color::GREY,
            if c == 0 { "the components" } else { "" },
        );
    }
    for (i, w) in omega.iter().enumerate() {
        panel = panel.series(
            Series::line(
                format!("ω_{} (ω₀ = {})", i + 1, OMEGA0[i]),
                Series::zip(&t, w),
            )
            .color(Color::nth(i)),
        );
    }
    let signal: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, Signal::Fig4.value(t)))
        .filter(|p| p.0 < 3.0)
        .collect();
    let figure = Figure::new(
        "Fig. 4: five adaptive oscillators populate the spectrum of a five-component signal",
    )
    .columns(1)
    .panel_size(1100, 300)
    .panel(
        time_panel(
            "input: 0.5 + 0.8 sin 2πt + 2 sin 4πt + sin 6πt + sin 12πt (first 3 s)",
            "y_demo",
        )
        .series(Series::demo("", signal)),
    )
    .panel(panel);
    // Which oscillator ended on which component: sort by the final frequency.
    let finals: Vec<f64> = omega
        .iter()
        .map(|w| mean(&t, w, SECONDS - 10.0, SECONDS + 1.0))
        .collect();
    let mut order: Vec<usize> = (0..finals.len()).collect();
    order.sort_by(|&a, &b| finals[a].total_cmp(&finals[b]));
    let mut claims = Vec::new();
    let zero = params.canonical.pool.omega_zero;
    for (&i, &(w, a, name)) in order.iter().zip(&COMPONENTS) {
        let (ok, tol, settled) = if w == 0.0 {
            (
                finals[i].abs() <= zero,
                format!("below the logic block's offset threshold {zero} rad/s"),
                settle_abs(&t, &omega[i], 0.0, SECONDS + 1.0, zero, 0.0),
            )
        } else {
            (
                within(finals[i], w, 0.02),
                "within 2 %".to_string(),
                settle_time(&t, &omega[i], 0.0, SECONDS + 1.0, 0.05, |_| w),
            )
        };
        let (lo, hi) = extent(&t, &omega[i], SECONDS - 10.0, SECONDS + 1.0);
        claims.push(Claim::judged(
            format!(
                "{name} ({} rad/s): oscillator {} (ω₀ = {}), mean |ω| over the last 10 s {tol}",
                num(w, 3, ""),
                i + 1,
                OMEGA0[i]
            ),
            "\"the canonical system successfully adapts to all five frequency components\"",
            format!(
                "{} (range {} … {}), within {} from {}; α = {} (amplitude in the signal {a})",
                num(finals[i], 3, "rad/s"),
                num(lo, 2, ""),
                num(hi, 2, ""),
                if w == 0.0 { "the threshold" } else { "5 %" },
                time_or_never(settled, 1),
                num(alpha[i], 3, "")
            ),
            ok,
        ));
    }
    Ok(Reproduction {
        id: "fig4",
        title: "Fig. 4: five oscillators find the five components (paper's pool, M = 5, the caption's ω₀)".into(),
        figure,
        claims,
    })
}
