//! `bifurcations` (points located and named along a one-parameter sweep,
//! `stability::bifurcations::locate`) and `atlas` (every attractor of a
//! set of starts at each value, `run::run_atlas`), checked as
//! `src/cli/bifurcations.rs` and `src/cli/atlas.rs` check their flags. Both
//! hand back the library's own tables (`points_csv`, `atlas_csv`,
//! `atlas_metrics_csv`: the CLI's files, byte for byte), which the Python
//! side reads into columns, and the atlas's points as an array.

use crate::checks::Vary;
use crate::engines::{self, Control};
use crate::errors::{Failure, input};
use crate::{Shared, checks};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdsweep::run::Job;
use sdsweep::stability::bifurcations::{Options, Problem, locate, points_csv};
use sdsweep::sweep::SweepSpec;
use sdsweep::sweep::limits;
use sdsweep::sweep::maps::{Direction, continuation_runs};

fn direction(name: Option<&str>, flag: &str) -> Result<Option<Direction>, Failure> {
    match name {
        None => Ok(None),
        Some("up") => Ok(Some(Direction::Up)),
        Some("down") => Ok(Some(Direction::Down)),
        Some(other) => Err(Failure::Input(format!("{flag} {other}: allowed: up, down"))),
    }
}

/// `bifurcations`: the points CSV text (`--out points.csv`) and the coarse
/// sweep's lanes as (value, x, mode) sample rows for a diagram.
#[pyfunction]
#[pyo3(signature = (
    axis, o, continuation, runs, rel_tol
))]
pub fn bifurcations<'py>(
    py: Python<'py>,
    axis: Vary<'py>,
    o: Shared,
    continuation: Option<&str>,
    runs: Option<usize>,
    rel_tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (param, mut values) = checks::vary(&axis)?;
    values.sort_by(f64::total_cmp);
    values.dedup();
    if values.len() < 2 {
        return Err(Failure::Input(format!(
            "--vary {}: {} value; allowed: 2 or more (changes are found between neighbours)",
            param.name(),
            values.len()
        ))
        .into());
    }
    if !(rel_tol > 0.0 && rel_tol < 1.0) {
        return Err(Failure::Input(format!(
            "--rel-tol {rel_tol}: allowed: 0 < tol < 1 (relative width of the final bracket)"
        ))
        .into());
    }
    let p_max = o.p_max()?;
    let schedule = o.schedule();
    let spec = SweepSpec::one_param(o.params(), o.start, param, values, schedule);
    checks::spec(&spec, o.period())?;
    let runs = continuation_runs(runs, spec.lanes()).map_err(|e| input(&e))?;
    let walk = direction(continuation, "--continuation")?;
    let (chosen, said) = engines::select(py, &o.engine)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let (csv, coarse, refined) = engines::run(py, &control, None, || {
        let tol = sel.tolerance(p_max);
        let mut opts =
            Options::for_sweep(sel.precision, rel_tol, tol, walk, Some(runs), spec.lanes());
        let problem = Problem::of_sweep(&spec, param);
        let engine = sel.engine.as_ref();
        let refine =
            sdsweep::stability::refine_precision(engine, sel.precision, &problem.schedule)?;
        opts.refine = Some(refine);
        let found = locate(engine, sel.precision, &problem, &opts)?;
        let csv = points_csv(param.name(), &found.points);
        let mut coarse = Vec::new();
        for c in &found.coarse {
            for s in &c.result.samples {
                coarse.extend([c.value, s.x, f64::from(s.mode.as_u32())]);
            }
        }
        Ok((csv, coarse, refine.name()))
    })?;
    let out = PyDict::new(py);
    out.set_item("points_csv", csv)?;
    let n = coarse.len() / 3;
    out.set_item("coarse", PyArray1::from_vec(py, coarse).reshape([n, 3])?)?;
    out.set_item("refined_in", refined)?;
    engines::with_engine(py, out, &chosen, said)
}

/// `--starts K --x A:B --y A:B --seed S` as Python passes it.
type RandomStarts = (usize, (f64, f64), (f64, f64), u64);

/// The atlas's starts: `random` (K, x box, y box, seed) or a grid.
fn starts(
    random: Option<RandomStarts>,
    grid_x: Option<PyReadonlyArray1<'_, f64>>,
    grid_y: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<sdsweep::atlas::Starts> {
    use sdsweep::atlas::Starts;
    Ok(match (random, grid_x, grid_y) {
        (Some((count, x, y, seed)), None, None) => {
            if count == 0 {
                return Err(Failure::Input("--starts 0; allowed: K >= 1".into()).into());
            }
            for (flag, (lo, hi)) in [("--x", x), ("--y", y)] {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(Failure::Input(format!(
                        "{flag} {lo}:{hi}: expected A:B with finite A < B, e.g. -3:3"
                    ))
                    .into());
                }
            }
            Starts::Random { count, x, y, seed }
        }
        (None, Some(x), Some(y)) => Starts::Grid {
            x: checks::values(&x)?,
            y: checks::values(&y)?,
        },
        _ => {
            return Err(Failure::Input(
                "atlas needs its starts; allowed: a grid (x and y arrays) or starts=K with x=(A, B), y=(A, B)"
                    .into(),
            )
            .into());
        }
    })
}

/// `atlas`: the atlas CSV text (`--out atlas.csv`), the metrics CSV text
/// (`--metrics`) and the points (`--points points.npy`'s rows: value,
/// attractor, label, k, x, y).
#[pyfunction]
#[pyo3(signature = (
    axis, o, grid_x, grid_y, random, match_tol, match_distance, walk, progress
))]
#[allow(clippy::too_many_arguments)]
pub fn atlas<'py>(
    py: Python<'py>,
    axis: Vary<'py>,
    o: Shared,
    grid_x: Option<PyReadonlyArray1<'py, f64>>,
    grid_y: Option<PyReadonlyArray1<'py, f64>>,
    random: Option<RandomStarts>,
    match_tol: f64,
    match_distance: f64,
    walk: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use sdsweep::atlas::AtlasSpec;
    let (param, values) = checks::vary(&axis)?;
    let starts = starts(random, grid_x, grid_y)?;
    let k = starts.len();
    limits::check_lanes(
        &format!("atlas values by starts ({} x {k})", values.len()),
        &[values.len() as u64, k as u64],
    )
    .map_err(|e| input(&e))?;
    limits::check_host_bytes(
        &format!("atlas starts ({k} per value)"),
        k as u64,
        limits::BASIN_BYTES_PER_LANE,
        "starts",
    )
    .map_err(|e| input(&e))?;
    for (flag, v) in [
        ("--match-tol", match_tol),
        ("--match-distance", match_distance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(
                Failure::Input(format!("{flag} = {v}; allowed: a finite tolerance > 0")).into(),
            );
        }
    }
    let spec = AtlasSpec {
        params: o.params(),
        param,
        values,
        starts,
        schedule: o.schedule(),
        p_max: o.p_max()?,
        match_tol,
        match_distance,
        direction: direction(Some(walk), "--direction")?.unwrap_or(Direction::Up),
    };
    let sweep = spec.sweep();
    checks::spec(&sweep, o.period())?;
    let (chunk, options) = crate::sweeps::chunk_plan(o.chunks, &sweep, true)?;
    let (chosen, said) = engines::select(py, &o.engine)?;
    let control = Control::default();
    let sel = control.engine(&chosen);
    let (csv, metrics, points) = engines::run(py, &control, progress, || {
        let all = 0..spec.values.len();
        let events = &mut |e| control.event(e);
        let job = Job::new(&sel, chunk, &options).telling(events);
        let ran = sdsweep::run::run_atlas(&spec, all, job)?;
        let (atlas, _) = ran.ok_or_else(|| Failure::Runtime("the atlas did not run".into()))?;
        let mut points = Vec::new();
        for v in &atlas.values {
            for a in &v.attractors {
                for (k, (x, y)) in a.points.iter().enumerate() {
                    points.extend([v.value, a.id.into(), a.label.into(), k as f64, *x, *y]);
                }
            }
        }
        let csv = String::from_utf8_lossy(&sdsweep::run::atlas_csv(&atlas)).into_owned();
        let metrics =
            String::from_utf8_lossy(&sdsweep::run::atlas_metrics_csv(&atlas)).into_owned();
        Ok((csv, metrics, points))
    })?;
    let out = PyDict::new(py);
    out.set_item("atlas_csv", csv)?;
    out.set_item("metrics_csv", metrics)?;
    let n = points.len() / 6;
    out.set_item("points", PyArray1::from_vec(py, points).reshape([n, 6])?)?;
    engines::with_engine(py, out, &chosen, said)
}
