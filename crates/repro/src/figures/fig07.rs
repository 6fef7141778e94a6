//! Fig. 7: the learning error falls as the number of kernels N grows (N = 10, 25, 50), on
//! y_demo = 0.65 sin 2πt + 1.5 cos 4πt + 0.3 sin 6πt at the known Ω = 2π (the output system alone,
//! as in Fig. 6).

use super::{num, slice, time_panel};
use crate::measure::{best_lag, rms_diff, std_dev};
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper};
use rhythm_learner::Learner;
use rhythm_learner::params::CanonicalKind;
use rhythm_learner::signals::Signal;
use rhythm_plot::figure::{Color, Figure, Series};
use std::f64::consts::TAU;

const SECONDS: f64 = 20.0;
const KERNELS: [usize; 3] = [10, 25, 50];

/// What is measured for one N, over 10–20 s.
struct Measured {
    n: usize,
    /// RMS of y_demo − y.
    error: f64,
    /// The best-fitting delay, ticks, and the RMS left at it.
    lag: isize,
    at_lag: f64,
    /// RMS of the signal.
    signal: f64,
    dt: f64,
}

/// An RMS and its share of the signal's spread: `rms (p.pp %what)`.
fn rms_share(rms: f64, signal: f64, what: &str) -> String {
    format!("{} ({:.2} %{what})", num(rms, 4, ""), 100.0 * rms / signal)
}

/// Regenerates Fig. 7.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut errors = time_panel("learning error y_demo − y, last 2 s", "error");
    let mut measured = Vec::new();
    let mut shown = time_panel("input (dashed) and learned with N = 10, last 2 s", "y");
    for (k, &n) in KERNELS.iter().enumerate() {
        let mut params = paper();
        params.canonical.system = CanonicalKind::Fixed;
        params.canonical.fixed.omega = TAU;
        params.output.n = n;
        let mut learner = Learner::new(&params, 1)?;
        let mut run = Run::new(&learner);
        learn(&mut learner, &mut run, SECONDS, |t, out| {
            out[0] = Signal::Fig7.value(t)
        })?;
        let (t, demo, y) = (&run.t, &run.demo[0], &run.y[0]);
        let e: Vec<f64> = demo.iter().zip(y).map(|(a, b)| a - b).collect();
        errors = errors.series(
            Series::line(format!("N = {n}"), slice(t, &e, SECONDS - 2.0, SECONDS))
                .color(Color::nth(k)),
        );
        if k == 0 {
            shown = shown
                .series(Series::demo(
                    "y_demo",
                    slice(t, demo, SECONDS - 2.0, SECONDS),
                ))
                .series(
                    Series::line("y, N = 10", slice(t, y, SECONDS - 2.0, SECONDS))
                        .color(Color::nth(0)),
                );
        }
        let (lag, at_lag) = best_lag(t, demo, y, 10.0, SECONDS, 10);
        measured.push(Measured {
            n,
            error: rms_diff(t, demo, y, 10.0, SECONDS),
            lag,
            at_lag,
            signal: std_dev(t, demo, 10.0, SECONDS),
            dt: params.dt,
        });
    }
    let figure = Figure::new("Fig. 7: the learning error falls with the number of kernels N")
        .panel(errors)
        .panel(shown);
    let falling = measured.windows(2).all(|w| w[1].error < w[0].error);
    // One entry per N: `N = n: ` and what `f` says of its measurement.
    let list = |f: &dyn Fn(&Measured) -> String| {
        measured
            .iter()
            .map(|m| format!("N = {}: {}", m.n, f(m)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let claims = vec![
        Claim::judged(
            "RMS of y_demo − y over 10–20 s for N = 10, 25, 50 (falls as N grows)",
            "\"the error of learning decreases with the increase of the number of Gaussian-like kernel functions\"",
            list(&|m| rms_share(m.error, m.signal, "")),
            falling,
        ),
        Claim::judged(
            "the delay of y behind y_demo that fits best (1 or 2 ticks)",
            "\"mainly due to a very slight (one or two sample times) delay of the learned signal\"",
            list(&|m| {
                format!(
                    "{} ticks ({})",
                    m.lag,
                    num(m.lag as f64 * m.dt * 1e3, 0, "ms")
                )
            }),
            measured.iter().all(|m| (1..=2).contains(&m.lag)),
        ),
        Claim::judged(
            "RMS left once that delay is taken out (below half the RMS error: the delay dominates)",
            "\"the error, which is quite small, is mainly due to ... delay\"",
            list(&|m| rms_share(m.at_lag, m.signal, " of the signal's spread")),
            measured.iter().all(|m| m.at_lag < 0.5 * m.error),
        ),
    ];
    Ok(Reproduction {
        id: "fig7",
        title: "Fig. 7: learning error for N = 10, 25, 50 kernels (fixed clock at 2π, paper's output system)".into(),
        figure,
        claims,
    })
}
