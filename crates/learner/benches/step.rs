//! Cost of one learner tick: learning and replay, one DOF and 64 DOF, of the shipped default
//! (`default`, whatever it is), of each canonical system with the default's other settings but
//! the per-kernel fit (so that the systems compare with each other and with earlier figures), and
//! of the paper's whole system (`paper`); and one DOF of the PLL for N = 10, 25, 50 kernels with
//! each fit of the weights.
//!
//! `cargo bench -p rhythm-learner --bench step`. The learner keeps learning a periodic signal
//! across iterations (as in the daemon), so every iteration is a steady-state tick.

use criterion::{Criterion, criterion_group, criterion_main};
use rhythm_learner::params::{CanonicalKind, Fit};
use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use std::hint::black_box;

/// One period (1 s) of the Fig. 8 signal per DOF, phase-shifted across DOF.
fn samples(params: &LearnerParams, n_dof: usize) -> Vec<Vec<f64>> {
    (0..(1.0 / params.dt).round() as usize)
        .map(|k| {
            let t = k as f64 * params.dt;
            (0..n_dof)
                .map(|d| Signal::Fig8.value(t + 0.1 * d as f64))
                .collect()
        })
        .collect()
}

fn bench_system(c: &mut Criterion, name: &str, params: &LearnerParams, dofs: &[usize]) {
    for &n_dof in dofs {
        let samples = samples(params, n_dof);
        let mut learner = Learner::new(params, n_dof).unwrap();
        for _ in 0..10 {
            for s in &samples {
                learner.step(Some(s)).unwrap();
            }
        }
        let mut k = 0usize;
        c.bench_function(&format!("learn_step/{name}/dof{n_dof}"), |b| {
            b.iter(|| {
                learner.step(Some(black_box(&samples[k]))).unwrap();
                k = (k + 1) % samples.len();
            })
        });
        learner.set_mode(LearnerMode::Replay);
        c.bench_function(&format!("replay_step/{name}/dof{n_dof}"), |b| {
            b.iter(|| {
                learner.step(None).unwrap();
                black_box(learner.y(0))
            })
        });
    }
}

fn bench_steps(c: &mut Criterion) {
    bench_system(c, "default", &LearnerParams::default(), &[1, 64]);
    for (name, system) in [
        ("pll", CanonicalKind::Pll),
        ("fourier", CanonicalKind::Fourier),
        ("pool", CanonicalKind::Pool),
    ] {
        let mut params = LearnerParams::default();
        params.canonical.system = system;
        params.output.fit = Fit::PerKernel;
        bench_system(c, name, &params, &[1, 64]);
    }
    bench_system(c, "paper", &LearnerParams::paper(), &[1, 64]);
    for fit in [Fit::PerKernel, Fit::Global] {
        for n in [10, 25, 50] {
            let mut params = LearnerParams::default();
            params.output.fit = fit;
            params.output.n = n;
            let name = format!("pll-{fit:?}-n{n}").to_lowercase();
            bench_system(c, &name, &params, &[1]);
        }
    }
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
