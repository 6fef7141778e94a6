//! Example values of every kind, shared by the tests and by the examples in docs/PROTOCOL.md.

use std::f64::consts::TAU;

use rhythm_wire::{
    Command, Control, ControlKey, Datagram, FaultFlags, InputSample, JointState, JointTargets,
    MAX_DATAGRAM, Mode, Modulation, Name, Reply, ReplyCode, StatusFlags,
};

/// The example key of docs/PROTOCOL.md: bytes 0x00, 0x01, ..., 0x1f.
pub const KEY_HEX: &str = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

pub fn key() -> ControlKey {
    ControlKey::from_hex(KEY_HEX).expect("example key is valid")
}

pub fn other_key() -> ControlKey {
    ControlKey::new(&[0x5a; 32]).expect("valid key")
}

pub fn input_sample() -> InputSample {
    // A mouse on a circle of radius 0.5 at phase 0, one second into the demonstration.
    InputSample::new(1, 100, 1_000_000_000, &[0.5, 0.0]).expect("valid sample")
}

pub fn joint_targets() -> JointTargets {
    JointTargets {
        sequence: 1,
        time_ns: 10_000_000,
        positions: [0.5, -0.25, 0.0, -1.0, 0.5, -0.25, 0.0, -1.0],
        velocities: Some([1.0, 0.0, 0.0, -0.5, 1.0, 0.0, 0.0, -0.5]),
    }
}

pub fn joint_state() -> JointState {
    JointState {
        sequence: 7,
        last_target: 6,
        time_ns: 70_000_000,
        positions: [0.5, -0.25, 0.0, -1.0, 0.5, -0.25, 0.0, -1.0],
        velocities: [0.0; 8],
        torques: [0.125, 0.0, 0.0, -2.0, 0.125, 0.0, 0.0, -2.0],
        status: StatusFlags::HOLDING | StatusFlags::LIMIT_CLAMPED,
        faults: FaultFlags::WATCHDOG,
    }
}

/// A counter as `rhythm ctl` makes them: microseconds since the UNIX epoch.
pub const COUNTER: u64 = 1_700_000_000_000_000;

pub fn control_set_mode() -> Control {
    Control {
        counter: COUNTER,
        command: Command::SetMode(Mode::Replay),
    }
}

pub fn control_modulate() -> Control {
    Control {
        counter: COUNTER + 1,
        command: Command::Modulate(Modulation {
            omega: Some(TAU),
            r: None,
            g: Some(0.25),
        }),
    }
}

pub fn control_save() -> Control {
    Control {
        counter: COUNTER + 2,
        command: Command::Save(Name::new("circle").expect("valid name")),
    }
}

pub fn reply() -> Reply {
    Reply {
        counter: COUNTER,
        code: ReplyCode::Ok,
        text: r#"{"mode":"replay"}"#.parse().expect("fits"),
    }
}

/// Every command, once.
pub fn commands() -> Vec<Command> {
    let name = Name::new("wave").expect("valid name");
    vec![
        Command::SetMode(Mode::Learn),
        Command::SetMode(Mode::Replay),
        Command::SetMode(Mode::Hold),
        Command::SetMode(Mode::Teach),
        Command::Modulate(Modulation {
            omega: Some(1.0),
            r: Some(0.0),
            g: Some(-0.5),
        }),
        Command::Modulate(Modulation {
            r: Some(2.0),
            ..Modulation::default()
        }),
        Command::Save(name),
        Command::Load(name),
        Command::Recognize,
        Command::Status,
        Command::ResetFault,
        Command::Shutdown,
        Command::Push(rhythm_wire::Push {
            joint: 3,
            torque: -1.5,
            duration_ms: 200,
        }),
    ]
}

/// One datagram of every kind and shape, with the key to sign it if any.
pub fn datagrams() -> Vec<(Datagram, Option<ControlKey>)> {
    let mut all = vec![
        (input_sample().into(), None),
        (joint_targets().into(), None),
        (
            JointTargets {
                velocities: None,
                ..joint_targets()
            }
            .into(),
            None,
        ),
        (joint_state().into(), None),
        (reply().into(), None),
    ];
    for (i, command) in commands().into_iter().enumerate() {
        let control = Control {
            counter: COUNTER + i as u64,
            command,
        };
        all.push((control.into(), None));
        all.push((control.into(), Some(key())));
    }
    all
}

pub fn encode(datagram: &Datagram, key: Option<&ControlKey>) -> Vec<u8> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = datagram.encode(&mut buf, key).expect("fixture encodes");
    buf[..len].to_vec()
}
