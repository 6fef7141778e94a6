//! What a reproduction produces: the picture, and the measured numbers beside the paper's
//! claims, as a plain-text table for the terminal or a Markdown table for the documentation.

use rhythm_plot::Figure;
use std::fmt::Write as _;

/// One measured quantity beside what the paper says about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// What is measured, with the criterion of agreement where there is one.
    pub quantity: String,
    /// What the paper says (its words or numbers).
    pub paper: String,
    /// What was measured, with units.
    pub measured: String,
    /// Whether the measurement meets the stated criterion; None where the paper gives no
    /// criterion to meet (a number reported for comparison only).
    pub agrees: Option<bool>,
}

impl Claim {
    /// A measured quantity judged against a criterion.
    pub fn judged(
        quantity: impl Into<String>,
        paper: impl Into<String>,
        measured: impl Into<String>,
        agrees: bool,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            paper: paper.into(),
            measured: measured.into(),
            agrees: Some(agrees),
        }
    }

    /// A measured quantity reported for comparison only.
    pub fn reported(
        quantity: impl Into<String>,
        paper: impl Into<String>,
        measured: impl Into<String>,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            paper: paper.into(),
            measured: measured.into(),
            agrees: None,
        }
    }

    fn verdict(&self) -> &'static str {
        match self.agrees {
            Some(true) => "yes",
            Some(false) => "NO",
            None => "–",
        }
    }
}

/// A regenerated figure.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// Its id on the command line, `fig3` ...
    pub id: &'static str,
    /// One line: what the figure shows and with which system.
    pub title: String,
    /// The picture.
    pub figure: Figure,
    /// The measured numbers beside the paper's claims.
    pub claims: Vec<Claim>,
}

impl Reproduction {
    /// Claims judged and not met.
    pub fn disagreements(&self) -> usize {
        self.claims
            .iter()
            .filter(|c| c.agrees == Some(false))
            .count()
    }

    /// The claims for a terminal: one line per measurement with its verdict, and the paper's
    /// words below it (once for consecutive claims that share them).
    pub fn table(&self) -> String {
        let mut out = String::new();
        let mut last_paper = None;
        for c in &self.claims {
            let _ = writeln!(out, "  [{:>3}] {}: {}", c.verdict(), c.quantity, c.measured);
            if last_paper != Some(&c.paper) {
                let _ = writeln!(out, "        paper: {}", c.paper);
                last_paper = Some(&c.paper);
            }
        }
        out
    }

    /// The claims as a Markdown table.
    pub fn markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|");
        let mut out = String::from("| quantity | paper | measured | agrees |\n|---|---|---|---|\n");
        for c in &self.claims {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} |",
                cell(&c.quantity),
                cell(&c.paper),
                cell(&c.measured),
                c.verdict()
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_list_every_claim_and_escape() {
        let r = Reproduction {
            id: "figX",
            title: "t".into(),
            figure: Figure::new("t"),
            claims: vec![
                Claim::judged("Ω", "2π", "6.28 rad/s", true),
                Claim::reported("a|b", "–", "1"),
                Claim::judged("x", "y", "z", false),
            ],
        };
        let t = r.table();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 6, "{t}");
        assert_eq!(lines[0], "  [yes] Ω: 6.28 rad/s");
        assert_eq!(lines[1], "        paper: 2π");
        assert!(lines[4].starts_with("  [ NO] x: z"));
        assert!(r.markdown().contains("a\\|b"));
        assert_eq!(r.disagreements(), 1);
    }
}
