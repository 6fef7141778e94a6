//! The clocks in nanoseconds and the absolute-deadline sleep the real-time loops wake on.
#![allow(unsafe_code)]

fn read(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec and the clock ids used here exist on Linux,
    // so the call cannot fail and writes a normalised value.
    let rc = unsafe { libc::clock_gettime(id, &mut ts) };
    debug_assert_eq!(rc, 0);
    // Readings are non-negative and fit u64 nanoseconds for 584 years.
    (ts.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(ts.tv_nsec as u64)
}

/// CLOCK_MONOTONIC (ns since boot): the time base every process of the machine shares.
pub fn monotonic_ns() -> u64 {
    read(libc::CLOCK_MONOTONIC)
}

/// CPU time consumed by the calling thread (ns).
pub fn thread_cpu_ns() -> u64 {
    read(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// Wall-clock time (ns since the UNIX epoch), for timestamps people read.
pub fn realtime_ns() -> u64 {
    read(libc::CLOCK_REALTIME)
}

/// Sleeps until CLOCK_MONOTONIC reads `deadline_ns` (absolute, so immune to drift), resuming
/// after signals; returns at once if it has passed.
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        // u64 seconds of CLOCK_MONOTONIC fit i64 for 292 billion years.
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec read by the call; the remainder pointer may be null
        // with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        // clock_nanosleep returns the error number rather than setting errno.
        if rc != libc::EINTR {
            return;
        }
    }
}

/// Sleeps until `spin_ns` before `deadline_ns`, then spins until it; returns the clock reading
/// at wake-up (never before the deadline).
pub fn wait_until(deadline_ns: u64, spin_ns: u64) -> u64 {
    if monotonic_ns().saturating_add(spin_ns) < deadline_ns {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clocks_advance_and_sleeps_reach_their_deadline() {
        let a = monotonic_ns();
        let woke = wait_until(a + 2_000_000, 200_000);
        assert!(woke >= a + 2_000_000);
        assert!(monotonic_ns() >= woke);
        // A deadline in the past returns at once (liveness only: no timing asserted).
        sleep_until(a);
        assert!(thread_cpu_ns() > 0);
        // After 2020-09-13 in ns since the epoch.
        assert!(realtime_ns() > 1_600_000_000_000_000_000);
    }
}
