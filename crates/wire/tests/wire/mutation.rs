//! Exhaustive single-byte damage to every fixture: never a panic, and whatever still decodes
//! re-encodes to exactly the damaged bytes (so it passed every check the encoder makes).

use rhythm_wire::{ControlKey, Datagram, MAX_DATAGRAM};

use crate::fixtures;

/// Decodes `bytes` and, when that succeeds, checks that the value re-encodes to them.
pub fn decode_is_canonical(bytes: &[u8], key: Option<&ControlKey>) -> Option<Datagram> {
    let datagram = Datagram::decode(bytes, key).ok()?;
    let mut buf = [0u8; MAX_DATAGRAM];
    // A signed datagram re-encodes with its tag when we hold the key it was signed with.
    let signed = bytes.len() == datagram.kind().datagram_len() + rhythm_wire::TAG_LEN;
    let example_key = signed.then(fixtures::key);
    let n = datagram
        .encode(&mut buf, example_key.as_ref())
        .expect("a decoded value encodes");
    if signed && key.is_none() {
        // Without a key the tag was not checked, so only the signed part must match.
        assert_eq!(
            buf[..n - rhythm_wire::TAG_LEN],
            bytes[..n - rhythm_wire::TAG_LEN]
        );
    } else {
        assert_eq!(&buf[..n], bytes, "{datagram:?} is not canonical");
    }
    Some(datagram)
}

#[test]
fn every_bit_flip_and_extreme_byte() {
    let mut survivors = 0usize;
    for (datagram, key) in fixtures::datagrams() {
        let original = fixtures::encode(&datagram, key.as_ref());
        for at in 0..original.len() {
            let flips = (0..8).map(|bit| original[at] ^ (1 << bit));
            for value in flips.chain([0x00, 0xff, 0x7f, 0x80]) {
                let mut bytes = original.clone();
                bytes[at] = value;
                for key in [None, key.as_ref()] {
                    if decode_is_canonical(&bytes, key).is_some() && bytes != original {
                        survivors += 1;
                    }
                }
            }
        }
    }
    // Plenty of damage is undetectable (a changed position is still a finite position); the
    // count proves the loop exercised the success path too.
    assert!(
        survivors > 1000,
        "only {survivors} damaged datagrams decoded"
    );
}

#[test]
fn every_truncation_and_extension() {
    for (datagram, key) in fixtures::datagrams() {
        let original = fixtures::encode(&datagram, key.as_ref());
        for len in 0..original.len() {
            assert!(
                Datagram::decode(&original[..len], key.as_ref()).is_err(),
                "{len}"
            );
        }
        for extra in [1, 7, 32, 33] {
            let mut longer = original.clone();
            longer.resize(original.len() + extra, 0);
            assert!(Datagram::decode(&longer, key.as_ref()).is_err(), "+{extra}");
        }
    }
}
