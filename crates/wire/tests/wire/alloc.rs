//! Encoding and decoding allocate nothing, counted by a global allocator (this test binary's).

use rhythm_wire::{Control, Datagram, InputSample, JointTargets, MAX_DATAGRAM, Message};

use crate::fixtures;
use rhythm_testkit::alloc::{Counting, allocations_in, assert_counting};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn the_counter_sees_allocations() {
    assert_counting();
}

#[test]
fn encode_and_decode_allocate_nothing() {
    let prepared: Vec<_> = fixtures::datagrams()
        .into_iter()
        .map(|(d, key)| {
            let bytes = fixtures::encode(&d, key.as_ref());
            (d, key, bytes)
        })
        .collect();
    let sample = fixtures::input_sample();
    let targets = fixtures::joint_targets();
    let unsigned = fixtures::encode(&fixtures::control_save().into(), None);
    let key = fixtures::key();
    let mut buf = [0u8; MAX_DATAGRAM];
    let ((), n) = allocations_in(|| {
        for (datagram, key, bytes) in &prepared {
            let len = datagram.encode(&mut buf, key.as_ref()).unwrap();
            assert_eq!(
                Datagram::decode(&buf[..len], key.as_ref()).as_ref(),
                Ok(datagram)
            );
            // Rejections too: a flood of bad datagrams must not touch the heap either.
            assert!(Datagram::decode(&bytes[..len - 1], key.as_ref()).is_err());
            let mut bad = [0u8; MAX_DATAGRAM];
            bad[..len].copy_from_slice(bytes);
            bad[len - 1] ^= 0x55;
            let _ = std::hint::black_box(Datagram::decode(&bad[..len], key.as_ref()));
        }
        let len = sample.encode(&mut buf).unwrap();
        assert!(InputSample::decode(&buf[..len]).is_ok());
        let len = targets.encode(&mut buf).unwrap();
        assert!(JointTargets::decode(&buf[..len]).is_ok());
        assert!(Control::decode(&unsigned, Some(&key)).is_err());
    });
    assert_eq!(n, 0, "encoding or decoding allocated {n} times");
}
