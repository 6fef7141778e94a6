//! rhythm's input sources: they turn a demonstration — lines on a pipe, a recording, a
//! synthetic movement, a mouse, a Wii Remote — into `InputSample` datagrams for the daemon
//! (`rhythm feed SOURCE --to ADDR`; usage, units, channel mappings and device permissions are in
//! `docs/FEED.md`).
//!
//! ```text
//!  source (caller's thread)  ──▶  bounded queue  ──▶  sender thread  ──▶  UdpSink
//!  parse / play back / sample     Overflow policy     RateLimiter          one datagram
//!  stamp sequence + time          drops counted       absolute times       per sample
//! ```
//!
//! The crate is arranged by role:
//!
//! * [`parse`], pure and tested without I/O: [`parse::line`] (one stdin line) and
//!   [`parse::event`] (evdev events to mouse and Wii Remote samples).
//! * [`source`], one per `rhythm feed` subcommand: [`source::stdin::feed_lines`] (`stdin`),
//!   [`source::csv::run_playback`] (`csv`), [`source::synth::run_synth`] (`synth`, the
//!   generators of `rhythm_signals`), [`source::evdev::run_mouse`] and
//!   [`source::evdev::run_wiimote`]; [`source::pace`] keeps absolute deadlines on a
//!   [`clock::Clock`]. Each pushes into a [`send::outlet::Outlet`], which numbers the samples
//!   from 1 per device.
//! * [`send`]: [`send::sender::SenderThread`] owns the queue's consumer, the
//!   [`send::sink::UdpSink`] and the sender thread, paced by [`send::limit`] (pure, on an
//!   injected time); [`send::stats::Counters`] count everything, readable at any time.
//!
//! Every sample carries a sequence number (1, 2, … per device; a gap at the receiver means a
//! sample was dropped or lost) and the device time in nanoseconds: the line's timestamp or the
//! feed's own monotonic clock for `stdin`, the playback time for `csv`, k/rate for `synth`, and
//! the sampling instant on the evdev event clock for `mouse` and `wiimote`.
//!
//! ```no_run
//! use rhythm_feed::{DEFAULT_TARGET, clock::MonotonicClock};
//! use rhythm_feed::send::{outlet::Outlet, queue::Overflow};
//! use rhythm_feed::send::sender::{SendConfig, SenderThread};
//! use rhythm_signals::{HandMotion, HandParams, Shape, Synth};
//! use std::sync::atomic::AtomicBool;
//!
//! let synth = Synth::Hand(HandMotion::new(Shape::Figure8, HandParams::default(), 42)?);
//! let (queue, sender) = SenderThread::start(&SendConfig::new(DEFAULT_TARGET, Overflow::DropOldest))?;
//! let stop = AtomicBool::new(false);
//! let mut out = Outlet::new(1, &queue, sender.counters(), &stop);
//! rhythm_feed::source::synth::run_synth(&synth, 100.0, Some(30.0), &mut out, &MonotonicClock::new())?;
//! drop(queue);
//! println!("sent {}", sender.finish().sent);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod clock;
pub mod parse;
pub mod send;
pub mod source;

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};

/// Where `rhythm feed` sends by default: the daemon's input address, 127.0.0.1:7300.
pub const DEFAULT_TARGET: SocketAddr = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 7300));

/// The `device` field of the samples unless told otherwise.
pub const DEFAULT_DEVICE_ID: u16 = 1;
