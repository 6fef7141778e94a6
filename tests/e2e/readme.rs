//! The README's sample of `rhythm demo`'s output against a real run: line by line the same
//! shape, numbers masked.

use crate::support::{repo, rhythm};

/// `line` with every number replaced by `#` and runs of spaces by one (and the loop's
/// scheduling, which depends on the machine's permissions, as one word).
fn shape(line: &str) -> String {
    let line = line.replace("normal scheduling", "SCHED_FIFO");
    let mut out = String::new();
    let mut chars = line.trim().chars().peekable();
    while let Some(c) = chars.next() {
        let signed = (c == '-' || c == '+') && chars.peek().is_some_and(char::is_ascii_digit);
        if c.is_ascii_digit() || signed {
            while chars
                .peek()
                .is_some_and(|d| d.is_ascii_digit() || *d == '.')
            {
                chars.next();
            }
            out.push('#');
        } else if c == ' ' {
            while chars.peek() == Some(&' ') {
                chars.next();
            }
            out.push(' ');
        } else {
            out.push(c);
        }
    }
    out
}

/// The text block after "## What the demo prints" in the README.
fn readme_sample() -> Vec<String> {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let section = &readme[readme.find("## What the demo prints").expect("the section")..];
    let start = section.find("```text\n").expect("a text block") + "```text\n".len();
    let block = &section[start..];
    block[..block.find("```").unwrap()]
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(shape)
        .collect()
}

#[test]
fn the_readme_sample_has_the_shape_of_a_real_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = rhythm(dir.path(), &["demo"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run: Vec<String> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("learning:"))
        .filter(|l| !l.trim().is_empty())
        .map(shape)
        .collect();
    let mut sample = readme_sample();
    // A phase the recording had too few ticks of (a loaded machine) is printed as its name and
    // command and "(too little data)", and the summary of the modulations is then left out.
    const SHORT: &str = "(too little data)";
    if run.iter().any(|l| l.ends_with(SHORT)) {
        sample.retain(|l| !l.starts_with('→'));
    }
    for (k, (want, got)) in sample.iter().zip(&run).enumerate() {
        let same = match got.strip_suffix(SHORT) {
            Some(head) => want.starts_with(head),
            None => want == got,
        };
        assert!(
            same,
            "README sample line {} differs from the run:\n  README: {want}\n  run:    {got}\n{stdout}",
            k + 1
        );
    }
    assert_eq!(sample.len(), run.len(), "line count:\n{stdout}");
}

#[test]
fn numbers_are_masked_and_words_kept() {
    assert_eq!(
        shape("  Ω ×2     set omega=12.636   2.012 Hz  -0.4,   9.2 mm"),
        "Ω ×# set omega=# # Hz #, # mm"
    );
}
