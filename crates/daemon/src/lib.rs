//! The rhythm daemon: the real-time loop that joins demonstration input, the learner and the
//! robot, served by a non-real-time side for control, checkpoints and recording.
//!
//! # Threads and data flow
//!
//! ```text
//!   feeder ──InputSample──▶ ┌──────────────── loop thread (SCHED_FIFO, 100 Hz) ───────────────┐
//!                           │ LoopShell: non-blocking sockets, try_recv, no allocation          │
//!   joint server ◀─Targets─ │   Controller (pure): inputs → learner → mapping → shaper → check  │
//!         └──JointState───▶ │   Schedule (pure): absolute deadlines, overrun policy             │
//!                           └───▲ commands (crossbeam) ────────┬ events (crossbeam) ─┬ ticks ───┘
//!                               │                              ▼                     ▼
//!   rhythm ctl ──Control──▶ tokio (current thread): control server, signals,  recorder thread:
//!             ◀──Reply────  checkpoints, save/load/recognize, status JSON    MCAP file
//! ```
//!
//! * **The loop thread** ([`runtime`]) owns the 100 Hz clock: only it reads the monotonic clock
//!   for scheduling. It sleeps to absolute deadlines with `clock_nanosleep(TIMER_ABSTIME)` until
//!   `spin_us` before each, then spins; deadlines sit `offset_us` past each multiple of the period.
//!   It asks for SCHED_FIFO and `mlockall`; when refused it logs one line and runs with 1 ns timer
//!   slack (`rhythm_rt`). Each iteration drains the input and robot sockets (non-blocking, at most
//!   `max_datagrams_per_tick` each), applies queued commands (`try_recv`), runs one
//!   [`Controller::tick`], sends one `JointTargets`, and offers a [`TickRecord`] to the recorder
//!   (`try_send`; a full queue drops the record and counts it). It never blocks, never logs and
//!   never allocates: snapshots of the learner go out in preallocated [`Snapshot`] buffers that
//!   come back to it, and a loaded learner arrives boxed and the old one leaves the same way.
//! * **The core** ([`controller`]) is pure and clock-injected: inputs with their arrival times in,
//!   a tick's grid time in, targets out. Tests drive it tick by tick, with host pauses of any
//!   length, without sockets or sleeps. A modulation outside the ranges of [`modulation`] is
//!   refused with them (`rhythm ctl` checks the same ranges before sending).
//! * **The I/O side** ([`daemon`]) is a current-thread tokio runtime: the control socket
//!   ([`control`]: allowlist, HMAC and replay guard, rate-limited refusal logs), SIGINT/SIGTERM,
//!   atomic checkpoints, `save`/`load`/`recognize` against the store, and the status JSON. A
//!   bridge thread moves loop events into tokio. The recorder ([`record`]) is a plain thread.
//!
//! **Time.** The daemon's clock is CLOCK_MONOTONIC. A datagram's arrival time is the kernel's
//! receive timestamp (SO_TIMESTAMPNS), so samples that waited in a socket buffer through a pause
//! keep their true arrival; each input device's clock is mapped onto the daemon's by the
//! fastest recent transit ([`input`]). Targets carry their tick's grid time.
//!
//! # Overrun policy (the only one)
//!
//! A wake-up that finds later deadlines already passed (a host pause of the VM, a slow tick) does
//! not run them: they are skipped and counted as missed ticks, the wake-up counts as one overrun
//! and runs as the latest passed grid point, and the grid keeps its phase ([`schedule`]). The
//! robot gets exactly one target per wake-up, one shaper step from the previous target, so the
//! arm never sees a burst or a leap: the target moves at most `v_max·dt` per tick within the
//! acceleration limit, and catches up with the movement over the following ticks.
//!
//! # Catch-up
//!
//! The learner must not lose time or data. Samples that arrived during a pause wait in the input
//! socket's buffer; the next wake-up drains them into each device's buffer sorted by device time
//! ([`input`]), then runs every learner tick the pause skipped, in order, each with the
//! demonstration interpolated at that tick's own time (the learner runs `delay_ms` behind the
//! loop so that both neighbours of a tick have normally arrived). A run with a pause learns
//! exactly what a run without one learns (`tests/pauses.rs` checks it bit for bit). At most
//! `catch_up_max` learner ticks run in one wake-up; the rest of a longer pause is dropped and
//! counted.
//!
//! # Invariants
//!
//! * No target leaves the daemon beyond a joint's position or velocity limit: every target is
//!   shaped ([`rhythm_robot::TargetShaper`]) and then checked ([`rhythm_robot::RobotModel::clamp_step`])
//!   just before it is encoded; a change by that check is a bug, and is counted (`limit_clamps`).
//!   The shaper plans with margins (`daemon.robot.velocity_margin`, 20 % of each velocity limit,
//!   and `position_margin`, 0.01 rad from each position limit): a joint server judges a target
//!   from where its own reference is when the target arrives, and the loop's send times jitter
//!   by up to a few ms on a busy VM; a servo's overshoot must not reach a hard stop.
//! * No target is sent before the first joint state: targets start from the measured posture.
//! * Nothing learned is lost: the primitive is checkpointed atomically every second of learning,
//!   on every mode switch and load, and on SIGINT/SIGTERM; `--resume` replays from it.
//! * A refused control datagram (source not allowed, bad frame, bad or missing tag, replayed
//!   counter) is counted and never acted on or answered.
//! * A control address beyond loopback is served only with a key (or an explicit
//!   `daemon.control.insecure`); input samples are taken only from `daemon.input.allow`.
//! * Any units work: a DOF without a configured `[min, max]` is normalised by the range learned
//!   from its demonstration ([`range`]), which changes smoothly and is frozen outside learning.

pub mod channels;
pub mod client;
pub mod config;
pub mod control;
pub mod controller;
pub mod daemon;
pub mod input;
pub mod live;
pub mod mapping;
pub mod modulation;
pub mod range;
pub mod record;
pub mod runtime;
pub mod schedule;
pub mod snapshot;
pub mod status;
pub mod tap;
pub mod watch;

pub use config::{ConfigError, DaemonConfig};
pub use controller::{Controller, TickRecord};
pub use daemon::{Daemon, DaemonError, DaemonHandle, Options};
pub use snapshot::Snapshot;
