//! What was learned, tick by tick, read from the files rhythm writes: the trace CSVs of
//! `rhythm learn` and `rhythm replay`, and the daemon's MCAP recordings.
//!
//! * `rhythm learn`: `t,omega,phase,locked,<dof>_demo,<dof>_y,...`, with several clocks
//!   `<dof>_omega,<dof>_phase` per DOF, then `<dof>_outliers` per DOF (not drawn).
//! * `rhythm replay`: `t,omega,phase,<dof>_y,...`.
//! * A demonstration (the input of `rhythm learn`, `rhythm feed synth --csv`): `t,<dof>,...`
//!   without `omega` and `phase`; it has no clock and no learned output, only the demonstration
//!   of each DOF (repeated time stamps spread as `rhythm learn` spreads them).
//! * A recording (`rhythm daemon --record FILE.mcap`), read by `rhythm_io::recording`:
//!   JSON messages, one per tick on each topic;
//!   `/rhythm/learner` gives `mode`, `omega`, `phase`, `locked` per clock and `y`, `measured` per
//!   DOF, `/rhythm/input` gives `demo` per DOF and its `presence` (a demonstration only while
//!   the mode is `learn`: the daemon reads none otherwise). The tick is the message's
//!   sequence number, its time the log time. DOF carry the names of the learner message's `dof`
//!   (`daemon.input.dofs`), or `dof0`, `dof1` ... in a recording without them; DOF d runs on
//!   clock d when there is one clock per DOF, else on clock 0. Chunks may be uncompressed, zstd
//!   or lz4.
//!
//! A file is told apart by its first bytes (MCAP's magic), not by its name.

use crate::error::PlotError;
use rhythm_io::recording::{Recorded, RecordingError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where a trace came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceKind {
    /// A learning trace of `rhythm learn`.
    Learn,
    /// A replay trace of `rhythm replay`.
    Replay,
    /// A daemon recording.
    Recording,
    /// A demonstration CSV, before anything was learned: no clocks, no learned output.
    Demonstration,
}

/// One clock's (Ω, Φ) per tick, and its lock state where known.
#[derive(Debug, Clone, PartialEq)]
pub struct ClockTrace {
    /// Ω, rad/s.
    pub omega: Vec<f64>,
    /// Φ in [0, 2π).
    pub phase: Vec<f64>,
    /// Whether the clock was locked.
    pub locked: Option<Vec<bool>>,
}

/// One DOF per tick (for a [`TraceKind::Demonstration`], per sample).
#[derive(Debug, Clone, PartialEq)]
pub struct DofTrace {
    /// Its name.
    pub name: String,
    /// The clock that drives it.
    pub clock: usize,
    /// The learned output y; empty for a demonstration.
    pub y: Vec<f64>,
    /// The demonstration, NaN where there was none.
    pub demo: Option<Vec<f64>>,
    /// The measured position ỹ, NaN where there was none.
    pub measured: Option<Vec<f64>>,
}

/// A span of time in one mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeSpan {
    /// The mode (`learn`, `replay`, `hold`).
    pub mode: String,
    /// Start, s.
    pub from: f64,
    /// End, s.
    pub to: f64,
}

/// A trace: per tick, every clock and every DOF.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The file it was read from.
    pub source: PathBuf,
    /// What wrote it.
    pub kind: TraceKind,
    /// Tick times, s.
    pub t: Vec<f64>,
    /// The clocks; none for a demonstration.
    pub clocks: Vec<ClockTrace>,
    /// The DOF.
    pub dofs: Vec<DofTrace>,
    /// The modes over time (recordings only).
    pub modes: Vec<ModeSpan>,
}

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

impl Trace {
    /// Reads a trace CSV or an MCAP recording.
    pub fn read(path: &Path) -> Result<Trace, PlotError> {
        let bytes = std::fs::read(path).map_err(|source| PlotError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        if bytes.starts_with(MCAP_MAGIC) {
            return Self::from_mcap(&bytes, path);
        }
        let text = String::from_utf8(bytes).map_err(|e| PlotError::NotATrace {
            path: path.to_path_buf(),
            message: format!(
                "neither MCAP nor UTF-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Self::from_csv(&text, path)
    }

    /// Parses the text of a trace CSV; `path` names it in errors.
    pub fn from_csv(text: &str, path: &Path) -> Result<Trace, PlotError> {
        let table = rhythm_io::Demo::parse(text, path)?;
        let not = |message: String| PlotError::NotATrace {
            path: path.to_path_buf(),
            message,
        };
        let index: BTreeMap<&str, usize> = table
            .names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let column = |name: &str| -> Option<Vec<f64>> {
            index
                .get(name)
                .map(|&i| table.rows.iter().map(|r| r[i]).collect())
        };
        let (omega, phase) = match (column("omega"), column("phase")) {
            (Some(omega), Some(phase)) => (omega, phase),
            (None, None) => {
                let dofs = table
                    .names
                    .iter()
                    .enumerate()
                    .map(|(i, name)| DofTrace {
                        name: name.clone(),
                        clock: 0,
                        y: Vec::new(),
                        demo: Some(table.rows.iter().map(|r| r[i]).collect()),
                        measured: None,
                    })
                    .collect();
                return Ok(Trace {
                    source: path.to_path_buf(),
                    kind: TraceKind::Demonstration,
                    t: table.t,
                    clocks: Vec::new(),
                    dofs,
                    modes: Vec::new(),
                });
            }
            _ => {
                return Err(not(
                    "expected both `omega` and `phase` (a trace of `rhythm learn` or \
                     `rhythm replay`), or neither (a demonstration)"
                        .into(),
                ));
            }
        };
        let names: Vec<&str> = table
            .names
            .iter()
            .filter_map(|n| n.strip_suffix("_y"))
            .filter(|n| !n.is_empty())
            .collect();
        if names.is_empty() {
            return Err(not("no `<dof>_y` column".into()));
        }
        let locked = column("locked").map(|v| v.iter().map(|&x| x != 0.0).collect::<Vec<bool>>());
        let kind = if locked.is_some()
            || names
                .iter()
                .any(|n| index.contains_key(format!("{n}_demo").as_str()))
        {
            TraceKind::Learn
        } else {
            TraceKind::Replay
        };
        let per_clock = names.iter().all(|n| {
            index.contains_key(format!("{n}_omega").as_str())
                && index.contains_key(format!("{n}_phase").as_str())
        });
        let mut clocks = Vec::new();
        let mut dofs = Vec::new();
        for (d, name) in names.iter().enumerate() {
            let clock = if per_clock && names.len() > 1 {
                clocks.push(ClockTrace {
                    omega: column(&format!("{name}_omega")).unwrap_or_default(),
                    phase: column(&format!("{name}_phase")).unwrap_or_default(),
                    locked: None,
                });
                d
            } else {
                0
            };
            dofs.push(DofTrace {
                name: (*name).to_string(),
                clock,
                y: column(&format!("{name}_y")).unwrap_or_default(),
                demo: column(&format!("{name}_demo")),
                measured: column(&format!("{name}_measured")),
            });
        }
        if clocks.is_empty() {
            clocks.push(ClockTrace {
                omega,
                phase,
                locked,
            });
        } else {
            // The first clock's lock is the one the trace records.
            clocks[0].locked = locked;
        }
        Ok(Trace {
            source: path.to_path_buf(),
            kind,
            t: table.t,
            clocks,
            dofs,
            modes: Vec::new(),
        })
    }

    /// Parses an MCAP recording of the daemon; `path` names it in errors.
    pub fn from_mcap(bytes: &[u8], path: &Path) -> Result<Trace, PlotError> {
        let ticks = rhythm_io::recording::parse(bytes, path).map_err(|e| match e {
            RecordingError::Mcap { path, source } => PlotError::Mcap {
                path,
                message: source.to_string(),
            },
            other => PlotError::NotATrace {
                path: path.to_path_buf(),
                message: other.to_string(),
            },
        })?;
        let ticks: Vec<Recorded> = ticks.into_iter().filter(|t| t.learner).collect();
        let Some(first) = ticks.first() else {
            return Err(PlotError::NotATrace {
                path: path.to_path_buf(),
                message: "no /rhythm/learner messages".into(),
            });
        };
        let (n_clocks, n_dof) = (first.omega.len(), first.y.len());
        if n_clocks == 0 || n_dof == 0 {
            return Err(PlotError::NotATrace {
                path: path.to_path_buf(),
                message: format!("the first tick has {n_clocks} clocks and {n_dof} DOF"),
            });
        }
        let t0 = first.time_ns;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        let mut t = Vec::with_capacity(ticks.len());
        let mut clocks: Vec<ClockTrace> = (0..n_clocks)
            .map(|_| ClockTrace {
                omega: Vec::new(),
                phase: Vec::new(),
                locked: Some(Vec::new()),
            })
            .collect();
        let mut y = vec![Vec::new(); n_dof];
        let mut demo = vec![Vec::new(); n_dof];
        let mut measured = vec![Vec::new(); n_dof];
        let mut modes: Vec<ModeSpan> = Vec::new();
        for tick in &ticks {
            let time = tick.time_ns.saturating_sub(t0) as f64 * 1e-9;
            t.push(time);
            for (c, clock) in clocks.iter_mut().enumerate() {
                clock.omega.push(at(&tick.omega, c));
                clock.phase.push(at(&tick.phase, c));
                if let Some(l) = clock.locked.as_mut() {
                    l.push(tick.locked.get(c).copied().unwrap_or(false));
                }
            }
            // The daemon reads the demonstration only while learning; in replay and hold the
            // input message repeats the last one it learned from.
            let present =
                tick.mode == "learn" && matches!(tick.presence.as_str(), "interpolated" | "held");
            for d in 0..n_dof {
                y[d].push(at(&tick.y, d));
                measured[d].push(at(&tick.measured, d));
                demo[d].push(if present { at(&tick.demo, d) } else { f64::NAN });
            }
            let mode = if tick.mode.is_empty() {
                "unknown"
            } else {
                tick.mode.as_str()
            };
            match modes.last_mut() {
                Some(span) if span.mode == mode => span.to = time,
                _ => modes.push(ModeSpan {
                    mode: mode.to_string(),
                    from: time,
                    to: time,
                }),
            }
        }
        let any = |v: &Vec<f64>| v.iter().any(|x| x.is_finite());
        let names = &first.dof;
        let dofs = (0..n_dof)
            .map(|d| DofTrace {
                name: names.get(d).cloned().unwrap_or_else(|| format!("dof{d}")),
                clock: if n_clocks == n_dof { d } else { 0 },
                y: std::mem::take(&mut y[d]),
                demo: any(&demo[d]).then(|| std::mem::take(&mut demo[d])),
                measured: any(&measured[d]).then(|| std::mem::take(&mut measured[d])),
            })
            .collect();
        Ok(Trace {
            source: path.to_path_buf(),
            kind: TraceKind::Recording,
            t,
            clocks,
            dofs,
            modes,
        })
    }

    /// Duration from the first to the last tick, s.
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
}

/// The spans of `t` over which `flag` holds, as (from, to) with `to` the next tick's time.
pub fn spans(t: &[f64], flag: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &time) in t.iter().enumerate() {
        match (flag(i), start) {
            (true, None) => start = Some(time),
            (false, Some(s)) => {
                out.push((s, time));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&end)) = (start, t.last()) {
        out.push((s, end));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_learn_trace_with_one_clock() {
        let text = "t,omega,phase,locked,x_demo,x_y,y_demo,y_y\n0,6,0.1,0,1,0,2,0\n0.01,6.1,0.2,1,1.1,0.5,2.1,0.4\n";
        let tr = Trace::from_csv(text, Path::new("a.csv")).unwrap();
        assert_eq!(tr.kind, TraceKind::Learn);
        assert_eq!(tr.clocks.len(), 1);
        assert_eq!(tr.clocks[0].locked, Some(vec![false, true]));
        assert_eq!(tr.dofs.len(), 2);
        assert_eq!(tr.dofs[1].name, "y");
        assert_eq!(tr.dofs[1].demo, Some(vec![2.0, 2.1]));
        assert_eq!(tr.dofs[0].y, vec![0.0, 0.5]);
        assert!((tr.duration() - 0.01).abs() < 1e-15);
    }

    #[test]
    fn a_learn_trace_with_a_clock_per_dof() {
        let text = "t,omega,phase,locked,a_demo,a_y,b_demo,b_y,a_omega,a_phase,b_omega,b_phase\n\
                    0,1,0,1,0,0,0,0,1,0,2,0\n1,1,1,1,0,0,0,0,1,1,2,2\n";
        let tr = Trace::from_csv(text, Path::new("a.csv")).unwrap();
        assert_eq!(tr.clocks.len(), 2);
        assert_eq!(tr.clocks[1].omega, vec![2.0, 2.0]);
        assert_eq!(tr.dofs[1].clock, 1);
        assert!(tr.clocks[0].locked.is_some() && tr.clocks[1].locked.is_none());
    }

    #[test]
    fn a_replay_trace() {
        let text = "t,omega,phase,x_y\n0,6,0,1\n0.01,6,0.06,1.1\n";
        let tr = Trace::from_csv(text, Path::new("r.csv")).unwrap();
        assert_eq!(tr.kind, TraceKind::Replay);
        assert!(tr.dofs[0].demo.is_none() && tr.clocks[0].locked.is_none());
    }

    #[test]
    fn a_demonstration_is_read_as_its_samples() {
        let tr = Trace::from_csv(
            "\u{feff}t,x,y\n0,1,2\n1,2,3\n1,4,5\n",
            Path::new("demo.csv"),
        )
        .unwrap();
        assert_eq!(tr.kind, TraceKind::Demonstration);
        assert!(tr.clocks.is_empty());
        assert_eq!(tr.t, [0.0, 1.0, 2.0]);
        assert_eq!(tr.dofs[1].demo.as_deref(), Some(&[2.0, 3.0, 5.0][..]));
        let err = Trace::from_csv("t,omega,x\n0,1,2\n1,2,3\n", Path::new("t.csv")).unwrap_err();
        assert!(matches!(err, PlotError::NotATrace { .. }), "{err}");
        assert!(err.to_string().contains("t.csv"), "{err}");
        let err = Trace::from_csv("t,omega,phase\n0,1,2\n1,2,3\n", Path::new("t.csv")).unwrap_err();
        assert!(err.to_string().contains("_y"), "{err}");
        let err = Trace::from_csv("t,omega,phase,x_y\n0,1,2,a\n1,2,3,4\n", Path::new("t.csv"))
            .unwrap_err();
        assert!(err.to_string().contains("t.csv:2:4"), "{err}");
    }

    #[test]
    fn spans_of_a_flag() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            spans(&t, |i| i == 1 || i == 2 || i == 4),
            vec![(1.0, 3.0), (4.0, 4.0)]
        );
        assert!(spans(&t, |_| false).is_empty());
    }
}
