//! rhythm's input sources: they turn a demonstration — lines on a pipe, a recording, a
//! synthetic movement, a mouse, a Wii Remote — into `InputSample` datagrams for the daemon
//! (`rhythm feed SOURCE --to ADDR`; usage, units, channel mappings and device permissions are in
//! `docs/FEED.md`).
//!
//! ```text
//!  source (caller's thread)  ──▶  bounded queue  ──▶  sender thread  ──▶  UdpSink
//!  parse / replay / sample        Overflow policy     RateLimiter          one datagram
//!  stamp sequence + time          drops counted       absolute times       per sample
//! ```
//!
//! * Pure parts, tested without I/O: [`line`] (one stdin line), [`event`] (evdev events to
//!   mouse and Wii Remote samples), [`synth`] (the generators), [`limit`] (rate limits on an
//!   injected time), [`pace`] (absolute deadlines on a [`clock::Clock`]).
//! * Sources: [`lines::feed_lines`] (`stdin`), [`replay::run_replay`] (`csv`),
//!   [`synth_feed::run_synth`] (`synth`), [`device::run_mouse`] and [`device::run_wiimote`].
//!   Each pushes into an [`outlet::Outlet`], which numbers the samples from 1 per device.
//! * Sending: [`sender::Feeder`] owns the queue's consumer, the [`sink::UdpSink`] and the
//!   sender thread; [`stats::Counters`] count everything, readable at any time.
//!
//! Every sample carries a sequence number (1, 2, … per device; a gap at the receiver means a
//! sample was dropped or lost) and the device time in nanoseconds: the line's timestamp or the
//! feed's own monotonic clock for `stdin`, the replay time for `csv`, k/rate for `synth`, and the
//! sampling instant on the evdev event clock for `mouse` and `wiimote`.
//!
//! ```no_run
//! use rhythm_feed::{DEFAULT_TARGET, clock::MonotonicClock, outlet::Outlet, queue::Overflow};
//! use rhythm_feed::sender::{Feeder, SendConfig};
//! use rhythm_feed::synth::{HandMotion, HandParams, Shape, Synth};
//! use std::sync::atomic::AtomicBool;
//!
//! let synth = Synth::Hand(HandMotion::new(Shape::Figure8, HandParams::default(), 42)?);
//! let (queue, feeder) = Feeder::start(&SendConfig::new(DEFAULT_TARGET, Overflow::DropOldest))?;
//! let stop = AtomicBool::new(false);
//! let mut out = Outlet::new(1, &queue, feeder.counters(), &stop);
//! rhythm_feed::synth_feed::run_synth(&synth, 100.0, Some(30.0), &mut out, &MonotonicClock::new())?;
//! drop(queue);
//! println!("sent {}", feeder.finish().sent);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod clock;
pub mod device;
pub mod event;
pub mod limit;
pub mod line;
pub mod lines;
pub mod outlet;
pub mod pace;
pub mod queue;
pub mod record;
pub mod replay;
pub mod sample;
pub mod sender;
pub mod sink;
pub mod stats;
pub mod synth;
pub mod synth_feed;

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};

/// Where `rhythm feed` sends by default: the daemon's input address, 127.0.0.1:7300.
pub const DEFAULT_TARGET: SocketAddr = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 7300));

/// The `device` field of the samples unless told otherwise.
pub const DEFAULT_DEVICE_ID: u16 = 1;
