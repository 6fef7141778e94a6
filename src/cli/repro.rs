//! `rhythm repro figN|all [--out-dir DIR] [--format png|svg] [--markdown]`: regenerates figures
//! of the paper with the learner, writes each picture, and prints the measured numbers beside
//! the paper's claims.

use anyhow::{Result, bail};
use rhythm_repro::{FIGURES, Reproduction};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `rhythm repro`.
#[derive(Debug, clap::Args)]
pub struct ReproArgs {
    /// The figure: fig3, fig4, fig6, fig7, fig8, fig9, fig10, fig11, fig12, fig13, fig14, fig15,
    /// fig21, fig22, or `all`.
    pub figure: String,
    /// Where the pictures go, as `<DIR>/figN.<format>`.
    #[arg(long, value_name = "DIR", default_value = "docs/figures")]
    pub out_dir: PathBuf,
    /// The pictures' format.
    #[arg(long, value_parser = ["png", "svg"], default_value = "png")]
    pub format: String,
    /// Print each table in Markdown (for docs/REPRODUCTION.md) instead of aligned text.
    #[arg(long)]
    pub markdown: bool,
}

/// Regenerates the figures asked for.
pub fn run(args: ReproArgs) -> Result<()> {
    let ids: Vec<&str> = if args.figure == "all" {
        FIGURES.iter().map(|e| e.id).collect()
    } else if FIGURES.iter().any(|e| e.id == args.figure) {
        vec![args.figure.as_str()]
    } else {
        bail!(
            "no figure `{}`; the figures are {}, or `all`",
            args.figure,
            rhythm_repro::ids().join(", ")
        );
    };
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", args.out_dir.display()))?;
    let mut disagreements = Vec::new();
    for id in ids {
        let started = Instant::now();
        let r: Reproduction = rhythm_repro::reproduce(id)?;
        let path = args.out_dir.join(format!("{id}.{}", args.format));
        rhythm_plot::save(&r.figure, &path)?;
        let elapsed = started.elapsed().as_secs_f64();
        if args.markdown {
            println!(
                "### {}\n\n`rhythm repro {id}` ({elapsed:.1} s) → `{}`\n\n{}",
                r.title,
                path.display(),
                r.markdown()
            );
        } else {
            println!(
                "{id}: {}\n  picture: {} ({elapsed:.1} s)\n{}",
                r.title,
                path.display(),
                r.table()
            );
        }
        if r.disagreements() > 0 {
            disagreements.push(format!("{id}: {}", r.disagreements()));
        }
    }
    if !disagreements.is_empty() {
        println!(
            "claims measured not to hold (see the tables): {}",
            disagreements.join(", ")
        );
    }
    Ok(())
}
