//! What the daemon tells its log about the loop: the robot's state when the link comes up or
//! goes and whenever its latched faults change (as the loop reports it), and, looked at every
//! second in the status figures, demonstration ticks refused by reason with the fix, datagrams
//! refused at the ports, and a robot that never answered. Repeated conditions are logged at most once per interval, with the counts since
//! the last line.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use crate::controller::{Counters, LinkState};
use crate::status::{LoopReport, PortCounters, fault_names, status_names};
use rhythm_rt::LogLimit;

/// One line per condition per this interval at most.
const INTERVAL: Duration = Duration::from_secs(10);

/// The log's memory of the previous look.
#[derive(Debug)]
pub struct Watch {
    names: Vec<String>,
    joint_state: SocketAddr,
    link: LinkState,
    faults: u32,
    ports: Option<(PortCounters, PortCounters)>,
    ports_limit: LogLimit,
    learner: Counters,
    learner_limit: LogLimit,
    waiting_limit: LogLimit,
}

impl Watch {
    /// A watch of a daemon with DOF `names` whose joint states arrive at `joint_state`.
    pub fn new(names: Vec<String>, joint_state: SocketAddr) -> Self {
        Self {
            names,
            joint_state,
            link: LinkState::Waiting,
            faults: 0,
            ports: None,
            ports_limit: LogLimit::new(INTERVAL),
            learner: Counters::default(),
            learner_limit: LogLimit::new(INTERVAL),
            waiting_limit: LogLimit::new(INTERVAL),
        }
    }

    /// Looks at one status report, taken at `now`.
    pub fn observe(&mut self, report: &LoopReport, now: Instant) {
        self.waiting(report, now);
        self.rejections(report, now);
        self.refusals(report, now);
    }

    /// A robot that never answered: no targets are sent.
    fn waiting(&mut self, report: &LoopReport, now: Instant) {
        if report.core.link == LinkState::Waiting && self.waiting_limit.allow(now).is_some() {
            tracing::warn!(
                joint_state = %self.joint_state,
                "no JointState from the robot yet, so no targets are sent: is the joint server \
                 sending its states here (rhythm sim --state-to)?"
            );
        }
    }

    /// The robot link came up or went, or the robot's faults changed: the robot's state, said
    /// when it happens (before any target reaches a robot that comes up faulted).
    pub fn robot(&mut self, link: LinkState, status: u32, faults: u32) {
        let status = status_names(status).join(", ");
        let names = fault_names(faults).join(", ");
        match link {
            LinkState::Up if self.link != LinkState::Up && faults != 0 => tracing::warn!(
                faults = %names, %status,
                "robot link up: the robot reports a latched fault and ignores targets; clear it \
                 with `rhythm ctl reset-fault` (forwarded to daemon.robot.control)"
            ),
            LinkState::Up if self.link != LinkState::Up => {
                tracing::info!(%status, "robot link up: targets start from the measured posture")
            }
            LinkState::Lost => tracing::warn!(
                "robot link lost: no JointState within daemon.robot.timeout_ms; the targets \
                 restart from the measured posture when it comes back"
            ),
            _ if faults != 0 => tracing::warn!(
                faults = %names, %status,
                "the robot latched a fault and ignores targets: the arm does not move until \
                 `rhythm ctl reset-fault`"
            ),
            _ if self.faults != 0 => {
                tracing::info!(%status, "the robot's faults are cleared: the arm follows again")
            }
            _ => {}
        }
        self.link = link;
        self.faults = faults;
    }

    fn rejections(&mut self, report: &LoopReport, now: Instant) {
        let (c, before) = (&report.core.counters, &self.learner);
        if c.rejected_samples == before.rejected_samples {
            return;
        }
        if self.learner_limit.allow(now).is_none() {
            return;
        }
        let beyond = c
            .rejected_beyond_range
            .saturating_sub(before.rejected_beyond_range);
        let not_finite = c
            .rejected_not_finite
            .saturating_sub(before.rejected_not_finite);
        let by_learner = c
            .rejected_by_learner
            .saturating_sub(before.rejected_by_learner);
        let ranges = self
            .names
            .iter()
            .zip(&report.core.range)
            .map(|(name, r)| match r {
                Some((lo, hi)) => format!("{name} [{lo:.4}, {hi:.4}]"),
                None => format!("{name} settling"),
            })
            .collect::<Vec<_>>()
            .join(", ");
        if beyond > 0 {
            tracing::warn!(
                ticks = beyond, %ranges,
                "demonstration refused: a value lies beyond ten times its DOF's range from the \
                 centre. Fix: remove `min` and `max` from `daemon.input.dofs` to learn each range \
                 from the demonstration, or set them to the channel's extent in its own units"
            );
        }
        if not_finite > 0 {
            tracing::warn!(
                ticks = not_finite,
                "demonstration refused: a channel's value is not a finite number. Fix the \
                 feeder or its device: every channel a DOF reads must carry a number"
            );
        }
        if by_learner > 0 {
            tracing::warn!(
                ticks = by_learner,
                "demonstration refused by the learner (see `rhythm ctl status`: learner.why)"
            );
        }
        self.learner = *c;
    }

    fn refusals(&mut self, report: &LoopReport, now: Instant) {
        let current = (report.input, report.robot);
        let Some((input, robot)) = self.ports else {
            self.ports = Some(current);
            return;
        };
        let refused = current.0.refused() + current.1.refused() - input.refused() - robot.refused();
        if refused == 0 || self.ports_limit.allow(now).is_none() {
            return;
        }
        for (port, before, after) in [
            ("input", input, current.0),
            ("joint_state", robot, current.1),
        ] {
            let refused = after.refused() - before.refused();
            if refused > 0 {
                tracing::warn!(
                    port,
                    refused,
                    framing = after.framing - before.framing,
                    version = after.version - before.version,
                    value = after.value - before.value,
                    foreign = after.foreign - before.foreign,
                    "datagrams refused since the last report (foreign: from a source not in \
                     daemon.input.allow, or not the robot)"
                );
            }
        }
        self.ports = Some(current);
    }
}
