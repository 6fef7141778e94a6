//! The header and the framing rules: magic, version, kind, flags and exact lengths.
//!
//! Checks run in a fixed order so that each rejection names the first thing wrong: magic, then
//! version (a peer of another version gets a version error, never a length error), then kind,
//! flags, declared payload length, and finally the datagram's real length.

use bincode::Encode;

use crate::codec::{self, RawHeader};
use crate::error::{DecodeError, EncodeError};
use crate::kind::{FLAG_SIGNED, Kind};
use crate::{HEADER_LEN, MAGIC, TAG_LEN, VERSION};

/// Reads the kind of a datagram from its header, checking the magic, the version and the kind
/// code but not the lengths; for receivers that dispatch on kind.
/// [`Datagram::decode`](crate::Datagram::decode) does this and then checks everything else.
pub fn peek_kind(bytes: &[u8]) -> Result<Kind, DecodeError> {
    let header = read_header(bytes)?;
    Kind::from_code(header.kind).ok_or(DecodeError::UnknownKind { code: header.kind })
}

/// A datagram whose framing has been checked, split into its parts.
pub(crate) struct Frame<'a> {
    /// The payload bytes, exactly `kind.payload_len()` of them.
    pub payload: &'a [u8],
    /// The header and payload: the bytes a tag signs.
    pub signed: &'a [u8],
    /// The tag, when the header says the datagram is signed.
    pub tag: Option<&'a [u8]>,
}

fn read_header(bytes: &[u8]) -> Result<RawHeader, DecodeError> {
    match bytes.first_chunk::<4>() {
        Some(found) if *found != MAGIC => return Err(DecodeError::BadMagic { found: *found }),
        _ => {}
    }
    let Some(head) = bytes.first_chunk::<HEADER_LEN>() else {
        return Err(DecodeError::Truncated {
            expected: HEADER_LEN,
            found: bytes.len(),
        });
    };
    let header: RawHeader = codec::decode(head).map_err(|_| DecodeError::Codec)?;
    if header.version != VERSION {
        return Err(DecodeError::UnsupportedVersion {
            found: header.version,
            supported: VERSION,
        });
    }
    Ok(header)
}

/// Checks the framing of `bytes` as a datagram of the `expected` kind.
pub(crate) fn read_frame(bytes: &[u8], expected: Kind) -> Result<Frame<'_>, DecodeError> {
    let header = read_header(bytes)?;
    let found =
        Kind::from_code(header.kind).ok_or(DecodeError::UnknownKind { code: header.kind })?;
    if found != expected {
        return Err(DecodeError::WrongKind { expected, found });
    }
    if header.flags & !expected.allowed_flags() != 0 {
        return Err(DecodeError::BadFlags {
            kind: expected,
            flags: header.flags,
        });
    }
    if usize::from(header.payload_len) != expected.payload_len() {
        return Err(DecodeError::PayloadLength {
            kind: expected,
            expected: expected.payload_len(),
            found: header.payload_len,
        });
    }
    let signed_len = expected.datagram_len();
    let signed = header.flags & FLAG_SIGNED != 0;
    let total = if signed {
        signed_len + TAG_LEN
    } else {
        signed_len
    };
    if bytes.len() < total {
        return Err(DecodeError::Truncated {
            expected: total,
            found: bytes.len(),
        });
    }
    if bytes.len() > total {
        return Err(DecodeError::Oversized {
            expected: total,
            found: bytes.len(),
        });
    }
    let (signed_part, tag) = bytes.split_at(signed_len);
    Ok(Frame {
        payload: &signed_part[HEADER_LEN..],
        signed: signed_part,
        tag: signed.then_some(tag),
    })
}

/// Writes the header and `payload` of a `kind` datagram into `buf`, with `flags` in the header,
/// leaving `extra` bytes after it that the caller fills (the tag). Returns the header and payload
/// length.
pub(crate) fn write_frame<P: Encode>(
    kind: Kind,
    flags: u16,
    payload: &P,
    extra: usize,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let len = kind.datagram_len();
    if buf.len() < len + extra {
        return Err(EncodeError::BufferTooSmall {
            needed: len + extra,
            available: buf.len(),
        });
    }
    let header = RawHeader {
        magic: MAGIC,
        version: VERSION,
        kind: kind.code(),
        flags,
        // Checked at compile time above: every payload fits MAX_DATAGRAM < u16::MAX.
        payload_len: kind.payload_len() as u16,
    };
    let (head, body) = buf[..len].split_at_mut(HEADER_LEN);
    let fault = EncodeError::Codec { kind };
    if codec::encode(&header, head).map_err(|_| fault)? != HEADER_LEN
        || codec::encode(payload, body).map_err(|_| fault)? != kind.payload_len()
    {
        return Err(fault);
    }
    Ok(len)
}
