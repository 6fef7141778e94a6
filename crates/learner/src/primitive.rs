//! A learned movement primitive: Ω, the weights per DOF, g, r, every parameter and the end state,
//! as a versioned JSON document that is validated before anything is built from it.
//!
//! Format `rhythm-primitive`, version 1:
//!
//! ```json
//! { "format": "rhythm-primitive", "version": 1,
//!   "params": { ...LearnerParams... },
//!   "clocks": [ { "omega": 6.28, "phase": 1.2 } ],
//!   "dofs": [ { "name": "x", "clock": 0, "w": [ ...N numbers... ], "g": 0.0, "r": 1.0, "y": 0.1, "z": -0.3,
//!               "scale": 0.7 } ] }
//! ```
//!
//! Parsing is pure (a string in, a value or an error out); reading and atomic writing of files are
//! the callers' (see the `rhythm-io` crate).

use crate::learner::{Learner, LearnerMode};
use crate::params::LearnerParams;
use crate::phase::wrap;
use crate::quality::Quality;
use serde::{Deserialize, Serialize};

/// The `format` field of every primitive.
pub const FORMAT: &str = "rhythm-primitive";
/// The version this build writes and reads.
pub const VERSION: u32 = 1;

/// Why a document is not a primitive this build can use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrimitiveError {
    /// Not JSON, or not of the primitive's shape; `line` and `column` are 1-based.
    #[error("line {line}, column {column}: {message}")]
    Parse {
        /// Line of the error.
        line: usize,
        /// Column of the error.
        column: usize,
        /// What was wrong.
        message: String,
    },
    /// The `format` field is missing or names another format.
    #[error("not a primitive: `format` is {found:?}, expected \"{FORMAT}\"")]
    NotAPrimitive {
        /// The format found, if any.
        found: Option<String>,
    },
    /// A version this build does not read.
    #[error(
        "primitive format version {found} is not supported: this build reads version {VERSION}"
    )]
    UnsupportedVersion {
        /// The version in the file.
        found: u64,
    },
    /// Parsed, but the contents do not fit together.
    #[error("invalid primitive: {field}: {message}")]
    Invalid {
        /// The offending field, as a path.
        field: String,
        /// What was wrong.
        message: String,
    },
}

/// The state of one clock at the end of learning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClockState {
    /// Ω, rad/s.
    pub omega: f64,
    /// Φ, rad in [0, 2π).
    pub phase: f64,
}

/// One DOF's learned primitive and end state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofState {
    /// Name of the DOF (the demonstration's column).
    pub name: String,
    /// Index of the clock that drives it.
    pub clock: usize,
    /// The weights w_i, N of them.
    pub w: Vec<f64>,
    /// Anchor point g.
    pub g: f64,
    /// Amplitude r.
    pub r: f64,
    /// Position y at the end.
    pub y: f64,
    /// Scaled velocity z at the end.
    pub z: f64,
    /// The DOF's scale (RMS about its baseline as demonstrated): the unit of the feedback gains.
    /// Absent in files written before it existed: 1.
    #[serde(default = "unit_scale")]
    pub scale: f64,
}

fn unit_scale() -> f64 {
    1.0
}

impl DofState {
    /// The same state under the name `name`.
    pub fn named(&self, name: &str) -> DofState {
        DofState {
            name: name.to_owned(),
            ..self.clone()
        }
    }
}

/// A learned movement primitive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Primitive {
    /// Always [`FORMAT`].
    pub format: String,
    /// Format version, [`VERSION`].
    pub version: u32,
    /// Every parameter of the learner that made it.
    pub params: LearnerParams,
    /// The clocks.
    pub clocks: Vec<ClockState>,
    /// The DOF.
    pub dofs: Vec<DofState>,
    /// How good what was learned is, and whether it is usable (absent in files written before
    /// it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quality: Option<Quality>,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> PrimitiveError {
    PrimitiveError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

impl Primitive {
    /// Parses and validates a JSON document.
    pub fn from_json(text: &str) -> Result<Self, PrimitiveError> {
        let parse_error = |e: serde_json::Error| PrimitiveError::Parse {
            line: e.line(),
            column: e.column(),
            message: e
                .to_string()
                .split(" at line ")
                .next()
                .unwrap_or_default()
                .to_string(),
        };
        // Format and version first, so that a future version is refused by its number rather
        // than by whichever field changed.
        let value: serde_json::Value = serde_json::from_str(text).map_err(parse_error)?;
        let format = value.get("format").and_then(|f| f.as_str());
        if format != Some(FORMAT) {
            return Err(PrimitiveError::NotAPrimitive {
                found: value.get("format").map(|f| f.to_string()),
            });
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(VERSION) => {}
            Some(v) => return Err(PrimitiveError::UnsupportedVersion { found: v }),
            None => return Err(invalid("version", "missing or not a non-negative integer")),
        }
        let p: Primitive = serde_json::from_str(text).map_err(parse_error)?;
        p.validate()?;
        Ok(p)
    }

    /// Serialises to pretty JSON.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .expect("a primitive of finite numbers always serialises");
        s.push('\n');
        s
    }

    /// Checks dimensions, indices and that every number is finite.
    pub fn validate(&self) -> Result<(), PrimitiveError> {
        if self.format != FORMAT {
            return Err(PrimitiveError::NotAPrimitive {
                found: Some(self.format.clone()),
            });
        }
        if self.version != VERSION {
            return Err(PrimitiveError::UnsupportedVersion {
                found: u64::from(self.version),
            });
        }
        self.params
            .validate()
            .map_err(|e| invalid(format!("params.{}", e.key), e.message))?;
        if self.clocks.is_empty() {
            return Err(invalid("clocks", "at least one clock is needed"));
        }
        for (i, c) in self.clocks.iter().enumerate() {
            if !(c.omega.is_finite() && c.omega >= 0.0) {
                return Err(invalid(
                    format!("clocks[{i}].omega"),
                    format!("must be finite and ≥ 0, got {}", c.omega),
                ));
            }
            if !c.phase.is_finite() {
                return Err(invalid(
                    format!("clocks[{i}].phase"),
                    format!("must be finite, got {}", c.phase),
                ));
            }
        }
        if self.dofs.is_empty() || self.dofs.len() > 256 {
            return Err(invalid(
                "dofs",
                format!("need 1..=256 DOF, got {}", self.dofs.len()),
            ));
        }
        let n = self.params.output.n;
        for (i, d) in self.dofs.iter().enumerate() {
            let at = |f: &str| format!("dofs[{i}].{f}");
            if d.name.is_empty() {
                return Err(invalid(at("name"), "must not be empty"));
            }
            if self.dofs[..i].iter().any(|o| o.name == d.name) {
                return Err(invalid(at("name"), format!("`{}` appears twice", d.name)));
            }
            if d.clock >= self.clocks.len() {
                return Err(invalid(
                    at("clock"),
                    format!("is {} but there are {} clocks", d.clock, self.clocks.len()),
                ));
            }
            if d.w.len() != n {
                return Err(invalid(
                    at("w"),
                    format!("has {} weights but params.output.n is {n}", d.w.len()),
                ));
            }
            if let Some(k) = d.w.iter().position(|w| !w.is_finite()) {
                return Err(invalid(format!("dofs[{i}].w[{k}]"), "must be finite"));
            }
            for (name, v) in [("g", d.g), ("r", d.r), ("y", d.y), ("z", d.z)] {
                if !v.is_finite() {
                    return Err(invalid(at(name), format!("must be finite, got {v}")));
                }
            }
            if !(d.scale.is_finite() && d.scale > 0.0) {
                return Err(invalid(
                    at("scale"),
                    format!("must be finite and > 0, got {}", d.scale),
                ));
            }
        }
        Ok(())
    }
}

impl Learner {
    /// The learned primitive and end state; `names` names the DOF in order.
    pub fn primitive(&self, names: &[String]) -> Primitive {
        assert_eq!(names.len(), self.n_dof(), "one name per DOF");
        let replaying = self.mode() == LearnerMode::Replay;
        Primitive {
            format: FORMAT.to_string(),
            version: VERSION,
            params: self.params().clone(),
            clocks: self
                .clocks
                .iter()
                .map(|c| ClockState {
                    omega: if replaying {
                        c.replay_omega
                    } else {
                        c.learned_omega()
                    },
                    phase: c.phase,
                })
                .collect(),
            dofs: self
                .dofs
                .iter()
                .zip(names)
                .map(|(d, name)| DofState {
                    name: name.clone(),
                    clock: d.clock,
                    w: d.out.weights().to_vec(),
                    g: if replaying { d.replay_g } else { d.out.g },
                    r: if replaying { d.replay_r } else { d.out.r },
                    y: d.out.y,
                    z: d.out.z,
                    scale: d.out.scale,
                })
                .collect(),
            quality: Some(self.quality()),
        }
    }

    /// A learner in [`LearnerMode::Replay`] that continues the primitive from its end state.
    pub fn from_primitive(p: &Primitive) -> Result<Self, PrimitiveError> {
        p.validate()?;
        let mut learner = Learner::new(&p.params, p.dofs.len())
            .map_err(|e| invalid(format!("params.{}", e.key), e.message))?;
        if p.clocks.len() != learner.n_clocks() {
            return Err(invalid(
                "clocks",
                format!(
                    "{} clocks for {} DOF with clock mode {:?}",
                    p.clocks.len(),
                    p.dofs.len(),
                    p.params.clock.mode
                ),
            ));
        }
        for (i, d) in p.dofs.iter().enumerate() {
            if d.clock != learner.clock_of(i) {
                return Err(invalid(
                    format!("dofs[{i}].clock"),
                    format!(
                        "is {} but the clock mode gives {}",
                        d.clock,
                        learner.clock_of(i)
                    ),
                ));
            }
        }
        for (c, s) in learner.clocks.iter_mut().zip(&p.clocks) {
            c.omega = s.omega;
            c.replay_omega = s.omega;
            c.phase = wrap(s.phase);
            c.offset = wrap(c.phase - c.canonical.phase());
        }
        for (d, s) in learner.dofs.iter_mut().zip(&p.dofs) {
            d.out.set_weights(&s.w);
            d.out.y = s.y;
            d.out.z = s.z;
            d.out.g = s.g;
            d.out.r = s.r;
            d.out.scale = s.scale;
        }
        learner.loaded_quality = p.quality.clone();
        learner.set_mode(LearnerMode::Replay);
        Ok(learner)
    }
}
