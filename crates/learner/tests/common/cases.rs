//! The cases the robust canonical system is judged on, and the measurements of one run: the
//! paper's signals with noise, offsets, scales, drifts and frequencies, each against the truth it
//! was made from (its phase, its fundamental, its clean waveform).

#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rhythm_learner::lwr;
use rhythm_learner::params::{CanonicalKind, Fit};
use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use std::f64::consts::TAU;

/// How a paper signal is transformed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variation {
    /// As in the paper.
    Plain,
    /// A DC offset of ten times the oscillation's amplitude.
    Offset,
    /// Multiplied by a factor (0.001 and 1000 in the cases).
    Scale(f64),
    /// Amplitude drifting by ±30 % over 20 s.
    AmplitudeDrift,
    /// Offset drifting by one amplitude over 20 s.
    OffsetDrift,
    /// Time scaled so that the fundamental is this many Hz.
    Fundamental(f64),
    /// Frequency drifting by ±20 % over 30 s (as a hand does).
    FrequencyDrift,
}

/// One demonstration with its ground truth.
#[derive(Debug, Clone)]
pub struct Case {
    pub signal: Signal,
    pub variation: Variation,
    /// Additive Gaussian noise, as a fraction of the clean signal's RMS.
    pub noise: f64,
    pub seconds: f64,
    /// Time scale: the clean signal is base(t·time_scale).
    time_scale: f64,
    amplitude: f64,
    rms: f64,
}

impl Case {
    pub fn new(signal: Signal, variation: Variation, noise: f64) -> Self {
        let time_scale = match variation {
            // Fig. 9's fundamental is 0.5 Hz, the others' 1 Hz.
            Variation::Fundamental(hz) => hz / (signal.fundamental(100.0) / TAU),
            _ => 1.0,
        };
        // Amplitude (half the peak-to-peak) and RMS of the base signal over its steady part.
        let samples: Vec<f64> = (0..20_000)
            .map(|k| signal.value(40.0 + k as f64 * 0.001))
            .collect();
        let (lo, hi) = samples
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let rms =
            (samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / samples.len() as f64).sqrt();
        let base_seconds = match signal {
            Signal::Fig3 => 40.0,
            Signal::Fig10 => 60.0,
            _ => 30.0,
        };
        let period = 1.0 / (signal.fundamental(100.0) / TAU * time_scale);
        let seconds = (base_seconds / time_scale)
            .max(base_seconds)
            .max(12.0 * period);
        Self {
            signal,
            variation,
            noise,
            seconds,
            time_scale,
            amplitude: (hi - lo) / 2.0,
            rms,
        }
    }

    pub fn name(&self) -> String {
        format!(
            "{} {:?}{}",
            self.signal.name(),
            self.variation,
            if self.noise > 0.0 { " noisy" } else { "" }
        )
    }

    /// The base signal's own time for wall time t (the frequency drift warps it).
    fn warp(&self, t: f64) -> f64 {
        match self.variation {
            Variation::FrequencyDrift => t - 0.2 * 30.0 / TAU * ((TAU * t / 30.0).cos() - 1.0),
            _ => t * self.time_scale,
        }
    }

    /// d(warp)/dt.
    fn warp_rate(&self, t: f64) -> f64 {
        match self.variation {
            Variation::FrequencyDrift => 1.0 + 0.2 * (TAU * t / 30.0).sin(),
            _ => self.time_scale,
        }
    }

    /// The clean demonstration at t.
    pub fn clean(&self, t: f64) -> f64 {
        let y = self.signal.value(self.warp(t));
        let a = self.amplitude;
        match self.variation {
            Variation::Offset => 10.0 * a + y,
            Variation::Scale(s) => s * y,
            Variation::AmplitudeDrift => y * (1.0 + 0.3 * (TAU * t / 20.0).sin()),
            Variation::OffsetDrift => y + a * (TAU * t / 20.0).sin(),
            _ => y,
        }
    }

    /// The factor from the base signal's units to the demonstration's.
    pub fn units(&self) -> f64 {
        match self.variation {
            Variation::Scale(s) => s,
            _ => 1.0,
        }
    }

    /// The true fundamental at t, rad/s.
    pub fn fundamental(&self, t: f64) -> f64 {
        self.signal.fundamental(self.warp(t)) * self.warp_rate(t)
    }

    /// The true phase of the fundamental at t, rad (unwrapped).
    pub fn phase(&self, t: f64) -> f64 {
        self.signal.phase(self.warp(t))
    }

    /// Times after which the fundamental is stationary and a lock is due: the start, or Fig. 3's
    /// steps; None where it changes slowly (Fig. 10's fading, a drifting frequency).
    pub fn lock_deadlines(&self) -> Vec<(f64, f64)> {
        let period = TAU / self.fundamental(self.seconds);
        let due = 5.0f64.max(4.0 * period);
        match (self.signal, self.variation) {
            (Signal::Fig3, _) => vec![(20.0, 25.0), (30.0, 35.0)],
            (Signal::Fig10, _) | (_, Variation::FrequencyDrift) => vec![],
            _ => vec![(0.0, due)],
        }
    }

    /// The demonstration as sampled, noise included, deterministic in `seed`.
    pub fn samples(&self, dt: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let sigma = self.noise * self.rms * self.units();
        let normal = Normal::new(0.0, sigma.max(f64::MIN_POSITIVE)).unwrap();
        (0..(self.seconds / dt).round() as usize)
            .map(|k| {
                let t = k as f64 * dt;
                self.clean(t)
                    + if self.noise > 0.0 {
                        normal.sample(&mut rng)
                    } else {
                        0.0
                    }
            })
            .collect()
    }
}

/// What one run of a learner on a case measured.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Mean relative error of Ω over the last 5 s.
    pub end_error: f64,
    /// For each lock deadline, when Ω was last outside 2 % of the truth before the end of the
    /// stationary stretch (None: never within).
    pub lock_times: Vec<Option<f64>>,
    /// Fraction of the last 5 s with the lock flag set.
    pub locked_at_end: f64,
    /// Largest per-tick step of Φ relative to Ω·dt.
    pub max_phase_step: f64,
    /// Mean of |Ω − ω|/ω over the last 5 s.
    pub end_instantaneous_error: f64,
    /// Replay RMS error, aligned in phase, relative to the clean signal's RMS.
    pub replay_error: f64,
}

/// Parameters of the robust default with a random initial frequency.
pub fn robust_params(seed: u64) -> LearnerParams {
    system_params(CanonicalKind::Pll, seed)
}

/// Parameters of a canonical system with a random initial frequency (and, for the pool, a random
/// set of them).
pub fn system_params(system: CanonicalKind, seed: u64) -> LearnerParams {
    let mut p = LearnerParams::default();
    p.canonical.system = system;
    if system == CanonicalKind::Pool {
        // The paper's pool with its own settings, only the initial frequencies drawn.
        p = LearnerParams::paper();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = (TAU * 0.25f64, TAU * 6.0f64);
    let mut draw = || (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp();
    p.canonical.robust.omega0 = draw();
    let mut omega0: Vec<f64> = (0..p.canonical.pool.m).map(|_| draw()).collect();
    omega0.sort_by(f64::total_cmp);
    p.canonical.pool.omega0 = omega0;
    p
}

/// Runs the learner on the case, then replays it, and measures.
pub fn measure(case: &Case, params: &LearnerParams, seed: u64) -> Outcome {
    let dt = params.dt;
    let samples = case.samples(dt, seed);
    let mut learner = Learner::new(params, 1).unwrap();
    let mut omegas = Vec::with_capacity(samples.len());
    let mut max_step = 0.0f64;
    let mut locked_end = 0usize;
    let end_from = case.seconds - 5.0;
    for (k, &y) in samples.iter().enumerate() {
        let before = learner.phase(0);
        learner.step(Some(&[y])).unwrap();
        let step = rhythm_learner::phase::wrap_pi(learner.phase(0) - before).abs();
        if learner.omega(0) > 0.0 {
            max_step = max_step.max(step / (learner.omega(0) * dt));
        }
        let t = (k + 1) as f64 * dt;
        omegas.push((t, learner.omega(0)));
        if t >= end_from && learner.locked(0) {
            locked_end += 1;
        }
    }
    let tail: Vec<&(f64, f64)> = omegas.iter().filter(|(t, _)| *t >= end_from).collect();
    let mean_omega = tail.iter().map(|(_, w)| w).sum::<f64>() / tail.len() as f64;
    let truth_end = tail.iter().map(|(t, _)| case.fundamental(*t)).sum::<f64>() / tail.len() as f64;
    let inst = tail
        .iter()
        .map(|(t, w)| (w - case.fundamental(*t)).abs() / case.fundamental(*t))
        .sum::<f64>()
        / tail.len() as f64;
    let lock_times = case
        .lock_deadlines()
        .iter()
        .map(|&(from, _)| {
            let until = case
                .lock_deadlines()
                .iter()
                .map(|d| d.0)
                .filter(|&s| s > from)
                .fold(case.seconds, f64::min);
            let stretch: Vec<&(f64, f64)> = omegas
                .iter()
                .filter(|(t, _)| *t >= from && *t < until)
                .collect();
            let last_bad = stretch
                .iter()
                .rev()
                .find(|(t, w)| (w - case.fundamental(*t)).abs() > 0.02 * case.fundamental(*t));
            match last_bad {
                None => Some(from),
                Some((t, _)) if *t < until - 1.0 => Some(*t),
                Some(_) => None,
            }
        })
        .collect();
    learner.set_mode(LearnerMode::Replay);
    let replay = aligned_replay(case, &mut learner, dt);
    Outcome {
        end_error: (mean_omega - truth_end).abs() / truth_end,
        lock_times,
        locked_at_end: locked_end as f64 / tail.len() as f64,
        max_phase_step: max_step,
        end_instantaneous_error: inst,
        replay_error: replay / (case.rms * case.units()),
    }
}

impl Case {
    /// What a replay should reproduce: the last period of the clean demonstration, repeated
    /// (the same as the clean signal where nothing drifts).
    pub fn continuation(&self, t: f64) -> f64 {
        let end = self.seconds;
        let period = TAU / self.fundamental(end);
        self.clean(end - period + (t - end).rem_euclid(period))
    }
}

/// The shape error of a replay: one period of it (at its own Ω, after one period of settling)
/// against the last period of the clean demonstration, both as functions of the phase, with the
/// best phase offset; RMS in the demonstration's units.
fn aligned_replay(case: &Case, learner: &mut Learner, dt: f64) -> f64 {
    let period = TAU / learner.omega(0);
    let settle = (period / dt).round() as usize;
    let samples = (period / dt).round() as usize;
    let ys: Vec<f64> = (0..settle + samples)
        .map(|_| {
            learner.step(None).unwrap();
            learner.y(0)
        })
        .skip(settle)
        .collect();
    shape_error(case, &ys)
}

/// RMS over one period of `ys` (sample i at phase fraction i/len) against the last period of the
/// clean demonstration, minimised over the phase offset.
fn shape_error(case: &Case, ys: &[f64]) -> f64 {
    let end = case.seconds;
    let period = TAU / case.fundamental(end);
    let n = ys.len() as f64;
    (0..400)
        .map(|j| {
            let offset = j as f64 / 400.0;
            let sq: f64 = ys
                .iter()
                .enumerate()
                .map(|(i, y)| {
                    let fraction = (offset + i as f64 / n).fract();
                    (y - case.clean(end - period + fraction * period)).powi(2)
                })
                .sum();
            (sq / n).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The reference: batch LWR of the same (noisy) demonstration at the true phase, with the same
/// derivative filter and g at the true baseline, replayed through the same output system at the
/// true frequency; its aligned replay error relative to the clean RMS.
pub fn batch_reference(case: &Case, params: &LearnerParams, seed: u64) -> f64 {
    batch_reference_by(case, params, seed, Fit::PerKernel)
}

/// [`batch_reference`] with the weights fitted by `fit`.
pub fn batch_reference_by(case: &Case, params: &LearnerParams, seed: u64, fit: Fit) -> f64 {
    let samples = case.samples(params.dt, seed);
    let end = case.seconds;
    let period = TAU / case.fundamental(end);
    // The true baseline over the last period.
    let g = (0..1000)
        .map(|j| case.clean(end - period * j as f64 / 1000.0))
        .sum::<f64>()
        / 1000.0;
    let truth = lwr::Truth {
        phase: |t| case.phase(t),
        omega: |t| case.fundamental(t),
    };
    // Fit on the last five periods: about what the on-line fit remembers.
    let ys = lwr::reference_replay(params, fit, &samples, &truth, g, 5.0, case.clean(end));
    shape_error(case, &ys) / (case.rms * case.units())
}

/// Every case the learner is held to: the paper's signals clean and noisy, and the variations.
pub fn all_cases() -> Vec<Case> {
    let signals = [
        Signal::Fig3,
        Signal::Fig4,
        Signal::Fig6,
        Signal::Fig7,
        Signal::Fig8,
        Signal::Fig9,
        Signal::Fig10,
        Signal::Fig14,
    ];
    let mut cases = Vec::new();
    for s in signals {
        cases.push(Case::new(s, Variation::Plain, 0.0));
        cases.push(Case::new(s, Variation::Plain, 0.1));
    }
    let stationary = [
        Signal::Fig4,
        Signal::Fig6,
        Signal::Fig7,
        Signal::Fig8,
        Signal::Fig9,
        Signal::Fig14,
    ];
    for s in stationary {
        for v in [
            Variation::Offset,
            Variation::Scale(1e-3),
            Variation::Scale(1e3),
            Variation::AmplitudeDrift,
            Variation::OffsetDrift,
            Variation::FrequencyDrift,
        ] {
            cases.push(Case::new(s, v, 0.0));
        }
        for hz in [0.3, 0.6, 1.5, 3.0, 5.0] {
            cases.push(Case::new(s, Variation::Fundamental(hz), 0.0));
        }
    }
    cases
}

/// A random seed stream for repeated runs.
pub fn seeds(n: usize) -> Vec<u64> {
    let mut rng = ChaCha8Rng::seed_from_u64(2011);
    (0..n).map(|_| rng.random()).collect()
}
