//! [`Outlet`]: where a source puts its samples — it numbers them, queues them, and tells the
//! source when to stop.

use crate::send::queue::{Closed, Producer};
use crate::send::sample::Stamper;
use crate::send::stats::Counters;
use rhythm_wire::{InputSample, ValueError};
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a sample could not be queued.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PushError {
    /// The values break a protocol rule (not finite, more than 8 channels).
    #[error("invalid sample: {0}")]
    Invalid(#[from] ValueError),
    /// The sender stopped.
    #[error(transparent)]
    Closed(#[from] Closed),
}

/// A source's way out: numbering, the queue, the counters and the stop flag.
#[derive(Debug)]
pub struct Outlet<'a> {
    stamper: Stamper,
    queue: &'a Producer,
    counters: &'a Counters,
    stop: &'a AtomicBool,
}

impl<'a> Outlet<'a> {
    /// Samples of `device`, numbered from 1, into `queue`; the source ends once `stop` is set.
    pub fn new(
        device: u16,
        queue: &'a Producer,
        counters: &'a Counters,
        stop: &'a AtomicBool,
    ) -> Self {
        Self {
            stamper: Stamper::new(device),
            queue,
            counters,
            stop,
        }
    }

    /// Numbers and queues one sample (see [`crate::send::sample::sample`] for `valid_mask`), and
    /// returns it.
    pub fn push(
        &mut self,
        time_ns: u64,
        values: &[f64],
        valid_mask: u8,
    ) -> Result<InputSample, PushError> {
        let sample = self.stamper.stamp(time_ns, values, valid_mask)?;
        self.queue.push(sample)?;
        Ok(sample)
    }

    /// The device number stamped on its samples.
    pub fn device(&self) -> u16 {
        self.stamper.device()
    }

    /// An outlet for another device of the same source (a second hand), into the same queue,
    /// numbered from 1.
    pub fn sibling(&self, device: u16) -> Outlet<'a> {
        Outlet::new(device, self.queue, self.counters, self.stop)
    }

    /// Whether the source should end now.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The feed's counters.
    pub fn counters(&self) -> &Counters {
        self.counters
    }

    /// The sequence the next sample will get.
    pub fn next_sequence(&self) -> u64 {
        self.stamper.next_sequence()
    }
}
