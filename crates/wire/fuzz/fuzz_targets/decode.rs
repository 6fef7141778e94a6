//! Fuzzes `Datagram::decode` with and without a key: it must never panic, and whatever it
//! accepts must re-encode to exactly the bytes it was given.

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rhythm_wire::{ControlKey, Datagram, MAX_DATAGRAM, TAG_LEN};

fn key() -> &'static ControlKey {
    static KEY: OnceLock<ControlKey> = OnceLock::new();
    KEY.get_or_init(|| ControlKey::new(&[0x42; 32]).expect("a 32-byte key is valid"))
}

fuzz_target!(|data: &[u8]| {
    for receiver_key in [None, Some(key())] {
        let Ok(datagram) = Datagram::decode(data, receiver_key) else {
            continue;
        };
        let signed = data.len() == datagram.kind().datagram_len() + TAG_LEN;
        let mut buf = [0u8; MAX_DATAGRAM];
        let len = datagram
            .encode(&mut buf, signed.then(key))
            .expect("a decoded datagram encodes");
        assert_eq!(len, data.len());
        // Without a receiver key the tag was not checked, so only the signed part must match.
        let checked = if signed && receiver_key.is_none() {
            len - TAG_LEN
        } else {
            len
        };
        assert_eq!(
            buf[..checked],
            data[..checked],
            "{datagram:?} is not canonical"
        );
    }
});
