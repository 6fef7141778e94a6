//! The sending side of a feed: [`run_sender`] drains the queue into the [`UdpSink`] under the
//! [`RateLimiter`], on any [`Clock`]; [`SenderThread`] runs it on its own thread for a source to feed.

use crate::clock::{Clock, MonotonicClock};
use crate::send::limit::{LimitError, RateLimiter};
use crate::send::queue::{self, Consumer, Overflow, Producer};
use crate::send::record::CsvRecorder;
use crate::send::sink::{SinkError, UdpSink};
use crate::send::stats::{Counters, Stats};
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Default maximum sending rate, datagrams per second.
pub const DEFAULT_MAX_RATE: f64 = 1000.0;
/// Default burst: datagrams that may go back to back before the rate applies.
pub const DEFAULT_BURST: u32 = 16;
/// Default queue capacity, samples (96 bytes each).
pub const DEFAULT_QUEUE: usize = 1024;

/// How a feed sends.
#[derive(Debug, Clone, PartialEq)]
pub struct SendConfig {
    /// Where the datagrams go.
    pub target: SocketAddr,
    /// Maximum average rate, datagrams per second.
    pub max_rate: f64,
    /// Datagrams that may go back to back.
    pub burst: u32,
    /// Capacity of the queue between the source and the sender, samples.
    pub queue: usize,
    /// What a full queue does.
    pub overflow: Overflow,
}

impl SendConfig {
    /// The defaults, sending to `target` with the given overflow policy.
    pub fn new(target: SocketAddr, overflow: Overflow) -> Self {
        Self {
            target,
            max_rate: DEFAULT_MAX_RATE,
            burst: DEFAULT_BURST,
            queue: DEFAULT_QUEUE,
            overflow,
        }
    }
}

/// Why a feed could not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The rate limit is invalid.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// No socket.
    #[error(transparent)]
    Sink(#[from] SinkError),
    /// The sender thread could not be started.
    #[error("cannot start the sender thread: {0}")]
    Thread(std::io::Error),
}

/// Sends every sample from `queue` until it is closed and empty, each at the earliest time the
/// limiter allows. A send error is counted (with its text) and the stream goes on; a send the
/// destination refused (nothing listening) is counted as refused.
pub fn run_sender<C: Clock>(
    queue: &Consumer,
    limiter: &mut RateLimiter,
    clock: &C,
    sink: &mut UdpSink,
    counters: &Counters,
) {
    run_sender_recording(queue, limiter, clock, sink, counters, None);
}

/// [`run_sender`], and every sample sent also goes to `record`.
pub fn run_sender_recording<C: Clock>(
    queue: &Consumer,
    limiter: &mut RateLimiter,
    clock: &C,
    sink: &mut UdpSink,
    counters: &Counters,
    mut record: Option<&mut CsvRecorder>,
) {
    while let Some(sample) = queue.pop() {
        let at = limiter.reserve(clock.now());
        clock.sleep_until(at);
        match sink.send(&sample) {
            Ok(()) => {
                counters.sent();
                if let Some(r) = record.as_deref_mut() {
                    r.record(&sample);
                }
            }
            Err(e) if e.refused() => counters.refused(),
            Err(e) => counters.send_error(e.to_string()),
        }
    }
    // The last datagrams' refusal arrives after their send.
    if sink.take_refused() {
        counters.refused();
    }
}

/// A running sender thread and its counters.
#[derive(Debug)]
pub struct SenderThread {
    counters: Arc<Counters>,
    target: SocketAddr,
    thread: JoinHandle<Option<CsvRecorder>>,
}

impl SenderThread {
    /// Opens the socket and starts the sender thread; the source pushes into the returned
    /// [`Producer`]. The sender stops once the producer is dropped and the queue is empty.
    pub fn start(config: &SendConfig) -> Result<(Producer, SenderThread), StartError> {
        Self::start_recording(config, None)
    }

    /// [`SenderThread::start`], and every sample sent also goes to `record`, handed back by
    /// [`SenderThread::finish_recording`].
    pub fn start_recording(
        config: &SendConfig,
        record: Option<CsvRecorder>,
    ) -> Result<(Producer, SenderThread), StartError> {
        let mut record = record;
        let mut limiter = RateLimiter::new(config.max_rate, config.burst)?;
        let mut sink = UdpSink::new(config.target)?;
        let counters = Arc::new(Counters::new());
        let (producer, consumer) = queue::bounded(config.queue, config.overflow, counters.clone());
        let thread_counters = counters.clone();
        let thread = std::thread::Builder::new()
            .name("feed-sender".into())
            .spawn(move || {
                run_sender_recording(
                    &consumer,
                    &mut limiter,
                    &MonotonicClock::new(),
                    &mut sink,
                    &thread_counters,
                    record.as_mut(),
                );
                record
            })
            .map_err(StartError::Thread)?;
        Ok((
            producer,
            SenderThread {
                counters,
                target: config.target,
                thread,
            },
        ))
    }

    /// The counters of this feed, shared with the source and the sender.
    pub fn counters(&self) -> &Arc<Counters> {
        &self.counters
    }

    /// Where the datagrams go.
    pub fn target(&self) -> SocketAddr {
        self.target
    }

    /// What happened so far.
    pub fn stats(&self) -> Stats {
        self.counters.snapshot()
    }

    /// Waits until everything queued is sent (the producer must be dropped first), then returns
    /// the final counts.
    pub fn finish(self) -> Stats {
        self.finish_recording().0
    }

    /// [`SenderThread::finish`], and the recorder given to [`SenderThread::start_recording`] (`None` without
    /// one, or if the sender panicked).
    pub fn finish_recording(self) -> (Stats, Option<CsvRecorder>) {
        // A panic in the sender leaves the counters as they were; report those.
        let record = self.thread.join().ok().flatten();
        (self.counters.snapshot(), record)
    }
}
