//! The hex examples in docs/PROTOCOL.md are exactly what the encoder produces, and decode.
//!
//! On a mismatch the test prints every example as it should read, ready to paste into the doc.

use std::fmt::Write as _;

use rhythm_wire::{ControlKey, Datagram};

use crate::fixtures;

const DOC: &str = include_str!("../../../../docs/PROTOCOL.md");

fn examples() -> Vec<(&'static str, Datagram, Option<ControlKey>)> {
    vec![
        ("InputSample", fixtures::input_sample().into(), None),
        ("JointTargets", fixtures::joint_targets().into(), None),
        ("JointState", fixtures::joint_state().into(), None),
        ("Control SetMode", fixtures::control_set_mode().into(), None),
        ("Control Save", fixtures::control_save().into(), None),
        (
            "Control Modulate signed",
            fixtures::control_modulate().into(),
            Some(fixtures::key()),
        ),
        ("Reply", fixtures::reply().into(), None),
    ]
}

/// `hexdump`-style lines: offset, 16 bytes, `*` for repeats of the line above, and the length.
fn hex_lines(bytes: &[u8]) -> String {
    let mut out = String::new();
    let mut previous: Option<&[u8]> = None;
    let mut starred = false;
    for (i, line) in bytes.chunks(16).enumerate() {
        if previous == Some(line) && line.len() == 16 {
            if !starred {
                out.push_str("*\n");
                starred = true;
            }
            continue;
        }
        starred = false;
        previous = Some(line);
        write!(out, "{:04x} ", i * 16).unwrap();
        for b in line {
            write!(out, " {b:02x}").unwrap();
        }
        out.push('\n');
    }
    writeln!(out, "{:04x}", bytes.len()).unwrap();
    out
}

/// Reads `hex_lines` output back.
fn parse_hex_lines(text: &str) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut last_line: Vec<u8> = Vec::new();
    let mut repeat = false;
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if line == "*" {
            repeat = true;
            continue;
        }
        let mut tokens = line.split_whitespace();
        let offset = tokens.next().ok_or("empty line")?;
        let offset = usize::from_str_radix(offset, 16).map_err(|e| format!("{line}: {e}"))?;
        if repeat {
            while bytes.len() < offset {
                bytes.extend_from_slice(&last_line);
            }
            repeat = false;
        }
        if bytes.len() != offset {
            return Err(format!(
                "line {line:?}: offset {offset:#x}, expected {:#x}",
                bytes.len()
            ));
        }
        last_line = tokens
            .map(|t| u8::from_str_radix(t, 16).map_err(|e| format!("{line}: {e}")))
            .collect::<Result<_, _>>()?;
        bytes.extend_from_slice(&last_line);
    }
    Ok(bytes)
}

/// The text of the fenced block after `<!-- example: NAME -->`.
fn doc_block(name: &str) -> Option<&'static str> {
    let marker = format!("<!-- example: {name} -->");
    let after = &DOC[DOC.find(&marker)? + marker.len()..];
    let body = &after[after.find("```")?..];
    let body = &body[body.find('\n')? + 1..];
    Some(&body[..body.find("```")?])
}

#[test]
fn hex_lines_round_trip() {
    let bytes: Vec<u8> = (0..40u8).chain([0; 64]).chain([7; 5]).collect();
    assert_eq!(parse_hex_lines(&hex_lines(&bytes)), Ok(bytes));
}

#[test]
fn doc_examples_are_what_the_encoder_produces() {
    let mut expected = String::new();
    let mut wrong = Vec::new();
    for (name, datagram, key) in examples() {
        let bytes = fixtures::encode(&datagram, key.as_ref());
        let lines = hex_lines(&bytes);
        writeln!(expected, "<!-- example: {name} -->\n```text\n{lines}```\n").unwrap();
        match doc_block(name).map(parse_hex_lines) {
            Some(Ok(doc)) if doc == bytes => {
                assert_eq!(Datagram::decode(&doc, key.as_ref()), Ok(datagram), "{name}");
            }
            Some(Ok(_)) => wrong.push(format!("{name}: bytes differ")),
            Some(Err(e)) => wrong.push(format!("{name}: {e}")),
            None => wrong.push(format!("{name}: no example block")),
        }
    }
    assert!(
        wrong.is_empty(),
        "docs/PROTOCOL.md is out of date ({}); the examples should read:\n\n{expected}",
        wrong.join("; ")
    );
}
