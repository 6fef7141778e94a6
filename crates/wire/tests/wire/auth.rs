//! Signed control datagrams: who may command, and what a receiver with a key accepts.

use hmac::{Hmac, Mac};
use rhythm_wire::{Control, CounterGuard, DecodeError, Kind, MAX_DATAGRAM, StaleCounter};
use sha2::Sha256;

use crate::fixtures;

fn signed(control: Control) -> Vec<u8> {
    fixtures::encode(&control.into(), Some(&fixtures::key()))
}

#[test]
fn the_tag_is_hmac_sha256_of_header_and_payload() {
    let bytes = signed(fixtures::control_save());
    let secret: Vec<u8> = (0..32).collect();
    let mut mac = Hmac::<Sha256>::new_from_slice(&secret).unwrap();
    mac.update(&bytes[..Control::LEN]);
    assert_eq!(bytes[Control::LEN..], mac.finalize().into_bytes()[..]);
}

#[test]
fn a_key_requires_a_valid_signature() {
    let key = fixtures::key();
    let control = fixtures::control_save();
    let unsigned = fixtures::encode(&control.into(), None);
    assert_eq!(Control::decode(&signed(control), Some(&key)), Ok(control));
    assert_eq!(
        Control::decode(&unsigned, Some(&key)),
        Err(DecodeError::MissingTag)
    );
    assert_eq!(
        Control::decode(&signed(control), Some(&fixtures::other_key())),
        Err(DecodeError::BadTag)
    );
}

#[test]
fn no_key_accepts_both_and_ignores_the_tag() {
    let control = fixtures::control_save();
    let mut bytes = signed(control);
    *bytes.last_mut().unwrap() ^= 0xff;
    assert_eq!(Control::decode(&bytes, None), Ok(control));
    assert_eq!(
        Control::decode(&bytes, Some(&fixtures::key())),
        Err(DecodeError::BadTag)
    );
}

#[test]
fn any_changed_bit_fails_verification() {
    let key = fixtures::key();
    let original = signed(fixtures::control_modulate());
    for at in 0..original.len() {
        for bit in 0..8 {
            let mut bytes = original.clone();
            bytes[at] ^= 1 << bit;
            let result = Control::decode(&bytes, Some(&key));
            assert!(result.is_err(), "byte {at} bit {bit} accepted");
            // Past the header's framing fields, only the signature can object.
            if at >= 12 {
                assert_eq!(result, Err(DecodeError::BadTag), "byte {at} bit {bit}");
            }
        }
    }
}

#[test]
fn the_signature_is_checked_before_the_values() {
    let key = fixtures::key();
    let mut bytes = signed(fixtures::control_set_mode());
    bytes[14] = 9; // an undefined mode
    assert_eq!(
        Control::decode(&bytes, Some(&key)),
        Err(DecodeError::BadTag)
    );
    assert!(matches!(
        Control::decode(&bytes, None),
        Err(DecodeError::Invalid {
            kind: Kind::Control,
            ..
        })
    ));
}

#[test]
fn a_receiver_drops_replayed_counters() {
    let key = fixtures::key();
    let mut guard = CounterGuard::new();
    let sender = std::net::SocketAddr::from(([127, 0, 0, 1], 5000));
    let now = 1_700_000_000_000_000;
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut accepted = Vec::new();
    for counter in [10, 11, 11, 9, 12] {
        let control = Control {
            counter,
            ..fixtures::control_set_mode()
        };
        let n = control.encode(&mut buf, Some(&key)).unwrap();
        let received = Control::decode(&buf[..n], Some(&key)).unwrap();
        match guard.accept(sender, received.counter, now) {
            Ok(()) => accepted.push(counter),
            Err(StaleCounter::NotGreater { counter: c, last }) => assert!(c <= last),
            Err(e) => panic!("{e}"),
        }
    }
    assert_eq!(accepted, [10, 11, 12]);
}
