//! What a picture shows, as plain data: a titled grid of panels, each a set of curves (time
//! series or x–y) or a heat map, with shaded x-spans and marker lines.
//!
//! Non-finite points break a curve: a series of Φ wrapping from 2π to 0, or a demonstration that
//! stops, is drawn as separate pieces rather than with a line across the gap.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// Black, for demonstrations (the paper draws its inputs dash-dotted in black).
    pub const BLACK: Color = Color(0, 0, 0);
    /// Grey, for references and markers.
    pub const GREY: Color = Color(120, 120, 120);
    /// The palette for learned quantities, in order of use (colour-blind-safe, Okabe–Ito).
    pub const PALETTE: [Color; 8] = [
        Color(0, 114, 178),
        Color(213, 94, 0),
        Color(0, 158, 115),
        Color(204, 121, 167),
        Color(230, 159, 0),
        Color(86, 180, 233),
        Color(120, 94, 240),
        Color(100, 100, 100),
    ];
    /// Shading for spans without a lock.
    pub const UNLOCKED: Color = Color(230, 60, 60);
    /// Shading for spans of replay.
    pub const REPLAY: Color = Color(0, 114, 178);

    /// The i-th colour of the palette, cycling.
    pub fn nth(i: usize) -> Color {
        Self::PALETTE[i % Self::PALETTE.len()]
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// A solid line (learned output).
    Solid,
    /// A dashed line (demonstration, reference).
    Dashed,
    /// A dotted line (unperturbed reference, measured position).
    Dotted,
    /// One dot per point, no line.
    Dots,
}

/// One curve: points in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Its name in the legend (empty: not in the legend).
    pub label: String,
    /// The points, in order; a non-finite coordinate breaks the curve.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub line: Line,
    /// Its colour.
    pub color: Color,
    /// Line width, px.
    pub width: u32,
}

impl Series {
    /// A solid line in the first palette colour.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            line: Line::Solid,
            color: Color::nth(0),
            width: 1,
        }
    }

    /// A dashed black line: how demonstrations are drawn.
    pub fn demo(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::line(label, points)
            .style(Line::Dashed)
            .color(Color::BLACK)
    }

    /// The same series in another style.
    pub fn style(mut self, line: Line) -> Self {
        self.line = line;
        self
    }

    /// The same series in another colour.
    pub fn color(mut self, color: Color) -> Self {
        self.color = color;
        self
    }

    /// The same series at another width.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }

    /// (t, v) points from parallel slices.
    pub fn zip(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
        t.iter().copied().zip(v.iter().copied()).collect()
    }

    /// (t, Φ) points with a break wherever Φ wraps (a drop of more than π between samples).
    pub fn wrapped(t: &[f64], phase: &[f64]) -> Vec<(f64, f64)> {
        let mut points = Vec::with_capacity(t.len() + t.len() / 50);
        for (i, (&t, &p)) in t.iter().zip(phase).enumerate() {
            if i > 0 && (p - phase[i - 1]).abs() > std::f64::consts::PI {
                points.push((f64::NAN, f64::NAN));
            }
            points.push((t, p));
        }
        points
    }
}

/// A shaded span of x, drawn behind the curves (a lock state, a mode, a perturbation).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Start, in x.
    pub from: f64,
    /// End, in x.
    pub to: f64,
    /// Its colour (drawn translucent).
    pub color: Color,
    /// Its name in the legend (empty: not in the legend).
    pub label: String,
}

/// A straight reference line across the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Vertical (at an x) or horizontal (at a y).
    pub axis: Axis,
    /// Where.
    pub at: f64,
    /// Its name in the legend (empty: not in the legend).
    pub label: String,
    /// Its colour.
    pub color: Color,
}

/// An axis of a panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The horizontal axis: a marker at an x is a vertical line.
    X,
    /// The vertical axis: a marker at a y is a horizontal line.
    Y,
}

/// A square matrix drawn as shaded cells, darker for higher values (Fig. 22).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Row-major values, `labels.len()` × `labels.len()`.
    pub values: Vec<Vec<f64>>,
    /// One label per row and column.
    pub labels: Vec<String>,
    /// The values drawn white and black.
    pub range: (f64, f64),
}

/// What a panel draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// Curves in data coordinates.
    Curves(Vec<Series>),
    /// A matrix of shaded cells.
    Heatmap(Heatmap),
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// Description of the x axis.
    pub x_label: String,
    /// Description of the y axis.
    pub y_label: String,
    /// What is drawn.
    pub content: Content,
    /// Fixed x range; None: the data's.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; None: the data's, padded.
    pub y_range: Option<(f64, f64)>,
    /// Equal scales on both axes (x–y curves of a movement).
    pub equal_aspect: bool,
    /// Shaded spans of x.
    pub bands: Vec<Band>,
    /// Reference lines.
    pub markers: Vec<Marker>,
    /// Whether the legend is drawn (when some item has a label).
    pub legend: bool,
}

impl Panel {
    /// An empty panel of curves.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            content: Content::Curves(Vec::new()),
            x_range: None,
            y_range: None,
            equal_aspect: false,
            bands: Vec::new(),
            markers: Vec::new(),
            legend: true,
        }
    }

    /// A heat-map panel.
    pub fn heatmap(title: impl Into<String>, map: Heatmap) -> Self {
        Self {
            content: Content::Heatmap(map),
            legend: false,
            ..Self::new(title)
        }
    }

    /// With a description of the x axis.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// With a description of the y axis.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// With one more curve (ignored on a heat map).
    pub fn series(mut self, s: Series) -> Self {
        if let Content::Curves(v) = &mut self.content {
            v.push(s);
        }
        self
    }

    /// With a fixed x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// With a fixed y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// With equal scales on both axes.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// With one more shaded span.
    pub fn band(mut self, from: f64, to: f64, color: Color, label: impl Into<String>) -> Self {
        self.bands.push(Band {
            from,
            to,
            color,
            label: label.into(),
        });
        self
    }

    /// With one more reference line.
    pub fn marker(mut self, axis: Axis, at: f64, color: Color, label: impl Into<String>) -> Self {
        self.markers.push(Marker {
            axis,
            at,
            label: label.into(),
            color,
        });
        self
    }

    /// Without a legend.
    pub fn no_legend(mut self) -> Self {
        self.legend = false;
        self
    }

    /// The curves, if this is a panel of curves.
    pub fn curves(&self) -> &[Series] {
        match &self.content {
            Content::Curves(v) => v,
            Content::Heatmap(_) => &[],
        }
    }
}

/// A titled grid of panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above every panel.
    pub title: String,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel, px.
    pub panel_size: (u32, u32),
    /// The panels, row by row.
    pub panels: Vec<Panel>,
}

/// Height of the figure's title bar, px.
pub const TITLE_HEIGHT: u32 = 36;

impl Figure {
    /// An empty figure of two columns of 560 × 300 px panels.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            columns: 2,
            panel_size: (560, 300),
            panels: Vec::new(),
        }
    }

    /// With one more panel.
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// With `columns` panels per row.
    pub fn columns(mut self, columns: usize) -> Self {
        self.columns = columns.max(1);
        self
    }

    /// With panels of `width` × `height` px.
    pub fn panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_size = (width, height);
        self
    }

    /// Rows of panels.
    pub fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1))
    }

    /// The size of the whole picture, px.
    pub fn size(&self) -> (u32, u32) {
        let columns = self.columns.min(self.panels.len()).max(1) as u32;
        (
            columns * self.panel_size.0,
            TITLE_HEIGHT + self.rows() as u32 * self.panel_size.1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_phase_breaks_at_each_wrap() {
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let phase = [5.0, 5.5, 6.0, 0.2, 0.7, 1.2, 6.1, 0.1, 0.5, 1.0];
        let points = Series::wrapped(&t, &phase);
        // A drop at 3 and 7 breaks; a rise of 4.9 at 6 (backwards across the wrap) breaks too.
        assert_eq!(points.iter().filter(|p| p.0.is_nan()).count(), 3);
        assert_eq!(points.len(), 13);
    }

    #[test]
    fn size_counts_rows_and_columns() {
        let f = Figure::new("t")
            .panel(Panel::new("a"))
            .panel(Panel::new("b"))
            .panel(Panel::new("c"))
            .panel_size(100, 50);
        assert_eq!(f.rows(), 2);
        assert_eq!(f.size(), (200, TITLE_HEIGHT + 100));
        let one = Figure::new("t").panel(Panel::new("a")).panel_size(100, 50);
        assert_eq!(one.size(), (100, TITLE_HEIGHT + 50));
    }
}
