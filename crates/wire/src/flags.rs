//! The status and fault bit sets a joint server reports in [`JointState`](crate::JointState).

use core::fmt;
use core::ops::{BitAnd, BitOr, BitOrAssign};

macro_rules! bit_set {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$flag_meta:meta])* $flag:ident = $bit:literal, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
        pub struct $name(u32);

        impl $name {
            $( $(#[$flag_meta])* pub const $flag: Self = Self(1 << $bit); )*

            /// Every bit this version defines; the others must be zero on the wire.
            pub const ALL: Self = Self(0 $(| (1 << $bit))*);

            const NAMES: &[(&'static str, Self)] = &[$((stringify!($flag), Self::$flag)),*];

            /// No bit set.
            pub const fn empty() -> Self {
                Self(0)
            }

            /// The bits as they go on the wire.
            pub const fn bits(self) -> u32 {
                self.0
            }

            /// The set with these bits, or `None` if any bit is undefined.
            pub const fn from_bits(bits: u32) -> Option<Self> {
                if bits & !Self::ALL.0 == 0 { Some(Self(bits)) } else { None }
            }

            /// Whether no bit is set.
            pub const fn is_empty(self) -> bool {
                self.0 == 0
            }

            /// Whether every bit of `other` is set.
            pub const fn contains(self, other: Self) -> bool {
                self.0 & other.0 == other.0
            }

            /// Whether any bit of `other` is set.
            pub const fn intersects(self, other: Self) -> bool {
                self.0 & other.0 != 0
            }

            /// Sets the bits of `other`.
            pub fn insert(&mut self, other: Self) {
                self.0 |= other.0;
            }

            /// Clears the bits of `other`.
            pub fn remove(&mut self, other: Self) {
                self.0 &= !other.0;
            }

            /// Sets or clears the bits of `other`.
            pub fn set(&mut self, other: Self, on: bool) {
                if on { self.insert(other) } else { self.remove(other) }
            }
        }

        impl BitOr for $name {
            type Output = Self;
            fn bitor(self, other: Self) -> Self {
                Self(self.0 | other.0)
            }
        }

        impl BitOrAssign for $name {
            fn bitor_assign(&mut self, other: Self) {
                self.0 |= other.0;
            }
        }

        impl BitAnd for $name {
            type Output = Self;
            fn bitand(self, other: Self) -> Self {
                Self(self.0 & other.0)
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(concat!(stringify!($name), "("))?;
                let mut first = true;
                for (name, flag) in Self::NAMES {
                    if self.contains(*flag) {
                        if !first {
                            f.write_str(" | ")?;
                        }
                        f.write_str(name)?;
                        first = false;
                    }
                }
                f.write_str(")")
            }
        }
    };
}

bit_set! {
    /// What a joint server is doing now; recomputed for every [`JointState`](crate::JointState).
    StatusFlags {
        /// No target arrived within the hold timeout (~30 ms), or none yet, or faulted:
        /// decelerating to, or holding, the current position.
        HOLDING = 0,
        /// The last expected target is missing: the server extrapolates from the previous ones.
        EXTRAPOLATING = 1,
        /// A target since the previous report was beyond a position or velocity limit and was
        /// clamped.
        LIMIT_CLAMPED = 2,
        /// A joint torque reached its limit since the previous report.
        TORQUE_SATURATED = 3,
        /// An external push (`Control` `Push`) is being applied.
        PUSH_ACTIVE = 4,
        /// No target has been received since start or since a WATCHDOG fault was reset.
        AWAITING_TARGET = 5,
    }
}

bit_set! {
    /// Latched faults: once set, a bit stays set until a `ResetFault` command clears it.
    FaultFlags {
        /// No target for the fault timeout (~500 ms): the watchdog stopped following targets.
        WATCHDOG = 0,
        /// A joint hit a hard stop at or above the server's fault speed (slower contacts are
        /// only counted).
        HARD_STOP = 1,
        /// The server lost more time than it may integrate after a pause, so its simulated time
        /// slipped behind the wall clock.
        CLOCK_SLIP = 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip_and_undefined_bits_are_refused() {
        let s = StatusFlags::HOLDING | StatusFlags::LIMIT_CLAMPED;
        assert_eq!(s.bits(), 0b101);
        assert_eq!(StatusFlags::from_bits(0b101), Some(s));
        assert_eq!(StatusFlags::ALL.bits(), 0b11_1111);
        assert_eq!(StatusFlags::from_bits(1 << 6), None);
        assert_eq!(FaultFlags::ALL.bits(), 0b111);
        assert_eq!(FaultFlags::from_bits(1 << 31), None);
    }

    #[test]
    fn set_operations() {
        let mut f = FaultFlags::empty();
        assert!(f.is_empty());
        f.insert(FaultFlags::WATCHDOG);
        f.set(FaultFlags::CLOCK_SLIP, true);
        assert!(f.contains(FaultFlags::WATCHDOG | FaultFlags::CLOCK_SLIP));
        assert!(!f.contains(FaultFlags::HARD_STOP));
        assert!(f.intersects(FaultFlags::HARD_STOP | FaultFlags::WATCHDOG));
        f.set(FaultFlags::WATCHDOG, false);
        assert_eq!(f & FaultFlags::WATCHDOG, FaultFlags::empty());
        assert_eq!(format!("{f:?}"), "FaultFlags(CLOCK_SLIP)");
        assert_eq!(
            format!("{:?}", StatusFlags::HOLDING | StatusFlags::PUSH_ACTIVE),
            "StatusFlags(HOLDING | PUSH_ACTIVE)"
        );
    }
}
