//! rhythm's demonstrations in one process: the simulated HOAP-2 arms, the daemon and a synthetic
//! feeder started as threads over loopback UDP ([`rig`]), run through their phases (learn,
//! replay, modulate), measured on what the arm did ([`measure`]) and judged in typed reports
//! ([`report`]). `rhythm demo` prints them and `rhythm web` runs its page on the same rig.
//!
//! * [`figure8`]: a mouse-like figure-8 → the right hand; Ω ×2, r ×1.5, g moved.
//! * [`kinesthetic`]: a simulated hand guides the arm; the daemon learns the measured joints.
//! * [`drumming`]: two hands alternating on a vertical beat → both arms on one clock.
//!
//! The `rhythm soak` rig (`rhythm-soak`) runs the same parts as child processes under faults;
//! this one links them, so that a demonstration is one command with one report.

pub mod drumming;
pub mod figure8;
pub mod kinesthetic;
pub mod measure;
pub mod report;
pub mod rig;

pub use report::{Check, ScenarioReport};
pub use rig::{Control, Options, Rig, Setup, Started};
