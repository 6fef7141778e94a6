//! One module per figure of the paper, each with a `reproduce()` that runs the learner, draws
//! the picture and measures the numbers; and the conventions they share.
//!
//! Conventions, as the paper's figures: the demonstration is dashed black, the learned signal
//! solid; the paper's system is drawn in the first palette colour, the robust default in the
//! second; references (the true frequency, the unperturbed trajectory) are grey.

pub mod fig03;
pub mod fig04;
pub mod fig06;
pub mod fig07;
pub mod fig08;
pub mod fig09;
pub mod fig10;
pub mod fig11;
pub mod fig12;
pub mod fig13;
pub mod fig14;
pub mod fig15;
pub mod fig21;
pub mod fig22;

use rhythm_plot::figure::{Color, Line, Panel, Series};

/// Colour of the paper's system.
pub const PAPER: Color = Color::PALETTE[0];
/// Colour of the robust default.
pub const ROBUST: Color = Color::PALETTE[1];

/// A panel over time: `t [s]` across, `y_label` up.
pub fn time_panel(title: &str, y_label: &str) -> Panel {
    Panel::new(title).x_label("t [s]").y_label(y_label)
}

/// A grey dashed reference curve.
pub fn reference(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series::line(label, points)
        .style(Line::Dashed)
        .color(Color::GREY)
}

/// (t, v) of the ticks in [from, to).
pub fn slice(t: &[f64], v: &[f64], from: f64, to: f64) -> Vec<(f64, f64)> {
    t.iter()
        .zip(v)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(&t, &v)| (t, v))
        .collect()
}

/// A number with `digits` decimals and a unit.
pub fn num(v: f64, digits: usize, unit: &str) -> String {
    if unit.is_empty() {
        format!("{v:.digits$}")
    } else {
        format!("{v:.digits$} {unit}")
    }
}

/// A time, or "never" when a quantity never settled.
pub fn time_or_never(t: Option<f64>, digits: usize) -> String {
    t.map_or_else(|| "never".to_string(), |t| num(t, digits, "s"))
}

/// The criterion for the paper's "match closely" and "almost identical": the RMS of
/// y_demo − y below this fraction of the signal's spread (its RMS about its mean).
pub const CLOSE: f64 = 0.10;

/// RMS of y_demo − y of DOF `dof` over [from, to), relative to the spread of y_demo there.
pub fn relative_error(run: &crate::run::Run, dof: usize, from: f64, to: f64) -> f64 {
    let (t, demo) = (&run.t, &run.demo[dof]);
    crate::measure::rms_diff(t, demo, &run.y[dof], from, to)
        / crate::measure::std_dev(t, demo, from, to)
}
