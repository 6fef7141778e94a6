//! Errors: why a datagram was rejected, or why a value cannot be sent.
//!
//! All error types are `Copy` and hold no heap data, so a receiver that is flooded with bad
//! datagrams can count and log them without allocating.

use core::fmt;

use crate::kind::Kind;

/// Names the field a [`ValueError`] is about, with an array index where there is one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Field {
    /// The field name as `docs/PROTOCOL.md` spells it.
    pub name: &'static str,
    /// The array element, for array fields.
    pub index: Option<u8>,
}

impl Field {
    pub(crate) const fn new(name: &'static str) -> Self {
        Self { name, index: None }
    }

    pub(crate) const fn at(name: &'static str, index: usize) -> Self {
        // Arrays on the wire hold at most 64 elements, so the index always fits.
        Self {
            name,
            index: Some(index as u8),
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(i) => write!(f, "{}[{i}]", self.name),
            None => f.write_str(self.name),
        }
    }
}

/// Why a text field is invalid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, thiserror::Error)]
pub enum TextError {
    /// The text is empty where a value is required.
    #[error("is empty")]
    Empty,
    /// The text does not fit its fixed-size field.
    #[error("is {len} bytes long, more than the {max} that fit")]
    TooLong {
        /// Length in bytes.
        len: usize,
        /// Capacity in bytes.
        max: usize,
    },
    /// The bytes are not UTF-8.
    #[error("is not valid UTF-8 after byte {valid_up_to}")]
    InvalidUtf8 {
        /// Length of the longest valid prefix.
        valid_up_to: usize,
    },
    /// A character that is not allowed in this field.
    #[error("has the forbidden character {ch:?} at byte {offset}")]
    Forbidden {
        /// The character.
        ch: char,
        /// Its byte offset.
        offset: usize,
    },
    /// `.` or `..`, which a receiver could mistake for a directory.
    #[error("is a reserved name")]
    Reserved,
    /// Leading or trailing whitespace, which would make two names look alike.
    #[error("starts or ends with whitespace")]
    Whitespace,
    /// A byte after the text is not zero.
    #[error("has non-zero padding at byte {offset}")]
    NonZeroPadding {
        /// Offset of the first non-zero padding byte within the field.
        offset: usize,
    },
}

/// Why a value is not valid on the wire; the same checks run when encoding and when decoding.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// A float is NaN or infinite.
    #[error("{field} is not finite")]
    NonFinite {
        /// The field.
        field: Field,
    },
    /// A finite float outside the field's range.
    #[error("{field} is {value} but must be {expected}")]
    FloatRange {
        /// The field.
        field: Field,
        /// The value found.
        value: f64,
        /// The valid range, in words (for example "> 0").
        expected: &'static str,
    },
    /// An integer (a count, an index, a length, a duration) outside the field's range.
    #[error("{field} is {value} but must be in {min}..={max}")]
    IntRange {
        /// The field.
        field: Field,
        /// The value found.
        value: u64,
        /// The smallest valid value.
        min: u64,
        /// The largest valid value.
        max: u64,
    },
    /// An enumeration code that this version does not define.
    #[error("{field} has the unknown code {code}")]
    UnknownCode {
        /// The field.
        field: Field,
        /// The code found.
        code: u32,
    },
    /// Bits set that this version does not define, or that the rest of the datagram rules out.
    #[error("{field} has the undefined bits {bits:#x}")]
    UndefinedBits {
        /// The field.
        field: Field,
        /// The offending bits.
        bits: u32,
    },
    /// A field that the command or the count leaves unused is not zero.
    #[error("{field} is unused here and must be zero")]
    UnusedNotZero {
        /// The field.
        field: Field,
    },
    /// A `Modulate` command that changes nothing.
    #[error("modulation sets none of omega, r and g")]
    EmptyModulation,
    /// A text field is invalid.
    #[error("{field} {error}")]
    Text {
        /// The field.
        field: Field,
        /// What is wrong with it.
        error: TextError,
    },
}

/// Why a message could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EncodeError {
    /// The caller's buffer is too small; a `[u8; MAX_DATAGRAM]` is always large enough.
    #[error("buffer of {available} bytes is too small for a {needed}-byte datagram")]
    BufferTooSmall {
        /// Bytes the datagram needs.
        needed: usize,
        /// Bytes the buffer has.
        available: usize,
    },
    /// The message holds a value that is not valid on the wire.
    #[error("cannot send this {kind}: {source}")]
    Invalid {
        /// The kind of message.
        kind: Kind,
        /// The invalid value.
        #[source]
        source: ValueError,
    },
    /// The codec wrote a different number of bytes than the documented layout: a bug in this
    /// crate, which its layout tests exist to catch.
    #[error("the codec disagrees with the {kind} layout (a bug in rhythm-wire)")]
    Codec {
        /// The kind of message.
        kind: Kind,
    },
}

/// Why a datagram was rejected.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than the header or the kind requires.
    #[error("datagram is truncated: {found} bytes, expected {expected}")]
    Truncated {
        /// Bytes required.
        expected: usize,
        /// Bytes received.
        found: usize,
    },
    /// More bytes than the kind's fixed size.
    #[error("datagram is oversized: {found} bytes, expected {expected}")]
    Oversized {
        /// Bytes required.
        expected: usize,
        /// Bytes received.
        found: usize,
    },
    /// The datagram does not start with [`MAGIC`](crate::MAGIC): not a rhythm datagram.
    #[error(
        "not a rhythm datagram: magic is {found:02x?}, expected {:02x?}",
        crate::MAGIC
    )]
    BadMagic {
        /// The first four bytes received.
        found: [u8; 4],
    },
    /// A protocol version other than the one this build speaks.
    #[error("protocol version {found} is not supported: this build speaks version {supported}")]
    UnsupportedVersion {
        /// The version in the datagram.
        found: u16,
        /// [`VERSION`](crate::VERSION).
        supported: u16,
    },
    /// A kind code this version does not define.
    #[error("unknown datagram kind {code}")]
    UnknownKind {
        /// The kind code in the header.
        code: u16,
    },
    /// A valid datagram of another kind than the receiver asked for.
    #[error("expected a {expected} datagram, got a {found}")]
    WrongKind {
        /// The kind asked for.
        expected: Kind,
        /// The kind received.
        found: Kind,
    },
    /// The header's payload length is not the kind's fixed payload size.
    #[error("{kind} header declares a {found}-byte payload, expected {expected}")]
    PayloadLength {
        /// The kind in the header.
        kind: Kind,
        /// The kind's payload size.
        expected: usize,
        /// The header's payload length.
        found: u16,
    },
    /// Header flags that are undefined, or not allowed on this kind.
    #[error("header flags {flags:#06x} are not valid on a {kind} datagram")]
    BadFlags {
        /// The kind in the header.
        kind: Kind,
        /// The flags in the header.
        flags: u16,
    },
    /// An unsigned control datagram reached a receiver that requires signatures.
    #[error("control datagram is not signed, and this receiver requires a signature")]
    MissingTag,
    /// The HMAC tag does not match: wrong key, or altered bytes.
    #[error("control datagram signature does not verify")]
    BadTag,
    /// The framing is fine but a value is not.
    #[error("invalid {kind} datagram: {source}")]
    Invalid {
        /// The kind of datagram.
        kind: Kind,
        /// The invalid value.
        #[source]
        source: ValueError,
    },
    /// The codec rejected bytes whose length the framing checks accepted: a bug in this crate,
    /// which its layout tests exist to catch.
    #[error("the codec disagrees with the documented layout (a bug in rhythm-wire)")]
    Codec,
}

/// Coarse classes of [`DecodeError`], for counters and rate-limited logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCategory {
    /// Not a well-formed rhythm datagram, or not the kind asked for: wrong length, magic, kind,
    /// flags.
    Framing,
    /// A rhythm datagram of another protocol version: a peer to upgrade.
    Version,
    /// Missing or wrong signature: a misconfigured key, or an attack.
    Auth,
    /// Well framed, but a value is out of range: a buggy peer.
    Value,
}

impl DecodeError {
    /// The class of this error.
    pub const fn category(&self) -> ErrorCategory {
        match self {
            Self::Truncated { .. }
            | Self::Oversized { .. }
            | Self::BadMagic { .. }
            | Self::UnknownKind { .. }
            | Self::WrongKind { .. }
            | Self::PayloadLength { .. }
            | Self::BadFlags { .. }
            | Self::Codec => ErrorCategory::Framing,
            Self::UnsupportedVersion { .. } => ErrorCategory::Version,
            Self::MissingTag | Self::BadTag => ErrorCategory::Auth,
            Self::Invalid { .. } => ErrorCategory::Value,
        }
    }
}
