//! [`CounterGuard`]: accepts each sender's control counters at most once, in increasing order, and
//! none far ahead of the receiver's clock.
//!
//! A signature proves who sent a command, not that it is new: a captured signed datagram could
//! be sent again. The receiver keeps, per sender address, the last counter it accepted and drops
//! anything not greater. Senders that are short-lived processes (`rhythm ctl`) therefore use a
//! counter that grows across runs: the time in microseconds since the UNIX epoch, which is the
//! counter's unit. A counter more than [`MAX_AHEAD_US`] ahead of the receiver's own clock in
//! that unit is refused, so that no counter (2⁶⁴ − 1, say, from a sender whose clock is wrong)
//! can lock a sender out until the receiver restarts.
//!
//! Memory is bounded: the guard remembers [`SENDERS`] senders. When a new one comes while all
//! are taken, the one that was accepted from longest ago is forgotten, and its last counter
//! becomes the floor that any sender the guard does not remember must exceed, so forgetting a
//! sender never lets its captured datagrams in again.

use core::net::SocketAddr;

/// How many senders a [`CounterGuard`] remembers.
pub const SENDERS: usize = 16;

/// How far a counter may be ahead of the receiver's clock (µs since the UNIX epoch): 60 s, room
/// for clocks of different hosts that are not synchronised to the second.
pub const MAX_AHEAD_US: u64 = 60_000_000;

/// Why [`CounterGuard::accept`] refused a counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StaleCounter {
    /// Not greater than the last counter accepted from this sender (or, for a sender the guard
    /// does not remember, than its floor): a replay, or a sender whose counter went back.
    #[error("control counter {counter} is not greater than the last accepted, {last}")]
    NotGreater {
        /// The counter refused.
        counter: u64,
        /// The last counter accepted from the sender, or the floor.
        last: u64,
    },
    /// More than [`MAX_AHEAD_US`] ahead of the receiver's clock.
    #[error(
        "control counter {counter} is more than 60 s ahead of the receiver's clock ({now} µs since \
         the UNIX epoch): the sender's counter must be its time in µs since the UNIX epoch"
    )]
    Ahead {
        /// The counter refused.
        counter: u64,
        /// The receiver's clock, µs since the UNIX epoch.
        now: u64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Entry {
    sender: SocketAddr,
    last: u64,
    /// When this sender was last accepted from, in accepts (for eviction).
    used: u64,
}

/// Remembers the last accepted control counter of each sender; pure logic: the clock is an
/// argument.
///
/// Feed it only counters of datagrams that passed authentication, or forged datagrams would
/// fill it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CounterGuard {
    floor: Option<u64>,
    senders: [Option<Entry>; SENDERS],
    accepts: u64,
}

impl Default for CounterGuard {
    fn default() -> Self {
        Self::new()
    }
}

impl CounterGuard {
    /// A guard that accepts any first counter from each sender.
    pub const fn new() -> Self {
        Self {
            floor: None,
            senders: [None; SENDERS],
            accepts: 0,
        }
    }

    /// A guard that accepts only counters greater than `floor`: for a receiver that restarts and
    /// knows a lower bound, such as its own start time in the senders' counter unit.
    pub const fn after(floor: u64) -> Self {
        Self {
            floor: Some(floor),
            senders: [None; SENDERS],
            accepts: 0,
        }
    }

    /// The last counter accepted from `sender`, if the guard remembers one.
    pub fn last(&self, sender: SocketAddr) -> Option<u64> {
        self.entry(sender).map(|e| e.last)
    }

    /// The bound a sender the guard does not remember must exceed.
    pub const fn floor(&self) -> Option<u64> {
        self.floor
    }

    fn entry(&self, sender: SocketAddr) -> Option<&Entry> {
        self.senders.iter().flatten().find(|e| e.sender == sender)
    }

    /// Why `counter` from `sender` would be refused at `now_us` (the receiver's clock, µs since
    /// the UNIX epoch), if it would; changes nothing.
    pub fn check(&self, sender: SocketAddr, counter: u64, now_us: u64) -> Result<(), StaleCounter> {
        if counter > now_us.saturating_add(MAX_AHEAD_US) {
            return Err(StaleCounter::Ahead {
                counter,
                now: now_us,
            });
        }
        let last = self.entry(sender).map(|e| e.last).or(self.floor);
        match last {
            Some(last) if counter <= last => Err(StaleCounter::NotGreater { counter, last }),
            _ => Ok(()),
        }
    }

    /// Accepts `counter` from `sender` at `now_us` if it is greater than every counter accepted
    /// from that sender before (or than the floor) and not more than [`MAX_AHEAD_US`] ahead of
    /// `now_us`. A refusal changes nothing.
    pub fn accept(
        &mut self,
        sender: SocketAddr,
        counter: u64,
        now_us: u64,
    ) -> Result<(), StaleCounter> {
        self.check(sender, counter, now_us)?;
        self.accepts = self.accepts.wrapping_add(1);
        let used = self.accepts;
        let slot = match self
            .senders
            .iter()
            .position(|e| e.is_some_and(|e| e.sender == sender))
        {
            Some(i) => i,
            None => match self.senders.iter().position(Option::is_none) {
                Some(i) => i,
                None => {
                    let (i, oldest) = self
                        .senders
                        .iter()
                        .enumerate()
                        .filter_map(|(i, e)| e.map(|e| (i, e)))
                        .min_by_key(|(_, e)| e.used)
                        .unwrap_or((
                            0,
                            Entry {
                                sender,
                                last: 0,
                                used: 0,
                            },
                        ));
                    self.floor = Some(self.floor.map_or(oldest.last, |f| f.max(oldest.last)));
                    i
                }
            },
        };
        self.senders[slot] = Some(Entry {
            sender,
            last: counter,
            used,
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A receiver's clock, well past any small counter.
    const NOW: u64 = 1_700_000_000_000_000;

    fn at(port: u16) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], port))
    }

    #[test]
    fn accepts_only_strictly_increasing_counters_per_sender() {
        let mut g = CounterGuard::new();
        let (a, b) = (at(1), at(2));
        assert_eq!(g.last(a), None);
        assert_eq!(g.accept(a, 0, NOW), Ok(()));
        assert_eq!(
            g.accept(a, 0, NOW),
            Err(StaleCounter::NotGreater {
                counter: 0,
                last: 0
            })
        );
        assert_eq!(g.accept(a, 5, NOW), Ok(()));
        assert_eq!(
            g.accept(a, 3, NOW),
            Err(StaleCounter::NotGreater {
                counter: 3,
                last: 5
            })
        );
        assert_eq!(g.last(a), Some(5), "a refused counter changes nothing");
        // Another sender has its own order.
        assert_eq!(g.accept(b, 3, NOW), Ok(()));
        assert!(g.check(a, 5, NOW).is_err());
        assert!(g.check(a, 6, NOW).is_ok());
        assert_eq!(g.last(a), Some(5), "check changes nothing");
    }

    #[test]
    fn a_counter_far_ahead_of_the_clock_is_refused_and_locks_no_one_out() {
        let mut g = CounterGuard::after(NOW - 1_000_000);
        let a = at(1);
        assert_eq!(
            g.accept(a, u64::MAX, NOW),
            Err(StaleCounter::Ahead {
                counter: u64::MAX,
                now: NOW
            })
        );
        assert_eq!(g.last(a), None);
        assert_eq!(g.accept(a, NOW + MAX_AHEAD_US, NOW), Ok(()));
        assert!(g.accept(a, NOW + MAX_AHEAD_US + 2, NOW + 1).is_err());
        // Other senders are not concerned.
        assert_eq!(g.accept(at(2), NOW + 1, NOW + 1), Ok(()));
        // No overflow near the end of time.
        assert_eq!(g.accept(at(3), u64::MAX, u64::MAX), Ok(()));
    }

    #[test]
    fn after_sets_a_floor() {
        let mut g = CounterGuard::after(100);
        assert_eq!(
            g.accept(at(1), 100, NOW),
            Err(StaleCounter::NotGreater {
                counter: 100,
                last: 100
            })
        );
        assert_eq!(g.accept(at(1), 101, NOW), Ok(()));
    }

    #[test]
    fn memory_is_bounded_and_a_forgotten_sender_cannot_be_replayed() {
        let mut g = CounterGuard::after(1000);
        for port in 0..SENDERS as u16 {
            g.accept(at(port), 2000 + u64::from(port), NOW).unwrap();
        }
        // Port 0 is used again: port 1 is now the one accepted from longest ago.
        g.accept(at(0), 3000, NOW).unwrap();
        g.accept(at(100), 5000, NOW).unwrap();
        assert_eq!(g.last(at(1)), None, "the oldest was forgotten");
        assert_eq!(g.last(at(0)), Some(3000));
        assert_eq!(g.floor(), Some(2001));
        assert!(
            g.accept(at(1), 2001, NOW).is_err(),
            "its last counter is the floor"
        );
        assert_eq!(g.accept(at(1), 2002, NOW), Ok(()));
    }

    #[test]
    fn refusals_name_both_counters() {
        let e = StaleCounter::NotGreater {
            counter: 3,
            last: 5,
        };
        assert_eq!(
            e.to_string(),
            "control counter 3 is not greater than the last accepted, 5"
        );
        let e = StaleCounter::Ahead { counter: 9, now: 1 };
        assert!(e.to_string().contains("ahead"), "{e}");
    }
}
