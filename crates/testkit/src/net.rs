//! Loopback addresses for tests that bind port 0 and read back what the kernel gave: a port
//! free now ([`free_udp_addr`]) and a port where nothing listens ([`deaf_port`]).

use std::net::{SocketAddr, UdpSocket};

/// A loopback UDP address that was free when asked: port 0 bound, the address read back, the
/// socket closed. Another process may take it before the caller binds it, so a caller that hands
/// it to a process retries with a new one when that process cannot bind it.
pub fn free_udp_addr() -> SocketAddr {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a UDP socket on loopback")
}

/// A loopback address where nothing takes a datagram from anyone else: a socket holds the port
/// (so nothing else can bind it) but is connected elsewhere, so the kernel answers every datagram
/// from another sender with an ICMP "port unreachable". Keep the socket while the address is used.
pub fn deaf_port() -> (UdpSocket, SocketAddr) {
    let holder = UdpSocket::bind("127.0.0.1:0").expect("a UDP socket on loopback");
    let elsewhere = UdpSocket::bind("127.0.0.1:0").expect("a UDP socket on loopback");
    holder
        .connect(elsewhere.local_addr().expect("a bound socket's address"))
        .expect("connecting on loopback");
    let addr = holder.local_addr().expect("a bound socket's address");
    (holder, addr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_free_address_can_be_bound() {
        let addr = free_udp_addr();
        assert!(addr.ip().is_loopback());
        UdpSocket::bind(addr).expect("free a moment ago");
    }

    #[test]
    fn a_deaf_port_refuses_datagrams_and_cannot_be_bound() {
        let (_holder, deaf) = deaf_port();
        assert!(UdpSocket::bind(deaf).is_err(), "the holder keeps the port");
        let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
        sender.connect(deaf).unwrap();
        sender
            .set_read_timeout(Some(Duration::from_secs(2)))
            .unwrap();
        sender.send(b"x").unwrap();
        // The ICMP answer to the first datagram shows as an error on the connected socket.
        let mut buf = [0u8; 8];
        let refused = sender.recv(&mut buf).unwrap_err();
        assert_eq!(refused.kind(), std::io::ErrorKind::ConnectionRefused);
    }
}
