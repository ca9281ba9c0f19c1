//! Every figure of the paper, recomputed: each figure group (one file
//! here) computes its data, writes the CSV and the PNG drawn from it (same
//! stem) and adds its section to `index.md`, which sets what the paper
//! says against what we measure. `sdsweep figures` is one call of
//! [`write_figures`].
//!
//! Analytic figures (2, 3, 4b-6b, 10, 11) come from [`crate::analysis`];
//! single trajectories (4a-6a, 13-20) and the bisection of the crossing
//! onset near f = 0.12 from the f64 reference integrator; the sweeps
//! (Fig. 12, its located bifurcation points over f in [0.05, 0.40] and the
//! continuation near f = 0.3734) from the engine given, so they run on a
//! GPU where there is one.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod atlas;
mod bifurcations;
mod continuation;
mod equilibria;
mod forced;
mod sliding;
mod unforced;
pub mod verdict;

use bifurcations::*;
use continuation::*;
use equilibria::*;
use forced::*;
use sliding::*;
use unforced::*;
use verdict::{OrbitClaim, OrbitMeasured, orbit_verdict};

use crate::analysis::{self, Energies, FoldParam, PureSlipRegion, SlidingGrid, StickSlipOrbit};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::engine::Selected;
use crate::integrate::{
    LaneOptions, LaneResult, LaneState, Sample, Schedule, Status, Stepper, TrajectoryPoint,
};
use crate::model::{self, Mode, Param, Params};
use crate::output::{AtomicFile, push_f64};
use crate::plot::{
    self, BifPoint, Branch, Curve, EnergyLevel, Mark, PlotError, PlotOptions, Rgb, StatePoint,
};
use crate::sweep::linspace;
use crate::sweep::maps::{Continuation, Direction, for_each_lane};
use crate::sweep::{Precision, SweepSpec};

/// The paper's start for every forced run (Fig. 12-20).
const START: (f64, f64) = (0.12, 0.01);
/// Steps per forcing period of the single trajectories (Fig. 13-20).
const ORBIT_STEPS: u32 = 500;
/// Periods before an orbit counts as settled (Fig. 13-20, the onset search).
const SETTLE: u32 = 500;
/// Poincaré samples an orbit's period is read from.
const PERIOD_SAMPLES: u32 = 128;
/// Fig. 12: lanes over f in [0, 1.4], transient, samples, steps per period.
const FIG12_LANES: usize = 1400;
const FIG12_RANGE: (f64, f64) = (0.0, 1.4);
const FIG12_TRANSIENT: u32 = 300;
const FIG12_SAMPLES: u32 = 100;
const FIG12_STEPS: u32 = 300;
/// The continuation near f = 0.3734: values, runs, schedule at each value.
const CONT_RANGE: (f64, f64) = (0.36, 0.38);
const CONT_VALUES: usize = 201;
const CONT_RUNS: usize = 20;
const CONT_TRANSIENT: u32 = 300;
const CONT_STEPS: u32 = 500;
/// Green for the saddle mark of Fig. 3 (the paper's colours).
const SADDLE_GREEN: Rgb = Rgb(0, 160, 0);

/// The colour of the `i`-th simulated trajectory: the plots' green-free line
/// palette without its black, which the closed-form orbits are drawn in.
fn trajectory_colour(i: usize) -> Rgb {
    let colours = &plot::LINE_PALETTE[1..];
    colours[i % colours.len()]
}

/// The period tolerance of a sweep's precision.
fn sweep_tolerance(sel: &Selected) -> PeriodTolerance {
    PeriodTolerance::for_precision(sel.precision == Precision::F32)
}

/// A Poincaré sample of the lane at parameter value `param` as a point of a
/// bifurcation diagram.
fn bif_point(param: f64, q: &Sample) -> BifPoint {
    BifPoint {
        param,
        x: q.x,
        stuck: q.mode == Mode::Stick,
    }
}

/// Why a figure could not be made, sorted as the command line sorts exit
/// codes.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// Bad input (the output directory).
    #[error("{0}")]
    Input(String),
    /// A computation, a plot or a file failed.
    #[error("{0}")]
    Runtime(String),
}

impl PaperError {
    /// Wraps any displayable error as a runtime failure.
    pub fn runtime(e: impl std::fmt::Display) -> Self {
        PaperError::Runtime(e.to_string())
    }
}

impl From<crate::sweep::EngineError> for PaperError {
    fn from(e: crate::sweep::EngineError) -> Self {
        match e {
            // A spec the engine refuses before running is bad input.
            crate::sweep::EngineError::Spec(_) => PaperError::Input(e.to_string()),
            _ => PaperError::Runtime(e.to_string()),
        }
    }
}

/// What [`write_figures`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// `index.md`.
    pub index: PathBuf,
    /// The PNG files written, by name.
    pub pngs: usize,
    /// Wall time in seconds.
    pub seconds: f64,
}

/// How much of a big table its CSV holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tables {
    /// A table of more than this many rows (max) holds every k-th row, the
    /// first and last kept, k = ceil(rows / max): at most max + 1 rows.
    /// The index names each one so thinned; the pictures are drawn from
    /// every row.
    Thinned(usize),
    /// Every row of every table (about 50 MB in all; Fig. 12's alone 10 MB).
    Whole,
}

impl Default for Tables {
    /// [`Tables::Thinned`] at [`TABLE_ROWS`].
    fn default() -> Self {
        Tables::Thinned(TABLE_ROWS)
    }
}

/// A table whose CSV holds every `every`-th of its `rows` rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Thinned {
    /// The CSV's file name.
    pub file: String,
    /// k: every k-th row kept, counting from the first (the last kept too).
    pub every: usize,
    /// The table's rows, all of which its picture is drawn from.
    pub rows: usize,
}

/// Writes every figure of the paper into `dir` (an existing, writable
/// directory): CSVs (big ones as `tables` says), PNGs drawn with `opts`,
/// `index.md`. The sweeps run on `sel`; `log` receives a line per step
/// (`[  12.3 s] Fig. 12 ...`). Every file is committed together at the
/// end, or none.
pub fn write_figures(
    dir: &Path,
    opts: PlotOptions,
    tables: Tables,
    sel: &Selected,
    log: &dyn Fn(&str),
) -> Result<Written, PaperError> {
    let set = crate::output::OutputSet::begin();
    let mut fx = Figures {
        dir: dir.to_path_buf(),
        opts,
        log,
        started: Instant::now(),
        entries: Vec::new(),
        engine: sel.describe(),
        tables,
        thinned: std::cell::RefCell::new(Vec::new()),
    };
    let (fold_b, _) = fig2(&mut fx)?;
    fig3(&mut fx, &fold_b)?;
    fig4_6(&mut fx)?;
    fig10_11(&mut fx)?;
    fig12(&mut fx, sel)?;
    fig12_bifurcations(&mut fx, sel)?;
    fig13_20(&mut fx)?;
    crossing_onset(&mut fx)?;
    continuation(&mut fx, sel)?;
    atlas::fig_atlas(&mut fx, sel)?;
    let index = fx.write_index()?;
    set.commit().map_err(PaperError::runtime)?;
    Ok(Written {
        index,
        pngs: fx
            .entries
            .iter()
            .flat_map(|e| &e.files)
            .filter(|f| f.ends_with(".png"))
            .count(),
        seconds: fx.started.elapsed().as_secs_f64(),
    })
}

/// Where the figures go and what the index will say about them.
struct Figures<'a> {
    dir: PathBuf,
    opts: PlotOptions,
    log: &'a dyn Fn(&str),
    started: Instant,
    entries: Vec<Entry>,
    engine: String,
    tables: Tables,
    /// The CSVs written thinned, in the order written.
    thinned: std::cell::RefCell<Vec<Thinned>>,
}

/// One section of index.md.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// "Fig. 12" or a name for a figure the paper does not have.
    pub id: String,
    /// What it shows.
    pub title: String,
    /// File names written for it.
    pub files: Vec<String>,
    /// Its parameters.
    pub params: String,
    /// What the paper says.
    pub paper: String,
    /// What we found (markdown: prose, or opening with a table or a list).
    pub found: String,
}

/// `n` as an English ordinal: 2nd, 3rd, 11th, 24th.
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Whether markdown `text` opens with a block that must start a line of
/// its own to render (a table, a list, a heading, a quote, code).
fn opens_block(text: &str) -> bool {
    let t = text.trim_start();
    let ordered = t
        .split_once(". ")
        .is_some_and(|(n, _)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    ordered
        || ["|", "- ", "* ", "+ ", "#", ">", "```"]
            .iter()
            .any(|m| t.starts_with(m))
}

/// index.md: a heading, a line on how it was made (`engine`: where the
/// sweeps ran; `seconds`: the wall time; the CSVs `thinned`), the contents,
/// and one section per entry, its thinned files marked. A section's found
/// text that opens with a table or a list starts on the line after its
/// label, so that it renders.
pub fn index_markdown(
    engine: &str,
    seconds: f64,
    entries: &[Entry],
    thinned: &[Thinned],
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Figures of the paper, recomputed by sdsweep\n");
    let tables = if thinned.is_empty() {
        "Every PNG is drawn from the CSV of the same stem beside it".to_string()
    } else {
        format!(
            "Every PNG is drawn from every row of its table (where it shows part of them, \
             its section says which); the CSV of the same stem beside it holds them all, \
             except {} marked *thinned* below, \
             which hold every k-th row, the first and last kept \
             (`sdsweep figures --whole-tables` writes every row)",
            match thinned.len() {
                1 => "the big table".to_string(),
                n => format!("the {n} big tables"),
            }
        )
    };
    let _ = writeln!(
        md,
        "Written by `{} figures` on {engine}; {seconds:.1} s wall time. {tables} \
         (numbers in round-trip precision). Trajectories, \
         periods and the onset search run on the f64 reference integrator; the Fig. 12 \
         sweep, its located bifurcation points and the continuation run on the engine \
         named above.\n",
        crate::output::manifest::tool_version(),
    );
    let file = |f: &String| match thinned.iter().find(|t| &t.file == f) {
        Some(t) => format!(
            "`{f}` (*thinned*: every {} of {} rows)",
            ordinal(t.every),
            t.rows
        ),
        None => format!("`{f}`"),
    };
    let _ = writeln!(md, "## Contents\n");
    for e in entries {
        if e.files.is_empty() {
            let _ = writeln!(md, "- {}: {}", e.id, e.title);
        } else {
            let _ = writeln!(md, "- {}: {} ({})", e.id, e.title, e.files.join(", "));
        }
    }
    for e in entries {
        let _ = writeln!(md, "\n## {}: {}\n", e.id, e.title);
        if !e.files.is_empty() {
            let files: Vec<String> = e.files.iter().map(file).collect();
            let _ = writeln!(md, "Files: {}\n", files.join(", "));
        }
        let _ = writeln!(md, "Parameters: {}\n", e.params);
        let _ = writeln!(md, "**What the paper says.** {}\n", e.paper);
        let found = e.found.trim();
        let gap = if opens_block(found) { "\n\n" } else { " " };
        let _ = writeln!(md, "**What we found.**{gap}{found}");
    }
    md
}

impl Figures<'_> {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    fn progress(&self, what: &str) {
        (self.log)(&format!(
            "[{:6.1} s] {what}",
            self.started.elapsed().as_secs_f64()
        ));
    }

    /// Writes `csv` as `<stem>.csv`, thinned as [`Tables`] says (and noted
    /// for the index); returns the file name.
    fn csv(&self, stem: &str, csv: &Csv) -> Result<String, PaperError> {
        let name = format!("{stem}.csv");
        let text = match self.tables {
            Tables::Thinned(max) => {
                let (text, every, rows) = thinned(&csv.text, max);
                if every > 1 {
                    self.thinned.borrow_mut().push(Thinned {
                        file: name.clone(),
                        every,
                        rows,
                    });
                }
                text
            }
            Tables::Whole => std::borrow::Cow::Borrowed(csv.text.as_str()),
        };
        AtomicFile::write_all(&self.path(&name), text.as_bytes()).map_err(PaperError::runtime)?;
        Ok(name)
    }

    /// Draws `<stem>.png` with `draw`; returns the file name.
    fn png(
        &self,
        stem: &str,
        draw: impl FnOnce(&Path, &PlotOptions) -> Result<(), PlotError>,
    ) -> Result<String, PaperError> {
        let name = format!("{stem}.png");
        draw(&self.path(&name), &self.opts)
            .map_err(|e| PaperError::Runtime(format!("{name}: {e}")))?;
        Ok(name)
    }

    fn entry(
        &mut self,
        id: &str,
        title: &str,
        files: Vec<String>,
        params: &str,
        paper: &str,
        found: String,
    ) {
        self.entries.push(Entry {
            id: id.to_string(),
            title: title.to_string(),
            files,
            params: params.to_string(),
            paper: paper.to_string(),
            found,
        });
    }

    fn write_index(&self) -> Result<PathBuf, PaperError> {
        let md = index_markdown(
            &self.engine,
            self.started.elapsed().as_secs_f64(),
            &self.entries,
            &self.thinned.borrow(),
        );
        let path = self.path("index.md");
        AtomicFile::write_all(&path, md.as_bytes()).map_err(PaperError::runtime)?;
        Ok(path)
    }
}

/// The most data rows a figure's CSV holds by default: the dense
/// trajectories and sample sets (up to 140 000 rows) are thinned to every
/// k-th row, so the figures directory stays some 10 MB rather than 50 (the
/// pictures are drawn from every row; `figures --whole-tables` writes
/// every row).
pub const TABLE_ROWS: usize = 6000;

/// `text` (a header line, then rows) with at most `max` + 1 rows: every
/// k-th row from the first, and the last, k = ceil(rows / max); with k and
/// the rows `text` has.
fn thinned(text: &str, max: usize) -> (std::borrow::Cow<'_, str>, usize, usize) {
    let rows = text.lines().count().saturating_sub(1);
    if rows <= max {
        return (std::borrow::Cow::Borrowed(text), 1, rows);
    }
    let k = rows.div_ceil(max.max(1));
    let mut out = String::with_capacity(text.len() / k + 256);
    for (i, line) in text.lines().enumerate() {
        // Line 0 is the header; data row r is line r + 1.
        if i == 0 || (i - 1) % k == 0 || i == rows {
            out.push_str(line);
            out.push('\n');
        }
    }
    (std::borrow::Cow::Owned(out), k, rows)
}

/// A CSV built in memory: numbers in round-trip precision, a NaN as an
/// empty field (not applicable).
struct Csv {
    text: String,
    fresh: bool,
}

impl Csv {
    fn new(header: &str) -> Self {
        Csv {
            text: format!("{header}\n"),
            fresh: true,
        }
    }

    fn sep(&mut self) {
        if !self.fresh {
            self.text.push(',');
        }
        self.fresh = false;
    }

    fn num(&mut self, v: f64) -> &mut Self {
        self.sep();
        if !v.is_nan() {
            push_f64(&mut self.text, v);
        }
        self
    }

    /// A text field, quoted (RFC 4180) where it holds a comma, a quote or
    /// a line break: a mode sequence `slip-,stick` is one field.
    fn text(&mut self, s: &str) -> &mut Self {
        self.sep();
        if s.contains([',', '"', '\n', '\r']) {
            self.text.push('"');
            self.text.push_str(&s.replace('"', "\"\""));
            self.text.push('"');
        } else {
            self.text.push_str(s);
        }
        self
    }

    fn int(&mut self, v: impl std::fmt::Display) -> &mut Self {
        self.sep();
        let _ = write!(self.text, "{v}");
        self
    }

    fn end(&mut self) {
        self.text.push('\n');
        self.fresh = true;
    }

    /// Ends the row with the Poincaré sample `q` of lane `lane` at parameter
    /// value `f`: `f,lane,k,x,y,mode`.
    fn sample(&mut self, f: f64, lane: usize, q: &Sample) {
        self.num(f)
            .int(lane)
            .int(q.k)
            .num(q.x)
            .num(q.y)
            .text(q.mode.name())
            .end();
    }
}

/// Bisection for a sign change of `g` in [a, b] (g(a) < 0 <= g(b) or the
/// reverse), to rounding.
fn bisect(g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let ga = g(a) >= 0.0;
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if m <= a.min(b) || m >= a.max(b) {
            break;
        }
        if (g(m) >= 0.0) == ga {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The level curves E = y^2/2 + h(x) over `range`: one closed loop per
/// interval of {h <= E} inside the range (upper branch, then lower), open
/// upper and lower branches where the interval meets the range's ends.
fn level_curves(
    h: &dyn Fn(f64) -> f64,
    e: f64,
    range: (f64, f64),
    n: usize,
) -> Vec<Vec<(f64, f64)>> {
    let g = |x: f64| e - h(x);
    let xs = linspace(range.0, range.1, n);
    let gs: Vec<f64> = xs.iter().map(|&x| g(x)).collect();
    let y = |x: f64| (2.0 * g(x).max(0.0)).sqrt();
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if gs[i] < 0.0 {
            i += 1;
            continue;
        }
        let a = i;
        while i < n && gs[i] >= 0.0 {
            i += 1;
        }
        let b = i;
        let mut inner = Vec::with_capacity(b - a + 2);
        if a > 0 {
            inner.push(bisect(&g, xs[a - 1], xs[a]));
        }
        inner.extend_from_slice(&xs[a..b]);
        if b < n {
            inner.push(bisect(&g, xs[b - 1], xs[b]));
        }
        let upper: Vec<(f64, f64)> = inner.iter().map(|&x| (x, y(x))).collect();
        let lower: Vec<(f64, f64)> = inner.iter().rev().map(|&x| (x, -y(x))).collect();
        if a > 0 && b < n {
            let mut c = upper;
            c.extend(lower);
            c.push(c[0]);
            out.push(c);
        } else {
            out.push(upper);
            out.push(lower);
        }
    }
    out
}

fn kind_name(k: analysis::EquilibriumKind) -> &'static str {
    match k {
        analysis::EquilibriumKind::Saddle => "saddle",
        analysis::EquilibriumKind::Centre => "centre",
        analysis::EquilibriumKind::Degenerate => "degenerate",
    }
}

/// A largest Lyapunov exponent as text for the index, `-` for none.
fn lyapunov_text(l: Option<f64>) -> String {
    l.map_or("-".into(), |l| format!("{l:.4}"))
}

/// `(x, y)` as text for the index.
fn pt(p: (f64, f64)) -> String {
    format!("({:.4}, {:.4})", p.0, p.1)
}
