//! The paper's system, exactly as its equations say, against the paper's figures and against
//! closed-form mathematics: Figs. 3, 4, 6/8, 7 and 10, the RLS oracle, and the known-frequency fit.

#![allow(clippy::field_reassign_with_default)] // one changed field per case reads best

mod common;

use common::{batch_weights, replay_rms, rms, run, settle_time};
use rhythm_learner::kernels::Kernels;
use rhythm_learner::lwr::{self, Prior};
use rhythm_learner::params::CanonicalKind;
use rhythm_learner::rls::KernelRls;
use rhythm_learner::signals::{FIG10_ONSET, Signal, fig3_omega};
use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use std::f64::consts::{PI, TAU};

fn pool(m: usize, omega0: &[f64]) -> LearnerParams {
    let mut p = LearnerParams::paper();
    p.canonical.pool.m = m;
    p.canonical.pool.omega0 = omega0.to_vec();
    p
}

/// The initial frequencies of Fig. 4, as printed in the paper (3.14 is the paper's, not π).
#[allow(clippy::approx_constant)]
const FIG4_OMEGA0: [f64; 5] = [3.14, 6.59, 8.17, 31.41, 43.98];

#[test]
fn fig3_one_oscillator_follows_every_step_within_5_s() {
    let params = pool(1, &[TAU]);
    let (_, rows) = run(&params, 40.0, |t| Signal::Fig3.value(t));
    // The steps of ω_t at 20 s (10 → 22 rad/s) and 30 s (22 → 17 rad/s), and the end of the
    // chirp at 16 s.
    for (step, until) in [(16.0, 20.0), (20.0, 30.0), (30.0, 40.0)] {
        let settled = settle_time(&rows, step, until, 0.02, fig3_omega).unwrap_or_else(|| {
            panic!("Ω not within 2 % of ω_t by {until} s after the change at {step} s")
        });
        eprintln!(
            "fig3: within 2 % {:.2} s after the change at {step} s",
            settled - step
        );
        assert!(
            settled - step <= 5.0,
            "settled {:.2} s after the step at {step} s",
            settled - step
        );
    }
    // On the chirp (−0.625 rad/s²) the oscillator follows with the constant lag of a first-order
    // frequency loop on a ramp: about one second of the ramp.
    let lag = rows
        .iter()
        .filter(|r| r[0] >= 8.0 && r[0] < 16.0)
        .map(|r| r[1] - fig3_omega(r[0]))
        .fold(0.0f64, |a, e| a.max(e.abs()));
    eprintln!(
        "fig3: largest lag on the chirp after 8 s: {lag:.3} rad/s ({:.2} s of the ramp)",
        lag / 0.625
    );
    assert!(lag < 0.8, "lag on the chirp {lag} rad/s");
}

#[test]
fn fig4_five_oscillators_find_the_five_components() {
    let params = pool(5, &FIG4_OMEGA0);
    let (learner, _) = run(&params, 60.0, |t| Signal::Fig4.value(t));
    let rhythm_learner::canonical::Canonical::Pool(p) = learner.canonical(0) else {
        unreachable!()
    };
    let mut found: Vec<f64> = p.frequencies().iter().map(|w| w.abs()).collect();
    found.sort_by(f64::total_cmp);
    let want = [0.0, 2.0 * PI, 4.0 * PI, 6.0 * PI, 12.0 * PI];
    for (f, w) in found.iter().zip(want) {
        let tol = if w == 0.0 { 0.1 } else { 0.02 * w };
        assert!((f - w).abs() <= tol, "found {found:?}, want {want:?}");
    }
}

#[test]
fn fig8_frequency_within_5_s_and_small_learning_error() {
    let params = LearnerParams::paper();
    let (_, rows) = run(&params, 30.0, |t| Signal::Fig8.value(t));
    let settled =
        settle_time(&rows, 0.0, 30.0, 0.02, |_| TAU).expect("Ω never settled within 2 % of 2π");
    assert!(settled <= 5.0, "Ω settled at {settled:.2} s");
    let err = rms(&rows, 25.0, 30.0, 3, 4);
    let signal = (rows
        .iter()
        .filter(|r| r[0] >= 25.0)
        .map(|r| r[3] * r[3])
        .sum::<f64>()
        / 500.0)
        .sqrt();
    eprintln!(
        "fig8: Ω within 2 % from {settled:.2} s; learning error RMS of the last 5 s {err:.4} ({:.2} % of the signal RMS)",
        100.0 * err / signal
    );
    assert!(
        err < 0.08 * signal,
        "learning error {err} vs signal RMS {signal}"
    );
}

/// Replay error of a primitive learned on-line, aligned in phase with the demonstration by the
/// best shift over one period.
fn aligned_replay_error(
    params: &LearnerParams,
    learn_s: f64,
    f: impl Fn(f64) -> f64,
    omega: f64,
) -> f64 {
    let (mut learner, _) = run(params, learn_s, &f);
    learner.set_mode(LearnerMode::Replay);
    learner.set_omega(0, omega).unwrap();
    let dt = params.dt;
    let ys: Vec<f64> = (0..(3.0 * TAU / omega / dt) as usize)
        .map(|_| {
            learner.step(None).unwrap();
            learner.y(0)
        })
        .collect();
    rhythm_learner::signals::aligned_rms(&ys, 0.0, dt, TAU / omega, 2000, f).0
}

#[test]
fn fig7_replay_error_falls_as_n_grows() {
    let f = |t: f64| Signal::Fig7.value(t);
    let mut errors = Vec::new();
    for n in [10usize, 25, 50] {
        let mut params = pool(5, &FIG4_OMEGA0);
        params.output.n = n;
        errors.push(aligned_replay_error(&params, 30.0, f, TAU));
    }
    eprintln!("fig7: replay RMS error for N = 10, 25, 50: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
}

#[test]
fn rls_equals_batch_weighted_least_squares() {
    let (n, h) = (25, 62.5);
    let kernels = Kernels::new(n, h);
    let mut psi = vec![0.0; n];
    let (mut phases, mut targets) = (Vec::new(), Vec::new());
    for k in 0..3000 {
        let t = k as f64 * 0.01;
        let phase = 5.3 * t + 0.4 * (0.7 * t).sin();
        phases.push(phase);
        targets.push(10.0 * (phase).sin() + 3.0 * (2.0 * phase + 1.0).cos() + 0.5);
    }
    for lambda in [1.0, 0.999] {
        let mut rls = KernelRls::new(n, 1.0, lambda, f64::INFINITY);
        for (&phase, &f) in phases.iter().zip(&targets) {
            kernels.eval(phase, &mut psi);
            rls.update(&psi, f, 1.0);
        }
        let batch = lwr::fit(
            &kernels,
            &phases,
            &targets,
            1.0,
            lambda,
            Some(Prior { w0: 0.0, p0: 1.0 }),
        );
        for (a, b) in rls.weights().iter().zip(&batch) {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "λ = {lambda}: RLS {a} vs batch {b}"
            );
        }
    }
}

#[test]
fn known_frequency_replay_is_within_10_percent_of_the_batch_fit() {
    for signal in [Signal::Fig6, Signal::Fig7, Signal::Fig14] {
        let f = |t: f64| signal.value(t);
        let mut params = LearnerParams::paper();
        params.canonical.system = CanonicalKind::Fixed;
        params.canonical.fixed.omega = TAU;
        let (learner, _) = run(&params, 20.0, f);
        let online = replay_rms(&params, learner.weights(0), TAU, 3.0, 5.0, f);
        let batch = replay_rms(
            &params,
            &batch_weights(&params, TAU, 10, f),
            TAU,
            3.0,
            5.0,
            f,
        );
        eprintln!(
            "{}: replay RMS on-line {online:.5}, batch LWR {batch:.5}",
            signal.name()
        );
        assert!(
            online <= 1.1 * batch,
            "{}: on-line {online} vs batch {batch}",
            signal.name()
        );
    }
}

#[test]
fn fig10_omega_moves_to_the_lower_fundamental() {
    let params = LearnerParams::paper();
    let (_, rows) = run(&params, 60.0, |t| Signal::Fig10.value(t));
    let settled =
        settle_time(&rows, FIG10_ONSET, 60.0, 0.02, |_| TAU).expect("Ω never moved to 2π");
    let before = rows
        .iter()
        .filter(|r| r[0] > FIG10_ONSET - 3.0 && r[0] < FIG10_ONSET)
        .map(|r| r[1])
        .sum::<f64>()
        / 300.0;
    // Before the onset the literal logic block reports an idle oscillator (α ≈ 0) below 4π:
    // the fragility the robust default removes. Recorded, not asserted.
    eprintln!(
        "fig10: Ω before the onset {before:.2} rad/s (true 4π); at 2π (within 2 %) from t = {settled:.1} s"
    );
    assert!(settled < 50.0);
}

/// Largest per-tick change of (y, z, Φ) over ticks 1000.. of a run on `f`, switching mode every
/// `switch_every` ticks (0: never).
fn largest_steps(params: &LearnerParams, f: impl Fn(f64) -> f64, switch_every: usize) -> [f64; 3] {
    let mut learner = Learner::new(params, 1).unwrap();
    let mut last = (learner.y(0), learner.z(0), learner.phase(0));
    let mut worst = [0.0f64; 3];
    for k in 0..6000 {
        let t = k as f64 * params.dt;
        if switch_every > 0 && k >= 1500 && k % switch_every == switch_every / 2 {
            let next = if learner.mode() == LearnerMode::Learn {
                LearnerMode::Replay
            } else {
                LearnerMode::Learn
            };
            let before = (learner.y(0), learner.z(0), learner.phase(0));
            learner.set_mode(next);
            assert_eq!(
                before,
                (learner.y(0), learner.z(0), learner.phase(0)),
                "set_mode moved the state"
            );
        }
        learner.step(Some(&[f(t)])).unwrap();
        let now = (learner.y(0), learner.z(0), learner.phase(0));
        if k > 1000 {
            worst[0] = worst[0].max((now.0 - last.0).abs());
            worst[1] = worst[1].max((now.1 - last.1).abs());
            worst[2] = worst[2].max(rhythm_learner::phase::wrap_pi(now.2 - last.2).abs());
        }
        last = now;
    }
    worst
}

#[test]
fn switching_modes_never_makes_y_z_or_phase_jump() {
    // Clocks whose own Φ cannot jump, so that any jump would be the switch's: the known-frequency
    // clock, and a converged one-oscillator pool on a sine. (The full pool's Φ jumps by itself when
    // its choice flips between near-duplicate oscillators: the robust default's business.)
    let mut fixed = LearnerParams::paper();
    fixed.canonical.system = CanonicalKind::Fixed;
    let one = pool(1, &[TAU]);
    for (name, params, f) in [
        (
            "fixed clock, Fig. 8",
            fixed,
            (|t| Signal::Fig8.value(t)) as fn(f64) -> f64,
        ),
        (
            "one oscillator, sine",
            one,
            (|t: f64| (TAU * t).sin()) as fn(f64) -> f64,
        ),
    ] {
        let steady = largest_steps(&params, f, 0);
        let switching = largest_steps(&params, f, 700);
        eprintln!(
            "{name}: largest per-tick change (y, z, Φ) steady {steady:?}, switching every 7 s {switching:?}"
        );
        for i in 0..3 {
            assert!(
                switching[i] <= 1.25 * steady[i] + 1e-12,
                "{name}, component {i}: {switching:?} vs steady {steady:?}"
            );
        }
    }
}

#[test]
fn bad_samples_are_refused_and_change_nothing() {
    let mut learner = Learner::new(&LearnerParams::paper(), 2).unwrap();
    learner.step(Some(&[0.1, 0.2])).unwrap();
    let before = format!("{learner:?}");
    assert!(learner.step(Some(&[f64::NAN, 0.0])).is_err());
    assert!(learner.step(Some(&[0.0, f64::INFINITY])).is_err());
    assert!(learner.step(Some(&[0.0])).is_err());
    assert!(learner.set_omega(0, -1.0).is_err());
    assert!(learner.set_goal(5, 0.0).is_err());
    assert_eq!(before, format!("{learner:?}"));
}

#[test]
fn euler_at_the_tick_reaches_the_frequencies_of_a_hundredfold_finer_step() {
    // The pool is integrated by explicit Euler at dt = 0.01 s, as the paper's 100 Hz loop; the
    // continuous system is approximated by the same scheme at dt = 0.0001 s. Compared: the mean
    // of each oscillator's |ω| over the last 10 s, within 1 % (0.1 rad/s for the offset).
    for (signal, omega0, seconds) in [
        (Signal::Fig3, vec![TAU], 40.0),
        (Signal::Fig4, FIG4_OMEGA0.to_vec(), 60.0),
    ] {
        let frequencies = |dt: f64| {
            let mut params = pool(omega0.len(), &omega0);
            params.dt = dt;
            let mut learner = Learner::new(&params, 1).unwrap();
            let ticks = (seconds / dt).round() as usize;
            let tail = (10.0 / dt).round() as usize;
            let mut mean = vec![0.0; omega0.len()];
            for k in 0..ticks {
                learner.step(Some(&[signal.value(k as f64 * dt)])).unwrap();
                if k >= ticks - tail {
                    let rhythm_learner::canonical::Canonical::Pool(p) = learner.canonical(0) else {
                        unreachable!()
                    };
                    for (m, w) in mean.iter_mut().zip(p.frequencies()) {
                        *m += w.abs() / tail as f64;
                    }
                }
            }
            mean.sort_by(f64::total_cmp);
            mean
        };
        let (coarse, fine) = (frequencies(0.01), frequencies(0.0001));
        eprintln!(
            "{}: mean ω at dt = 0.01 {coarse:.4?}, at dt = 0.0001 {fine:.4?}",
            signal.name()
        );
        for (c, f) in coarse.iter().zip(&fine) {
            assert!(
                (c - f).abs() <= (0.01 * f).max(0.1),
                "{}: {coarse:?} vs {fine:?}",
                signal.name()
            );
        }
    }
}
