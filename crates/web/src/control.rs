//! The page's commands on the daemon's control path, as `rhythm ctl` sends them: signed with the
//! key the server holds (the page never sees it), each answered with the daemon's reply, and
//! the page's relative Ω turned into rad/s against the Ω the replay started at.

use std::net::SocketAddr;
use std::sync::Mutex;
use std::time::Duration;

use rhythm_daemon::client;
use rhythm_wire::{Command, ControlKey, Mode, Modulation, ReplyCode};
use serde_json::{Value, json};

/// How long a command waits for the daemon's reply.
pub const TIMEOUT: Duration = Duration::from_secs(2);

/// The daemon's control port and key, and the Ω a relative Ω is a factor of.
pub struct ControlPath {
    to: SocketAddr,
    key: Option<ControlKey>,
    base_omega: Mutex<Option<f64>>,
}

impl std::fmt::Debug for ControlPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlPath")
            .field("to", &self.to)
            .field("signed", &self.key.is_some())
            .finish()
    }
}

fn code_name(code: ReplyCode) -> &'static str {
    match code {
        ReplyCode::Ok => "ok",
        ReplyCode::Rejected => "rejected",
        ReplyCode::NotFound => "not found",
        ReplyCode::Unsupported => "unsupported",
        ReplyCode::Failed => "failed",
    }
}

impl ControlPath {
    /// Commands to the daemon's control port `to`, signed with `key` when it has one.
    pub fn new(to: SocketAddr, key: Option<ControlKey>) -> Self {
        Self {
            to,
            key,
            base_omega: Mutex::new(None),
        }
    }

    /// The daemon's status JSON, as `rhythm ctl status --json` prints it, or why there is none.
    pub fn status(&self) -> Result<String, String> {
        let reply = client::request(self.to, self.key.as_ref(), Command::Status, TIMEOUT)
            .map_err(|e| e.to_string())?;
        match reply.code {
            ReplyCode::Ok => Ok(reply.text.as_str().to_owned()),
            code => Err(format!("{}: {}", code_name(code), reply.text.as_str())),
        }
    }

    /// Sends `command` and describes the outcome for the page: `{"type":"reply","what",
    /// "ok","code","text"}`, the daemon's text as it is (a faulted robot's note included).
    fn send(&self, what: &str, command: Command) -> (bool, Value) {
        let (ok, code, text) = match client::request(self.to, self.key.as_ref(), command, TIMEOUT) {
            Ok(reply) => (
                reply.code == ReplyCode::Ok,
                code_name(reply.code),
                reply.text.as_str().to_owned(),
            ),
            Err(e) => (false, "no reply", e.to_string()),
        };
        (
            ok,
            json!({ "type": "reply", "what": what, "ok": ok, "code": code, "text": text }),
        )
    }

    /// Clock 0's Ω from the status (rad/s).
    fn omega_now(&self) -> Option<f64> {
        let status: Value = serde_json::from_str(&self.status().ok()?).ok()?;
        status["omega"][0]
            .as_f64()
            .filter(|w| w.is_finite() && *w > 0.0)
    }

    fn base(&self) -> std::sync::MutexGuard<'_, Option<f64>> {
        self.base_omega
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Switches the mode. Learning forgets the Ω a relative Ω refers to; a replay or a hold
    /// started takes it from the daemon.
    pub fn mode(&self, mode: Mode) -> Value {
        let name = mode.as_str();
        let (ok, reply) = self.send(&format!("mode {name}"), Command::SetMode(mode));
        if ok {
            *self.base() = match mode {
                Mode::Learn | Mode::Teach => None,
                Mode::Replay | Mode::Hold => self.omega_now(),
            };
        }
        reply
    }

    /// Modulates: `omega` as a factor of the Ω the replay started at, `r` and `g` as they are.
    pub fn set(&self, omega: Option<f64>, r: Option<f64>, g: Option<f64>) -> Value {
        let mut what = Vec::new();
        let omega = match omega {
            None => None,
            Some(factor) => {
                let base = {
                    let known = *self.base();
                    known.or_else(|| self.omega_now())
                };
                let Some(base) = base else {
                    return json!({
                        "type": "reply", "what": format!("set omega ×{factor}"), "ok": false,
                        "code": "no omega",
                        "text": "the daemon reports no Ω to scale: learn first",
                    });
                };
                *self.base() = Some(base);
                what.push(format!("omega ×{factor} = {:.3} rad/s", factor * base));
                Some(factor * base)
            }
        };
        if let Some(r) = r {
            what.push(format!("r={r}"));
        }
        if let Some(g) = g {
            what.push(format!("g={g}"));
        }
        let (_, reply) = self.send(
            &format!("set {}", what.join(" ")),
            Command::Modulate(Modulation { omega, r, g }),
        );
        reply
    }
}
