//! Who may command the daemon: the source allowlist, the HMAC-SHA256 signature and the replay
//! guard, applied to every control datagram before anything in it is looked at; refusals are
//! counted by class and logged at a limited rate, never acted on and never answered.

use std::net::SocketAddr;
use std::time::{Duration, Instant, SystemTime};

use rhythm_rt::LogLimit;
use rhythm_wire::{Control, ControlKey, CounterGuard, DecodeError, ReplyText};

use crate::config::IpNet;
use crate::status::PortCounters;

/// Why a control datagram was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// The sender's address is not on the allowlist.
    Source,
    /// It did not decode (framing, version, signature, value).
    Decode(DecodeError),
    /// Its counter is not greater than the last accepted from its sender (a replay), or too
    /// far ahead of the daemon's clock.
    StaleCounter(rhythm_wire::StaleCounter),
}

/// The gate every control datagram passes.
#[derive(Debug)]
pub struct Gate {
    allow: Vec<IpNet>,
    key: Option<ControlKey>,
    guard: CounterGuard,
    /// Counts of the control port.
    pub counters: PortCounters,
    limits: [LogLimit; 3],
}

impl Gate {
    /// A gate for `allow`, with authentication if `key` is given. `floor` is the daemon's start
    /// time in the senders' counter unit (µs since the UNIX epoch): with a key, counters at or
    /// below it are refused, so a datagram captured before a restart cannot be replayed.
    pub fn new(allow: Vec<IpNet>, key: Option<ControlKey>, floor: u64) -> Self {
        Self {
            allow,
            key,
            guard: CounterGuard::after(floor),
            counters: PortCounters::default(),
            limits: std::array::from_fn(|_| LogLimit::new(Duration::from_secs(1))),
        }
    }

    /// Whether authentication is on.
    pub fn authenticated(&self) -> bool {
        self.key.is_some()
    }

    /// Checks one datagram from `from`: the command, or why it is refused (counted and logged).
    pub fn admit(
        &mut self,
        bytes: &[u8],
        from: SocketAddr,
        now: Instant,
    ) -> Result<Control, Refusal> {
        self.counters.received += 1;
        let refusal = match self.check(bytes, from) {
            Ok(control) => {
                self.counters.accepted += 1;
                return Ok(control);
            }
            Err(r) => r,
        };
        let class = match refusal {
            Refusal::Source => {
                self.counters.foreign += 1;
                0
            }
            Refusal::Decode(e) => {
                self.counters.refuse(&e);
                1
            }
            Refusal::StaleCounter { .. } => {
                self.counters.replayed += 1;
                2
            }
        };
        if let Some(held_back) = self.limits[class].allow(now) {
            let why = match &refusal {
                Refusal::Source => "sender not on daemon.control.allow".to_owned(),
                Refusal::Decode(e) => e.to_string(),
                Refusal::StaleCounter(rhythm_wire::StaleCounter::NotGreater { counter, last }) => {
                    format!("replayed: counter {counter} is not above the last accepted {last}")
                }
                Refusal::StaleCounter(r) => r.to_string(),
            };
            tracing::warn!(%from, held_back, "control datagram refused: {why}");
        }
        Err(refusal)
    }

    fn check(&mut self, bytes: &[u8], from: SocketAddr) -> Result<Control, Refusal> {
        if !self.allow.iter().any(|n| n.contains(from.ip())) {
            return Err(Refusal::Source);
        }
        let control = Control::decode(bytes, self.key.as_ref()).map_err(Refusal::Decode)?;
        if self.key.is_some() {
            let now_us = SystemTime::now()
                .duration_since(SystemTime::UNIX_EPOCH)
                .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX));
            self.guard
                .accept(from, control.counter, now_us)
                .map_err(Refusal::StaleCounter)?;
        }
        Ok(control)
    }
}

/// `text` as a reply text, cut at a character boundary to fit.
pub fn reply_text(text: &str) -> ReplyText {
    let mut end = text.len().min(ReplyText::CAPACITY);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    ReplyText::try_from(&text[..end]).unwrap_or_default()
}

/// Reads a hex key file (surrounding whitespace ignored).
pub fn read_key(path: &std::path::Path) -> Result<ControlKey, KeyFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| KeyFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    ControlKey::from_hex(&text).map_err(|source| KeyFileError::Invalid {
        path: path.to_path_buf(),
        source,
    })
}

/// Why a key file gave no key; the text names the file.
#[derive(Debug, thiserror::Error)]
pub enum KeyFileError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file does not hold a key.
    #[error("{}: {source}", path.display())]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong with the key.
        source: rhythm_wire::KeyError,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhythm_wire::{Command, Mode};

    fn datagram(counter: u64, key: Option<&ControlKey>) -> Vec<u8> {
        let mut buf = [0u8; rhythm_wire::MAX_DATAGRAM];
        let c = Control {
            counter,
            command: Command::SetMode(Mode::Replay),
        };
        let n = c.encode(&mut buf, key).unwrap();
        buf[..n].to_vec()
    }

    #[test]
    fn refusals_by_source_signature_and_counter() {
        let key = ControlKey::new(&[7u8; 32]).unwrap();
        let other = ControlKey::new(&[8u8; 32]).unwrap();
        let allow = vec![IpNet::parse("127.0.0.0/8").unwrap()];
        let mut gate = Gate::new(allow, Some(key.clone()), 1_000);
        let local: SocketAddr = "127.0.0.1:5000".parse().unwrap();
        let remote: SocketAddr = "10.1.2.3:5000".parse().unwrap();
        let now = Instant::now();
        assert_eq!(
            gate.admit(&datagram(2_000, Some(&key)), remote, now),
            Err(Refusal::Source)
        );
        assert!(matches!(
            gate.admit(&datagram(2_000, None), local, now),
            Err(Refusal::Decode(DecodeError::MissingTag))
        ));
        assert!(matches!(
            gate.admit(&datagram(2_000, Some(&other)), local, now),
            Err(Refusal::Decode(DecodeError::BadTag))
        ));
        assert!(matches!(
            gate.admit(&datagram(500, Some(&key)), local, now),
            Err(Refusal::StaleCounter { .. })
        ));
        let good = datagram(2_000, Some(&key));
        assert!(gate.admit(&good, local, now).is_ok());
        assert!(matches!(
            gate.admit(&good, local, now),
            Err(Refusal::StaleCounter { .. })
        ));
        assert!(matches!(
            gate.admit(b"RHYM junk", local, now),
            Err(Refusal::Decode(_))
        ));
        let c = gate.counters;
        assert_eq!(
            (
                c.received, c.accepted, c.foreign, c.auth, c.replayed, c.framing
            ),
            (7, 1, 1, 2, 2, 1)
        );
    }

    #[test]
    fn without_a_key_any_allowed_sender_is_served() {
        let allow = vec![
            IpNet::parse("::1").unwrap(),
            IpNet::parse("127.0.0.1").unwrap(),
        ];
        let mut gate = Gate::new(allow, None, u64::MAX);
        let local: SocketAddr = "127.0.0.1:1".parse().unwrap();
        // No key: no replay guard (the floor does not apply), signatures are not checked.
        assert!(
            gate.admit(&datagram(1, None), local, Instant::now())
                .is_ok()
        );
        assert!(
            gate.admit(&datagram(1, None), local, Instant::now())
                .is_ok()
        );
    }

    #[test]
    fn reply_text_keeps_at_most_1400_bytes() {
        let long = "é".repeat(800);
        let text = reply_text(&long);
        assert_eq!(text.len(), 1400);
    }
}
