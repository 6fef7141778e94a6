//! `rhythm urdf`: writes the URDF of the HOAP-2 arms generated from a robot model (by default
//! `config/hoap2.toml`), to stdout or atomically to a file; `config/hoap2.urdf` is its output.

use anyhow::{Context, Result};
use rhythm_robot::RobotModel;
use std::io::Write as _;
use std::path::PathBuf;

/// Arguments of `rhythm urdf`.
#[derive(Debug, clap::Args)]
pub struct UrdfArgs {
    /// The robot model (TOML, the keys of config/hoap2.toml).
    #[arg(long, value_name = "FILE", default_value = "config/hoap2.toml")]
    pub model: PathBuf,
    /// Write the URDF to this file (atomically) instead of stdout.
    #[arg(long, value_name = "FILE.urdf")]
    pub out: Option<PathBuf>,
}

/// Generates the URDF and writes it.
pub fn run(args: UrdfArgs) -> Result<()> {
    let text = crate::bundled::read(&args.model)
        .with_context(|| format!("cannot read {}", args.model.display()))?;
    let model =
        RobotModel::from_toml_str(&text).with_context(|| format!("{}", args.model.display()))?;
    let urdf = rhythm_robot::urdf::urdf(&model);
    match &args.out {
        Some(out) => {
            let inputs: &[(&str, &std::path::Path)] = if args.model.exists() {
                &[("--model", args.model.as_path())]
            } else {
                &[]
            };
            rhythm_io::distinct(inputs, &[("--out", out)])?;
            rhythm_io::AtomicFile::write(out, urdf.as_bytes())
                .with_context(|| format!("cannot write {}", out.display()))?;
        }
        None => std::io::stdout().write_all(urdf.as_bytes())?,
    }
    Ok(())
}
