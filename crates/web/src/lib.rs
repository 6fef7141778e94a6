//! The browser page of `rhythm web` and `rhythm daemon --web`: draw the demonstration with a
//! mouse, a pen or a finger, watch the learner and the arm live, and command the daemon.
//!
//! ```text
//!  page ──WebSocket: pointer [t, x, y]──▶ server ──InputSample (UDP)──▶ daemon input port
//!       ──WebSocket: mode / set────────▶        ──Control, signed────▶ daemon control port
//!       ◀─live view, status, replies───        ◀─Reply──────────────
//!                                              ◀─TickRecord (tap)─── daemon loop (try_send)
//! ```
//!
//! * [`http`] reads one bounded request head and serves the embedded page (`/`, `/app.js`), the
//!   daemon's status JSON (`/status`, as `rhythm ctl status --json` prints it) and the WebSocket
//!   handshake (`/ws`).
//! * [`guard`] holds the bounds: only this server's own Host and Origin, a token bucket per
//!   page for messages and for pointer samples, one demonstrator at a time.
//! * [`protocol`] is the JSON the page sends, checked value by value, and the device clock the
//!   pointer's event times are placed on.
//! * [`pointer`] sends the demonstrator's samples through the feed crate's `Outlet` and
//!   `SenderThread`, as `rhythm feed` does: device [`WebConfig::device`], channel 0 x and channel 1 y
//!   (CSS px from the drawing area's lower-left corner, y up).
//! * [`control`] signs the page's commands with the key the server holds.
//! * [`live`] turns the daemon's tick records into the page's view.
//! * [`server`] runs it all on one thread of its own; nothing runs on the daemon's loop thread
//!   but the tap's `try_send`.

pub mod control;
pub mod guard;
pub mod http;
pub mod live;
pub mod pointer;
pub mod protocol;
pub mod server;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use crossbeam_channel::Receiver;
use rhythm_daemon::TickRecord;
use rhythm_robot::RobotModel;
use rhythm_wire::ControlKey;
use tokio::sync::{Notify, broadcast};

pub use server::Limits;

/// The page's default port (`rhythm web` listens on 127.0.0.1:8040 unless told otherwise).
pub const DEFAULT_PORT: u16 = 8040;

/// The device number of the page's samples in `[daemon.input] dofs`.
pub const DEFAULT_DEVICE: u16 = 1;

/// What the page serves and where it sends.
#[derive(Debug, Clone)]
pub struct WebConfig {
    /// Where the page is served.
    pub listen: SocketAddr,
    /// The daemon's input port.
    pub input: SocketAddr,
    /// The daemon's control port.
    pub control: SocketAddr,
    /// The daemon's control key, if it has one (never sent to a page).
    pub key: Option<ControlKey>,
    /// The device number of the samples.
    pub device: u16,
    /// Host names the page is served under beside IP literals and `localhost`.
    pub names: Vec<String>,
    /// The arm drawn.
    pub model: RobotModel,
    /// The bounds.
    pub limits: Limits,
}

impl WebConfig {
    /// The page on `listen` for the daemon at `input` and `control`, the HOAP-2 drawn.
    pub fn new(listen: SocketAddr, input: SocketAddr, control: SocketAddr) -> Self {
        Self {
            listen,
            input,
            control,
            key: None,
            device: DEFAULT_DEVICE,
            names: Vec::new(),
            model: RobotModel::hoap2(),
            limits: Limits::default(),
        }
    }
}

/// Why the page could not start.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// The listening socket.
    #[error("cannot serve the page on {addr}: {source}{hint}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: std::io::Error,
        /// Advice.
        hint: &'static str,
    },
    /// The feed of pointer samples.
    #[error("the page's feed: {0}")]
    Feed(#[from] rhythm_feed::send::sender::StartError),
    /// A thread or the runtime.
    #[error("the page's server: {0}")]
    Thread(std::io::Error),
}

/// A daemon's address as a sender on this machine reaches it: an unspecified address (0.0.0.0,
/// ::) is reached on loopback.
pub fn reachable(addr: SocketAddr) -> SocketAddr {
    if addr.ip().is_unspecified() {
        let ip = match addr.ip() {
            IpAddr::V4(_) => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(_) => IpAddr::V6(std::net::Ipv6Addr::LOCALHOST),
        };
        SocketAddr::new(ip, addr.port())
    } else {
        addr
    }
}

/// The page's server, its socket bound.
#[derive(Debug)]
pub struct Web {
    listener: std::net::TcpListener,
    config: WebConfig,
}

impl Web {
    /// Binds the page's socket (an error names the address).
    pub fn bind(config: WebConfig) -> Result<Self, WebError> {
        let addr = config.listen;
        let listener = std::net::TcpListener::bind(addr).map_err(|source| WebError::Bind {
            addr,
            hint: if source.kind() == std::io::ErrorKind::AddrInUse {
                " — is another `rhythm web` running? Give this one another port with --listen"
            } else {
                ""
            },
            source,
        })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| WebError::Bind {
                addr,
                source,
                hint: "",
            })?;
        Ok(Self { listener, config })
    }

    /// The address served (with the port the OS chose for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.listener.local_addr().unwrap_or(self.config.listen)
    }

    /// Starts serving; `tap` (from [`rhythm_daemon::Daemon::tap`]) feeds the live view.
    pub fn spawn(self, tap: Option<Receiver<TickRecord>>) -> Result<WebHandle, WebError> {
        let addr = self.local_addr();
        let config = self.config;
        let pointer = pointer::PointerFeed::start(reachable(config.input), config.device)?;
        let control = Arc::new(control::ControlPath::new(
            reachable(config.control),
            config.key,
        ));
        let (live_tx, _) = broadcast::channel(64);
        let stop_flag = Arc::new(AtomicBool::new(false));
        let live = match tap {
            Some(tap) => {
                let (out, stop, model) = (live_tx.clone(), stop_flag.clone(), config.model);
                Some(
                    std::thread::Builder::new()
                        .name("rhythm-web-live".into())
                        .spawn(move || live::run(tap, model, out, stop))
                        .map_err(WebError::Thread)?,
                )
            }
            None => None,
        };
        let shared = Arc::new(server::Shared::new(
            addr.port(),
            config.names,
            config.limits,
            control,
            live_tx,
            pointer,
        ));
        let stop = Arc::new(Notify::new());
        let stop_server = stop.clone();
        let listener = self.listener;
        let thread = std::thread::Builder::new()
            .name("rhythm-web".into())
            .spawn(move || -> std::io::Result<()> {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()?;
                rt.block_on(async move {
                    let listener = tokio::net::TcpListener::from_std(listener)?;
                    server::serve(listener, shared, stop_server).await;
                    Ok(())
                })
            })
            .map_err(WebError::Thread)?;
        tracing::info!(%addr, "web page served");
        Ok(WebHandle {
            addr,
            stop,
            stop_flag,
            thread: Some(thread),
            live,
        })
    }
}

/// The running page.
#[derive(Debug)]
pub struct WebHandle {
    addr: SocketAddr,
    stop: Arc<Notify>,
    stop_flag: Arc<AtomicBool>,
    thread: Option<JoinHandle<std::io::Result<()>>>,
    live: Option<JoinHandle<()>>,
}

impl WebHandle {
    /// The address served.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Stops serving and waits for the threads.
    pub fn shutdown(mut self) {
        self.stop_all();
    }

    fn stop_all(&mut self) {
        self.stop_flag.store(true, Ordering::Relaxed);
        self.stop.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        if let Some(t) = self.live.take() {
            let _ = t.join();
        }
    }
}

impl Drop for WebHandle {
    fn drop(&mut self) {
        self.stop_all();
    }
}
