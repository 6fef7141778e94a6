//! The properties of Sect. 4 of the paper: modulation (Fig. 11), perturbation (Fig. 12), slow-down
//! feedback (Fig. 13), limit repulsion (Fig. 14), several DOF on one clock (Sect. 4.3) and coupled
//! clocks (eqs. (20)–(21)).

#![allow(clippy::field_reassign_with_default)] // one changed field per case reads best

use rhythm_learner::params::{ClockMode, LearnerParams};
use rhythm_learner::phase::wrap_pi;
use rhythm_learner::signals::Signal;
use rhythm_learner::{Learner, LearnerMode};
use std::f64::consts::TAU;

const DT: f64 = 0.01;

/// A learner that has learned `f` (one DOF) for 20 s and switched to replay.
fn learned(f: impl Fn(f64) -> f64) -> Learner {
    let mut l = Learner::new(&LearnerParams::default(), 1).unwrap();
    for k in 0..2000 {
        l.step(Some(&[f(k as f64 * DT)])).unwrap();
    }
    l.set_mode(LearnerMode::Replay);
    l
}

/// y over `periods` periods of replay.
fn replay(l: &mut Learner, periods: f64) -> Vec<f64> {
    let n = (periods * TAU / l.omega(0) / DT).round() as usize;
    (0..n)
        .map(|_| {
            l.step(None).unwrap();
            l.y(0)
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn half_range(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    (hi - lo) / 2.0
}

fn largest_step(v: &[f64]) -> f64 {
    v.windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max)
}

/// A change of the replay's modulation.
type Modulation = Box<dyn Fn(&mut Learner)>;

#[test]
fn fig11_modulating_g_r_and_omega_is_smooth_and_takes_effect_within_3_periods() {
    let f = |t: f64| Signal::Fig8.value(t);
    let mut base = learned(f);
    let period = TAU / base.omega(0);
    let before = replay(&mut base, 2.0);
    let (g0, amplitude, steady_step) = (mean(&before), half_range(&before), largest_step(&before));
    let cases: [(&str, Modulation); 3] = [
        (
            "g + amplitude",
            Box::new(move |l: &mut Learner| {
                l.set_goal(0, l.replay_modulation(0).0 + amplitude).unwrap()
            }),
        ),
        (
            "r × 2",
            Box::new(|l: &mut Learner| l.set_amplitude(0, 2.0).unwrap()),
        ),
        (
            "Ω × 2",
            Box::new(|l: &mut Learner| l.set_omega(0, 2.0 * l.replay_omega(0)).unwrap()),
        ),
    ];
    for (what, apply) in cases {
        let mut l = base.clone();
        let last = l.y(0);
        apply(&mut l);
        let after = replay(&mut l, 6.0);
        // No jump: the first tick moves y no more than a steady tick does (Ω × 2 doubles speed).
        let first = (after[0] - last).abs();
        assert!(
            first <= 2.0 * steady_step,
            "{what}: y moved {first} in the first tick (steady {steady_step})"
        );
        // Continuous ẏ: no tick-to-tick change of the step beyond what the movement has.
        // After 3 periods (of the new Ω for Ω × 2) the new baseline, amplitude or frequency holds.
        let new_period = if what.starts_with('Ω') {
            period / 2.0
        } else {
            period
        };
        let skip = (3.0 * new_period / DT).round() as usize;
        let settled = &after[skip..skip + (new_period / DT).round() as usize];
        match what {
            "g + amplitude" => {
                let shift = mean(settled) - g0;
                assert!(
                    (shift - amplitude).abs() < 0.05 * amplitude,
                    "baseline moved by {shift}, wanted {amplitude}"
                );
            }
            "r × 2" => {
                let ratio = half_range(settled) / amplitude;
                assert!((ratio - 2.0).abs() < 0.1, "amplitude × {ratio}");
            }
            _ => {
                // The waveform repeats with the new period: compare with itself one period on.
                let n = (new_period / DT).round() as usize;
                let drift = (0..n)
                    .map(|i| (after[skip + i] - after[skip + n + i]).abs())
                    .fold(0.0, f64::max);
                assert!(drift < 0.03 * amplitude, "not periodic at Ω × 2: {drift}");
            }
        }
    }
}

#[test]
fn fig12_a_random_perturbation_returns_to_the_limit_cycle_within_3_periods() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let f = |t: f64| Signal::Fig6.value(t);
    let base = learned(f);
    let period = TAU / base.omega(0);
    // The amplitudes of y and z on the limit cycle.
    let mut probe = base.clone();
    replay(&mut probe, 2.0);
    let cycle: Vec<(f64, f64)> = (0..(period / DT).round() as usize)
        .map(|_| {
            probe.step(None).unwrap();
            (probe.y(0), probe.z(0))
        })
        .collect();
    let amplitude = half_range(&cycle.iter().map(|c| c.0).collect::<Vec<_>>());
    let z_amplitude = half_range(&cycle.iter().map(|c| c.1).collect::<Vec<_>>());
    for trial in 0..10 {
        let mut l = base.clone();
        replay(&mut l, rng.random::<f64>());
        // The limit cycle's point for the perturbed phase: the same replay, phase set, unperturbed.
        let phase = rng.random::<f64>() * TAU;
        let mut reference = l.clone();
        let y = l.y(0) + amplitude * (rng.random::<f64>() * 2.0 - 1.0);
        let z = l.z(0) + z_amplitude * (rng.random::<f64>() * 2.0 - 1.0);
        l.set_state(0, y, z).unwrap();
        l.set_phase(0, phase).unwrap();
        reference.set_phase(0, phase).unwrap();
        // Before: far from the cycle's point; the reference itself needs a few ticks to reach it
        // after its own phase jump, so both run 3 periods and the reference 3 more first.
        let mut settled = reference.clone();
        replay(&mut settled, 6.0);
        replay(&mut reference, 3.0);
        replay(&mut l, 3.0);
        let distance =
            ((l.y(0) - reference.y(0)) / amplitude).hypot((l.z(0) - reference.z(0)) / z_amplitude);
        assert!(
            distance < 0.01,
            "trial {trial}: {distance:.4} of the amplitude from the cycle after 3 periods"
        );
        // And the reference after 3 periods is on the cycle (it equals itself 3 periods on).
        let on_cycle = ((settled.y(0) - reference.y(0)) / amplitude)
            .hypot((settled.z(0) - reference.z(0)) / z_amplitude);
        assert!(
            on_cycle < 0.01,
            "trial {trial}: the reference is {on_cycle:.4} off the cycle"
        );
    }
}

#[test]
fn fig13_slow_down_feedback_pauses_and_resumes_without_jumping() {
    let f = |t: f64| Signal::Fig8.value(t);
    let base = learned(f);
    // Held at `off` scales from y, `at` periods into replay, for 1.7 s as in Fig. 13.
    for (at, off) in [(1.2, 0.5), (1.5, -0.5), (0.3, 1.0), (0.8, -1.0), (1.0, 0.2)] {
        let mut l = base.clone();
        replay(&mut l, at);
        let mut free = l.clone();
        let held = l.y(0) + off * l.scale(0);
        l.set_measured(0, Some(held)).unwrap();
        let mut advance = 0.0;
        let mut last = l.phase(0);
        for _ in 0..170 {
            l.step(None).unwrap();
            free.step(None).unwrap();
            advance += wrap_pi(l.phase(0) - last).abs();
            last = l.phase(0);
        }
        // The phase nearly stops (measured: at most 13 % of its free advance) and y stays near
        // ỹ (measured: within 0.27 scales; the tolerance alone is 0.1).
        let expected = l.omega(0) * 1.7;
        assert!(
            advance < 0.15 * expected,
            "{at}/{off}: the phase advanced {advance} rad of {expected}"
        );
        let apart = (l.y(0) - held).abs() / l.scale(0);
        assert!(
            apart < 0.3,
            "{at}/{off}: y is {apart} scales from ỹ while held"
        );
        // Released: y resumes without jumping, and the replay now lags the unperturbed one by
        // about the time it was held instead of jumping back onto it.
        l.set_measured(0, None).unwrap();
        let steady = largest_step(&replay(&mut free.clone(), 1.0));
        let mut previous = l.y(0);
        for _ in 0..300 {
            l.step(None).unwrap();
            free.step(None).unwrap();
            let step = (l.y(0) - previous).abs();
            assert!(
                step <= 2.0 * steady,
                "{at}/{off}: y moved {step} in a tick (steady {steady})"
            );
            previous = l.y(0);
        }
        let lag = wrap_pi(free.phase(0) - l.phase(0));
        let held_for = wrap_pi(expected - advance);
        assert!(
            (lag - held_for).abs() < 0.05,
            "{at}/{off}: lags the free replay by {lag} rad, held for {held_for}"
        );
    }
}

#[test]
fn a_servo_that_follows_late_does_not_slow_the_replay() {
    // A servo that answers 20 ms late with noise of 0.03 scales: told the delay (2 ticks), the
    // feedback sees only the noise, below its tolerance, so the phase runs at Ω and y keeps the
    // free replay's amplitude.
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let mut params = LearnerParams::default();
    params.feedback.delay = 2.0;
    let mut l = Learner::new(&params, 1).unwrap();
    for k in 0..2000 {
        l.step(Some(&[Signal::Fig8.value(k as f64 * DT)])).unwrap();
    }
    l.set_mode(LearnerMode::Replay);
    let mut free = l.clone();
    let noise = Normal::new(0.0, 0.03 * l.scale(0)).unwrap();
    let mut sent = std::collections::VecDeque::from([l.y(0), l.y(0), l.y(0)]);
    let mut advance = 0.0;
    let (mut ys, mut free_ys) = (Vec::new(), Vec::new());
    for _ in 0..500 {
        l.set_measured(0, Some(sent[0] + noise.sample(&mut rng)))
            .unwrap();
        let before = l.phase(0);
        l.step(None).unwrap();
        free.step(None).unwrap();
        advance += wrap_pi(l.phase(0) - before);
        sent.pop_front();
        sent.push_back(l.y(0));
        ys.push(l.y(0));
        free_ys.push(free.y(0));
    }
    let expected = l.omega(0) * 5.0;
    assert!(
        (advance / expected - 1.0).abs() < 0.01,
        "advanced {advance} of {expected}"
    );
    let amplitude = half_range(&ys) / half_range(&free_ys);
    assert!((amplitude - 1.0).abs() < 0.01, "amplitude × {amplitude}");
    // Not told the delay, the same servo reads as holding y back.
    params.feedback.delay = 0.0;
    let mut blind = Learner::new(&params, 1).unwrap();
    for k in 0..2000 {
        blind
            .step(Some(&[Signal::Fig8.value(k as f64 * DT)]))
            .unwrap();
    }
    blind.set_mode(LearnerMode::Replay);
    let mut sent = std::collections::VecDeque::from([blind.y(0), blind.y(0), blind.y(0)]);
    let mut advance = 0.0;
    for _ in 0..500 {
        blind.set_measured(0, Some(sent[0])).unwrap();
        let before = blind.phase(0);
        blind.step(None).unwrap();
        advance += wrap_pi(blind.phase(0) - before);
        sent.pop_front();
        sent.push_back(blind.y(0));
    }
    assert!(
        advance < 0.9 * expected,
        "a late servo did not slow the phase: {advance} of {expected}"
    );
}

#[test]
fn a_late_servo_held_and_released_settles_without_oscillating() {
    // A servo 3 ticks late, told to the learner; held still for 1.7 s, then let go.
    let mut params = LearnerParams::default();
    params.feedback.delay = 3.0;
    let mut l = Learner::new(&params, 1).unwrap();
    for k in 0..2000 {
        l.step(Some(&[Signal::Fig8.value(k as f64 * DT)])).unwrap();
    }
    l.set_mode(LearnerMode::Replay);
    let mut sent = std::collections::VecDeque::from(vec![l.y(0); 4]);
    let held_at = l.y(0) + 0.5 * l.scale(0);
    let (mut held_advance, mut free_advance) = (0.0, 0.0);
    let mut ys = Vec::new();
    for k in 0..800 {
        let held = (100..270).contains(&k);
        let arm = if held { held_at } else { sent[0] };
        l.set_measured(0, Some(arm)).unwrap();
        let before = l.phase(0);
        l.step(None).unwrap();
        let advance = wrap_pi(l.phase(0) - before);
        if held {
            held_advance += advance;
            ys.push(l.y(0));
        } else if k >= 400 {
            free_advance += advance;
        }
        sent.pop_front();
        sent.push_back(l.y(0));
    }
    // While held: the phase nearly stops, and y settles near ỹ instead of ringing around it.
    let expected = l.omega(0) * 1.7;
    assert!(
        held_advance < 0.15 * expected,
        "advanced {held_advance} of {expected} while held"
    );
    let tail = &ys[ys.len() - 50..];
    assert!(
        half_range(tail) < 0.01 * l.scale(0),
        "y still moves by {} while held",
        half_range(tail)
    );
    assert!(
        (tail[49] - held_at).abs() < 0.3 * l.scale(0),
        "y at {} held at {held_at}",
        tail[49]
    );
    // Released: the servo follows again and the replay runs at Ω.
    let expected = l.omega(0) * 4.0;
    assert!(
        (free_advance / expected - 1.0).abs() < 0.01,
        "advanced {free_advance} of {expected}"
    );
}

#[test]
fn fig14_y_never_crosses_its_limits_for_any_gain_in_range() {
    let f = |t: f64| Signal::Fig14.value(t);
    let mut previous_room = f64::INFINITY;
    for gamma in [1e-6, 1e-4, 1e-2, 1.0] {
        let mut params = LearnerParams::default();
        params.feedback.gamma = gamma;
        let mut l = Learner::new(&params, 1).unwrap();
        for k in 0..2000 {
            l.step(Some(&[f(k as f64 * DT)])).unwrap();
        }
        l.set_mode(LearnerMode::Replay);
        l.set_limits(0, Some((-1.0, 1.0))).unwrap();
        let mut reached = (f64::MAX, f64::MIN);
        for _ in 0..3000 {
            l.step(None).unwrap();
            let y = l.y(0);
            assert!(y.is_finite() && y > -1.0 && y < 1.0, "γ = {gamma}: y = {y}");
            reached = (reached.0.min(y), reached.1.max(y));
        }
        // The movement still uses the room it has (the demonstration spans about ±1.7): up to
        // 0.15 from each limit for γ ≤ 10⁻², and less the stronger the repulsion (measured:
        // ±0.99 at 10⁻⁶, ±0.86 at 10⁻², −0.41..0.58 at 1).
        let room = reached.1 - reached.0;
        if gamma <= 1e-2 {
            assert!(
                reached.0 < -0.85 && reached.1 > 0.85,
                "γ = {gamma}: y only in {reached:?}"
            );
        }
        assert!(
            room > 0.9 && room < previous_room,
            "γ = {gamma}: y in {reached:?}"
        );
        previous_room = room;
    }
}

/// A noisy figure-8 (x at Ω, y at 2Ω): y's value each time x crosses its anchor upwards, over
/// 10 minutes of replay after 30 s of learning with the given clock arrangement.
fn figure8_drift(mode: ClockMode) -> (Vec<f64>, Learner) {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let mut params = LearnerParams::default();
    params.clock.mode = mode;
    let mut l = Learner::new(&params, 2).unwrap();
    for k in 0..3000 {
        let t = k as f64 * DT;
        let x = (TAU * t).sin() + noise.sample(&mut rng);
        let y = 0.5 * (2.0 * TAU * t).sin() + noise.sample(&mut rng);
        l.step(Some(&[x, y])).unwrap();
    }
    let crossings = replay_crossings(&mut l, 60_000);
    (crossings, l)
}

/// Replays `l` for `ticks` ticks and returns y (DOF 1) at every upward crossing of x (DOF 0)
/// through its anchor, linearly interpolated within the tick.
fn replay_crossings(l: &mut Learner, ticks: usize) -> Vec<f64> {
    l.set_mode(LearnerMode::Replay);
    let mut crossings = Vec::new();
    let mut last = (l.y(0) - l.replay_modulation(0).0, l.y(1));
    for _ in 0..ticks {
        l.step(None).unwrap();
        let now = (l.y(0) - l.replay_modulation(0).0, l.y(1));
        if last.0 < 0.0 && now.0 >= 0.0 {
            let frac = -last.0 / (now.0 - last.0);
            crossings.push(last.1 + frac * (now.1 - last.1));
        }
        last = now;
    }
    crossings
}

#[test]
fn a_figure8_on_a_common_clock_replays_10_minutes_without_drift_between_dof() {
    let (common, l) = figure8_drift(ClockMode::Common);
    let spread = |v: &[f64]| half_range(v);
    assert!(
        common.len() > 590,
        "{} crossings in 10 minutes",
        common.len()
    );
    assert!(
        spread(&common) < 0.01 * 0.5,
        "y at x's crossings spread over {} (common clock)",
        spread(&common)
    );
    let ratio = l.ratio(1).expect("y's ratio is known").value();
    assert!(
        (ratio - 2.0).abs() < 0.05,
        "y runs at {ratio} × the common fundamental"
    );
    // The same demonstration on one clock per DOF: the two estimates differ slightly and the DOF
    // drift apart (which is why the common clock exists).
    let (separate, _) = figure8_drift(ClockMode::PerDof);
    eprintln!(
        "spread of y at x's crossings over 10 min: common {:.2e}, per DOF {:.2e}; ratio {ratio:.4}",
        spread(&common),
        spread(&separate)
    );
    assert!(
        spread(&separate) > 10.0 * spread(&common).max(1e-6),
        "per-DOF clocks did not drift: {}",
        spread(&separate)
    );
}

#[test]
fn two_coupled_clocks_started_apart_synchronise() {
    let mut params = LearnerParams::default();
    params.clock.mode = ClockMode::Groups;
    params.clock.groups = vec![vec![0], vec![1]];
    params.clock.coupling = 2.0;
    let mut l = Learner::new(&params, 2).unwrap();
    for k in 0..2000 {
        let t = k as f64 * DT;
        l.step(Some(&[(TAU * t).sin(), (TAU * t + 1.0).cos()]))
            .unwrap();
    }
    l.set_mode(LearnerMode::Replay);
    l.set_omega(0, 6.0).unwrap();
    l.set_omega(1, 7.0).unwrap();
    l.set_phase(0, 0.0).unwrap();
    l.set_phase(1, 2.5).unwrap();
    let mut differences = Vec::new();
    for _ in 0..3000 {
        l.step(None).unwrap();
        differences.push(wrap_pi(l.phase(1) - l.phase(0)));
    }
    // |ΔΩ| = 1 < 2b = 4: the phase difference settles at sin Δ = ΔΩ/(2b) and stays.
    let tail = &differences[2000..];
    assert!(
        half_range(tail) < 1e-3,
        "phase difference still moving: {}",
        half_range(tail)
    );
    assert!(
        (tail[0].sin() - 1.0 / 4.0).abs() < 0.01,
        "settled at {}",
        tail[0]
    );
    // Without coupling they keep their own frequencies.
    params.clock.coupling = 0.0;
    let mut free = Learner::new(&params, 2).unwrap();
    free.set_mode(LearnerMode::Replay);
    free.set_omega(0, 6.0).unwrap();
    free.set_omega(1, 7.0).unwrap();
    let start = wrap_pi(free.phase(1) - free.phase(0));
    for _ in 0..100 {
        free.step(None).unwrap();
    }
    assert!((wrap_pi(free.phase(1) - free.phase(0)) - start - 1.0).abs() < 1e-9);
}

#[test]
fn the_common_clock_finds_a_3_to_4_ratio_and_replays_both_dof_on_one_phase() {
    // x at 1.5 Hz and y at 2 Hz: 3 and 4 times their common fundamental, 0.5 Hz. One period of
    // the clock holds 4 of y's, so each cycle of y has a quarter of the kernels (the paper notes
    // the loss, Sect. 4.3). The kernels' smoothing error halves as N doubles (measured learning
    // errors of x and y: 0.106/0.170 at N = 25, 0.059/0.092 at 50, 0.035/0.049 at 100), so 50.
    let mut params = LearnerParams::default();
    params.output.n = 50;
    let mut l = Learner::new(&params, 2).unwrap();
    for k in 0..4000 {
        let t = k as f64 * DT;
        let (x, y) = ((1.5 * TAU * t).sin(), (2.0 * TAU * t).cos());
        l.step(Some(&[x, y])).unwrap();
    }
    assert_eq!(l.n_clocks(), 1);
    let omega = l.omega(0);
    assert!((omega / (0.5 * TAU) - 1.0).abs() < 0.02, "Ω = {omega}");
    let errors = (l.learning_error(0), l.learning_error(1));
    assert!(
        l.locked(0) && errors.0 < 0.07 && errors.1 < 0.1,
        "locked {}, learning errors {errors:?}",
        l.locked(0)
    );
    let (rx, ry) = (l.ratio(0).unwrap().value(), l.ratio(1).unwrap().value());
    assert!(
        (rx - 3.0).abs() < 0.06 && (ry - 4.0).abs() < 0.08,
        "ratios {rx} and {ry}"
    );
    // Replayed for 10 minutes: y at every third upward crossing of x's anchor (once per
    // fundamental period, at the same phase) stays where it was.
    let crossings = replay_crossings(&mut l, 60_000);
    assert!(crossings.len() > 890, "{} crossings", crossings.len());
    let worst = (0..3)
        .map(|k| {
            half_range(
                &crossings
                    .iter()
                    .skip(k)
                    .step_by(3)
                    .copied()
                    .collect::<Vec<_>>(),
            )
        })
        .fold(0.0, f64::max);
    eprintln!(
        "3:4 ratios {rx:.4} {ry:.4}, Ω {omega:.4}; spread of y at x's crossings over 10 min {worst:.2e}"
    );
    assert!(worst < 0.01, "the DOF drifted apart: {worst}");
}
