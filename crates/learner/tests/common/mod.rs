//! Helpers shared by the learner's integration tests: running signals through a learner, and
//! the reference quantities (batch fits, phase-aligned errors) they are judged against.

#![allow(dead_code, missing_docs)]

pub mod cases;

use rhythm_learner::kernels::{Activation, Kernels};
use rhythm_learner::lwr::{self, Prior};
use rhythm_learner::output::{Gains, OutputSystem};
use rhythm_learner::{Learner, LearnerParams};

/// Runs `f` through a 1-DOF learner for `seconds`; returns the learner and, per tick, (t, Ω, Φ, y_demo, y).
pub fn run(
    params: &LearnerParams,
    seconds: f64,
    f: impl Fn(f64) -> f64,
) -> (Learner, Vec<[f64; 5]>) {
    let mut learner = Learner::new(params, 1).unwrap();
    let ticks = (seconds / params.dt).round() as usize;
    let mut rows = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = k as f64 * params.dt;
        let y_demo = f(t);
        rows.push([t, learner.omega(0), learner.phase(0), y_demo, learner.y(0)]);
        learner.step(Some(&[y_demo])).unwrap();
    }
    (learner, rows)
}

/// First time after which |Ω − target(t)| ≤ tol·target(t) holds for every later row in [from, until).
pub fn settle_time(
    rows: &[[f64; 5]],
    from: f64,
    until: f64,
    tol: f64,
    target: impl Fn(f64) -> f64,
) -> Option<f64> {
    let window: Vec<_> = rows
        .iter()
        .filter(|r| r[0] >= from && r[0] < until)
        .collect();
    let mut settled = None;
    for r in window.iter().rev() {
        let want = target(r[0]);
        if (r[1] - want).abs() <= tol * want {
            settled = Some(r[0]);
        } else {
            break;
        }
    }
    settled.filter(|_| {
        window
            .last()
            .is_some_and(|r| (r[1] - target(r[0])).abs() <= tol * target(r[0]))
    })
}

/// RMS over rows with t in [from, to) of column a minus column b.
pub fn rms(rows: &[[f64; 5]], from: f64, to: f64, a: usize, b: usize) -> f64 {
    let sel: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= from && r[0] < to)
        .map(|r| (r[a] - r[b]).powi(2))
        .collect();
    (sel.iter().sum::<f64>() / sel.len() as f64).sqrt()
}

/// Exact derivatives of a signal by central differences at a tiny step.
pub fn exact_derivatives(f: &impl Fn(f64) -> f64, t: f64) -> (f64, f64, f64) {
    let h = 1e-4;
    let (a, b, c) = (f(t - h), f(t), f(t + h));
    (b, (c - a) / (2.0 * h), (c - 2.0 * b + a) / (h * h))
}

/// Batch LWR weights of a periodic signal at its true phase Φ = ω t, from exact derivatives,
/// sampled at dt over `periods` periods.
pub fn batch_weights(
    params: &LearnerParams,
    omega: f64,
    periods: usize,
    f: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let out = &params.output;
    let gains = Gains {
        alpha_z: out.alpha_z,
        beta_z: out.beta_z,
    };
    let kernels = Kernels::new(out.n, out.width());
    let samples = (periods as f64 * std::f64::consts::TAU / omega / params.dt).round() as usize;
    let mut phases = Vec::with_capacity(samples);
    let mut targets = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * params.dt;
        let (y, yd, ydd) = exact_derivatives(&f, t);
        phases.push(omega * t);
        targets.push(gains.target(y, yd, ydd, omega, out.g));
    }
    lwr::fit(&kernels, &phases, &targets, 1.0, 1.0, None::<Prior>)
}

/// Replays weights `w` through a fresh output system at Ω for `seconds` after a settling time,
/// returning the RMS of y − f(t) with the phase aligned so that Φ = ω t.
pub fn replay_rms(
    params: &LearnerParams,
    w: &[f64],
    omega: f64,
    settle: f64,
    seconds: f64,
    f: impl Fn(f64) -> f64,
) -> f64 {
    let out = &params.output;
    let gains = Gains {
        alpha_z: out.alpha_z,
        beta_z: out.beta_z,
    };
    let mut sys = OutputSystem::new(out.n, gains, out.p0, out.lambda, out.p_max, out.g, out.r);
    let kernels = Kernels::new(out.n, out.width());
    let mut act = Activation::new(out.n);
    sys.set_weights(w);
    let (y0, _, _) = exact_derivatives(&f, 0.0);
    sys.y = y0;
    let dt = params.dt;
    let ticks = ((settle + seconds) / dt).round() as usize;
    let mut sum = 0.0;
    let mut count = 0;
    for k in 0..ticks {
        let t = k as f64 * dt;
        if t >= settle {
            sum += (sys.y - f(t)).powi(2);
            count += 1;
        }
        kernels.activate(omega * (t + dt / 2.0), &mut act);
        sys.step(omega, &act, dt, None);
    }
    (sum / count as f64).sqrt()
}
