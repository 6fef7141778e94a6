//! [`UdpSink`]: owns the UDP socket and sends each [`InputSample`] as one datagram.

use rhythm_wire::{EncodeError, InputSample, MAX_DATAGRAM, Message};
use std::io;
use std::net::{Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};

/// Why a datagram could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// No socket could be opened.
    #[error("cannot open a UDP socket to send to {target}: {source}")]
    Bind {
        /// Where the datagrams were to go.
        target: SocketAddr,
        /// The operating system's reason.
        source: io::Error,
    },
    /// The sample breaks a protocol rule (a bug of the source that made it).
    #[error("sample {sequence} cannot be encoded: {source}")]
    Encode {
        /// The sample's sequence.
        sequence: u64,
        /// What was wrong.
        source: EncodeError,
    },
    /// The socket refused the datagram.
    #[error("sending to {target}: {source}")]
    Send {
        /// Where it was to go.
        target: SocketAddr,
        /// The operating system's reason.
        source: io::Error,
    },
}

/// A UDP socket that sends InputSample datagrams to one address.
///
/// The socket is unconnected, so a receiver that is not running yet (an ICMP "port unreachable")
/// does not make later sends fail: a feeder may be started before the daemon.
#[derive(Debug)]
pub struct UdpSink {
    socket: UdpSocket,
    target: SocketAddr,
    buf: [u8; MAX_DATAGRAM],
}

impl UdpSink {
    /// A socket on an ephemeral port of the target's address family.
    pub fn new(target: SocketAddr) -> Result<Self, SinkError> {
        let local: SocketAddr = match target {
            SocketAddr::V4(_) => (Ipv4Addr::UNSPECIFIED, 0).into(),
            SocketAddr::V6(_) => (Ipv6Addr::UNSPECIFIED, 0).into(),
        };
        let socket = UdpSocket::bind(local).map_err(|source| SinkError::Bind { target, source })?;
        Ok(Self {
            socket,
            target,
            buf: [0; MAX_DATAGRAM],
        })
    }

    /// Where the datagrams go.
    pub fn target(&self) -> SocketAddr {
        self.target
    }

    /// The socket's own address (the datagrams' source).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Encodes and sends one sample. Allocates nothing.
    pub fn send(&mut self, sample: &InputSample) -> Result<(), SinkError> {
        let len = sample
            .encode(&mut self.buf)
            .map_err(|source| SinkError::Encode {
                sequence: sample.sequence,
                source,
            })?;
        self.socket
            .send_to(&self.buf[..len], self.target)
            .map(drop)
            .map_err(|source| SinkError::Send {
                target: self.target,
                source,
            })
    }
}
