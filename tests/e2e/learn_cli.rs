//! `rhythm learn` and `rhythm replay` on files: outputs, continuity, and refusal of bad input.

use crate::support::{files, learn, learn_bundled_example, ok, rhythm};
use std::fs;

fn sine_csv(seconds: f64, rate: f64) -> String {
    let mut s = String::from("t,x,y\n");
    let n = (seconds * rate) as usize;
    for k in 0..n {
        let t = k as f64 / rate;
        s.push_str(&format!(
            "{t},{},{}\n",
            (std::f64::consts::TAU * t).sin(),
            0.5 * (std::f64::consts::TAU * t).cos()
        ));
    }
    s
}

#[test]
fn learn_writes_a_trace_and_a_primitive_that_replay_continues() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("demo.csv"), sine_csv(15.0, 250.0)).unwrap();
    ok(&learn(
        dir.path(),
        &["demo.csv", "--primitive", "p.json", "--trace", "learn.csv"],
    ));
    let trace = fs::read_to_string(dir.path().join("learn.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert_eq!(
        header,
        // One common clock for both DOF (the default), so one Ω and Φ column; then the
        // outliers set aside so far, per DOF.
        "t,omega,phase,locked,x_demo,x_y,y_demo,y_y,x_outliers,y_outliers"
    );
    // One row per tick: 15 s at 0.01 s.
    assert_eq!(trace.lines().count() - 1, 1500);
    let p: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.path().join("p.json")).unwrap()).unwrap();
    assert_eq!(p["format"], "rhythm-primitive");
    let omega = p["clocks"][0]["omega"].as_f64().unwrap();
    assert!(
        (omega - std::f64::consts::TAU).abs() < 0.02 * std::f64::consts::TAU,
        "Ω = {omega}"
    );
    let y_end = p["dofs"][0]["y"].as_f64().unwrap();

    ok(&rhythm(
        dir.path(),
        &[
            "replay",
            "p.json",
            "--seconds",
            "2",
            "--trace",
            "replay.csv",
            "--set",
            "replay.r.y=2",
        ],
    ));
    let replay = fs::read_to_string(dir.path().join("replay.csv")).unwrap();
    let mut lines = replay.lines();
    assert_eq!(lines.next().unwrap(), "t,omega,phase,x_y,y_y");
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(first[3], y_end, "replay starts where learning ended");
    assert_eq!(replay.lines().count() - 1, 200);
}

#[test]
fn bad_input_exits_with_one_located_message_and_leaves_no_file() {
    let cases: [(&str, &str); 7] = [
        ("t,x\n0,1\n0,2\n", "demo.csv: every row has the time stamp"),
        ("t,x\n0,1\n0.1,abc\n", "demo.csv:3:2:"),
        ("t,x\n0,1\n0.1,nan\n", "demo.csv:3:2:"),
        ("t,x\n0,1\n0.1,1e999\n", "demo.csv:3:2:"),
        ("t,x\n0,1\n-1,2\n", "demo.csv:3:1:"),
        ("t,x\n0,1\n", "demo.csv:"),
        ("t,x\n0,1\n0.1\n", "demo.csv:3:"),
    ];
    for (text, location) in cases {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("demo.csv"), text).unwrap();
        let out = learn(
            dir.path(),
            &["demo.csv", "--primitive", "p.json", "--trace", "t.csv"],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{text:?} was accepted");
        assert!(stderr.contains(location), "{text:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one message: {stderr}");
        assert_eq!(
            files(dir.path()),
            vec!["demo.csv".to_string()],
            "{text:?} left files behind"
        );
    }
}

#[test]
fn a_config_typo_is_refused_by_name_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("demo.csv"), sine_csv(2.0, 100.0)).unwrap();
    fs::write(dir.path().join("c.toml"), "[learner.output]\nlamda = 0.9\n").unwrap();
    for typo in [["--config", "c.toml"], ["--set", "learner.outpt.n=3"]] {
        let mut args = vec!["demo.csv", "--primitive", "p.json", "--trace", "t.csv"];
        args.extend(typo);
        let out = learn(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains("lamda") || stderr.contains("outpt"),
            "{stderr}"
        );
        assert_eq!(
            files(dir.path()),
            vec!["c.toml".to_string(), "demo.csv".to_string()]
        );
    }
}

#[test]
fn replay_refuses_a_file_that_is_not_a_primitive() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "{\"format\": \"rhythm-primitive\", \"version\": 2}",
            "version 2",
        ),
        (
            "{\"format\": \"rhythm-primitive\", \"version\": 1, \"params\": {}, \"clocks\": [], \"dofs\": []}",
            "clocks",
        ),
        ("[1, 2", "p.json:1:"),
    ];
    for (text, want) in cases {
        fs::write(dir.path().join("p.json"), text).unwrap();
        let out = rhythm(
            dir.path(),
            &["replay", "p.json", "--seconds", "1", "--trace", "r.csv"],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(want) && stderr.contains("p.json"),
            "{stderr}"
        );
        assert!(!dir.path().join("r.csv").exists());
    }
}

#[test]
fn the_bundled_example_learns() {
    let dir = tempfile::tempdir().unwrap();
    learn_bundled_example(dir.path(), "t.csv");
}

/// A 2-DOF demonstration CSV, 20 s at 100 Hz, of `f(t) = [x, y]`.
fn demo_csv(f: impl Fn(f64) -> [f64; 2]) -> String {
    let mut s = String::from("t,x,y\n");
    for k in 0..2000 {
        let t = k as f64 * 0.01;
        let [x, y] = f(t);
        s.push_str(&format!("{t},{x},{y}\n"));
    }
    s
}

/// A 2-DOF movement as a function of time.
type Movement = Box<dyn Fn(f64) -> [f64; 2]>;

#[test]
fn recognize_ranks_the_same_shape_first_whatever_its_phase_baseline_and_speed() {
    use std::f64::consts::TAU;
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("library");
    fs::create_dir(&lib).unwrap();
    let shapes: [(&str, Movement); 4] = [
        ("circle", Box::new(|t| [(TAU * t).sin(), (TAU * t).cos()])),
        (
            "figure8",
            Box::new(|t| [(TAU * t).sin(), 0.5 * (2.0 * TAU * t).sin()]),
        ),
        (
            "line",
            Box::new(|t| [(TAU * t).sin(), 0.5 * (TAU * t).sin()]),
        ),
        // The query: a circle at 0.7 Hz, started at another phase, 30 units off to the side.
        (
            "query",
            Box::new(|t| {
                [
                    30.0 + (0.7 * TAU * t + 2.0).sin(),
                    (0.7 * TAU * t + 2.0).cos(),
                ]
            }),
        ),
    ];
    for (name, f) in &shapes {
        fs::write(dir.path().join(format!("{name}.csv")), demo_csv(f)).unwrap();
        let target = if *name == "query" {
            dir.path().join("query.json")
        } else {
            lib.join(format!("{name}.json"))
        };
        let csv = format!("{name}.csv");
        let trace = format!("{name}_trace.csv");
        ok(&learn(
            dir.path(),
            &[
                &csv,
                "--primitive",
                target.to_str().unwrap(),
                "--trace",
                &trace,
            ],
        ));
    }
    // Something in the library that is not a primitive is named on stderr and skipped.
    fs::write(lib.join("notes.json"), "{\"hello\": 1}").unwrap();
    let out = rhythm(
        dir.path(),
        &["recognize", "query.json", "library", "--json"],
    );
    let stdout = ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("notes.json"), "{stderr}");
    let ranked: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(ranked.len(), 3, "{ranked:?}");
    assert_eq!(ranked[0]["name"], "circle", "{ranked:?}");
    let best = ranked[0]["similarity"].as_f64().unwrap();
    let second = ranked[1]["similarity"].as_f64().unwrap();
    assert!(best > 0.9 && best - second > 0.2, "{ranked:?}");
    // A query that is not a primitive is an error that names it.
    let out = rhythm(dir.path(), &["recognize", "library/notes.json", "library"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("notes.json"));
}

#[test]
fn no_output_may_be_an_input_or_another_output_by_any_spelling() {
    let dir = tempfile::tempdir().unwrap();
    let recording = sine_csv(3.0, 100.0);
    fs::write(dir.path().join("c.csv"), &recording).unwrap();
    fs::create_dir(dir.path().join("sub")).unwrap();
    let cases: [(&[&str], &str); 4] = [
        (
            &["c.csv", "--primitive", "p.json", "--trace", "c.csv"],
            "--trace c.csv is the same file as the demonstration c.csv",
        ),
        (
            &["c.csv", "--primitive", "sub/../c.csv", "--trace", "t.csv"],
            "refusing to overwrite an input",
        ),
        (
            &[
                "./c.csv",
                "--primitive",
                "p.json",
                "--trace",
                "sub/../p.json",
            ],
            "two outputs cannot share a file",
        ),
        (
            &[
                "c.csv",
                "--primitive",
                "p.json",
                "--trace",
                "t.csv",
                "--config",
                "t.csv",
            ],
            "refusing to overwrite an input",
        ),
    ];
    for (args, want) in cases {
        let out = learn(dir.path(), args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(want),
            "{args:?}: {stderr}"
        );
        assert_eq!(
            fs::read_to_string(dir.path().join("c.csv")).unwrap(),
            recording
        );
        assert_eq!(files(dir.path()), ["c.csv", "sub"], "{args:?}");
    }
    let out = rhythm(
        dir.path(),
        &["replay", "c.csv", "--seconds", "1", "--trace", "./c.csv"],
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("refusing to overwrite an input"));
    assert_eq!(
        fs::read_to_string(dir.path().join("c.csv")).unwrap(),
        recording
    );
}

#[test]
fn huge_values_never_give_a_primitive_that_replay_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("t,x\n");
    for k in 0..500 {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t},{:e}\n",
            1e300 * (std::f64::consts::TAU * t).sin()
        ));
    }
    fs::write(dir.path().join("big.csv"), text).unwrap();
    let out = learn(
        dir.path(),
        &["big.csv", "--primitive", "p.json", "--trace", "t.csv"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // Whatever was written must load back.
        ok(&rhythm(
            dir.path(),
            &["replay", "p.json", "--seconds", "1", "--trace", "r.csv"],
        ));
    } else {
        assert!(stderr.contains("p.json"), "{stderr}");
        assert_eq!(files(dir.path()), ["big.csv"], "{stderr}");
    }
}

#[test]
fn a_huge_bad_value_is_quoted_in_a_few_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let huge = "1".repeat(50_000_000) + "x";
    fs::write(dir.path().join("d.csv"), format!("t,x\n0,1\n0.01,{huge}\n")).unwrap();
    let out = learn(
        dir.path(),
        &["d.csv", "--primitive", "p.json", "--trace", "t.csv"],
    );
    assert!(!out.status.success());
    assert!(
        out.stderr.len() < 400,
        "{} bytes on stderr",
        out.stderr.len()
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("d.csv:3:2:"));
}

#[test]
fn a_spreadsheet_export_with_a_byte_order_mark_and_bursty_stamps_learns() {
    let dir = tempfile::tempdir().unwrap();
    // A third of the rows repeat the previous row's time stamp, as a logger writing in bursts.
    let mut text = String::from("\u{feff}t,x\r\n");
    for k in 0..1500usize {
        let stamp = if k % 3 == 1 { k - 1 } else { k } as f64 * 0.01;
        let x = (std::f64::consts::TAU * k as f64 * 0.01).sin();
        text.push_str(&format!("{stamp},{x}\r\n"));
    }
    fs::write(dir.path().join("export.csv"), text).unwrap();
    let out = learn(
        dir.path(),
        &["export.csv", "--primitive", "p.json", "--trace", "t.csv"],
    );
    let stdout = ok(&out);
    assert!(
        stdout.contains("500 of 1500 rows repeated the previous time stamp"),
        "{stdout}"
    );
    assert_eq!(files(dir.path()), ["export.csv", "p.json", "t.csv"]);
}

#[test]
#[cfg(target_os = "linux")]
fn an_unwritable_output_names_the_path_asked_for_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("demo.csv"), sine_csv(2.0, 100.0)).unwrap();
    let out = learn(
        dir.path(),
        &[
            "demo.csv",
            "--primitive",
            "/proc/p.json",
            "--trace",
            "t.csv",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("/proc/p.json") && !stderr.contains(".tmp"),
        "{stderr}"
    );
    assert_eq!(files(dir.path()), ["demo.csv"], "{stderr}");
}

#[test]
fn the_shipped_example_and_configuration_are_found_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = learn(
        dir.path(),
        &[
            "config/examples/figure8.csv",
            "--primitive",
            "p.json",
            "--trace",
            "t.csv",
            "--config",
            "config/rhythm.toml",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for file in ["config/examples/figure8.csv", "config/rhythm.toml"] {
        assert!(
            stderr.contains(&format!("{file} is not in"))
                && stderr.contains("built into the binary"),
            "{stderr}"
        );
    }
    assert_eq!(files(dir.path()), ["p.json", "t.csv"]);
}

#[test]
fn daemon_sim_demo_and_soak_refuse_to_write_over_their_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::create_dir(d.join("run")).unwrap();
    // An empty configuration is the defaults; each command would write where it was read from.
    for (config, args) in [
        ("c.toml", vec!["daemon", "--record", "./c.toml"]),
        ("model.toml", vec!["sim", "--report", "run/../model.toml"]),
        ("run/report.json", vec!["demo", "--out", "run"]),
        (
            "run/rhythm.toml",
            vec!["soak", "--duration", "10s", "--out", "run"],
        ),
    ] {
        fs::write(d.join(config), "").unwrap();
        let mut all = args.clone();
        all.extend_from_slice(&["--config", config]);
        let out = rhythm(d, &all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{all:?} ran");
        assert!(
            stderr.contains("refusing to overwrite an input"),
            "{all:?}: {stderr}"
        );
        assert_eq!(fs::read_to_string(d.join(config)).unwrap(), "", "{all:?}");
        fs::remove_file(d.join(config)).unwrap();
    }
    assert_eq!(files(d), ["run"]);
    assert!(files(&d.join("run")).is_empty());
}
