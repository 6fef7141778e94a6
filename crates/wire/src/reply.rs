//! [`Reply`]: the answer to one [`Control`](crate::Control).

use crate::TEXT_CAPACITY;
use crate::codec::RawReply;
use crate::error::{Field, ValueError};
use crate::text::FixedStr;

/// The reply text: UTF-8, at most [`TEXT_CAPACITY`] bytes (JSON for `Status`).
pub type ReplyText = FixedStr<TEXT_CAPACITY>;

/// The answer to a [`Control`](crate::Control), sent to the address the command came from.
///
/// Every field's type admits only valid values, so a `Reply` needs no `validate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reply {
    /// The counter of the command answered.
    pub counter: u64,
    /// The outcome.
    pub code: ReplyCode,
    /// Details: JSON for `Status` and `Recognize`, otherwise a human-readable message or empty.
    pub text: ReplyText,
}

/// The outcome of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReplyCode {
    /// Done. Code 0.
    Ok,
    /// Not possible in the receiver's current state (for example `Replay` before anything was
    /// learned). Code 1.
    Rejected,
    /// `Load` of a name that is not stored. Code 2.
    NotFound,
    /// The receiver does not serve this command. Code 3.
    Unsupported,
    /// The receiver tried and failed (for example an I/O error while saving). Code 4.
    Failed,
}

impl ReplyCode {
    /// The code on the wire.
    pub const fn code(self) -> u16 {
        match self {
            ReplyCode::Ok => 0,
            ReplyCode::Rejected => 1,
            ReplyCode::NotFound => 2,
            ReplyCode::Unsupported => 3,
            ReplyCode::Failed => 4,
        }
    }

    /// The reply code with this wire code, if this version defines one.
    pub const fn from_code(code: u16) -> Option<Self> {
        match code {
            0 => Some(ReplyCode::Ok),
            1 => Some(ReplyCode::Rejected),
            2 => Some(ReplyCode::NotFound),
            3 => Some(ReplyCode::Unsupported),
            4 => Some(ReplyCode::Failed),
            _ => None,
        }
    }
}

impl Reply {
    pub(crate) fn to_raw(self) -> RawReply {
        RawReply {
            code: self.code.code(),
            // The text is at most TEXT_CAPACITY = 1400 bytes.
            text_len: self.text.len() as u16,
            counter: self.counter,
            text: *self.text.field(),
        }
    }

    pub(crate) fn from_raw(raw: &RawReply) -> Result<Self, ValueError> {
        let code = ReplyCode::from_code(raw.code).ok_or(ValueError::UnknownCode {
            field: Field::new("code"),
            code: u32::from(raw.code),
        })?;
        let text =
            ReplyText::from_field(usize::from(raw.text_len), &raw.text).map_err(|error| {
                ValueError::Text {
                    field: Field::new("text"),
                    error,
                }
            })?;
        Ok(Self {
            counter: raw.counter,
            code,
            text,
        })
    }
}
