//! What a feed did: [`Counters`] shared by the source, the queue and the sender, read at any time
//! as a [`Stats`] snapshot (for the summary at exit, even after Ctrl-C).

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Counters of one feed; every field only grows.
#[derive(Debug, Default)]
pub struct Counters {
    produced: AtomicU64,
    dropped: AtomicU64,
    sent: AtomicU64,
    send_errors: AtomicU64,
    refused: AtomicU64,
    malformed: AtomicU64,
    first_malformed: AtomicU64,
    last_malformed: AtomicU64,
    skipped_ticks: AtomicU64,
    events_dropped: AtomicU64,
    last_send_error: Mutex<Option<String>>,
}

/// A snapshot of [`Counters`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stats {
    /// Samples a source made and handed to the queue.
    pub produced: u64,
    /// Samples the bounded queue discarded because it was full (drop policies only).
    pub dropped: u64,
    /// Datagrams sent.
    pub sent: u64,
    /// Datagrams the socket refused to send (counted, not retried).
    pub send_errors: u64,
    /// The text of the last send error.
    pub last_send_error: Option<String>,
    /// Sends that found the destination refusing datagrams (ICMP "port unreachable": nothing
    /// listening); each is a datagram not sent, reporting that an earlier one was refused.
    pub refused: u64,
    /// Malformed input lines, skipped.
    pub malformed: u64,
    /// Line number of the first malformed line (0: none).
    pub first_malformed: u64,
    /// Line number of the last malformed line (0: none).
    pub last_malformed: u64,
    /// Sampling ticks skipped because the sampler fell more than a period behind.
    pub skipped_ticks: u64,
    /// Device events lost between the device reader and the sampler.
    pub events_dropped: u64,
}

impl Counters {
    /// Fresh counters, all zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// The current values.
    pub fn snapshot(&self) -> Stats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        Stats {
            produced: get(&self.produced),
            dropped: get(&self.dropped),
            sent: get(&self.sent),
            send_errors: get(&self.send_errors),
            last_send_error: self
                .last_send_error
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone(),
            refused: get(&self.refused),
            malformed: get(&self.malformed),
            first_malformed: get(&self.first_malformed),
            last_malformed: get(&self.last_malformed),
            skipped_ticks: get(&self.skipped_ticks),
            events_dropped: get(&self.events_dropped),
        }
    }

    pub(crate) fn produced(&self) {
        self.produced.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn dropped(&self) {
        self.dropped.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn sent(&self) {
        self.sent.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn send_error(&self, message: String) {
        self.send_errors.fetch_add(1, Ordering::Relaxed);
        *self
            .last_send_error
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = Some(message);
    }

    pub(crate) fn refused(&self) {
        self.refused.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn malformed(&self, line: u64) {
        self.malformed.fetch_add(1, Ordering::Relaxed);
        let _ =
            self.first_malformed
                .compare_exchange(0, line, Ordering::Relaxed, Ordering::Relaxed);
        self.last_malformed.store(line, Ordering::Relaxed);
    }

    pub(crate) fn skipped_ticks(&self, n: u64) {
        self.skipped_ticks.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn events_dropped(&self, n: u64) {
        self.events_dropped.fetch_add(n, Ordering::Relaxed);
    }
}
