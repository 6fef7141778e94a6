//! `rhythm plot TRACE.csv|RECORDING.mcap --out FILE.svg|FILE.png`: a picture of what was learned.
//!
//! The trace of `rhythm learn` or `rhythm replay`, a recording of `rhythm daemon --record`, or
//! a demonstration CSV before it is learned, drawn as the overview of `rhythm_plot::overview`; the kernels drawn are the configuration's
//! `learner.output.n` and width, so pass the same `--config`/`--set` as to `rhythm learn`.

use super::ConfigArgs;
use anyhow::{Result, bail};
use rhythm_plot::overview::{self, Options};
use rhythm_plot::{Format, Trace};
use std::path::PathBuf;

/// Arguments of `rhythm plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A trace CSV of `rhythm learn` or `rhythm replay`, an MCAP recording of the daemon, or a
    /// demonstration CSV (`t,<dof>,...`) to look at before learning it.
    pub input: PathBuf,
    /// The picture to write; its extension picks the format: .svg or .png.
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    pub out: PathBuf,
    /// Seconds at the end of the trace drawn as x–y curves and kernel activations.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub tail: f64,
    #[command(flatten)]
    pub config: ConfigArgs,
}

/// Reads the trace and writes its picture.
pub fn run(args: PlotArgs) -> Result<()> {
    if Format::from_path(&args.out).is_none() {
        bail!(
            "--out {}: the name must end in .svg or .png",
            args.out.display()
        );
    }
    if !(args.tail.is_finite() && args.tail > 0.0) {
        bail!(
            "--tail must be a positive number of seconds, got {}",
            args.tail
        );
    }
    let mut inputs = vec![("the trace", args.input.as_path())];
    if let Some(c) = &args.config.config {
        inputs.push(("--config", c.as_path()));
    }
    rhythm_io::distinct(&inputs, &[("--out", args.out.as_path())])?;
    let config = args.config.load()?;
    let trace = Trace::read(&args.input)?;
    let options = Options {
        kernels: config.learner.output.n,
        kernel_width: Some(config.learner.output.width()),
        tail: args.tail,
    };
    let figure = overview::figure(&trace, &options);
    rhythm_plot::save(&figure, &args.out)?;
    let (w, h) = figure.size();
    let what = if trace.kind == rhythm_plot::trace::TraceKind::Demonstration {
        format!(
            "a demonstration, {} DOF, {} samples",
            trace.dofs.len(),
            trace.t.len()
        )
    } else {
        format!(
            "{} DOF, {} clock{}, {} ticks",
            trace.dofs.len(),
            trace.clocks.len(),
            if trace.clocks.len() == 1 { "" } else { "s" },
            trace.t.len()
        )
    };
    println!(
        "plotted {} ({what} over {:.2} s) into {} ({w} × {h} px, {} panels)",
        args.input.display(),
        trace.duration(),
        args.out.display(),
        figure.panels.len()
    );
    Ok(())
}
