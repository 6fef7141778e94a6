//! Draws a [`Figure`] as SVG or PNG with plotters and the embedded font, in memory, and writes it
//! atomically (a half-written picture never appears at the path).
//!
//! Long time series are reduced to their envelope before drawing (the first, lowest, highest
//! and last point of each pixel column), which keeps every peak of a 60 s trace visible and an
//! SVG small.

use crate::error::PlotError;
use crate::figure::{Axis, Color, Content, Figure, Heatmap, Line, Panel, Series, TITLE_HEIGHT};
use crate::font::{self, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::Color as _;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A picture format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (text as text).
    Svg,
    /// An 8-bit RGB PNG.
    Png,
}

impl Format {
    /// The format a file name asks for, by its extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "svg" => Some(Format::Svg),
            "png" => Some(Format::Png),
            _ => None,
        }
    }
}

/// The largest picture drawn, px per side.
pub const MAX_SIDE: u32 = 16_384;

/// Width of the area left of a panel for the y labels, px.
const Y_LABEL_AREA: u32 = 58;
/// Height of the area below a panel for the x labels, px.
const X_LABEL_AREA: u32 = 36;
/// Margin around a panel's chart, px.
const MARGIN: u32 = 8;
/// Height of a panel's caption, px.
const CAPTION: u32 = 22;
/// Height of one legend entry, px.
const LEGEND_ROW: u32 = 15;

/// Draws `figure` in `format`; returns the file's bytes.
pub fn render(figure: &Figure, format: Format) -> Result<Vec<u8>, PlotError> {
    if figure.panels.is_empty() {
        return Err(PlotError::Figure("it has no panels".into()));
    }
    let (w, h) = figure.size();
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(PlotError::Figure(format!(
            "{w} × {h} px is outside 1..={MAX_SIDE} px per side"
        )));
    }
    for p in &figure.panels {
        if let Content::Heatmap(m) = &p.content {
            let n = m.labels.len();
            if n == 0 || m.values.len() != n || m.values.iter().any(|r| r.len() != n) {
                return Err(PlotError::Figure(format!(
                    "heat map `{}` is not {n} × {n} with one label per row",
                    p.title
                )));
            }
        }
    }
    if !font::ensure() {
        return Err(PlotError::Draw("the embedded font does not load".into()));
    }
    match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                draw_figure(&root, figure)?;
                root.present().map_err(draw_error)?;
            }
            Ok(svg.into_bytes())
        }
        Format::Png => {
            let mut rgb = vec![0u8; 3 * w as usize * h as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw_figure(&root, figure)?;
                root.present().map_err(draw_error)?;
            }
            encode_png(&rgb, w, h)
        }
    }
}

/// Draws `figure` into `path`, in the format its extension names, atomically.
pub fn save(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let format = Format::from_path(path).ok_or_else(|| PlotError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let bytes = render(figure, format)?;
    rhythm_io::AtomicFile::write(path, &bytes).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Line drawings on white: the strongest deflate with per-row filters makes them about four
    // times smaller, for a few milliseconds more.
    encoder.set_compression(png::Compression::High);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder
        .write_header()
        .map_err(|e| PlotError::Draw(format!("PNG: {e}")))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| PlotError::Draw(format!("PNG: {e}")))?;
    writer
        .finish()
        .map_err(|e| PlotError::Draw(format!("PNG: {e}")))?;
    Ok(out)
}

fn draw_error(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn rgb(c: Color) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(draw_error)?;
    let (title, body) = root.split_vertically(TITLE_HEIGHT);
    let (w, _) = title.dim_in_pixel();
    title
        .draw(&Text::new(
            figure.title.clone(),
            (w as i32 / 2, TITLE_HEIGHT as i32 / 2),
            (FAMILY, 18)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(draw_error)?;
    let columns = figure.columns.min(figure.panels.len()).max(1);
    let areas = body.split_evenly((figure.rows(), columns));
    for (panel, area) in figure.panels.iter().zip(&areas) {
        match &panel.content {
            Content::Curves(series) => draw_curves(area, panel, series)?,
            Content::Heatmap(map) => draw_heatmap(area, panel, map)?,
        }
    }
    Ok(())
}

/// The pixels of a panel's plotting area, approximately (before the chart exists).
fn plot_pixels(area: (u32, u32)) -> (f64, f64) {
    let w = area.0.saturating_sub(Y_LABEL_AREA + 2 * MARGIN).max(10);
    let h = area
        .1
        .saturating_sub(X_LABEL_AREA + CAPTION + 2 * MARGIN)
        .max(10);
    (f64::from(w), f64::from(h))
}

/// The finite extent of values, or None.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A range that can be drawn: widened if empty or degenerate.
fn drawable((lo, hi): (f64, f64)) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    }
}

/// The ranges of a panel of curves: fixed, or the data's (y padded, with headroom for the
/// legend), made equal in scale when asked.
fn ranges(
    panel: &Panel,
    series: &[Series],
    pixels: (f64, f64),
    legend_rows: u32,
) -> ((f64, f64), (f64, f64)) {
    let points = || series.iter().flat_map(|s| s.points.iter());
    let x = panel.x_range.unwrap_or_else(|| {
        let data = extent(points().map(|p| p.0));
        let bands = extent(panel.bands.iter().flat_map(|b| [b.from, b.to]));
        match (data, bands) {
            (Some(d), _) => d,
            (None, Some(b)) => b,
            (None, None) => (0.0, 1.0),
        }
    });
    let x = drawable(x);
    let y = match panel.y_range {
        Some(r) => drawable(r),
        None => {
            let in_x = |p: &&(f64, f64)| p.0 >= x.0 && p.0 <= x.1;
            let markers = panel
                .markers
                .iter()
                .filter(|m| m.axis == Axis::Y)
                .map(|m| m.at);
            let (lo, hi) = drawable(
                extent(points().filter(in_x).map(|p| p.1).chain(markers)).unwrap_or((0.0, 1.0)),
            );
            let pad = 0.05 * (hi - lo);
            let headroom = if legend_rows > 0 {
                let fraction = f64::from(legend_rows * LEGEND_ROW + 12) / pixels.1;
                (hi - lo + 2.0 * pad) * fraction.min(0.6) / (1.0 - fraction.min(0.6))
            } else {
                0.0
            };
            (lo - pad, hi + pad + headroom)
        }
    };
    if !panel.equal_aspect {
        return (x, y);
    }
    // Same data units per pixel on both axes: widen the tighter one about its centre.
    let (ux, uy) = ((x.1 - x.0) / pixels.0, (y.1 - y.0) / pixels.1);
    let widen = |(lo, hi): (f64, f64), half: f64| {
        let mid = 0.5 * (lo + hi);
        (mid - half, mid + half)
    };
    if ux > uy {
        (x, widen(y, 0.5 * ux * pixels.1))
    } else {
        (widen(x, 0.5 * uy * pixels.0), y)
    }
}

/// A tick label on an axis spanning `span`: as few decimals as the axis needs (a rounding
/// error away from zero is zero), scientific for very large or very small axes.
fn tick(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    if v.abs() >= 1e5 || span.abs() < 1e-3 {
        return format!("{v:.1e}");
    }
    // Three significant digits of the span.
    let decimals = (2.0 - span.abs().log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// The pieces of a curve between non-finite points, inside the x range and the y range (a
/// fixed y range clips), each reduced to its envelope over `columns` pixel columns when its x
/// never decreases.
fn pieces(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    columns: usize,
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &(px, py) in points {
        if px.is_finite() && py.is_finite() && px >= x.0 && px <= x.1 && py >= y.0 && py <= y.1 {
            current.push((px, py));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    for piece in &mut out {
        if piece.len() > 4 * columns && piece.windows(2).all(|w| w[1].0 >= w[0].0) {
            *piece = envelope(piece, x, columns);
        }
    }
    out
}

/// First, lowest, highest and last point of each of `columns` equal x-columns, in x order.
fn envelope(piece: &[(f64, f64)], x: (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    let width = (x.1 - x.0) / columns as f64;
    let column = |px: f64| (((px - x.0) / width) as usize).min(columns - 1);
    let mut out = Vec::with_capacity(4 * columns);
    let mut start = 0;
    while start < piece.len() {
        let c = column(piece[start].0);
        let mut end = start;
        while end < piece.len() && column(piece[end].0) == c {
            end += 1;
        }
        let bucket = &piece[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in bucket.iter().enumerate() {
            if p.1 < bucket[lo].1 {
                lo = i;
            }
            if p.1 > bucket[hi].1 {
                hi = i;
            }
        }
        let mut keep = [0, lo.min(hi), lo.max(hi), bucket.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(bucket[k]);
                last = k;
            }
        }
        start = end;
    }
    out
}

/// The corner of the plotting area where a legend box of `size` px covers no point of any
/// series (upper right first), or None if every corner is taken.
fn quiet_corner(
    series: &[Series],
    x: (f64, f64),
    y: (f64, f64),
    pixels: (f64, f64),
    size: (f64, f64),
) -> Option<SeriesLabelPosition> {
    // The box in data units, with the legend's margin from the corner.
    let (w, h) = (
        (size.0 + 10.0) / pixels.0 * (x.1 - x.0),
        (size.1 + 10.0) / pixels.1 * (y.1 - y.0),
    );
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (x.1 - w, x.1),
            (y.1 - h, y.1),
        ),
        (
            SeriesLabelPosition::UpperLeft,
            (x.0, x.0 + w),
            (y.1 - h, y.1),
        ),
        (
            SeriesLabelPosition::LowerRight,
            (x.1 - w, x.1),
            (y.0, y.0 + h),
        ),
        (
            SeriesLabelPosition::LowerLeft,
            (x.0, x.0 + w),
            (y.0, y.0 + h),
        ),
    ];
    corners.into_iter().find_map(|(position, bx, by)| {
        let covered = series
            .iter()
            .flat_map(|s| &s.points)
            .any(|&(px, py)| px >= bx.0 && px <= bx.1 && py >= by.0 && py <= by.1);
        (!covered).then_some(position)
    })
}

fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    series: &[Series],
) -> Result<(), PlotError> {
    let labels: Vec<&str> = series
        .iter()
        .map(|s| s.label.as_str())
        .chain(panel.bands.iter().map(|b| b.label.as_str()))
        .chain(panel.markers.iter().map(|m| m.label.as_str()))
        .filter(|l| !l.is_empty())
        .collect();
    let pixels = plot_pixels(area.dim_in_pixel());
    let (mut x, mut y) = ranges(panel, series, pixels, 0);
    let mut corner = SeriesLabelPosition::UpperRight;
    if panel.legend && !labels.is_empty() {
        let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
        let size = (
            40.0 + 6.2 * longest,
            f64::from(labels.len() as u32 * LEGEND_ROW + 12),
        );
        match quiet_corner(series, x, y, pixels, size) {
            Some(c) => corner = c,
            None => (x, y) = ranges(panel, series, pixels, labels.len() as u32),
        }
    }
    let (x_tick, y_tick) = (|v: &f64| tick(*v, x.1 - x.0), |v: &f64| tick(*v, y.1 - y.0));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 15))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, 11))
        .axis_desc_style((FAMILY, 12))
        .x_labels(7)
        .y_labels(6)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(222, 222, 222))
        .draw()
        .map_err(draw_error)?;
    let mut legend_used = false;
    for band in &panel.bands {
        let (from, to) = (band.from.max(x.0), band.to.min(x.1));
        if to <= from || to.is_nan() || from.is_nan() {
            continue;
        }
        let style = rgb(band.color).mix(0.16).filled();
        let anno = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(from, y.0), (to, y.1)],
                style,
            )))
            .map_err(draw_error)?;
        if !band.label.is_empty() {
            legend_used = true;
            anno.label(band.label.as_str())
                .legend(move |(px, py)| Rectangle::new([(px, py - 5), (px + 18, py + 5)], style));
        }
    }
    for m in &panel.markers {
        let line = match m.axis {
            Axis::X if m.at >= x.0 && m.at <= x.1 => vec![(m.at, y.0), (m.at, y.1)],
            Axis::Y if m.at >= y.0 && m.at <= y.1 => vec![(x.0, m.at), (x.1, m.at)],
            _ => continue,
        };
        let style = rgb(m.color).stroke_width(1);
        let anno = chart
            .draw_series(DashedLineSeries::new(line, 4, 4, style))
            .map_err(draw_error)?;
        if !m.label.is_empty() {
            legend_used = true;
            anno.label(m.label.as_str())
                .legend(move |at| legend_sample(at, style, BROKEN));
        }
    }
    let columns = pixels.0 as usize;
    for s in series {
        let style = rgb(s.color).stroke_width(s.width);
        let mut first = true;
        for piece in pieces(&s.points, x, y, columns) {
            let anno = match s.line {
                Line::Solid => chart.draw_series(LineSeries::new(piece, style)),
                Line::Dashed => chart.draw_series(DashedLineSeries::new(piece, 7, 4, style)),
                Line::Dotted => chart.draw_series(DashedLineSeries::new(piece, 2, 3, style)),
                Line::Dots => chart.draw_series(
                    piece
                        .into_iter()
                        .map(|p| Circle::new(p, 2 + s.width / 2, style.filled())),
                ),
            }
            .map_err(draw_error)?;
            if first && !s.label.is_empty() {
                legend_used = true;
                let line = s.line;
                anno.label(s.label.as_str()).legend(move |at| match line {
                    Line::Solid => legend_sample(at, style, SOLID),
                    Line::Dashed | Line::Dotted => legend_sample(at, style, BROKEN),
                    Line::Dots => legend_sample(at, style.stroke_width(4), DOT),
                });
            }
            first = false;
        }
    }
    if panel.legend && legend_used {
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(190, 190, 190))
            .label_font((FAMILY, 11))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

type LegendSample<DB> = plotters::element::ComposedElement<
    (i32, i32),
    DB,
    PathElement<(i32, i32)>,
    PathElement<(i32, i32)>,
>;

/// Legend strokes of a solid line, a broken line, and a dot.
const SOLID: [i32; 4] = [0, 9, 9, 18];
const BROKEN: [i32; 4] = [0, 6, 11, 18];
const DOT: [i32; 4] = [8, 10, 8, 10];

/// A legend's sample of a series: two strokes, from `a` to `b` and from `c` to `d` px.
fn legend_sample<DB: DrawingBackend>(
    at: (i32, i32),
    style: ShapeStyle,
    [a, b, c, d]: [i32; 4],
) -> LegendSample<DB> {
    EmptyElement::at(at)
        + PathElement::new(vec![(a, 0), (b, 0)], style)
        + PathElement::new(vec![(c, 0), (d, 0)], style)
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    map: &Heatmap,
) -> Result<(), PlotError> {
    let n = map.labels.len() as i32;
    let (lo, hi) = drawable(map.range);
    let title = format!("{} (white {lo:.2}, black {hi:.2})", panel.title);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 15))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d((0..n - 1).into_segmented(), (0..n - 1).into_segmented())
        .map_err(draw_error)?;
    let label = |v: &SegmentValue<i32>, flip: bool| match v {
        SegmentValue::CenterOf(i) => {
            let i = if flip { n - 1 - i } else { *i };
            usize::try_from(i)
                .ok()
                .and_then(|i| map.labels.get(i))
                .cloned()
                .unwrap_or_default()
        }
        _ => String::new(),
    };
    let x_label = |v: &SegmentValue<i32>| label(v, false);
    let y_label = |v: &SegmentValue<i32>| label(v, true);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(n as usize)
        .y_labels(n as usize)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .label_style((FAMILY, 9))
        .axis_desc_style((FAMILY, 12))
        .draw()
        .map_err(draw_error)?;
    let shade = |v: f64| {
        let level = if v.is_finite() {
            ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let g = (255.0 * (1.0 - level)).round() as u8;
        RGBColor(g, g, g).filled()
    };
    chart
        .draw_series(map.values.iter().enumerate().flat_map(|(r, row)| {
            row.iter().enumerate().map(move |(c, &v)| {
                let (c, r) = (c as i32, n - 1 - r as i32);
                Rectangle::new(
                    [
                        (SegmentValue::Exact(c), SegmentValue::Exact(r)),
                        (SegmentValue::Exact(c + 1), SegmentValue::Exact(r + 1)),
                    ],
                    shade(v),
                )
            })
        }))
        .map_err(draw_error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.SVG")), Some(Format::Svg));
        assert_eq!(Format::from_path(Path::new("b.png")), Some(Format::Png));
        assert_eq!(Format::from_path(Path::new("b.jpg")), None);
        assert_eq!(Format::from_path(Path::new("b")), None);
    }

    #[test]
    fn the_envelope_keeps_every_extreme_and_the_order() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (40.0 * t).sin() + if k == 5_123 { 7.0 } else { 0.0 })
            })
            .collect();
        let reduced = envelope(&points, (0.0, 10.0), 200);
        assert!(
            reduced.len() <= 800 && reduced.len() >= 400,
            "{}",
            reduced.len()
        );
        assert!(reduced.windows(2).all(|w| w[1].0 >= w[0].0));
        let max = reduced.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(max, points[5_123].1, "the spike survives");
        assert_eq!(reduced[0], points[0]);
        assert_eq!(reduced[reduced.len() - 1], points[9_999]);
    }

    #[test]
    fn pieces_break_at_gaps_and_at_the_range() {
        let points = vec![
            (0.0, 1.0),
            (1.0, f64::NAN),
            (2.0, 1.0),
            (3.0, 2.0),
            (9.0, 1.0),
        ];
        let p = pieces(&points, (0.0, 5.0), (0.0, 5.0), 100);
        assert_eq!(p, vec![vec![(0.0, 1.0)], vec![(2.0, 1.0), (3.0, 2.0)]]);
        let clipped = pieces(&points, (0.0, 5.0), (0.0, 1.5), 100);
        assert_eq!(clipped, vec![vec![(0.0, 1.0)], vec![(2.0, 1.0)]]);
    }

    #[test]
    fn tick_labels_use_the_decimals_they_need() {
        assert_eq!(tick(1000.0, 2000.0), "1000");
        assert_eq!(tick(0.5, 2.0), "0.5");
        assert_eq!(tick(6.254_321, 7.0), "6.25");
        assert_eq!(tick(6.254_321, 0.5), "6.254");
        assert_eq!(tick(-2.0, 4.0), "-2");
        assert_eq!(tick(-5.6e-17, 1.0), "0");
        assert_eq!(tick(500_000.0, 1e6), "5.0e5");
        assert_eq!(tick(2e-4, 5e-4), "2.0e-4");
    }

    #[test]
    fn equal_aspect_gives_equal_units_per_pixel() {
        let panel = Panel::new("xy").equal_aspect();
        let series = [Series::line("", vec![(0.0, 0.0), (10.0, 1.0)])];
        let pixels = (400.0, 200.0);
        let (x, y) = ranges(&panel, &series, pixels, 0);
        let (ux, uy) = ((x.1 - x.0) / pixels.0, (y.1 - y.0) / pixels.1);
        assert!((ux - uy).abs() < 1e-12 * ux, "{ux} {uy}");
        assert!(y.0 < 0.0 && y.1 > 1.0);
    }

    #[test]
    fn empty_figures_and_bad_heatmaps_are_refused() {
        assert!(matches!(
            render(&Figure::new("empty"), Format::Svg),
            Err(PlotError::Figure(_))
        ));
        let bad = Figure::new("bad").panel(Panel::heatmap(
            "m",
            Heatmap {
                values: vec![vec![1.0, 2.0]],
                labels: vec!["a".into(), "b".into()],
                range: (0.0, 1.0),
            },
        ));
        assert!(matches!(
            render(&bad, Format::Png),
            Err(PlotError::Figure(_))
        ));
    }
}
