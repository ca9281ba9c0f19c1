//! The sweeps: `bifurcation`, `regime` and `basin`, each checked as the
//! CLI checks its flags (`src/cli/sweeps.rs`, `src/cli/basin.rs`), run
//! through the library's chunk loop (`run::run_chunks`, `run::run_basin`)
//! or continuation walk, and returned as numpy arrays.

use crate::checks::Vary;
use crate::engines::{self, Control};
use crate::errors::{Failure, input};
use crate::{Shared, checks, dict};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdsweep::engine::Selected;
use sdsweep::run::{ChunkOptions, Job, MemoryRows, RowSpec, SummaryExtras};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::limits;
use sdsweep::sweep::maps::{BasinSpec, Continuation, Direction, continuation_runs};
use sdsweep::sweep::{Axis, SweepSpec};

/// A table as a (rows, columns) float64 array, its values moved into
/// numpy (the reshape is a view), and its column names.
fn table<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    columns: &sdsweep::output::rows::Columns,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let cols = columns.len().max(1);
    let rows = values.len() / cols;
    let a = PyArray1::from_vec(py, values).reshape([rows, cols])?;
    Ok((a.into_any(), columns.names()))
}

/// The density grid's counts and stuck counts as (ny, nx) arrays.
fn density_items<'py>(py: Python<'py>, d: DensityGrid, out: &Bound<'py, PyDict>) -> PyResult<()> {
    let (nx, ny) = (d.nx, d.ny);
    out.set_item(
        "density",
        PyArray1::from_vec(py, d.counts).reshape([ny, nx])?,
    )?;
    out.set_item(
        "density_stuck",
        PyArray1::from_vec(py, d.stuck).reshape([ny, nx])?,
    )?;
    out.set_item("density_param_range", d.param_range)?;
    out.set_item("density_x_range", d.x_range)?;
    Ok(())
}

/// The rows of a finished sink into `out`.
fn sink_items<'py>(py: Python<'py>, sink: MemoryRows, out: &Bound<'py, PyDict>) -> PyResult<()> {
    out.set_item("not_ok", sink.rows.not_ok())?;
    let tables = [
        ("samples", "sample_columns", sink.out.samples),
        ("summary", "summary_columns", sink.out.summary),
    ];
    let columns = [sink.rows.sample_table(), sink.rows.summary_table()];
    for ((name, names_key, values), columns) in tables.into_iter().zip(columns) {
        if let (Some(v), Some(c)) = (values, columns) {
            let (a, names) = table(py, v, c)?;
            out.set_item(name, a)?;
            out.set_item(names_key, names)?;
        }
    }
    if let Some(d) = sink.density {
        density_items(py, d, out)?;
    }
    Ok(())
}

/// Lanes per chunk (`ScaleArgs::chunk`, without a run directory) and the
/// chunk loop's options.
pub(crate) fn chunk_plan(
    (chunk_lanes, max_memory): (Option<usize>, Option<u64>),
    spec: &SweepSpec,
    host_samples: bool,
) -> Result<(usize, ChunkOptions), Failure> {
    let chunk = sdsweep::run::chunk_size(chunk_lanes, max_memory, spec, host_samples)?;
    let options = ChunkOptions {
        chunk_lanes,
        max_memory_given: max_memory.is_some(),
        ..ChunkOptions::default()
    };
    Ok((chunk, options))
}

/// `bifurcation`: a one-parameter sweep into sample rows, summary rows and
/// a density grid, as `sdsweep bifurcation --out X.npy --summary Y.npy
/// --density WxH --density-out Z.npy` writes them.
#[pyfunction]
#[pyo3(signature = (
    axis, o, multipliers, lyapunov, continuation, runs,
    keep_samples, keep_summary, density, x_range, progress
))]
#[allow(clippy::too_many_arguments)]
pub fn bifurcation<'py>(
    py: Python<'py>,
    axis: Vary<'py>,
    o: Shared,
    multipliers: bool,
    lyapunov: bool,
    continuation: Option<&str>,
    runs: Option<usize>,
    keep_samples: bool,
    keep_summary: bool,
    density: Option<(u32, u32)>,
    x_range: (f64, f64),
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // The checks of `cli::sweeps::bifurcation_plan`, in its order.
    let (param, mut values) = checks::vary(&axis)?;
    let p_max = o.p_max()?;
    let directions: Option<&[Direction]> = match continuation {
        None => None,
        Some("up") => Some(&[Direction::Up]),
        Some("down") => Some(&[Direction::Down]),
        Some("both") => Some(&[Direction::Up, Direction::Down]),
        Some(other) => {
            return Err(
                Failure::Input(format!("--continuation {other}: allowed: up, down, both")).into(),
            );
        }
    };
    if directions.is_some() {
        // A walk goes through the values in order.
        values.sort_by(f64::total_cmp);
    }
    let keep_summary = keep_summary || multipliers;
    let base = o.params();
    let sched = o.schedule();
    let mut spec = SweepSpec::one_param(base, o.start, param, values, sched);
    spec.lyapunov = lyapunov;
    checks::spec(&spec, o.period())?;
    if !keep_samples && !keep_summary && density.is_none() {
        return Err(Failure::Input(
            "nothing to return: ask for samples=True, summary=True or density=(W, H)".into(),
        )
        .into());
    }
    let values = &spec.axes[0].values;
    let grid = match density {
        None => None,
        Some((w, h)) => Some(density_grid(w, h, values, x_range)?),
    };
    let runs = continuation_runs(runs, values.len()).map_err(|e| input(&e))?;
    if directions.is_some() {
        limits::check_chunk(runs, runs, o.samples()).map_err(|e| input(&e))?;
    }
    let host_samples = keep_samples || (keep_summary && lyapunov);
    let (chunk, options) = chunk_plan(o.chunks, &spec, host_samples)?;
    let (chosen, said) = engines::select(py, &o.engine)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let rows = RowSpec {
        coords: &[param.name()],
        tol: sel.tolerance(p_max),
        sampled_periods: o.samples(),
        extra: SummaryExtras {
            continuation: directions.is_some(),
            lyapunov,
            multipliers,
        },
    };
    let mut sink = MemoryRows::new(&rows, keep_samples, keep_summary);
    sink.density = grid;
    let run = Walks {
        sel: &sel,
        options: &options,
        chunk,
        directions,
        runs,
        control: &control,
    };
    let sink = engines::run(py, &control, progress, || {
        run.rows(&spec, &mut sink)?;
        Ok(sink)
    })?;
    let out = PyDict::new(py);
    sink_items(py, sink, &out)?;
    engines::with_engine(py, out, &chosen, said)
}

/// How a bifurcation's lanes run: through the chunk loop, or as
/// continuation walks in `directions`.
struct Walks<'a> {
    sel: &'a Selected,
    options: &'a ChunkOptions,
    chunk: usize,
    directions: Option<&'a [Direction]>,
    runs: usize,
    control: &'a Control,
}

impl Walks<'_> {
    /// Every lane of `spec` into `sink`.
    fn rows(&self, spec: &SweepSpec, sink: &mut MemoryRows) -> Result<(), Failure> {
        let Some(dirs) = self.directions else {
            let events = &mut |e| self.control.event(e);
            let job = Job::new(self.sel, self.chunk, self.options).telling(events);
            sdsweep::run::run_chunks("bifurcation", spec, 0..spec.lanes(), sink, job)?;
            return Ok(());
        };
        let total = (spec.lanes() * dirs.len()) as u64;
        self.control
            .total
            .store(total, std::sync::atomic::Ordering::Relaxed);
        let Axis::Param(param) = spec.axes[0].axis else {
            return Err(Failure::Runtime("a walk varies a parameter".into()));
        };
        for &direction in dirs {
            let c = Continuation {
                base: spec.base,
                start: spec.start,
                param,
                values: spec.axes[0].values.clone(),
                runs: self.runs,
                direction,
                schedule: spec.schedule,
                lyapunov: spec.lyapunov,
            };
            sdsweep::run::write_continuation(&c, self.sel, sink, &mut |n| {
                self.control.event(sdsweep::run::ChunkEvent::Advance(n))
            })?;
        }
        Ok(())
    }
}

/// The density grid of `--density WxH` (`cli::sweeps::density_grid`).
fn density_grid(
    w: u32,
    h: u32,
    values: &[f64],
    x_range: (f64, f64),
) -> Result<DensityGrid, Failure> {
    let bins = u64::from(w) * u64::from(h);
    if w == 0 || h == 0 || bins > 1 << 28 {
        return Err(Failure::Input(format!(
            "--density {w}x{h}: allowed: W, H >= 1 and W x H <= 2^28 bins"
        )));
    }
    let (lo, hi) = x_range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Failure::Input(format!(
            "{lo}:{hi}: expected A:B with finite A < B, e.g. -3:3"
        )));
    }
    limits::check_host_bytes(&format!("--density {w}x{h}"), bins, 24, "bins")
        .map_err(|e| input(&e))?;
    let plo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let phi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(DensityGrid::new(
        w as usize,
        h as usize,
        (plo, phi),
        x_range,
    ))
}

/// `regime`: a two-parameter map's summary rows, as `sdsweep regime --out
/// X.csv` writes them (lane = i1 + n1 i2).
#[pyfunction]
#[pyo3(signature = (
    axis1, axis2, o, multipliers, lyapunov, progress
))]
pub fn regime<'py>(
    py: Python<'py>,
    axis1: Vary<'py>,
    axis2: Vary<'py>,
    o: Shared,
    multipliers: bool,
    lyapunov: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // Both names before either's values, as the CLI checks them.
    let (vary1, vary2) = (axis1.0.as_str(), axis2.0.as_str());
    let (p1, p2) = (checks::param(vary1)?, checks::param(vary2)?);
    let (v1, v2) = (checks::values(&axis1.1)?, checks::values(&axis2.1)?);
    limits::check_lanes(
        &format!(
            "--vary {vary1} x --vary {vary2} ({} x {})",
            v1.len(),
            v2.len()
        ),
        &[v1.len() as u64, v2.len() as u64],
    )
    .map_err(|e| input(&e))?;
    if p1 == p2 {
        return Err(Failure::Input(format!(
            "--vary {p1} twice; allowed: two different parameters"
        ))
        .into());
    }
    let p_max = o.p_max()?;
    let mut spec = SweepSpec::two_params(o.params(), o.start, (p1, v1), (p2, v2), o.schedule());
    spec.lyapunov = lyapunov;
    checks::spec(&spec, o.period())?;
    let (chunk, options) = chunk_plan(o.chunks, &spec, lyapunov)?;
    let (chosen, said) = engines::select(py, &o.engine)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let rows = RowSpec {
        coords: &[p1.name(), p2.name()],
        tol: sel.tolerance(p_max),
        sampled_periods: o.samples(),
        extra: SummaryExtras {
            continuation: false,
            lyapunov,
            multipliers,
        },
    };
    let mut sink = MemoryRows::new(&rows, false, true);
    let sink = engines::run(py, &control, progress, || {
        let events = &mut |e| control.event(e);
        let job = Job::new(&sel, chunk, &options).telling(events);
        sdsweep::run::run_chunks("regime", &spec, 0..spec.lanes(), &mut sink, job)?;
        Ok(sink)
    })?;
    let out = PyDict::new(py);
    sink_items(py, sink, &out)?;
    engines::with_engine(py, out, &chosen, said)
}

/// Each basin cell's label, and its period, stick fraction (NaN off the
/// domain) and status code, as `write_basin_csv` writes them.
fn cell_arrays(map: &sdsweep::sweep::maps::BasinMap) -> (Vec<i32>, Vec<f64>, Vec<f64>, Vec<f64>) {
    use sdsweep::integrate::Status;
    let mut l = Vec::with_capacity(map.summaries.len());
    let (mut p, mut s, mut st) = (Vec::new(), Vec::new(), Vec::new());
    for (label, sum) in map.labelling.labels.iter().zip(&map.summaries) {
        l.push(*label);
        let ok = sum.status == Status::Ok;
        p.push(if ok { f64::from(sum.period) } else { f64::NAN });
        s.push(if ok { sum.stick_fraction } else { f64::NAN });
        st.push(f64::from(sum.status as u32));
    }
    (l, p, s, st)
}

/// The `--metrics` row: its column names and values (NaN where a metric
/// does not apply).
fn metrics_row(metrics: &sdsweep::atlas::ValueMetrics) -> (Vec<String>, Vec<f64>) {
    let mut m = sdsweep::output::rows::RowEncoder::new(
        sdsweep::run::metrics_columns(None),
        sdsweep::output::rows::Format::Npy,
    );
    sdsweep::run::metrics_cells(&mut m, Some(metrics));
    m.end_row();
    let header = sdsweep::run::metrics_columns(None).csv_header();
    let metric_names: Vec<String> = String::from_utf8_lossy(&header)
        .trim_end()
        .split(',')
        .map(str::to_string)
        .collect();
    let metric_values: Vec<f64> = m
        .take()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    (metric_names, metric_values)
}

/// `basin`: labels on the o.start grid, each cell's period, stick
/// fraction and status, the label table (JSON, as `--format json` prints
/// it) and the metrics row (`--metrics`'s columns).
#[pyfunction]
#[pyo3(signature = (
    x, y, o, match_tol, progress
))]
#[allow(clippy::too_many_arguments)]
pub fn basin<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    o: Shared,
    match_tol: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (x, y) = (checks::values(&x)?, checks::values(&y)?);
    let (nx, ny) = (x.len(), y.len());
    let cells = limits::check_lanes(
        &format!("basin --x by --y ({nx} x {ny})"),
        &[nx as u64, ny as u64],
    )
    .map_err(|e| input(&e))?;
    limits::check_host_bytes(
        &format!("basin {nx} x {ny}"),
        cells,
        limits::BASIN_BYTES_PER_LANE,
        "cells",
    )
    .map_err(|e| input(&e))?;
    let p_max = o.p_max()?;
    if !(match_tol.is_finite() && match_tol > 0.0) {
        return Err(Failure::Input(format!(
            "--match-tol = {match_tol}; allowed: a finite tolerance > 0"
        ))
        .into());
    }
    let spec = BasinSpec {
        params: o.params(),
        x,
        y,
        schedule: o.schedule(),
        p_max,
        match_tol,
    };
    let sweep = spec.sweep();
    checks::spec(&sweep, o.period())?;
    let (chunk, options) = chunk_plan(o.chunks, &sweep, true)?;
    let (chosen, said) = engines::select(py, &o.engine)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let (map, metrics, table) = engines::run(py, &control, progress, || {
        let events = &mut |e| control.event(e);
        let job = Job::new(&sel, chunk, &options).telling(events);
        let ran = sdsweep::run::run_basin(&spec, job)?;
        let (map, _) = ran.ok_or_else(|| Failure::Runtime("the basin did not run".into()))?;
        let metrics = sdsweep::atlas::ValueMetrics::of(&map.labelling.labels, nx, ny);
        let table =
            serde_json::to_string(&map.labelling.table()).map_err(|e| crate::runtime(&e))?;
        Ok((map, metrics, table))
    })?;
    let (labels, period, stick, status) = cell_arrays(&map);
    let (metric_names, metric_values) = metrics_row(&metrics);
    let grid = |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_vec(py, v).reshape([ny, nx])?.into_any())
    };
    let out = dict(
        py,
        vec![
            (
                "labels",
                PyArray1::from_vec(py, labels).reshape([ny, nx])?.into_any(),
            ),
            ("period", grid(period)?),
            ("stick_fraction", grid(stick)?),
            ("status", grid(status)?),
            ("x", map.x.into_pyarray(py).into_any()),
            ("y", map.y.into_pyarray(py).into_any()),
            ("table", table.into_pyobject(py)?.into_any()),
            ("metric_names", metric_names.into_pyobject(py)?.into_any()),
            ("metric_values", metric_values.into_pyarray(py).into_any()),
        ],
    )?;
    engines::with_engine(py, out, &chosen, said)
}
