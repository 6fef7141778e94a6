//! [`ReplayGuard`]: accepts each control counter at most once, in increasing order.
//!
//! A signature proves who sent a command, not that it is new: a captured signed datagram could
//! be sent again. The receiver keeps the last counter it accepted and drops anything not greater.
//! Senders that are short-lived processes (`rhythm ctl`) therefore use a counter that grows across
//! runs, such as the time in microseconds since the UNIX epoch.

/// Why [`ReplayGuard::accept`] refused a counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("control counter {counter} is not greater than the last accepted, {last}")]
pub struct Replayed {
    /// The counter refused.
    pub counter: u64,
    /// The last counter accepted.
    pub last: u64,
}

/// Remembers the last accepted control counter; pure logic, no clock.
///
/// Feed it only counters of datagrams that passed authentication, or a forged datagram with a
/// huge counter would lock out the real sender.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReplayGuard {
    last: Option<u64>,
}

impl ReplayGuard {
    /// A guard that accepts any first counter.
    pub const fn new() -> Self {
        Self { last: None }
    }

    /// A guard that accepts only counters greater than `last`: for a receiver that restarts and
    /// knows a lower bound, such as its own start time in the senders' counter units.
    pub const fn after(last: u64) -> Self {
        Self { last: Some(last) }
    }

    /// The last counter accepted, if any.
    pub const fn last(&self) -> Option<u64> {
        self.last
    }

    /// Whether `counter` would be accepted, without accepting it.
    pub const fn would_accept(&self, counter: u64) -> bool {
        match self.last {
            Some(last) => counter > last,
            None => true,
        }
    }

    /// Accepts `counter` if it is greater than every counter accepted before.
    pub fn accept(&mut self, counter: u64) -> Result<(), Replayed> {
        match self.last {
            Some(last) if counter <= last => Err(Replayed { counter, last }),
            _ => {
                self.last = Some(counter);
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_only_strictly_increasing_counters() {
        let mut g = ReplayGuard::new();
        assert_eq!(g.last(), None);
        assert!(g.would_accept(0));
        assert_eq!(g.accept(0), Ok(()));
        assert_eq!(
            g.accept(0),
            Err(Replayed {
                counter: 0,
                last: 0
            })
        );
        assert_eq!(g.accept(5), Ok(()));
        assert_eq!(
            g.accept(3),
            Err(Replayed {
                counter: 3,
                last: 5
            })
        );
        assert_eq!(g.last(), Some(5), "a refused counter changes nothing");
        assert!(!g.would_accept(5));
        assert!(g.would_accept(6));
        assert_eq!(g.last(), Some(5), "would_accept changes nothing");
        assert_eq!(g.accept(u64::MAX), Ok(()));
        assert!(!g.would_accept(u64::MAX));
    }

    #[test]
    fn after_sets_a_floor() {
        let mut g = ReplayGuard::after(100);
        assert_eq!(
            g.accept(100),
            Err(Replayed {
                counter: 100,
                last: 100
            })
        );
        assert_eq!(g.accept(101), Ok(()));
    }

    #[test]
    fn replayed_message_names_both_counters() {
        let e = Replayed {
            counter: 3,
            last: 5,
        };
        assert_eq!(
            e.to_string(),
            "control counter 3 is not greater than the last accepted, 5"
        );
    }
}
