//! Pictures of rhythm's learning, in pure Rust: no system library and no system font.
//!
//! * [`figure`]: what a picture shows, as plain data: panels of time series, x–y curves and
//!   heat maps, with shaded spans and marker lines. Whoever builds a figure (the `rhythm plot`
//!   overview, the paper's reproduced figures) never touches the drawing library.
//! * [`render`]: draws a [`Figure`] as SVG or PNG (plotters, with the embedded [`font`]), in
//!   memory, and writes it atomically.
//! * [`trace`]: reads what `rhythm learn` and `rhythm replay` write (trace CSVs) and what the
//!   daemon records (MCAP), into one [`Trace`].
//! * [`overview`]: the standard picture of a trace: demonstration against learned output per DOF,
//!   Ω with the lock state, Φ, kernel activations, the error, and pairs of DOF as x–y curves.
//!
//! ```
//! use rhythm_plot::figure::{Figure, Panel, Series};
//! use rhythm_plot::render::{Format, render};
//! let points: Vec<(f64, f64)> = (0..100).map(|k| (k as f64 * 0.01, (k as f64 * 0.1).sin())).collect();
//! let figure = Figure::new("a sine").panel(Panel::new("y").x_label("t [s]").series(Series::line("y", points)));
//! let svg = render(&figure, Format::Svg).unwrap();
//! assert!(svg.starts_with(b"<svg"));
//! ```

pub mod error;
pub mod figure;
pub mod font;
pub mod overview;
pub mod render;
pub mod trace;

pub use error::PlotError;
pub use figure::Figure;
pub use render::{Format, render, save};
pub use trace::Trace;
