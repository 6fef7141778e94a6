//! The pictures of real traces: a learner runs, its trace is written as `rhythm learn` writes it
//! (and as the daemon records it), read back, drawn as SVG and PNG, and the files are checked
//! for what a viewer needs: well-formed XML with the panels' text and curves, a PNG of the
//! stated size whose every panel has ink.

use rhythm_io::TraceWriter;
use rhythm_learner::{Learner, LearnerParams};
use rhythm_plot::figure::Figure;
use rhythm_plot::overview::{self, Options};
use rhythm_plot::trace::TraceKind;
use rhythm_plot::{Format, PlotError, Trace, render, save};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

/// Learns 12 s of a 2-D figure-8 (x at 1 Hz, y at 2 Hz) and writes the trace in the layout of
/// `rhythm learn`.
fn learn_trace(path: &Path) {
    let mut learner = Learner::new(&LearnerParams::default(), 2).unwrap();
    let names = ["x", "y"];
    let mut header: Vec<String> = ["t", "omega", "phase", "locked"].map(String::from).to_vec();
    for n in names {
        header.push(format!("{n}_demo"));
        header.push(format!("{n}_y"));
    }
    let mut trace = TraceWriter::create(path, &header).unwrap();
    for k in 0..1200 {
        let t = k as f64 * 0.01;
        let demo = [(TAU * t).sin(), 0.5 * (2.0 * TAU * t).sin()];
        let mut row = vec![
            t,
            learner.omega(0),
            learner.phase(0),
            f64::from(u8::from(learner.locked(0))),
        ];
        for (d, v) in demo.iter().enumerate() {
            row.push(*v);
            row.push(learner.y(d));
        }
        trace.row(&row).unwrap();
        learner.step(Some(&demo)).unwrap();
    }
    trace.commit().unwrap();
}

/// The PNG's width and height from its IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[8..12], &13u32.to_be_bytes(), "IHDR length");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!((bytes[24], bytes[25]), (8, 2), "8-bit RGB");
    (be(16), be(20))
}

/// Checks an SVG: well-formed, of the figure's size, with every panel title as text and at least
/// one drawn path per curve.
fn check_svg(svg: &str, figure: &Figure) {
    let doc = roxmltree::Document::parse(svg).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let (w, h) = figure.size();
    assert_eq!(root.attribute("width"), Some(w.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(h.to_string().as_str()));
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        *counts.entry(n.tag_name().name()).or_default() += 1;
    }
    let texts = rhythm_testkit::svg::texts(&doc);
    for p in &figure.panels {
        assert!(
            texts.contains(&p.title),
            "panel title `{}` is drawn; texts: {texts:?}",
            p.title
        );
    }
    assert!(texts.contains(&figure.title));
    let curves: usize = figure.panels.iter().map(|p| p.curves().len()).sum();
    let paths =
        counts.get("polyline").copied().unwrap_or(0) + counts.get("path").copied().unwrap_or(0);
    assert!(
        paths >= curves,
        "{paths} paths for {curves} curves: {counts:?}"
    );
}

#[test]
fn a_learning_trace_draws_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("trace.csv");
    learn_trace(&csv);
    let trace = Trace::read(&csv).unwrap();
    assert_eq!(trace.kind, TraceKind::Learn);
    assert_eq!(
        (trace.dofs.len(), trace.clocks.len(), trace.t.len()),
        (2, 1, 1200)
    );
    let figure = overview::figure(&trace, &Options::default());
    // Two DOF, Ω, Φ, kernels, error, one x–y plane.
    assert_eq!(figure.panels.len(), 7);
    let svg_path = dir.path().join("trace.svg");
    save(&figure, &svg_path).unwrap();
    check_svg(&std::fs::read_to_string(&svg_path).unwrap(), &figure);
    let png_path = dir.path().join("trace.png");
    save(&figure, &png_path).unwrap();
    let bytes = std::fs::read(&png_path).unwrap();
    assert_eq!(png_size(&bytes), figure.size());
    // Every panel has drawn something other than white.
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![
        0;
        reader
            .output_buffer_size()
            .expect("the image fits in memory")
    ];
    let info = reader.next_frame(&mut rgb).unwrap();
    let (w, pw, ph) = (
        info.width as usize,
        figure.panel_size.0 as usize,
        figure.panel_size.1 as usize,
    );
    for (i, p) in figure.panels.iter().enumerate() {
        let (col, row) = (i % figure.columns, i / figure.columns);
        let (x0, y0) = (
            col * pw,
            rhythm_plot::figure::TITLE_HEIGHT as usize + row * ph,
        );
        let ink = (y0 + 40..y0 + ph - 40)
            .flat_map(|y| (x0 + 70..x0 + pw - 20).map(move |x| (y * w + x) * 3))
            .filter(|&o| rgb[o..o + 3] != [255, 255, 255])
            .count();
        assert!(ink > 500, "panel `{}` has {ink} inked pixels", p.title);
    }
}

#[test]
fn a_replay_trace_has_no_error_panel() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("replay.csv");
    let mut w =
        TraceWriter::create(&csv, &["t", "omega", "phase", "x_y"].map(String::from)).unwrap();
    for k in 0..300 {
        let t = k as f64 * 0.01;
        w.row(&[t, TAU, (TAU * t) % TAU, (TAU * t).sin()]).unwrap();
    }
    w.commit().unwrap();
    let trace = Trace::read(&csv).unwrap();
    assert_eq!(trace.kind, TraceKind::Replay);
    let figure = overview::figure(&trace, &Options::default());
    assert!(figure.panels.iter().all(|p| !p.title.contains("error")));
    let svg = String::from_utf8(render(&figure, Format::Svg).unwrap()).unwrap();
    check_svg(&svg, &figure);
}

/// Writes a recording with the daemon's topics and message layout (one message per tick on
/// each topic, the tick as the sequence number), learning as it goes; replay from tick 600.
/// With `names`, the learner messages name the DOF as the daemon's do.
fn record(path: &Path, compression: Option<mcap::Compression>, names: bool) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut writer = mcap::WriteOptions::new()
        .compression(compression)
        .profile("")
        .create(file)
        .unwrap();
    let mut channel = BTreeMap::new();
    for topic in ["/rhythm/input", "/rhythm/learner", "/rhythm/loop"] {
        let schema = writer.add_schema(topic, "jsonschema", b"{}").unwrap();
        channel.insert(
            topic,
            writer
                .add_channel(schema, topic, "json", &BTreeMap::new())
                .unwrap(),
        );
    }
    let mut params = LearnerParams::default();
    params.clock.mode = rhythm_learner::params::ClockMode::PerDof;
    let mut learner = Learner::new(&params, 2).unwrap();
    for k in 0..900u32 {
        let t = f64::from(k) * 0.01;
        let demo = [(TAU * t).sin(), (TAU * t).cos()];
        let replay = k >= 600;
        if k == 600 {
            learner.set_mode(rhythm_learner::LearnerMode::Replay);
        }
        learner.step((!replay).then_some(&demo[..])).unwrap();
        // In replay the daemon's input message repeats the last sample, still marked present:
        // the mode says that nothing was learned from it.
        let presence = if k < 300 { "interpolated" } else { "held" };
        let input = serde_json::json!({"demo": demo, "presence": presence, "age_ms": 1.0});
        let mut state = serde_json::json!({
            "mode": if replay { "replay" } else { "learn" },
            "omega": [learner.omega(0), learner.omega(1)], "phase": [learner.phase(0), learner.phase(1)],
            "locked": [learner.locked(0), learner.locked(1)],
            "y": [learner.y(0), learner.y(1)], "ydot": [0.0, 0.0], "measured": [null, null],
        });
        if names {
            state["dof"] = serde_json::json!(["wrist_x", "wrist_y"]);
        }
        let time = 1_700_000_000_000_000_000 + u64::from(k) * 10_000_000;
        for (topic, message) in [
            ("/rhythm/input", input),
            ("/rhythm/learner", state),
            ("/rhythm/loop", serde_json::json!({"missed": 0})),
        ] {
            let header = mcap::records::MessageHeader {
                channel_id: channel[topic],
                sequence: k,
                log_time: time,
                publish_time: time,
            };
            writer
                .write_to_known_channel(&header, message.to_string().as_bytes())
                .unwrap();
        }
    }
    writer.finish().unwrap();
}

#[test]
fn a_recording_reads_with_its_modes_and_gaps_and_draws() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    record(&path, None, false);
    let trace = Trace::read(&path).unwrap();
    assert_eq!(trace.kind, TraceKind::Recording);
    assert_eq!(trace.dofs[1].name, "dof1", "unnamed DOF are numbered");
    assert_eq!(
        (trace.dofs.len(), trace.clocks.len(), trace.t.len()),
        (2, 2, 900)
    );
    assert!((trace.duration() - 8.99).abs() < 1e-9);
    assert_eq!(trace.dofs[1].clock, 1);
    let demo = trace.dofs[0].demo.as_ref().unwrap();
    assert!(demo[..600].iter().all(|v| v.is_finite()) && demo[600..].iter().all(|v| v.is_nan()));
    assert!(
        trace.dofs[0].measured.is_none(),
        "null measurements are absent"
    );
    let modes: Vec<&str> = trace.modes.iter().map(|m| m.mode.as_str()).collect();
    assert_eq!(modes, ["learn", "replay"]);
    assert!((trace.modes[1].from - 6.0).abs() < 1e-9);
    let figure = overview::figure(&trace, &Options::default());
    assert!(figure.panels[0].bands.iter().any(|b| b.label == "replay"));
    let svg = String::from_utf8(render(&figure, Format::Svg).unwrap()).unwrap();
    check_svg(&svg, &figure);
}

#[test]
fn compressed_recordings_read_the_same_and_label_panels_with_the_dof_names() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.mcap");
    record(&plain, None, true);
    let reference = Trace::read(&plain).unwrap();
    for compression in [mcap::Compression::Zstd, mcap::Compression::Lz4] {
        let path = dir.path().join(format!("{compression:?}.mcap"));
        record(&path, Some(compression), true);
        assert!(std::fs::metadata(&path).unwrap().len() < std::fs::metadata(&plain).unwrap().len());
        let trace = Trace::read(&path).unwrap();
        assert_eq!(trace.t, reference.t);
        assert_eq!(trace.dofs[0].y, reference.dofs[0].y);
        let names: Vec<&str> = trace.dofs.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["wrist_x", "wrist_y"]);
        let figure = overview::figure(&trace, &Options::default());
        assert!(
            figure
                .panels
                .iter()
                .any(|p| p.title.starts_with("wrist_y:")),
            "{:?}",
            figure.panels.iter().map(|p| &p.title).collect::<Vec<_>>()
        );
    }
}

#[test]
fn wrong_inputs_and_outputs_are_refused_with_their_file() {
    let dir = tempfile::tempdir().unwrap();
    let half = dir.path().join("half.csv");
    std::fs::write(&half, "t,omega,x_y\n0,1,2\n0.01,2,3\n").unwrap();
    let err = Trace::read(&half).unwrap_err();
    assert!(
        matches!(err, PlotError::NotATrace { .. }) && err.to_string().contains("half.csv"),
        "{err}"
    );
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"\x89MCAP0\r\n not really").unwrap();
    assert!(matches!(Trace::read(&junk), Err(PlotError::Mcap { .. })));
    let err = Trace::read(&dir.path().join("absent.csv")).unwrap_err();
    assert!(matches!(err, PlotError::Read { .. }));
    let figure = Figure::new("x").panel(rhythm_plot::figure::Panel::new("p"));
    let err = save(&figure, &dir.path().join("out.jpg")).unwrap_err();
    assert!(matches!(err, PlotError::UnknownFormat { .. }), "{err}");
    assert!(!dir.path().join("out.jpg").exists());
}
