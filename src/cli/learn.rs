//! `rhythm learn DEMO.csv --primitive OUT.json --trace TRACE.csv`: learning from a recording.
//!
//! The recording is resampled by linear interpolation onto the learner's tick and every tick runs
//! through the on-line learner exactly as the daemon runs it. Both outputs are written atomically
//! and only once everything succeeded.

use super::ConfigArgs;
use anyhow::{Context, Result, anyhow};
use rhythm_io::{AtomicFile, Demo, TraceWriter, commit_all, primitive_file};
use rhythm_learner::Learner;
use std::path::PathBuf;

/// Arguments of `rhythm learn`.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    /// The demonstration: CSV with header `t,<dof>,<dof>,...`, t in seconds, never decreasing
    /// (the rows of a repeated time stamp are spread evenly up to the next stamp, and counted).
    pub demo: PathBuf,
    /// Where to write the learned primitive (JSON).
    #[arg(long, value_name = "OUT.json")]
    pub primitive: PathBuf,
    /// Where to write the per-tick trace (CSV).
    #[arg(long, value_name = "TRACE.csv")]
    pub trace: PathBuf,
    /// Write the primitive and the trace even when the result is not usable (never locked,
    /// locked too briefly, aperiodic, out of range, too short; the primitive's
    /// `quality.verdict` says which). Without it such a result writes nothing and exits 3.
    #[arg(long)]
    pub keep_unlocked: bool,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// The exit code of `rhythm learn` when the result is not usable (and no primitive was written,
/// unless `--keep-unlocked`).
pub const NOT_USABLE: u8 = 3;

/// A learned result that is not usable: why, in one line.
#[derive(Debug)]
pub struct NotUsable(pub String);

impl std::fmt::Display for NotUsable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotUsable {}

/// Refuses outputs that are an input or each other (by file identity, not spelling).
fn check_outputs(args: &LearnArgs) -> Result<()> {
    let mut inputs = vec![("the demonstration", args.demo.as_path())];
    if let Some(c) = &args.config.config {
        inputs.push(("--config", c.as_path()));
    }
    rhythm_io::distinct(
        &inputs,
        &[
            ("--primitive", args.primitive.as_path()),
            ("--trace", args.trace.as_path()),
        ],
    )?;
    Ok(())
}

/// Says what was done to the demonstration's time stamps, if anything.
fn input_notes(demo: &Demo) {
    if demo.repeated > 0 {
        println!(
            "  {} of {} rows repeated the previous time stamp: spread evenly to the next stamp",
            demo.repeated,
            demo.t.len()
        );
    }
}

/// Learns the demonstration and writes the primitive and the trace.
pub fn run(args: LearnArgs) -> Result<()> {
    check_outputs(&args)?;
    let config = args.config.load()?;
    let params = config.learner;
    let demo = crate::bundled::read_demo(&args.demo)?;
    let mut learner = Learner::new(&params, demo.n_dof()).map_err(|e| anyhow!("{e}"))?;
    let names = &demo.names;
    let per_clock = learner.n_clocks() > 1;
    let mut header: Vec<String> = ["t", "omega", "phase", "locked"].map(String::from).to_vec();
    for n in names {
        header.push(format!("{n}_demo"));
        header.push(format!("{n}_y"));
    }
    if per_clock {
        for n in names {
            header.push(format!("{n}_omega"));
            header.push(format!("{n}_phase"));
        }
    }
    // The samples of each DOF set aside as outliers so far.
    let outliers_at = header.len();
    for n in names {
        header.push(format!("{n}_outliers"));
    }
    let mut trace = TraceWriter::create(&args.trace, &header)?;
    let mut primitive_out = AtomicFile::create(&args.primitive)?;
    let mut row = vec![0.0; header.len()];
    // Squared learning errors of the last 5 s, per DOF, for the summary.
    let tail_from = demo.t[0] + (demo.duration() - 5.0).max(0.0);
    let mut tail = vec![(0.0f64, 0usize); names.len()];
    for (t, sample) in demo.resample(params.dt) {
        row[0] = t;
        row[1] = learner.omega(0);
        row[2] = learner.phase(0);
        row[3] = f64::from(u8::from(learner.locked(0)));
        for d in 0..names.len() {
            row[4 + 2 * d] = sample[d];
            row[5 + 2 * d] = learner.y(d);
            if t >= tail_from {
                tail[d].0 += (sample[d] - learner.y(d)).powi(2);
                tail[d].1 += 1;
            }
            if per_clock {
                let c = learner.clock_of(d);
                row[4 + 2 * names.len() + 2 * d] = learner.omega(c);
                row[5 + 2 * names.len() + 2 * d] = learner.phase(c);
            }
            row[outliers_at + d] = learner.outliers(d) as f64;
        }
        trace.row(&row)?;
        learner
            .step(Some(&sample))
            .with_context(|| format!("{}: at t = {t}", args.demo.display()))?;
    }
    let ticks = trace.rows();
    let primitive = learner.primitive(names);
    let quality = learner.quality();
    let usable = quality.verdict.usable();
    if usable || args.keep_unlocked {
        primitive_file::write(&mut primitive_out, &primitive)?;
        commit_all(vec![trace.into_file(), primitive_out])?;
    }
    println!(
        "learned {} DOF from {}: {ticks} ticks ({:.2} s at dt = {} s)",
        names.len(),
        args.demo.display(),
        ticks as f64 * params.dt,
        params.dt
    );
    input_notes(&demo);
    for c in 0..learner.n_clocks() {
        let members: Vec<usize> = (0..names.len())
            .filter(|&d| learner.clock_of(d) == c)
            .collect();
        let label = members
            .iter()
            .map(|&d| names[d].as_str())
            .collect::<Vec<_>>()
            .join(", ");
        let omega = learner.learned_omega(c);
        if learner.quality().time_to_lock.is_some() || learner.locked(c) {
            println!(
                "  clock of {label}: Ω = {omega:.4} rad/s ({:.4} Hz), the tempo of the last locked periods; locked at the end: {}",
                omega / std::f64::consts::TAU,
                if learner.locked(c) { "yes" } else { "no" }
            );
        } else {
            println!("  clock of {label}: no period found (Ω is its initial guess)");
        }
        if members.len() > 1 {
            let ratios = members
                .iter()
                .map(|&d| match learner.ratio(d) {
                    Some(k) => format!("{} {k}", names[d]),
                    None => format!("{} ?", names[d]),
                })
                .collect::<Vec<_>>()
                .join(", ");
            println!("    frequency ratios to the fundamental: {ratios}");
        }
    }
    for (d, name) in names.iter().enumerate() {
        let (sum, count) = tail[d];
        println!(
            "  {name}: learning error RMS over the last {:.1} s: {:.4}",
            count as f64 * params.dt,
            (sum / count.max(1) as f64).sqrt()
        );
    }
    println!("quality: {quality}");
    if usable || args.keep_unlocked {
        println!("trace: {}", args.trace.display());
    }
    if usable {
        println!("primitive: {}", args.primitive.display());
        Ok(())
    } else if args.keep_unlocked {
        println!(
            "primitive: {} (kept although not usable: {})",
            args.primitive.display(),
            quality.verdict
        );
        Ok(())
    } else {
        Err(NotUsable(format!(
            "not usable, nothing written ({} and {}; --keep-unlocked writes them anyway): {}",
            args.primitive.display(),
            args.trace.display(),
            quality.verdict
        ))
        .into())
    }
}
