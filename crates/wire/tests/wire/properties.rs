//! Property tests: valid values round-trip, and no input makes the decoder panic or accept
//! anything it would not itself encode.

use proptest::prelude::*;
use proptest::test_runner::Config;
use rhythm_wire::{
    Command, Control, Datagram, FaultFlags, HEADER_LEN, InputSample, JointState, JointTargets,
    Kind, MAGIC, MAX_CHANNELS, Mode, Modulation, Name, Push, Reply, ReplyCode, StatusFlags,
    TAG_LEN, VERSION,
};

use crate::fixtures;
use crate::mutation::decode_is_canonical;

fn finite() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO
}

fn joints() -> impl Strategy<Value = [f64; 8]> {
    prop::array::uniform8(finite())
}

fn input_sample() -> impl Strategy<Value = InputSample> {
    (
        any::<u16>(),
        any::<u64>(),
        any::<u64>(),
        prop::collection::vec(finite(), 0..=MAX_CHANNELS),
        any::<u8>(),
    )
        .prop_map(|(device, sequence, time_ns, values, mask)| {
            let mut s = InputSample::new(device, sequence, time_ns, &values).unwrap();
            s.valid_mask &= mask;
            s
        })
}

fn joint_targets() -> impl Strategy<Value = JointTargets> {
    (
        any::<u64>(),
        any::<u64>(),
        joints(),
        prop::option::of(joints()),
    )
        .prop_map(|(sequence, time_ns, positions, velocities)| JointTargets {
            sequence,
            time_ns,
            positions,
            velocities,
        })
}

fn joint_state() -> impl Strategy<Value = JointState> {
    let flags = (0..=StatusFlags::ALL.bits(), 0..=FaultFlags::ALL.bits());
    (
        (any::<u64>(), any::<u64>(), any::<u64>()),
        joints(),
        joints(),
        joints(),
        flags,
    )
        .prop_map(
            |(
                (sequence, last_target, time_ns),
                positions,
                velocities,
                torques,
                (status, faults),
            )| {
                JointState {
                    sequence,
                    last_target,
                    time_ns,
                    positions,
                    velocities,
                    torques,
                    status: StatusFlags::from_bits(status).unwrap(),
                    faults: FaultFlags::from_bits(faults).unwrap(),
                }
            },
        )
}

fn name() -> impl Strategy<Value = Name> {
    "[^/\\\\[:cntrl:]]{1,20}".prop_filter_map("not a valid name", |s| Name::new(&s).ok())
}

fn command() -> impl Strategy<Value = Command> {
    let positive = finite().prop_filter("> 0", |v| *v > 0.0);
    let non_negative = finite().prop_map(f64::abs);
    let modulation = (
        prop::option::of(positive),
        prop::option::of(non_negative),
        prop::option::of(finite()),
    )
        .prop_filter("sets something", |(o, r, g)| {
            o.is_some() || r.is_some() || g.is_some()
        })
        .prop_map(|(omega, r, g)| Command::Modulate(Modulation { omega, r, g }));
    let push =
        (0u8..8, finite(), 1..=Push::MAX_DURATION_MS).prop_map(|(joint, torque, duration_ms)| {
            Command::Push(Push {
                joint,
                torque,
                duration_ms,
            })
        });
    prop_oneof![
        prop_oneof![
            Just(Mode::Learn),
            Just(Mode::Replay),
            Just(Mode::Hold),
            Just(Mode::Teach)
        ]
        .prop_map(Command::SetMode),
        modulation,
        name().prop_map(Command::Save),
        name().prop_map(Command::Load),
        Just(Command::Recognize),
        Just(Command::Status),
        Just(Command::ResetFault),
        Just(Command::Shutdown),
        push,
    ]
}

fn control() -> impl Strategy<Value = Control> {
    (any::<u64>(), command()).prop_map(|(counter, command)| Control { counter, command })
}

fn reply() -> impl Strategy<Value = Reply> {
    let code = prop_oneof![
        Just(ReplyCode::Ok),
        Just(ReplyCode::Rejected),
        Just(ReplyCode::NotFound),
        Just(ReplyCode::Unsupported),
        Just(ReplyCode::Failed),
    ];
    (any::<u64>(), code, ".{0,300}").prop_map(|(counter, code, text)| Reply {
        counter,
        code,
        text: text.parse().unwrap(),
    })
}

fn datagram() -> impl Strategy<Value = (Datagram, bool)> {
    prop_oneof![
        input_sample().prop_map(|m| (m.into(), false)),
        joint_targets().prop_map(|m| (m.into(), false)),
        joint_state().prop_map(|m| (m.into(), false)),
        (control(), any::<bool>()).prop_map(|(m, signed)| (m.into(), signed)),
        reply().prop_map(|m| (m.into(), false)),
    ]
}

#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Truncate(usize),
    Append(Vec<u8>),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        8 => (any::<usize>(), any::<u8>()).prop_map(|(at, v)| Edit::Set(at, v)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => prop::collection::vec(any::<u8>(), 1..40).prop_map(Edit::Append),
    ];
    prop::collection::vec(edit, 1..6)
}

fn apply(bytes: &mut Vec<u8>, edits: &[Edit]) {
    for edit in edits {
        match edit {
            Edit::Set(at, v) if !bytes.is_empty() => {
                let at = at % bytes.len();
                bytes[at] = *v;
            }
            Edit::Set(..) => {}
            Edit::Truncate(len) => bytes.truncate(len % (bytes.len() + 1)),
            Edit::Append(more) => bytes.extend_from_slice(more),
        }
    }
}

proptest! {
    #![proptest_config(Config::with_cases(2000))]

    #[test]
    fn valid_values_round_trip((datagram, signed) in datagram()) {
        let key = signed.then(fixtures::key);
        let bytes = fixtures::encode(&datagram, key.as_ref());
        let tag = if signed { TAG_LEN } else { 0 };
        prop_assert_eq!(bytes.len(), datagram.kind().datagram_len() + tag);
        prop_assert_eq!(Datagram::decode(&bytes, key.as_ref()), Ok(datagram));
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..1600)) {
        decode_is_canonical(&bytes, None);
        decode_is_canonical(&bytes, Some(&fixtures::key()));
    }

    /// Random payloads behind a correct header reach the value checks, not just the framing.
    #[test]
    fn random_payloads_behind_a_valid_header(
        kind in prop::sample::select(Kind::ALL.to_vec()),
        seed in prop::collection::vec(any::<u8>(), 1600),
        sparse in any::<bool>(),
    ) {
        let mut bytes = Vec::with_capacity(kind.datagram_len());
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        bytes.extend_from_slice(&kind.code().to_le_bytes());
        bytes.extend_from_slice(&0u16.to_le_bytes());
        bytes.extend_from_slice(&(kind.payload_len() as u16).to_le_bytes());
        // Mostly-zero payloads resemble real ones (unused fields zero) and get further.
        let payload = &seed[..kind.payload_len()];
        bytes.extend(payload.iter().map(|&b| if sparse && b > 24 { 0 } else { b }));
        prop_assert_eq!(bytes.len(), HEADER_LEN + kind.payload_len());
        decode_is_canonical(&bytes, None);
    }

    #[test]
    fn mutated_datagrams_decode_canonically_or_not_at_all(
        (datagram, signed) in datagram(),
        edits in edits(),
    ) {
        let key = signed.then(fixtures::key);
        let original = fixtures::encode(&datagram, key.as_ref());
        let mut bytes = original.clone();
        apply(&mut bytes, &edits);
        decode_is_canonical(&bytes, None);
        if let Some(decoded) = decode_is_canonical(&bytes, key.as_ref())
            && signed
        {
            // A signature admits no change at all.
            prop_assert_eq!(&bytes, &original);
            prop_assert_eq!(decoded, datagram);
        }
    }
}
