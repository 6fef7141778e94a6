//! `rhythm web` in a real browser: headless Chromium, driven over the DevTools protocol, draws a
//! hand-like figure-8 on the page's drawing area with a finger (touch events) for a second and
//! then with mouse events, and the daemon's status
//! (over `GET /status`) must show that it locked and learned; the page's #replay button and Ω
//! slider must reach the daemon. The screenshot is kept in the test's output directory, and in
//! docs/figures/web.png when `RHYTHM_UPDATE_FIGURES` is set. Needs Chromium: `RHYTHM_CHROMIUM=/usr/bin/chromium` (`.ci/run` installs
//! Debian's `chromium` and sets it).

use std::io::{BufRead as _, BufReader, ErrorKind, Read as _, Write as _};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rhythm_daemon::status::Status;
use rhythm_signals::{HandMotion, HandParams, Shape};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::{self, Message, WebSocket};

/// A child process killed when the test ends, however it ends.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The first line of `stream` that contains `marker`, within `wait`; the rest is drained.
fn line_with(
    stream: impl std::io::Read + Send + 'static,
    marker: &'static str,
    wait: Duration,
) -> String {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if line.contains(marker) {
                let _ = tx.send(line);
            }
        }
    });
    rx.recv_timeout(wait)
        .unwrap_or_else(|_| panic!("no line with `{marker}` within {wait:?}"))
}

/// A DevTools client: one WebSocket to the browser, commands to one page's session.
struct Cdp {
    ws: WebSocket<TcpStream>,
    next: u64,
    session: Option<String>,
}

impl Cdp {
    fn connect(url: &str) -> Self {
        let addr = url
            .strip_prefix("ws://")
            .and_then(|r| r.split('/').next())
            .expect("a ws:// URL");
        let stream = TcpStream::connect(addr).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let (ws, _) = tungstenite::client(url, stream).expect("DevTools handshake");
        // Short reads from now on, so that every wait below is bounded by its own deadline.
        ws.get_ref()
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        Self {
            ws,
            next: 1,
            session: None,
        }
    }

    /// Sends `method` and waits (at most 20 s) for its result, skipping events.
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next;
        self.next += 1;
        let mut m = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            m["sessionId"] = json!(s);
        }
        self.ws.send(Message::text(m.to_string())).unwrap();
        let until = Instant::now() + Duration::from_secs(20);
        loop {
            assert!(Instant::now() < until, "no answer to {method}");
            match self.ws.read() {
                Ok(Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).unwrap();
                    if v["id"] == id {
                        assert!(v.get("error").is_none(), "{method}: {v}");
                        return v["result"].clone();
                    }
                }
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) => panic!("DevTools: {e}"),
            }
        }
    }

    /// The value of a JavaScript expression in the page.
    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "returnByValue": true }),
        );
        r["result"]["value"].clone()
    }

    /// The centre and size of an element, CSS px in the viewport.
    fn rect(&mut self, selector: &str) -> (f64, f64, f64, f64) {
        let v = self.eval(&format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); \
             return [r.left, r.top, r.width, r.height]; }})()"
        ));
        let f = |i: usize| v[i].as_f64().expect("a number");
        (f(0), f(1), f(2), f(3))
    }

    fn mouse(&mut self, kind: &str, x: f64, y: f64, buttons: u8) {
        self.call(
            "Input.dispatchMouseEvent",
            json!({ "type": kind, "x": x, "y": y, "button": "left", "buttons": buttons,
                    "clickCount": if kind == "mouseMoved" { 0 } else { 1 } }),
        );
    }

    /// A touch event of one finger at (x, y); `touchEnd` lifts it.
    fn touch(&mut self, kind: &str, (x, y): (f64, f64)) {
        let points = if kind == "touchEnd" {
            json!([])
        } else {
            json!([{ "x": x, "y": y, "id": 1 }])
        };
        self.call(
            "Input.dispatchTouchEvent",
            json!({ "type": kind, "touchPoints": points }),
        );
    }

    fn click(&mut self, x: f64, y: f64) {
        self.mouse("mousePressed", x, y, 1);
        self.mouse("mouseReleased", x, y, 0);
    }
}

/// `GET /status` of the page.
fn status(addr: SocketAddr) -> Status {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(s, "GET /status HTTP/1.1\r\nHost: {addr}\r\n\r\n").unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").expect("an HTTP response");
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    serde_json::from_str(body).expect("a daemon status")
}

/// Standard base64 (the screenshot).
fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for v in text.bytes().filter_map(value) {
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

fn keep(path: &Path, bytes: &[u8]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let tmp = path.with_extension("png.tmp");
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[test]
#[ignore = "needs chromium; .ci/run provides it"]
fn a_figure8_drawn_in_chromium_is_learned_replayed_and_modulated() {
    let chromium = std::env::var("RHYTHM_CHROMIUM").unwrap_or_else(|_| {
        panic!(
            "set RHYTHM_CHROMIUM to a Chromium binary (apt-get install -y chromium; \
             RHYTHM_CHROMIUM=/usr/bin/chromium), as .ci/run does"
        )
    });
    let dir = tempfile::tempdir().unwrap();
    let mut web = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(["web", "--listen", "127.0.0.1:0", "--out"])
        .arg(dir.path().join("out"))
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = web.stdout.take().unwrap();
    let web = Killed(web);
    let line = line_with(stdout, "rhythm web: open http://", Duration::from_secs(30));
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap()
        .to_owned();
    let addr: SocketAddr = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .parse()
        .unwrap();
    assert!(addr.ip().is_loopback());

    let profile = dir.path().join("chromium-profile");
    let mut browser = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--remote-debugging-address=127.0.0.1",
            "--remote-debugging-port=0",
            "--window-size=1200,900",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("about:blank")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{chromium}: {e}"));
    let stderr = browser.stderr.take().unwrap();
    let _browser = Killed(browser);
    let line = line_with(
        stderr,
        "DevTools listening on ws://",
        Duration::from_secs(60),
    );
    let devtools = line.split_whitespace().last().unwrap().to_owned();
    assert!(devtools.starts_with("ws://127.0.0.1:"), "{devtools}");

    let mut cdp = Cdp::connect(&devtools);
    let target = cdp.call("Target.createTarget", json!({ "url": url }));
    let session = cdp.call(
        "Target.attachToTarget",
        json!({ "targetId": target["targetId"], "flatten": true }),
    );
    cdp.session = Some(session["sessionId"].as_str().unwrap().to_owned());
    cdp.call(
        "Emulation.setDeviceMetricsOverride",
        json!({ "width": 1200, "height": 900, "deviceScaleFactor": 1, "mobile": false }),
    );
    let until = Instant::now() + Duration::from_secs(20);
    while cdp.eval("document.getElementById('role') && document.getElementById('role').textContent")
        != "you demonstrate"
    {
        assert!(Instant::now() < until, "the page never connected");
        std::thread::sleep(Duration::from_millis(100));
    }

    // A hand-like figure-8 (1 Hz ± 5 %, 150 px ± 10 %), 60 mouse events a second, for at least
    // 15 s and until every clock has been locked for 3 s (at most 60 s).
    let (left, top, width, height) = cdp.rect("#demonstrate");
    let (cx, cy) = (left + width / 2.0, top + height / 2.0);
    let motion = HandMotion::new(Shape::Figure8, HandParams::default(), 11).unwrap();
    let at = |t: f64| {
        let [x, y] = motion.sample(t);
        (cx + x, cy - y)
    };
    // A finger first: one second of the figure-8 as touch events (the page takes pointer events
    // of every kind), then it lifts; every sample reaches the daemon.
    cdp.call(
        "Emulation.setTouchEmulationEnabled",
        json!({ "enabled": true, "maxTouchPoints": 1 }),
    );
    let input = |s: &Status| s.ports.map(|p| p.input).unwrap_or_default();
    let before = input(&status(addr)).ok;
    let touch_start = Instant::now();
    cdp.touch("touchStart", at(0.0));
    for k in 1..=60u32 {
        let due = Duration::from_secs_f64(f64::from(k) / 60.0);
        if let Some(wait) = due.checked_sub(touch_start.elapsed()) {
            std::thread::sleep(wait);
        }
        cdp.touch("touchMove", at(touch_start.elapsed().as_secs_f64()));
    }
    cdp.touch("touchEnd", (0.0, 0.0));
    cdp.call(
        "Emulation.setTouchEmulationEnabled",
        json!({ "enabled": false }),
    );
    let until = Instant::now() + Duration::from_secs(5);
    loop {
        let s = status(addr);
        if input(&s).ok >= before + 40 {
            assert_eq!(input(&s).refused, 0, "a touch sample was refused: {s}");
            break;
        }
        assert!(
            Instant::now() < until,
            "the touch stroke did not arrive: {s}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    let (x, y) = at(0.0);
    cdp.mouse("mousePressed", x, y, 1);
    let start = Instant::now();
    let mut k = 0u32;
    let mut next_status = 1.0;
    let mut locked_since: Option<f64> = None;
    let mut first_lock: Option<f64> = None;
    loop {
        k += 1;
        // 60 events a second, each where the hand is at the time it is sent: a slow round
        // trip makes fewer events, never a slower figure-8.
        let due = Duration::from_secs_f64(f64::from(k) / 60.0);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        let t = start.elapsed().as_secs_f64();
        let (x, y) = at(t);
        cdp.mouse("mouseMoved", x, y, 1);
        if t >= next_status {
            next_status += 0.5;
            let s = status(addr);
            if s.all_locked() {
                first_lock.get_or_insert(t);
                locked_since.get_or_insert(t);
            } else {
                locked_since = None;
            }
            if t >= 15.0 && locked_since.is_some_and(|l| t - l >= 3.0) {
                break;
            }
            assert!(t < 60.0, "not locked for 3 s within 60 s of drawing: {s}");
        }
    }
    let drawn = start.elapsed().as_secs_f64();
    let (x, y) = at(drawn);
    cdp.mouse("mouseReleased", x, y, 0);
    let learned = status(addr);
    assert!(learned.all_locked(), "{learned}");
    assert!(learned.learned, "{learned}");
    assert_eq!(learned.mode, "learn", "{learned}");
    // The demonstration arrived as a feeder's: no sample refused.
    let ports = learned.ports.expect("the ports' counts");
    assert_eq!(ports.input.refused, 0, "{learned}");
    // #replay, clicked.
    let (l, t, w, h) = cdp.rect("#replay");
    cdp.click(l + w / 2.0, t + h / 2.0);
    let until = Instant::now() + Duration::from_secs(5);
    let replaying = loop {
        let s = status(addr);
        if s.mode == "replay" {
            break s;
        }
        assert!(Instant::now() < until, "not replaying: {s}");
        std::thread::sleep(Duration::from_millis(100));
    };
    // The replay runs at the tempo of the last locked periods; the demonstration's own Ω is its
    // mean over the last 2 s drawn (its tempo wanders by ± 5 % over 4 to 20 cycles, and the
    // learner follows it).
    let base = replaying.omega[0];
    let omega_drawn = (motion.phase(drawn) - motion.phase(drawn - 2.0)) / 2.0;
    eprintln!(
        "web e2e: locked {:.1} s after the first stroke, drew {drawn:.1} s; Ω replayed {base} \
         rad/s, drawn {omega_drawn:.4} rad/s ({:+.2} %); input port {:?}, {:?}",
        first_lock.unwrap(),
        100.0 * (base / omega_drawn - 1.0),
        ports.input,
        learned.input
    );
    assert!(
        (base / omega_drawn - 1.0).abs() < 0.05,
        "Ω replayed {base}, drawn {omega_drawn}"
    );

    // The Ω slider, clicked at 80 % of its width.
    let (l, t, w, h) = cdp.rect("#omega");
    cdp.click(l + 0.8 * w, t + h / 2.0);
    let factor = cdp
        .eval("Number(document.getElementById('omega').value)")
        .as_f64()
        .unwrap();
    assert!((1.4..=2.0).contains(&factor), "slider at ×{factor}");
    let want = factor * base;
    let until = Instant::now() + Duration::from_secs(5);
    let modulated = loop {
        let s = status(addr);
        let omega = s.omega.first().copied().unwrap_or(0.0);
        if (omega / want - 1.0).abs() < 0.005 {
            break s;
        }
        assert!(
            Instant::now() < until,
            "Ω {omega} rad/s, asked ×{factor} of {base} = {want}: {s}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(modulated.mode, "replay");
    let until = Instant::now() + Duration::from_secs(5);
    loop {
        let shown = cdp.eval("document.getElementById('replies').textContent");
        let set = format!("set omega ×{factor}");
        if shown
            .as_str()
            .is_some_and(|s| s.contains("mode replay: ok") && s.contains(&set))
        {
            break;
        }
        assert!(
            Instant::now() < until,
            "the page does not show the replies: {shown}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    eprintln!(
        "web e2e: replay at Ω {base} rad/s; slider ×{factor} → Ω {}",
        modulated.omega[0]
    );

    // Two seconds of the modulated replay on the page, then the picture.
    std::thread::sleep(Duration::from_secs(2));
    let shot = cdp.call("Page.captureScreenshot", json!({ "format": "png" }));
    let png = base64(shot["data"].as_str().unwrap());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("web");
    keep(&out.join("web.png"), &png);
    if std::env::var_os("RHYTHM_UPDATE_FIGURES").is_some() {
        keep(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures/web.png"),
            &png,
        );
    }
    eprintln!("web e2e: screenshot {}", out.join("web.png").display());
    drop(web);
}

#[test]
fn daemon_web_serves_the_page_and_the_daemons_status() {
    let dir = tempfile::tempdir().unwrap();
    let mut daemon = Command::new(env!("CARGO_BIN_EXE_rhythm"))
        .args(["daemon", "--web", "127.0.0.1:0"])
        .args(["--set", "daemon.net.input=127.0.0.1:0"])
        .args(["--set", "daemon.net.control=127.0.0.1:0"])
        .args(["--set", "daemon.net.joint_state=127.0.0.1:0"])
        .arg("--set")
        .arg(format!(
            "daemon.store.dir={}",
            dir.path().join("store").display()
        ))
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = daemon.stdout.take().unwrap();
    let _daemon = Killed(daemon);
    let line = line_with(stdout, "rhythm web: open http://", Duration::from_secs(30));
    let addr: SocketAddr = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap()
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .parse()
        .unwrap();
    let s = status(addr);
    assert_eq!((s.mode.as_str(), s.learned), ("learn", false), "{s}");
    // The page itself, with its parts.
    let mut c = TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(c, "GET / HTTP/1.1\r\nHost: {addr}\r\n\r\n").unwrap();
    let mut page = String::new();
    c.read_to_string(&mut page).unwrap();
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.contains("id=\"demonstrate\"") && page.contains("id=\"replay\""));
}
