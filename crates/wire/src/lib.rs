//! The rhythm UDP datagrams: types, checked encoding and decoding, and the versioned header.
//!
//! Every message is one UDP datagram of a fixed size: a 12-byte header (magic, protocol version,
//! [`Kind`], flags, payload length) followed by a fixed little-endian payload, and for a
//! signed [`Control`] a 32-byte HMAC-SHA256 tag. `docs/PROTOCOL.md` documents every byte, so a
//! joint server or a feeder can be written in C or in Python with `struct`.
//!
//! | kind | sender → receiver | bytes |
//! |---|---|---|
//! | [`InputSample`] | feeder → daemon | 96 |
//! | [`JointTargets`] | daemon → joint server | 160 |
//! | [`JointState`] | joint server → daemon | 236 |
//! | [`Control`] | `rhythm ctl` → daemon or simulator | 126, signed 158 |
//! | [`Reply`] | daemon or simulator → `rhythm ctl` | 1424 |
//!
//! Guarantees:
//!
//! * Decoding never panics and never allocates, whatever the bytes. It checks the exact length,
//!   the magic, the version, the kind, the flags, and every value (floats finite, counts and
//!   indices in range, codes known, text valid UTF-8, unused fields zero). A datagram that decodes
//!   re-encodes to exactly the same bytes: there is one encoding of each value.
//! * Encoding writes into a caller's buffer (for example `[u8; MAX_DATAGRAM]`) and allocates
//!   nothing, so a real-time loop can send without touching the heap. It runs the same checks as
//!   decoding, so nothing invalid leaves a sender.
//! * Control datagrams can be signed with HMAC-SHA256 ([`ControlKey`]); a receiver with a key
//!   accepts only correctly signed ones, and [`CounterGuard`] rejects replayed counters per sender;
//!   [`IpNet`] is an allowlist's network.
//!
//! ```
//! use rhythm_wire::{JointTargets, MAX_DATAGRAM, Message};
//!
//! let targets = JointTargets {
//!     sequence: 1,
//!     time_ns: 10_000_000,
//!     positions: [0.1; 8],
//!     velocities: None,
//! };
//! let mut buf = [0u8; MAX_DATAGRAM];
//! let len = targets.encode(&mut buf)?;
//! assert_eq!(len, JointTargets::LEN);
//! assert_eq!(JointTargets::decode(&buf[..len])?, targets);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod auth;
mod check;
mod codec;
mod control;
mod counter_guard;
mod datagram;
mod error;
mod flags;
mod frame;
mod input;
mod joints;
mod kind;
mod net;
mod reply;
mod text;

pub use auth::{ControlKey, KeyError};
pub use control::{Command, Control, Mode, Modulation, Push, UnknownMode};
pub use counter_guard::{CounterGuard, MAX_AHEAD_US, SENDERS, StaleCounter};
pub use datagram::{Datagram, Message};
pub use error::{DecodeError, EncodeError, ErrorCategory, Field, TextError, ValueError};
pub use flags::{FaultFlags, StatusFlags};
pub use frame::peek_kind;
pub use input::InputSample;
pub use joints::{JointState, JointTargets};
pub use kind::Kind;
pub use net::IpNet;
pub use reply::{Reply, ReplyCode, ReplyText};
pub use text::{FixedStr, Name};

/// The first four bytes of every datagram.
pub const MAGIC: [u8; 4] = *b"RHYM";

/// The protocol version this build speaks; a datagram of any other version is rejected.
pub const VERSION: u16 = 1;

/// Size of the header that starts every datagram.
pub const HEADER_LEN: usize = 12;

/// Size of the HMAC-SHA256 tag that ends a signed [`Control`] datagram.
pub const TAG_LEN: usize = 32;

/// The largest UDP payload that fits one 1500-byte Ethernet frame over IPv4
/// (1500 − 20 IP − 8 UDP). Every datagram is smaller; a receive buffer of this size always holds a
/// whole valid datagram, so a kernel-truncated oversized one is still seen as oversized.
pub const MAX_DATAGRAM: usize = 1472;

/// Number of input channels an [`InputSample`] carries.
pub const MAX_CHANNELS: usize = 8;

/// Number of robot joints in [`JointTargets`] and [`JointState`] (two HOAP-2 arms of four).
pub const JOINTS: usize = 8;

/// Capacity in bytes of a [`Name`] (the primitive name in `Save` and `Load`).
pub const NAME_CAPACITY: usize = 64;

/// Capacity in bytes of the [`Reply`] text: a reply fits one 1500-byte-MTU datagram with room
/// left for a signature tag should replies be signed in a later version.
pub const TEXT_CAPACITY: usize = 1400;
