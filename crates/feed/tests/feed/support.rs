//! A loopback receiver that decodes every datagram it gets.

use rhythm_feed::send::queue::Overflow;
use rhythm_feed::send::sender::SendConfig;
use rhythm_wire::{InputSample, MAX_DATAGRAM, Message};
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

/// A socket on 127.0.0.1 with an ephemeral port.
pub struct Receiver {
    socket: UdpSocket,
}

impl Receiver {
    pub fn new() -> Self {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        Self { socket }
    }

    pub fn addr(&self) -> SocketAddr {
        self.socket.local_addr().unwrap()
    }

    /// A send configuration to this receiver: fast enough that tests do not wait long, slow
    /// enough that the kernel's receive buffer never overflows.
    pub fn config(&self, overflow: Overflow) -> SendConfig {
        SendConfig {
            max_rate: 5000.0,
            ..SendConfig::new(self.addr(), overflow)
        }
    }

    /// Receives exactly `n` datagrams (panics after 10 s without one) and decodes them.
    pub fn take(&self, n: usize) -> Vec<InputSample> {
        let mut buf = [0u8; MAX_DATAGRAM];
        (0..n)
            .map(|i| {
                let len = self
                    .socket
                    .recv(&mut buf)
                    .unwrap_or_else(|e| panic!("datagram {} of {n}: {e}", i + 1));
                InputSample::decode(&buf[..len]).expect("a valid InputSample")
            })
            .collect()
    }

    /// Whether nothing more arrives within `wait`.
    pub fn is_quiet(&self, wait: Duration) -> bool {
        self.socket.set_read_timeout(Some(wait)).unwrap();
        let mut buf = [0u8; MAX_DATAGRAM];
        let quiet = self.socket.recv(&mut buf).is_err();
        self.socket
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        quiet
    }
}
