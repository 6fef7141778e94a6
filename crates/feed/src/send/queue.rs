//! The bounded queue between a source and the sender: a fixed capacity, so a flood cannot grow
//! memory, and an [`Overflow`] policy for when it is full, with every discarded sample counted.

use crate::send::stats::Counters;
use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};
use rhythm_wire::InputSample;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// What [`Producer::push`] does when the queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overflow {
    /// Wait for room: nothing is lost, and the source slows to the sending rate (a pipe or a
    /// file simply waits). The default for `stdin` and `csv`.
    Block,
    /// Discard the oldest queued sample to make room: the daemon gets the freshest readings and
    /// latency stays bounded. The default for live sources (`synth`, `mouse`, `wiimote`).
    DropOldest,
    /// Discard the new sample.
    DropNewest,
}

/// The sending side has gone: nothing more can be queued.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the sender has stopped")]
pub struct Closed;

/// The source's end of the queue.
#[derive(Debug)]
pub struct Producer {
    tx: Sender<InputSample>,
    /// For [`Overflow::DropOldest`]: a second receiving end to take the oldest from. It keeps
    /// the channel connected, so the [`Consumer`]'s end is watched by `consumer_gone`.
    oldest: Option<Receiver<InputSample>>,
    overflow: Overflow,
    counters: Arc<Counters>,
    consumer_gone: Arc<AtomicBool>,
}

/// The sender's end of the queue.
#[derive(Debug)]
pub struct Consumer {
    rx: Receiver<InputSample>,
    gone: Arc<AtomicBool>,
}

impl Drop for Consumer {
    fn drop(&mut self) {
        self.gone.store(true, Ordering::Release);
    }
}

/// A queue of at most `capacity` samples (at least 1).
pub fn bounded(
    capacity: usize,
    overflow: Overflow,
    counters: Arc<Counters>,
) -> (Producer, Consumer) {
    let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
    let oldest = (overflow == Overflow::DropOldest).then(|| rx.clone());
    let gone = Arc::new(AtomicBool::new(false));
    (
        Producer {
            tx,
            oldest,
            overflow,
            counters,
            consumer_gone: gone.clone(),
        },
        Consumer { rx, gone },
    )
}

impl Producer {
    /// Queues a sample, applying the overflow policy when the queue is full.
    pub fn push(&self, sample: InputSample) -> Result<(), Closed> {
        self.counters.produced();
        match self.overflow {
            Overflow::Block => self.tx.send(sample).map_err(|_| Closed),
            Overflow::DropNewest => match self.tx.try_send(sample) {
                Ok(()) => Ok(()),
                Err(TrySendError::Full(_)) => {
                    self.counters.dropped();
                    Ok(())
                }
                Err(TrySendError::Disconnected(_)) => Err(Closed),
            },
            Overflow::DropOldest => {
                if self.consumer_gone.load(Ordering::Acquire) {
                    return Err(Closed);
                }
                let mut sample = sample;
                loop {
                    match self.tx.try_send(sample) {
                        // The receiver kept here holds the channel open: a consumer that went
                        // while the sample was queued has not taken it.
                        Ok(()) if self.consumer_gone.load(Ordering::Acquire) => return Err(Closed),
                        Ok(()) => return Ok(()),
                        Err(TrySendError::Full(back)) => {
                            sample = back;
                            let oldest = self.oldest.as_ref().expect("DropOldest keeps a receiver");
                            if oldest.try_recv().is_ok() {
                                self.counters.dropped();
                            }
                        }
                        Err(TrySendError::Disconnected(_)) => return Err(Closed),
                    }
                }
            }
        }
    }

    /// The overflow policy.
    pub fn overflow(&self) -> Overflow {
        self.overflow
    }
}

impl Consumer {
    /// The next sample, waiting for one; `None` once every producer is gone and the queue is
    /// empty.
    pub fn pop(&self) -> Option<InputSample> {
        self.rx.recv().ok()
    }

    /// The next sample if one is queued.
    pub fn try_pop(&self) -> Result<InputSample, TryRecvError> {
        self.rx.try_recv()
    }

    /// Samples queued now.
    pub fn len(&self) -> usize {
        self.rx.len()
    }

    /// Whether nothing is queued now.
    pub fn is_empty(&self) -> bool {
        self.rx.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seq: u64) -> InputSample {
        InputSample::new(1, seq, seq * 10, &[seq as f64]).unwrap()
    }

    fn drain(c: &Consumer) -> Vec<u64> {
        std::iter::from_fn(|| c.try_pop().ok())
            .map(|s| s.sequence)
            .collect()
    }

    #[test]
    fn drop_oldest_keeps_the_newest_and_counts() {
        let counters = Arc::new(Counters::new());
        let (p, c) = bounded(4, Overflow::DropOldest, counters.clone());
        for seq in 1..=10 {
            p.push(sample(seq)).unwrap();
        }
        assert_eq!(drain(&c), vec![7, 8, 9, 10]);
        let stats = counters.snapshot();
        assert_eq!((stats.produced, stats.dropped), (10, 6));
    }

    #[test]
    fn drop_newest_keeps_the_first_and_counts() {
        let counters = Arc::new(Counters::new());
        let (p, c) = bounded(3, Overflow::DropNewest, counters.clone());
        for seq in 1..=10 {
            p.push(sample(seq)).unwrap();
        }
        assert_eq!(drain(&c), vec![1, 2, 3]);
        assert_eq!(counters.snapshot().dropped, 7);
    }

    #[test]
    fn block_loses_nothing_and_memory_stays_at_capacity() {
        let counters = Arc::new(Counters::new());
        let (p, c) = bounded(2, Overflow::Block, counters.clone());
        let producer = std::thread::spawn(move || {
            for seq in 1..=1000 {
                p.push(sample(seq)).unwrap();
            }
        });
        let mut got = Vec::new();
        let mut most = 0;
        loop {
            // Only this thread pops, so while it reads, the producer can have handed over at
            // most what was popped, what the queue holds (at most its capacity) and the one
            // sample it is blocked on.
            most = most.max(c.len());
            let produced = counters.snapshot().produced;
            assert!(
                produced <= got.len() as u64 + 2 + 1,
                "{produced} produced with {} popped: the producer did not block",
                got.len()
            );
            match c.pop() {
                Some(s) => got.push(s.sequence),
                None => break,
            }
        }
        producer.join().unwrap();
        assert_eq!(got, (1..=1000).collect::<Vec<_>>());
        assert!(most <= 2, "the queue held {most}");
        assert_eq!(counters.snapshot().dropped, 0);
    }

    #[test]
    fn a_consumer_dropped_while_the_producer_pushes_closes_the_queue() {
        for overflow in [Overflow::Block, Overflow::DropOldest, Overflow::DropNewest] {
            let (p, c) = bounded(2, overflow, Arc::new(Counters::new()));
            let producer =
                std::thread::spawn(move || (1..).find(|&seq| p.push(sample(seq)).is_err()));
            // Take a few so the producer is mid-stream, then go.
            for _ in 0..3 {
                c.pop().expect("the producer is alive");
            }
            drop(c);
            let closed_at = producer.join().unwrap().unwrap();
            assert!(closed_at > 3, "{overflow:?}: closed at {closed_at}");
        }
    }

    #[test]
    fn a_gone_consumer_closes_the_queue_whatever_the_policy() {
        for overflow in [Overflow::Block, Overflow::DropOldest, Overflow::DropNewest] {
            let (p, c) = bounded(1, overflow, Arc::new(Counters::new()));
            drop(c);
            assert_eq!(p.push(sample(1)), Err(Closed), "{overflow:?}");
            assert_eq!(p.push(sample(2)), Err(Closed), "{overflow:?}");
        }
    }
}
