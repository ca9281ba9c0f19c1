//! The attractor atlas over f in [0.36, 0.38], the window where the
//! continuation walks of Fig. 17 disagree: every attractor a grid of starts
//! reaches at each f ([`crate::run::atlas`]), matched across values, with
//! its basin fraction; its CSV, metrics, the stacked fractions, the diagram
//! of all attractors, and the index section whose verdict follows from the
//! numbers shown.

use super::*;
use crate::atlas::{Atlas, AtlasSpec, Direction, Starts, pictures};
use crate::classify::labels::{AttractorKind, DEFAULT_MATCH_TOLERANCE};

/// The values of f: 0.001 apart.
const RANGE: (f64, f64) = (0.36, 0.38);
const VALUES: usize = 21;
/// The start grid on [-2, 2] x [-1.5, 1.5].
const NX: usize = 12;
const NY: usize = 9;
const STEPS: u32 = 500;
const TRANSIENT: u32 = 200;
const SAMPLES: u32 = 64;

pub(super) fn fig_atlas(fx: &mut Figures, sel: &Selected) -> Result<(), PaperError> {
    fx.progress(&format!(
        "atlas: every attractor of {} starts at {VALUES} values of f in [0.36, 0.38]",
        NX * NY
    ));
    let spec = AtlasSpec {
        params: Params::fig12(0.0),
        param: Param::F,
        values: linspace(RANGE.0, RANGE.1, VALUES),
        starts: Starts::Grid {
            x: linspace(-2.0, 2.0, NX),
            y: linspace(-1.5, 1.5, NY),
        },
        schedule: Schedule::new(STEPS, TRANSIENT, SAMPLES),
        p_max: SAMPLES / 2,
        match_tol: DEFAULT_MATCH_TOLERANCE,
        match_distance: crate::atlas::DEFAULT_MATCH_DISTANCE,
        direction: Direction::Up,
    };
    let t0 = Instant::now();
    let atlas = crate::run::atlas(&spec, sel, usize::MAX).map_err(PaperError::runtime)?;
    let secs = t0.elapsed().as_secs_f64();
    let mut files = Vec::new();
    for (stem, bytes) in [
        ("atlas", crate::run::atlas_csv(&atlas)),
        ("atlas_metrics", crate::run::atlas_metrics_csv(&atlas)),
    ] {
        let text = String::from_utf8(bytes).map_err(PaperError::runtime)?;
        files.push(fx.csv(stem, &Csv { text, fresh: true })?);
    }
    let mut points = Csv::new("f,attractor,label,k,x,y");
    for v in &atlas.values {
        for a in &v.attractors {
            for (k, (x, y)) in a.points.iter().enumerate() {
                points
                    .num(v.value)
                    .int(a.id)
                    .int(a.label)
                    .int(k)
                    .num(*x)
                    .num(*y)
                    .end();
            }
        }
    }
    files.push(fx.csv("atlas_diagram", &points)?);
    let title = "attractor atlas, Fig. 12 case, f in [0.36, 0.38]";
    files.push(fx.png("atlas", |p, o| pictures::fractions(p, o, title, &atlas))?);
    files.push(fx.png("atlas_diagram", |p, o| {
        pictures::diagram(p, o, title, &atlas)
    })?);
    let mut text = verdict(&atlas);
    let _ = write!(
        text,
        "\n\n{} attractor(s) over {VALUES} values in {secs:.2} s wall time on {}.\n\n",
        atlas.ids().len(),
        fx.engine
    );
    text.push_str(&table(&atlas));
    fx.entry(
        "Atlas",
        "every coexisting attractor over f in [0.36, 0.38], with its basin fraction",
        files,
        &format!(
            "Fig. 12 case, {NX} x {NY} starts on [-2, 2] x [-1.5, 1.5] at each of {VALUES} values of f, \
             {TRANSIENT} transient + {SAMPLES} sampled periods at {STEPS} steps per period; \
             `run::atlas` (labels per value, Floquet multipliers of each periodic attractor, ids \
             matched across values by assignment); fractions +- binomial standard errors"
        ),
        "The paper's Fig. 16 and 17 show period 4 at f = 0.372 and period 8 at 0.3734, each from one \
         start; the paper does not say which attractors coexist or how large their basins are.",
        text,
    );
    Ok(())
}

/// The values of f where periodic attractors of periods `a` and `b`
/// coexist.
fn coexist(atlas: &Atlas, a: u32, b: u32) -> Vec<f64> {
    let has = |v: &crate::atlas::AtlasValue, p: u32| {
        v.attractors
            .iter()
            .any(|x| x.kind == AttractorKind::Periodic && x.period == p)
    };
    atlas
        .values
        .iter()
        .filter(|v| has(v, a) && has(v, b))
        .map(|v| v.value)
        .collect()
}

/// What the numbers say about the paper's two orbits.
fn verdict(atlas: &Atlas) -> String {
    let both = coexist(atlas, 4, 8);
    if both.is_empty() {
        return "No value of f here has period 4 and period 8 together on this grid of starts."
            .to_string();
    }
    let at: Vec<String> = both.iter().map(|f| format!("{f:.3}")).collect();
    format!(
        "Period 4 and period 8 coexist at {} of the {VALUES} values (f = {}): there, which one \
         a single start reaches (Fig. 16 against Fig. 17) depends on the start, with the basin \
         fractions below.",
        both.len(),
        at.join(", ")
    )
}

/// One markdown row per attractor per value.
fn table(atlas: &Atlas) -> String {
    let mut t =
        String::from("| f | id | attractor | basin fraction | mult_max |\n|---|---|---|---|---|\n");
    for v in &atlas.values {
        for a in &v.attractors {
            let (p, se) = a.fraction(v.lanes);
            let what = match a.kind {
                AttractorKind::Periodic => format!("P{}", a.period),
                k => pictures::kind_word(k).to_string(),
            };
            let mult = a
                .stability
                .as_ref()
                .map_or("-".to_string(), |s| format!("{:.4}", s.mult_max));
            let _ = writeln!(
                t,
                "| {:.3} | {} | {what} | {p:.3} +- {se:.3} | {mult} |",
                v.value, a.id
            );
        }
        for (name, n) in [("did not settle", v.unsettled), ("lost", v.lost)] {
            if n > 0 {
                let (p, se) = crate::atlas::share(n, v.lanes);
                let _ = writeln!(t, "| {:.3} | - | {name} | {p:.3} +- {se:.3} | - |", v.value);
            }
        }
    }
    t
}
