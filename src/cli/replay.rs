//! `rhythm replay PRIMITIVE.json --seconds S --trace TRACE.csv`: replaying a learned primitive,
//! continuing from its end state, with Ω, r and g modulated by the `[replay]` configuration.

use super::ConfigArgs;
use anyhow::{Result, anyhow, bail};
use rhythm_io::{TraceWriter, primitive_file};
use rhythm_learner::Learner;
use std::path::PathBuf;

/// Arguments of `rhythm replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The learned primitive (JSON, as written by `rhythm learn`).
    pub primitive: PathBuf,
    /// How long to replay, s.
    #[arg(long)]
    pub seconds: f64,
    /// Where to write the per-tick trace (CSV).
    #[arg(long, value_name = "TRACE.csv")]
    pub trace: PathBuf,
    /// Only the `[replay]` keys apply: the learner's parameters are the primitive's own.
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Replays the primitive and writes the trace.
pub fn run(args: ReplayArgs) -> Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 1e6) {
        bail!(
            "--seconds must be a number in (0, 1e6], got {}",
            args.seconds
        );
    }
    let mut inputs = vec![("the primitive", args.primitive.as_path())];
    if let Some(c) = &args.config.config {
        inputs.push(("--config", c.as_path()));
    }
    rhythm_io::distinct(&inputs, &[("--trace", args.trace.as_path())])?;
    let config = args.config.load()?;
    let primitive = primitive_file::load(&args.primitive)?;
    let mut learner = Learner::from_primitive(&primitive)
        .map_err(|e| anyhow!("{}: {e}", args.primitive.display()))?;
    let names: Vec<String> = primitive.dofs.iter().map(|d| d.name.clone()).collect();
    let modulation = &config.replay;
    if let Some(omega) = modulation.omega {
        for c in 0..learner.n_clocks() {
            learner
                .set_omega(c, omega)
                .map_err(|e| anyhow!("replay.omega: {e}"))?;
        }
    }
    for (key, per_dof) in [("r", &modulation.r), ("g", &modulation.g)] {
        let Some(per_dof) = per_dof else { continue };
        if let Some(unknown) = per_dof.unknown(&names).first() {
            bail!(
                "replay.{key}: the primitive has no DOF `{unknown}` (it has {})",
                names.join(", ")
            );
        }
        for (d, name) in names.iter().enumerate() {
            if let Some(v) = per_dof.get(name) {
                let set = if key == "r" {
                    learner.set_amplitude(d, v)
                } else {
                    learner.set_goal(d, v)
                };
                set.map_err(|e| anyhow!("replay.{key}: {e}"))?;
            }
        }
    }
    let mut header: Vec<String> = ["t", "omega", "phase"].map(String::from).to_vec();
    header.extend(names.iter().map(|n| format!("{n}_y")));
    let mut trace = TraceWriter::create(&args.trace, &header)?;
    let dt = learner.params().dt;
    let ticks = (args.seconds / dt).round() as usize;
    let mut row = vec![0.0; header.len()];
    for k in 0..ticks {
        row[0] = k as f64 * dt;
        row[1] = learner.omega(0);
        row[2] = learner.phase(0);
        for d in 0..names.len() {
            row[3 + d] = learner.y(d);
        }
        trace.row(&row)?;
        learner.step(None)?;
    }
    trace.commit()?;
    println!(
        "replayed {} for {:.2} s ({ticks} ticks) at Ω = {:.4} rad/s; trace: {}",
        args.primitive.display(),
        ticks as f64 * dt,
        learner.omega(0),
        args.trace.display()
    );
    Ok(())
}
