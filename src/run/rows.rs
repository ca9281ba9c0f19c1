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

/// One file of rows: where they go, what kind of rows, and the rows of the
/// chunk under way, already encoded in the file's format.
struct RowFile {
    sink: Sink,
    path: PathBuf,
    kind: &'static str,
    rows: RowEncoder,
}

impl RowFile {
    fn open(
        path: Option<&PathBuf>,
        kind: &'static str,
        columns: Columns,
    ) -> Result<Option<Self>, RunError> {
        path.map(|p| {
            Ok(RowFile {
                sink: Sink::open(p, &columns)?,
                path: p.clone(),
                kind,
                rows: RowEncoder::new(columns, Format::of(p)),
            })
        })
        .transpose()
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

/// Sample and summary rows of a sweep: encoded per lane, in the format of
/// their file, into buffers flushed per chunk into files that appear only
/// when the whole sweep succeeded (or into a run directory's chunk files).
pub struct SweepWriter {
    samples: Option<RowFile>,
    summary: Option<RowFile>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    continuation: bool,
    lyapunov: bool,
    multipliers: bool,
    not_ok: usize,
    /// The density grid (`--density`), filled by the engine
    /// ([`crate::sweep::LaneEngine::run_density`]) or, for continuation runs, lane by lane.
    pub density: Option<DensityGrid>,
}

impl SweepWriter {
    /// Opens the sample and summary files asked for (CSV, or .npy by the
    /// extension), their columns ([`sample_columns`], [`summary_columns`])
    /// naming `coords` first; rows are classified with `tol` over
    /// `sampled_periods`, with a direction column for continuation runs and
    /// a Lyapunov column when asked.
    pub fn new(
        samples: Option<&PathBuf>,
        summary: Option<&PathBuf>,
        coords: &[&str],
        tol: PeriodTolerance,
        sampled_periods: u32,
        extra: SummaryExtras,
    ) -> Result<Self, RunError> {
        let SummaryExtras {
            continuation,
            lyapunov,
            multipliers,
        } = extra;
        let mut columns = summary_columns(coords, continuation, lyapunov);
        if multipliers {
            columns = with_multiplier_columns(columns);
        }
        // The header goes straight into the file; buffers hold rows only, so
        // a chunk's bytes are the same whether it is computed or resumed.
        Ok(SweepWriter {
            samples: RowFile::open(samples, "samples", sample_columns(coords, continuation))?,
            summary: RowFile::open(summary, "summary", columns)?,
            tol,
            sampled_periods,
            continuation,
            lyapunov,
            multipliers,
            not_ok: 0,
            density: None,
        })
    }

    /// The file kinds this writer has, as chunk files name them.
    pub fn kinds(&self) -> Vec<String> {
        self.files().map(RowFile::chunk_kind).collect()
    }

    fn files(&self) -> impl Iterator<Item = &RowFile> {
        [self.samples.as_ref(), self.summary.as_ref()]
            .into_iter()
            .flatten()
    }

    fn files_mut(&mut self) -> impl Iterator<Item = &mut RowFile> {
        [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
    }

    /// Appends one lane's rows: its samples if it ended inside the
    /// model's domain, and its summary (only a status if it did not), with
    /// its orbit's Floquet data where the columns ask for them.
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
        let prefix = |rows: &mut RowEncoder| {
            for &c in coords {
                rows.float(c);
            }
            rows.count(lane as u64);
        };
        let write_direction = |rows: &mut RowEncoder| match direction {
            Some(d) => rows.code(d),
            None => rows.empty(),
        };
        if let Some(f) = self.samples.as_mut()
            && status == Status::Ok
        {
            for s in &r.samples {
                prefix(&mut f.rows);
                f.rows.count(s.k);
                f.rows.float(s.x);
                f.rows.float(s.y);
                f.rows.code(s.mode);
                if self.continuation {
                    write_direction(&mut f.rows);
                }
                f.rows.end_row();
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

    /// Whether summary rows are all this writer writes per lane, and what
    /// they are classified with: the chunk loop may then ask the engine for
    /// summaries alone ([`crate::sweep::LaneEngine::summarise`]). Not with
    /// sample rows, Lyapunov exponents or continuation directions, which
    /// need the lanes' results.
    pub fn summary_only(&self) -> Option<PeriodTolerance> {
        (self.summary.is_some()
            && self.samples.is_none()
            && !self.lyapunov
            && !self.continuation
            && !self.multipliers)
            .then_some(self.tol)
    }

    /// The tolerance periods are found with, when the summary rows carry
    /// Floquet multipliers.
    pub fn multipliers(&self) -> Option<PeriodTolerance> {
        (self.multipliers && self.summary.is_some()).then_some(self.tol)
    }

    /// Appends the summary row of a lane summarised by the engine (a
    /// [`SweepWriter::summary_only`] writer).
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
        let (continuation, with_lyapunov) = (self.continuation, self.lyapunov);
        let with_multipliers = self.multipliers;
        let Some(f) = self.summary.as_mut() else {
            return;
        };
        let rows = &mut f.rows;
        for &c in coords {
            rows.float(c);
        }
        rows.count(lane as u64);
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
        if continuation {
            match direction {
                Some(d) => rows.code(d),
                None => rows.empty(),
            }
        }
        if with_lyapunov {
            match lyapunov {
                Some(l) => rows.float(l),
                None => rows.empty(),
            }
        }
        if with_multipliers {
            multiplier_cells(rows, floquet);
        }
        rows.end_row();
    }

    /// The rows encoded since the last flush, one buffer per file kind (in
    /// [`SweepWriter::kinds`] order), emptied.
    pub fn take(&mut self) -> Vec<Vec<u8>> {
        self.files_mut().map(|f| f.rows.take()).collect()
    }

    /// Appends finished rows (one buffer per kind, as [`SweepWriter::take`]
    /// gave them) to the files.
    pub fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError> {
        for (f, bytes) in self.files_mut().zip(rows) {
            f.sink.write(bytes, &f.path)?;
        }
        Ok(())
    }

    /// Writes the buffered rows out.
    pub fn flush(&mut self) -> Result<(), RunError> {
        for f in self.files_mut() {
            let bytes = f.rows.take();
            f.sink.write(&bytes, &f.path)?;
        }
        Ok(())
    }

    /// Flushes and renames every file into place; the number of lanes that
    /// left the model's domain (their rows carry only a status).
    pub fn commit(mut self) -> Result<usize, RunError> {
        self.flush()?;
        for f in [self.samples, self.summary].into_iter().flatten() {
            f.sink.commit()?;
        }
        Ok(self.not_ok)
    }

    /// Whether sample rows are written.
    pub fn has_samples(&self) -> bool {
        self.samples.is_some()
    }

    /// Whether summary rows are written.
    pub fn has_summary(&self) -> bool {
        self.summary.is_some()
    }
}
