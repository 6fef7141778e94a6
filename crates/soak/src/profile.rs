//! The fault profiles a soak can run with (`--faults none|lossy`), and what each means for the
//! three links: the input link (feeder → daemon), the targets (daemon → joint server) and the
//! states (joint server → daemon).

use std::fmt::Write as _;
use std::time::Duration;

use rhythm_sim::FaultProfile;

/// What is done to every datagram of one link (probabilities per datagram).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LinkFaults {
    /// Probability that a datagram is lost.
    pub drop: f64,
    /// Probability that a datagram is delivered twice.
    pub duplicate: f64,
    /// Probability that a datagram is held back and delivered right after the next one.
    pub reorder: f64,
    /// Extra delay, uniform in [0, jitter_ms] (ms).
    pub jitter_ms: u32,
}

impl LinkFaults {
    /// No fault at all.
    pub const NONE: LinkFaults = LinkFaults {
        drop: 0.0,
        duplicate: 0.0,
        reorder: 0.0,
        jitter_ms: 0,
    };

    /// The injector profile for this link, on the seeded stream `seed`.
    pub fn injector(&self, seed: u64) -> FaultProfile {
        FaultProfile {
            seed,
            drop: self.drop,
            duplicate: self.duplicate,
            reorder: self.reorder,
            delay: Duration::ZERO,
            jitter: Duration::from_millis(u64::from(self.jitter_ms)),
        }
    }

    /// The `rhythm sim --faults` / `--state-faults` pairs for this link. Every key is given, so
    /// that nothing of a `config/sim.toml` in the working directory adds to the profile.
    pub fn sim_pairs(&self, seed: u64) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "drop={},duplicate={},reorder={},delay_ms=0,jitter_ms={},seed={seed}",
            self.drop, self.duplicate, self.reorder, self.jitter_ms
        );
        s
    }
}

/// A named fault profile: the same faults on every link.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Profile {
    /// Its name.
    pub name: &'static str,
    /// The faults of each link.
    pub link: LinkFaults,
}

/// The profiles, by name.
pub const PROFILES: [Profile; 2] = [
    Profile {
        name: "none",
        link: LinkFaults::NONE,
    },
    Profile {
        name: "lossy",
        link: LinkFaults {
            drop: 0.05,
            duplicate: 0.01,
            reorder: 0.01,
            jitter_ms: 2,
        },
    },
];

impl Profile {
    /// The profile called `name`, or an error listing the known ones.
    pub fn named(name: &str) -> Result<Profile, String> {
        PROFILES
            .iter()
            .copied()
            .find(|p| p.name == name)
            .ok_or_else(|| {
                let known: Vec<&str> = PROFILES.iter().map(|p| p.name).collect();
                format!(
                    "--faults `{name}`: no such profile (known: {})",
                    known.join(", ")
                )
            })
    }

    /// Whether any fault is injected.
    pub fn is_active(&self) -> bool {
        self.link.injector(0).is_active()
    }
}

/// The seeds of the random streams of one run, all derived from `--seed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Seeds {
    /// The schedule of switches and modulations.
    pub plan: u64,
    /// The demonstration's amplitude jitter and noise.
    pub motion: u64,
    /// The input link's faults.
    pub input: u64,
    /// The targets' faults.
    pub targets: u64,
    /// The states' faults.
    pub states: u64,
}

impl Seeds {
    /// Distinct streams from one seed.
    pub fn from(seed: u64) -> Seeds {
        let base = seed.wrapping_mul(8);
        Seeds {
            plan: base,
            motion: base + 1,
            input: base + 2,
            targets: base + 3,
            states: base + 4,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lossy_drops_5_duplicates_and_reorders_1_percent_with_2_ms_jitter_on_every_link() {
        let p = Profile::named("lossy").unwrap();
        assert!(p.is_active());
        let f = p.link.injector(9);
        assert_eq!((f.drop, f.duplicate, f.reorder), (0.05, 0.01, 0.01));
        assert_eq!(f.jitter, Duration::from_millis(2));
        assert_eq!(
            p.link.sim_pairs(9),
            "drop=0.05,duplicate=0.01,reorder=0.01,delay_ms=0,jitter_ms=2,seed=9"
        );
        assert!(!Profile::named("none").unwrap().is_active());
    }

    #[test]
    fn an_unknown_profile_names_the_known_ones() {
        let e = Profile::named("stormy").unwrap_err();
        assert!(e.contains("`stormy`") && e.contains("none, lossy"), "{e}");
    }

    #[test]
    fn every_stream_has_its_own_seed() {
        let s = Seeds::from(3);
        let all = [s.plan, s.motion, s.input, s.targets, s.states];
        for (i, a) in all.iter().enumerate() {
            assert!(all[i + 1..].iter().all(|b| b != a));
        }
        assert_ne!(Seeds::from(4).plan, s.plan);
    }
}
