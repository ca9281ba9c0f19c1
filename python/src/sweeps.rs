//! The sweeps: `bifurcation`, `regime` and `basin`, each checked as the
//! CLI checks its flags (`src/cli/sweeps.rs`, `src/cli/basin.rs`), run
//! through the library's chunk loop (`run::run_chunks`, `run::run_basin`)
//! or continuation walk, and returned as numpy arrays.

use crate::engines::{self, Control};
use crate::errors::{Failure, input};
use crate::rows::{ArraySink, RowSpec, Table};
use crate::{ParamTuple, checks, dict, params_of};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdsweep::engine::Selected;
use sdsweep::integrate::{LaneResult, Schedule};
use sdsweep::run::ChunkOptions;
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::limits;
use sdsweep::sweep::maps::{BasinSpec, Continuation, Direction};
use sdsweep::sweep::{Axis, AxisValues, SweepSpec};

/// The schedule every lane runs (`cli::commands::schedule`).
fn schedule(steps_per_period: u32, transient: u32, samples: u32, period: Option<f64>) -> Schedule {
    Schedule {
        user_period: period,
        ..Schedule::new(steps_per_period, transient, samples)
    }
}

/// A table as a (rows, columns) float64 array, its values moved into
/// numpy (the reshape is a view), and its column names.
fn table<'py>(py: Python<'py>, t: Table) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let names = t.names();
    let cols = names.len().max(1);
    let rows = t.values.len() / cols;
    let a = PyArray1::from_vec(py, t.values).reshape([rows, cols])?;
    Ok((a.into_any(), names))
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
fn sink_items<'py>(py: Python<'py>, sink: ArraySink, out: &Bound<'py, PyDict>) -> PyResult<()> {
    out.set_item("not_ok", sink.not_ok)?;
    if let Some(t) = sink.samples {
        let (a, names) = table(py, t)?;
        out.set_item("samples", a)?;
        out.set_item("sample_columns", names)?;
    }
    if let Some(t) = sink.summary {
        let (a, names) = table(py, t)?;
        out.set_item("summary", a)?;
        out.set_item("summary_columns", names)?;
    }
    if let Some(d) = sink.density {
        density_items(py, d, out)?;
    }
    Ok(())
}

/// Lanes per chunk (`ScaleArgs::chunk`, without a run directory).
fn chunk(
    chunk_lanes: Option<usize>,
    max_memory: Option<u64>,
    spec: &SweepSpec,
    host_samples: bool,
) -> Result<usize, Failure> {
    Ok(sdsweep::run::chunk_size(
        chunk_lanes,
        max_memory,
        spec,
        host_samples,
    )?)
}

/// `bifurcation`: a one-parameter sweep into sample rows, summary rows and
/// a density grid, as `sdsweep bifurcation --out X.npy --summary Y.npy
/// --density WxH --density-out Z.npy` writes them.
#[pyfunction]
#[pyo3(signature = (
    vary, values, params, x0, y0, transient, samples, steps_per_period, period, p_max,
    backend, precision, adapter, multipliers, lyapunov, continuation, runs,
    keep_samples, keep_summary, density, x_range, chunk_lanes, max_memory, progress
))]
#[allow(clippy::too_many_arguments)]
pub fn bifurcation<'py>(
    py: Python<'py>,
    vary: &str,
    values: PyReadonlyArray1<'py, f64>,
    params: ParamTuple,
    x0: f64,
    y0: f64,
    transient: u32,
    samples: u32,
    steps_per_period: u32,
    period: Option<f64>,
    p_max: Option<u32>,
    backend: &str,
    precision: &str,
    adapter: Option<&str>,
    multipliers: bool,
    lyapunov: bool,
    continuation: Option<&str>,
    runs: Option<usize>,
    keep_samples: bool,
    keep_summary: bool,
    density: Option<(u32, u32)>,
    x_range: (f64, f64),
    chunk_lanes: Option<usize>,
    max_memory: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // The checks of `cli::sweeps::bifurcation_plan`, in its order.
    let param = checks::param(vary)?;
    let mut values = checks::values(values.as_slice()?.to_vec())?;
    let p_max = checks::p_max(p_max, samples)?;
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
    let base = params_of(params);
    let sched = schedule(steps_per_period, transient, samples, period);
    let mut spec = SweepSpec::one_param(base, (x0, y0), param, values, sched);
    spec.lyapunov = lyapunov;
    checks::spec(&spec, period)?;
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
    if let Some(r) = runs
        && (r == 0 || r > values.len())
    {
        return Err(Failure::Input(format!(
            "--runs = {r} with {} values; allowed: 1 ..= {} (one run walks at least one value)",
            values.len(),
            values.len()
        ))
        .into());
    }
    let runs = runs.unwrap_or_else(|| values.len().div_ceil(50).max(1));
    if directions.is_some() {
        limits::check_chunk(runs, runs, samples).map_err(|e| input(&e))?;
    }
    let host_samples = keep_samples || (keep_summary && lyapunov);
    let chunk = chunk(chunk_lanes, max_memory, &spec, host_samples)?;
    let (chosen, fell_back) = engines::select(py, backend, precision, adapter)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let rows = RowSpec {
        coords: &[param.name()],
        samples: keep_samples,
        summary: keep_summary,
        tol: sel.tolerance(p_max),
        sampled_periods: samples,
        continuation: directions.is_some(),
        lyapunov,
        multipliers,
    };
    let mut sink = ArraySink::new(&rows, grid, control.clone());
    let options = ChunkOptions {
        chunk_lanes,
        max_memory_given: max_memory.is_some(),
        ..ChunkOptions::default()
    };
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
    out.set_item(
        "engine",
        engines::describe(py, &chosen, fell_back.as_deref())?,
    )?;
    Ok(out)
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
    fn rows(&self, spec: &SweepSpec, sink: &mut ArraySink) -> Result<(), Failure> {
        let Some(dirs) = self.directions else {
            sdsweep::run::run_chunks(
                "bifurcation",
                self.sel,
                spec,
                0..spec.lanes(),
                self.chunk,
                self.options,
                sink,
                &[],
                &mut |e| self.control.event(e),
            )?;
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
            walk(&c, self.sel, sink, self.control)?;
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

/// Lanes of a walk held before they are written (`run::continuation`'s
/// `FLUSH_LANES`: with multipliers, the batch refined together).
const FLUSH_LANES: usize = 4096;

/// A continuation walk into `sink` (a mirror of
/// `run::write_continuation`, which writes into a `SweepWriter` only).
fn walk(
    c: &Continuation,
    sel: &Selected,
    sink: &mut ArraySink,
    control: &Control,
) -> Result<(), Failure> {
    use sdsweep::run::RunError;
    let refine = match sdsweep::run::LaneSink::multipliers(sink) {
        Some(tol) => Some((
            tol,
            sdsweep::stability::refine_precision(sel.engine.as_ref(), sel.precision, &c.schedule)?,
        )),
        None => None,
    };
    let mut held: Vec<(usize, LaneResult)> = Vec::new();
    let mut buffered = 0usize;
    c.run(sel.engine.as_ref(), sel.precision, |i, r| {
        if let Some(d) = sink.density.as_mut() {
            d.add_lane(c.values[i], r);
        }
        match refine {
            Some(_) => held.push((i, r.clone())),
            None => sink.lane_rows(&[c.values[i]], i, r, Some(c.direction), None),
        }
        control.event(sdsweep::run::ChunkEvent::Advance(1));
        buffered += 1;
        if buffered >= FLUSH_LANES {
            buffered = 0;
            write_held(c, sel, sink, refine, &mut held)?;
            sink.flush_rows();
        }
        Ok::<(), RunError>(())
    })?;
    write_held(c, sel, sink, refine, &mut held)?;
    sink.flush_rows();
    Ok(())
}

/// The held lanes of a walk with their orbits' Floquet data.
fn write_held(
    c: &Continuation,
    sel: &Selected,
    sink: &mut ArraySink,
    refine: Option<(
        sdsweep::classify::PeriodTolerance,
        sdsweep::sweep::Precision,
    )>,
    held: &mut Vec<(usize, LaneResult)>,
) -> Result<(), sdsweep::run::RunError> {
    let Some((tol, precision)) = refine else {
        return Ok(());
    };
    let lanes: Vec<(sdsweep::model::Params, &LaneResult)> = held
        .iter()
        .map(|(i, r)| (c.base.with(c.param, c.values[*i]), r))
        .collect();
    let floquet = sdsweep::run::lanes_floquet(sel, &c.schedule, &lanes, &tol, precision)?;
    for ((i, r), f) in held.iter().zip(&floquet) {
        sink.lane_rows(&[c.values[*i]], *i, r, Some(c.direction), f.as_ref());
    }
    held.clear();
    Ok(())
}

/// `regime`: a two-parameter map's summary rows, as `sdsweep regime --out
/// X.csv` writes them (lane = i1 + n1 i2).
#[pyfunction]
#[pyo3(signature = (
    vary1, values1, vary2, values2, params, x0, y0, transient, samples, steps_per_period,
    period, p_max, backend, precision, adapter, multipliers, lyapunov, chunk_lanes, max_memory,
    progress
))]
#[allow(clippy::too_many_arguments)]
pub fn regime<'py>(
    py: Python<'py>,
    vary1: &str,
    values1: PyReadonlyArray1<'py, f64>,
    vary2: &str,
    values2: PyReadonlyArray1<'py, f64>,
    params: ParamTuple,
    x0: f64,
    y0: f64,
    transient: u32,
    samples: u32,
    steps_per_period: u32,
    period: Option<f64>,
    p_max: Option<u32>,
    backend: &str,
    precision: &str,
    adapter: Option<&str>,
    multipliers: bool,
    lyapunov: bool,
    chunk_lanes: Option<usize>,
    max_memory: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (p1, p2) = (checks::param(vary1)?, checks::param(vary2)?);
    let v1 = checks::values(values1.as_slice()?.to_vec())?;
    let v2 = checks::values(values2.as_slice()?.to_vec())?;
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
    let p_max = checks::p_max(p_max, samples)?;
    let spec = SweepSpec {
        base: params_of(params),
        start: (x0, y0),
        axes: vec![
            AxisValues {
                axis: Axis::Param(p1),
                values: v1,
            },
            AxisValues {
                axis: Axis::Param(p2),
                values: v2,
            },
        ],
        starts: None,
        tangents: None,
        lyapunov,
        schedule: schedule(steps_per_period, transient, samples, period),
    };
    checks::spec(&spec, period)?;
    let chunk = chunk(chunk_lanes, max_memory, &spec, lyapunov)?;
    let (chosen, fell_back) = engines::select(py, backend, precision, adapter)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let rows = RowSpec {
        coords: &[p1.name(), p2.name()],
        samples: false,
        summary: true,
        tol: sel.tolerance(p_max),
        sampled_periods: samples,
        continuation: false,
        lyapunov,
        multipliers,
    };
    let mut sink = ArraySink::new(&rows, None, control.clone());
    let options = ChunkOptions {
        chunk_lanes,
        max_memory_given: max_memory.is_some(),
        ..ChunkOptions::default()
    };
    let sink = engines::run(py, &control, progress, || {
        let lanes = 0..spec.lanes();
        sdsweep::run::run_chunks(
            "regime",
            &sel,
            &spec,
            lanes,
            chunk,
            &options,
            &mut sink,
            &[],
            &mut |e| control.event(e),
        )?;
        Ok(sink)
    })?;
    let out = PyDict::new(py);
    sink_items(py, sink, &out)?;
    out.set_item(
        "engine",
        engines::describe(py, &chosen, fell_back.as_deref())?,
    )?;
    Ok(out)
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

/// `basin`: labels on the (x0, y0) grid, each cell's period, stick
/// fraction and status, the label table (JSON, as `--format json` prints
/// it) and the metrics row (`--metrics`'s columns).
#[pyfunction]
#[pyo3(signature = (
    x, y, params, transient, samples, steps_per_period, period, p_max, match_tol,
    backend, precision, adapter, chunk_lanes, max_memory, progress
))]
#[allow(clippy::too_many_arguments)]
pub fn basin<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    params: ParamTuple,
    transient: u32,
    samples: u32,
    steps_per_period: u32,
    period: Option<f64>,
    p_max: Option<u32>,
    match_tol: f64,
    backend: &str,
    precision: &str,
    adapter: Option<&str>,
    chunk_lanes: Option<usize>,
    max_memory: Option<u64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let x = checks::values(x.as_slice()?.to_vec())?;
    let y = checks::values(y.as_slice()?.to_vec())?;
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
    let p_max = checks::p_max(p_max, samples)?;
    if !(match_tol.is_finite() && match_tol > 0.0) {
        return Err(Failure::Input(format!(
            "--match-tol = {match_tol}; allowed: a finite tolerance > 0"
        ))
        .into());
    }
    let spec = BasinSpec {
        params: params_of(params),
        x,
        y,
        schedule: schedule(steps_per_period, transient, samples, period),
        p_max,
        match_tol,
    };
    let sweep = spec.sweep();
    checks::spec(&sweep, period)?;
    let chunk = chunk(chunk_lanes, max_memory, &sweep, true)?;
    let (chosen, fell_back) = engines::select(py, backend, precision, adapter)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let options = ChunkOptions {
        chunk_lanes,
        max_memory_given: max_memory.is_some(),
        ..ChunkOptions::default()
    };
    let (map, metrics, table) = engines::run(py, &control, progress, || {
        let ran =
            sdsweep::run::run_basin(&spec, &sel, chunk, &options, &[], &mut |e| control.event(e))?;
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
    out.set_item(
        "engine",
        engines::describe(py, &chosen, fell_back.as_deref())?,
    )?;
    Ok(out)
}
