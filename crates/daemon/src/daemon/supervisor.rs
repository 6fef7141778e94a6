//! The tokio side of a running daemon: the control socket served, loop events answered,
//! checkpoints, `save`/`load`/`recognize` against the store, the status JSON, commands forwarded
//! to the joint server, and a clean stop on SIGINT, SIGTERM or `Shutdown`.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;
use rhythm_learner::LearnerParams;
use rhythm_wire::{Command, ControlKey, MAX_DATAGRAM, Message, Name, Reply, ReplyCode};
use tokio::sync::Notify;

use super::DaemonError;
use super::build::snapshot_pool;
use super::store::Store;
use crate::client::ClientError;
use crate::control::{Gate, reply_text};
use crate::runtime::{LoopCommand, LoopEvent, Purpose};
use crate::watch::Watch;

/// Why the joint server did not do what it was asked.
#[derive(Debug, thiserror::Error)]
enum RobotError {
    /// It answered, but not Ok.
    #[error("the joint server at {to} answered {code:?}: {text}")]
    Refused {
        to: SocketAddr,
        code: ReplyCode,
        text: String,
    },
    /// It did not answer in time.
    #[error(
        "no answer from the joint server's control at {to} within {timeout:?}: check \
         daemon.robot.control, and that daemon.robot.key_file holds the joint server's \
         key if it has one (a refused command gets no answer)"
    )]
    Silent { to: SocketAddr, timeout: Duration },
    /// The request could not be made.
    #[error("the joint server at {to}: {source}")]
    Client { to: SocketAddr, source: ClientError },
    /// The blocking task that made the request failed.
    #[error("the joint server at {to}: {source}")]
    Task {
        to: SocketAddr,
        source: tokio::task::JoinError,
    },
}

#[derive(Debug)]
enum Waiting {
    /// The reply is the loop's outcome.
    Outcome,
    /// The reply is the status JSON.
    Status,
    /// A status for the periodic log, no reply.
    Log,
    /// The final status, while stopping.
    Final,
    /// Save the snapshot under this name.
    Save(Name),
    /// Rank the store against the snapshot.
    Recognize,
    /// A load; its parameters become current when done.
    Load(Box<LearnerParams>),
    /// A reset of the targets, after the joint server's answer to the forwarded ResetFault.
    Reset(Result<String, RobotError>),
}

#[derive(Debug)]
pub(super) struct Pending {
    id: u64,
    to: Option<(SocketAddr, u64)>,
    deadline: Instant,
    waiting: Waiting,
}

/// The tokio side's state: who waits for which loop answer, the store, the joint server.
pub(super) struct Supervisor {
    pub(super) names: Vec<String>,
    pub(super) store: Store,
    pub(super) n_dof: usize,
    pub(super) period_ns: u64,
    pub(super) params: LearnerParams,
    pub(super) gate: Gate,
    pub(super) commands: Sender<LoopCommand>,
    pub(super) pending: Vec<Pending>,
    pub(super) next_id: u64,
    pub(super) stopping: bool,
    pub(super) final_status: Option<String>,
    pub(super) watch: Watch,
    pub(super) handle_signals: bool,
    /// Where ResetFault is forwarded, and its key.
    pub(super) robot_control: SocketAddr,
    pub(super) robot_key: Option<ControlKey>,
    /// The robot's latched faults as last reported by the loop.
    pub(super) robot_faults: u32,
    /// Whether the joint server was put in guided mode for teach (and must be made stiff
    /// again when the daemon leaves it).
    pub(super) teaching: bool,
}

impl Supervisor {
    /// Serves control and loop events until the loop has stopped.
    pub(super) async fn serve(
        &mut self,
        control: UdpSocket,
        mut events: tokio::sync::mpsc::Receiver<LoopEvent>,
        stop: Arc<Notify>,
    ) -> Result<(), DaemonError> {
        let socket =
            tokio::net::UdpSocket::from_std(control).map_err(DaemonError::ControlSocket)?;
        // Looked at on each housekeeping tick: a stop signal is served within 100 ms.
        let signalled = match self.handle_signals {
            true => Some(rhythm_rt::signal::stop_on_signals().map_err(DaemonError::Signals)?),
            false => None,
        };
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut housekeeping = tokio::time::interval(Duration::from_millis(100));
        // The first look at the counters (and at a robot that never answered) comes after 3 s,
        // then one every second.
        let mut last_log = Instant::now() + Duration::from_secs(2);
        loop {
            tokio::select! {
                received = socket.recv_from(&mut buf) => {
                    if let Ok((n, from)) = received {
                        self.on_datagram(&socket, &buf[..n], from).await;
                    }
                }
                event = events.recv() => match event {
                    Some(LoopEvent::Stopped) | None => break,
                    Some(event) => self.on_event(&socket, event).await,
                },
                _ = stop.notified() => self.begin_shutdown("requested"),
                _ = housekeeping.tick() => {
                    if signalled.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)) {
                        self.begin_shutdown("SIGINT or SIGTERM");
                    }
                    self.expire(&socket).await;
                    if last_log.elapsed() >= Duration::from_secs(1) {
                        last_log = Instant::now();
                        self.ask(LoopCommand::Status { id: 0 }, None, Waiting::Log);
                    }
                }
            }
        }
        // Answer whatever is still waiting: the loop is gone.
        for p in std::mem::take(&mut self.pending) {
            if let Some((to, counter)) = p.to {
                send_reply(
                    &socket,
                    to,
                    counter,
                    ReplyCode::Failed,
                    "the daemon stopped",
                )
                .await;
            }
        }
        Ok(())
    }

    fn begin_shutdown(&mut self, why: &str) {
        if self.stopping {
            return;
        }
        self.stopping = true;
        tracing::info!("stopping ({why}): final checkpoint");
        self.ask(LoopCommand::Status { id: 0 }, None, Waiting::Final);
        // Shutdown is not a request with an id: the loop answers with its last snapshot.
        let _ = self.commands.send(LoopCommand::Shutdown);
    }

    /// Sends a command with a fresh id to the loop and remembers who waits for it.
    fn ask(
        &mut self,
        command: LoopCommand,
        to: Option<(SocketAddr, u64)>,
        waiting: Waiting,
    ) -> bool {
        let id = self.next_id;
        self.next_id += 1;
        let command = match command {
            LoopCommand::SetMode { mode, .. } => LoopCommand::SetMode { id, mode },
            LoopCommand::Modulate { modulation, .. } => LoopCommand::Modulate { id, modulation },
            LoopCommand::ResetFault { .. } => LoopCommand::ResetFault { id },
            LoopCommand::Status { .. } => LoopCommand::Status { id },
            LoopCommand::Snapshot { purpose, .. } => LoopCommand::Snapshot { id, purpose },
            LoopCommand::Load {
                learner, snapshots, ..
            } => LoopCommand::Load {
                id,
                learner,
                snapshots,
            },
            other => other,
        };
        if self.commands.try_send(command).is_err() {
            return false;
        }
        self.pending.push(Pending {
            id,
            to,
            deadline: Instant::now() + Duration::from_secs(2),
            waiting,
        });
        true
    }

    async fn on_datagram(
        &mut self,
        socket: &tokio::net::UdpSocket,
        bytes: &[u8],
        from: SocketAddr,
    ) {
        let Ok(control) = self.gate.admit(bytes, from, Instant::now()) else {
            return;
        };
        let to = Some((from, control.counter));
        let asked = match control.command {
            Command::SetMode(mode) => {
                // Teach needs the arm guided (it yields to the hand); leaving teach needs it
                // stiff again before anything else moves it. Either is asked of the joint
                // server first, and the switch is refused if it does not answer.
                if mode == rhythm_wire::Mode::Teach || self.teaching {
                    let guided = mode == rhythm_wire::Mode::Teach;
                    let robot_mode = if guided {
                        rhythm_wire::Mode::Teach
                    } else {
                        rhythm_wire::Mode::Hold
                    };
                    if let Err(e) = self.forward_robot(Command::SetMode(robot_mode)).await {
                        let what = if guided { "enter" } else { "leave" };
                        let text = format!("the joint server did not {what} guided mode: {e}");
                        tracing::warn!("{text}");
                        send_reply(socket, from, control.counter, ReplyCode::Failed, &text).await;
                        return;
                    }
                    self.teaching = guided;
                }
                self.ask(LoopCommand::SetMode { id: 0, mode }, to, Waiting::Outcome)
            }
            Command::Modulate(modulation) => self.ask(
                LoopCommand::Modulate { id: 0, modulation },
                to,
                Waiting::Outcome,
            ),
            Command::ResetFault => {
                let robot = self.forward_reset().await;
                self.ask(LoopCommand::ResetFault { id: 0 }, to, Waiting::Reset(robot))
            }
            Command::Status => self.ask(LoopCommand::Status { id: 0 }, to, Waiting::Status),
            Command::Save(name) => self.ask(
                LoopCommand::Snapshot {
                    id: 0,
                    purpose: Purpose::Save(name),
                },
                to,
                Waiting::Save(name),
            ),
            Command::Recognize => self.ask(
                LoopCommand::Snapshot {
                    id: 0,
                    purpose: Purpose::Recognize,
                },
                to,
                Waiting::Recognize,
            ),
            Command::Load(name) => match self.store.load(name.as_str(), self.n_dof, self.period_ns)
            {
                Ok((learner, params)) => {
                    let snapshots = snapshot_pool(&learner);
                    self.ask(
                        LoopCommand::Load {
                            id: 0,
                            learner,
                            snapshots,
                        },
                        to,
                        Waiting::Load(Box::new(params)),
                    )
                }
                Err(e) => {
                    let text = e.to_string();
                    send_reply(socket, from, control.counter, e.code(), &text).await;
                    return;
                }
            },
            Command::Shutdown => {
                send_reply(socket, from, control.counter, ReplyCode::Ok, "stopping").await;
                self.begin_shutdown("Shutdown command");
                return;
            }
            Command::Push(_) => {
                send_reply(
                    socket,
                    from,
                    control.counter,
                    ReplyCode::Unsupported,
                    "the daemon does not serve Push: send it to the simulator",
                )
                .await;
                return;
            }
        };
        if !asked {
            send_reply(
                socket,
                from,
                control.counter,
                ReplyCode::Failed,
                "the loop is busy",
            )
            .await;
        }
    }

    /// Forwards a ResetFault to the joint server's control address (signed with its key, if
    /// configured): its answer, or why there was none.
    async fn forward_reset(&self) -> Result<String, RobotError> {
        self.forward_robot(Command::ResetFault).await
    }

    /// Sends `command` to the joint server's control address (signed with its key, if
    /// configured): its answer, or why there was none.
    async fn forward_robot(&self, command: Command) -> Result<String, RobotError> {
        let (to, key) = (self.robot_control, self.robot_key.clone());
        let timeout = Duration::from_millis(500);
        let asked = tokio::task::spawn_blocking(move || {
            crate::client::request(to, key.as_ref(), command, timeout)
        })
        .await;
        match asked {
            Ok(Ok(reply)) if reply.code == ReplyCode::Ok => Ok(reply.text.as_str().to_owned()),
            Ok(Ok(reply)) => Err(RobotError::Refused {
                to,
                code: reply.code,
                text: reply.text.as_str().to_owned(),
            }),
            Ok(Err(ClientError::Timeout { .. })) => Err(RobotError::Silent { to, timeout }),
            Ok(Err(source)) => Err(RobotError::Client { to, source }),
            Err(source) => Err(RobotError::Task { to, source }),
        }
    }

    fn take_pending(&mut self, id: u64) -> Option<Pending> {
        let i = self.pending.iter().position(|p| p.id == id)?;
        Some(self.pending.swap_remove(i))
    }

    async fn on_event(&mut self, socket: &tokio::net::UdpSocket, event: LoopEvent) {
        match event {
            LoopEvent::Done { id, outcome } => {
                let Some(p) = self.take_pending(id) else {
                    return;
                };
                if let (Waiting::Load(params), ReplyCode::Ok) = (&p.waiting, outcome.code) {
                    self.params = (**params).clone();
                }
                let (code, text) = match &p.waiting {
                    Waiting::Reset(Ok(robot)) => {
                        tracing::info!(robot = %robot, "reset-fault: forwarded to the robot");
                        (outcome.code, format!("robot: {robot}; {}", outcome.message))
                    }
                    Waiting::Reset(Err(e)) => {
                        tracing::warn!("reset-fault: {e}");
                        (
                            ReplyCode::Failed,
                            format!(
                                "the robot's faults were not cleared: {e}; {}",
                                outcome.message
                            ),
                        )
                    }
                    _ => {
                        self.robot_faults = outcome.robot_faults.bits();
                        let note = crate::status::fault_note(self.robot_faults);
                        (outcome.code, format!("{}{note}", outcome.message))
                    }
                };
                if let Some((to, counter)) = p.to {
                    send_reply(socket, to, counter, code, &text).await;
                }
            }
            LoopEvent::Status { id, report } => {
                let Some(p) = self.take_pending(id) else {
                    return;
                };
                self.robot_faults = report.core.robot_faults;
                let text = report.to_json(&self.gate.counters, self.store.checkpoints());
                match p.waiting {
                    Waiting::Final => {
                        tracing::info!(status = %text, "final status");
                        self.final_status = Some(text);
                    }
                    Waiting::Log => self.watch.observe(&report, Instant::now()),
                    _ => {
                        if let Some((to, counter)) = p.to {
                            send_reply(socket, to, counter, ReplyCode::Ok, &text).await;
                        }
                    }
                }
            }
            LoopEvent::Snapshot {
                id,
                purpose,
                snapshot,
                ..
            } => {
                let primitive = snapshot.to_primitive(&self.params, &self.names);
                let _ = self
                    .commands
                    .try_send(LoopCommand::ReturnSnapshot(snapshot));
                match purpose {
                    Purpose::Checkpoint | Purpose::Shutdown => self.store.checkpoint(&primitive),
                    Purpose::Save(_) | Purpose::Recognize => {
                        let Some(p) = id.and_then(|id| self.take_pending(id)) else {
                            return;
                        };
                        let (code, text) = match &p.waiting {
                            Waiting::Save(name) => {
                                let (code, text) = match self.store.save(name.as_str(), &primitive)
                                {
                                    Ok(path) => {
                                        (ReplyCode::Ok, format!("saved {}", path.display()))
                                    }
                                    Err(e) => (e.code(), e.to_string()),
                                };
                                (code, text + &crate::status::fault_note(self.robot_faults))
                            }
                            _ => (ReplyCode::Ok, self.store.recognize(&primitive)),
                        };
                        if let Some((to, counter)) = p.to {
                            send_reply(socket, to, counter, code, &text).await;
                        }
                    }
                }
            }
            LoopEvent::SnapshotSkipped { id, purpose } => {
                if matches!(purpose, Purpose::Checkpoint | Purpose::Shutdown) {
                    tracing::warn!(
                        ?purpose,
                        "checkpoint skipped: every snapshot buffer was in flight"
                    );
                }
                if let Some(p) = id.and_then(|id| self.take_pending(id))
                    && let Some((to, counter)) = p.to
                {
                    send_reply(socket, to, counter, ReplyCode::Failed, "busy: try again").await;
                }
            }
            LoopEvent::Robot {
                link,
                status,
                faults,
            } => {
                self.robot_faults = faults;
                self.watch.robot(link, status, faults);
            }
            LoopEvent::Replaced { learner, snapshots } => drop((learner, snapshots)),
            LoopEvent::Discard(snapshot) => drop(snapshot),
            LoopEvent::Stopped => {}
        }
    }

    async fn expire(&mut self, socket: &tokio::net::UdpSocket) {
        let now = Instant::now();
        let (expired, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|p| p.deadline <= now);
        self.pending = kept;
        for p in expired {
            if let Some((to, counter)) = p.to {
                send_reply(
                    socket,
                    to,
                    counter,
                    ReplyCode::Failed,
                    "the loop did not answer in time",
                )
                .await;
            }
        }
    }
}

/// Sends one reply (its text clipped to what a reply carries).
async fn send_reply(
    socket: &tokio::net::UdpSocket,
    to: SocketAddr,
    counter: u64,
    code: ReplyCode,
    text: &str,
) {
    let reply = Reply {
        counter,
        code,
        text: reply_text(text),
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    if let Ok(n) = reply.encode(&mut buf) {
        let _ = socket.send_to(&buf[..n], to).await;
    }
}
