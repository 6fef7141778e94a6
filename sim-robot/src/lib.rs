//! The simulated HOAP-2 joint server: the robot that `rhythm sim` puts at the other end of the
//! daemon's UDP link.
//!
//! It receives `JointTargets` at about 100 Hz, interpolates them to a 1 kHz reference, and runs
//! a position PID per joint on a servo plant (link and reflected rotor inertia, viscous and
//! Coulomb friction, gravity from `rhythm_robot`, torque limit, hard stops), with a watchdog,
//! limit clamping, fault injection and external pushes; it reports `JointState` at 100 Hz and
//! answers `Status`, `ResetFault`, `Push`, `SetMode` (teach: guided mode; any other: stiff)
//! and `Shutdown` commands. In guided mode the joints yield to a hand, the simulated
//! [`teacher`] if one is configured.
//!
//! The crate is layered so that everything but the socket and the clock is pure:
//!
//! * [`simulator`]: the core. [`Simulator::on_targets`] takes a target with its arrival time,
//!   [`Simulator::step_1ms`] advances simulated time by one step, [`Simulator::next_state`]
//!   takes a report. No socket, no clock, no allocation after construction.
//! * [`servo`] (one joint's PID and plant, and the integrator), [`interp`] (targets to
//!   reference), [`faults`] (seeded drop, delay, duplicate, reorder; pause and push schedules),
//!   [`report`] (the statistics as JSON); lateness percentiles in `rhythm_histogram`.
//! * [`session`]: which sender's targets are followed (one at a time).
//! * [`runtime`]: the socket, the real (or an injected) [`Clock`] of `rhythm_rt`, the 1 kHz
//!   loop on absolute deadlines with catch-up after pauses, and the command server; its
//!   real-time scheduling and signals are `rhythm_rt`'s.
//! * [`config`]: `config/sim.toml` and `--set` overrides.
//!
//! ```
//! use rhythm_robot::RobotModel;
//! use rhythm_sim::{SimParams, Simulator};
//! use rhythm_wire::JointTargets;
//!
//! let model = RobotModel::hoap2();
//! let mut sim = Simulator::new(&model, SimParams::default())?;
//! let mut target = model.rest_configuration();
//! target[0] = 0.3; // raise the right arm a little
//! for k in 1..=100u64 {
//!     // 100 Hz targets on a 1 kHz simulation: one target every ten steps.
//!     let t = JointTargets { sequence: k, time_ns: k * 10_000_000, positions: target, velocities: None };
//!     sim.on_targets(&t, sim.time());
//!     for _ in 0..10 {
//!         sim.step_1ms();
//!     }
//! }
//! let state = sim.next_state();
//! assert!((state.positions[0] - 0.3).abs() < 1e-3);
//! assert_eq!(state.last_target, 100);
//! # Ok::<(), rhythm_sim::SimError>(())
//! ```

pub mod config;
pub mod faults;
pub mod interp;
pub mod report;
pub mod runtime;
pub mod servo;
pub mod session;
pub mod simulator;
pub mod teacher;
pub mod time;

pub use config::{ConfigError, SimConfig, SimConfigFile};
pub use faults::{FaultInjector, FaultProfile, PushSpec};
pub use interp::Interpolation;
pub use report::Report;
pub use rhythm_rt::{Clock, MonotonicClock};
pub use runtime::{Pacer, Runtime, RuntimeError};
pub use session::{Admission, Senders};
pub use simulator::{Phase, SESSION_JUMP, SimError, SimParams, SimStats, Simulator, TargetOutcome};
pub use teacher::{Teacher, TeacherConfig};
pub use time::SimTime;
