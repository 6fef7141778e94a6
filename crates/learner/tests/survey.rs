//! A survey of the canonical systems over every case of `tests/common/cases.rs` (the paper's
//! signals with noise, offsets, scales, drifts and fundamentals from 0.3 to 5 Hz), printed as a
//! table: `cargo test --release -p rhythm-learner --test survey -- --ignored --nocapture`.
//! It asserts nothing; `tests/robust.rs` holds the bounds. `SURVEY_SYSTEM=pool|fourier` surveys
//! another canonical system, `SURVEY_FIT=per_kernel|global` that fit of the weights (otherwise the
//! system's own: the default's global fit, the pool's per-kernel one), `SURVEY_SEEDS=n`
//! the number of random initial frequencies, `SURVEY_FILTER=text` the cases whose name has it,
//! `SURVEY_SUMMARY=1` one line of worst figures per case.

#![allow(clippy::field_reassign_with_default)]

mod common;

use common::cases::{all_cases, batch_reference, measure, robust_params, seeds, system_params};
use rhythm_learner::params::{CanonicalKind, Fit};

#[test]
#[ignore = "a survey to read, not a check: run with --ignored --nocapture"]
fn survey() {
    let n: usize = std::env::var("SURVEY_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let filter = std::env::var("SURVEY_FILTER").unwrap_or_default();
    let system = match std::env::var("SURVEY_SYSTEM").as_deref() {
        Ok("pool") => CanonicalKind::Pool,
        Ok("fourier") => CanonicalKind::Fourier,
        _ => CanonicalKind::Pll,
    };
    let fit = match std::env::var("SURVEY_FIT").as_deref() {
        Ok("global") => Some(Fit::Global),
        Ok("per_kernel") => Some(Fit::PerKernel),
        _ => None,
    };
    let shown = fit.unwrap_or(system_params(system, 0).output.fit);
    println!("canonical system: {system:?}, fit: {shown:?}");
    println!(
        "{:<34} {:>7} {:>7} {:>9} {:>7} {:>7} {:>8} {:>8} {:>6}",
        "case", "endErr%", "inst%", "lock s", "lockEnd", "maxStep", "replay%", "batch%", "ratio"
    );
    let summary = std::env::var("SURVEY_SUMMARY").is_ok();
    for case in all_cases()
        .into_iter()
        .filter(|c| c.name().contains(&filter))
    {
        let reference = batch_reference(&case, &robust_params(0), 7);
        let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
        for seed in seeds(n) {
            let mut params = system_params(system, seed);
            if let Some(fit) = fit {
                params.output.fit = fit;
            }
            let o = measure(&case, &params, 7);
            let due = case.lock_deadlines();
            let late = o
                .lock_times
                .iter()
                .zip(&due)
                .filter(|(l, (from, until))| l.is_none_or(|t| t > *until) && *from >= 0.0)
                .count();
            worst = (
                worst.0.max(o.end_error),
                worst.1.max(o.end_instantaneous_error),
                worst.2.max(o.replay_error / reference),
                worst.3.max(o.max_phase_step),
                worst.4 + usize::from(late > 0),
            );
            if summary {
                continue;
            }
            let lock: Vec<String> = o
                .lock_times
                .iter()
                .map(|l| l.map_or("never".to_string(), |t| format!("{t:.1}")))
                .collect();
            println!(
                "{:<34} {:>7.3} {:>7.3} {:>9} {:>7.2} {:>7.3} {:>8.3} {:>8.3} {:>6.2}",
                case.name(),
                100.0 * o.end_error,
                100.0 * o.end_instantaneous_error,
                lock.join("/"),
                o.locked_at_end,
                o.max_phase_step,
                100.0 * o.replay_error,
                100.0 * reference,
                o.replay_error / reference
            );
        }
        if summary {
            println!(
                "{:<34} worst of {n}: endErr {:.3}%  inst {:.3}%  replay/batch {:.2}  maxStep {:.3}  late locks {}/{n}",
                case.name(),
                100.0 * worst.0,
                100.0 * worst.1,
                worst.2,
                worst.3,
                worst.4
            );
        }
    }
}
