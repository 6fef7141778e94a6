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

impl SinkError {
    /// Whether the destination refused the datagrams (nothing listening on its port).
    pub fn refused(&self) -> bool {
        matches!(self, SinkError::Send { source, .. } if source.kind() == io::ErrorKind::ConnectionRefused)
    }
}

/// A UDP socket that sends InputSample datagrams to one address.
///
/// The socket is connected to the destination, so that an ICMP "port unreachable" (nothing
/// listening there) comes back as `ECONNREFUSED` on a later send, which the sender counts as
/// refused ([`SinkError::refused`]); the stream goes on, so a feeder may be started before the
/// daemon.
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
        let socket = UdpSocket::bind(local)
            .and_then(|s| s.connect(target).map(|()| s))
            .map_err(|source| SinkError::Bind { target, source })?;
        Ok(Self {
            socket,
            target,
            buf: [0; MAX_DATAGRAM],
        })
    }

    /// Whether the destination refused a datagram since the last send (an ICMP "port
    /// unreachable" that no send has reported yet); clears it.
    pub fn take_refused(&self) -> bool {
        matches!(self.socket.take_error(), Ok(Some(e)) if e.kind() == io::ErrorKind::ConnectionRefused)
    }

    /// Where the datagrams go.
    pub fn target(&self) -> SocketAddr {
        self.target
    }

    /// The socket's own address (the datagrams' source).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Encodes and sends one sample. Allocates nothing. An `Err` that is
    /// [`SinkError::refused`] means an earlier datagram was refused and this one was not sent.
    pub fn send(&mut self, sample: &InputSample) -> Result<(), SinkError> {
        let len = sample
            .encode(&mut self.buf)
            .map_err(|source| SinkError::Encode {
                sequence: sample.sequence,
                source,
            })?;
        self.socket
            .send(&self.buf[..len])
            .map(drop)
            .map_err(|source| SinkError::Send {
                target: self.target,
                source,
            })
    }
}
