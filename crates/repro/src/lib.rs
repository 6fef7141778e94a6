//! The paper's figures regenerated with rhythm's learner (Gams, Ijspeert, Schaal and Lenarčič,
//! 2009): each [`Reproduction`] is a picture drawn like the paper's and the numbers measured on
//! it, beside what the paper claims.
//!
//! Each figure runs the paper's signal ([`rhythm_learner::signals::Signal`], or a seeded
//! hand-like movement of [`rhythm_signals`]) through the learner with the paper's system
//! ([`LearnerParams::paper`]: the pool of eqs. (1)–(5), N = 25, λ fixed) where the figure shows
//! the paper's behaviour, and with the robust default ([`LearnerParams::default`]) beside it
//! where the comparison teaches something. Everything is deterministic: the same numbers on
//! every run. `docs/REPRODUCTION.md` holds the pictures and the tables.
//!
//! ```no_run
//! let r = rhythm_repro::reproduce("fig4").unwrap();
//! println!("{}\n{}", r.title, r.table());
//! ```

pub mod figures;
pub mod measure;
pub mod report;
pub mod run;

pub use report::{Claim, Reproduction};
use rhythm_learner::LearnerParams;

/// Why a figure could not be regenerated (a parameter or a step the learner refused).
#[derive(Debug, thiserror::Error)]
pub enum ReproError {
    /// No figure of that id.
    #[error("no figure `{0}`; the figures are {list}", list = ids().join(", "))]
    Unknown(String),
    /// The learner refused its parameters.
    #[error("learner parameters: {0}")]
    Params(#[from] rhythm_learner::ParamError),
    /// The learner refused a step or a modulation.
    #[error("learner step: {0}")]
    Step(#[from] rhythm_learner::StepError),
    /// A synthetic movement could not be built.
    #[error("synthetic movement: {0}")]
    Synth(#[from] rhythm_signals::SynthError),
}

/// A figure's entry: its id and how it is regenerated.
pub struct Entry {
    /// The id on the command line, `fig3` ...
    pub id: &'static str,
    /// Regenerates it.
    pub run: fn() -> Result<Reproduction, ReproError>,
}

/// Every figure, in the paper's order.
pub const FIGURES: &[Entry] = &[
    Entry {
        id: "fig3",
        run: figures::fig03::reproduce,
    },
    Entry {
        id: "fig4",
        run: figures::fig04::reproduce,
    },
    Entry {
        id: "fig6",
        run: figures::fig06::reproduce,
    },
    Entry {
        id: "fig7",
        run: figures::fig07::reproduce,
    },
    Entry {
        id: "fig8",
        run: figures::fig08::reproduce,
    },
    Entry {
        id: "fig9",
        run: figures::fig09::reproduce,
    },
    Entry {
        id: "fig10",
        run: figures::fig10::reproduce,
    },
    Entry {
        id: "fig11",
        run: figures::fig11::reproduce,
    },
    Entry {
        id: "fig12",
        run: figures::fig12::reproduce,
    },
    Entry {
        id: "fig13",
        run: figures::fig13::reproduce,
    },
    Entry {
        id: "fig14",
        run: figures::fig14::reproduce,
    },
    Entry {
        id: "fig15",
        run: figures::fig15::reproduce,
    },
    Entry {
        id: "fig21",
        run: figures::fig21::reproduce,
    },
    Entry {
        id: "fig22",
        run: figures::fig22::reproduce,
    },
];

/// The ids of every figure, in order.
pub fn ids() -> Vec<&'static str> {
    FIGURES.iter().map(|e| e.id).collect()
}

/// Regenerates the figure `id` (`fig3` ...).
pub fn reproduce(id: &str) -> Result<Reproduction, ReproError> {
    let entry = FIGURES
        .iter()
        .find(|e| e.id == id)
        .ok_or_else(|| ReproError::Unknown(id.to_string()))?;
    (entry.run)()
}

/// The paper's system: the pool of eqs. (1)–(5) with the paper's M, K, η, N, h, α_z, β_z.
pub fn paper() -> LearnerParams {
    LearnerParams::paper()
}

/// The robust default the daemon runs.
pub fn robust() -> LearnerParams {
    LearnerParams::default()
}
