//! Real-time scheduling of the calling thread: SCHED_FIFO, `mlockall` with the heap kept,
//! timer slack and CPU affinity, asked for once with a [`Request`].
#![allow(unsafe_code)]

use std::io;

/// What a real-time thread asks of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Request {
    /// SCHED_FIFO at this priority (1–99); 0 does not ask for it.
    pub fifo_priority: i32,
    /// Lock the process's current and future pages in memory, and keep its heap.
    pub mlock: bool,
    /// Run only on this CPU (None: wherever the kernel places the thread).
    pub cpu: Option<usize>,
    /// Refuse to run without SCHED_FIFO: [`make_realtime`] returns an error instead of
    /// continuing as a normal thread.
    pub require: bool,
}

/// What the calling thread got of a [`Request`].
#[derive(Debug)]
pub struct Granted {
    /// SCHED_FIFO at this priority, or why not (None: not asked for).
    pub fifo: Option<Result<i32, io::Error>>,
    /// mlockall, or why not (None: not asked for).
    pub mlock: Option<Result<(), io::Error>>,
    /// Pinned to this CPU, or why not (None: not asked for).
    pub cpu: Option<Result<usize, io::Error>>,
    /// Timer slack set to 1 ns, which matters where FIFO is refused: a normal thread's sleeps
    /// are otherwise rounded by 50 µs.
    pub slack: Result<(), io::Error>,
}

impl Granted {
    /// Whether everything asked for was granted.
    pub fn complete(&self) -> bool {
        self.fifo.as_ref().is_none_or(|r| r.is_ok())
            && self.mlock.as_ref().is_none_or(|r| r.is_ok())
            && self.cpu.as_ref().is_none_or(|r| r.is_ok())
    }

    /// Whether the thread runs under SCHED_FIFO.
    pub fn fifo(&self) -> bool {
        matches!(self.fifo, Some(Ok(_)))
    }

    /// Whether the process's memory is locked.
    pub fn locked(&self) -> bool {
        matches!(self.mlock, Some(Ok(())))
    }

    /// One line for a log: each part asked for, "granted" or why not.
    pub fn describe(&self) -> String {
        fn part<T>(r: &Option<Result<T, io::Error>>) -> String {
            match r {
                Some(Ok(_)) => "granted".to_owned(),
                Some(Err(e)) => e.to_string(),
                None => "not asked".to_owned(),
            }
        }
        format!(
            "SCHED_FIFO: {}; mlockall: {}; CPU affinity: {}; 1 ns timer slack: {}",
            part(&self.fifo),
            part(&self.mlock),
            part(&self.cpu),
            if self.slack.is_ok() { "set" } else { "refused" },
        )
    }
}

/// Real-time scheduling was required and not granted.
#[derive(Debug, thiserror::Error)]
#[error(
    "real-time scheduling is required (require_realtime = true) but SCHED_FIFO {reason}; \
     run as root or grant CAP_SYS_NICE (or an rtprio limit), or set require_realtime = false"
)]
pub struct RealtimeRefused {
    /// Why: "was not asked for (fifo_priority = 0)" or "was refused: <the kernel's error>".
    pub reason: String,
}

/// Asks for what `request` names for the calling thread (and `mlockall` for the process), and
/// sets the thread's timer slack to 1 ns. With `request.require`, a thread left without
/// SCHED_FIFO is an error; otherwise what was refused is reported in [`Granted`].
pub fn make_realtime(request: &Request) -> Result<Granted, RealtimeRefused> {
    let fifo = (request.fifo_priority > 0).then(|| set_fifo(request.fifo_priority));
    if request.require {
        match &fifo {
            Some(Ok(_)) => {}
            Some(Err(e)) => {
                return Err(RealtimeRefused {
                    reason: format!("was refused: {e}"),
                });
            }
            None => {
                return Err(RealtimeRefused {
                    reason: "was not asked for (fifo_priority = 0)".to_owned(),
                });
            }
        }
    }
    let mlock = request.mlock.then(lock_memory);
    let cpu = request.cpu.map(|cpu| set_affinity(cpu).map(|()| cpu));
    let slack = set_timer_slack_ns(1);
    Ok(Granted {
        fifo,
        mlock,
        cpu,
        slack,
    })
}

/// Whether a thread of this process may run under SCHED_FIFO at `priority`: a short-lived
/// thread asks for it and reports the kernel's answer, so that a process can refuse to start
/// before its real-time thread exists.
pub fn probe_fifo(priority: i32) -> io::Result<()> {
    std::thread::Builder::new()
        .name("rhythm-rt-probe".to_owned())
        .spawn(move || set_fifo(priority).map(|_| ()))?
        .join()
        .map_err(|_| io::Error::other("the SCHED_FIFO probe thread panicked"))?
}

/// Puts the calling thread under SCHED_FIFO at `priority` (1–99).
fn set_fifo(priority: i32) -> io::Result<i32> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param; pthread_self() is the calling thread.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(priority)
    } else {
        Err(io::Error::from_raw_os_error(rc))
    }
}

/// Locks the process's current and future pages in memory and keeps its heap.
fn lock_memory() -> io::Result<()> {
    // SAFETY: mlockall takes flags only.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 {
        keep_heap();
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Keeps freed memory in the process: glibc's malloc neither trims the heap nor serves large
/// blocks with their own mappings, so no thread of the process unmaps memory. An unmapping
/// interrupts every core running the process (a TLB shootdown), the loop thread's too, and on
/// a nested VM such an interrupt costs a tick 100–400 µs of CPU time.
fn keep_heap() {
    #[cfg(target_env = "gnu")]
    // SAFETY: mallopt takes two integers; an option it does not know is refused (returns 0).
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, -1);
        libc::mallopt(libc::M_MMAP_MAX, 0);
    }
}

/// Sets the calling thread's timer slack (ns, at least 1), so that its sleeps end as close to
/// their deadline as the kernel can.
fn set_timer_slack_ns(ns: u64) -> io::Result<()> {
    let ns = libc::c_ulong::try_from(ns)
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

/// Pins the calling thread to `cpu`.
fn set_affinity(cpu: usize) -> io::Result<()> {
    // CPU_SETSIZE is a positive constant (1024).
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "CPU {cpu} is beyond the {} a cpu_set_t holds",
                libc::CPU_SETSIZE
            ),
        ));
    }
    // SAFETY: an all-zero cpu_set_t is the empty set; CPU_SET writes a bit within it (cpu is
    // below CPU_SETSIZE); pid 0 is the calling thread and the size is the set's own.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// The CPU the calling thread runs on now.
pub fn current_cpu() -> io::Result<usize> {
    // SAFETY: sched_getcpu takes no arguments.
    let rc = unsafe { libc::sched_getcpu() };
    usize::try_from(rc).map_err(|_| io::Error::last_os_error())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_pinned_to_a_cpu_runs_there_and_a_cpu_beyond_the_set_is_refused() {
        std::thread::spawn(|| {
            let granted = make_realtime(&Request {
                cpu: Some(0),
                ..Request::default()
            })
            .unwrap();
            assert!(matches!(granted.cpu, Some(Ok(0))), "{}", granted.describe());
            assert!(granted.slack.is_ok());
            assert_eq!(current_cpu().unwrap(), 0);
            let far = make_realtime(&Request {
                cpu: Some(1 << 20),
                ..Request::default()
            })
            .unwrap();
            assert!(!far.complete());
            let e = far.cpu.unwrap().unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn required_realtime_is_granted_exactly_when_the_kernel_permits_fifo() {
        std::thread::spawn(|| {
            let permitted = probe_fifo(10);
            let required = make_realtime(&Request {
                fifo_priority: 10,
                require: true,
                ..Request::default()
            });
            match (permitted, required) {
                (Ok(()), Ok(granted)) => assert!(granted.fifo()),
                (Err(e), Err(refused)) => {
                    assert!(refused.reason.contains(&e.to_string()), "{refused}");
                    assert!(refused.to_string().contains("require_realtime"));
                }
                (p, r) => panic!("probe {p:?} but required {r:?}"),
            }
            let unasked = make_realtime(&Request {
                require: true,
                ..Request::default()
            })
            .unwrap_err();
            assert!(unasked.reason.contains("fifo_priority = 0"), "{unasked}");
            let optional = make_realtime(&Request::default()).unwrap();
            assert!(optional.fifo.is_none() && optional.complete());
        })
        .join()
        .unwrap();
    }
}
