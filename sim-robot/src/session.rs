//! Which sender's targets the joint server follows: one at a time, so that a second process can
//! neither steer the arm nor block the sender it follows. Pure: arrival times are arguments.
//!
//! The configured `peer` decides who may send at all: with a port, that one address; with port
//! 0, any port of its IP address. Among those, the server follows the first sender and keeps
//! following it until it has been silent for the hold timeout (the arm then holds); the next
//! sender to arrive after that is followed instead. Targets of any other sender meanwhile are
//! refused and counted, never followed. The runtime starts a new simulator session
//! ([`Simulator::begin_session`](crate::Simulator::begin_session)) when the sender it delivers
//! from changes, so a new sender's sequences never meet the old sender's.

use std::net::SocketAddr;
use std::time::Duration;

use crate::time::SimTime;

/// What [`Senders::admit`] decided about one target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admission {
    /// From the sender followed (possibly just now taken over): deliver it.
    Follow,
    /// From an address the peer setting does not admit.
    NotPeer,
    /// From an admitted address, but another sender is followed and was heard from within the
    /// hold timeout.
    OtherSender,
}

/// The sender followed, and who may take over; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Senders {
    peer: SocketAddr,
    silence: Duration,
    current: Option<(SocketAddr, SimTime)>,
}

impl Senders {
    /// Admits the senders `peer` names (port 0: any port of its IP); a followed sender silent
    /// for `silence` may be replaced.
    pub fn new(peer: SocketAddr, silence: Duration) -> Self {
        Self {
            peer,
            silence,
            current: None,
        }
    }

    /// Whether `src` may send at all.
    pub fn is_peer(&self, src: SocketAddr) -> bool {
        src.ip() == self.peer.ip() && (self.peer.port() == 0 || src.port() == self.peer.port())
    }

    /// The sender followed now, if any.
    pub fn current(&self) -> Option<SocketAddr> {
        self.current.map(|(s, _)| s)
    }

    /// Decides about a target from `src` that arrived at `arrival`.
    pub fn admit(&mut self, src: SocketAddr, arrival: SimTime) -> Admission {
        if !self.is_peer(src) {
            return Admission::NotPeer;
        }
        match self.current {
            Some((followed, last)) if followed == src => {
                self.current = Some((src, arrival.max(last)));
                Admission::Follow
            }
            Some((_, last)) if arrival.saturating_since(last) < self.silence => {
                Admission::OtherSender
            }
            _ => {
                self.current = Some((src, arrival));
                Admission::Follow
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(s: &str) -> SocketAddr {
        s.parse().unwrap()
    }

    const HOLD: Duration = Duration::from_millis(30);

    #[test]
    fn follows_the_first_sender_until_it_is_silent_for_the_hold_timeout() {
        let mut s = Senders::new(addr("127.0.0.1:0"), HOLD);
        let a = addr("127.0.0.1:5000");
        let b = addr("127.0.0.1:6000");
        let ms = SimTime::from_millis;
        assert_eq!(s.admit(a, ms(10)), Admission::Follow);
        assert_eq!(s.admit(b, ms(20)), Admission::OtherSender);
        assert_eq!(s.admit(a, ms(20)), Admission::Follow);
        // b keeps trying: refused while a was heard from within 30 ms.
        assert_eq!(s.admit(b, ms(49)), Admission::OtherSender);
        assert_eq!(s.current(), Some(a));
        // a silent for 30 ms: b takes over, and a is now the other sender.
        assert_eq!(s.admit(b, ms(50)), Admission::Follow);
        assert_eq!(s.admit(a, ms(51)), Admission::OtherSender);
        assert_eq!(s.current(), Some(b));
        // An arrival stamped earlier than the last never shortens the silence.
        assert_eq!(s.admit(b, ms(40)), Admission::Follow);
        assert_eq!(s.admit(a, ms(79)), Admission::OtherSender);
    }

    #[test]
    fn the_peer_setting_admits_one_address_or_any_port_of_one_ip() {
        let mut any_port = Senders::new(addr("127.0.0.1:0"), HOLD);
        assert_eq!(
            any_port.admit(addr("127.0.0.2:5000"), SimTime::ZERO),
            Admission::NotPeer
        );
        assert_eq!(any_port.current(), None, "a refusal changes nothing");
        let mut one = Senders::new(addr("127.0.0.1:7302"), HOLD);
        assert_eq!(
            one.admit(addr("127.0.0.1:7303"), SimTime::ZERO),
            Admission::NotPeer
        );
        assert_eq!(
            one.admit(addr("127.0.0.1:7302"), SimTime::ZERO),
            Admission::Follow
        );
    }
}
