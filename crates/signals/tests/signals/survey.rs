//! The survey of the shipped default, for anyone to rerun: real recordings (when a directory of
//! them is there), hand-like movements and the paper's signals, one table.
//!
//! `cargo test --release -p rhythm-signals --test signals survey -- --ignored --nocapture`, with the
//! recordings in `$RHYTHM_REAL_DIR` or `../../../shared/data/real` (CSV files `t,x,...` as
//! `rhythm learn` reads them). A real recording's rate is estimated independently, offline, from
//! the whole of its last 20 s: its cycles, counted as crossings with hysteresis, over their time.

use crate::learned::{learned, replay_shape_error};
use rhythm_io::Demo;
use rhythm_learner::lwr;
use rhythm_learner::params::Fit;
use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use rhythm_signals::{HandParams, Shape};
use std::f64::consts::TAU;
use std::path::PathBuf;

const DT: f64 = 0.01;

/// One row of the table.
struct Row {
    what: String,
    truth_hz: f64,
    learned_hz: f64,
    lock_s: Option<f64>,
    locked_end: f64,
    replay: String,
    verdict: String,
}

/// The independent rate of the last 20 s of `x` (sampled every `DT`), Hz: the signal less its
/// 2-s moving average, its upward crossings of +1 RMS after having been below 0 (one per cycle of
/// a pulse, whose dicrotic wave stays below, or of a hand), cycles over the time between the first
/// and the last crossing.
fn crossing_rate(x: &[f64]) -> Option<f64> {
    let x = &x[x.len().saturating_sub(2000)..];
    let w = 200;
    let hp: Vec<f64> = (w..x.len())
        .map(|i| x[i] - x[i - w..i].iter().sum::<f64>() / w as f64)
        .collect();
    let rms = (hp.iter().map(|v| v * v).sum::<f64>() / hp.len() as f64).sqrt();
    let mut armed = false;
    let mut crossings = Vec::new();
    for (k, &v) in hp.iter().enumerate() {
        if v < 0.0 {
            armed = true;
        } else if armed && v > rms {
            armed = false;
            crossings.push(k as f64 * DT);
        }
    }
    (crossings.len() >= 3)
        .then(|| (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0]))
}

/// Runs the default on `samples` (one row per tick); returns the learner, the first lock time
/// and the share of the last 5 s locked.
fn run(samples: &[Vec<f64>]) -> (Learner, Option<f64>, f64) {
    let mut l = Learner::new(&LearnerParams::default(), samples[0].len()).unwrap();
    let tail = samples.len().saturating_sub(500);
    let mut locked = 0usize;
    for (k, s) in samples.iter().enumerate() {
        l.step(Some(s)).unwrap();
        if k >= tail && l.locked(0) {
            locked += 1;
        }
    }
    let lock = l.quality().time_to_lock;
    let share = locked as f64 / (samples.len() - tail).max(1) as f64;
    (l, lock, share)
}

fn real_rows() -> Vec<Row> {
    let dir = std::env::var_os("RHYTHM_REAL_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real")
        });
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!(
            "survey: no recordings in {} (set RHYTHM_REAL_DIR)",
            dir.display()
        );
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .filter_map(|path| {
            let demo = Demo::read(&path).ok()?;
            let samples: Vec<Vec<f64>> = demo.resample(DT).map(|(_, s)| s.to_vec()).collect();
            let first: Vec<f64> = samples.iter().map(|s| s[0]).collect();
            let truth = crossing_rate(&first).unwrap_or(f64::NAN);
            let (l, lock, share) = run(&samples);
            let q = l.quality();
            Some(Row {
                what: path.file_name()?.to_string_lossy().into_owned(),
                truth_hz: truth,
                learned_hz: l.learned_omega(0) / TAU,
                lock_s: lock,
                locked_end: share,
                replay: format!(
                    "{} outliers",
                    q.dofs.iter().map(|d| d.outliers).sum::<u64>()
                ),
                verdict: q.verdict.to_string(),
            })
        })
        .collect()
}

fn hand_rows() -> Vec<Row> {
    [Shape::Figure8, Shape::Circle]
        .into_iter()
        .map(|shape| {
            let mut errors = Vec::new();
            let mut locks = Vec::new();
            let mut usable = 0;
            for seed in 0..16 {
                let mut l = learned(shape, HandParams::default(), seed);
                locks.push(l.quality().time_to_lock.unwrap_or(f64::NAN));
                usable += usize::from(l.quality().verdict.usable());
                errors.push(replay_shape_error(&mut l, shape));
            }
            let mean = errors.iter().sum::<f64>() / 16.0;
            let worst = errors.iter().copied().fold(0.0, f64::max);
            Row {
                what: format!("hand-like {shape:?}, 16 seeds"),
                truth_hz: f64::NAN,
                learned_hz: f64::NAN,
                lock_s: Some(locks.iter().copied().fold(0.0, f64::max)),
                locked_end: f64::NAN,
                replay: format!(
                    "shape {:.1} % mean, {:.1} % worst",
                    100.0 * mean,
                    100.0 * worst
                ),
                verdict: format!("{usable}/16 usable"),
            }
        })
        .collect()
}

/// RMS of one replayed period against the signal's last period at the best shift, % of its RMS.
fn replay_error(l: &mut Learner, signal: Signal, end: f64) -> f64 {
    let omega = signal.fundamental(end);
    let n = (TAU / omega / DT).round() as usize;
    l.set_mode(LearnerMode::Replay);
    l.set_omega(0, omega).unwrap();
    for _ in 0..2 * n {
        l.step(None).unwrap();
    }
    let replayed: Vec<f64> = (0..n)
        .map(|_| {
            l.step(None).unwrap();
            l.y(0)
        })
        .collect();
    shape_error(&replayed, signal, end)
}

/// The same error of the reference replay: the batch fit of the last five periods by `fit`, at the
/// true phase and frequency, g at the mean of the last period, replayed at
/// the true frequency ([`lwr::reference_replay`]); what the on-line fit's replay is measured
/// against.
fn batch_error(samples: &[f64], signal: Signal, end: f64, fit: Fit) -> f64 {
    let n = (TAU / signal.fundamental(end) / DT).round() as usize;
    let g = (0..n)
        .map(|k| signal.value(end - (n - k) as f64 * DT))
        .sum::<f64>()
        / n as f64;
    let truth = lwr::Truth {
        phase: |t| signal.phase(t),
        omega: |t| signal.fundamental(t),
    };
    let params = LearnerParams::default();
    let replayed = lwr::reference_replay(&params, fit, samples, &truth, g, 5.0, signal.value(end));
    shape_error(&replayed, signal, end)
}

/// RMS of `replayed` (one period, a value a tick) against the signal's last period at the best
/// shift, % of its RMS.
fn shape_error(replayed: &[f64], signal: Signal, end: f64) -> f64 {
    let n = replayed.len();
    let exact: Vec<f64> = (0..n)
        .map(|k| signal.value(end - (n - k) as f64 * DT))
        .collect();
    let mean = exact.iter().sum::<f64>() / n as f64;
    let rms = (exact.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    (0..n)
        .map(|s| {
            (replayed
                .iter()
                .enumerate()
                .map(|(k, r)| (r - exact[(k + s) % n]).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min)
        / rms
        * 100.0
}

fn paper_rows() -> Vec<Row> {
    Signal::ALL
        .into_iter()
        .map(|signal| {
            let seconds = if signal == Signal::Fig3 { 40.0 } else { 30.0 };
            let samples: Vec<Vec<f64>> = (0..(seconds / DT) as usize)
                .map(|k| vec![signal.value(k as f64 * DT)])
                .collect();
            let (mut l, lock, share) = run(&samples);
            let verdict = l.quality().verdict.to_string();
            let learned_hz = l.learned_omega(0) / TAU;
            let replay = replay_error(&mut l, signal, seconds);
            let clean: Vec<f64> = samples.iter().map(|s| s[0]).collect();
            let own = batch_error(&clean, signal, seconds, LearnerParams::default().output.fit);
            let per_kernel = batch_error(&clean, signal, seconds, Fit::PerKernel);
            Row {
                what: format!("paper {}", signal.name()),
                truth_hz: signal.fundamental(seconds) / TAU,
                learned_hz,
                lock_s: lock,
                locked_end: share,
                replay: format!(
                    "{replay:.1} % of RMS: {:.2}× its batch fit, {:.2}× per kernel",
                    replay / own,
                    replay / per_kernel
                ),
                verdict,
            }
        })
        .collect()
}

#[test]
#[ignore = "a survey that prints a table: run with --ignored --nocapture"]
fn survey() {
    let rows: Vec<Row> = real_rows()
        .into_iter()
        .chain(hand_rows())
        .chain(paper_rows())
        .collect();
    println!(
        "| input | true Hz | learned Hz | Ω error | first lock | locked, last 5 s | replay | verdict |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let show = |x: f64, digits: usize| {
        if x.is_nan() {
            "—".to_owned()
        } else {
            format!("{x:.digits$}")
        }
    };
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.what,
            show(r.truth_hz, 4),
            show(r.learned_hz, 4),
            if r.truth_hz.is_nan() {
                "—".to_owned()
            } else {
                format!("{:+.2} %", 100.0 * (r.learned_hz / r.truth_hz - 1.0))
            },
            r.lock_s.map_or("never".to_owned(), |t| format!("{t:.1} s")),
            if r.locked_end.is_nan() {
                "—".to_owned()
            } else {
                format!("{:.0} %", 100.0 * r.locked_end)
            },
            r.replay,
            r.verdict
        );
    }
}
