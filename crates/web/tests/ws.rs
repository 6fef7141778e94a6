//! The page's WebSocket path with a Rust WebSocket client against the real server: a foreign
//! origin is refused, an oversize message closes the connection, a second page watches only,
//! the rate limit holds, the pointer becomes InputSample datagrams as a feeder sends them, and
//! commands go through a real daemon's signed control path.

use std::io::ErrorKind;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use rhythm_daemon::config::DaemonConfig;
use rhythm_daemon::{Daemon, DaemonHandle, Options};
use rhythm_learner::LearnerParams;
use rhythm_web::{Web, WebConfig, WebHandle};
use rhythm_wire::{ControlKey, InputSample, MAX_DATAGRAM, Message as _};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::client::IntoClientRequest as _;
use tokio_tungstenite::tungstenite::{self, Message, WebSocket};

const KEY_HEX: &str = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

/// A daemon on loopback (no robot), its key in a temporary store.
fn daemon(dir: &std::path::Path) -> DaemonHandle {
    let key = dir.join("key.hex");
    std::fs::write(&key, KEY_HEX).unwrap();
    let mut c = DaemonConfig::default();
    let loopback = SocketAddr::from(([127, 0, 0, 1], 0));
    c.net.input = loopback;
    c.net.control = loopback;
    c.net.joint_state = loopback;
    c.store.dir = dir.join("store");
    c.control.key_file = key;
    let mut d = Daemon::bind(&c, &LearnerParams::default(), Options::default()).unwrap();
    // No joint server: targets go to a socket nobody reads.
    d.set_robot(SocketAddr::from(([127, 0, 0, 1], 9)));
    d.spawn().unwrap()
}

/// The page for `daemon`, its samples sent to a socket of the test's.
struct Rig {
    web: Option<WebHandle>,
    daemon: Option<DaemonHandle>,
    input: UdpSocket,
    _dir: tempfile::TempDir,
}

impl Drop for Rig {
    fn drop(&mut self) {
        if let Some(w) = self.web.take() {
            w.shutdown();
        }
        if let Some(d) = self.daemon.take() {
            d.shutdown();
            let _ = d.join();
        }
    }
}

fn rig(limits: Option<rhythm_web::Limits>) -> Rig {
    let dir = tempfile::tempdir().unwrap();
    let daemon = daemon(dir.path());
    let input = UdpSocket::bind("127.0.0.1:0").unwrap();
    input
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut config = WebConfig::new(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        input.local_addr().unwrap(),
        daemon.addrs().control,
    );
    config.key = Some(ControlKey::from_hex(KEY_HEX).unwrap());
    if let Some(l) = limits {
        config.limits = l;
    }
    let web = Web::bind(config).unwrap().spawn(None).unwrap();
    Rig {
        web: Some(web),
        daemon: Some(daemon),
        input,
        _dir: dir,
    }
}

impl Rig {
    fn addr(&self) -> SocketAddr {
        self.web.as_ref().unwrap().local_addr()
    }

    fn origin(&self) -> String {
        format!("http://{}", self.addr())
    }

    /// Datagrams that arrive within `wait` of the last one (at most `max`).
    fn samples(&self, max: usize, wait: Duration) -> Vec<InputSample> {
        let mut out = Vec::new();
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut quiet_since = Instant::now();
        while out.len() < max && quiet_since.elapsed() < wait {
            match self.input.recv_from(&mut buf) {
                Ok((n, _)) => {
                    out.push(InputSample::decode(&buf[..n]).expect("a valid InputSample"));
                    quiet_since = Instant::now();
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) => panic!("{e}"),
            }
        }
        out
    }
}

type Client = WebSocket<TcpStream>;

fn connect(addr: SocketAddr, origin: Option<&str>) -> Result<Client, tungstenite::Error> {
    let mut request = format!("ws://{addr}/ws").into_client_request().unwrap();
    if let Some(o) = origin {
        request
            .headers_mut()
            .insert("Origin", o.parse().expect("a header value"));
    }
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(WAIT)).unwrap();
    tungstenite::client(request, stream)
        .map(|(ws, _)| {
            // Short reads from now on: every wait below has its own deadline.
            ws.get_ref()
                .set_read_timeout(Some(Duration::from_millis(100)))
                .unwrap();
            ws
        })
        .map_err(|e| match e {
            tungstenite::HandshakeError::Failure(e) => e,
            tungstenite::HandshakeError::Interrupted(_) => {
                tungstenite::Error::Io(ErrorKind::TimedOut.into())
            }
        })
}

fn send(ws: &mut Client, v: Value) {
    ws.send(Message::text(v.to_string())).unwrap();
}

/// The next text message whose `type` is `kind`, within `wait`.
fn next_of(ws: &mut Client, kind: &str, wait: Duration) -> Option<Value> {
    let until = Instant::now() + wait;
    while Instant::now() < until {
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                if v["type"] == kind {
                    return Some(v);
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return None,
        }
    }
    None
}

/// A stroke of `n` samples 10 ms apart from page time `t0_ms`, at x = `x0` + k.
fn stroke(t0_ms: f64, x0: f64, n: usize) -> Value {
    let samples: Vec<[f64; 3]> = (0..n)
        .map(|k| [t0_ms + 10.0 * k as f64, x0 + k as f64, 100.0])
        .collect();
    json!({ "type": "pointer", "samples": samples })
}

const WAIT: Duration = Duration::from_secs(3);

#[test]
fn another_origin_is_refused_and_the_pages_own_is_served() {
    let rig = rig(None);
    for bad in ["http://evil.example", "null", "https://127.0.0.1"] {
        match connect(rig.addr(), Some(bad)) {
            Err(tungstenite::Error::Http(r)) => assert_eq!(r.status(), 403, "{bad}"),
            other => panic!("{bad}: {:?}", other.map(|_| ())),
        }
    }
    let mut ws = connect(rig.addr(), Some(&rig.origin())).unwrap();
    let hello = next_of(&mut ws, "hello", WAIT).expect("a hello");
    assert_eq!(hello["role"], "demonstrator");
    assert!(!hello.to_string().contains(KEY_HEX));
}

#[test]
fn the_pointer_becomes_input_samples_as_a_feeder_sends_them() {
    let rig = rig(None);
    let mut ws = connect(rig.addr(), Some(&rig.origin())).unwrap();
    next_of(&mut ws, "hello", WAIT).unwrap();
    send(&mut ws, stroke(1000.0, 50.0, 20));
    send(&mut ws, json!({ "type": "up" }));
    // After the pen was up for 310 ms, a stroke elsewhere.
    send(&mut ws, stroke(1500.0, 400.0, 5));
    let got = rig.samples(25, Duration::from_secs(2));
    assert_eq!(got.len(), 25);
    for (k, s) in got.iter().enumerate() {
        assert_eq!(
            (s.device, s.sequence),
            (rhythm_web::DEFAULT_DEVICE, k as u64 + 1)
        );
        let x = if k < 20 {
            50.0 + k as f64
        } else {
            400.0 + (k - 20) as f64
        };
        assert_eq!(s.channels(), &[x, 100.0]);
        assert_eq!(s.valid_mask, 0b11);
    }
    // The page's time stamps, placed on one device clock: the same spacings.
    let dt: Vec<u64> = got
        .windows(2)
        .map(|w| w[1].time_ns - w[0].time_ns)
        .collect();
    assert!(dt[..19].iter().all(|&d| d == 10_000_000), "{dt:?}");
    assert_eq!(dt[19], 310_000_000);
}

#[test]
fn an_oversize_message_closes_the_connection_and_changes_nothing() {
    let rig = rig(None);
    let mut ws = connect(rig.addr(), Some(&rig.origin())).unwrap();
    next_of(&mut ws, "hello", WAIT).unwrap();
    let big =
        json!({ "type": "pointer", "samples": [[1.0, 2.0, 3.0]], "pad": "x".repeat(64 * 1024) });
    // The send itself may already fail once the server has closed.
    let _ = ws.send(Message::text(big.to_string()));
    let until = Instant::now() + WAIT;
    let closed = loop {
        match ws.read() {
            Ok(Message::Close(frame)) => break frame.map(|f| u16::from(f.code)),
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                assert!(Instant::now() < until, "the connection stayed open");
            }
            Err(_) => break None,
        }
    };
    if let Some(code) = closed {
        assert_eq!(code, 1009, "close code");
    }
    assert!(rig.samples(1, Duration::from_millis(300)).is_empty());
    // The server goes on serving.
    let mut again = connect(rig.addr(), Some(&rig.origin())).unwrap();
    assert!(next_of(&mut again, "hello", WAIT).is_some());
}

#[test]
fn a_second_page_watches_while_the_first_demonstrates() {
    let rig = rig(None);
    let mut first = connect(rig.addr(), Some(&rig.origin())).unwrap();
    next_of(&mut first, "hello", WAIT).unwrap();
    send(&mut first, stroke(1000.0, 10.0, 3));
    assert_eq!(rig.samples(3, WAIT).len(), 3);
    let mut second = connect(rig.addr(), Some(&rig.origin())).unwrap();
    assert_eq!(
        next_of(&mut second, "hello", WAIT).unwrap()["role"],
        "watcher"
    );
    send(&mut second, stroke(500.0, 900.0, 3));
    let told = next_of(&mut second, "refused", WAIT).expect("told it watches");
    assert!(told["why"].as_str().unwrap().contains("watches"), "{told}");
    // A watcher does not command either.
    send(&mut second, json!({ "type": "mode", "mode": "hold" }));
    let refused = next_of(&mut second, "refused", WAIT).expect("a refusal");
    assert!(
        refused["why"].as_str().unwrap().contains("commands"),
        "{refused}"
    );
    assert!(rig.samples(1, Duration::from_millis(300)).is_empty());
    // The first page goes: the second may draw.
    first.close(None).unwrap();
    let until = Instant::now() + WAIT;
    let mut t = 600.0;
    let taken = loop {
        send(&mut second, stroke(t, 900.0, 1));
        t += 10.0;
        let got = rig.samples(1, Duration::from_millis(100));
        if let Some(s) = got.first() {
            break s.channels()[0];
        }
        assert!(Instant::now() < until, "the slot was never freed");
    };
    assert_eq!(taken, 900.0);
}

#[test]
fn the_rate_limit_drops_what_is_beyond_it_and_says_so() {
    let limits = rhythm_web::Limits {
        messages_per_s: 50.0,
        message_burst: 20.0,
        ..rhythm_web::Limits::default()
    };
    let rig = rig(Some(limits));
    let mut ws = connect(rig.addr(), Some(&rig.origin())).unwrap();
    next_of(&mut ws, "hello", WAIT).unwrap();
    let sent_from = Instant::now();
    for k in 0..200 {
        send(&mut ws, stroke(1000.0 + k as f64, k as f64, 1));
    }
    let elapsed = sent_from.elapsed().as_secs_f64();
    let refused = next_of(&mut ws, "refused", WAIT).expect("a rate notice");
    assert!(
        refused["why"].as_str().unwrap().contains("rate limit"),
        "{refused}"
    );
    let got = rig.samples(200, Duration::from_millis(500));
    // The burst, and the rate over the time the messages took to arrive (bounded by the
    // sending time plus the time to the notice).
    let most = 20.0 + 50.0 * (elapsed + WAIT.as_secs_f64());
    assert!(
        got.len() >= 20 && (got.len() as f64) <= most,
        "{} taken",
        got.len()
    );
    assert!(got.len() < 200, "nothing was dropped");
}

#[test]
fn commands_go_through_the_daemons_signed_control_path() {
    let rig = rig(None);
    let mut ws = connect(rig.addr(), Some(&rig.origin())).unwrap();
    next_of(&mut ws, "hello", WAIT).unwrap();
    // Nothing learned: the daemon refuses a replay, and says why.
    send(&mut ws, json!({ "type": "mode", "mode": "replay" }));
    let reply = next_of(&mut ws, "reply", WAIT).expect("a reply");
    assert_eq!(
        (reply["ok"].as_bool(), reply["code"].as_str()),
        (Some(false), Some("rejected")),
        "{reply}"
    );
    assert!(!reply["text"].as_str().unwrap().is_empty());
    send(&mut ws, json!({ "type": "mode", "mode": "hold" }));
    let reply = next_of(&mut ws, "reply", WAIT).expect("a reply");
    assert_eq!(reply["ok"], true, "{reply}");
    // A signed reply at all proves the key: the daemon answers nothing unsigned.
    send(&mut ws, json!({ "type": "set", "r": 1.2 }));
    let reply = next_of(&mut ws, "reply", WAIT).expect("a reply");
    assert_eq!(reply["what"], "set r=1.2", "{reply}");
    // Out of the slider's range: refused by the server, not sent.
    send(&mut ws, json!({ "type": "set", "omega": 3.0 }));
    let refused = next_of(&mut ws, "refused", WAIT).expect("a refusal");
    assert!(
        refused["why"].as_str().unwrap().contains("omega"),
        "{refused}"
    );
    // Commands sent back to back are answered in order, none dropped.
    send(&mut ws, json!({ "type": "mode", "mode": "hold" }));
    send(&mut ws, json!({ "type": "set", "r": 1.1 }));
    let first = next_of(&mut ws, "reply", WAIT).expect("a reply");
    let second = next_of(&mut ws, "reply", WAIT).expect("a reply");
    assert_eq!(
        (first["what"].as_str(), second["what"].as_str()),
        (Some("mode hold"), Some("set r=1.1"))
    );
    // GET /status is the daemon's status JSON.
    let status = get(rig.addr(), "/status");
    let v: Value = serde_json::from_str(&status).expect("JSON");
    assert_eq!(v["mode"], "hold");
}

/// The body of `GET path`.
fn get(addr: SocketAddr, path: &str) -> String {
    use std::io::{Read as _, Write as _};
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(WAIT)).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n").unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").unwrap();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    body.to_owned()
}
