//! The hand-like shapes are what they are meant to be for the learner: noisy, jittered repeats
//! of one shape are recognised among the others by their learned weights (Sect. 5.5).

use rhythm_learner::params::{CanonicalKind, ClockMode};
use rhythm_learner::recognize::{Compare, similarity};
use rhythm_learner::{Learner, LearnerParams, Primitive};
use rhythm_signals::{HandMotion, HandParams, Shape};

/// Learns 20 s of `shape` (seed `seed`) at 100 Hz with canonical system `system` (`fixed`: at the
/// known frequency).
fn learn(shape: Shape, seed: u64, system: CanonicalKind) -> Primitive {
    let mut params = LearnerParams::default();
    params.canonical.system = system;
    params.canonical.fixed.omega = std::f64::consts::TAU;
    if system == CanonicalKind::Pool {
        // The paper's pool on each DOF (its logic block is not made for a summed signal).
        params.clock.mode = ClockMode::PerDof;
    }
    let hand = HandMotion::new(shape, HandParams::default(), seed).unwrap();
    let mut learner = Learner::new(&params, 2).unwrap();
    for k in 0..2000 {
        let [x, y] = hand.sample(k as f64 * 0.01);
        // In units of the amplitude, as a daemon's input normalisation would.
        learner.step(Some(&[x / 150.0, y / 150.0])).unwrap();
    }
    learner.primitive(&["x".into(), "y".into()])
}

fn accuracy(system: CanonicalKind) -> (usize, usize, Vec<String>) {
    let library: Vec<(Shape, u64, Primitive)> = Shape::ALL
        .iter()
        .flat_map(|&s| (0..5).map(move |seed| (s, seed, learn(s, 100 + seed, system))))
        .collect();
    let mut right = 0;
    let mut notes = Vec::new();
    for (i, (shape, seed, p)) in library.iter().enumerate() {
        let best = library
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, (s, _, q))| (similarity(p, q, Compare::INVARIANT).unwrap(), *s))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap();
        if best.1 == *shape {
            right += 1;
        } else {
            notes.push(format!(
                "{shape:?} seed {seed} nearest {:?} ({:.3})",
                best.1, best.0
            ));
        }
    }
    (right, library.len(), notes)
}

#[test]
fn five_noisy_repeats_of_each_shape_are_told_apart_by_their_weights() {
    // Nearest neighbour among the other 14: every repeat finds its own shape, with the clock
    // given (fixed), found by the default (pll, one common clock) and by the paper's adaptive
    // oscillators (pool, one per DOF).
    for system in [
        CanonicalKind::Fixed,
        CanonicalKind::Pll,
        CanonicalKind::Pool,
    ] {
        let (right, total, wrong) = accuracy(system);
        assert_eq!(right, total, "{system:?}: {wrong:?}");
    }
}
