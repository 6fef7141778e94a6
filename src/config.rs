//! The configuration: built-in defaults, then a TOML file, then `--set KEY=VALUE` overrides, in
//! that order; unknown keys are rejected with their full dotted path. `config/rhythm.toml` lists
//! every key with its meaning, unit and default.
//!
//! `learner.preset` (from the file or a `--set`, the later winning) names the parameters the
//! learner starts from ([`rhythm_learner::params::Preset`]); every other `learner` key given, in
//! the file or with `--set`, overrides the preset's value.

use anyhow::{Context, Result, anyhow, bail};
use rhythm_io::clip;
use rhythm_learner::LearnerParams;
use rhythm_learner::params::Preset;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Everything `rhythm.toml` configures.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The learner: canonical system, output system, derivative filter, clocks.
    pub learner: LearnerParams,
    /// Modulation applied by `rhythm replay`.
    pub replay: ReplayConfig,
    /// The daemon: addresses, input, mapping, loop, control, robot link, store, recorder, logs.
    pub daemon: rhythm_daemon::DaemonConfig,
}

/// Modulation of a replayed primitive; absent keys keep the primitive's values.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplayConfig {
    /// Frequency Ω of every clock, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Amplitude r: one number for every DOF, or a table by DOF name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub r: Option<PerDof>,
    /// Anchor g (baseline), in the DOF's units: one number for every DOF, or a table by DOF name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g: Option<PerDof>,
}

/// A value for every DOF, or one per DOF name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerDof {
    /// The same value for every DOF.
    All(f64),
    /// A value for each named DOF; the others keep theirs.
    ByName(BTreeMap<String, f64>),
}

impl PerDof {
    /// The value for DOF `name`, if any.
    pub fn get(&self, name: &str) -> Option<f64> {
        match self {
            PerDof::All(v) => Some(*v),
            PerDof::ByName(m) => m.get(name).copied(),
        }
    }

    /// Names given that are not among `names`.
    pub fn unknown<'a>(&'a self, names: &[String]) -> Vec<&'a str> {
        match self {
            PerDof::All(_) => Vec::new(),
            PerDof::ByName(m) => m
                .keys()
                .filter(|k| !names.contains(k))
                .map(String::as_str)
                .collect(),
        }
    }
}

/// Reads `file` (if any) over the defaults, applies `sets` (`a.b.c=value`), and validates.
pub fn load(file: Option<&Path>, sets: &[String]) -> Result<Config> {
    let mut root = match file {
        Some(path) => {
            let text = crate::bundled::read(path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            toml::from_str::<toml::Table>(&text)
                .map_err(|e| anyhow!("{}: {}", path.display(), clip_lines(&e.to_string())))?
        }
        None => toml::Table::new(),
    };
    for set in sets {
        apply_set(&mut root, set)?;
    }
    let source = match file {
        Some(p) if !sets.is_empty() => format!("{} with --set", p.display()),
        Some(p) => p.display().to_string(),
        None => "--set".to_string(),
    };
    apply_preset(&mut root).map_err(|e| anyhow!("{source}: {e}"))?;
    let config: Config =
        serde_path_to_error::deserialize(toml::Value::Table(root)).map_err(|e| {
            let path = e.path().to_string();
            // toml appends its own "in `section`" line: the path already says where.
            let inner = e.into_inner().to_string();
            let inner = clip_lines(inner.split("\nin `").next().unwrap_or_default().trim_end());
            if path == "." {
                anyhow!("{source}: {inner}")
            } else {
                anyhow!("{source}: `{path}`: {inner}")
            }
        })?;
    config
        .learner
        .validate()
        .map_err(|e| anyhow!("{source}: `learner.{}`: {}", e.key, e.message))?;
    config
        .daemon
        .validate(config.learner.dt)
        .map_err(|e| anyhow!("{source}: {e}"))?;
    Ok(config)
}

/// Replaces `learner.preset` by the preset's parameters, under the learner keys given.
fn apply_preset(root: &mut toml::Table) -> Result<()> {
    let Some(toml::Value::Table(learner)) = root.get_mut("learner") else {
        return Ok(());
    };
    let Some(name) = learner.remove("preset") else {
        return Ok(());
    };
    let preset: Preset = name
        .clone()
        .try_into()
        .map_err(|_| anyhow!("`learner.preset`: expected \"default\" or \"paper\", got {name}"))?;
    let mut base = toml::Table::try_from(LearnerParams::preset(preset))
        .context("`learner.preset`: the preset does not serialise")?;
    overlay(&mut base, std::mem::take(learner));
    *learner = base;
    Ok(())
}

/// Writes every key of `over` into `base`, descending into tables present in both.
fn overlay(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => overlay(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// `text` with each line quoted at most [`rhythm_io::clip::MAX_QUOTED`] characters (a parser's
/// message may quote the offending line whole).
fn clip_lines(text: &str) -> String {
    text.lines().map(clip).collect::<Vec<_>>().join("\n")
}

/// Sets the dotted key of `set` (`KEY=VALUE`) in `root`; VALUE is read as a TOML value, or as a
/// string if it is not one.
fn apply_set(root: &mut toml::Table, set: &str) -> Result<()> {
    let (key, value) = set
        .split_once('=')
        .ok_or_else(|| anyhow!("--set `{}`: expected KEY=VALUE", clip(set)))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        bail!("--set `{}`: `{}` is not a dotted key", clip(set), clip(key));
    }
    let value = value.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = root;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry.as_table_mut().ok_or_else(|| {
            anyhow!(
                "--set `{}`: `{}` is a value, not a section",
                clip(set),
                clip(&parts[..=i].join("."))
            )
        })?;
    }
    table.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sets(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_shipped_file_is_the_defaults() {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/rhythm.toml");
        assert_eq!(load(Some(&shipped), &[]).unwrap(), Config::default());
    }

    #[test]
    fn the_shipped_file_documents_every_key() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("config/rhythm.toml"),
        )
        .unwrap();
        let mut full = Config::default();
        full.learner.output.h = Some(62.5);
        full.replay = ReplayConfig {
            omega: Some(1.0),
            r: Some(PerDof::All(1.0)),
            g: Some(PerDof::All(0.0)),
        };
        let value = toml::Value::try_from(&full).unwrap();
        fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
            if let toml::Value::Table(t) = v {
                for (k, v) in t {
                    match v {
                        toml::Value::Table(_) => leaves(&format!("{prefix}{k}."), v, out),
                        _ => out.push((prefix.trim_end_matches('.').to_string(), k.clone())),
                    }
                }
            }
        }
        let mut all = Vec::new();
        leaves("", &value, &mut all);
        for (section, key) in all {
            let header = format!("[{section}]");
            let start = text
                .find(&format!("\n{header}\n"))
                .unwrap_or_else(|| panic!("no section {header}"));
            let body = &text[start + header.len() + 1..];
            let body = &body[..body.find("\n[").unwrap_or(body.len())];
            let documented = body.lines().any(|l| {
                l.trim_start_matches(['#', ' '])
                    .starts_with(&format!("{key} ="))
            });
            assert!(
                documented,
                "config/rhythm.toml does not document `{section}.{key}`"
            );
        }
    }

    /// Every value the file `path` sets, as (dotted key, value); arrays are one value.
    fn documented_values(path: &Path) -> Vec<(String, toml::Value)> {
        fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
            for (k, v) in t {
                match v {
                    toml::Value::Table(t) => leaves(&format!("{prefix}{k}."), t, out),
                    _ => out.push((format!("{prefix}{k}"), v.clone())),
                }
            }
        }
        let text = std::fs::read_to_string(path).unwrap();
        let mut out = Vec::new();
        leaves("", &toml::from_str(&text).unwrap(), &mut out);
        out
    }

    #[test]
    fn every_key_set_alone_to_its_documented_value_changes_nothing() {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/rhythm.toml");
        let values = documented_values(&shipped);
        let learner_keys = values
            .iter()
            .filter(|(k, _)| k.starts_with("learner."))
            .count();
        assert!(learner_keys >= 41, "{learner_keys} learner keys");
        let defaults = Config::default();
        assert_eq!(load(None, &[]).unwrap(), defaults);
        for (key, value) in values {
            let set = format!("{key}={value}");
            let config = load(None, std::slice::from_ref(&set))
                .unwrap_or_else(|e| panic!("--set {set}: {e}"));
            assert_eq!(config, defaults, "--set {set} changed the configuration");
        }
    }

    #[test]
    fn the_paper_preset_is_applied_before_the_other_keys() {
        let c = load(None, &sets(&["learner.preset=paper"])).unwrap();
        assert_eq!(c.learner, LearnerParams::paper());
        let c = load(
            None,
            &sets(&["learner.output.n=50", "learner.preset=\"paper\""]),
        )
        .unwrap();
        let mut expected = LearnerParams::paper();
        expected.output.n = 50;
        assert_eq!(c.learner, expected);
        // A key of the file overrides the preset given with --set; the preset's other keys stay.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("paper.toml");
        std::fs::write(
            &path,
            "[learner]\npreset = \"paper\"\n[learner.output]\nfit = \"global\"\n",
        )
        .unwrap();
        let c = load(Some(&path), &[]).unwrap();
        let mut expected = LearnerParams::paper();
        expected.output.fit = rhythm_learner::params::Fit::Global;
        assert_eq!(c.learner, expected);
        let c = load(Some(&path), &sets(&["learner.preset=default"])).unwrap();
        let mut expected = LearnerParams::default();
        expected.output.fit = rhythm_learner::params::Fit::Global;
        assert_eq!(c.learner, expected);
        let e = load(None, &sets(&["learner.preset=papers"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.preset") && e.contains("papers"), "{e}");
    }

    #[test]
    fn a_memory_in_periods_can_be_turned_off() {
        let c = load(None, &sets(&["learner.output.memory_periods=off"])).unwrap();
        assert_eq!(c.learner.output.memory_periods, None);
        let e = load(None, &sets(&["learner.output.memory_periods=of"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.output.memory_periods"), "{e}");
    }

    #[test]
    fn set_overrides_file_and_defaults() {
        let c = load(
            None,
            &sets(&[
                "learner.output.n=50",
                "learner.canonical.system=fixed",
                "replay.g.x=0.5",
            ]),
        )
        .unwrap();
        assert_eq!(c.learner.output.n, 50);
        assert_eq!(
            c.learner.canonical.system,
            rhythm_learner::params::CanonicalKind::Fixed
        );
        assert_eq!(c.replay.g.unwrap().get("x"), Some(0.5));
    }

    #[test]
    fn unknown_keys_are_rejected_by_their_full_path() {
        let e = load(None, &sets(&["learner.output.lamda=0.9"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.output") && e.contains("lamda"), "{e}");
        let e = load(None, &sets(&["lerner.dt=0.01"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("lerner"), "{e}");
        let e = load(None, &sets(&["learner.output.n=many"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.output.n"), "{e}");
        let e = load(None, &sets(&["learner.output.lambda=1.5"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.output.lambda"), "{e}");
        let e = load(None, &sets(&["learner.dt.x=1"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("learner.dt"), "{e}");
        assert!(load(None, &sets(&["noequals"])).is_err());
    }

    #[test]
    fn a_huge_value_is_quoted_short() {
        let huge = "x".repeat(1_000_000);
        let e = load(None, &sets(&[&format!("learner.output.n={huge}")]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("learner.output.n") && e.len() < 500,
            "{} bytes",
            e.len()
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.toml");
        std::fs::write(&path, format!("[learner]\ndt = {huge}\n")).unwrap();
        let e = load(Some(&path), &[]).unwrap_err().to_string();
        assert!(
            e.contains("big.toml") && e.len() < 1000,
            "{} bytes",
            e.len()
        );
    }

    #[test]
    fn file_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, "[learner]\ndt = \n").unwrap();
        let e = load(Some(&path), &[]).unwrap_err().to_string();
        assert!(e.contains("bad.toml"), "{e}");
        std::fs::write(&path, "[learner.output]\nlamda = 0.9\n").unwrap();
        let e = load(Some(&path), &[]).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("lamda"), "{e}");
    }
}
