//! The loop's side link to a bridge into another middleware (the ROS 2 node of `rhythm-ros2`):
//! tick records out and input samples in, on bounded channels that the loop never waits on.
//!
//! The loop offers each tick's [`TickRecord`] with `try_send`, as it does to the recorder, and
//! counts the ones a full queue refuses; it takes at most `max_datagrams_per_tick` samples a tick
//! with `try_recv` and hands each to the controller exactly as a decoded `InputSample` datagram,
//! with the arrival time the bridge stamped on reception; and at most one [`Command`] a tick, a
//! mode switch or a modulation, applied as `rhythm ctl mode` and `rhythm ctl set` apply them. A
//! stalled or absent bridge costs the loop one failed `try_send` a tick.

use crossbeam_channel::{Receiver, Sender, TrySendError};
use rhythm_wire::{InputSample, Mode, Modulation};

use crate::controller::TickRecord;

/// An input sample with the time it arrived (CLOCK_MONOTONIC, ns: [`crate::rt::monotonic_ns`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrived {
    /// When the bridge received it.
    pub arrival_ns: u64,
    /// The sample, as a device would have sent it.
    pub sample: InputSample,
}

/// What a bridge that takes control may ask of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Switch the mode, as `rhythm ctl mode`.
    Mode(Mode),
    /// Modulate the replay, as `rhythm ctl set`.
    Modulate(Modulation),
}

/// The bridge's end: the ticks the loop offers and where to put samples.
#[derive(Debug)]
pub struct Tap {
    /// Tick records, one per loop tick (a full queue drops them, counted by the loop).
    pub ticks: Receiver<TickRecord>,
    /// Samples for the learner.
    pub samples: Sender<Arrived>,
    /// Commands (only a bridge that takes control sends them).
    pub commands: Sender<Command>,
}

/// The loop's end.
#[derive(Debug)]
pub struct LoopTap {
    ticks: Sender<TickRecord>,
    samples: Receiver<Arrived>,
    commands: Receiver<Command>,
    counters: TapCounters,
}

/// What went through the tap, for `rhythm ctl status`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TapCounters {
    /// Tick records offered and taken.
    pub sent: u64,
    /// Tick records refused by a full (or closed) queue.
    pub dropped: u64,
    /// Samples taken into the learner's input.
    pub samples: u64,
    /// Commands applied.
    pub commands: u64,
    /// Commands the controller refused (e.g. replay before anything was learned, a modulation
    /// outside replay).
    pub commands_refused: u64,
}

/// A tap whose tick queue holds `queue` records and sample queue `queue` samples.
pub fn channel(queue: usize) -> (Tap, LoopTap) {
    let (ticks_tx, ticks_rx) = crossbeam_channel::bounded(queue);
    let (samples_tx, samples_rx) = crossbeam_channel::bounded(queue);
    let (commands_tx, commands_rx) = crossbeam_channel::bounded(16);
    (
        Tap {
            ticks: ticks_rx,
            samples: samples_tx,
            commands: commands_tx,
        },
        LoopTap {
            ticks: ticks_tx,
            samples: samples_rx,
            commands: commands_rx,
            counters: TapCounters::default(),
        },
    )
}

impl LoopTap {
    /// Offers one tick; never blocks.
    pub fn offer(&mut self, record: &TickRecord) {
        match self.ticks.try_send(*record) {
            Ok(()) => self.counters.sent += 1,
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.counters.dropped += 1;
            }
        }
    }

    /// The next waiting sample, if any; never blocks.
    pub fn take(&mut self) -> Option<Arrived> {
        let arrived = self.samples.try_recv().ok()?;
        self.counters.samples += 1;
        Some(arrived)
    }

    /// The next waiting command, if any; never blocks.
    pub fn take_command(&mut self) -> Option<Command> {
        self.commands.try_recv().ok()
    }

    /// Counts a command as applied or refused.
    pub fn count_command(&mut self, applied: bool) {
        if applied {
            self.counters.commands += 1;
        } else {
            self.counters.commands_refused += 1;
        }
    }

    /// The counters.
    pub fn counters(&self) -> TapCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_queue_drops_and_counts_without_blocking() {
        let (tap, mut link) = channel(2);
        let record = TickRecord::default();
        for _ in 0..5 {
            link.offer(&record);
        }
        assert_eq!(link.counters().sent, 2);
        assert_eq!(link.counters().dropped, 3);
        assert_eq!(tap.ticks.try_iter().count(), 2);
        drop(tap);
        link.offer(&record);
        assert_eq!(link.counters().dropped, 4);
        assert!(link.take().is_none());
    }

    #[test]
    fn samples_come_out_in_order_and_are_counted() {
        let (tap, mut link) = channel(4);
        for seq in 1..=3u64 {
            let sample = InputSample::new(1, seq, seq * 10, &[0.5, -0.5]).unwrap();
            tap.samples
                .send(Arrived {
                    arrival_ns: seq * 100,
                    sample,
                })
                .unwrap();
        }
        let got: Vec<u64> = std::iter::from_fn(|| link.take())
            .map(|a| a.sample.sequence)
            .collect();
        assert_eq!(got, [1, 2, 3]);
        assert_eq!(link.counters().samples, 3);
    }
}
