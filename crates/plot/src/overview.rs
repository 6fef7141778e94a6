//! The standard picture of a trace, what `rhythm plot` draws: per DOF the demonstration against
//! the learned output; Ω of every clock with the spans it was not locked; Φ; the kernel
//! activations Ψ_i(Φ) over the last seconds; the squared error; and each pair of DOF (x, y), (z,
//! w) ... as an x–y curve of the last seconds, as the paper's Figs. 15 and 20 (an odd last DOF
//! appears in its own time panel only). A demonstration, before anything was learned, gets its
//! DOF over time and its x–y planes only.

use crate::figure::{Color, Figure, Line, Panel, Series};
use crate::trace::{Trace, TraceKind, spans};
use rhythm_learner::kernels::Kernels;

/// What the overview shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Number of kernels N whose activations are drawn (the learner's `output.n`).
    pub kernels: usize,
    /// Their width h; None: 2.5·N, as the learner's default.
    pub kernel_width: Option<f64>,
    /// Seconds at the end of the trace drawn as x–y curves and kernel activations.
    pub tail: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            kernels: 25,
            kernel_width: None,
            tail: 2.0,
        }
    }
}

fn unit(kind: TraceKind) -> &'static str {
    match kind {
        TraceKind::Learn => "learning trace",
        TraceKind::Replay => "replay trace",
        TraceKind::Recording => "daemon recording",
        TraceKind::Demonstration => "demonstration",
    }
}

/// Index of the first tick at or after `t_from` (a tick a rounding error before it counts).
fn first_at(t: &[f64], t_from: f64) -> usize {
    let eps = 1e-9 * t_from.abs().max(1.0);
    t.partition_point(|&x| x < t_from - eps)
}

fn title(trace: &Trace) -> Figure {
    let name = trace
        .source
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Figure::new(format!(
        "{name}: {}, {} DOF, {:.1} s",
        unit(trace.kind),
        trace.dofs.len(),
        trace.duration()
    ))
}

/// The picture of a demonstration: each DOF over time, and each pair as an x–y curve of the
/// last seconds.
fn demonstration(trace: &Trace, options: &Options) -> Figure {
    let mut fig = title(trace);
    let t = &trace.t;
    let demo = |d: &crate::trace::DofTrace| d.demo.clone().unwrap_or_default();
    for (d, dof) in trace.dofs.iter().enumerate() {
        fig = fig.panel(
            Panel::new(format!("{}: demonstration", dof.name))
                .x_label("t [s]")
                .y_label(dof.name.clone())
                .series(
                    Series::line(dof.name.clone(), Series::zip(t, &demo(dof))).color(Color::nth(d)),
                ),
        );
    }
    let end = t.last().copied().unwrap_or(0.0);
    let from = first_at(t, end - options.tail.max(0.0));
    for pair in trace.dofs.chunks_exact(2) {
        let (a, b) = (&pair[0], &pair[1]);
        fig = fig.panel(
            Panel::new(format!(
                "{} – {} plane, last {:.1} s",
                a.name, b.name, options.tail
            ))
            .x_label(a.name.clone())
            .y_label(b.name.clone())
            .equal_aspect()
            .series(Series::demo(
                "demonstration",
                zip_from(&demo(a), &demo(b), from),
            )),
        );
    }
    fig
}

/// The overview of `trace`.
pub fn figure(trace: &Trace, options: &Options) -> Figure {
    if trace.kind == TraceKind::Demonstration {
        return demonstration(trace, options);
    }
    let mut fig = title(trace);
    let t = &trace.t;
    let mode_bands = |mut panel: Panel| {
        let mut labelled: Vec<&str> = Vec::new();
        for span in &trace.modes {
            let color = match span.mode.as_str() {
                "replay" => Color::REPLAY,
                "hold" => Color::GREY,
                _ => continue,
            };
            let label = if labelled.contains(&span.mode.as_str()) {
                ""
            } else {
                labelled.push(&span.mode);
                span.mode.as_str()
            };
            panel = panel.band(span.from, span.to, color, label);
        }
        panel
    };
    for (d, dof) in trace.dofs.iter().enumerate() {
        let mut p = Panel::new(format!("{}: demonstration and learned output", dof.name))
            .x_label("t [s]")
            .y_label(dof.name.clone());
        if let Some(demo) = &dof.demo {
            p = p.series(Series::demo("y_demo", Series::zip(t, demo)));
        }
        p = p.series(Series::line("y", Series::zip(t, &dof.y)).color(Color::nth(d)));
        if let Some(m) = &dof.measured {
            p = p.series(
                Series::line("ỹ measured", Series::zip(t, m))
                    .style(Line::Dotted)
                    .color(Color::nth(d + 1)),
            );
        }
        fig = fig.panel(mode_bands(p));
    }
    let mut omega = Panel::new("Ω: fundamental frequency")
        .x_label("t [s]")
        .y_label("Ω [rad/s]");
    let unlocked = |i: usize| {
        trace
            .clocks
            .iter()
            .any(|c| c.locked.as_ref().is_some_and(|l| !l[i]))
    };
    if trace.clocks.iter().any(|c| c.locked.is_some()) {
        for (k, (from, to)) in spans(t, unlocked).into_iter().enumerate() {
            omega = omega.band(
                from,
                to,
                Color::UNLOCKED,
                if k == 0 { "not locked" } else { "" },
            );
        }
    }
    let clock_label = |c: usize| {
        if trace.clocks.len() == 1 {
            "Ω".to_string()
        } else {
            let names: Vec<&str> = trace
                .dofs
                .iter()
                .filter(|d| d.clock == c)
                .map(|d| d.name.as_str())
                .collect();
            format!("Ω of {}", names.join(", "))
        }
    };
    for (c, clock) in trace.clocks.iter().enumerate() {
        omega = omega.series(
            Series::line(clock_label(c), Series::zip(t, &clock.omega)).color(Color::nth(c)),
        );
    }
    fig = fig.panel(mode_bands(omega));
    let mut phase = Panel::new("Φ: phase")
        .x_label("t [s]")
        .y_label("Φ [rad]")
        .y_range(0.0, std::f64::consts::TAU);
    for (c, clock) in trace.clocks.iter().enumerate() {
        let label = if trace.clocks.len() == 1 {
            String::new()
        } else {
            clock_label(c).replacen('Ω', "Φ", 1)
        };
        phase = phase
            .series(Series::line(label, Series::wrapped(t, &clock.phase)).color(Color::nth(c)));
    }
    fig = fig.panel(phase);
    let end = t.last().copied().unwrap_or(0.0);
    let tail_from = end - options.tail.max(0.0);
    let from = first_at(t, tail_from);
    let n = options.kernels.clamp(2, 1000);
    let kernels = Kernels::new(n, options.kernel_width.unwrap_or(2.5 * n as f64));
    let mut psi = vec![0.0; n];
    let mut activations: Vec<Vec<(f64, f64)>> = vec![Vec::with_capacity(t.len() - from); n];
    for (i, &time) in t.iter().enumerate().skip(from) {
        kernels.eval(trace.clocks[0].phase[i], &mut psi);
        for (a, &v) in activations.iter_mut().zip(&psi) {
            a.push((time, v));
        }
    }
    let mut kp = Panel::new(format!(
        "kernel activations Ψ_i(Φ), N = {n}, last {:.1} s",
        options.tail
    ))
    .x_label("t [s]")
    .y_label("Ψ_i")
    .y_range(0.0, 1.05)
    .no_legend();
    for (i, a) in activations.into_iter().enumerate() {
        kp = kp.series(Series::line("", a).color(Color::nth(i)));
    }
    fig = fig.panel(kp);
    if trace.dofs.iter().any(|d| d.demo.is_some()) {
        // On a log scale: the error falls by orders of magnitude as the learner locks on.
        let mut err = Panel::new("squared error (y_demo − y)², log scale")
            .x_label("t [s]")
            .y_label("log₁₀ (y_demo − y)²");
        for (d, dof) in trace.dofs.iter().enumerate() {
            let Some(demo) = &dof.demo else { continue };
            let e: Vec<f64> = demo
                .iter()
                .zip(&dof.y)
                .map(|(a, b)| {
                    let sq = (a - b).powi(2);
                    // NaN (no demonstration) stays a gap; an exact match sits at the floor.
                    if sq.is_nan() {
                        sq
                    } else {
                        sq.max(1e-12).log10()
                    }
                })
                .collect();
            err =
                err.series(Series::line(dof.name.clone(), Series::zip(t, &e)).color(Color::nth(d)));
        }
        fig = fig.panel(mode_bands(err));
    }
    for pair in trace.dofs.chunks_exact(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let mut xy = Panel::new(format!(
            "{} – {} plane, last {:.1} s",
            a.name, b.name, options.tail
        ))
        .x_label(a.name.clone())
        .y_label(b.name.clone())
        .equal_aspect();
        if let (Some(da), Some(db)) = (&a.demo, &b.demo) {
            xy = xy.series(Series::demo("demonstration", zip_from(da, db, from)));
        }
        xy = xy.series(Series::line("learned", zip_from(&a.y, &b.y, from)));
        if let (Some(ma), Some(mb)) = (&a.measured, &b.measured) {
            xy = xy.series(
                Series::line("measured", zip_from(ma, mb, from))
                    .style(Line::Dotted)
                    .color(Color::nth(2)),
            );
        }
        fig = fig.panel(xy);
    }
    fig
}

fn zip_from(a: &[f64], b: &[f64], from: usize) -> Vec<(f64, f64)> {
    a.iter().zip(b).skip(from).map(|(&x, &y)| (x, y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure::Content;
    use std::path::Path;

    fn trace(n_dof: usize) -> Trace {
        let mut header = "t,omega,phase,locked".to_string();
        for d in 0..n_dof {
            header.push_str(&format!(",d{d}_demo,d{d}_y"));
        }
        let mut text = header + "\n";
        for k in 0..500 {
            let t = k as f64 * 0.01;
            text.push_str(&format!(
                "{t},6.28,{},{}",
                (std::f64::consts::TAU * t) % std::f64::consts::TAU,
                u8::from(k > 100)
            ));
            for d in 0..n_dof {
                let v = (std::f64::consts::TAU * t + d as f64).sin();
                text.push_str(&format!(",{v},{}", 0.9 * v));
            }
            text.push('\n');
        }
        Trace::from_csv(&text, Path::new("t.csv")).unwrap()
    }

    #[test]
    fn panels_for_each_dof_the_clock_the_error_and_each_pair() {
        let f = figure(&trace(2), &Options::default());
        let titles: Vec<&str> = f.panels.iter().map(|p| p.title.as_str()).collect();
        assert_eq!(f.panels.len(), 2 + 3 + 1 + 1, "{titles:?}");
        assert!(titles[5].starts_with("squared error"));
        assert!(titles[6].contains("d0 – d1 plane"));
        assert!(f.panels[6].equal_aspect);
        // The first second is unlocked: one band.
        assert_eq!(f.panels[2].bands.len(), 1);
        assert_eq!(f.panels[2].bands[0].from, 0.0);
        // The last 2 s, both ends included, of 25 kernels.
        let Content::Curves(k) = &f.panels[4].content else {
            panic!()
        };
        assert_eq!(k.len(), 25);
        assert_eq!(k[0].points.len(), 201);
        let total: f64 = k.iter().map(|s| s.points[0].1).sum();
        assert!(total > 0.5, "some kernel is active at every phase");
    }

    #[test]
    fn a_demonstration_shows_each_dof_and_each_pair() {
        let mut text = "t,x,y\n".to_string();
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let a = std::f64::consts::TAU * t;
            text.push_str(&format!("{t},{},{}\n", a.sin(), (2.0 * a).sin()));
        }
        let trace = Trace::from_csv(&text, Path::new("demo.csv")).unwrap();
        assert_eq!(trace.kind, TraceKind::Demonstration);
        assert!(trace.clocks.is_empty());
        let f = figure(&trace, &Options::default());
        let titles: Vec<&str> = f.panels.iter().map(|p| p.title.as_str()).collect();
        assert_eq!(
            titles,
            [
                "x: demonstration",
                "y: demonstration",
                "x – y plane, last 2.0 s"
            ]
        );
        let Content::Curves(c) = &f.panels[1].content else {
            panic!()
        };
        // The samples themselves, at their times.
        assert_eq!(c[0].points.len(), 300);
        assert!((c[0].points[25].1 - (std::f64::consts::TAU * 0.5).sin()).abs() < 1e-12);
        let Content::Curves(xy) = &f.panels[2].content else {
            panic!()
        };
        assert_eq!(xy[0].points.len(), 201);
    }

    #[test]
    fn one_dof_has_no_plane_and_three_have_one() {
        assert_eq!(
            figure(&trace(1), &Options::default()).panels.len(),
            1 + 3 + 1
        );
        let f = figure(&trace(3), &Options::default());
        assert_eq!(f.panels.len(), 3 + 3 + 1 + 1);
        assert!(f.panels.last().unwrap().title.contains("d0 – d1 plane"));
    }
}
