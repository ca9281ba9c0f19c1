//! The located bifurcation points of the Fig. 12 sweep over f in
//! [0.05, 0.40]: [`crate::stability::bifurcations::locate`] on the figures'
//! engine, the points' CSV, the diagram with each point marked, and the
//! index section that lists them.

use super::*;
use crate::stability::bifurcations::{BifurcationPoint, Kind, Located, Options, Problem, locate};

/// The values of f the coarse sweep runs: 0.001 apart.
const BIF_RANGE: (f64, f64) = (0.05, 0.40);
const BIF_VALUES: usize = 351;
/// Steps per period, transient and sampled periods of the coarse sweep.
const BIF_STEPS: u32 = 500;
const BIF_TRANSIENT: u32 = 300;
const BIF_SAMPLES: u32 = 64;

/// The columns of `fig12_bifurcations.csv`.
/// A multiplier as text for the index, `-` for none.
fn mult_text(m: Option<f64>) -> String {
    m.map_or("-".into(), |m| format!("{m:.7}"))
}

pub(super) fn fig12_bifurcations(fx: &mut Figures, sel: &Selected) -> Result<(), PaperError> {
    fx.progress(&format!(
        "fig12_bifurcations: locating the bifurcation points of {BIF_VALUES} values of f in [0.05, 0.40]"
    ));
    let problem = Problem {
        base: Params::fig12(0.0),
        start: START,
        param: Param::F,
        values: linspace(BIF_RANGE.0, BIF_RANGE.1, BIF_VALUES),
        schedule: Schedule::new(BIF_STEPS, BIF_TRANSIENT, BIF_SAMPLES),
    };
    let t0 = Instant::now();
    let found = locate(
        &*sel.engine,
        sel.precision,
        &problem,
        &Options::for_precision(sel.precision),
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let files = write_files(fx, &found)?;
    let mut text = found_sentence(&found.points);
    let _ = write!(
        text,
        "\n\n{} point(s) in {} rounds, {secs:.2} s wall time on {}.\n\n",
        found.points.len(),
        found.rounds,
        fx.engine
    );
    text.push_str(&points_table(&found.points));
    fx.entry(
        "Fig. 12 bifurcations",
        "the bifurcation points of the Fig. 12 sweep, located and named",
        files,
        &format!(
            "Fig. 12 case, start (0.12, 0.01), {BIF_VALUES} values of f in [0.05, 0.40], \
             {BIF_TRANSIENT} transient + {BIF_SAMPLES} sampled periods at {BIF_STEPS} steps per period; \
             `stability::bifurcations::locate` (Floquet multipliers of Newton-refined orbits, \
             bisection to brackets of 1e-7 of the value); `fig12_bifurcations_samples.csv`: the coarse sweep's samples"
        ),
        "The paper reads the route from the diagram: period 1 up to f = 0.35 where the orbit is period 2 \
         (Fig. 15), period 4 at 0.372 and 8 at 0.3734 (Fig. 16, 17), chaos at 0.42 (Fig. 18); at f = 0.12 \
         the period-1 orbit crosses x' = v0 (Fig. 14). It does not locate the points.",
        text,
    );
    Ok(())
}

/// Writes the points' CSV, the coarse samples' CSV and the marked diagram;
/// returns the file names.
fn write_files(fx: &Figures, found: &Located) -> Result<Vec<String>, PaperError> {
    // The same CSV as `sdsweep bifurcations --out` writes.
    let csv = Csv {
        text: crate::stability::bifurcations::points_csv("f", &found.points),
        fresh: true,
    };
    let mut samples = Csv::new("f,lane,k,x,y,mode");
    let mut points = Vec::new();
    for (lane, c) in found.coarse.iter().enumerate() {
        for q in &c.result.samples {
            samples.sample(c.value, lane, q);
            points.push(bif_point(c.value, q));
        }
    }
    let markers: Vec<plot::BifMarker> = found
        .points
        .iter()
        .map(|p| plot::BifMarker {
            value: p.value,
            kind: p.legend(),
            label: p.label(),
        })
        .collect();
    let title = "Fig. 12, f in [0.05, 0.40]: located bifurcation points";
    Ok(vec![
        fx.png("fig12_bifurcations", |path, o| {
            plot::bifurcation_points(path, o, title, "f", &points, &markers, Some(BIF_RANGE))
        })?,
        fx.csv("fig12_bifurcations", &csv)?,
        fx.csv("fig12_bifurcations_samples", &samples)?,
    ])
}

/// The index's sentence on the crossing onset, the stick end and the
/// first period doubling, from the points found.
fn found_sentence(points: &[BifurcationPoint]) -> String {
    let said = |kind: Kind, say: &dyn Fn(&BifurcationPoint) -> String| {
        points.iter().find(|p| p.kind == kind).map_or_else(
            || format!("no {} was found", kind.name().replace('_', " ")),
            say,
        )
    };
    let parts = [
        said(Kind::CrossingOnset, &|p| {
            format!(
                "the attractor from the paper's start starts crossing x' = v0 at **f = {:.7}** \
                 (crossing_onset, {}; the Fig. 14 onset section bisects it on the reference), which {}",
                p.value,
                p.mechanism.name(),
                super::verdict::onset_verdict("the orbit crosses x' = v0", 0.12, p.value)
            )
        }),
        said(Kind::StickEnd, &|p| {
            format!(
                "the stick phase of the period-{} orbit vanishes at **f = {:.7}** (stick_end, {})",
                p.period_before,
                p.value,
                p.mechanism.name()
            )
        }),
        said(Kind::PeriodDoubling, &|p| {
            format!(
                "the first period doubling, P{} to P{}, is at **f = {:.7}** (multiplier {} below, {} above)",
                p.period_before,
                p.period_after,
                p.value,
                mult_text(p.mult_before),
                mult_text(p.mult_after)
            )
        }),
    ];
    let s = parts.join("; ");
    let mut chars = s.chars();
    chars.next().map_or_else(String::new, |c| {
        c.to_uppercase().chain(chars).collect::<String>() + "."
    })
}

/// A period as the table prints it: `P4`, or `none` where none was found
/// up to p_max (period 0 in the CSV: chaos or a longer orbit).
fn period_cell(p: u32) -> String {
    if p == 0 {
        "none".into()
    } else {
        format!("P{p}")
    }
}

/// Every point as a row of a markdown table, then what `none` means.
fn points_table(points: &[BifurcationPoint]) -> String {
    let mut t = String::from(
        "| f | kind | mechanism | period before | period after | multiplier before | multiplier after | bracket |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        let _ = writeln!(
            t,
            "| {:.7} | {} | {} | {} | {} | {} | {} | {:.1e} |",
            p.value,
            p.kind.name(),
            p.mechanism.name(),
            period_cell(p.period_before),
            period_cell(p.period_after),
            mult_text(p.mult_before),
            mult_text(p.mult_after),
            p.bracket
        );
    }
    if points
        .iter()
        .any(|p| p.period_before == 0 || p.period_after == 0)
    {
        t.push_str(
            "\nPeriod `none`: no period up to p_max was found on that side (chaos or a longer \
             orbit; period 0 in `fig12_bifurcations.csv`); its multiplier is `-`.\n",
        );
    }
    t
}
