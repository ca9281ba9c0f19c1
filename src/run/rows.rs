//! Row files of a sweep: each lane's sample and summary rows, their columns
//! declared once ([`sample_columns`], [`summary_columns`]), encoded once
//! into the format of their file (CSV in round-trip precision, or .npy
//! float64), flushed per chunk and committed when the whole sweep
//! succeeded.

use super::RunError;
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, Status};
use crate::output::npy::NpyWriter;
use crate::output::rows::{ColumnType, Columns, Format, RowEncoder};
use crate::output::{AtomicFile, OutputError};
use crate::sweep::density::DensityGrid;
use crate::sweep::maps::Direction;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The columns of a sweep's sample rows: one per coordinate, then `lane`,
/// `k`, `x`, `y`, `mode`, and `direction` for continuation runs.
pub fn sample_columns(coords: &[&str], continuation: bool) -> Columns {
    use ColumnType::*;
    let mut c =
        lane_columns(coords).with_all(&[("k", Count), ("x", Float), ("y", Float), ("mode", Code)]);
    if continuation {
        c = c.with("direction", ColumnType::Code);
    }
    c
}

/// The columns of a sweep's summary rows: one per coordinate, then `lane`,
/// `period`, `stick_fraction`, `above_fraction`, `stick_episodes`,
/// `status`, `direction` for continuation runs and `lyapunov` when asked.
pub fn summary_columns(coords: &[&str], continuation: bool, lyapunov: bool) -> Columns {
    use ColumnType::*;
    let mut c = lane_columns(coords).with_all(&[
        ("period", Count),
        ("stick_fraction", Float),
        ("above_fraction", Float),
        ("stick_episodes", Float),
        ("status", Code),
    ]);
    if continuation {
        c = c.with("direction", ColumnType::Code);
    }
    if lyapunov {
        c = c.with("lyapunov", ColumnType::Float);
    }
    c
}

/// The summary columns of `--multipliers`, after the others: the two
/// Floquet multipliers (smaller modulus first), the largest modulus, det,
/// whether Newton converged, its residual, and the orbit's sequence of
/// phases (text in CSV, [`crate::integrate::ModeSequence::code`] in .npy).
pub fn with_multiplier_columns(c: Columns) -> Columns {
    use ColumnType::*;
    c.with_all(&[
        ("mult1_re", Float),
        ("mult1_im", Float),
        ("mult2_re", Float),
        ("mult2_im", Float),
        ("mult_max", Float),
        ("det", Float),
        ("newton", Code),
        ("residual", Float),
        ("sequence", Text),
    ])
}

/// Whether Newton converged (a `newton` cell).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonOutcome {
    /// |P^p(z) - z| reached the tolerance.
    Converged,
    /// It did not: the multipliers are those of the best point tried.
    Failed,
}

impl crate::output::rows::Coded for NewtonOutcome {
    fn name(self) -> &'static str {
        match self {
            NewtonOutcome::Converged => "converged",
            NewtonOutcome::Failed => "failed",
        }
    }

    fn code(self) -> u32 {
        match self {
            NewtonOutcome::Converged => 1,
            NewtonOutcome::Failed => 0,
        }
    }
}

/// The multiplier columns of a lane's summary row: its orbit's Floquet
/// data, or empty cells (no period, or no orbit refined).
pub fn multiplier_cells(rows: &mut RowEncoder, floquet: Option<&crate::stability::Floquet>) {
    let Some(f) = floquet else {
        for _ in 0..9 {
            rows.empty();
        }
        return;
    };
    for m in f.multipliers {
        rows.float(m.re);
        rows.float(m.im);
    }
    rows.float(f.mult_max());
    rows.float(f.det());
    rows.code(if f.converged {
        NewtonOutcome::Converged
    } else {
        NewtonOutcome::Failed
    });
    rows.float(f.residual);
    rows.text(&f.sequence.to_string(), f.sequence.code());
}

/// The columns that name a lane: its coordinates, then its index.
fn lane_columns(coords: &[&str]) -> Columns {
    coords
        .iter()
        .fold(Columns::new(), |c, name| c.with(*name, ColumnType::Float))
        .with("lane", ColumnType::Count)
}

/// Where a file's rows go: after a CSV header, or into a .npy matrix.
enum Sink {
    Csv(AtomicFile),
    Npy(NpyWriter),
}

impl Sink {
    fn open(path: &Path, columns: &Columns) -> Result<Sink, RunError> {
        match Format::of(path) {
            Format::Npy => Ok(Sink::Npy(
                NpyWriter::create(path, columns.len()).map_err(RunError::runtime)?,
            )),
            Format::Csv => {
                let mut file = AtomicFile::create(path).map_err(RunError::runtime)?;
                file.writer()
                    .write_all(&columns.csv_header())
                    .map_err(|source| {
                        RunError::runtime(OutputError::Io {
                            path: path.to_path_buf(),
                            source,
                        })
                    })?;
                Ok(Sink::Csv(file))
            }
        }
    }

    /// Appends rows encoded in the sink's format.
    fn write(&mut self, rows: &[u8], path: &Path) -> Result<(), RunError> {
        match self {
            Sink::Csv(file) => file.writer().write_all(rows).map_err(|source| {
                RunError::runtime(OutputError::Io {
                    path: path.to_path_buf(),
                    source,
                })
            }),
            Sink::Npy(w) => w.rows(rows).map_err(RunError::runtime),
        }
    }

    fn commit(self) -> Result<(), RunError> {
        match self {
            Sink::Csv(f) => f.commit().map_err(RunError::runtime),
            Sink::Npy(w) => w.commit().map_err(RunError::runtime),
        }
    }
}

/// Whether `path` names a .npy file (rows go there as float64).
pub fn is_npy(path: &Path) -> bool {
    Format::of(path) == Format::Npy
}

/// One file of rows: where they go and what kind of rows they are.
struct RowFile {
    sink: Sink,
    path: PathBuf,
    kind: &'static str,
}

impl RowFile {
    fn open(path: &Path, kind: &'static str, columns: &Columns) -> Result<Self, RunError> {
        Ok(RowFile {
            sink: Sink::open(path, columns)?,
            path: path.to_path_buf(),
            kind,
        })
    }

    /// The file kind as a run directory's chunk files name it: CSV text
    /// (`summary`), or .npy rows as raw float64 (`summary.f8`).
    fn chunk_kind(&self) -> String {
        match Format::of(&self.path) {
            Format::Csv => self.kind.to_string(),
            Format::Npy => format!("{}.f8", self.kind),
        }
    }
}

/// What a sweep's rows carry besides the common columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SummaryExtras {
    /// A `direction` column (continuation runs).
    pub continuation: bool,
    /// A `lyapunov` column.
    pub lyapunov: bool,
    /// The Floquet columns ([`with_multiplier_columns`]).
    pub multipliers: bool,
}

/// What a sweep's rows are and how each lane is classified: the one
/// description both row sinks ([`SweepWriter`], [`RowTables`]) are built
/// from.
#[derive(Clone, Copy, Debug)]
pub struct RowSpec<'a> {
    /// The coordinate columns, first in every row (`f`, or `f`, `w`).
    pub coords: &'a [&'a str],
    /// The period tolerance lanes are classified with.
    pub tol: PeriodTolerance,
    /// Sampled periods per lane (`--samples`).
    pub sampled_periods: u32,
    /// The columns besides the common ones.
    pub extra: SummaryExtras,
}

impl RowSpec<'_> {
    /// The summary columns: [`summary_columns`], then the Floquet columns
    /// when asked.
    pub fn summary_columns(&self) -> Columns {
        let c = summary_columns(self.coords, self.extra.continuation, self.extra.lyapunov);
        if self.extra.multipliers {
            with_multiplier_columns(c)
        } else {
            c
        }
    }

    /// The sample columns ([`sample_columns`]).
    pub fn sample_columns(&self) -> Columns {
        sample_columns(self.coords, self.extra.continuation)
    }
}

/// A sweep's sample and summary rows, encoded lane by lane (each table in
/// its own [`Format`]) into buffers that a [`RowSink`] takes chunk by
/// chunk: the one place a lane becomes rows, whichever sink keeps them.
pub struct LaneRows {
    samples: Option<RowEncoder>,
    summary: Option<RowEncoder>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    extra: SummaryExtras,
    not_ok: usize,
}

impl LaneRows {
    /// The tables of `spec` asked for: sample rows in `samples`' format,
    /// summary rows in `summary`'s (None: not kept).
    pub fn new(spec: &RowSpec, samples: Option<Format>, summary: Option<Format>) -> Self {
        LaneRows {
            samples: samples.map(|f| RowEncoder::new(spec.sample_columns(), f)),
            summary: summary.map(|f| RowEncoder::new(spec.summary_columns(), f)),
            tol: spec.tol,
            sampled_periods: spec.sampled_periods,
            extra: spec.extra,
            not_ok: 0,
        }
    }

    fn tables_mut(&mut self) -> impl Iterator<Item = &mut RowEncoder> {
        [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
    }

    /// Appends one lane's rows: its samples if it ended inside the
    /// model's domain, and its summary (only a status if it did not), with
    /// its walk's direction and its orbit's Floquet data where the columns
    /// ask for them.
    pub fn lane(
        &mut self,
        coords: &[f64],
        lane: usize,
        r: &LaneResult,
        direction: Option<Direction>,
        floquet: Option<&crate::stability::Floquet>,
    ) {
        let status = r.status();
        if status != Status::Ok {
            self.not_ok += 1;
        }
        let continuation = self.extra.continuation;
        if let Some(rows) = self.samples.as_mut()
            && status == Status::Ok
        {
            for s in &r.samples {
                lane_prefix(rows, coords, lane);
                rows.count(s.k);
                rows.float(s.x);
                rows.float(s.y);
                rows.code(s.mode);
                if continuation {
                    direction_cell(rows, direction);
                }
                rows.end_row();
            }
        }
        if self.summary.is_some() {
            let sum = if status == Status::Ok {
                LaneSummary::new(
                    &r.samples,
                    &r.stats,
                    status,
                    self.sampled_periods,
                    &self.tol,
                )
            } else {
                LaneSummary::with_period(0, &r.stats, status, self.sampled_periods)
            };
            let lyapunov = r.lyapunov.filter(|_| status == Status::Ok);
            let floquet = floquet.filter(|_| sum.period > 0);
            self.summary_row(coords, lane, &sum, direction, lyapunov, floquet);
        }
    }

    /// Whether summary rows are all these rows hold per lane, and what they
    /// are classified with: the chunk loop may then ask the engine for
    /// summaries alone ([`crate::sweep::LaneEngine::summarise`]). Not with
    /// sample rows, Lyapunov exponents, continuation directions or
    /// multipliers, which need the lanes' results.
    pub fn summary_only(&self) -> Option<PeriodTolerance> {
        let SummaryExtras {
            continuation,
            lyapunov,
            multipliers,
        } = self.extra;
        (self.summary.is_some()
            && self.samples.is_none()
            && !lyapunov
            && !continuation
            && !multipliers)
            .then_some(self.tol)
    }

    /// The tolerance periods are found with, when the summary rows carry
    /// Floquet multipliers.
    pub fn multipliers(&self) -> Option<PeriodTolerance> {
        (self.extra.multipliers && self.summary.is_some()).then_some(self.tol)
    }

    /// Appends the summary row of a lane summarised by the engine (a
    /// [`LaneRows::summary_only`] table).
    pub fn summary_lane(&mut self, coords: &[f64], lane: usize, sum: &LaneSummary) {
        if sum.status != Status::Ok {
            self.not_ok += 1;
        }
        self.summary_row(coords, lane, sum, None, None, None);
    }

    /// One summary row: the lane's coordinates and index, its summary (only
    /// a status if it did not end ok), direction and exponent as the
    /// columns ask.
    fn summary_row(
        &mut self,
        coords: &[f64],
        lane: usize,
        sum: &LaneSummary,
        direction: Option<Direction>,
        lyapunov: Option<f64>,
        floquet: Option<&crate::stability::Floquet>,
    ) {
        let extra = self.extra;
        let Some(rows) = self.summary.as_mut() else {
            return;
        };
        lane_prefix(rows, coords, lane);
        if sum.status == Status::Ok {
            rows.count(u64::from(sum.period));
            rows.float(sum.stick_fraction);
            rows.float(sum.above_fraction);
            rows.float(sum.stick_episodes);
        } else {
            // A lane outside the model's domain has no numbers, only a status.
            for _ in 0..4 {
                rows.empty();
            }
        }
        rows.code(sum.status);
        if extra.continuation {
            direction_cell(rows, direction);
        }
        if extra.lyapunov {
            match lyapunov {
                Some(l) => rows.float(l),
                None => rows.empty(),
            }
        }
        if extra.multipliers {
            multiplier_cells(rows, floquet);
        }
        rows.end_row();
    }

    /// The rows encoded since the last take, one buffer per table (samples,
    /// then summary, those kept), emptied.
    pub fn take(&mut self) -> Vec<Vec<u8>> {
        self.tables_mut().map(RowEncoder::take).collect()
    }

    /// Lanes that left the model's domain so far (their rows carry only a
    /// status).
    pub fn not_ok(&self) -> usize {
        self.not_ok
    }

    /// The sample table's columns, if it is kept.
    pub fn sample_table(&self) -> Option<&Columns> {
        self.samples.as_ref().map(RowEncoder::columns)
    }

    /// The summary table's columns, if it is kept.
    pub fn summary_table(&self) -> Option<&Columns> {
        self.summary.as_ref().map(RowEncoder::columns)
    }
}

/// The cells that name a lane: its coordinates, then its index.
fn lane_prefix(rows: &mut RowEncoder, coords: &[f64], lane: usize) {
    for &c in coords {
        rows.float(c);
    }
    rows.count(lane as u64);
}

/// A `direction` cell: the walk's direction, empty outside a walk.
fn direction_cell(rows: &mut RowEncoder, direction: Option<Direction>) {
    match direction {
        Some(d) => rows.code(d),
        None => rows.empty(),
    }
}

/// Where a [`RowSink`]'s finished rows go, one buffer per table in
/// [`LaneRows::take`]'s order.
pub trait RowDestination {
    /// The tables' kinds as a run directory's chunk files name them.
    fn kinds(&self) -> Vec<String>;

    /// Goes on with finished rows, one buffer per table.
    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError>;
}

/// A sweep's rows ([`LaneRows`]) and where they go: the chunk loop's and
/// the continuation walk's [`super::LaneSink`] for every row output.
pub struct RowSink<D> {
    /// The rows, encoded lane by lane.
    pub rows: LaneRows,
    /// Where the finished rows go.
    pub out: D,
    /// The density grid (`--density`), filled by the engine
    /// ([`crate::sweep::LaneEngine::run_density`]) or, for continuation
    /// runs, lane by lane.
    pub density: Option<DensityGrid>,
}

/// The sample and summary files of a sweep (CSV, or .npy by the
/// extension): rows flushed per chunk into files that appear only when
/// the whole sweep succeeded (or into a run directory's chunk files).
pub struct RowFiles(Vec<RowFile>);

impl RowDestination for RowFiles {
    fn kinds(&self) -> Vec<String> {
        self.0.iter().map(RowFile::chunk_kind).collect()
    }

    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError> {
        for (f, bytes) in self.0.iter_mut().zip(rows) {
            f.sink.write(bytes, &f.path)?;
        }
        Ok(())
    }
}

/// Sample and summary rows of a sweep written to files ([`RowFiles`]).
pub type SweepWriter = RowSink<RowFiles>;

impl SweepWriter {
    /// Opens the sample and summary files asked for (CSV, or .npy by the
    /// extension), their columns ([`sample_columns`], [`summary_columns`])
    /// naming `spec.coords` first.
    pub fn new(
        samples: Option<&PathBuf>,
        summary: Option<&PathBuf>,
        spec: &RowSpec,
    ) -> Result<Self, RunError> {
        let rows = LaneRows::new(
            spec,
            samples.map(|p| Format::of(p)),
            summary.map(|p| Format::of(p)),
        );
        // The header goes straight into the file; buffers hold rows only, so
        // a chunk's bytes are the same whether it is computed or resumed.
        let mut files = Vec::new();
        if let (Some(p), Some(c)) = (samples, rows.sample_table()) {
            files.push(RowFile::open(p, "samples", c)?);
        }
        if let (Some(p), Some(c)) = (summary, rows.summary_table()) {
            files.push(RowFile::open(p, "summary", c)?);
        }
        Ok(RowSink {
            rows,
            out: RowFiles(files),
            density: None,
        })
    }

    /// Flushes and renames every file into place; the number of lanes that
    /// left the model's domain (their rows carry only a status).
    pub fn commit(mut self) -> Result<usize, RunError> {
        let rows = self.rows.take();
        self.out.append(&rows)?;
        for f in self.out.0 {
            f.sink.commit()?;
        }
        Ok(self.rows.not_ok())
    }
}

/// A sweep's sample and summary tables in memory, as float64 values row
/// after row: the rows of the `.npy` files a [`SweepWriter`] would write,
/// value for value (a mode, status or direction by its code, an empty
/// cell NaN).
#[derive(Default)]
pub struct RowTables {
    /// Sample values, if kept.
    pub samples: Option<Vec<f64>>,
    /// Summary values, if kept.
    pub summary: Option<Vec<f64>>,
}

impl RowDestination for RowTables {
    fn kinds(&self) -> Vec<String> {
        let kinds = [("samples.f8", &self.samples), ("summary.f8", &self.summary)];
        kinds
            .iter()
            .filter(|(_, t)| t.is_some())
            .map(|(k, _)| k.to_string())
            .collect()
    }

    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError> {
        let tables = [self.samples.as_mut(), self.summary.as_mut()];
        for (t, bytes) in tables.into_iter().flatten().zip(rows) {
            t.reserve(bytes.len() / 8);
            t.extend(
                bytes
                    .chunks_exact(8)
                    .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
            );
        }
        Ok(())
    }
}

/// A sweep's rows kept in memory ([`RowTables`]).
pub type MemoryRows = RowSink<RowTables>;

impl MemoryRows {
    /// The tables of `spec` asked for, in memory.
    pub fn new(spec: &RowSpec, samples: bool, summary: bool) -> Self {
        let format = |keep: bool| keep.then_some(Format::Npy);
        RowSink {
            rows: LaneRows::new(spec, format(samples), format(summary)),
            out: RowTables {
                samples: samples.then(Vec::new),
                summary: summary.then(Vec::new),
            },
            density: None,
        }
    }
}
