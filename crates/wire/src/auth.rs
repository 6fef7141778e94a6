//! The shared secret that signs and verifies control datagrams with HMAC-SHA256.
//!
//! The tag covers the header and the payload, so the signed flag, the kind, the counter and the
//! command are all authenticated; it is compared in constant time.

use core::fmt;

use hmac::{Hmac, Mac};
use sha2::Sha256;

use crate::TAG_LEN;

type HmacSha256 = Hmac<Sha256>;

/// A control key: the secret shared by `rhythm ctl` and the receivers it commands.
///
/// The keyed HMAC state is computed once here and cloned per datagram, so signing and verifying
/// allocate nothing. `Debug` does not show the secret.
#[derive(Clone)]
pub struct ControlKey {
    mac: HmacSha256,
}

/// Why a secret was refused as a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// Shorter than [`ControlKey::MIN_LEN`] bytes.
    #[error("control key is {len} bytes long; it needs at least {min}")]
    TooShort {
        /// Bytes given.
        len: usize,
        /// [`ControlKey::MIN_LEN`].
        min: usize,
    },
    /// Longer than [`ControlKey::MAX_LEN`] bytes.
    #[error("control key is {len} bytes long; at most {max} are accepted")]
    TooLong {
        /// Bytes given.
        len: usize,
        /// [`ControlKey::MAX_LEN`].
        max: usize,
    },
    /// A hex key with a character that is not a hex digit, or an odd number of digits.
    #[error("control key is not hex: bad digit or odd length at character {offset}")]
    InvalidHex {
        /// Offset of the offending character (the length, for an odd number of digits).
        offset: usize,
    },
}

impl ControlKey {
    /// The shortest secret accepted, in bytes; 32 random bytes are recommended.
    pub const MIN_LEN: usize = 16;

    /// The longest secret accepted, in bytes.
    pub const MAX_LEN: usize = 256;

    /// A key from raw secret bytes.
    pub fn new(secret: &[u8]) -> Result<Self, KeyError> {
        if secret.len() < Self::MIN_LEN {
            return Err(KeyError::TooShort {
                len: secret.len(),
                min: Self::MIN_LEN,
            });
        }
        if secret.len() > Self::MAX_LEN {
            return Err(KeyError::TooLong {
                len: secret.len(),
                max: Self::MAX_LEN,
            });
        }
        // HMAC takes a key of any length, so this cannot fail; map it anyway rather than panic.
        HmacSha256::new_from_slice(secret)
            .map(|mac| Self { mac })
            .map_err(|_| KeyError::TooShort {
                len: secret.len(),
                min: Self::MIN_LEN,
            })
    }

    /// A key from a hex string (as in a configuration file), surrounding whitespace ignored.
    pub fn from_hex(hex: &str) -> Result<Self, KeyError> {
        let hex = hex.trim().as_bytes();
        if hex.len() % 2 == 1 {
            return Err(KeyError::InvalidHex { offset: hex.len() });
        }
        let mut secret = [0u8; Self::MAX_LEN];
        let Some(out) = secret.get_mut(..hex.len() / 2) else {
            return Err(KeyError::TooLong {
                len: hex.len() / 2,
                max: Self::MAX_LEN,
            });
        };
        for (i, (byte, pair)) in out.iter_mut().zip(hex.chunks_exact(2)).enumerate() {
            let digit = |j: usize| {
                char::from(pair[j])
                    .to_digit(16)
                    .ok_or(KeyError::InvalidHex { offset: 2 * i + j })
            };
            // Two hex digits make one byte.
            *byte = (digit(0)? * 16 + digit(1)?) as u8;
        }
        Self::new(out)
    }

    /// The tag of `signed` (a datagram's header and payload).
    pub(crate) fn tag(&self, signed: &[u8]) -> [u8; TAG_LEN] {
        let mut mac = self.mac.clone();
        mac.update(signed);
        mac.finalize().into_bytes().into()
    }

    /// Whether `tag` is the tag of `signed`, compared in constant time.
    pub(crate) fn verify(&self, signed: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.mac.clone();
        mac.update(signed);
        mac.verify_slice(tag).is_ok()
    }
}

impl fmt::Debug for ControlKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ControlKey(<secret>)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc4231_test_case_6() {
        // RFC 4231 test case 6: a 131-byte key, "Test Using Larger Than Block-Size Key - Hash Key
        // First".
        let key = ControlKey::new(&[0xaa; 131]).unwrap();
        let tag = key.tag(b"Test Using Larger Than Block-Size Key - Hash Key First");
        let expected = "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54";
        assert_eq!(to_hex(&tag), expected);
        assert!(key.verify(
            b"Test Using Larger Than Block-Size Key - Hash Key First",
            &tag
        ));
        assert!(!key.verify(
            b"Test Using Larger Than Block-Size Key - Hash Key Firsu",
            &tag
        ));
        assert!(!key.verify(
            b"Test Using Larger Than Block-Size Key - Hash Key First",
            &tag[..31]
        ));
    }

    #[test]
    fn hex_keys() {
        let hex = "00112233445566778899aabbccddeeff";
        let a = ControlKey::from_hex(&format!("  {hex}\n")).unwrap();
        let b = ControlKey::new(&[
            0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88, 0x99, 0xaa, 0xbb, 0xcc, 0xdd,
            0xee, 0xff,
        ])
        .unwrap();
        assert_eq!(a.tag(b"x"), b.tag(b"x"));
        assert_eq!(
            ControlKey::from_hex("0011").unwrap_err(),
            KeyError::TooShort { len: 2, min: 16 }
        );
        assert_eq!(
            ControlKey::from_hex("001").unwrap_err(),
            KeyError::InvalidHex { offset: 3 }
        );
        assert_eq!(
            ControlKey::from_hex("00x1").unwrap_err(),
            KeyError::InvalidHex { offset: 2 }
        );
        assert_eq!(
            ControlKey::from_hex(&"ab".repeat(257)).unwrap_err(),
            KeyError::TooLong { len: 257, max: 256 }
        );
        assert!(ControlKey::from_hex(&"ab".repeat(256)).is_ok());
        assert_eq!(format!("{a:?}"), "ControlKey(<secret>)");
    }

    fn to_hex(bytes: &[u8]) -> String {
        bytes.iter().map(|b| format!("{b:02x}")).collect()
    }
}
