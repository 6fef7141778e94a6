//! The control client (`rhythm ctl`, `rhythm demo`, tests): one command, one reply, over UDP.
//!
//! The counter is the time in microseconds since the UNIX epoch, made strictly increasing within
//! the process, so that it grows across runs of `rhythm ctl` as the replay guard requires.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use rhythm_wire::{Command, Control, ControlKey, MAX_DATAGRAM, Message, Reply};

/// Why a request got no reply.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// A socket operation failed.
    #[error("control: {0}")]
    Io(#[from] std::io::Error),
    /// The command could not be encoded.
    #[error("control: {0}")]
    Encode(#[from] rhythm_wire::EncodeError),
    /// Nothing came back in time.
    #[error(
        "no reply from {to} within {timeout:?}: is the daemon running there? (a refused command \
         gets no reply: check daemon.control.allow and the key file)"
    )]
    Timeout {
        /// The daemon's address.
        to: SocketAddr,
        /// How long we waited.
        timeout: Duration,
    },
}

static LAST_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A fresh counter: µs since the UNIX epoch, above every counter this process used before.
pub fn next_counter() -> u64 {
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64);
    let mut last = LAST_COUNTER.load(Ordering::Relaxed);
    loop {
        let next = now.max(last + 1);
        match LAST_COUNTER.compare_exchange_weak(last, next, Ordering::Relaxed, Ordering::Relaxed) {
            Ok(_) => return next,
            Err(seen) => last = seen,
        }
    }
}

/// Sends `command` to `to` (signed with `key` if given) and waits up to `timeout` for its reply.
pub fn request(
    to: SocketAddr,
    key: Option<&ControlKey>,
    command: Command,
    timeout: Duration,
) -> Result<Reply, ClientError> {
    let local: SocketAddr = match to {
        SocketAddr::V4(a) if a.ip().is_loopback() => "127.0.0.1:0".parse().expect("an address"),
        SocketAddr::V4(_) => "0.0.0.0:0".parse().expect("an address"),
        SocketAddr::V6(_) => "[::]:0".parse().expect("an address"),
    };
    let socket = UdpSocket::bind(local)?;
    let control = Control {
        counter: next_counter(),
        command,
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = control.encode(&mut buf, key)?;
    socket.send_to(&buf[..n], to)?;
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(ClientError::Timeout { to, timeout });
        }
        socket.set_read_timeout(Some(left))?;
        match socket.recv_from(&mut buf) {
            Ok((len, from)) if from == to => {
                if let Ok(reply) = Reply::decode(&buf[..len])
                    && reply.counter == control.counter
                {
                    return Ok(reply);
                }
            }
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            // A port-unreachable ICMP from a previous send shows up here on some systems.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => return Err(e.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_increase_strictly() {
        let a = next_counter();
        let b = next_counter();
        assert!(b > a && a > 1_600_000_000_000_000);
    }

    #[test]
    fn no_daemon_is_a_timeout_naming_the_address() {
        let silent = UdpSocket::bind("127.0.0.1:0").unwrap();
        let to = silent.local_addr().unwrap();
        let e = request(to, None, Command::Status, Duration::from_millis(50)).unwrap_err();
        assert!(e.to_string().contains(&to.to_string()), "{e}");
    }
}
