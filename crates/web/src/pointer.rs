//! The demonstrator's pointer samples on their way to the daemon: a thread that pushes each
//! through a feed [`Outlet`] (numbered, stamped with its device time) into the [`SenderThread`] that
//! sends them as `InputSample` datagrams, exactly as `rhythm feed` does.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;

use crossbeam_channel::{Sender, TrySendError};
use rhythm_feed::send::outlet::Outlet;
use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::{SendConfig, SenderThread, StartError};

/// Samples waiting for the feed thread at most.
const QUEUE: usize = 1024;
/// The feed's sending rate limit, datagrams per second (above a 1 kHz mouse's rate).
const MAX_RATE: f64 = 2000.0;

/// One pointer sample: device time (ns), x and y (CSS px, y up).
pub type PointerSample = (u64, f64, f64);

/// The running feed of pointer samples.
#[derive(Debug)]
pub struct PointerFeed {
    tx: Option<Sender<PointerSample>>,
    dropped: AtomicU64,
    thread: Option<JoinHandle<u64>>,
}

impl PointerFeed {
    /// Starts a feed of device `device` (channels 0 and 1: x and y) sending to `target`.
    pub fn start(target: SocketAddr, device: u16) -> Result<Self, StartError> {
        let (tx, rx) = crossbeam_channel::bounded::<PointerSample>(QUEUE);
        let mut config = SendConfig::new(target, Overflow::DropOldest);
        config.max_rate = MAX_RATE;
        let (queue, feeder) = SenderThread::start(&config)?;
        let thread = std::thread::Builder::new()
            .name("rhythm-web-feed".into())
            .spawn(move || {
                let stop = AtomicBool::new(false);
                {
                    let mut out = Outlet::new(device, &queue, feeder.counters(), &stop);
                    for (t, x, y) in rx.iter() {
                        // Values were checked finite and in range; a closed sender ends the feed.
                        if out.push(t, &[x, y], 0b11).is_err() {
                            break;
                        }
                    }
                }
                drop(queue);
                feeder.finish().sent
            })
            .map_err(StartError::Thread)?;
        Ok(Self {
            tx: Some(tx),
            dropped: AtomicU64::new(0),
            thread: Some(thread),
        })
    }

    /// Queues one sample without waiting; a full queue drops it (counted).
    pub fn push(&self, sample: PointerSample) {
        if let Some(tx) = &self.tx
            && let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = tx.try_send(sample)
        {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Samples dropped because the feed was behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Sends what is queued and stops; returns the datagrams sent.
    pub fn finish(mut self) -> u64 {
        self.tx.take();
        self.thread.take().and_then(|t| t.join().ok()).unwrap_or(0)
    }
}

impl Drop for PointerFeed {
    fn drop(&mut self) {
        self.tx.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
