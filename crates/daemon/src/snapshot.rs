//! A copy of the learner's primitive taken on the loop thread without allocating: the loop fills a
//! preallocated [`Snapshot`] and hands it to the I/O side, which turns it into a
//! [`Primitive`](rhythm_learner::Primitive) (allocating there) and gives the buffer back.

use rhythm_learner::primitive::{ClockState, DofState, FORMAT, VERSION};
use rhythm_learner::{Learner, LearnerMode, LearnerParams, Primitive, Quality};

/// The state of a learner that makes its primitive, in buffers of a fixed shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// (Ω, Φ) per clock.
    pub clocks: Vec<(f64, f64)>,
    /// Per DOF, unnamed (the names are the I/O side's, given to [`Snapshot::to_primitive`]).
    pub dofs: Vec<DofState>,
    /// Whether the learner was replaying.
    pub replaying: bool,
    /// What was learned, and whether it is usable.
    pub quality: Quality,
}

impl Snapshot {
    /// A buffer shaped for `learner` (allocates; done off the loop thread or before it starts).
    pub fn for_learner(learner: &Learner) -> Self {
        Self {
            clocks: vec![(0.0, 0.0); learner.n_clocks()],
            dofs: (0..learner.n_dof())
                .map(|d| DofState {
                    name: String::new(),
                    clock: 0,
                    w: vec![0.0; learner.weights(d).len()],
                    g: 0.0,
                    r: 0.0,
                    y: 0.0,
                    z: 0.0,
                    scale: 1.0,
                })
                .collect(),
            replaying: false,
            quality: Quality::blank(learner.n_dof()),
        }
    }

    /// Whether this buffer has `learner`'s shape.
    pub fn fits(&self, learner: &Learner) -> bool {
        self.clocks.len() == learner.n_clocks()
            && self.dofs.len() == learner.n_dof()
            && self
                .dofs
                .iter()
                .enumerate()
                .all(|(d, s)| s.w.len() == learner.weights(d).len())
    }

    /// Copies `learner`'s state; never allocates. Returns false (and copies nothing) if the
    /// buffer does not fit.
    pub fn fill(&mut self, learner: &Learner) -> bool {
        if !self.fits(learner) {
            return false;
        }
        self.replaying = learner.mode() == LearnerMode::Replay;
        for (c, slot) in self.clocks.iter_mut().enumerate() {
            let omega = if self.replaying {
                learner.replay_omega(c)
            } else {
                learner.learned_omega(c)
            };
            *slot = (omega, learner.phase(c));
        }
        for (d, s) in self.dofs.iter_mut().enumerate() {
            s.clock = learner.clock_of(d);
            s.w.copy_from_slice(learner.weights(d));
            (s.g, s.r) = if self.replaying {
                learner.replay_modulation(d)
            } else {
                let out = learner.output(d);
                (out.g, out.r)
            };
            s.y = learner.y(d);
            s.z = learner.z(d);
            s.scale = learner.scale(d);
        }
        learner.quality_into(&mut self.quality);
        true
    }

    /// The primitive, as [`Learner::primitive`] would give it.
    pub fn to_primitive(&self, params: &LearnerParams, names: &[String]) -> Primitive {
        let named = self.dofs.iter().zip(names);
        Primitive {
            format: FORMAT.to_owned(),
            version: VERSION,
            params: params.clone(),
            clocks: self
                .clocks
                .iter()
                .map(|&(omega, phase)| ClockState { omega, phase })
                .collect(),
            dofs: named.map(|(d, name)| d.named(name)).collect(),
            quality: Some(self.quality.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_snapshot_makes_the_learners_own_primitive() {
        let params = LearnerParams::default();
        let mut learner = Learner::new(&params, 2).unwrap();
        let names = vec!["x".to_owned(), "y".to_owned()];
        let mut snap = Snapshot::for_learner(&learner);
        for k in 0..500 {
            let t = k as f64 * 0.01;
            learner
                .step(Some(&[(6.0 * t).sin(), (6.0 * t).cos()]))
                .unwrap();
        }
        assert!(snap.fill(&learner));
        assert_eq!(
            snap.to_primitive(&params, &names),
            learner.primitive(&names)
        );
        learner.set_mode(LearnerMode::Replay);
        learner.set_amplitude(1, 1.5).unwrap();
        learner.set_goal(0, 0.25).unwrap();
        learner.set_omega(0, 9.0).unwrap();
        learner.step(None).unwrap();
        assert!(snap.fill(&learner));
        assert_eq!(
            snap.to_primitive(&params, &names),
            learner.primitive(&names)
        );
        let mut other = params.clone();
        other.output.n = 30;
        assert!(!snap.fill(&Learner::new(&other, 2).unwrap()));
    }
}
