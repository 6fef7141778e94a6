//! rhythm's proof under load and faults: `rhythm soak` runs the simulated HOAP-2 arm, the daemon
//! and a feeder together over loopback UDP, with faults injected on every link, beside a bare
//! timer probe, and judges the run by its bounds (`bounds`, docs/PERFORMANCE.md).
//!
//! ```text
//!  soak process                                  children (the `rhythm` binary)
//!  ┌──────────────────────────────┐  InputSample  ┌───────────────┐  JointTargets  ┌─────────────┐
//!  │ feeder ─ FaultInjector ──────┼──────────────▶│ rhythm daemon │───────────────▶│ rhythm sim  │
//!  │ probe (the loop's deadlines) │    Control    │  100 Hz loop  │◀───────────────│ 1 kHz, with │
//!  │ schedule of switches ────────┼──────────────▶│               │   JointState   │ --faults    │
//!  └──────────────────────────────┘               └───────────────┘                └─────────────┘
//!        rhythm soak --load-worker: busy threads on every core (with --load)
//! ```
//!
//! * [`run`]: one soak, from the processes' start to the [`report::Report`].
//! * [`probe`]: the bare timer probe the daemon's loop is judged against.
//! * [`feeder`]: the input link, with its fault injector; [`profile`]: the fault profiles.
//! * [`plan`]: the seeded schedule of hot switches and modulations.
//! * [`bounds`]: the bounds, a pure function of the figures; [`report`]: the figures.
//! * [`child`]: child processes and their memory; [`load`]: the CPU load.

pub mod bounds;
pub mod child;
pub mod feeder;
pub mod load;
pub mod plan;
pub mod probe;
pub mod profile;
pub mod report;
pub mod rig;
pub mod run;

pub use profile::Profile;
pub use report::Report;
pub use run::{SoakError, SoakOptions, run};
