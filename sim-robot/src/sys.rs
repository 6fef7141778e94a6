//! The few Linux calls the real-time loop needs, each wrapped safely: the monotonic clock,
//! absolute-deadline sleep, SCHED_FIFO, mlockall, timer slack, and the stop signals.
//!
//! This is the only module of the crate with `unsafe` code.
#![allow(unsafe_code)]

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

fn timespec(t: Duration) -> libc::timespec {
    libc::timespec {
        // CLOCK_MONOTONIC readings fit i64 seconds for 292 billion years.
        tv_sec: t.as_secs() as libc::time_t,
        tv_nsec: libc::c_long::from(t.subsec_nanos() as i32),
    }
}

/// CLOCK_MONOTONIC now, as time since its (boot-time) epoch.
pub fn monotonic_now() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux, so
    // the call cannot fail and writes a normalised value.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline` (an absolute time, as
/// [`monotonic_now`] gives), resuming after signals; returns at once if it has passed.
pub fn sleep_until(deadline: Duration) {
    let ts = timespec(deadline);
    loop {
        // SAFETY: `ts` is a valid timespec read by the call; the remaining-time pointer may be
        // null with TIMER_ABSTIME.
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

/// Puts the calling thread under SCHED_FIFO at `priority` (1–99).
pub fn set_fifo(priority: i32) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Locks the process's current and future pages in memory.
pub fn lock_memory() -> io::Result<()> {
    // SAFETY: mlockall takes flags only.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Sets the calling thread's timer slack, so that its sleeps end as close to their deadline as
/// the kernel can (the default slack is 50 µs).
pub fn set_timer_slack(slack: Duration) -> io::Result<()> {
    let ns = libc::c_ulong::try_from(slack.as_nanos())
        .unwrap_or(libc::c_ulong::MAX)
        .max(1);
    // SAFETY: PR_SET_TIMERSLACK takes one unsigned long argument; the others are unused.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns, 0, 0, 0) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_stop_signal(_signal: libc::c_int) {
    // Async-signal-safe: a store to a static atomic.
    STOP_REQUESTED.store(true, Ordering::SeqCst);
}

/// Installs handlers for SIGINT and SIGTERM that set a flag, and returns the flag. The
/// handlers reset themselves: a second signal of the same kind terminates the process as
/// usual, for when a clean stop hangs.
pub fn stop_on_signals() -> io::Result<&'static AtomicBool> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is a valid value (empty mask, no flags); we then set a
        // handler of the signature sa_handler expects, whose body is async-signal-safe.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_stop_signal as extern "C" fn(libc::c_int) as usize;
            action.sa_flags = libc::SA_RESETHAND | libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(&STOP_REQUESTED)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_monotonic_clock_moves_forward_and_sleep_until_returns_after_the_deadline() {
        let a = monotonic_now();
        let deadline = a + Duration::from_micros(200);
        sleep_until(deadline);
        assert!(monotonic_now() >= deadline);
        // A deadline in the past returns at once (liveness only: no timing asserted).
        sleep_until(a);
    }

    #[test]
    fn timer_slack_can_be_set_on_this_thread() {
        set_timer_slack(Duration::from_nanos(1)).unwrap();
    }
}
