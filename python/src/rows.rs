//! A sweep's rows in memory: the [`LaneSink`] the bindings hand to the
//! library's chunk loop. Each lane's sample and summary rows are encoded
//! by the library's [`RowEncoder`] in its .npy form (float64; a mode,
//! status or direction by its code, an empty field NaN), with the columns
//! the CLI's files have ([`sample_columns`], [`summary_columns`]), so the
//! arrays are the CLI's `.npy` outputs value for value.
//!
//! The row logic mirrors `run::SweepWriter::lane` / `summary_row`, which
//! write only to files; to move into the library as an in-memory
//! `SweepWriter` (then this file goes).

use crate::engines::Control;
use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::integrate::{LaneResult, Status};
use sdsweep::output::rows::{Columns, Format, RowEncoder};
use sdsweep::run::{
    LaneSink, RunError, multiplier_cells, sample_columns, summary_columns, with_multiplier_columns,
};
use sdsweep::stability::Floquet;
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::maps::Direction;

/// One table's rows: the encoder of the chunk under way and the float64
/// values of the chunks before it.
pub struct Table {
    rows: RowEncoder,
    /// Every finished row's values, row after row.
    pub values: Vec<f64>,
}

impl Table {
    fn new(columns: Columns) -> Self {
        Table {
            rows: RowEncoder::new(columns, Format::Npy),
            values: Vec::new(),
        }
    }

    /// The column names, in order.
    pub fn names(&self) -> Vec<String> {
        let c = self.rows.columns();
        (0..c.len()).map(|i| c_name(c, i)).collect()
    }

    fn flush(&mut self) {
        let bytes = self.rows.take();
        self.values.reserve(bytes.len() / 8);
        self.values.extend(
            bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
        );
    }
}

/// The name of column `i` (the CSV header's field).
fn c_name(c: &Columns, i: usize) -> String {
    let header = String::from_utf8_lossy(&c.csv_header()).into_owned();
    header
        .trim_end()
        .split(',')
        .nth(i)
        .unwrap_or_default()
        .to_string()
}

/// What a sweep's rows carry (`SweepWriter::new`'s arguments).
pub struct RowSpec<'a> {
    /// Coordinate columns (`f`, or `f`, `c`).
    pub coords: &'a [&'a str],
    /// Keep sample rows.
    pub samples: bool,
    /// Keep summary rows.
    pub summary: bool,
    /// Period tolerance.
    pub tol: PeriodTolerance,
    /// Sampled periods.
    pub sampled_periods: u32,
    /// A direction column.
    pub continuation: bool,
    /// A lyapunov column.
    pub lyapunov: bool,
    /// The Floquet columns.
    pub multipliers: bool,
}

/// A sweep's sample and summary rows, and its density grid, in memory.
pub struct ArraySink {
    /// Sample rows, if kept.
    pub samples: Option<Table>,
    /// Summary rows, if kept.
    pub summary: Option<Table>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    continuation: bool,
    lyapunov: bool,
    multipliers: bool,
    /// Lanes that left the model's domain.
    pub not_ok: usize,
    /// The density grid, if asked.
    pub density: Option<DensityGrid>,
    control: Control,
}

impl ArraySink {
    /// The rows `spec` asks for; a stop of `control` ends the sweep at the
    /// next chunk.
    pub fn new(spec: &RowSpec, density: Option<DensityGrid>, control: Control) -> Self {
        let mut columns = summary_columns(spec.coords, spec.continuation, spec.lyapunov);
        if spec.multipliers {
            columns = with_multiplier_columns(columns);
        }
        ArraySink {
            samples: spec
                .samples
                .then(|| Table::new(sample_columns(spec.coords, spec.continuation))),
            summary: spec.summary.then(|| Table::new(columns)),
            tol: spec.tol,
            sampled_periods: spec.sampled_periods,
            continuation: spec.continuation,
            lyapunov: spec.lyapunov,
            multipliers: spec.multipliers,
            not_ok: 0,
            density,
            control,
        }
    }

    /// One lane's rows (`SweepWriter::lane`).
    pub fn lane_rows(
        &mut self,
        coords: &[f64],
        lane: usize,
        r: &LaneResult,
        direction: Option<Direction>,
        floquet: Option<&Floquet>,
    ) {
        let status = r.status();
        if status != Status::Ok {
            self.not_ok += 1;
        }
        let continuation = self.continuation;
        if let Some(t) = self.samples.as_mut()
            && status == Status::Ok
        {
            let rows = &mut t.rows;
            for s in &r.samples {
                for &c in coords {
                    rows.float(c);
                }
                rows.count(lane as u64);
                rows.count(s.k);
                rows.float(s.x);
                rows.float(s.y);
                rows.code(s.mode);
                if continuation {
                    match direction {
                        Some(d) => rows.code(d),
                        None => rows.empty(),
                    }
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

    /// One summary row (`SweepWriter::summary_row`).
    fn summary_row(
        &mut self,
        coords: &[f64],
        lane: usize,
        sum: &LaneSummary,
        direction: Option<Direction>,
        lyapunov: Option<f64>,
        floquet: Option<&Floquet>,
    ) {
        let (continuation, with_lyapunov, with_multipliers) =
            (self.continuation, self.lyapunov, self.multipliers);
        let Some(t) = self.summary.as_mut() else {
            return;
        };
        let rows = &mut t.rows;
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

    /// Moves the rows encoded so far into the tables' values.
    pub fn flush_rows(&mut self) {
        for t in [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
        {
            t.flush();
        }
    }
}

impl LaneSink for ArraySink {
    fn kinds(&self) -> Vec<String> {
        let mut k = Vec::new();
        if self.samples.is_some() {
            k.push("samples.f8".to_string());
        }
        if self.summary.is_some() {
            k.push("summary.f8".to_string());
        }
        k
    }

    fn keeps_samples(&self) -> bool {
        self.samples.is_some() || self.summary.is_some()
    }

    fn lane(&mut self, coords: &[f64], lane: usize, r: &LaneResult) {
        self.lane_rows(coords, lane, r, None, None);
    }

    fn multipliers(&self) -> Option<PeriodTolerance> {
        (self.multipliers && self.summary.is_some()).then_some(self.tol)
    }

    fn lane_with_floquet(
        &mut self,
        coords: &[f64],
        lane: usize,
        r: &LaneResult,
        floquet: Option<&Floquet>,
    ) {
        self.lane_rows(coords, lane, r, None, floquet);
    }

    fn summary_only(&self) -> Option<PeriodTolerance> {
        (self.summary.is_some()
            && self.samples.is_none()
            && !self.lyapunov
            && !self.continuation
            && !self.multipliers)
            .then_some(self.tol)
    }

    fn summary(&mut self, coords: &[f64], lane: usize, s: &LaneSummary) {
        if s.status != Status::Ok {
            self.not_ok += 1;
        }
        self.summary_row(coords, lane, s, None, None, None);
    }

    fn take(&mut self) -> Vec<Vec<u8>> {
        [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
            .map(|t| t.rows.take())
            .collect()
    }

    fn append(&mut self, _rows: &[Vec<u8>]) -> Result<(), RunError> {
        // No run directory: chunks are never taken and appended back.
        Err(RunError::Input(
            "the Python bindings run without a run directory".into(),
        ))
    }

    fn flush(&mut self) -> Result<(), RunError> {
        self.flush_rows();
        if self.control.stopped() {
            return Err(Control::refusal().into());
        }
        Ok(())
    }

    fn density(&self) -> Option<&DensityGrid> {
        self.density.as_ref()
    }

    fn density_mut(&mut self) -> Option<&mut DensityGrid> {
        self.density.as_mut()
    }
}
