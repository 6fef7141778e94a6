//! Turning messages into datagrams and back: the [`Message`] trait, [`Control`]'s signed
//! variants, and [`Datagram`] for receivers that take several kinds on one socket.

use crate::TAG_LEN;
use crate::auth::ControlKey;
use crate::codec::{self, RawControl, RawInputSample, RawJointState, RawJointTargets, RawReply};
use crate::control::Control;
use crate::error::{DecodeError, EncodeError, ValueError};
use crate::frame::{self, peek_kind};
use crate::input::InputSample;
use crate::joints::{JointState, JointTargets};
use crate::kind::{FLAG_SIGNED, Kind};
use crate::reply::Reply;

mod sealed {
    pub trait Sealed {}
}

/// A message that travels unsigned: encoding and decoding need nothing but the bytes.
///
/// [`Control`] is deliberately not a `Message`: decoding one needs a decision about
/// authentication, so it has its own [`Control::encode`] and [`Control::decode`].
pub trait Message: Sized + sealed::Sealed {
    /// The header's kind.
    const KIND: Kind;

    /// The datagram's size in bytes, always.
    const LEN: usize;

    /// Checks every value, then writes the datagram at the start of `buf` and returns its
    /// length, [`Self::LEN`]. Allocates nothing.
    fn encode(&self, buf: &mut [u8]) -> Result<usize, EncodeError>;

    /// Checks and decodes exactly one datagram of this kind. Never panics, never allocates.
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError>;
}

/// How one public type maps to its raw payload.
trait Layout: Sized {
    const KIND: Kind;
    type Raw: bincode::Encode + bincode::Decode<()>;
    fn check(&self) -> Result<(), ValueError>;
    fn to_raw(&self) -> Self::Raw;
    /// Builds and fully checks a value from its payload.
    fn from_raw(raw: &Self::Raw) -> Result<Self, ValueError>;
}

impl Layout for InputSample {
    const KIND: Kind = Kind::InputSample;
    type Raw = RawInputSample;
    fn check(&self) -> Result<(), ValueError> {
        self.validate()
    }
    fn to_raw(&self) -> RawInputSample {
        InputSample::to_raw(*self)
    }
    fn from_raw(raw: &RawInputSample) -> Result<Self, ValueError> {
        let sample = InputSample::from_raw(*raw);
        sample.validate()?;
        Ok(sample)
    }
}

impl Layout for JointTargets {
    const KIND: Kind = Kind::JointTargets;
    type Raw = RawJointTargets;
    fn check(&self) -> Result<(), ValueError> {
        self.validate()
    }
    fn to_raw(&self) -> RawJointTargets {
        JointTargets::to_raw(*self)
    }
    fn from_raw(raw: &RawJointTargets) -> Result<Self, ValueError> {
        let targets = JointTargets::from_raw(*raw)?;
        targets.validate()?;
        Ok(targets)
    }
}

impl Layout for JointState {
    const KIND: Kind = Kind::JointState;
    type Raw = RawJointState;
    fn check(&self) -> Result<(), ValueError> {
        self.validate()
    }
    fn to_raw(&self) -> RawJointState {
        JointState::to_raw(*self)
    }
    fn from_raw(raw: &RawJointState) -> Result<Self, ValueError> {
        let state = JointState::from_raw(*raw)?;
        state.validate()?;
        Ok(state)
    }
}

impl Layout for Reply {
    const KIND: Kind = Kind::Reply;
    type Raw = RawReply;
    fn check(&self) -> Result<(), ValueError> {
        Ok(())
    }
    fn to_raw(&self) -> RawReply {
        Reply::to_raw(*self)
    }
    fn from_raw(raw: &RawReply) -> Result<Self, ValueError> {
        Reply::from_raw(raw)
    }
}

impl Layout for Control {
    const KIND: Kind = Kind::Control;
    type Raw = RawControl;
    fn check(&self) -> Result<(), ValueError> {
        self.validate()
    }
    fn to_raw(&self) -> RawControl {
        Control::to_raw(*self)
    }
    fn from_raw(raw: &RawControl) -> Result<Self, ValueError> {
        Control::from_raw(raw)
    }
}

fn encode_frame<T: Layout>(
    msg: &T,
    flags: u16,
    extra: usize,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    msg.check().map_err(|source| EncodeError::Invalid {
        kind: T::KIND,
        source,
    })?;
    frame::write_frame(T::KIND, flags, &msg.to_raw(), extra, buf)
}

fn decode_payload<T: Layout>(payload: &[u8]) -> Result<T, DecodeError> {
    let raw = codec::decode::<T::Raw>(payload).map_err(|_| DecodeError::Codec)?;
    T::from_raw(&raw).map_err(|source| DecodeError::Invalid {
        kind: T::KIND,
        source,
    })
}

macro_rules! message {
    ($($ty:ty),*) => {$(
        impl sealed::Sealed for $ty {}

        impl Message for $ty {
            const KIND: Kind = <$ty as Layout>::KIND;
            const LEN: usize = <$ty as Layout>::KIND.datagram_len();

            fn encode(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
                encode_frame(self, 0, 0, buf)
            }

            fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
                let frame = frame::read_frame(bytes, <Self as Message>::KIND)?;
                decode_payload(frame.payload)
            }
        }
    )*};
}

message!(InputSample, JointTargets, JointState, Reply);

impl Control {
    /// The size of an unsigned control datagram.
    pub const LEN: usize = Kind::Control.datagram_len();

    /// The size of a signed control datagram.
    pub const SIGNED_LEN: usize = Self::LEN + TAG_LEN;

    /// Checks the command, then writes the datagram at the start of `buf`, signed if a key is
    /// given, and returns its length ([`Self::LEN`] or [`Self::SIGNED_LEN`]). Allocates nothing.
    pub fn encode(&self, buf: &mut [u8], key: Option<&ControlKey>) -> Result<usize, EncodeError> {
        let Some(key) = key else {
            return encode_frame(self, 0, 0, buf);
        };
        let len = encode_frame(self, FLAG_SIGNED, TAG_LEN, buf)?;
        let (signed, rest) = buf.split_at_mut(len);
        rest[..TAG_LEN].copy_from_slice(&key.tag(signed));
        Ok(len + TAG_LEN)
    }

    /// Checks and decodes one control datagram.
    ///
    /// With a key, only a datagram signed with that key is accepted ([`DecodeError::MissingTag`],
    /// [`DecodeError::BadTag`]), and the tag is checked before any value. Without a key,
    /// authentication is off: unsigned and signed datagrams are both accepted and a tag is not
    /// checked. Replay protection is the receiver's: see [`CounterGuard`](crate::CounterGuard).
    pub fn decode(bytes: &[u8], key: Option<&ControlKey>) -> Result<Self, DecodeError> {
        let frame = frame::read_frame(bytes, Kind::Control)?;
        match (key, frame.tag) {
            (Some(key), Some(tag)) if !key.verify(frame.signed, tag) => {
                return Err(DecodeError::BadTag);
            }
            (Some(_), None) => return Err(DecodeError::MissingTag),
            _ => {}
        }
        decode_payload(frame.payload)
    }
}

/// A datagram of any kind, for a receiver that takes several kinds on one socket.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "boxing the 1.4 kB Reply would allocate per datagram; a receive loop keeps this on its stack"
)]
pub enum Datagram {
    /// An [`InputSample`].
    InputSample(InputSample),
    /// A [`JointTargets`].
    JointTargets(JointTargets),
    /// A [`JointState`].
    JointState(JointState),
    /// A [`Control`].
    Control(Control),
    /// A [`Reply`].
    Reply(Reply),
}

impl Datagram {
    /// Checks and decodes one datagram of any kind; `key` is as for [`Control::decode`] and
    /// only matters for control datagrams.
    pub fn decode(bytes: &[u8], key: Option<&ControlKey>) -> Result<Self, DecodeError> {
        Ok(match peek_kind(bytes)? {
            Kind::InputSample => Self::InputSample(InputSample::decode(bytes)?),
            Kind::JointTargets => Self::JointTargets(JointTargets::decode(bytes)?),
            Kind::JointState => Self::JointState(JointState::decode(bytes)?),
            Kind::Control => Self::Control(Control::decode(bytes, key)?),
            Kind::Reply => Self::Reply(Reply::decode(bytes)?),
        })
    }

    /// Encodes the datagram into `buf`; `key` signs a control datagram and is ignored for the
    /// other kinds, which are never signed.
    pub fn encode(&self, buf: &mut [u8], key: Option<&ControlKey>) -> Result<usize, EncodeError> {
        match self {
            Self::InputSample(m) => m.encode(buf),
            Self::JointTargets(m) => m.encode(buf),
            Self::JointState(m) => m.encode(buf),
            Self::Control(m) => m.encode(buf, key),
            Self::Reply(m) => m.encode(buf),
        }
    }

    /// The kind of datagram.
    pub const fn kind(&self) -> Kind {
        match self {
            Self::InputSample(_) => Kind::InputSample,
            Self::JointTargets(_) => Kind::JointTargets,
            Self::JointState(_) => Kind::JointState,
            Self::Control(_) => Kind::Control,
            Self::Reply(_) => Kind::Reply,
        }
    }
}

macro_rules! from_message {
    ($($variant:ident),*) => {$(
        impl From<$variant> for Datagram {
            fn from(m: $variant) -> Self {
                Self::$variant(m)
            }
        }
    )*};
}

from_message!(InputSample, JointTargets, JointState, Control, Reply);
