//! The difficulties of real recordings, made exactly so that the truth is known: a pulse whose
//! rate wanders from beat to beat under a breathing baseline, sensor drop-outs and spikes, a
//! demonstration that stops, periodicity above the range, and input that is no demonstration at
//! all. Each checks the verdict a user gets and what a replay makes of it.

use rhythm_learner::{Learner, LearnerMode, LearnerParams, Verdict};
use std::f64::consts::TAU;

const DT: f64 = 0.01;

/// A small deterministic generator (xorshift), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A finger pulse in raw units: a sharp systolic peak and a dicrotic wave per beat, the beats
/// 1 s ± `jitter` apart (uniform, independent), on a baseline and with an amplitude that breathe
/// at `breath` Hz (a breath is no whole number of beats: the signal does not repeat at it).
/// Returns the samples and the mean beat rate, Hz (beats over the time they took).
fn pulse(seconds: f64, jitter: f64, breath: f64, seed: u64) -> (Vec<f64>, f64) {
    let mut rng = Rng(seed | 1);
    let mut beats = vec![0.3];
    while *beats.last().unwrap() < seconds + 2.0 {
        let last = *beats.last().unwrap();
        beats.push(last + 1.0 + jitter * (2.0 * rng.next() - 1.0));
    }
    let n = (seconds / DT) as usize;
    let samples = (0..n)
        .map(|k| {
            let t = k as f64 * DT;
            let breath = (TAU * breath * t).sin();
            let beat = beats.iter().rposition(|&b| b <= t).map_or(0.0, |i| {
                let s = t - beats[i];
                let width = beats.get(i + 1).map_or(1.0, |next| next - beats[i]);
                let x = s / width;
                (-((x - 0.15) / 0.05).powi(2)).exp() + 0.35 * (-((x - 0.45) / 0.08).powi(2)).exp()
            });
            500.0 + 40.0 * breath + (300.0 + 30.0 * breath) * beat
        })
        .collect();
    // The beats inside the recording's last 20 s, counted as cycles over their time.
    let last: Vec<f64> = beats
        .iter()
        .copied()
        .filter(|&b| b >= seconds - 20.0 && b <= seconds)
        .collect();
    let rate = (last.len() - 1) as f64 / (last[last.len() - 1] - last[0]);
    (samples, rate)
}

fn learn(samples: &[f64]) -> Learner {
    let mut l = Learner::new(&LearnerParams::default(), 1).unwrap();
    for &y in samples {
        l.step(Some(&[y])).unwrap();
    }
    l
}

/// Half the range of one DOF's replay over `seconds`, after two seconds of settling.
fn replayed_half_range(l: &mut Learner, seconds: f64) -> f64 {
    l.set_mode(LearnerMode::Replay);
    for _ in 0..200 {
        l.step(None).unwrap();
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..(seconds / DT) as usize {
        l.step(None).unwrap();
        lo = lo.min(l.y(0));
        hi = hi.max(l.y(0));
    }
    0.5 * (hi - lo)
}

/// Known to fail: with a breathing baseline of ±40 (an eighth of the pulse) at 0.23–0.29 Hz, the
/// supervisor reads four beats, over which the baseline nearly repeats, as the period (learned
/// 0.22–0.25 Hz for a 1 Hz pulse, with any beat jitter from 2 % to 6 %). The two real finger-pulse
/// recordings the learner was measured on lock on their heart rate; this one shows that the rule
/// "the shortest period that repeats as well as the best" does not yet tell a slow modulation from
/// a stride. Run with `--ignored`.
#[test]
#[ignore = "a breathing baseline still wins over the beat; see the doc comment"]
fn a_pulse_that_wanders_from_beat_to_beat_locks_on_its_rate_not_its_breathing() {
    for seed in 1..=4 {
        let (samples, rate) = pulse(40.0, 0.04, 0.21 + 0.02 * seed as f64, seed);
        let l = learn(&samples);
        let q = l.quality();
        assert_eq!(q.verdict, Verdict::Usable, "seed {seed}: {q}");
        let learned = l.learned_omega(0) / TAU;
        assert!(
            (learned / rate - 1.0).abs() < 0.02,
            "seed {seed}: learned {learned:.4} Hz, beats at {rate:.4} Hz"
        );
    }
}

#[test]
fn drop_outs_and_spikes_neither_break_the_lock_nor_enter_the_weights() {
    let (clean, _) = pulse(40.0, 0.0, 0.27, 7);
    let mut spoiled = clean.clone();
    // Single-sample spikes and drops to zero, and a drop-out of 60 ms, after the lock.
    let faults: Vec<usize> = vec![2000, 2417, 2803, 3111, 3500, 3501, 3502, 3503, 3504, 3505];
    for (i, &k) in faults.iter().enumerate() {
        spoiled[k] = if i % 2 == 0 { 0.0 } else { 3000.0 };
    }
    let mut l = Learner::new(&LearnerParams::default(), 1).unwrap();
    let mut lost = Vec::new();
    for (k, &y) in spoiled.iter().enumerate() {
        l.step(Some(&[y])).unwrap();
        if k > 1900 && !l.locked(0) {
            lost.push(k);
        }
    }
    assert!(lost.is_empty(), "lock lost at ticks {lost:?}");
    assert_eq!(l.outliers(0), faults.len() as u64);
    let mut reference = learn(&clean);
    let (spoiled_range, clean_range) = (
        replayed_half_range(&mut l, 3.0),
        replayed_half_range(&mut reference, 3.0),
    );
    assert!(
        (spoiled_range / clean_range - 1.0).abs() < 0.03,
        "replayed half-range {spoiled_range:.1} against {clean_range:.1} without the faults"
    );
}

#[test]
fn a_demonstration_that_stops_keeps_what_was_learned_while_it_moved() {
    // 1 Hz for 20 s, then held still for 20 s.
    let samples: Vec<f64> = (0..4000)
        .map(|k| (TAU * (k.min(2000) as f64 * DT)).sin())
        .collect();
    let mut l = learn(&samples);
    assert_eq!(l.quality().verdict, Verdict::Usable);
    let omega = l.learned_omega(0) / TAU;
    assert!((omega - 1.0).abs() < 0.01, "replays at {omega} Hz");
    let range = replayed_half_range(&mut l, 3.0);
    assert!((range - 1.0).abs() < 0.03, "replayed half-range {range}");
}

#[test]
fn periodicity_above_the_range_is_reported_and_never_locked_on_a_multiple() {
    for hz in [8.0, 20.0] {
        let samples: Vec<f64> = (0..2000)
            .map(|k| (TAU * hz * k as f64 * DT).sin())
            .collect();
        let mut l = Learner::new(&LearnerParams::default(), 1).unwrap();
        for &y in &samples {
            l.step(Some(&[y])).unwrap();
            assert!(!l.locked(0), "{hz} Hz: locked at Ω = {}", l.omega(0));
        }
        match l.quality().verdict {
            Verdict::AboveRange { hz: seen, .. } => {
                assert!((seen / hz - 1.0).abs() < 0.03, "{hz} Hz seen at {seen}")
            }
            other => panic!("{hz} Hz: {other:?}"),
        }
    }
}

#[test]
fn what_is_no_demonstration_gets_a_verdict_that_says_so() {
    let constant = vec![3.0; 2000];
    let mut rng = Rng(99);
    let mut walk = 0.0;
    let random_walk: Vec<f64> = (0..2000)
        .map(|_| {
            walk += rng.next() - 0.5;
            walk
        })
        .collect();
    let short: Vec<f64> = (0..150).map(|k| (TAU * k as f64 * DT).sin()).collect();
    for (name, samples) in [("constant", constant), ("random walk", random_walk)] {
        let v = learn(&samples).quality().verdict;
        assert!(
            matches!(v, Verdict::Aperiodic { .. } | Verdict::NeverLocked),
            "{name}: {v:?}"
        );
    }
    assert!(matches!(
        learn(&short).quality().verdict,
        Verdict::TooShort { .. }
    ));
}
