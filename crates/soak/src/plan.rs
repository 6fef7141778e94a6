//! The soak's seeded schedule of hot switches and modulations: after the first learning phase,
//! at random intervals, the next command for the daemon, drawn from what makes sense (and what
//! should be refused) in its current mode. The same seed gives the same schedule.

use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rhythm_wire::Mode;

/// Shortest and longest wait between two commands.
const GAP: (Duration, Duration) = (Duration::from_millis(300), Duration::from_millis(3000));

/// One command of the schedule.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// Modulate the replay: Ω as a factor of the learned Ω, r, and g for every DOF.
    Modulate {
        /// Ω / learned Ω.
        omega_factor: f64,
        /// Amplitude factor.
        r: f64,
        /// Anchor of every DOF, normalised units.
        g: f64,
    },
    /// Back to the learned movement: the learned Ω, r = 1, the learned g.
    Unmodulate,
    /// Brake to rest and hold.
    Hold,
    /// Replay (from hold, or after learning).
    Replay,
    /// Learn again until the clocks lock, then replay.
    Learn,
}

/// What the daemon should answer to an action in a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// Done.
    Ok,
    /// Refused as impossible in this mode (modulation outside replay).
    Rejected,
}

impl Action {
    /// The answer the daemon owes this action in `mode`.
    pub fn expect(&self, mode: Mode) -> Expect {
        match self {
            Action::Modulate { .. } | Action::Unmodulate if mode != Mode::Replay => {
                Expect::Rejected
            }
            _ => Expect::Ok,
        }
    }

    /// The mode the daemon is in once the action is done.
    pub fn mode_after(&self, mode: Mode) -> Mode {
        match self {
            Action::Hold => Mode::Hold,
            Action::Replay => Mode::Replay,
            Action::Learn => Mode::Learn,
            Action::Modulate { .. } | Action::Unmodulate => mode,
        }
    }
}

/// The random stream of the schedule.
#[derive(Debug, Clone)]
pub struct Plan {
    rng: ChaCha8Rng,
}

impl Plan {
    /// The schedule of `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// How long to wait before the next command, and which. In replay: mostly modulation, some
    /// holds and a return to the learned movement, and, if `may_learn`, a new learning phase.
    /// In hold: mostly back to replay, sometimes a modulation (which must be refused).
    pub fn next(&mut self, mode: Mode, may_learn: bool) -> (Duration, Action) {
        let gap = self.rng.random_range(GAP.0..=GAP.1);
        let roll: f64 = self.rng.random();
        let action = match mode {
            Mode::Replay => match roll {
                r if r < 0.55 => self.modulation(),
                r if r < 0.70 => Action::Unmodulate,
                r if r < 0.90 => Action::Hold,
                _ if may_learn => Action::Learn,
                _ => Action::Hold,
            },
            Mode::Hold => match roll {
                r if r < 0.75 => Action::Replay,
                r if r < 0.90 => self.modulation(),
                _ if may_learn => Action::Learn,
                _ => Action::Replay,
            },
            // The run ends learning phases itself, once the clocks have locked; it never teaches.
            Mode::Learn | Mode::Teach => Action::Replay,
        };
        (gap, action)
    }

    fn modulation(&mut self) -> Action {
        Action::Modulate {
            omega_factor: self.rng.random_range(0.7..=1.5),
            r: self.rng.random_range(0.6..=1.3),
            g: self.rng.random_range(-0.25..=0.25),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_schedule_within_its_ranges() {
        let (mut a, mut b) = (Plan::new(5), Plan::new(5));
        let mut mode = Mode::Replay;
        let mut seen = std::collections::HashSet::new();
        for _ in 0..500 {
            let (gap, action) = a.next(mode, true);
            assert_eq!((gap, action), b.next(mode, true));
            assert!(gap >= GAP.0 && gap <= GAP.1);
            if let Action::Modulate { omega_factor, r, g } = action {
                assert!((0.7..=1.5).contains(&omega_factor));
                assert!((0.6..=1.3).contains(&r) && (-0.25..=0.25).contains(&g));
            }
            seen.insert(std::mem::discriminant(&action));
            mode = action.mode_after(mode);
        }
        // Every kind of command comes up.
        assert_eq!(seen.len(), 5);
        assert_ne!(
            Plan::new(6).next(Mode::Replay, true),
            Plan::new(5).next(Mode::Replay, true)
        );
    }

    #[test]
    fn no_learning_phase_unless_allowed_and_modulation_outside_replay_is_refused() {
        let mut p = Plan::new(1);
        let mut mode = Mode::Replay;
        for _ in 0..500 {
            let (_, action) = p.next(mode, false);
            assert_ne!(action, Action::Learn);
            let expect = action.expect(mode);
            match (action, mode) {
                (Action::Modulate { .. } | Action::Unmodulate, Mode::Hold) => {
                    assert_eq!(expect, Expect::Rejected)
                }
                _ => assert_eq!(expect, Expect::Ok),
            }
            mode = action.mode_after(mode);
        }
    }
}
