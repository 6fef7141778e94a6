//! `rhythm recognize QUERY.json LIBRARY...`: ranks a library of learned primitives by how similar
//! their weights are to the query's (Sect. 5.5 of the paper), most similar first.

use anyhow::{Context, Result, bail};
use rhythm_io::primitive_file;
use rhythm_learner::Primitive;
use rhythm_learner::recognize::{Compare, best_alignment};
use std::path::{Path, PathBuf};

/// Arguments of `rhythm recognize`.
#[derive(Debug, clap::Args)]
pub struct RecognizeArgs {
    /// The primitive to recognise (JSON, as written by `rhythm learn` or the daemon's `save`).
    pub query: PathBuf,
    /// Primitive files, or directories whose `*.json` files are primitives.
    #[arg(required = true)]
    pub library: Vec<PathBuf>,
    /// Compare as the paper's Fig. 22 does: the plain cosine of the weights, offset included and
    /// phase origins not aligned. By default each DOF's mean weight (the baseline) is left out
    /// and the best common circular shift of the kernels is taken.
    #[arg(long)]
    pub paper: bool,
    /// Print the ranking as JSON lines: {"name", "path", "similarity", "shift"}.
    #[arg(long)]
    pub json: bool,
}

/// A library entry: where it came from and what it holds.
struct Entry {
    path: PathBuf,
    primitive: Primitive,
}

/// Ranks the library and prints it; entries that cannot be compared are listed on stderr.
pub fn run(args: RecognizeArgs) -> Result<()> {
    let query = primitive_file::load(&args.query)?;
    let how = if args.paper {
        Compare::PAPER
    } else {
        Compare::INVARIANT
    };
    let mut library = Vec::new();
    let mut unreadable = Vec::new();
    for source in &args.library {
        for path in primitive_paths(source)? {
            match primitive_file::load(&path) {
                Ok(primitive) => library.push(Entry { path, primitive }),
                Err(e) => unreadable.push(e.to_string()),
            }
        }
    }
    for e in &unreadable {
        eprintln!("skipped {e}");
    }
    let mut ranked = Vec::new();
    for entry in &library {
        match best_alignment(&query, &entry.primitive, how) {
            Ok((similarity, shift)) => ranked.push((entry, similarity, shift)),
            Err(e) => eprintln!("skipped {}: {e}", entry.path.display()),
        }
    }
    if ranked.is_empty() {
        bail!(
            "no primitive in the library can be compared with {}",
            args.query.display()
        );
    }
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.path.cmp(&b.0.path)));
    if !args.json {
        println!("query: {}", quality_of(&query));
    }
    for (entry, similarity, shift) in ranked {
        let name = name_of(&entry.path);
        if args.json {
            let line = serde_json::json!({
                "name": name,
                "path": entry.path.display().to_string(),
                "similarity": similarity,
                "shift": shift,
                "quality": entry.primitive.quality,
            });
            println!("{line}");
        } else {
            println!(
                "{similarity:>8.4}  shift {shift:>3}  {name}  ({}; {})",
                entry.path.display(),
                quality_of(&entry.primitive)
            );
        }
    }
    Ok(())
}

/// A primitive's quality in one line, or that it has none recorded.
fn quality_of(p: &rhythm_learner::Primitive) -> String {
    match &p.quality {
        Some(q) => format!("{}: {q}", q.verdict),
        None => "quality not recorded".to_owned(),
    }
}

/// The primitive files `source` names: itself, or a directory's `*.json` files, sorted.
fn primitive_paths(source: &Path) -> Result<Vec<PathBuf>> {
    let meta = std::fs::metadata(source).with_context(|| format!("{}", source.display()))?;
    if !meta.is_dir() {
        return Ok(vec![source.to_path_buf()]);
    }
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(source).with_context(|| format!("{}", source.display()))? {
        let path = entry
            .with_context(|| format!("{}", source.display()))?
            .path();
        if path.extension().is_some_and(|e| e == "json") && path.is_file() {
            paths.push(path);
        }
    }
    paths.sort();
    Ok(paths)
}

/// An entry's name: its file stem.
fn name_of(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}
