//! The soak's child processes — the joint server, the daemon, the load — run from the `rhythm`
//! binary with their logs in the run's directory, killed if the soak ends early, and their
//! resident memory read from `/proc`.

use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The log file a child's standard error goes to.
#[derive(Debug, Clone, Copy)]
pub enum Log<'a> {
    /// A new file (one there already is truncated).
    Fresh(&'a Path),
    /// Appended to (created if there is none), as when a process is started again.
    Append(&'a Path),
}

impl Log<'_> {
    fn open(self) -> std::io::Result<std::fs::File> {
        match self {
            Log::Fresh(path) => std::fs::File::create(path),
            Log::Append(path) => std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(path),
        }
    }
}

/// A child process; dropping it kills it (SIGKILL) unless it has exited.
#[derive(Debug)]
pub struct Child {
    name: &'static str,
    child: std::process::Child,
}

impl Child {
    /// Starts `exe args…` in `dir`, its standard error to `log` and its output discarded.
    pub fn spawn(
        name: &'static str,
        exe: &Path,
        args: &[String],
        dir: &Path,
        log: Log,
    ) -> std::io::Result<Child> {
        let child = Command::new(exe)
            .args(args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log.open()?)
            .spawn()?;
        Ok(Child { name, child })
    }

    /// What the soak calls it.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Its exit status, if it has exited.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Waits up to `limit` for it to exit by itself.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            if let Some(status) = self.exited() {
                return Some(status);
            }
            if start.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Kills it (SIGKILL) and reaps it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Its memory now, if it is still running.
    pub fn memory(&self) -> Option<Memory> {
        Memory::of(self.pid())
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        if self.exited().is_none() {
            self.kill();
        }
    }
}

/// Resident memory of a process, from `/proc/PID/status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Memory {
    /// Resident set size now (KiB).
    pub rss_kib: u64,
    /// The largest resident set size so far (KiB).
    pub hwm_kib: u64,
}

impl Memory {
    /// The memory of process `pid`, if it exists.
    pub fn of(pid: u32) -> Option<Memory> {
        let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        Memory::parse(&text)
    }

    /// The memory of this process.
    pub fn own() -> Option<Memory> {
        Memory::of(std::process::id())
    }

    /// `VmRSS` and `VmHWM` from the text of a `/proc/PID/status`.
    pub fn parse(status: &str) -> Option<Memory> {
        let field = |name: &str| {
            status.lines().find_map(|l| {
                l.strip_prefix(name)?
                    .trim()
                    .strip_suffix("kB")?
                    .trim()
                    .parse::<u64>()
                    .ok()
            })
        };
        Some(Memory {
            rss_kib: field("VmRSS:")?,
            hwm_kib: field("VmHWM:")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_is_read_from_proc_status() {
        let text = "Name:\trhythm\nVmHWM:\t   41236 kB\nVmRSS:\t   40000 kB\nThreads:\t5\n";
        assert_eq!(
            Memory::parse(text),
            Some(Memory {
                rss_kib: 40_000,
                hwm_kib: 41_236
            })
        );
        assert_eq!(Memory::parse("VmRSS:\t12 kB\n"), None);
        let own = Memory::own().unwrap();
        assert!(own.rss_kib > 0 && own.hwm_kib >= own.rss_kib);
    }

    #[test]
    fn a_child_is_killed_when_dropped() {
        let dir = std::env::temp_dir();
        let log = dir.join(format!("rhythm-soak-child-{}.log", std::process::id()));
        let mut child = Child::spawn(
            "sleeper",
            Path::new("/bin/sleep"),
            &["30".to_owned()],
            &dir,
            Log::Fresh(&log),
        )
        .unwrap();
        assert_eq!(child.name(), "sleeper");
        assert!(child.memory().is_some() && child.exited().is_none());
        let pid = child.pid();
        drop(child);
        // Reaped: no such process any more.
        assert!(Memory::of(pid).is_none());
        let _ = std::fs::remove_file(log);
    }
}
