//! Every figure regenerates: a picture that renders, and a table of claims whose numbers are
//! all numbers; the same on every run.

use rhythm_plot::figure::Content;
use rhythm_plot::{Format, render};
use rhythm_repro::{FIGURES, ids, reproduce};

#[test]
fn the_list_is_the_papers_figures_in_order() {
    assert_eq!(
        ids(),
        [
            "fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig13",
            "fig14", "fig15", "fig21", "fig22"
        ]
    );
    assert!(reproduce("fig5").is_err_and(|e| e.to_string().contains("fig3, fig4")));
}

#[test]
fn every_figure_draws_and_measures() {
    for entry in FIGURES {
        let r = (entry.run)().unwrap_or_else(|e| panic!("{}: {e}", entry.id));
        assert_eq!(r.id, entry.id);
        assert!(
            r.title.starts_with(&format!("Fig. {}:", &entry.id[3..])),
            "{}",
            r.title
        );
        assert!(!r.figure.panels.is_empty(), "{}", entry.id);
        for p in &r.figure.panels {
            match &p.content {
                Content::Curves(series) => {
                    let points: usize = series
                        .iter()
                        .map(|s| {
                            s.points
                                .iter()
                                .filter(|q| q.0.is_finite() && q.1.is_finite())
                                .count()
                        })
                        .sum();
                    assert!(
                        points > 10,
                        "{}: panel `{}` draws {points} points",
                        entry.id,
                        p.title
                    );
                }
                Content::Heatmap(m) => assert!(
                    m.values.iter().flatten().all(|v| v.is_finite()),
                    "{}",
                    entry.id
                ),
            }
        }
        let png = render(&r.figure, Format::Png).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{}", entry.id);
        assert!(!r.claims.is_empty(), "{}", entry.id);
        for c in &r.claims {
            for bad in ["NaN", "inf"] {
                assert!(
                    !c.measured.contains(bad),
                    "{}: `{}` measured `{}`",
                    entry.id,
                    c.quantity,
                    c.measured
                );
            }
            assert!(!c.paper.is_empty() && !c.quantity.is_empty());
        }
    }
}

#[test]
fn a_reproduction_is_deterministic() {
    for id in ["fig4", "fig15"] {
        let (a, b) = (reproduce(id).unwrap(), reproduce(id).unwrap());
        assert_eq!(a.claims, b.claims, "{id}");
        assert_eq!(a.figure, b.figure, "{id}");
    }
}
