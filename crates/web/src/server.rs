//! The page's server on its own thread (a current-thread tokio runtime): HTTP requests for the
//! page and `/status`, and one task per WebSocket that takes the page's pointer and commands and
//! sends it the live view, the status and each reply. Every wait is bounded, and a page that
//! stops reading loses its connection, never anyone else's time.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::{SinkExt as _, StreamExt as _};
use serde_json::{Value, json};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, Semaphore, broadcast, mpsc};
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::protocol::{CloseFrame, Role as WsRole, WebSocketConfig};
use tokio_tungstenite::tungstenite::{Error as WsError, Message};

use crate::control::ControlPath;
use crate::guard::{Bucket, Role, Slot, host_allowed, origin_allowed};
use crate::http::{self, Head};
use crate::pointer::PointerFeed;
use crate::protocol::{ClientMessage, DeviceClock, mode_of, parse};

/// The bounds of the page's traffic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest WebSocket message (and frame), bytes.
    pub max_message: usize,
    /// Messages per second per page, on average.
    pub messages_per_s: f64,
    /// Messages at once.
    pub message_burst: f64,
    /// Pointer samples per second per page, on average.
    pub samples_per_s: f64,
    /// Pointer samples at once.
    pub sample_burst: f64,
    /// Connections at once (HTTP and WebSocket).
    pub connections: usize,
    /// A demonstrator that has not drawn for this long lets another page draw.
    pub idle: Duration,
    /// Longest wait for a request head, or for a page to take a message.
    pub io_timeout: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_message: 16 * 1024,
            messages_per_s: 200.0,
            message_burst: 100.0,
            samples_per_s: 2000.0,
            sample_burst: 500.0,
            connections: 32,
            idle: Duration::from_secs(10),
            io_timeout: Duration::from_secs(2),
        }
    }
}

/// What every connection shares.
pub struct Shared {
    /// The listening port (for the Host and Origin checks).
    pub port: u16,
    /// Host names served beside IP literals and localhost.
    pub names: Vec<String>,
    /// The bounds.
    pub limits: Limits,
    /// The daemon's control path.
    pub control: Arc<ControlPath>,
    /// Live view and status messages for every page.
    pub live: broadcast::Sender<Arc<str>>,
    /// The demonstrator.
    pub slot: Mutex<Slot>,
    /// The demonstration's device clock, and the page it was last placed for.
    pub clock: Mutex<(DeviceClock, Option<u64>)>,
    /// Where the demonstrator's samples go.
    pub pointer: PointerFeed,
    /// The server's clock.
    pub epoch: Instant,
    next_id: AtomicU64,
    /// Messages refused for the rate limit (all pages).
    pub rate_refused: AtomicU64,
}

impl Shared {
    /// Everything the connections share.
    pub fn new(
        port: u16,
        names: Vec<String>,
        limits: Limits,
        control: Arc<ControlPath>,
        live: broadcast::Sender<Arc<str>>,
        pointer: PointerFeed,
    ) -> Self {
        Self {
            port,
            names,
            slot: Mutex::new(Slot::new(limits.idle.as_nanos() as u64)),
            limits,
            control,
            live,
            clock: Mutex::new((DeviceClock::new(), None)),
            pointer,
            epoch: Instant::now(),
            next_id: AtomicU64::new(1),
            rate_refused: AtomicU64::new(0),
        }
    }

    fn now_ns(&self) -> u64 {
        self.epoch.elapsed().as_nanos() as u64
    }

    fn slot(&self) -> std::sync::MutexGuard<'_, Slot> {
        self.slot
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// Commands of one page waiting for the daemon at most.
const COMMANDS_WAITING: usize = 4;

/// Accepts connections until `stop` is notified.
pub async fn serve(listener: TcpListener, shared: Arc<Shared>, stop: Arc<Notify>) {
    let permits = Arc::new(Semaphore::new(shared.limits.connections));
    let status = tokio::spawn(poll_status(shared.clone()));
    loop {
        tokio::select! {
            _ = stop.notified() => break,
            accepted = listener.accept() => {
                let Ok((stream, peer)) = accepted else { continue };
                let Ok(permit) = permits.clone().try_acquire_owned() else {
                    tokio::spawn(async move {
                        let mut stream = stream;
                        let _ = http::error(&mut stream, "503 Service Unavailable",
                            "too many connections").await;
                    });
                    continue;
                };
                let shared = shared.clone();
                tokio::spawn(async move {
                    connection(stream, peer, shared).await;
                    drop(permit);
                });
            }
        }
    }
    status.abort();
}

/// Sends every page the daemon's status four times a second, while any page listens.
async fn poll_status(shared: Arc<Shared>) {
    let mut every = tokio::time::interval(Duration::from_millis(250));
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        every.tick().await;
        if shared.live.receiver_count() == 0 {
            continue;
        }
        let control = shared.control.clone();
        let status = tokio::task::spawn_blocking(move || control.status()).await;
        let message = match status {
            Ok(Ok(text)) => match serde_json::from_str::<rhythm_daemon::status::Status>(&text) {
                Ok(v) => json!({ "type": "status", "status": v }),
                Err(e) => json!({ "type": "status", "status": null, "error": e.to_string() }),
            },
            Ok(Err(e)) => json!({ "type": "status", "status": null, "error": e }),
            Err(e) => json!({ "type": "status", "status": null, "error": e.to_string() }),
        };
        let _ = shared.live.send(Arc::from(message.to_string()));
    }
}

async fn connection(mut stream: TcpStream, peer: SocketAddr, shared: Arc<Shared>) {
    let timeout = shared.limits.io_timeout;
    let head = match tokio::time::timeout(timeout, http::read_head(&mut stream)).await {
        Ok(Ok(head)) => head,
        Ok(Err(e)) => {
            let _ = http::error(&mut stream, "400 Bad Request", &e.to_string()).await;
            return;
        }
        Err(_) => return,
    };
    let host_ok = head
        .host
        .as_deref()
        .is_some_and(|h| host_allowed(h, shared.port, &shared.names));
    if !host_ok {
        tracing::info!(%peer, host = ?head.host, "web: refused a request for another host");
        let _ = http::error(
            &mut stream,
            "421 Misdirected Request",
            "this server answers to its own address only (add a host name with --origin)",
        )
        .await;
        return;
    }
    if head.method != "GET" {
        let _ = http::error(&mut stream, "405 Method Not Allowed", "GET only").await;
        return;
    }
    let _ = match head.path.as_str() {
        "/" | "/index.html" => {
            http::respond(
                &mut stream,
                "200 OK",
                "text/html; charset=utf-8",
                http::INDEX_HTML.as_bytes(),
            )
            .await
        }
        "/app.js" => {
            http::respond(
                &mut stream,
                "200 OK",
                "text/javascript; charset=utf-8",
                http::APP_JS.as_bytes(),
            )
            .await
        }
        "/style.css" => {
            http::respond(
                &mut stream,
                "200 OK",
                "text/css; charset=utf-8",
                http::STYLE_CSS.as_bytes(),
            )
            .await
        }
        "/status" => {
            let control = shared.control.clone();
            match tokio::task::spawn_blocking(move || control.status()).await {
                Ok(Ok(text)) => {
                    http::respond(&mut stream, "200 OK", "application/json", text.as_bytes()).await
                }
                Ok(Err(e)) => http::error(&mut stream, "502 Bad Gateway", &e).await,
                Err(e) => {
                    http::error(&mut stream, "500 Internal Server Error", &e.to_string()).await
                }
            }
        }
        "/ws" => {
            websocket(stream, peer, head, shared).await;
            Ok(())
        }
        _ => http::error(&mut stream, "404 Not Found", "no such page").await,
    };
}

async fn websocket(mut stream: TcpStream, peer: SocketAddr, head: Head, shared: Arc<Shared>) {
    if !origin_allowed(head.origin.as_deref(), shared.port, &shared.names) {
        tracing::info!(%peer, origin = ?head.origin, "web: refused a WebSocket from another origin");
        let _ = http::error(&mut stream, "403 Forbidden", "this page's own origin only").await;
        return;
    }
    let response = match http::upgrade_response(&head) {
        Ok(r) => r,
        Err(why) => {
            let _ = http::error(&mut stream, "400 Bad Request", why).await;
            return;
        }
    };
    use tokio::io::AsyncWriteExt as _;
    if stream.write_all(response.as_bytes()).await.is_err() {
        return;
    }
    let config = WebSocketConfig::default()
        .max_message_size(Some(shared.limits.max_message))
        .max_frame_size(Some(shared.limits.max_message));
    let ws = WebSocketStream::from_raw_socket(stream, WsRole::Server, Some(config)).await;
    let id = shared.next_id.fetch_add(1, Ordering::Relaxed);
    client(ws, id, &shared).await;
    shared.slot().leave(id);
}

type Sink = futures_util::stream::SplitSink<WebSocketStream<TcpStream>, Message>;

/// Sends one message within `timeout`; false if the page is gone or did not take it in time.
async fn send(tx: &mut Sink, timeout: Duration, m: Message) -> bool {
    matches!(tokio::time::timeout(timeout, tx.send(m)).await, Ok(Ok(())))
}

fn text(v: &Value) -> Message {
    Message::text(v.to_string())
}

/// A page's notice: why something it sent was not taken.
fn refused(why: &str) -> Value {
    json!({ "type": "refused", "why": why })
}

async fn client(ws: WebSocketStream<TcpStream>, id: u64, shared: &Arc<Shared>) {
    let (mut tx, mut rx) = ws.split();
    let mut live = shared.live.subscribe();
    let (reply_tx, mut reply_rx) = mpsc::channel::<Value>(8);
    // A page's commands go to the daemon one after the other, in the order sent.
    let (commands, mut queued) = mpsc::channel::<ClientMessage>(COMMANDS_WAITING);
    let control = shared.control.clone();
    let worker = tokio::spawn(async move {
        while let Some(message) = queued.recv().await {
            let control = control.clone();
            let answer = tokio::task::spawn_blocking(move || match message {
                ClientMessage::Mode { mode } => match mode_of(&mode) {
                    Some(m) => control.mode(m),
                    None => refused("unknown mode"),
                },
                ClientMessage::Set { omega, r, g } => control.set(omega, r, g),
                _ => refused("not a command"),
            })
            .await
            .unwrap_or_else(|e| refused(&e.to_string()));
            if reply_tx.send(answer).await.is_err() {
                break;
            }
        }
    });
    let limits = shared.limits;
    let now = shared.now_ns();
    let mut messages = Bucket::new(limits.messages_per_s, limits.message_burst, now);
    let mut samples = Bucket::new(limits.samples_per_s, limits.sample_burst, now);
    let mut last_notice: Option<u64> = None;
    let mut role = shared.slot().role(id, now);
    let hello = json!({
        "type": "hello", "role": role, "id": id,
        "limits": { "max_message": limits.max_message, "messages_per_s": limits.messages_per_s,
                    "samples_per_s": limits.samples_per_s },
    });
    let timeout = limits.io_timeout;
    if !send(&mut tx, timeout, text(&hello)).await {
        return;
    }
    loop {
        let out: Option<Message> = tokio::select! {
            m = rx.next() => match m {
                None | Some(Ok(Message::Close(_))) => break,
                Some(Err(WsError::Capacity(e))) => {
                    tracing::info!(id, "web: a page sent too large a message: {e}");
                    let frame = CloseFrame { code: CloseCode::Size, reason: "message too large".into() };
                    let _ = send(&mut tx, timeout, Message::Close(Some(frame))).await;
                    break;
                }
                Some(Err(_)) => break,
                Some(Ok(Message::Text(t))) => {
                    let now = shared.now_ns();
                    if !messages.take(1.0, now) {
                        shared.rate_refused.fetch_add(1, Ordering::Relaxed);
                        notice(&mut last_notice, now, "rate limit: message dropped")
                    } else {
                        handle(t.as_str(), id, now, shared, &mut samples, &mut role,
                               &mut last_notice, &commands)
                    }
                }
                Some(Ok(Message::Binary(_))) => Some(text(&refused("text frames only"))),
                Some(Ok(_)) => None,
            },
            b = live.recv() => match b {
                Ok(m) => Some(Message::text(m.as_ref())),
                Err(broadcast::error::RecvError::Lagged(_)) => None,
                Err(broadcast::error::RecvError::Closed) => break,
            },
            Some(v) = reply_rx.recv() => Some(text(&v)),
        };
        if let Some(m) = out
            && !send(&mut tx, timeout, m).await
        {
            break;
        }
    }
    worker.abort();
}

/// A notice at most once a second, so that refusals cannot flood the page.
fn notice(last: &mut Option<u64>, now: u64, why: &str) -> Option<Message> {
    if last.is_some_and(|l| now.saturating_sub(l) < 1_000_000_000) {
        return None;
    }
    *last = Some(now);
    Some(text(&refused(why)))
}

#[allow(clippy::too_many_arguments)]
fn handle(
    t: &str,
    id: u64,
    now: u64,
    shared: &Arc<Shared>,
    samples: &mut Bucket,
    role: &mut Role,
    last_notice: &mut Option<u64>,
    commands: &mpsc::Sender<ClientMessage>,
) -> Option<Message> {
    let message = match parse(t) {
        Ok(m) => m,
        Err(e) => return Some(text(&refused(&e.to_string()))),
    };
    match message {
        ClientMessage::Pointer { samples: points } => {
            if !samples.take(points.len() as f64, now) {
                shared.rate_refused.fetch_add(1, Ordering::Relaxed);
                return notice(last_notice, now, "rate limit: pointer samples dropped");
            }
            let now_role = shared.slot().draw(id, now);
            let changed = now_role != *role;
            *role = now_role;
            if now_role == Role::Watcher {
                let why = "another page is demonstrating: this one watches";
                return if changed {
                    Some(text(
                        &json!({ "type": "role", "role": now_role, "why": why }),
                    ))
                } else {
                    notice(last_notice, now, why)
                };
            }
            {
                let mut clock = shared
                    .clock
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                if clock.1 != Some(id) {
                    clock.0.new_session();
                    clock.1 = Some(id);
                }
                for [page_ms, x, y] in points {
                    if let Some(t) = clock.0.place(page_ms, now) {
                        shared.pointer.push((t, x, y));
                    }
                }
            }
            changed.then(|| text(&json!({ "type": "role", "role": now_role })))
        }
        // The demonstration pauses: no sample until the pointer is down again, and the daemon
        // holds the last one, then calls the input stale (a gap is never bridged).
        ClientMessage::Up => None,
        ClientMessage::Mode { .. } | ClientMessage::Set { .. } => {
            if shared.slot().role(id, now) == Role::Watcher {
                return Some(text(&refused(
                    "another page is demonstrating and commands: this one watches",
                )));
            }
            match commands.try_send(message) {
                Ok(()) => {}
                Err(_) => {
                    return Some(text(&refused(&format!(
                        "{COMMANDS_WAITING} commands are waiting for the daemon already: \
                         this one was dropped"
                    ))));
                }
            }
            None
        }
    }
}
