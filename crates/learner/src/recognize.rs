//! Recognition of movements by their weights (Sect. 5.5, Fig. 22): the cosine of the angle between
//! two primitives' weight vectors, w₁ᵀw₂ / (|w₁| |w₂|), each the union of its DOF's weights.
//!
//! Optionally without the 0 Hz part: each DOF's weights are taken about their mean, which removes
//! the offset the paper says must be excluded to compare translated movements (Sect. 6.1). r does
//! not change the angle.
//!
//! Optionally aligned in phase: the phase origin a learner ends with is arbitrary (Sect. 6.2: it
//! cannot tell sin t from sin(t + φ)), so [`Alignment::BestShift`] takes the largest cosine over
//! the N circular shifts of the kernels, the same shift for every DOF (they share the phase).

use crate::primitive::Primitive;

/// Why two primitives cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// Different numbers of DOF.
    #[error("{0} DOF against {1} DOF")]
    DofCount(usize, usize),
    /// Different numbers of kernels for a DOF.
    #[error("DOF {dof}: {a} kernels against {b}")]
    KernelCount {
        /// The DOF index.
        dof: usize,
        /// Kernels of the first.
        a: usize,
        /// Kernels of the second.
        b: usize,
    },
}

/// Whether the 0 Hz part of the weights takes part in the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Offset {
    /// Compare the weights as learned (the paper's Fig. 22).
    Include,
    /// Compare each DOF's weights about their mean, so that a translated movement matches.
    Exclude,
}

/// Whether the phase origins of the two primitives are aligned before comparing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alignment {
    /// Compare kernel i with kernel i (the paper's Fig. 22).
    None,
    /// The largest cosine over the N circular shifts of one primitive's kernels.
    BestShift,
}

/// How two primitives are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Compare {
    /// Whether the 0 Hz part counts.
    pub offset: Offset,
    /// Whether phase origins are aligned.
    pub alignment: Alignment,
}

impl Compare {
    /// The paper's comparison: the plain cosine of the weight vectors.
    pub const PAPER: Compare = Compare {
        offset: Offset::Include,
        alignment: Alignment::None,
    };
    /// Invariant to baseline and phase origin: what a library of demonstrations needs.
    pub const INVARIANT: Compare = Compare {
        offset: Offset::Exclude,
        alignment: Alignment::BestShift,
    };
}

/// The concatenated weight vector of a primitive, about each DOF's mean if `offset` excludes it.
pub fn signature(p: &Primitive, offset: Offset) -> Vec<f64> {
    p.dofs
        .iter()
        .flat_map(|d| {
            let mean = match offset {
                Offset::Include => 0.0,
                Offset::Exclude => d.w.iter().sum::<f64>() / d.w.len() as f64,
            };
            d.w.iter().map(move |w| w - mean)
        })
        .collect()
}

/// The cosine similarity of two primitives' weights, in [−1, 1]; 0 if either is all zero.
pub fn similarity(a: &Primitive, b: &Primitive, how: Compare) -> Result<f64, CompareError> {
    best_alignment(a, b, how).map(|(s, _)| s)
}

/// The similarity and the circular shift of `b`'s kernels that gives it (0 without alignment).
pub fn best_alignment(
    a: &Primitive,
    b: &Primitive,
    how: Compare,
) -> Result<(f64, usize), CompareError> {
    if a.dofs.len() != b.dofs.len() {
        return Err(CompareError::DofCount(a.dofs.len(), b.dofs.len()));
    }
    for (dof, (x, y)) in a.dofs.iter().zip(&b.dofs).enumerate() {
        if x.w.len() != y.w.len() {
            return Err(CompareError::KernelCount {
                dof,
                a: x.w.len(),
                b: y.w.len(),
            });
        }
    }
    let (u, v) = (signature(a, how.offset), signature(b, how.offset));
    let norm = |w: &[f64]| w.iter().map(|x| x * x).sum::<f64>().sqrt();
    let denominator = norm(&u) * norm(&v);
    if denominator == 0.0 {
        return Ok((0.0, 0));
    }
    let shifts = match how.alignment {
        Alignment::None => 1,
        Alignment::BestShift => a.dofs[0].w.len(),
    };
    let mut best = (f64::NEG_INFINITY, 0);
    for shift in 0..shifts {
        let mut dot = 0.0;
        let mut start = 0;
        for d in &a.dofs {
            let n = d.w.len();
            for i in 0..n {
                dot += u[start + i] * v[start + (i + shift) % n];
            }
            start += n;
        }
        if dot > best.0 {
            best = (dot, shift);
        }
    }
    Ok(((best.0 / denominator).clamp(-1.0, 1.0), best.1))
}

/// A ranking: (name, similarity) best first, and the entries that could not be compared.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking<'a> {
    /// Comparable entries, most similar first.
    pub ranked: Vec<(&'a str, f64)>,
    /// Entries of other DOF or kernel counts, with the reason.
    pub refused: Vec<(&'a str, CompareError)>,
}

/// Ranks `library` (name, primitive) by similarity to `query`, best first.
pub fn rank<'a>(
    query: &Primitive,
    library: &'a [(String, Primitive)],
    how: Compare,
) -> Ranking<'a> {
    let mut ranked = Vec::new();
    let mut refused = Vec::new();
    for (name, p) in library {
        match similarity(query, p, how) {
            Ok(s) => ranked.push((name.as_str(), s)),
            Err(e) => refused.push((name.as_str(), e)),
        }
    }
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(b.0)));
    Ranking { ranked, refused }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Learner, LearnerParams};
    use std::f64::consts::TAU;

    fn learned(f: impl Fn(f64) -> [f64; 2]) -> Primitive {
        let mut l = Learner::new(&LearnerParams::default(), 2).unwrap();
        for k in 0..1500 {
            l.step(Some(&f(k as f64 * 0.01))).unwrap();
        }
        l.primitive(&["x".into(), "y".into()])
    }

    #[test]
    fn cosine_properties() {
        let circle = learned(|t| [(TAU * t).sin(), (TAU * t).cos()]);
        assert!((similarity(&circle, &circle, Compare::PAPER).unwrap() - 1.0).abs() < 1e-12);
        let mut scaled = circle.clone();
        scaled
            .dofs
            .iter_mut()
            .for_each(|d| d.w.iter_mut().for_each(|w| *w *= 3.0));
        assert!((similarity(&circle, &scaled, Compare::PAPER).unwrap() - 1.0).abs() < 1e-12);
        let mut negated = circle.clone();
        negated
            .dofs
            .iter_mut()
            .for_each(|d| d.w.iter_mut().for_each(|w| *w = -*w));
        assert!((similarity(&circle, &negated, Compare::PAPER).unwrap() + 1.0).abs() < 1e-12);
        // A circular shift of every DOF's kernels by the same k is found, with its k.
        let mut shifted = circle.clone();
        shifted.dofs.iter_mut().for_each(|d| d.w.rotate_right(7));
        let (s, k) = best_alignment(&circle, &shifted, Compare::INVARIANT).unwrap();
        assert!((s - 1.0).abs() < 1e-12 && k == 7, "{s} {k}");
    }

    #[test]
    fn excluding_the_offset_matches_a_translated_movement() {
        // A baseline moved by Δ adds α_z β_z Δ to every weight of that DOF (eq. (11)).
        let a = learned(|t| [(TAU * t).sin(), (2.0 * TAU * t).sin()]);
        let mut b = a.clone();
        for (d, delta) in b.dofs.iter_mut().zip([3.0, -2.0]) {
            d.w.iter_mut().for_each(|w| *w += 16.0 * delta);
        }
        let with = similarity(&a, &b, Compare::PAPER).unwrap();
        let without = similarity(
            &a,
            &b,
            Compare {
                offset: Offset::Exclude,
                alignment: Alignment::None,
            },
        )
        .unwrap();
        assert!(
            (without - 1.0).abs() < 1e-12 && with < 0.9,
            "with offset {with}, without {without}"
        );
    }

    #[test]
    fn mismatched_primitives_are_refused() {
        let a = learned(|t| [t.sin(), t.cos()]);
        let mut b = a.clone();
        b.dofs.pop();
        assert_eq!(
            similarity(&a, &b, Compare::PAPER),
            Err(CompareError::DofCount(2, 1))
        );
    }
}
