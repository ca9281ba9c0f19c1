//! The argument checks: the library's (`sdsweep::sweep::checks`, the ones
//! the binary makes, with the same one-line messages), and the parameter
//! name as Python may spell it.

use crate::errors::Failure;
use sdsweep::sweep::checks as c;

/// [`c::linspace`]: the CLI's `A:B:N`, checked.
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, Failure> {
    Ok(c::linspace(flag, a, b, n)?)
}

/// [`c::values`]: a list of values, checked.
pub fn values(v: Vec<f64>) -> Result<Vec<f64>, Failure> {
    Ok(c::values(v)?)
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
pub fn param(name: &str) -> Result<sdsweep::model::Param, Failure> {
    sdsweep::model::Param::parse(name)
        .or_else(|| sdsweep::model::Param::parse(&name.replace('_', "-")))
        .ok_or_else(|| {
            Failure::Input(format!(
                "--vary {name}: unknown parameter; allowed: alpha, g1, mu-s, mu-k, v0, c, f, w"
            ))
        })
}
