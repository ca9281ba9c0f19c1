//! `sdsweep._sdsweep`: the Python bindings of the sdsweep library. Each
//! function translates its arguments into the library's specs, runs the
//! library with the GIL released, and hands back numpy arrays (moved, not
//! copied) and plain values; the Python package (`sdsweep/__init__.py`)
//! wraps them in result classes. Errors cross as `ValueError` (bad input)
//! or `RuntimeError` (a failure while running), with the library error's
//! own one-line message, the one the CLI prints after `sdsweep: `.

mod checks;
mod engines;
mod errors;
mod located;
mod sweeps;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdsweep::model::Params;

pub(crate) use errors::{Failure, input, runtime};

/// The eight parameters of eq. 34 in the order Python passes them:
/// alpha, g1, mu_s, mu_k, v0, c, f, w.
pub(crate) type ParamTuple = (f64, f64, f64, f64, f64, f64, f64, f64);

/// The options every sweep shares, as the Python package's `_Options`
/// hands them over (a dict; the keywords of its option groups): the
/// model, the start, the schedule, the engine and the chunking.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub(crate) struct Shared {
    /// alpha ... w.
    params: ParamTuple,
    /// (x0, y0).
    pub start: (f64, f64),
    /// (transient, samples, steps_per_period, period, p_max).
    schedule: (u32, u32, u32, Option<f64>, Option<u32>),
    /// (backend, precision, adapter).
    pub engine: (String, String, Option<String>),
    /// (chunk_lanes, max_memory in MiB).
    pub chunks: (Option<usize>, Option<u64>),
}

impl Shared {
    /// The model's parameters (unvalidated).
    pub fn params(&self) -> Params {
        params_of(self.params)
    }

    /// The schedule every lane runs (`cli::commands::schedule`).
    pub fn schedule(&self) -> sdsweep::integrate::Schedule {
        let (transient, samples, steps_per_period, period, _) = self.schedule;
        sdsweep::integrate::Schedule {
            user_period: period,
            ..sdsweep::integrate::Schedule::new(steps_per_period, transient, samples)
        }
    }

    /// Sampled periods per lane (`--samples`).
    pub fn samples(&self) -> u32 {
        self.schedule.1
    }

    /// The sampling period given for w = 0 (`--period`).
    pub fn period(&self) -> Option<f64> {
        self.schedule.3
    }

    /// The largest period searched, checked against the samples.
    pub fn p_max(&self) -> Result<u32, Failure> {
        checks::p_max(self.schedule.4, self.samples())
    }
}

/// The library's parameter struct from Python's tuple (unvalidated).
pub(crate) fn params_of(t: ParamTuple) -> Params {
    let (alpha, g1, mu_s, mu_k, v0, c, f, w) = t;
    Params {
        alpha,
        g1,
        mu_s,
        mu_k,
        v0,
        c,
        f,
        w,
    }
}

fn tuple_of(p: &Params) -> ParamTuple {
    (p.alpha, p.g1, p.mu_s, p.mu_k, p.v0, p.c, p.f, p.w)
}

/// The library's `Params::default()` (the paper's Fig. 12 case, f = 0).
#[pyfunction]
fn default_params() -> ParamTuple {
    tuple_of(&Params::default())
}

/// The library's `Params::fig12(f)`.
#[pyfunction]
fn fig12_params(f: f64) -> ParamTuple {
    tuple_of(&Params::fig12(f))
}

/// The library's `Schedule::default()`: (steps_per_period, transient, samples).
#[pyfunction]
fn default_schedule() -> (u32, u32, u32) {
    let s = sdsweep::integrate::Schedule::default();
    (s.steps_per_period, s.transient, s.samples)
}

/// The library's `sweep::linspace(a, b, n)` (the CLI's `A:B:N`).
#[pyfunction]
fn linspace<'py>(py: Python<'py>, a: f64, b: f64, n: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let v = checks::linspace("linspace", a, b, n)?;
    Ok(v.into_pyarray(py))
}

/// JSON text of a serde value (parsed on the Python side: floats in
/// round-trip precision, so the numbers are the CLI's `--format json`).
fn json(value: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| runtime(&e).into())
}

/// `devices`: the adapters as JSON rows (name, backend, device_type, f64).
#[pyfunction]
fn devices(py: Python<'_>) -> PyResult<String> {
    let rows = py.detach(sdsweep::gpu::list_adapters);
    let rows: Vec<serde_json::Value> = rows
        .into_iter()
        .map(|a| {
            serde_json::json!({
                "name": a.name, "backend": a.backend,
                "device_type": a.device_type, "f64": a.f64,
            })
        })
        .collect();
    json(&rows)
}

fn valid(p: Params) -> Result<Params, Failure> {
    p.validate().map_err(|e| input(&e))?;
    Ok(p)
}

/// `equilibria`: JSON rows as the CLI prints them.
#[pyfunction]
fn equilibria(params: ParamTuple) -> PyResult<String> {
    let p = valid(params_of(params))?;
    let closed = sdsweep::analysis::equilibria_closed_form(&p);
    let rows: Vec<serde_json::Value> = sdsweep::analysis::equilibria(&p)
        .into_iter()
        .map(|e| {
            let x_closed_form = closed
                .iter()
                .copied()
                .min_by(|u, v| (u - e.x).abs().total_cmp(&(v - e.x).abs()));
            serde_json::json!({
                "x": e.x,
                "x_closed_form": x_closed_form,
                "kind": e.kind,
                "eigenvalue_1_re": e.eigenvalues[0].0,
                "eigenvalue_1_im": e.eigenvalues[0].1,
                "eigenvalue_2_re": e.eigenvalues[1].0,
                "eigenvalue_2_im": e.eigenvalues[1].1,
            })
        })
        .collect();
    json(&rows)
}

/// `energies` (c = f = 0 as the CLI sets them): JSON.
#[pyfunction]
fn energies(params: ParamTuple) -> PyResult<String> {
    let p = valid(Params {
        c: 0.0,
        f: 0.0,
        ..params_of(params)
    })?;
    let e = sdsweep::analysis::energies(&p).map_err(|e| runtime(&e))?;
    json(&e)
}

/// `sliding-region`: the topology report (and the transitions up to
/// `transitions_to`) as JSON, and the region's mask (nt x nx, t slowest).
#[pyfunction]
#[pyo3(signature = (params, nx, nt, x_range, transitions_to=None))]
fn sliding_region<'py>(
    py: Python<'py>,
    params: ParamTuple,
    nx: usize,
    nt: usize,
    x_range: (f64, f64),
    transitions_to: Option<f64>,
) -> PyResult<(String, Bound<'py, PyArray1<bool>>)> {
    let p = valid(params_of(params))?;
    if p.w == 0.0 {
        return Err(Failure::Input(
            "--w = 0: the stick region is drawn over one forcing period; allowed: w > 0".into(),
        )
        .into());
    }
    if nx < 3 || nt < 3 {
        return Err(Failure::Input(format!("--nx {nx} --nt {nt}: allowed: each >= 3")).into());
    }
    let (lo, hi) = x_range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Failure::Input(format!(
            "{lo}:{hi}: expected A:B with finite A < B, e.g. -3:3"
        ))
        .into());
    }
    if let Some(f_hi) = transitions_to
        && !(f_hi.is_finite() && f_hi > 0.0)
    {
        return Err(
            Failure::Input(format!("--transitions-to {f_hi}: allowed: a finite F > 0")).into(),
        );
    }
    let (text, mask) = py.detach(|| -> Result<_, Failure> {
        use sdsweep::analysis as a;
        let grid = a::SlidingGrid {
            nx,
            nt,
            x_min: lo,
            x_max: hi,
        };
        let out = a::sliding_region_json(&p, &grid, transitions_to).map_err(|e| runtime(&e))?;
        let mask = a::sliding_region_mask(&p, (lo, hi), nx, nt);
        Ok((serde_json::to_string(&out).map_err(|e| runtime(&e))?, mask))
    })?;
    Ok((text, mask.into_pyarray(py)))
}

/// `orbit`: every step and mode switch from `transient` periods on, as
/// (t, x, y, mode code) arrays, and the final status's name.
#[pyfunction]
#[pyo3(signature = (params, x0, y0, periods, transient, steps_per_period, period=None))]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn orbit<'py>(
    py: Python<'py>,
    params: ParamTuple,
    x0: f64,
    y0: f64,
    periods: u32,
    transient: u32,
    steps_per_period: u32,
    period: Option<f64>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<u8>>,
    String,
)> {
    use sdsweep::integrate::{LaneState, Schedule, dense_orbit};
    let p = params_of(params);
    p.validate_start(x0, y0).map_err(|e| input(&e))?;
    if periods == 0 {
        return Err(Failure::Input("--periods = 0; allowed: N >= 1".into()).into());
    }
    let sched = Schedule {
        user_period: period,
        ..Schedule::new(steps_per_period, transient, periods)
    };
    sched.validate(&p).map_err(|e| input(&e))?;
    if let Some(t) = period {
        checks::period_used(t, p.w == 0.0, p.w)?;
    }
    let (t, x, y, mode, status) = py.detach(|| {
        let (mut t, mut x, mut y, mut mode) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let t_from = f64::from(transient) * sched.period(&p);
        let start = LaneState::start(&p, x0, y0);
        let state = dense_orbit(&p, &sched, start, t_from, |pt| {
            t.push(pt.t);
            x.push(pt.x);
            y.push(pt.y);
            mode.push(pt.mode.as_u32() as u8);
            Ok::<(), std::convert::Infallible>(())
        });
        let status = match state {
            Ok(s) => s.status.name().to_string(),
            Err(never) => match never {},
        };
        (t, x, y, mode, status)
    });
    Ok((
        t.into_pyarray(py),
        x.into_pyarray(py),
        y.into_pyarray(py),
        mode.into_pyarray(py),
        status,
    ))
}

/// A dict from (name, value) pairs.
pub(crate) fn dict<'py>(
    py: Python<'py>,
    items: Vec<(&str, Bound<'py, PyAny>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in items {
        d.set_item(k, v)?;
    }
    Ok(d)
}

#[pymodule]
fn _sdsweep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_function(wrap_pyfunction!(fig12_params, m)?)?;
    m.add_function(wrap_pyfunction!(default_schedule, m)?)?;
    m.add_function(wrap_pyfunction!(linspace, m)?)?;
    m.add_function(wrap_pyfunction!(devices, m)?)?;
    m.add_function(wrap_pyfunction!(equilibria, m)?)?;
    m.add_function(wrap_pyfunction!(energies, m)?)?;
    m.add_function(wrap_pyfunction!(sliding_region, m)?)?;
    m.add_function(wrap_pyfunction!(orbit, m)?)?;
    m.add_function(wrap_pyfunction!(sweeps::bifurcation, m)?)?;
    m.add_function(wrap_pyfunction!(sweeps::regime, m)?)?;
    m.add_function(wrap_pyfunction!(sweeps::basin, m)?)?;
    m.add_function(wrap_pyfunction!(located::bifurcations, m)?)?;
    m.add_function(wrap_pyfunction!(located::atlas, m)?)?;
    m.add_function(wrap_pyfunction!(engines::engine_info, m)?)?;
    m.add(
        "DEFAULT_MATCH_TOLERANCE",
        sdsweep::classify::labels::DEFAULT_MATCH_TOLERANCE,
    )?;
    m.add(
        "DEFAULT_MATCH_DISTANCE",
        sdsweep::atlas::DEFAULT_MATCH_DISTANCE,
    )?;
    m.add("DEFAULT_P_MAX", sdsweep::classify::DEFAULT_P_MAX)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
