//! The live view: a Foxglove WebSocket server (the official `foxglove` crate) carrying the
//! recording's channels, fed by the recorder thread, never by the loop.
//!
//! The server runs on a thread of its own (a single-threaded tokio runtime). Each client has a
//! bounded queue of `[daemon.foxglove] backlog` messages; a client that falls behind loses its
//! oldest messages, so neither a slow client nor many clients can hold memory or slow the
//! recorder (and the loop only ever offers ticks to the recorder with `try_send`). The server
//! advertises no capability: clients can subscribe, not publish, set parameters or call services.

use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;

use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use crate::channels::Channel;

/// Why the live server could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// A channel could not be created.
    #[error("Foxglove channel {topic}: {message}")]
    Channel {
        /// Its topic.
        topic: String,
        /// What went wrong.
        message: String,
    },
    /// The server could not bind or start.
    #[error("Foxglove server on {addr}: {message}")]
    Start {
        /// The address asked for.
        addr: SocketAddr,
        /// What went wrong.
        message: String,
    },
}

/// A running Foxglove WebSocket server; stopped when dropped.
pub struct Live {
    channels: Vec<Arc<RawChannel>>,
    addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
    server: Arc<std::sync::Mutex<Option<foxglove::WebSocketServerHandle>>>,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Live").field("addr", &self.addr).finish()
    }
}

impl Live {
    /// Starts a server on `addr` (port 0: any free port) with `channels`, `backlog` messages
    /// queued per client.
    pub fn start(
        addr: SocketAddr,
        backlog: usize,
        channels: &[Channel],
    ) -> Result<Self, LiveError> {
        let context = Context::new();
        let raw = channels
            .iter()
            .map(|c| {
                context
                    .channel_builder(c.topic)
                    .message_encoding("json")
                    .schema(Schema::new(
                        c.schema_name,
                        "jsonschema",
                        c.schema.clone().into_bytes(),
                    ))
                    .build_raw()
                    .map_err(|e| LiveError::Channel {
                        topic: c.topic.to_owned(),
                        message: e.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let start = |message: String| LiveError::Start { addr, message };
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| start(e.to_string()))?;
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let server = Arc::new(std::sync::Mutex::new(None));
        let held = server.clone();
        let thread = std::thread::Builder::new()
            .name("rhythm-foxglove".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let started = WebSocketServer::new()
                        .name("rhythm")
                        .bind(addr.ip().to_string(), addr.port())
                        .context(&context)
                        .message_backlog_size(backlog)
                        .start()
                        .await;
                    match started {
                        Ok(handle) => {
                            let port = handle.port();
                            if let Ok(mut h) = held.lock() {
                                *h = Some(handle);
                            }
                            let _ = ready_tx.send(Ok(port));
                        }
                        Err(e) => {
                            let _ = ready_tx.send(Err(e.to_string()));
                            return;
                        }
                    }
                    let _ = stop_rx.await;
                    let handle = held.lock().ok().and_then(|mut h| h.take());
                    if let Some(handle) = handle {
                        handle.stop().wait().await;
                    }
                });
            })
            .map_err(|e| start(e.to_string()))?;
        let port = match ready_rx.recv() {
            Ok(Ok(port)) => port,
            Ok(Err(message)) => {
                let _ = thread.join();
                return Err(start(message));
            }
            Err(_) => {
                let _ = thread.join();
                return Err(start("the server thread ended".into()));
            }
        };
        Ok(Self {
            channels: raw,
            addr: SocketAddr::new(addr.ip(), port),
            stop: Some(stop_tx),
            thread: Some(thread),
            server,
        })
    }

    /// The address the server listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.server
            .lock()
            .ok()
            .and_then(|h| h.as_ref().map(|h| h.client_count()))
            .unwrap_or(0)
    }

    /// Sends `data` on channel `index` to every client subscribed to it, stamped `time` (ns
    /// since the UNIX epoch). Never waits for a client.
    pub fn log(&self, index: usize, data: &[u8], time: u64) {
        if let Some(channel) = self.channels.get(index) {
            channel.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(time),
                },
            );
        }
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
