//! `rhythm ctl`: one command to a running daemon over its control port, signed with the key in
//! `daemon.control.key_file` when there is one; prints the reply (`status` as aligned lines, or
//! its JSON with `--json`; `recognize` as JSON) and exits non-zero unless the daemon answered Ok.
//! Its options go before or after the subcommand.

use super::ConfigArgs;
use anyhow::{Result, anyhow, bail};
use rhythm_daemon::client;
use rhythm_daemon::control::read_key;
use rhythm_daemon::status::Status;
use rhythm_io::clip;
use rhythm_wire::{Command, Modulation, Name, ReplyCode};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `rhythm ctl`.
#[derive(Debug, clap::Args)]
pub struct CtlArgs {
    /// The daemon's control address [daemon.net.control].
    #[arg(long, value_name = "ADDR", global = true)]
    pub to: Option<SocketAddr>,
    /// The shared secret (hex) to sign with [daemon.control.key_file].
    #[arg(long = "key-file", value_name = "FILE", global = true)]
    pub key_file: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(subcommand)]
    pub command: CtlCommand,
}

/// What to ask the daemon.
#[derive(Debug, clap::Subcommand)]
pub enum CtlCommand {
    /// Switch mode at the next tick: learn (follow and learn the demonstration), replay (play the
    /// learned movement), hold (hold the posture) or teach (the arm yields to a guiding hand and
    /// the daemon learns from its measured joints).
    Mode {
        /// learn, replay, hold or teach.
        mode: String,
    },
    /// Modulate the replay: `omega=RAD_PER_S` (0 to 37.7, i.e. 6 Hz), `r=FACTOR` (0 to 3; 1 = the
    /// learned amplitude), `g=ANCHOR` (-1 to 1: the centre, in the DOF's normalised units, where
    /// its configured [min, max] is [-1, 1]). A value outside its range is refused.
    Set {
        /// One to three of omega=…, r=…, g=….
        #[arg(required = true, value_name = "KEY=VALUE")]
        values: Vec<String>,
    },
    /// Store the current primitive in the store as NAME.json.
    Save {
        /// 1–64 bytes, no `/`.
        name: String,
    },
    /// Load NAME.json from the store and replay it.
    Load {
        /// A stored primitive.
        name: String,
    },
    /// Rank the stored primitives by similarity to the current one.
    Recognize,
    /// Print the daemon's status: mode, clocks, quality, the loop's timing and every counter by
    /// name.
    Status {
        /// Print the status JSON the daemon sent (for scripts) instead.
        #[arg(long)]
        json: bool,
    },
    /// Clear the robot's latched faults (forwarded to the joint server at daemon.robot.control)
    /// and restart the targets from its measured posture.
    ResetFault,
    /// Stop the daemon cleanly (final checkpoint).
    Shutdown,
}

fn modulation(values: &[String]) -> Result<Modulation> {
    let mut m = Modulation::default();
    for v in values {
        let (key, value) = v
            .split_once('=')
            .ok_or_else(|| anyhow!("`{}`: expected KEY=VALUE with KEY omega, r or g", clip(v)))?;
        let x: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("`{}` is not a number", clip(v)))?;
        let slot = match key.trim() {
            "omega" => &mut m.omega,
            "r" => &mut m.r,
            "g" => &mut m.g,
            other => bail!("`{}`: the keys are omega, r and g", clip(other)),
        };
        if slot.replace(x).is_some() {
            bail!("`{key}` given twice");
        }
    }
    rhythm_daemon::modulation::check(&m).map_err(|e| anyhow!("{e}: nothing sent"))?;
    Ok(m)
}

fn name(text: &str) -> Result<Name> {
    Name::new(text).map_err(|e| anyhow!("name `{}` {e}", clip(text)))
}

/// Sends the command and prints the reply.
pub fn run(args: CtlArgs) -> Result<()> {
    let config = args.config.load()?.daemon;
    let to = args.to.unwrap_or(config.net.control);
    let key_file = args.key_file.unwrap_or(config.control.key_file);
    let key = if key_file.as_os_str().is_empty() {
        None
    } else {
        Some(read_key(&key_file).map_err(|e| anyhow!("control key: {e}"))?)
    };
    let command = match &args.command {
        CtlCommand::Mode { mode } => Command::SetMode(
            mode.parse::<rhythm_wire::Mode>()
                .map_err(|_| anyhow!("mode `{mode}`: expected learn, replay, hold or teach"))?,
        ),
        CtlCommand::Set { values } => Command::Modulate(modulation(values)?),
        CtlCommand::Save { name: n } => Command::Save(name(n)?),
        CtlCommand::Load { name: n } => Command::Load(name(n)?),
        CtlCommand::Recognize => Command::Recognize,
        CtlCommand::Status { .. } => Command::Status,
        CtlCommand::ResetFault => Command::ResetFault,
        CtlCommand::Shutdown => Command::Shutdown,
    };
    let timeout = Duration::from_millis(config.control.timeout_ms);
    let reply = client::request(to, key.as_ref(), command, timeout)?;
    let text = reply.text.as_str();
    let readable = matches!(args.command, CtlCommand::Status { json: false });
    let shown = match serde_json::from_str::<serde_json::Value>(text) {
        Ok(v) if v.is_object() && readable && reply.code == ReplyCode::Ok => {
            let status = serde_json::from_value::<Status>(v)
                .map_err(|e| anyhow!("the daemon's status does not read as a status: {e}"))?;
            super::ctl_status::summary(&status).trim_end().to_owned()
        }
        Ok(v) if v.is_object() => serde_json::to_string_pretty(&v)?,
        _ => text.to_owned(),
    };
    if reply.code == ReplyCode::Ok {
        if !shown.is_empty() {
            println!("{shown}");
        }
        Ok(())
    } else {
        bail!("{:?}: {shown}", reply.code)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modulation_pairs() {
        let m = modulation(&["omega=12.5".into(), "r = 1.5".into()]).unwrap();
        assert_eq!((m.omega, m.r, m.g), (Some(12.5), Some(1.5), None));
        assert!(modulation(&["w=1".into()]).is_err());
        assert!(modulation(&["r=1".into(), "r=2".into()]).is_err());
        assert!(modulation(&["g=x".into()]).is_err());
        let e = modulation(&["r=100".into(), "g=5".into(), "omega=200".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("r = 100 is outside 0 to 3"), "{e}");
    }
}
