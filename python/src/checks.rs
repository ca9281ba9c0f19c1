//! The argument checks: the library's (`sdsweep::sweep::checks`, the ones
//! the binary makes, with the same one-line messages), and the parameter
//! name as Python may spell it.

use crate::errors::Failure;
use numpy::PyReadonlyArray1;
use pyo3::PyResult;
use sdsweep::model::Param;
use sdsweep::sweep::checks as c;

/// One swept axis as Python passes it: the parameter's name and its values
/// (`--vary NAME values`).
pub type Vary<'py> = (String, PyReadonlyArray1<'py, f64>);

/// A [`Vary`] checked: the parameter, then its values.
pub fn vary(axis: &Vary<'_>) -> PyResult<(Param, Vec<f64>)> {
    let param = param(&axis.0)?;
    Ok((param, values(&axis.1)?))
}

/// [`c::linspace`]: the CLI's `A:B:N`, checked.
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, Failure> {
    Ok(c::linspace(flag, a, b, n)?)
}

/// [`c::values`]: an array of values, checked.
pub fn values(a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    Ok(c::values(a.as_slice()?.to_vec()).map_err(Failure::from)?)
}

/// [`c::p_max`]: `--samples` and `--p-max`, checked.
pub fn p_max(given: Option<u32>, samples: u32) -> Result<u32, Failure> {
    Ok(c::p_max(given, samples)?)
}

/// [`c::period_used`]: `--period` only where some lane has w = 0.
pub fn period_used(t: f64, some_w_zero: bool, w: f64) -> Result<(), Failure> {
    Ok(c::period_used(t, some_w_zero, w)?)
}

/// [`c::spec`]: the sweep validated, `--period` where it applies.
pub fn spec(spec: &sdsweep::sweep::SweepSpec, period: Option<f64>) -> Result<(), Failure> {
    Ok(c::spec(spec, period)?)
}

impl From<c::InputError> for Failure {
    fn from(e: c::InputError) -> Failure {
        Failure::Input(e.0)
    }
}

/// A parameter name as the CLI spells it (`mu-k`; `mu_k` accepted too).
pub fn param(name: &str) -> Result<Param, Failure> {
    Param::parse(name)
        .or_else(|| Param::parse(&name.replace('_', "-")))
        .ok_or_else(|| {
            Failure::Input(format!(
                "--vary {name}: unknown parameter; allowed: alpha, g1, mu-s, mu-k, v0, c, f, w"
            ))
        })
}
