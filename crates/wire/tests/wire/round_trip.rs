//! Every kind decodes to the value it was encoded from, through its own type and through
//! `Datagram`; encoding refuses small buffers and invalid values.

use rhythm_wire::{
    Control, Datagram, EncodeError, Field, InputSample, JointState, JointTargets, Kind,
    MAX_DATAGRAM, Message, Reply, ValueError, peek_kind,
};

use crate::fixtures;

fn round_trip<M: Message + PartialEq + std::fmt::Debug>(msg: M) {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = msg.encode(&mut buf).unwrap();
    assert_eq!(len, M::LEN);
    assert_eq!(M::decode(&buf[..len]).unwrap(), msg);
    assert_eq!(peek_kind(&buf[..len]), Ok(M::KIND));
}

#[test]
fn each_message_type() {
    round_trip(fixtures::input_sample());
    round_trip(InputSample::new(9, u64::MAX, u64::MAX, &[]).unwrap());
    round_trip(fixtures::joint_targets());
    round_trip(JointTargets {
        velocities: None,
        ..fixtures::joint_targets()
    });
    round_trip(fixtures::joint_state());
    round_trip(fixtures::reply());
    round_trip(Reply {
        text: "é".repeat(700).parse().unwrap(),
        ..fixtures::reply()
    });
}

#[test]
fn every_datagram_through_datagram_decode() {
    for (datagram, key) in fixtures::datagrams() {
        let bytes = fixtures::encode(&datagram, key.as_ref());
        assert_eq!(Datagram::decode(&bytes, key.as_ref()), Ok(datagram));
        assert_eq!(
            Datagram::decode(&bytes, None),
            Ok(datagram),
            "no key: tag unchecked"
        );
        assert_eq!(peek_kind(&bytes), Ok(datagram.kind()));
    }
}

#[test]
fn every_command_round_trips_signed_and_unsigned() {
    let key = fixtures::key();
    for command in fixtures::commands() {
        let control = Control {
            counter: 42,
            command,
        };
        let mut buf = [0u8; MAX_DATAGRAM];
        let n = control.encode(&mut buf, None).unwrap();
        assert_eq!(n, Control::LEN);
        assert_eq!(Control::decode(&buf[..n], None), Ok(control));
        let n = control.encode(&mut buf, Some(&key)).unwrap();
        assert_eq!(n, Control::SIGNED_LEN);
        assert_eq!(Control::decode(&buf[..n], Some(&key)), Ok(control));
    }
}

#[test]
fn kinds_are_told_apart() {
    let bytes = fixtures::encode(&fixtures::joint_state().into(), None);
    assert_eq!(
        Datagram::decode(&bytes, None).unwrap().kind(),
        Kind::JointState
    );
    assert_eq!(Kind::JointState.to_string(), "JointState");
}

#[test]
fn encoding_needs_a_large_enough_buffer() {
    let mut small = [0u8; 159];
    assert_eq!(
        fixtures::joint_targets().encode(&mut small),
        Err(EncodeError::BufferTooSmall {
            needed: 160,
            available: 159
        })
    );
    let mut exact = [0u8; 160];
    assert_eq!(fixtures::joint_targets().encode(&mut exact), Ok(160));
    let mut signed = [0u8; 157];
    assert_eq!(
        fixtures::control_save().encode(&mut signed, Some(&fixtures::key())),
        Err(EncodeError::BufferTooSmall {
            needed: 158,
            available: 157
        })
    );
}

#[test]
fn encoding_refuses_invalid_values() {
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut t = fixtures::joint_targets();
    t.positions[2] = f64::NAN;
    assert_eq!(
        t.encode(&mut buf),
        Err(EncodeError::Invalid {
            kind: Kind::JointTargets,
            source: ValueError::NonFinite {
                field: Field {
                    name: "positions",
                    index: Some(2)
                }
            }
        })
    );
    let mut s: JointState = fixtures::joint_state();
    s.torques[7] = f64::INFINITY;
    let error = s.encode(&mut buf).unwrap_err();
    assert_eq!(
        error.to_string(),
        "cannot send this JointState: torques[7] is not finite"
    );
    assert!(
        buf.iter().all(|&b| b == 0),
        "nothing is written when a value is invalid"
    );
}
