//! The figures' index.md: valid Markdown whose every table and list
//! renders, and verdicts that follow from the numbers beside them (break a
//! number, the verdict changes).

use sdsweep::paper::verdict::{
    OrbitClaim, OrbitMeasured, RegionClaim, onset_verdict, orbit_verdict, region_verdict,
    ribbon_sentence, rounding_verdict,
};
use sdsweep::paper::{Entry, Thinned, index_markdown};

mod common;

use common::markdown::{assert_every_table_renders, lists_rendered, tables_rendered};

fn entry(id: &str, found: &str) -> Entry {
    Entry {
        id: id.into(),
        title: format!("{id}'s title"),
        files: vec![format!("{id}.png"), format!("{id}.csv")],
        params: "alpha 0.4".into(),
        paper: "what the paper says".into(),
        found: found.into(),
    }
}

/// Sections of every shape the figures write: prose, prose then a table,
/// a table first (Fig. 10, 13-20), a list first (Fig. 11).
fn entries() -> Vec<Entry> {
    vec![
        entry(
            "Fig. 2b",
            "alpha* = 0.495513; the paper's 0.4955 is alpha* rounded.",
        ),
        entry(
            "Fig. 12",
            "1400 lanes:\n\n| f from | f to | period | lanes |\n|---|---|---|---|\n| 0.0000 | 0.0470 | P1 | 48 |\n",
        ),
        entry(
            "Fig. 10",
            "| f | shape |\n|---|---|\n| 0 | 3 part(s) |\n\nShape changes:\n\n| f (grid) | below |\n|---|---|\n| 0.066906 | 3 part(s) |\n",
        ),
        entry(
            "Fig. 11",
            "- f = 1 (black): 1 part(s)\n- f = 2 (red): 1 part(s)\n\nThe region stays one part.",
        ),
        entry(
            "Fig. 13-20",
            "| Fig. | f | paper | period |\n|---|---|---|---|\n| 14 | 0.12 | P1 | P1 |\n",
        ),
    ]
}

#[test]
fn every_table_of_the_index_renders_including_those_that_open_a_section() {
    let md = index_markdown("cpu (test)", 1.0, &entries(), &[]);
    assert_every_table_renders(&md, "index.md");
    let tables = tables_rendered(&md);
    assert_eq!(tables.len(), 4, "{md}");
    assert_eq!(tables[1], ["f", "shape"], "Fig. 10's first table: {md}");
    assert_eq!(tables[3][0], "Fig.", "Fig. 13-20's table: {md}");
    // The contents and Fig. 11's list.
    assert_eq!(lists_rendered(&md), 2, "{md}");
    // Prose stays on the label's line.
    assert!(md.contains("**What we found.** alpha* = 0.495513"), "{md}");
    assert!(md.contains("**What we found.**\n\n| f | shape |"), "{md}");
}

#[test]
fn the_old_index_layout_is_caught_by_the_table_check() {
    // What the writer did before: a table on the label's line.
    let broken = "**What we found.** | f | shape |\n|---|---|\n| 0 | 3 |\n";
    assert_eq!(common::markdown::tables_written(broken), 1);
    assert_eq!(tables_rendered(broken).len(), 0);
}

fn fig14() -> (OrbitClaim, OrbitMeasured) {
    (
        OrbitClaim {
            period: 1,
            sticks: true,
            crosses: Some(true),
        },
        OrbitMeasured {
            period: 1,
            stick_fraction: 0.25986,
            above_fraction: 0.0,
            lyapunov: Some(-0.1466),
        },
    )
}

#[test]
fn fig14_with_above_fraction_0_differs_from_the_paper_and_agrees_once_it_crosses() {
    let (claim, m) = fig14();
    let v = orbit_verdict(&claim, &m);
    assert!(!v.agrees());
    assert_eq!(v.cell(), "differs: crossing");
    assert!(v.to_string().contains("above fraction 0.00000"), "{v}");
    // Break the number: an orbit that spends time above the belt.
    let crossing = OrbitMeasured {
        above_fraction: 0.17,
        ..m
    };
    assert_eq!(
        orbit_verdict(&claim, &crossing).to_string(),
        "agrees with the paper (period, stick, crossing)"
    );
    // And the period: P2 where the paper has P1.
    let p2 = OrbitMeasured {
        period: 2,
        ..crossing
    };
    assert_eq!(orbit_verdict(&claim, &p2).cell(), "differs: period");
    // A pure-slip orbit where the paper's sticks.
    let slip = OrbitMeasured {
        stick_fraction: 0.0,
        ..crossing
    };
    assert_eq!(orbit_verdict(&claim, &slip).cell(), "differs: stick");
    // A fraction not measured (NaN) agrees with no claim, either way.
    let unmeasured = OrbitMeasured {
        stick_fraction: f64::NAN,
        above_fraction: f64::NAN,
        ..crossing
    };
    assert_eq!(
        orbit_verdict(&claim, &unmeasured).cell(),
        "differs: stick, crossing"
    );
    let never = OrbitClaim {
        sticks: false,
        crosses: Some(false),
        ..claim
    };
    assert_eq!(
        orbit_verdict(&never, &unmeasured).cell(),
        "differs: stick, crossing"
    );
}

#[test]
fn chaos_needs_no_period_and_a_positive_lyapunov_exponent() {
    let claim = OrbitClaim {
        period: 0,
        sticks: true,
        crosses: None,
    };
    let m = OrbitMeasured {
        period: 0,
        stick_fraction: 0.05,
        above_fraction: 0.4,
        lyapunov: Some(0.048),
    };
    assert!(orbit_verdict(&claim, &m).agrees());
    let not = OrbitMeasured {
        lyapunov: Some(-0.01),
        ..m
    };
    assert_eq!(orbit_verdict(&claim, &not).cell(), "differs: period");
    let periodic = OrbitMeasured { period: 4, ..m };
    assert!(
        orbit_verdict(&claim, &periodic)
            .to_string()
            .contains("chaos against our P4")
    );
}

#[test]
fn a_rounded_value_agrees_only_when_it_rounds_to_the_papers() {
    assert!(rounding_verdict("alpha*", 0.495513, 0.4955, 4).contains("is alpha* rounded"));
    assert!(rounding_verdict("alpha*", 0.495613, 0.4955, 4).contains("differs from alpha*"));
}

#[test]
fn the_onset_verdict_follows_the_side_of_the_onset() {
    assert!(onset_verdict("it crosses", 0.12, 0.1200393).starts_with("differs"));
    assert!(onset_verdict("it crosses", 0.12, 0.1199).starts_with("agrees"));
}

#[test]
fn the_ribbon_sentence_reads_its_numbers() {
    let shrinking = [
        (1.0, 1, 0.055, 4.3),
        (2.0, 1, 0.042, 6.3),
        (4.0, 1, 0.035, 10.3),
    ];
    let s = ribbon_sentence(&shrinking);
    assert!(
        s.starts_with("The region stays one part")
            && s.contains("shrinks")
            && s.contains(" widens"),
        "{s}"
    );
    let broken = [(1.0, 1, 0.055, 4.3), (2.0, 2, 0.06, 4.0)];
    let s = ribbon_sentence(&broken);
    assert!(
        s.contains("does not stay one part")
            && s.contains("does not shrink")
            && s.contains("does not widen"),
        "{s}"
    );
}

#[test]
fn a_stick_region_agrees_only_with_the_papers_parts_and_ovals() {
    // Fig. 10c: one region cut by crossing ovals.
    let claim = RegionClaim {
        parts: 1,
        ovals: Some(true),
    };
    assert_eq!(
        region_verdict(&claim, 1, 2).to_string(),
        "agrees with the paper (parts, ovals)"
    );
    assert_eq!(region_verdict(&claim, 1, 0).cell(), "differs: ovals");
    assert_eq!(region_verdict(&claim, 3, 2).cell(), "differs: parts");
}

#[test]
fn a_thinned_table_is_marked_beside_its_file_and_in_the_opening() {
    let thinned = [Thinned {
        file: "fig3a.csv".into(),
        every: 3,
        rows: 16873,
    }];
    let mut es = entries();
    es[0].files = vec!["fig3a.png".into(), "fig3a.csv".into()];
    let md = index_markdown("cpu (test)", 1.0, &es, &thinned);
    assert!(
        md.contains("Files: `fig3a.png`, `fig3a.csv` (*thinned*: every 3rd of 16873 rows)"),
        "{md}"
    );
    assert!(md.contains("except the big table marked *thinned*"), "{md}");
    let whole = index_markdown("cpu (test)", 1.0, &es, &[]);
    assert!(!whole.contains("thinned"), "{whole}");
    assert!(
        whole.contains("Files: `fig3a.png`, `fig3a.csv`\n"),
        "{whole}"
    );
}
