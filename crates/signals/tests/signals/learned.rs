//! The hand-like shapes are learned by the default learner: after 40 s of a wandering hand (tempo
//! ±5 %, size ±10 %, noise), the replayed shape is the shape, whatever the wander.

use rhythm_learner::{Learner, LearnerMode, LearnerParams};
use rhythm_signals::{HandMotion, HandParams, Shape};
use std::f64::consts::TAU;

/// RMS distance between one replayed period and the exact shape, at the best phase shift and
/// size, relative to the shape's RMS.
pub(crate) fn replay_shape_error(learner: &mut Learner, shape: Shape) -> f64 {
    learner.set_mode(LearnerMode::Replay);
    let n = (TAU / learner.omega(0) / 0.01).round() as usize;
    for _ in 0..2 * n {
        learner.step(None).unwrap();
    }
    let replayed: Vec<(f64, f64, f64)> = (0..n)
        .map(|_| {
            learner.step(None).unwrap();
            let (gx, gy) = (
                learner.replay_modulation(0).0,
                learner.replay_modulation(1).0,
            );
            (learner.phase(0), learner.y(0) - gx, learner.y(1) - gy)
        })
        .collect();
    (0..720)
        .map(|s| {
            let shift = TAU * s as f64 / 720.0;
            // The best size too: the hand's size wanders by ±10 %, and what was learned is the
            // size of the last few cycles.
            let exact: Vec<[f64; 2]> = replayed.iter().map(|r| shape.at(r.0 + shift)).collect();
            let along: f64 = replayed
                .iter()
                .zip(&exact)
                .map(|(r, e)| r.1 * e[0] + r.2 * e[1])
                .sum();
            let norm: f64 = exact.iter().map(|e| e[0] * e[0] + e[1] * e[1]).sum();
            let size = along / norm;
            let error: f64 = replayed
                .iter()
                .zip(&exact)
                .map(|(r, e)| (r.1 - size * e[0]).powi(2) + (r.2 - size * e[1]).powi(2))
                .sum();
            (error / (size * size * norm)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

pub(crate) fn learned(shape: Shape, params: HandParams, seed: u64) -> Learner {
    let hand = HandMotion::new(shape, params, seed).unwrap();
    let mut learner = Learner::new(&LearnerParams::default(), 2).unwrap();
    for k in 0..4000 {
        learner.step(Some(&hand.sample(k as f64 * 0.01))).unwrap();
    }
    learner
}

#[test]
fn a_wandering_hand_is_replayed_in_its_own_shape() {
    // 16 seeds of each shape, replayed shape error mean / worst with the default learner:
    // figure-8 2.05 % / 4.14 % with the wander (0.54 % worst without), circle 0.67 % / 1.24 %
    // (0.25 % without); the bounds are what a user is promised (docs/LEARNER.md). (The learning error, input − y while learning, is larger
    // with the wander: y follows a hand that keeps changing with the output system's lag, but what
    // is learned is the shape.)
    let params = HandParams::default();
    for (shape, mean_bound, worst_bound, exact_bound) in [
        (Shape::Figure8, 0.03, 0.06, 0.01),
        (Shape::Circle, 0.01, 0.02, 0.005),
    ] {
        let mut errors = Vec::new();
        for seed in 0..16 {
            let mut learner = learned(shape, params, seed);
            assert!(learner.locked(0), "{shape:?} seed {seed}: not locked");
            errors.push(replay_shape_error(&mut learner, shape));
            let mut learner = learned(shape, params.exact(), seed);
            let exact = replay_shape_error(&mut learner, shape);
            assert!(
                exact < exact_bound,
                "{shape:?} seed {seed}: shape error {exact:.4} without the wander"
            );
        }
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let worst = errors.iter().copied().fold(0.0, f64::max);
        assert!(
            mean < mean_bound && worst < worst_bound,
            "{shape:?}: shape errors {errors:.3?}"
        );
    }
}
