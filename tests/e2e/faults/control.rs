//! Forged control at the datagram level: a validly signed command from a source that is not on
//! `daemon.control.allow`, a signed datagram whose command or tag was altered, a captured
//! datagram sent again (to the same daemon, and to its successor after a restart) and a freshly
//! signed one with an old counter. Each is refused, counted exactly once, never answered and
//! never acted on, and the daemon's log names its class.
//!
//! Unsigned control and control signed with the wrong key, through `rhythm ctl`, are
//! `daemon::control_is_refused_without_the_key_and_counted`; the gate's classes on their own are
//! the unit tests of `crates/daemon/src/control.rs`.

use super::{Run, port};
use rhythm_daemon::status::Status;
use rhythm_wire::{Command, Control, ControlKey, MAX_DATAGRAM, Message, Mode, Reply};
use std::net::UdpSocket;
use std::time::Duration;

const KEY: &str = "0f1e2d3c4b5a69788796a5b4c3d2e1f00f1e2d3c4b5a69788796a5b4c3d2e1f0";
/// Offset of `mode` in a Control datagram (docs/PROTOCOL.md).
const MODE_OFFSET: usize = 14;

/// `command` with `counter`, signed with `key`.
fn signed(key: &ControlKey, counter: u64, command: Command) -> Vec<u8> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = Control { counter, command }
        .encode(&mut buf, Some(key))
        .unwrap();
    buf[..n].to_vec()
}

/// Sends `bytes` from `socket` to the daemon; the reply, if one comes within `wait`.
fn send(run: &Run, socket: &UdpSocket, bytes: &[u8], wait: Duration) -> Option<Reply> {
    socket.send_to(bytes, run.config.net.control).unwrap();
    socket.set_read_timeout(Some(wait)).unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let (n, _) = socket.recv_from(&mut buf).ok()?;
    Some(Reply::decode(&buf[..n]).expect("the daemon's reply decodes"))
}

/// `[received, accepted, refused]` of the control port.
fn control(status: &Status) -> [u64; 3] {
    let p = port(status, "control");
    [p.rx, p.ok, p.refused]
}

/// Sends a datagram the daemon must refuse: no reply, the refused count up by exactly one, the
/// accepted count up by the status requests alone, the mode unchanged. `datagram` makes it after
/// the first status request, so that a freshly signed one has a counter above every accepted
/// one and can be refused for nothing but what the case is about.
fn refused(run: &Run, what: &str, socket: &UdpSocket, datagram: impl FnOnce() -> Vec<u8>) {
    let before = run.control.status().unwrap();
    let reply = send(run, socket, &datagram(), Duration::from_millis(300));
    assert!(reply.is_none(), "{what}: answered {reply:?}");
    let after = run.control.status().unwrap();
    let ([rx0, ok0, no0], [rx1, ok1, no1]) = (control(&before), control(&after));
    assert_eq!(no1 - no0, 1, "{what}: refused count");
    // A status reply counts its own request: between the two, the forged datagram and `after`'s.
    assert_eq!(ok1 - ok0, 1, "{what}: accepted count");
    assert_eq!(rx1 - rx0, 2, "{what}: received count");
    assert_eq!(after.mode, before.mode, "{what}: acted on");
}

/// Sends a datagram the daemon must serve: an `Ok` reply, and then the mode `mode`.
fn served(run: &Run, socket: &UdpSocket, bytes: &[u8], mode: &str) {
    let reply = send(run, socket, bytes, Duration::from_secs(2)).expect("a reply");
    assert_eq!(reply.code, rhythm_wire::ReplyCode::Ok, "{reply:?}");
    assert_eq!(run.control.status().unwrap().mode, mode);
}

#[test]
fn forged_foreign_altered_and_replayed_control_is_refused_counted_and_never_acted_on() {
    let mut run = Run::new(|c| {
        let file = c.store.dir.with_file_name("control.key");
        std::fs::write(&file, format!("{KEY}\n")).unwrap();
        c.control.key_file = file;
        // Only this host's first loopback address: 127.0.0.2 is on loopback but not allowed.
        c.control.allow = vec!["127.0.0.1/32".to_owned()];
    });
    let key = run.control.key.clone().expect("a key");
    run.start_daemon(&[]);
    let allowed = UdpSocket::bind("127.0.0.1:0").unwrap();
    let foreign = UdpSocket::bind("127.0.0.2:0").unwrap();
    let next = rhythm_daemon::client::next_counter;
    let start = run.control.status().unwrap();
    assert_eq!(start.mode, "learn");

    // A validly signed command from a sender not on the allowlist.
    refused(&run, "foreign", &foreign, || {
        signed(&key, next(), Command::SetMode(Mode::Hold))
    });
    // Signed, then altered: the command (Learn → Hold) under the original tag, or the tag.
    refused(&run, "altered command", &allowed, || {
        let mut altered = signed(&key, next(), Command::SetMode(Mode::Learn));
        assert_eq!(altered[MODE_OFFSET], 1);
        altered[MODE_OFFSET] = 3;
        altered
    });
    refused(&run, "altered tag", &allowed, || {
        let mut tag = signed(&key, next(), Command::SetMode(Mode::Hold));
        *tag.last_mut().unwrap() ^= 0x01;
        tag
    });

    // Replays: a captured Hold is served once; after a newer Learn it is refused, and so is a
    // freshly signed command whose counter is not above the last accepted.
    let old = next();
    let hold = signed(&key, next(), Command::SetMode(Mode::Hold));
    served(&run, &allowed, &hold, "hold");
    let learn = signed(&key, next(), Command::SetMode(Mode::Learn));
    served(&run, &allowed, &learn, "learn");
    refused(&run, "replayed", &allowed, || hold.clone());
    refused(&run, "old counter", &allowed, || {
        signed(&key, old, Command::SetMode(Mode::Hold))
    });

    let end = run.control.status().unwrap();
    assert_eq!(control(&end)[2] - control(&start)[2], 5, "{end}");
    run.shutdown();

    // A new daemon refuses what was signed before it started, though it never saw it.
    run.start_daemon(&[]);
    refused(&run, "replayed after a restart", &allowed, || hold.clone());
    run.shutdown();

    // Each class was logged, by the daemon that refused it.
    let log = std::fs::read_to_string(run.path().join("daemon.log")).unwrap();
    for why in [
        "sender not on daemon.control.allow",
        "signature does not verify",
        "replayed: counter",
    ] {
        assert!(log.contains(why), "the log does not say {why:?}:\n{log}");
    }
}
