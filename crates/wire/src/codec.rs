//! The codec: the raw wire layouts and the one place that knows bincode.
//!
//! Every datagram is a [`RawHeader`] followed by one raw payload struct. The raw structs hold only
//! integers, floats and fixed-size byte/float arrays, so their encoding is a fixed number of bytes
//! and decoding never allocates or reads a length from the input. They are checked and turned into
//! the public types elsewhere; nothing outside this file names bincode, so swapping the codec
//! (wincode is bincode-compatible, postcard is the maintained alternative) touches this file only.
//! The tests in `tests/wire/layout.rs` pin every offset documented in `docs/PROTOCOL.md`.

use bincode::config::{self, Configuration, Fixint, Limit, LittleEndian};
use bincode::{Decode, Encode};

use crate::{JOINTS, MAX_CHANNELS, MAX_DATAGRAM, NAME_CAPACITY, TEXT_CAPACITY};

/// Fixed-width little-endian integers, and no read or write beyond one datagram.
type WireConfig = Configuration<LittleEndian, Fixint, Limit<MAX_DATAGRAM>>;

const CONFIG: WireConfig = config::standard()
    .with_little_endian()
    .with_fixed_int_encoding()
    .with_limit::<MAX_DATAGRAM>();

/// The codec failed where the length checks said it could not: a layout bug in this crate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CodecFault;

/// Encodes `value` at the start of `buf`, returning the number of bytes written.
pub(crate) fn encode<T: Encode>(value: &T, buf: &mut [u8]) -> Result<usize, CodecFault> {
    bincode::encode_into_slice(value, buf, CONFIG).map_err(|_| CodecFault)
}

/// Decodes a `T` from exactly `bytes`: trailing bytes are a fault, not ignored.
pub(crate) fn decode<T: Decode<()>>(bytes: &[u8]) -> Result<T, CodecFault> {
    match bincode::decode_from_slice::<T, _>(bytes, CONFIG) {
        Ok((value, used)) if used == bytes.len() => Ok(value),
        _ => Err(CodecFault),
    }
}

/// Bytes 0..12 of every datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Encode, Decode)]
pub(crate) struct RawHeader {
    pub magic: [u8; 4],
    pub version: u16,
    pub kind: u16,
    pub flags: u16,
    pub payload_len: u16,
}

/// The `InputSample` payload.
#[derive(Debug, Clone, Copy, PartialEq, Encode, Decode)]
pub(crate) struct RawInputSample {
    pub device: u16,
    pub channel_count: u8,
    pub valid_mask: u8,
    pub sequence: u64,
    pub time_ns: u64,
    pub channels: [f64; MAX_CHANNELS],
}

/// The `JointTargets` payload.
#[derive(Debug, Clone, Copy, PartialEq, Encode, Decode)]
pub(crate) struct RawJointTargets {
    pub flags: u32,
    pub sequence: u64,
    pub time_ns: u64,
    pub positions: [f64; JOINTS],
    pub velocities: [f64; JOINTS],
}

/// The `JointState` payload.
#[derive(Debug, Clone, Copy, PartialEq, Encode, Decode)]
pub(crate) struct RawJointState {
    pub status: u32,
    pub sequence: u64,
    pub last_target: u64,
    pub time_ns: u64,
    pub positions: [f64; JOINTS],
    pub velocities: [f64; JOINTS],
    pub torques: [f64; JOINTS],
    pub faults: u32,
}

/// The `Control` payload: one layout for every command, unused fields zero.
#[derive(Debug, Clone, Copy, PartialEq, Encode, Decode)]
pub(crate) struct RawControl {
    pub command: u16,
    pub mode: u8,
    pub modulate_mask: u8,
    pub counter: u64,
    pub omega: f64,
    pub r: f64,
    pub g: f64,
    pub push_torque: f64,
    pub push_duration_ms: u32,
    pub push_joint: u8,
    pub name_len: u8,
    pub name: [u8; NAME_CAPACITY],
}

/// The `Reply` payload.
#[derive(Debug, Clone, Copy, PartialEq, Encode, Decode)]
pub(crate) struct RawReply {
    pub code: u16,
    pub text_len: u16,
    pub counter: u64,
    pub text: [u8; TEXT_CAPACITY],
}
