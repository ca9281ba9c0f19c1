//! The attractor atlas through the chunk loop ([`run_atlas`]: chunks,
//! `--run-dir`, `--resume`), and its files: `atlas.csv` (one row per
//! attractor per value, then the value's unsettled and lost shares), the
//! attractors' points as .npy, the basin metrics per value. A chunk keeps
//! what the labeller needs of each lane, as a basin's does; each value is
//! labelled once its last lane is in, so the host holds one value's lanes.
//! `atlas.csv` holds every field the matching reads, in round-trip
//! precision, so `merge` matches shards' values again
//! ([`read_atlas_csv`]) into the bytes one run writes.

use super::basin::{Observed, ObservedSink, Observes};
use super::{ChunkOptions, ChunksDone, Job, RunError, run_chunks};
use crate::atlas::{
    Atlas, AtlasAttractor, AtlasSpec, AtlasValue, Stability, ValueLanes, describe_value, matching,
};
use crate::classify::labels::{
    AttractorKind, LOST, Labeller, LaneObservation, UNSETTLED, WellSide,
};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::engine::Selected;
use crate::integrate::Status;
use crate::output::rows::{ColumnType, Columns, CsvRows, Format, RowEncoder};
use crate::output::{AtomicFile, push_f64};
use crate::stability::{NewtonOptions, Seed, floquet, refine_precision};
use crate::sweep::maps::saddle_x;
use std::ops::Range;
use std::path::Path;

/// Last points kept of a lane without a period (its aperiodic box).
const TAIL_POINTS: usize = 16;

/// Runs the lanes of `values` (indices into `spec.values`) as `job` says
/// through [`run_chunks`], labels each value, refines each periodic
/// attractor's orbit and its multipliers on the job's engine, and matches
/// the values. `None`: a `--resume` of an atlas that finished.
pub fn run_atlas(
    spec: &AtlasSpec,
    values: Range<usize>,
    job: Job,
) -> Result<Option<(Atlas, ChunksDone)>, RunError> {
    let sel = job.sel;
    let sweep = spec.sweep();
    let mut sink = ObservedSink::new(AtlasSink::new(
        spec,
        sel.tolerance(spec.p_max),
        values.start,
    ));
    let done = run_chunks("atlas", &sweep, spec.lanes_of(values), &mut sink, job)?;
    let Some(done) = done else {
        return Ok(None);
    };
    let mut atlas = Atlas {
        param: spec.param,
        values: sink.inner.done,
    };
    attach_stability(spec, sel, &mut atlas)?;
    matching::assign_ids(&mut atlas.values, spec.direction, spec.match_distance);
    Ok(Some((atlas, done)))
}

/// The whole atlas of `spec` on `sel`'s engine in chunks of `chunk` lanes,
/// in memory (no run directory): [`run_atlas`] for a library caller.
pub fn atlas(spec: &AtlasSpec, sel: &Selected, chunk: usize) -> Result<Atlas, RunError> {
    let all = 0..spec.values.len();
    let ran = run_atlas(spec, all, Job::new(sel, chunk, &ChunkOptions::default()))?;
    Ok(ran.expect("a run without a run directory always runs").0)
}

/// Refines every periodic attractor's orbit from its seed and gives it its
/// multipliers and sequence, all values in one Newton search (one engine
/// call per pass and period), f64 where the engine has it.
fn attach_stability(spec: &AtlasSpec, sel: &Selected, atlas: &mut Atlas) -> Result<(), RunError> {
    let mut seeds = Vec::new();
    let mut at = Vec::new();
    for (v, value) in atlas.values.iter().enumerate() {
        let i = spec
            .values
            .iter()
            .position(|&x| x.to_bits() == value.value.to_bits())
            .unwrap_or(0);
        for (a, att) in value.attractors.iter().enumerate() {
            if let (AttractorKind::Periodic, Some((point, mode))) = (att.kind, att.seed) {
                seeds.push(Seed {
                    params: spec.params_at(i),
                    point,
                    mode,
                    period: att.period,
                });
                at.push((v, a));
            }
        }
    }
    if seeds.is_empty() {
        return Ok(());
    }
    let precision = refine_precision(sel.engine.as_ref(), sel.precision, &spec.schedule)?;
    let newton = NewtonOptions::for_precision(precision);
    let found = floquet(
        sel.engine.as_ref(),
        precision,
        &spec.schedule,
        &seeds,
        &newton,
    )?;
    for ((v, a), f) in at.into_iter().zip(found) {
        atlas.values[v].attractors[a].stability = f.as_ref().map(Stability::of);
    }
    Ok(())
}

/// Labels each value's lanes as they come, in lane order.
struct AtlasSink {
    spec: AtlasSpec,
    tol: PeriodTolerance,
    /// Starts per value.
    k: usize,
    /// The value whose lanes come next, and how many of them came.
    value: usize,
    seen: usize,
    /// The value's saddle x0 (eq. 8 solved once per value, not per lane).
    saddle: Option<f64>,
    labeller: Labeller,
    lanes: ValueLanes,
    done: Vec<AtlasValue>,
}

impl AtlasSink {
    fn new(spec: &AtlasSpec, tol: PeriodTolerance, first: usize) -> Self {
        AtlasSink {
            spec: spec.clone(),
            tol,
            k: spec.starts.len(),
            value: first,
            seen: 0,
            saddle: (first < spec.values.len())
                .then(|| saddle_x(&spec.params_at(first)))
                .flatten(),
            labeller: Labeller::new(spec.match_tol),
            lanes: ValueLanes::default(),
            done: Vec::new(),
        }
    }

    /// Labels the next lane; a value whose last lane came is described.
    fn take(&mut self, o: Observed) {
        let summary = LaneSummary::new(
            &o.samples,
            &o.stats,
            o.status,
            self.spec.schedule.samples,
            &self.tol,
        );
        self.labeller.push(&LaneObservation {
            summary,
            samples: &o.samples,
            last_stick: o.last_stick,
            autonomous: self.spec.params_at(self.value).f == 0.0,
            saddle_x: self.saddle,
        });
        self.lanes
            .last
            .push(o.samples.last().map(|s| ((s.x, s.y), s.mode)));
        if summary.status == Status::Ok && summary.period == 0 {
            let tail = o.samples.iter().rev().take(TAIL_POINTS);
            self.lanes
                .tails
                .push((self.seen, tail.map(|s| (s.x, s.y)).collect()));
        }
        self.seen += 1;
        if self.seen == self.k {
            self.finish_value();
        }
    }

    fn finish_value(&mut self) {
        let labelling =
            std::mem::replace(&mut self.labeller, Labeller::new(self.spec.match_tol)).finish();
        let lanes = std::mem::take(&mut self.lanes);
        let value = self.spec.values[self.value];
        self.done.push(describe_value(
            value,
            &labelling,
            &lanes,
            self.spec.starts.grid(),
        ));
        self.value += 1;
        self.seen = 0;
        if self.value < self.spec.values.len() {
            self.saddle = saddle_x(&self.spec.params_at(self.value));
        }
    }
}

impl Observes for AtlasSink {
    const WHAT: &'static str = "atlas";

    fn observe(&mut self, o: Observed) -> Result<(), RunError> {
        self.take(o);
        Ok(())
    }
}

/// The columns of `atlas.csv`, the parameter's name first.
pub fn atlas_columns(param: &str) -> Columns {
    use ColumnType::*;
    Columns::new().with(param, Float).with_all(&[
        ("attractor", Text),
        ("label", Text),
        ("kind", Text),
        ("period", Count),
        ("fraction", Float),
        ("fraction_stderr", Float),
        ("lanes", Count),
        ("stick_fraction", Float),
        ("sequence", Text),
        ("mult_max", Float),
        ("mult1_re", Float),
        ("mult1_im", Float),
        ("mult2_re", Float),
        ("mult2_im", Float),
        ("newton", Text),
        ("well", Text),
        ("x_min", Float),
        ("x_max", Float),
        ("y_min", Float),
        ("y_max", Float),
        ("occupancy", Text),
        ("points", Text),
    ])
}

fn kind_name(k: AttractorKind) -> &'static str {
    match k {
        AttractorKind::Periodic => "periodic",
        AttractorKind::StickSlipOrbit => "stick_slip_orbit",
        AttractorKind::PureSlipLevelSets => "pure_slip_level_sets",
        AttractorKind::Aperiodic => "aperiodic",
    }
}

fn well_name(w: WellSide) -> &'static str {
    match w {
        WellSide::Left => "left",
        WellSide::Right => "right",
        WellSide::Both => "both",
        WellSide::Single => "single",
    }
}

/// A signed id (-1 lost, -2 unsettled).
fn signed(rows: &mut RowEncoder, v: i32) {
    rows.text(&v.to_string(), f64::from(v));
}

/// Renders `atlas` as `atlas.csv` (header included).
pub fn atlas_csv(atlas: &Atlas) -> Vec<u8> {
    let columns = atlas_columns(atlas.param.name());
    let mut out = columns.csv_header();
    let mut rows = RowEncoder::new(columns, Format::Csv);
    for v in &atlas.values {
        for a in &v.attractors {
            attractor_row(&mut rows, v, a);
        }
        for (class, name, lanes) in [
            (UNSETTLED, "unsettled", v.unsettled),
            (LOST, "lost", v.lost),
        ] {
            rows.float(v.value);
            signed(&mut rows, class);
            signed(&mut rows, class);
            rows.text(name, f64::NAN);
            rows.empty();
            let (p, se) = crate::atlas::share(lanes, v.lanes);
            rows.float(p);
            rows.float(se);
            rows.count(lanes as u64);
            for _ in 0..15 {
                rows.empty();
            }
            rows.end_row();
        }
    }
    out.extend(rows.take());
    out
}

fn attractor_row(rows: &mut RowEncoder, v: &AtlasValue, a: &AtlasAttractor) {
    rows.float(v.value);
    signed(rows, a.id);
    signed(rows, a.label);
    rows.text(kind_name(a.kind), f64::NAN);
    rows.count(u64::from(a.period));
    let (p, se) = a.fraction(v.lanes);
    rows.float(p);
    rows.float(se);
    rows.count(a.lanes as u64);
    rows.float(a.stick_fraction);
    match &a.stability {
        Some(s) => {
            rows.text(&s.sequence, f64::NAN);
            rows.float(s.mult_max);
            for (re, im) in s.multipliers {
                rows.float(re);
                rows.float(im);
            }
            rows.text(if s.converged { "converged" } else { "failed" }, f64::NAN);
        }
        None => {
            for _ in 0..7 {
                rows.empty();
            }
        }
    }
    rows.text(well_name(a.well), f64::NAN);
    for b in a.bbox {
        rows.float(b);
    }
    rows.text(&format!("{:016x}", a.occupancy), f64::NAN);
    let mut points = String::new();
    for (i, (x, y)) in a.points.iter().enumerate() {
        if i > 0 {
            points.push(';');
        }
        push_f64(&mut points, *x);
        points.push(' ');
        push_f64(&mut points, *y);
    }
    rows.text(&points, f64::NAN);
    rows.end_row();
}

/// Writes `atlas.csv`.
pub fn write_atlas_csv(path: &Path, atlas: &Atlas) -> Result<(), RunError> {
    AtomicFile::write_all(path, &atlas_csv(atlas)).map_err(RunError::runtime)
}

/// The attractors' points as a .npy matrix: one row per point,
/// `value, attractor, label, k, x, y` (k the point's index in its orbit).
pub fn write_atlas_points(path: &Path, atlas: &Atlas) -> Result<(), RunError> {
    let mut w = crate::output::npy::NpyWriter::create(path, 6).map_err(RunError::runtime)?;
    for v in &atlas.values {
        for a in &v.attractors {
            for (k, (x, y)) in a.points.iter().enumerate() {
                w.row(&[v.value, a.id.into(), a.label.into(), k as f64, *x, *y])
                    .map_err(RunError::runtime)?;
            }
        }
    }
    w.commit().map_err(RunError::runtime)
}

/// Reads an `atlas.csv` back into its values (ids as written): the name
/// of its first column (the parameter) and the values.
pub fn read_atlas_csv(path: &Path) -> Result<(String, Vec<AtlasValue>), RunError> {
    let bytes = std::fs::read(path).map_err(|e| RunError::io(path.display(), e))?;
    parse_atlas_csv(&bytes, path)
}

/// [`read_atlas_csv`] of the bytes of `path`.
pub fn parse_atlas_csv(bytes: &[u8], path: &Path) -> Result<(String, Vec<AtlasValue>), RunError> {
    let rows = CsvRows::from_reader(bytes, path).map_err(RunError::input)?;
    let names = rows.names().to_vec();
    let want = atlas_columns(names.first().map_or("", |s| s.as_str()));
    if names.len() != want.len() || (0..want.len()).any(|i| want.index(&names[i]) != Some(i)) {
        return Err(RunError::Input(format!(
            "merge: {} is not an atlas table (its header is {}); allowed: atlas.csv files of one atlas",
            path.display(),
            names.join(",")
        )));
    }
    let mut values: Vec<AtlasValue> = Vec::new();
    for row in rows.rows() {
        let row = row.map_err(RunError::input)?;
        let bad = || {
            RunError::Input(format!(
                "merge: {}: an unreadable atlas row ({}); allowed: rows sdsweep atlas wrote",
                path.display(),
                row.line()
            ))
        };
        let value = row.number(0).ok_or_else(bad)?;
        if values
            .last()
            .is_none_or(|v| v.value.to_bits() != value.to_bits())
        {
            values.push(AtlasValue {
                value,
                lanes: 0,
                attractors: Vec::new(),
                unsettled: 0,
                lost: 0,
                metrics: None,
            });
        }
        let v = values.last_mut().expect("pushed above");
        let lanes: usize = row.get(7).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        v.lanes += lanes;
        match row.get(3).ok_or_else(bad)? {
            "unsettled" => v.unsettled = lanes,
            "lost" => v.lost = lanes,
            _ => v
                .attractors
                .push(parse_attractor(&row, lanes).ok_or_else(bad)?),
        }
    }
    Ok((names[0].clone(), values))
}

fn parse_attractor(row: &crate::output::rows::Row, lanes: usize) -> Option<AtlasAttractor> {
    let text = |i: usize| row.get(i);
    let kind = match text(3)? {
        "periodic" => AttractorKind::Periodic,
        "stick_slip_orbit" => AttractorKind::StickSlipOrbit,
        "pure_slip_level_sets" => AttractorKind::PureSlipLevelSets,
        "aperiodic" => AttractorKind::Aperiodic,
        _ => return None,
    };
    let well = match text(16)? {
        "left" => WellSide::Left,
        "right" => WellSide::Right,
        "both" => WellSide::Both,
        "single" => WellSide::Single,
        _ => return None,
    };
    let stability = match text(15)? {
        "" => None,
        newton => Some(Stability {
            sequence: text(9)?.to_string(),
            mult_max: row.number(10)?,
            multipliers: [
                (row.number(11)?, row.number(12)?),
                (row.number(13)?, row.number(14)?),
            ],
            converged: newton == "converged",
        }),
    };
    let points = text(22)?
        .split(';')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (x, y) = p.split_once(' ')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect::<Option<Vec<_>>>()?;
    Some(AtlasAttractor {
        id: text(1)?.parse().ok()?,
        label: text(2)?.parse().ok()?,
        kind,
        period: text(4)?.parse().ok()?,
        lanes,
        stick_fraction: row.number(8)?,
        well,
        points,
        bbox: [
            row.number(17)?,
            row.number(18)?,
            row.number(19)?,
            row.number(20)?,
        ],
        occupancy: u64::from_str_radix(text(21)?, 16).ok()?,
        stability,
        seed: None,
    })
}

/// The columns of the atlas's (or a basin's) `metrics.csv`, `param`'s
/// value first where there is one.
pub fn metrics_columns(param: Option<&str>) -> Columns {
    use ColumnType::*;
    let c = match param {
        Some(p) => Columns::new().with(p, Float),
        None => Columns::new(),
    };
    c.with_all(&[
        ("box_cells", Count),
        ("boxes", Count),
        ("boundary_boxes", Count),
        ("basin_entropy", Float),
        ("boundary_basin_entropy", Float),
        ("uncertainty_exponent", Float),
        ("uncertainty_exponent_stderr", Float),
        ("eps_min_cells", Count),
        ("eps_max_cells", Count),
    ])
}

/// One `metrics.csv` row's fields after the parameter: empty where a
/// metric does not apply.
pub fn metrics_cells(rows: &mut RowEncoder, m: Option<&crate::atlas::ValueMetrics>) {
    match m.and_then(|m| m.entropy.as_ref().ok()) {
        Some(e) => {
            rows.count(e.box_cells as u64);
            rows.count(e.boxes as u64);
            rows.count(e.boundary_boxes as u64);
            rows.float(e.entropy);
            rows.float(e.boundary_entropy);
        }
        None => (0..5).for_each(|_| rows.empty()),
    }
    match m.and_then(|m| m.uncertainty.as_ref().ok()) {
        Some(u) => {
            rows.float(u.exponent);
            rows.float(u.stderr);
            rows.count(u.eps_cells.first().copied().unwrap_or(0) as u64);
            rows.count(u.eps_cells.last().copied().unwrap_or(0) as u64);
        }
        None => (0..4).for_each(|_| rows.empty()),
    }
}

/// The atlas's `metrics.csv`: one row per value (empty cells for random
/// starts, or where a metric does not apply).
pub fn atlas_metrics_csv(atlas: &Atlas) -> Vec<u8> {
    let columns = metrics_columns(Some(atlas.param.name()));
    let mut out = columns.csv_header();
    let mut rows = RowEncoder::new(columns, Format::Csv);
    for v in &atlas.values {
        rows.float(v.value);
        metrics_cells(&mut rows, v.metrics.as_ref());
        rows.end_row();
    }
    out.extend(rows.take());
    out
}

/// Writes the atlas's `metrics.csv` ([`atlas_metrics_csv`]).
pub fn write_atlas_metrics(path: &Path, atlas: &Atlas) -> Result<(), RunError> {
    AtomicFile::write_all(path, &atlas_metrics_csv(atlas)).map_err(RunError::runtime)
}

/// One shard of an atlas for `merge`: its file, its shard, its bytes.
pub(super) struct AtlasShard<'a> {
    pub path: &'a Path,
    pub shard: super::Shard,
    pub body: &'a [u8],
}

/// `merge` of an atlas's shards (each a range of its values, in shard
/// order): `atlas.csv` shards are matched again into the table one run
/// writes; `metrics.csv` shards are joined. Each shard must hold exactly
/// its values, each with every start.
pub(super) fn merge_atlas(
    out: &Path,
    shards: &[AtlasShard],
    spec: &AtlasSpec,
) -> Result<(), RunError> {
    let n = spec.values.len();
    let k = spec.starts.len();
    let header = |s: &AtlasShard| s.body.split(|&b| b == b'\n').next().unwrap_or(&[]).to_vec();
    let first = header(&shards[0]);
    if let Some(s) = shards.iter().find(|s| header(s) != first) {
        return Err(RunError::Input(format!(
            "merge: {} and {} have different headers; allowed: one kind of atlas file",
            s.path.display(),
            shards[0].path.display()
        )));
    }
    let metrics_header = metrics_columns(Some(spec.param.name())).csv_header();
    let is_metrics = metrics_header.strip_suffix(b"\n") == Some(first.as_slice());
    let wrong_values = |s: &AtlasShard, what: String| {
        let r = s.shard.lanes(n);
        RunError::Input(format!(
            "merge: {}: {what}; allowed: the rows of values {}..{} of the atlas (shard {}/{}), each with its {k} starts",
            s.path.display(),
            r.start,
            r.end,
            s.shard.index,
            s.shard.count
        ))
    };
    let mut values = Vec::new();
    let mut text = metrics_header.clone();
    for s in shards {
        let want = &spec.values[s.shard.lanes(n)];
        let got: Vec<f64> =
            if is_metrics {
                let rows = CsvRows::from_reader(s.body, s.path).map_err(RunError::input)?;
                let mut got = Vec::new();
                for row in rows.rows() {
                    let row = row.map_err(RunError::input)?;
                    got.push(row.number(0).ok_or_else(|| {
                        wrong_values(s, format!("row {} has no value", row.line()))
                    })?);
                }
                let body = &s.body[first.len() + 1..];
                text.extend_from_slice(body);
                got
            } else {
                let (_, vs) = parse_atlas_csv(s.body, s.path)?;
                if let Some(v) = vs.iter().find(|v| v.lanes != k) {
                    return Err(wrong_values(
                        s,
                        format!("value {} has {} lanes", v.value, v.lanes),
                    ));
                }
                let got = vs.iter().map(|v| v.value).collect();
                values.extend(vs);
                got
            };
        let same = got.len() == want.len()
            && got
                .iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            return Err(wrong_values(s, format!("it holds {} values", got.len())));
        }
    }
    if is_metrics {
        return AtomicFile::write_all(out, &text).map_err(RunError::runtime);
    }
    matching::assign_ids(&mut values, spec.direction, spec.match_distance);
    let atlas = Atlas {
        param: spec.param,
        values,
    };
    write_atlas_csv(out, &atlas)
}
