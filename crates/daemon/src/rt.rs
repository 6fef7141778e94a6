//! The few operating-system calls of the real-time loop: clocks, absolute sleeps, SCHED_FIFO,
//! mlockall and timer slack. The only module with `unsafe`, each call with its SAFETY argument.
#![allow(unsafe_code)]

use std::io;

fn clock(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec and the clock ids used are supported by Linux.
    let rc = unsafe { libc::clock_gettime(id, &mut ts) };
    debug_assert_eq!(rc, 0);
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The monotonic clock (ns): the daemon's time base.
pub fn monotonic_ns() -> u64 {
    clock(libc::CLOCK_MONOTONIC)
}

/// CPU time consumed by the calling thread (ns).
pub fn thread_cpu_ns() -> u64 {
    clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// Wall-clock time (ns since the UNIX epoch), for timestamps people read.
pub fn realtime_ns() -> u64 {
    clock(libc::CLOCK_REALTIME)
}

/// Sleeps until the monotonic clock reads `deadline_ns` (absolute, immune to drift).
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// Sleeps until `spin_ns` before `deadline_ns`, then spins until it; returns the clock reading
/// at wake-up.
pub fn wait_until(deadline_ns: u64, spin_ns: u64) -> u64 {
    let now = monotonic_ns();
    if now + spin_ns < deadline_ns {
        sleep_until(deadline_ns - spin_ns);
    }
    loop {
        let now = monotonic_ns();
        if now >= deadline_ns {
            return now;
        }
        std::hint::spin_loop();
    }
}

/// What the loop thread got of real-time scheduling.
#[derive(Debug)]
pub struct RealTime {
    /// SCHED_FIFO at this priority, or why not (None: not asked for).
    pub fifo: Option<Result<i32, io::Error>>,
    /// mlockall, or why not (None: not asked for).
    pub mlock: Option<Result<(), io::Error>>,
    /// Timer slack set to 1 ns.
    pub slack: Result<(), io::Error>,
}

impl RealTime {
    /// Whether everything asked for was granted.
    pub fn complete(&self) -> bool {
        self.fifo.as_ref().is_none_or(|r| r.is_ok())
            && self.mlock.as_ref().is_none_or(|r| r.is_ok())
    }
}

/// Keeps freed memory in the process: glibc's malloc neither trims the heap nor serves large
/// blocks with their own mappings, so no thread of the process unmaps memory. An unmapping
/// interrupts every core running the process (a TLB shootdown), the loop thread's too, and on
/// this nested VM such an interrupt costs a tick 100–400 µs of CPU time.
fn keep_heap() {
    #[cfg(target_env = "gnu")]
    // SAFETY: mallopt takes two integers; an option it does not know is refused (returns 0).
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, -1);
        libc::mallopt(libc::M_MMAP_MAX, 0);
    }
}

/// Asks for SCHED_FIFO at `priority` (0: don't) for the calling thread and `mlockall` for the
/// process, and sets the calling thread's timer slack to 1 ns (which matters where FIFO is
/// refused: normal threads' sleeps are otherwise rounded by 50 µs).
pub fn make_realtime(priority: i32, mlock: bool) -> RealTime {
    let fifo = (priority > 0).then(|| {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: `param` is a valid sched_param; pthread_self() is the calling thread.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            Ok(priority)
        } else {
            Err(io::Error::from_raw_os_error(rc))
        }
    });
    let mlock = mlock.then(|| {
        // SAFETY: mlockall takes flags only.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            keep_heap();
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    });
    // SAFETY: PR_SET_TIMERSLACK takes an unsigned long value; the other arguments are unused.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    let slack = if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    };
    RealTime { fifo, mlock, slack }
}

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

    #[test]
    fn clocks_advance_and_sleeps_reach_their_deadline() {
        let a = monotonic_ns();
        let woke = wait_until(a + 2_000_000, 200_000);
        assert!(woke >= a + 2_000_000);
        assert!(thread_cpu_ns() > 0);
        assert!(realtime_ns() > 1_600_000_000_000_000_000);
    }

    #[test]
    fn received_datagrams_carry_their_sender_and_kernel_timestamp() {
        let rx = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let tx = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut buf = [0u8; 64];
        let e = recv_stamped(&rx, &mut buf).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::WouldBlock);
        tx.send_to(b"plain", rx.local_addr().unwrap()).unwrap();
        enable_timestamps(&rx).unwrap();
        let before = realtime_ns();
        tx.send_to(b"stamped", rx.local_addr().unwrap()).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(5));
        let first = recv_stamped(&rx, &mut buf).unwrap();
        assert_eq!(
            (&buf[..first.len], first.from),
            (&b"plain"[..], tx.local_addr().unwrap())
        );
        let second = recv_stamped(&rx, &mut buf).unwrap();
        assert_eq!(&buf[..second.len], b"stamped");
        let stamp = second.stamp_ns.unwrap();
        assert!(
            stamp >= before - 1_000_000 && stamp <= realtime_ns(),
            "{stamp} {before}"
        );
    }
}
