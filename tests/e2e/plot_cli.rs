//! `rhythm plot` on what `rhythm learn`, `rhythm replay` and the daemon's recorder write, and
//! `rhythm repro`: the pictures are written, of the size reported, and well-formed.

use crate::support::{learn_bundled_example, ok, repo, rhythm};
use std::fs;
use std::path::Path;

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The `W × H px` that `rhythm plot` reports.
fn reported_size(stdout: &str) -> (u32, u32) {
    let at = stdout.find(" px").expect("a size in px");
    let before = &stdout[..at];
    let open = before.rfind('(').unwrap();
    let (w, h) = before[open + 1..].split_once(" × ").unwrap();
    (w.parse().unwrap(), h.parse().unwrap())
}

/// The texts of a well-formed SVG of the given size.
fn svg_texts(path: &Path, size: (u32, u32)) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some(size.0.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(size.1.to_string().as_str()));
    assert!(
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline") || n.has_tag_name("path"))
            .count()
            > 10
    );
    rhythm_testkit::svg::texts(&doc)
}

#[test]
fn a_learned_trace_and_its_replay_plot_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    learn_bundled_example(dir.path(), "learn.csv");
    let stdout = ok(&rhythm(
        dir.path(),
        &["plot", "learn.csv", "--out", "learn.svg"],
    ));
    let size = reported_size(&stdout);
    let texts = svg_texts(&dir.path().join("learn.svg"), size);
    for title in [
        "x: demonstration and learned output",
        "y: demonstration and learned output",
        "Ω: fundamental frequency",
        "Φ: phase",
    ] {
        assert!(texts.iter().any(|t| t == title), "`{title}` in {texts:?}");
    }
    assert!(texts.iter().any(|t| t.starts_with("kernel activations")));
    assert!(texts.iter().any(|t| t.starts_with("x – y plane")));
    let stdout = ok(&rhythm(
        dir.path(),
        &["plot", "learn.csv", "--out", "learn.png", "--tail", "3"],
    ));
    assert_eq!(
        png_size(&fs::read(dir.path().join("learn.png")).unwrap()),
        reported_size(&stdout)
    );
    ok(&rhythm(
        dir.path(),
        &[
            "replay",
            "p.json",
            "--seconds",
            "4",
            "--trace",
            "replay.csv",
        ],
    ));
    let stdout = ok(&rhythm(
        dir.path(),
        &["plot", "replay.csv", "--out", "replay.png"],
    ));
    assert!(stdout.contains("400 ticks"), "{stdout}");
    assert_eq!(
        png_size(&fs::read(dir.path().join("replay.png")).unwrap()),
        reported_size(&stdout)
    );
}

#[test]
fn a_daemon_recording_plots() {
    use rhythm_daemon::TickRecord;
    use rhythm_daemon::input::Presence;
    use rhythm_learner::{Learner, LearnerParams};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    // The recorder itself, fed the ticks of a real learner on a 2-D movement.
    let (tx, rx) = crossbeam_channel::bounded(64);
    let writer = {
        let path = path.clone();
        std::thread::spawn(move || {
            let channels = rhythm_daemon::channels::Channels::new(
                vec!["hand_x".into(), "hand_y".into()],
                rhythm_robot::RobotModel::hoap2(),
            );
            let sinks = rhythm_daemon::record::Sinks {
                file: Some((path, rhythm_daemon::config::Compression::Zstd)),
                live: None,
            };
            rhythm_daemon::record::record(&channels, sinks, rx, 0, 1_700_000_000_000_000_000)
        })
    };
    let mut learner = Learner::new(&LearnerParams::default(), 2).unwrap();
    for k in 0..1000u64 {
        let t = k as f64 * 0.01;
        let demo = [
            (std::f64::consts::TAU * t).sin(),
            (2.0 * std::f64::consts::TAU * t).sin(),
        ];
        learner.step(Some(&demo)).unwrap();
        let mut r = TickRecord {
            time_ns: k * 10_000_000,
            n_dof: 2,
            n_clocks: learner.n_clocks() as u8,
            presence: Presence::Interpolated,
            ..TickRecord::default()
        };
        r.demo[..2].copy_from_slice(&demo);
        for c in 0..learner.n_clocks() {
            r.omega[c] = learner.omega(c);
            r.phase[c] = learner.phase(c);
            r.locked |= u8::from(learner.locked(c)) << c;
        }
        for d in 0..2 {
            r.y[d] = learner.y(d);
            r.ydot[d] = learner.velocity(d);
        }
        tx.send(r).unwrap();
    }
    drop(tx);
    assert_eq!(writer.join().unwrap().unwrap(), 1000);
    let stdout = ok(&rhythm(
        dir.path(),
        &["plot", "run.mcap", "--out", "run.svg"],
    ));
    assert!(
        stdout.contains("2 DOF") && stdout.contains("1000 ticks"),
        "{stdout}"
    );
    let texts = svg_texts(&dir.path().join("run.svg"), reported_size(&stdout));
    assert!(
        texts
            .iter()
            .any(|t| t == "hand_x: demonstration and learned output"),
        "{texts:?}"
    );
    assert!(texts.iter().any(|t| t.starts_with("hand_x – hand_y plane")));
}

#[test]
fn plot_refuses_other_formats_and_files_that_are_not_traces() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("half.csv"),
        "t,omega,x_y\n0,1,2\n0.01,2,3\n",
    )
    .unwrap();
    let out = rhythm(dir.path(), &["plot", "half.csv", "--out", "x.jpg"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains(".svg or .png"));
    let out = rhythm(dir.path(), &["plot", "half.csv", "--out", "x.svg"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("half.csv") && err.contains("not a rhythm trace"),
        "{err}"
    );
    assert!(!dir.path().join("x.svg").exists() && !dir.path().join("x.jpg").exists());
}

#[test]
fn plot_draws_a_raw_demonstration_before_it_is_learned() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = ok(&rhythm(
        dir.path(),
        &[
            "plot",
            &repo()
                .join("config/examples/figure8.csv")
                .display()
                .to_string(),
            "--out",
            "demo.svg",
        ],
    ));
    assert!(
        stdout.contains("demonstration") && stdout.contains("2 DOF"),
        "{stdout}"
    );
    let texts = svg_texts(&dir.path().join("demo.svg"), reported_size(&stdout));
    assert!(texts.iter().any(|t| t == "x: demonstration"), "{texts:?}");
    assert!(
        texts.iter().any(|t| t.starts_with("x – y plane")),
        "{texts:?}"
    );
}

#[test]
fn plot_refuses_to_draw_over_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("trace.png");
    fs::write(&input, "t,x\n0,1\n0.01,2\n").unwrap();
    let out = rhythm(dir.path(), &["plot", "trace.png", "--out", "./trace.png"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("refusing to overwrite an input"), "{err}");
    assert_eq!(fs::read_to_string(&input).unwrap(), "t,x\n0,1\n0.01,2\n");
}

#[test]
fn repro_writes_the_figure_and_prints_the_claims() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = ok(&rhythm(dir.path(), &["repro", "fig4", "--out-dir", "figs"]));
    assert!(stdout.starts_with("fig4: Fig. 4:"), "{stdout}");
    assert!(stdout.contains("picture: figs/fig4.png"));
    // The five components, each judged.
    assert_eq!(
        stdout.matches("  [yes] ").count() + stdout.matches("  [ NO] ").count(),
        5,
        "{stdout}"
    );
    let (w, h) = png_size(&fs::read(dir.path().join("figs/fig4.png")).unwrap());
    assert!(w >= 500 && h >= 300, "{w} × {h}");
    let stdout = ok(&rhythm(
        dir.path(),
        &[
            "repro",
            "fig11",
            "--out-dir",
            "figs",
            "--format",
            "svg",
            "--markdown",
        ],
    ));
    assert!(
        stdout.contains("| quantity | paper | measured | agrees |"),
        "{stdout}"
    );
    let svg = fs::read_to_string(dir.path().join("figs/fig11.svg")).unwrap();
    roxmltree::Document::parse(&svg).expect("well-formed SVG");
    let out = rhythm(dir.path(), &["repro", "fig5", "--out-dir", "figs"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fig3, fig4, fig6"));
}
