//! Every rejection path, reached by editing the bytes of a valid datagram.

use rhythm_wire::{
    Control, Datagram, DecodeError, ErrorCategory, Field, InputSample, JointState, JointTargets,
    Kind, Message, Reply, TextError, ValueError, peek_kind,
};

use crate::fixtures;

fn patch(bytes: &[u8], at: usize, with: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + with.len()].copy_from_slice(with);
    b
}

fn invalid(kind: Kind, source: ValueError) -> DecodeError {
    DecodeError::Invalid { kind, source }
}

const fn field(name: &'static str) -> Field {
    Field { name, index: None }
}

const fn element(name: &'static str, index: u8) -> Field {
    Field {
        name,
        index: Some(index),
    }
}

fn sample() -> Vec<u8> {
    fixtures::encode(&fixtures::input_sample().into(), None)
}

#[test]
fn framing() {
    let s = sample();
    let cases: Vec<(Vec<u8>, DecodeError)> = vec![
        (
            vec![],
            DecodeError::Truncated {
                expected: 12,
                found: 0,
            },
        ),
        (
            b"RHY".to_vec(),
            DecodeError::Truncated {
                expected: 12,
                found: 3,
            },
        ),
        (
            s[..11].to_vec(),
            DecodeError::Truncated {
                expected: 12,
                found: 11,
            },
        ),
        (
            s[..12].to_vec(),
            DecodeError::Truncated {
                expected: 96,
                found: 12,
            },
        ),
        (
            s[..95].to_vec(),
            DecodeError::Truncated {
                expected: 96,
                found: 95,
            },
        ),
        (
            [&s[..], &[0]].concat(),
            DecodeError::Oversized {
                expected: 96,
                found: 97,
            },
        ),
        (
            patch(&s, 0, b"RHYX"),
            DecodeError::BadMagic { found: *b"RHYX" },
        ),
        (
            b"GET / HTTP/1.1".to_vec(),
            DecodeError::BadMagic { found: *b"GET " },
        ),
        (
            patch(&s, 6, &0u16.to_le_bytes()),
            DecodeError::UnknownKind { code: 0 },
        ),
        (
            patch(&s, 6, &6u16.to_le_bytes()),
            DecodeError::UnknownKind { code: 6 },
        ),
        (
            patch(&s, 8, &1u16.to_le_bytes()),
            DecodeError::BadFlags {
                kind: Kind::InputSample,
                flags: 1,
            },
        ),
        (
            patch(&s, 10, &85u16.to_le_bytes()),
            DecodeError::PayloadLength {
                kind: Kind::InputSample,
                expected: 84,
                found: 85,
            },
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(InputSample::decode(&bytes), Err(error), "{bytes:02x?}");
        assert_eq!(Datagram::decode(&bytes, None), Err(error));
    }
}

#[test]
fn a_different_version_names_both_versions_before_any_length_check() {
    for bytes in [
        patch(&sample(), 4, &2u16.to_le_bytes()),
        patch(&sample()[..12], 4, &[2, 0]),
    ] {
        let error = InputSample::decode(&bytes).unwrap_err();
        assert_eq!(
            error,
            DecodeError::UnsupportedVersion {
                found: 2,
                supported: 1
            }
        );
        assert_eq!(
            error.to_string(),
            "protocol version 2 is not supported: this build speaks version 1"
        );
        assert_eq!(error.category(), ErrorCategory::Version);
        assert_eq!(peek_kind(&bytes), Err(error));
    }
}

#[test]
fn wrong_kind() {
    let targets = fixtures::encode(&fixtures::joint_targets().into(), None);
    assert_eq!(
        JointState::decode(&targets),
        Err(DecodeError::WrongKind {
            expected: Kind::JointState,
            found: Kind::JointTargets
        })
    );
    assert_eq!(
        Control::decode(&targets, None).unwrap_err().to_string(),
        "expected a Control datagram, got a JointTargets"
    );
}

#[test]
fn only_control_may_be_signed() {
    let targets = fixtures::encode(&fixtures::joint_targets().into(), None);
    let mut signed = patch(&targets, 8, &1u16.to_le_bytes());
    signed.extend([0; 32]);
    assert_eq!(
        JointTargets::decode(&signed),
        Err(DecodeError::BadFlags {
            kind: Kind::JointTargets,
            flags: 1
        })
    );
    let control = fixtures::encode(&fixtures::control_set_mode().into(), None);
    assert_eq!(
        Control::decode(&patch(&control, 8, &2u16.to_le_bytes()), None),
        Err(DecodeError::BadFlags {
            kind: Kind::Control,
            flags: 2
        })
    );
    assert_eq!(
        Control::decode(&patch(&control, 8, &1u16.to_le_bytes()), None),
        Err(DecodeError::Truncated {
            expected: 158,
            found: 126
        }),
        "the signed flag without a tag"
    );
}

#[test]
fn input_sample_values() {
    let s = sample();
    let k = Kind::InputSample;
    let cases = [
        (
            patch(&s, 14, &[9]),
            ValueError::IntRange {
                field: field("channel_count"),
                value: 9,
                min: 0,
                max: 8,
            },
        ),
        (
            patch(&s, 15, &[0b111]),
            ValueError::UndefinedBits {
                field: field("valid_mask"),
                bits: 4,
            },
        ),
        (
            patch(&s, 40, &f64::NAN.to_le_bytes()),
            ValueError::NonFinite {
                field: element("channels", 1),
            },
        ),
        (
            patch(&s, 48, &(-0.0f64).to_le_bytes()),
            ValueError::UnusedNotZero {
                field: element("channels", 2),
            },
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(InputSample::decode(&bytes), Err(invalid(k, error)));
    }
}

#[test]
fn joint_targets_values() {
    let with = fixtures::encode(&fixtures::joint_targets().into(), None);
    let without = fixtures::encode(
        &JointTargets {
            velocities: None,
            ..fixtures::joint_targets()
        }
        .into(),
        None,
    );
    let k = Kind::JointTargets;
    let cases = [
        (
            patch(&with, 12, &[3]),
            ValueError::UndefinedBits {
                field: field("flags"),
                bits: 2,
            },
        ),
        (
            patch(&with, 32 + 8 * 7, &f64::INFINITY.to_le_bytes()),
            ValueError::NonFinite {
                field: element("positions", 7),
            },
        ),
        (
            patch(&with, 96, &f64::NAN.to_le_bytes()),
            ValueError::NonFinite {
                field: element("velocities", 0),
            },
        ),
        (
            patch(&without, 96 + 8 * 3, &1.0f64.to_le_bytes()),
            ValueError::UnusedNotZero {
                field: element("velocities", 3),
            },
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(JointTargets::decode(&bytes), Err(invalid(k, error)));
    }
}

#[test]
fn joint_state_values() {
    let s = fixtures::encode(&fixtures::joint_state().into(), None);
    let k = Kind::JointState;
    let cases = [
        (
            patch(&s, 12, &(1u32 << 31 | 1).to_le_bytes()),
            ValueError::UndefinedBits {
                field: field("status"),
                bits: 1 << 31,
            },
        ),
        (
            patch(&s, 232, &8u32.to_le_bytes()),
            ValueError::UndefinedBits {
                field: field("faults"),
                bits: 8,
            },
        ),
        (
            patch(&s, 40, &f64::NAN.to_le_bytes()),
            ValueError::NonFinite {
                field: element("positions", 0),
            },
        ),
        (
            patch(&s, 104 + 8, &f64::NEG_INFINITY.to_le_bytes()),
            ValueError::NonFinite {
                field: element("velocities", 1),
            },
        ),
        (
            patch(&s, 168 + 56, &f64::NAN.to_le_bytes()),
            ValueError::NonFinite {
                field: element("torques", 7),
            },
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(JointState::decode(&bytes), Err(invalid(k, error)));
    }
}

#[test]
fn control_values() {
    let mode = fixtures::encode(&fixtures::control_set_mode().into(), None);
    let modulate = fixtures::encode(&fixtures::control_modulate().into(), None);
    let save = fixtures::encode(&fixtures::control_save().into(), None);
    let push = fixtures::encode(
        &Control {
            counter: 1,
            command: rhythm_wire::Command::Push(rhythm_wire::Push {
                joint: 0,
                torque: 1.0,
                duration_ms: 100,
            }),
        }
        .into(),
        None,
    );
    let text = |error| ValueError::Text {
        field: field("name"),
        error,
    };
    let range = |name, value, min, max| ValueError::IntRange {
        field: field(name),
        value,
        min,
        max,
    };
    let cases = [
        (
            patch(&mode, 12, &[0, 0]),
            ValueError::UnknownCode {
                field: field("command"),
                code: 0,
            },
        ),
        (
            patch(&mode, 12, &[10, 0]),
            ValueError::UnknownCode {
                field: field("command"),
                code: 10,
            },
        ),
        (
            patch(&mode, 14, &[0]),
            ValueError::UnknownCode {
                field: field("mode"),
                code: 0,
            },
        ),
        (
            patch(&mode, 14, &[5]),
            ValueError::UnknownCode {
                field: field("mode"),
                code: 5,
            },
        ),
        (
            patch(&mode, 15, &[1]),
            ValueError::UnusedNotZero {
                field: field("modulate_mask"),
            },
        ),
        (
            patch(&mode, 24, &1.0f64.to_le_bytes()),
            ValueError::UnusedNotZero {
                field: field("omega"),
            },
        ),
        (
            patch(&mode, 48, &f64::NAN.to_le_bytes()),
            ValueError::UnusedNotZero {
                field: field("push_torque"),
            },
        ),
        (
            patch(&mode, 125, &[1]),
            ValueError::UnusedNotZero {
                field: field("name"),
            },
        ),
        (
            patch(&mode, 61, &[1]),
            ValueError::UnusedNotZero {
                field: field("name_len"),
            },
        ),
        (patch(&modulate, 15, &[0]), ValueError::EmptyModulation),
        (
            patch(&modulate, 15, &[0b1101]),
            ValueError::UndefinedBits {
                field: field("modulate_mask"),
                bits: 8,
            },
        ),
        (
            patch(&modulate, 24, &0.0f64.to_le_bytes()),
            ValueError::FloatRange {
                field: field("omega"),
                value: 0.0,
                expected: "> 0 rad/s",
            },
        ),
        (
            patch(
                &patch(&modulate, 15, &[0b111]),
                32,
                &(-1.0f64).to_le_bytes(),
            ),
            ValueError::FloatRange {
                field: field("r"),
                value: -1.0,
                expected: ">= 0",
            },
        ),
        (
            patch(&modulate, 40, &f64::INFINITY.to_le_bytes()),
            ValueError::NonFinite { field: field("g") },
        ),
        (
            patch(&modulate, 32, &0.5f64.to_le_bytes()),
            ValueError::UnusedNotZero { field: field("r") },
        ),
        (patch(&save, 61, &[0]), text(TextError::Empty)),
        (
            patch(&save, 61, &[65]),
            text(TextError::TooLong { len: 65, max: 64 }),
        ),
        (
            patch(&save, 63, &[0xff]),
            text(TextError::InvalidUtf8 { valid_up_to: 1 }),
        ),
        (
            patch(&save, 63, b"/"),
            text(TextError::Forbidden { ch: '/', offset: 1 }),
        ),
        (
            patch(&save, 100, b"x"),
            text(TextError::NonZeroPadding { offset: 38 }),
        ),
        (patch(&push, 60, &[8]), range("push_joint", 8, 0, 7)),
        (
            patch(&push, 56, &0u32.to_le_bytes()),
            range("push_duration_ms", 0, 1, 10_000),
        ),
        (
            patch(&push, 56, &10_001u32.to_le_bytes()),
            range("push_duration_ms", 10_001, 1, 10_000),
        ),
        (
            patch(&push, 48, &f64::NAN.to_le_bytes()),
            ValueError::NonFinite {
                field: field("push_torque"),
            },
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(
            Control::decode(&bytes, None),
            Err(invalid(Kind::Control, error))
        );
    }
}

#[test]
fn reply_values() {
    let r = fixtures::encode(&fixtures::reply().into(), None);
    let text = |error| ValueError::Text {
        field: field("text"),
        error,
    };
    let cases = [
        (
            patch(&r, 12, &[5, 0]),
            ValueError::UnknownCode {
                field: field("code"),
                code: 5,
            },
        ),
        (
            patch(&r, 14, &1401u16.to_le_bytes()),
            text(TextError::TooLong {
                len: 1401,
                max: 1400,
            }),
        ),
        (
            patch(&r, 24, &[0xc3]),
            text(TextError::InvalidUtf8 { valid_up_to: 0 }),
        ),
        (
            patch(&r, 1423, &[1]),
            text(TextError::NonZeroPadding { offset: 1399 }),
        ),
    ];
    for (bytes, error) in cases {
        assert_eq!(Reply::decode(&bytes), Err(invalid(Kind::Reply, error)));
    }
}

#[test]
fn categories_and_messages() {
    let s = sample();
    let value = InputSample::decode(&patch(&s, 14, &[9])).unwrap_err();
    assert_eq!(value.category(), ErrorCategory::Value);
    assert_eq!(
        value.to_string(),
        "invalid InputSample datagram: channel_count is 9 but must be in 0..=8"
    );
    let framing = InputSample::decode(&s[..50]).unwrap_err();
    assert_eq!(framing.category(), ErrorCategory::Framing);
    assert_eq!(
        framing.to_string(),
        "datagram is truncated: 50 bytes, expected 96"
    );
    assert_eq!(DecodeError::BadTag.category(), ErrorCategory::Auth);
    assert_eq!(DecodeError::MissingTag.category(), ErrorCategory::Auth);
    assert_eq!(
        DecodeError::BadMagic { found: *b"abcd" }.to_string(),
        "not a rhythm datagram: magic is [61, 62, 63, 64], expected [52, 48, 59, 4d]"
    );
}
