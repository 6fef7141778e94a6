//! Kernel receive timestamps on UDP sockets and an allocation-free, non-blocking `recvmsg`.
#![allow(unsafe_code)]

use std::io;

/// Asks the kernel to timestamp each datagram `socket` receives (SO_TIMESTAMPNS, wall clock).
pub fn enable_timestamps(socket: &std::net::UdpSocket) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    let on: libc::c_int = 1;
    // SAFETY: the fd is a valid socket for the lifetime of `socket`; the option value is a
    // c_int of the size passed.
    let rc = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_TIMESTAMPNS,
            (&on as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// A datagram received by [`recv_stamped`].
#[derive(Debug, Clone, Copy)]
pub struct Received {
    /// Its length.
    pub len: usize,
    /// Its sender.
    pub from: std::net::SocketAddr,
    /// When the kernel received it (wall clock, ns since the epoch), if timestamps are on.
    pub stamp_ns: Option<u64>,
}

/// `recvmsg` on a non-blocking socket: the datagram into `buf`, its sender, and the kernel's
/// receive timestamp when [`enable_timestamps`] is on. Never allocates.
pub fn recv_stamped(socket: &std::net::UdpSocket, buf: &mut [u8]) -> io::Result<Received> {
    use std::net::{Ipv4Addr, Ipv6Addr, SocketAddr, SocketAddrV4, SocketAddrV6};
    use std::os::fd::AsRawFd;
    // SAFETY: all-zero bytes are a valid sockaddr_storage and msghdr.
    let mut addr: libc::sockaddr_storage = unsafe { std::mem::zeroed() };
    // Room for one SCM_TIMESTAMPNS control message, 8-byte aligned.
    let mut control = [0u64; 8];
    let mut iov = libc::iovec {
        iov_base: buf.as_mut_ptr().cast(),
        iov_len: buf.len(),
    };
    // SAFETY: as above.
    let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
    msg.msg_name = (&mut addr as *mut libc::sockaddr_storage).cast();
    msg.msg_namelen = std::mem::size_of::<libc::sockaddr_storage>() as libc::socklen_t;
    msg.msg_iov = &mut iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.as_mut_ptr().cast();
    msg.msg_controllen = std::mem::size_of_val(&control) as _;
    // SAFETY: every pointer in `msg` points to live buffers of the lengths given, which outlive
    // the call; MSG_DONTWAIT makes it non-blocking whatever the socket's mode.
    let n = unsafe { libc::recvmsg(socket.as_raw_fd(), &mut msg, libc::MSG_DONTWAIT) };
    if n < 0 {
        return Err(io::Error::last_os_error());
    }
    let mut stamp_ns = None;
    // SAFETY: the CMSG macros walk the control buffer the kernel filled, within msg_controllen.
    unsafe {
        let mut cmsg = libc::CMSG_FIRSTHDR(&msg);
        while !cmsg.is_null() {
            if (*cmsg).cmsg_level == libc::SOL_SOCKET && (*cmsg).cmsg_type == libc::SCM_TIMESTAMPNS
            {
                let ts = std::ptr::read_unaligned(libc::CMSG_DATA(cmsg).cast::<libc::timespec>());
                stamp_ns = Some(ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64);
            }
            cmsg = libc::CMSG_NXTHDR(&msg, cmsg);
        }
    }
    let from = match i32::from(addr.ss_family) {
        libc::AF_INET => {
            // SAFETY: the family says the storage holds a sockaddr_in.
            let a =
                unsafe { *(&addr as *const libc::sockaddr_storage).cast::<libc::sockaddr_in>() };
            SocketAddr::V4(SocketAddrV4::new(
                Ipv4Addr::from(u32::from_be(a.sin_addr.s_addr)),
                u16::from_be(a.sin_port),
            ))
        }
        libc::AF_INET6 => {
            // SAFETY: the family says the storage holds a sockaddr_in6.
            let a =
                unsafe { *(&addr as *const libc::sockaddr_storage).cast::<libc::sockaddr_in6>() };
            SocketAddr::V6(SocketAddrV6::new(
                Ipv6Addr::from(a.sin6_addr.s6_addr),
                u16::from_be(a.sin6_port),
                a.sin6_flowinfo,
                a.sin6_scope_id,
            ))
        }
        _ => {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                "unknown address family",
            ));
        }
    };
    Ok(Received {
        len: n as usize,
        from,
        stamp_ns,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::realtime_ns;

    /// The next datagram, waiting at most 2 s for it to arrive.
    fn next(rx: &std::net::UdpSocket, buf: &mut [u8]) -> Received {
        let give_up = std::time::Instant::now() + std::time::Duration::from_secs(2);
        loop {
            match recv_stamped(rx, buf) {
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    assert!(std::time::Instant::now() < give_up, "no datagram in 2 s");
                    std::thread::yield_now();
                }
                r => return r.unwrap(),
            }
        }
    }

    #[test]
    fn received_datagrams_carry_their_sender_and_kernel_timestamp() {
        let rx = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let tx = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut buf = [0u8; 64];
        let e = recv_stamped(&rx, &mut buf).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::WouldBlock);
        tx.send_to(b"plain", rx.local_addr().unwrap()).unwrap();
        let first = next(&rx, &mut buf);
        assert_eq!(
            (&buf[..first.len], first.from, first.stamp_ns),
            (&b"plain"[..], tx.local_addr().unwrap(), None)
        );
        enable_timestamps(&rx).unwrap();
        let before = realtime_ns();
        tx.send_to(b"stamped", rx.local_addr().unwrap()).unwrap();
        let second = next(&rx, &mut buf);
        assert_eq!(&buf[..second.len], b"stamped");
        let stamp = second.stamp_ns.unwrap();
        assert!(
            stamp >= before - 1_000_000 && stamp <= realtime_ns(),
            "{stamp} {before}"
        );
    }
}
