//! Fig. 22: recognition by the learned weights (Sect. 5.5): three movements (two drums, a
//! circle, a horizontal figure-8), each "manually repeated 5 times" (five hand-like repeats of
//! different seeds: tempo, size, start phase and noise differ), learned with a clock per DOF;
//! the cosine of the angle between every two weight vectors w = [w^x, w^y].

use super::num;
use crate::run::{Run, learn};
use crate::{Claim, ReproError, Reproduction, paper, robust};
use rhythm_learner::params::ClockMode;
use rhythm_learner::recognize::{Compare, similarity};
use rhythm_learner::{Learner, LearnerParams, Primitive};
use rhythm_plot::figure::{Color, Figure, Heatmap, Line, Panel, Series};
use rhythm_signals::{HandMotion, HandParams, Shape};

const SECONDS: f64 = 20.0;
const REPEATS: u64 = 5;
/// The movements, in the order of the paper's panels.
const SHAPES: [Shape; 3] = [Shape::Drums, Shape::Circle, Shape::Figure8];

/// Learns one repeat of `shape`, in units of the amplitude about the centre.
fn learn_repeat(params: &LearnerParams, shape: Shape, seed: u64) -> Result<Primitive, ReproError> {
    let hand_params = HandParams::default();
    let hand = HandMotion::new(shape, hand_params, seed)?;
    let mut learner = Learner::new(params, 2)?;
    let mut run = Run::new(&learner);
    learn(&mut learner, &mut run, SECONDS, |t, out| {
        let [x, y] = hand.sample(t);
        out[0] = (x - hand_params.center[0]) / hand_params.amplitude;
        out[1] = (y - hand_params.center[1]) / hand_params.amplitude;
    })?;
    Ok(learner.primitive(&["x".into(), "y".into()]))
}

/// How well a library is told apart: the similarity matrix, the mean within and between
/// classes, and how many entries have their nearest other entry in their own class.
struct Recognition {
    matrix: Vec<Vec<f64>>,
    within: f64,
    between: f64,
    /// The lowest within-class and the highest between-class similarity.
    worst_within: f64,
    best_between: f64,
    nearest_right: usize,
}

fn recognise(library: &[(Shape, Primitive)], how: Compare) -> Recognition {
    let n = library.len();
    let matrix: Vec<Vec<f64>> = library
        .iter()
        .map(|(_, a)| {
            library
                .iter()
                .map(|(_, b)| similarity(a, b, how).unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let (mut within, mut between) = (Vec::new(), Vec::new());
    let mut nearest_right = 0;
    for i in 0..n {
        let mut best = (f64::NEG_INFINITY, i);
        for j in 0..n {
            if i == j {
                continue;
            }
            if library[i].0 == library[j].0 {
                within.push(matrix[i][j])
            } else {
                between.push(matrix[i][j])
            }
            if matrix[i][j] > best.0 {
                best = (matrix[i][j], j);
            }
        }
        if library[best.1].0 == library[i].0 {
            nearest_right += 1;
        }
    }
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Recognition {
        within: avg(&within),
        between: avg(&between),
        worst_within: within.iter().copied().fold(f64::INFINITY, f64::min),
        best_between: between.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        nearest_right,
        matrix,
    }
}

/// Regenerates Fig. 22.
pub fn reproduce() -> Result<Reproduction, ReproError> {
    let mut claims = Vec::new();
    let mut figure = Figure::new(
        "Fig. 22: recognition by the learned weights: three movements, five repeats each",
    )
    .panel_size(560, 360);
    for (system, mut params) in [("paper's pool", paper()), ("robust default", robust())] {
        params.clock.mode = ClockMode::PerDof;
        let mut library = Vec::new();
        for shape in SHAPES {
            for seed in 0..REPEATS {
                library.push((shape, learn_repeat(&params, shape, 100 + seed)?));
            }
        }
        for (how, how_name) in [
            (Compare::PAPER, "plain cosine (the paper's)"),
            (Compare::INVARIANT, "without the offset, best phase shift"),
        ] {
            let r = recognise(&library, how);
            claims.push(Claim::judged(
                format!("{system}, {how_name}: mean similarity within / between movements (within above between)"),
                "\"the system clearly identifies similar trajectories (i.e. finds a high correlation between the 5 repeats of the same movement)\"",
                format!(
                    "{} / {} (lowest within {}, highest between {})",
                    num(r.within, 3, ""),
                    num(r.between, 3, ""),
                    num(r.worst_within, 3, ""),
                    num(r.best_between, 3, "")
                ),
                r.within > r.between,
            ));
            claims.push(Claim::judged(
                format!("{system}, {how_name}: repeats whose most similar other repeat is of the same movement (all)"),
                "the diagonal blocks of the matrix are darker",
                format!("{} of {}", r.nearest_right, library.len()),
                r.nearest_right == library.len(),
            ));
            if system == "paper's pool" && how == Compare::PAPER {
                let labels: Vec<String> = library
                    .iter()
                    .enumerate()
                    .map(|(i, (s, _))| format!("{}{}", &s.name()[..1], i as u64 % REPEATS + 1))
                    .collect();
                figure = figure.panel(Panel::heatmap(
                    "similarity w₁ᵀw₂/(|w₁||w₂|), paper's pool",
                    Heatmap {
                        values: r.matrix.clone(),
                        labels,
                        range: (0.0, 1.0),
                    },
                ));
                for shape in &SHAPES {
                    let mut p = Panel::new(format!(
                        "weights of {} (5 repeats): x weights, then y weights",
                        shape.name()
                    ))
                    .x_label("kernel i (x: 1–25, y: 26–50)")
                    .y_label("w_i")
                    .no_legend();
                    for (j, (_, prim)) in library.iter().filter(|(s, _)| s == shape).enumerate() {
                        let w: Vec<(f64, f64)> = prim
                            .dofs
                            .iter()
                            .flat_map(|d| d.w.iter())
                            .enumerate()
                            .map(|(i, &w)| (i as f64 + 1.0, w))
                            .collect();
                        p = p.series(Series::line("", w).color(Color::nth(j)).style(if j == 0 {
                            Line::Solid
                        } else {
                            Line::Dotted
                        }));
                    }
                    figure = figure.panel(p);
                }
            }
        }
    }
    Ok(Reproduction {
        id: "fig22",
        title: "Fig. 22: recognition of drums, circle and figure-8 by their weights, 5 repeats each (paper's pool; robust default beside)".into(),
        figure,
        claims,
    })
}
