//! The byte layout of every datagram, field by field, as docs/PROTOCOL.md documents it.

use rhythm_wire::{
    Command, Control, Datagram, HEADER_LEN, InputSample, JointState, JointTargets, Kind, MAGIC,
    Message, Push, Reply, TAG_LEN, VERSION,
};

use crate::fixtures;

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes(b[at..at + 2].try_into().unwrap())
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

fn f64s_at(b: &[u8], at: usize) -> [f64; 8] {
    std::array::from_fn(|i| f64_at(b, at + 8 * i))
}

fn check_header(b: &[u8], kind: Kind, flags: u16) {
    assert_eq!(b[0..4], MAGIC);
    assert_eq!(u16_at(b, 4), VERSION);
    assert_eq!(u16_at(b, 6), kind.code());
    assert_eq!(u16_at(b, 8), flags);
    assert_eq!(usize::from(u16_at(b, 10)), kind.payload_len());
}

#[test]
fn sizes() {
    assert_eq!(HEADER_LEN, 12);
    assert_eq!(InputSample::LEN, 96);
    assert_eq!(JointTargets::LEN, 160);
    assert_eq!(JointState::LEN, 236);
    assert_eq!(Control::LEN, 126);
    assert_eq!(Control::SIGNED_LEN, 158);
    assert_eq!(Reply::LEN, 1424);
    for kind in Kind::ALL {
        assert_eq!(kind.datagram_len(), HEADER_LEN + kind.payload_len());
        assert_eq!(Kind::from_code(kind.code()), Some(kind));
    }
    assert_eq!(Kind::from_code(0), None);
    assert_eq!(Kind::from_code(6), None);
}

#[test]
fn every_fixture_encodes_to_its_documented_length() {
    for (datagram, key) in fixtures::datagrams() {
        let bytes = fixtures::encode(&datagram, key.as_ref());
        let tag = if key.is_some() { TAG_LEN } else { 0 };
        assert_eq!(
            bytes.len(),
            datagram.kind().datagram_len() + tag,
            "{datagram:?}"
        );
    }
}

#[test]
fn input_sample() {
    let mut s = InputSample::new(0x0102, 0x0a0b_0c0d, 1_000_000_007, &[1.5, -2.0, 3.0]).unwrap();
    s.valid_mask = 0b101;
    let b = fixtures::encode(&s.into(), None);
    check_header(&b, Kind::InputSample, 0);
    assert_eq!(u16_at(&b, 12), 0x0102);
    assert_eq!((b[14], b[15]), (3, 0b101));
    assert_eq!(u64_at(&b, 16), 0x0a0b_0c0d);
    assert_eq!(u64_at(&b, 24), 1_000_000_007);
    assert_eq!(f64s_at(&b, 32), [1.5, -2.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(b.len(), 96);
}

#[test]
fn joint_targets() {
    let t = fixtures::joint_targets();
    let b = fixtures::encode(&t.into(), None);
    check_header(&b, Kind::JointTargets, 0);
    assert_eq!(u32_at(&b, 12), 1, "flags: velocities present");
    assert_eq!(u64_at(&b, 16), t.sequence);
    assert_eq!(u64_at(&b, 24), t.time_ns);
    assert_eq!(f64s_at(&b, 32), t.positions);
    assert_eq!(Some(f64s_at(&b, 96)), t.velocities);
    assert_eq!(b.len(), 160);

    let none = JointTargets {
        velocities: None,
        ..t
    };
    let b = fixtures::encode(&none.into(), None);
    assert_eq!(u32_at(&b, 12), 0);
    assert_eq!(f64s_at(&b, 96), [0.0; 8]);
}

#[test]
fn joint_state() {
    let s = fixtures::joint_state();
    let b = fixtures::encode(&s.into(), None);
    check_header(&b, Kind::JointState, 0);
    assert_eq!(u32_at(&b, 12), s.status.bits());
    assert_eq!(u64_at(&b, 16), s.sequence);
    assert_eq!(u64_at(&b, 24), s.last_target);
    assert_eq!(u64_at(&b, 32), s.time_ns);
    assert_eq!(f64s_at(&b, 40), s.positions);
    assert_eq!(f64s_at(&b, 104), s.velocities);
    assert_eq!(f64s_at(&b, 168), s.torques);
    assert_eq!(u32_at(&b, 232), s.faults.bits());
    assert_eq!(b.len(), 236);
}

#[test]
fn control() {
    let control = |command| Control {
        counter: 0x1122_3344_5566_7788,
        command,
    };
    let set_mode = fixtures::encode(&control(fixtures::control_set_mode().command).into(), None);
    check_header(&set_mode, Kind::Control, 0);
    assert_eq!(u16_at(&set_mode, 12), 1, "command SetMode");
    assert_eq!(set_mode[14], 2, "mode Replay");
    assert_eq!(u64_at(&set_mode, 16), 0x1122_3344_5566_7788);
    assert!(
        set_mode[15..16]
            .iter()
            .chain(&set_mode[24..])
            .all(|&b| b == 0)
    );

    let modulate = fixtures::encode(&control(fixtures::control_modulate().command).into(), None);
    assert_eq!(u16_at(&modulate, 12), 2);
    assert_eq!(modulate[15], 0b101, "omega and g present");
    assert_eq!(f64_at(&modulate, 24), std::f64::consts::TAU);
    assert_eq!(f64_at(&modulate, 32), 0.0);
    assert_eq!(f64_at(&modulate, 40), 0.25);

    let push = Command::Push(Push {
        joint: 5,
        torque: -0.75,
        duration_ms: 300,
    });
    let push = fixtures::encode(&control(push).into(), None);
    assert_eq!(u16_at(&push, 12), 9);
    assert_eq!(f64_at(&push, 48), -0.75);
    assert_eq!(u32_at(&push, 56), 300);
    assert_eq!(push[60], 5);

    let save = fixtures::encode(&control(fixtures::control_save().command).into(), None);
    assert_eq!(u16_at(&save, 12), 3);
    assert_eq!(save[61], 6);
    assert_eq!(&save[62..68], b"circle");
    assert!(save[68..126].iter().all(|&b| b == 0));
    assert_eq!(save.len(), 126);
}

#[test]
fn signed_control_appends_the_tag_of_header_and_payload() {
    let control: Datagram = fixtures::control_save().into();
    let unsigned = fixtures::encode(&control, None);
    let signed = fixtures::encode(&control, Some(&fixtures::key()));
    check_header(&signed, Kind::Control, 1);
    assert_eq!(signed[12..126], unsigned[12..126], "same payload");
    assert_eq!(signed.len(), 158);
}

#[test]
fn reply() {
    let r = fixtures::reply();
    let b = fixtures::encode(&r.into(), None);
    check_header(&b, Kind::Reply, 0);
    assert_eq!(u16_at(&b, 12), 0, "code Ok");
    assert_eq!(usize::from(u16_at(&b, 14)), r.text.len());
    assert_eq!(u64_at(&b, 16), r.counter);
    assert_eq!(&b[24..24 + r.text.len()], r.text.as_bytes());
    assert!(b[24 + r.text.len()..].iter().all(|&b| b == 0));
    assert_eq!(b.len(), 1424);
}
