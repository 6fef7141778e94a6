//! The kinds of datagram: each kind's header code, payload length and allowed flags.

use core::fmt;

use crate::{HEADER_LEN, MAX_DATAGRAM, TAG_LEN};

/// Header flag: a [`TAG_LEN`]-byte HMAC-SHA256 tag follows the payload. Only control datagrams
/// may carry it.
pub(crate) const FLAG_SIGNED: u16 = 0x0001;

/// The kind of a datagram, as the header's kind code says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// [`InputSample`](crate::InputSample), code 1.
    InputSample,
    /// [`JointTargets`](crate::JointTargets), code 2.
    JointTargets,
    /// [`JointState`](crate::JointState), code 3.
    JointState,
    /// [`Control`](crate::Control), code 4.
    Control,
    /// [`Reply`](crate::Reply), code 5.
    Reply,
}

impl Kind {
    /// Every kind, in code order.
    pub const ALL: [Kind; 5] = [
        Kind::InputSample,
        Kind::JointTargets,
        Kind::JointState,
        Kind::Control,
        Kind::Reply,
    ];

    /// The code in the header's kind field.
    pub const fn code(self) -> u16 {
        match self {
            Kind::InputSample => 1,
            Kind::JointTargets => 2,
            Kind::JointState => 3,
            Kind::Control => 4,
            Kind::Reply => 5,
        }
    }

    /// The kind with this code, if this version defines one.
    pub const fn from_code(code: u16) -> Option<Kind> {
        match code {
            1 => Some(Kind::InputSample),
            2 => Some(Kind::JointTargets),
            3 => Some(Kind::JointState),
            4 => Some(Kind::Control),
            5 => Some(Kind::Reply),
            _ => None,
        }
    }

    /// Size of this kind's payload in bytes.
    pub const fn payload_len(self) -> usize {
        match self {
            Kind::InputSample => 84,
            Kind::JointTargets => 148,
            Kind::JointState => 224,
            Kind::Control => 114,
            Kind::Reply => 1412,
        }
    }

    /// Size of an unsigned datagram of this kind: header and payload.
    pub const fn datagram_len(self) -> usize {
        HEADER_LEN + self.payload_len()
    }

    /// The name `docs/PROTOCOL.md` uses.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::InputSample => "InputSample",
            Kind::JointTargets => "JointTargets",
            Kind::JointState => "JointState",
            Kind::Control => "Control",
            Kind::Reply => "Reply",
        }
    }

    pub(crate) const fn allowed_flags(self) -> u16 {
        match self {
            Kind::Control => FLAG_SIGNED,
            _ => 0,
        }
    }
}

// Every datagram, signed or not, fits MAX_DATAGRAM, so `payload_len` fits its u16 field.
const _: () = {
    let mut i = 0;
    while i < Kind::ALL.len() {
        assert!(Kind::ALL[i].datagram_len() + TAG_LEN <= MAX_DATAGRAM);
        i += 1;
    }
};

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
