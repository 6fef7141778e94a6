//! The processes of a run on loopback, for the soak and the fault tests: free ports, the daemon's
//! configuration for a figure-8 on the right hand, `rhythm sim` and `rhythm daemon` started from
//! the `rhythm` binary, and the control client that asks them for status and gives commands.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rhythm_daemon::DaemonConfig;
use rhythm_daemon::client;
use rhythm_daemon::config::{ArmName, DofSource, Space};
use rhythm_daemon::status::Status;
use rhythm_learner::LearnerParams;
use rhythm_wire::{Command, ControlKey, ReplyCode};
use serde_json::Value;

use crate::child::{Child, Log};

/// The demonstration's pixel ranges that map onto the workspace (a figure-8 of 150 px ± 10 %
/// about the origin; screen y grows downwards).
pub const X_RANGE: (f64, f64) = (-200.0, 200.0);
/// See [`X_RANGE`].
pub const Y_RANGE: (f64, f64) = (100.0, -100.0);

/// How long a command waits for its reply.
pub const REPLY: Duration = Duration::from_secs(2);

/// Loopback ports that are free now (bound, then released for the processes to take).
pub fn free_ports<const N: usize>() -> std::io::Result<[u16; N]> {
    let sockets: Vec<UdpSocket> = (0..N)
        .map(|_| UdpSocket::bind("127.0.0.1:0"))
        .collect::<Result<_, _>>()?;
    let mut ports = [0u16; N];
    for (p, s) in ports.iter_mut().zip(&sockets) {
        *p = s.local_addr()?.port();
    }
    Ok(ports)
}

/// `127.0.0.1:port`.
pub fn loopback(port: u16) -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], port))
}

/// The daemon's four addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ports {
    /// Input samples.
    pub input: u16,
    /// Control.
    pub control: u16,
    /// Joint states in, targets out.
    pub joint_state: u16,
    /// The joint server the targets go to.
    pub robot: u16,
}

impl Ports {
    /// Four free loopback ports.
    pub fn free() -> std::io::Result<Ports> {
        let [input, control, joint_state, robot] = free_ports::<4>()?;
        Ok(Ports {
            input,
            control,
            joint_state,
            robot,
        })
    }
}

/// `base` on these ports, learning a figure-8 of device 1 (x, y in px, [`X_RANGE`] and
/// [`Y_RANGE`]) with the right hand in task space, its store in `store`.
pub fn figure8_daemon(base: &DaemonConfig, ports: Ports, store: PathBuf) -> DaemonConfig {
    let mut d = base.clone();
    d.net.input = loopback(ports.input);
    d.net.control = loopback(ports.control);
    d.net.joint_state = loopback(ports.joint_state);
    d.net.robot = loopback(ports.robot);
    d.store.dir = store;
    let dof = |name: &str, channel, (min, max)| DofSource {
        name: name.to_owned(),
        device: 1,
        channel,
        min: Some(min),
        max: Some(max),
    };
    d.input.dofs = vec![dof("x", 0, X_RANGE), dof("y", 1, Y_RANGE)];
    d.mapping.space = Space::Task;
    d.mapping.arm = ArmName::Right;
    d
}

/// The daemon's configuration as a `rhythm.toml` for `rhythm daemon --config`.
pub fn daemon_toml(daemon: &DaemonConfig, learner: &LearnerParams) -> Result<String, String> {
    #[derive(serde::Serialize)]
    struct File<'a> {
        learner: &'a LearnerParams,
        daemon: &'a DaemonConfig,
    }
    toml::to_string(&File { learner, daemon })
        .map_err(|e| format!("the daemon's configuration: {e}"))
}

/// Starts `rhythm sim` listening on `listen`, its states to `state_to`, any sender on loopback
/// as its peer, with `extra` arguments (faults, `--report`); its log in `dir/sim.log`.
pub fn start_sim(
    exe: &Path,
    dir: &Path,
    listen: SocketAddr,
    state_to: SocketAddr,
    extra: &[String],
) -> std::io::Result<Child> {
    let mut args: Vec<String> = [
        "sim",
        "--listen",
        &listen.to_string(),
        "--peer",
        "127.0.0.1:0",
        "--state-to",
        &state_to.to_string(),
    ]
    .map(str::to_owned)
    .to_vec();
    args.extend_from_slice(extra);
    Child::spawn("sim", exe, &args, dir, Log::Fresh(&dir.join("sim.log")))
}

/// Writes `config` to `dir/rhythm.toml` and starts `rhythm daemon --config` on it with `extra`
/// arguments (`--resume`, `--record`); its log in `dir/daemon.log` (appended to, so that a
/// restarted daemon's log follows the first one's).
pub fn start_daemon(
    exe: &Path,
    dir: &Path,
    config: &DaemonConfig,
    learner: &LearnerParams,
    extra: &[String],
) -> std::io::Result<Child> {
    let path = dir.join("rhythm.toml");
    let text = daemon_toml(config, learner).map_err(std::io::Error::other)?;
    std::fs::write(&path, text)?;
    let mut args = vec!["daemon".to_owned(), "--config".to_owned()];
    args.push(path.display().to_string());
    args.extend_from_slice(extra);
    Child::spawn(
        "daemon",
        exe,
        &args,
        dir,
        Log::Append(&dir.join("daemon.log")),
    )
}

/// Commands to the daemon (signed with its key, if it has one) and the joint server.
#[derive(Debug, Clone)]
pub struct Control {
    /// The daemon's control address.
    pub daemon: SocketAddr,
    /// The joint server's address.
    pub sim: SocketAddr,
    /// The daemon's control key.
    pub key: Option<ControlKey>,
}

impl Control {
    /// Sends `command` to `to` and waits for the reply: its code and text, or `None`.
    pub fn ask(&self, to: SocketAddr, command: Command) -> Option<(ReplyCode, String)> {
        let key = if to == self.daemon {
            self.key.as_ref()
        } else {
            None
        };
        client::request(to, key, command, REPLY)
            .ok()
            .map(|r| (r.code, r.text.as_str().to_owned()))
    }

    /// Sends `command` to the daemon; whether it answered `Ok`.
    pub fn daemon_ok(&self, command: Command) -> bool {
        matches!(self.ask(self.daemon, command), Some((ReplyCode::Ok, _)))
    }

    /// The status JSON of `to` (the daemon or the joint server).
    pub fn status_of(&self, to: SocketAddr) -> Option<Value> {
        match self.ask(to, Command::Status)? {
            (ReplyCode::Ok, text) => serde_json::from_str(&text).ok(),
            _ => None,
        }
    }

    /// The daemon's status.
    pub fn status(&self) -> Option<Status> {
        match self.ask(self.daemon, Command::Status)? {
            (ReplyCode::Ok, text) => serde_json::from_str(&text).ok(),
            _ => None,
        }
    }

    /// Polls the daemon's status every 100 ms until `ready` holds; the last status, or `None`
    /// after `limit`.
    pub fn wait_for(&self, limit: Duration, ready: impl Fn(&Status) -> bool) -> Option<Status> {
        let until = Instant::now() + limit;
        loop {
            if let Some(s) = self.status()
                && ready(&s)
            {
                return Some(s);
            }
            if Instant::now() >= until {
                return None;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_daemon_s_configuration_round_trips_through_toml() {
        let ports = Ports {
            input: 7000,
            control: 7001,
            joint_state: 7002,
            robot: 7003,
        };
        let d = figure8_daemon(&DaemonConfig::default(), ports, PathBuf::from("/tmp/store"));
        let learner = LearnerParams::default();
        let text = daemon_toml(&d, &learner).unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        let back: DaemonConfig = table["daemon"].clone().try_into().unwrap();
        assert_eq!(back, d);
        let params: LearnerParams = table["learner"].clone().try_into().unwrap();
        assert_eq!(params, learner);
        assert_eq!(back.net.robot, loopback(7003));
        assert_eq!(back.input.dofs.len(), 2);
    }

    #[test]
    fn free_ports_are_distinct() {
        let p = Ports::free().unwrap();
        let all = [p.input, p.control, p.joint_state, p.robot];
        assert!(all.iter().all(|&a| a != 0));
        assert!((1..4).all(|i| !all[..i].contains(&all[i])));
    }
}
