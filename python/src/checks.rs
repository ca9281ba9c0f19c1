//! The argument checks the CLI makes in `src/cli` before it calls the
//! library, mirrored with the same one-line messages (they name the CLI's
//! flags, which the Python keywords follow: `p_max` is `--p-max`). To move
//! into the library with the CLI's copy (`cli::linspace`, `cli::p_max`,
//! `cli::check_period_used`).

use crate::errors::{Failure, input};
use sdsweep::sweep::limits;

/// `n` evenly spaced values from `a` to `b` inclusive, checked as the
/// CLI's `A:B:N` is (`flag` names the option).
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, Failure> {
    if !a.is_finite() || !b.is_finite() {
        return Err(Failure::Input(format!(
            "{flag}: {a}..{b} is not finite; allowed: finite numbers"
        )));
    }
    if n == 0 {
        return Err(Failure::Input(format!("{flag}: N = 0; allowed: N >= 1")));
    }
    if n == 1 && a != b {
        return Err(Failure::Input(format!(
            "{flag}: N = 1 for the range {a}..{b} would run {a} only; \
             allowed: N >= 2 for a range, or a single value ({a}:{a}:1)"
        )));
    }
    if n > 1 && a == b {
        return Err(Failure::Input(format!(
            "{flag}: empty range {a}..{b} with N = {n}; allowed: A != B when N > 1"
        )));
    }
    let what = format!("{flag} N = {n}");
    limits::check_lanes(&what, &[n as u64]).map_err(|e| input(&e))?;
    limits::check_host_bytes(&what, n as u64, limits::AXIS_VALUE_BYTES, "values")
        .map_err(|e| input(&e))?;
    Ok(sdsweep::sweep::linspace(a, b, n))
}

/// Values given as a list (`--values a,b,c`): at least one, all finite.
pub fn values(v: Vec<f64>) -> Result<Vec<f64>, Failure> {
    if v.is_empty() {
        return Err(Failure::Input(
            "--values is empty; allowed: one or more numbers a,b,c".into(),
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Failure::Input(format!(
            "--values contains {x}; allowed: finite numbers"
        )));
    }
    limits::check_lanes(&format!("--values ({} values)", v.len()), &[v.len() as u64])
        .map_err(|e| input(&e))?;
    Ok(v)
}

/// `--samples` >= 1 and `--p-max` within samples / 2 (the default, 64,
/// capped there).
pub fn p_max(given: Option<u32>, samples: u32) -> Result<u32, Failure> {
    if samples == 0 {
        return Err(Failure::Input("--samples = 0; allowed: N >= 1".into()));
    }
    let most = samples / 2;
    match given {
        None => Ok(sdsweep::classify::DEFAULT_P_MAX.min(most).max(1)),
        Some(p) if p == 0 || p > most => Err(Failure::Input(format!(
            "--p-max = {p} with --samples {samples}; allowed: 1 ..= samples / 2 = {most}{}",
            if most == 0 {
                " (give --samples >= 2 to search periods)"
            } else {
                ""
            }
        ))),
        Some(p) => Ok(p),
    }
}

/// Refuses `--period T` where no lane has w = 0.
pub fn period_used(t: f64, some_w_zero: bool, w: f64) -> Result<(), Failure> {
    if some_w_zero {
        return Ok(());
    }
    Err(Failure::Input(format!(
        "--period {t}: --period is only for w = 0, where the forcing defines no period \
         (with --w {w} the period is 2 pi / w); allowed: --period with --w 0 (or a w sweep that includes 0), else leave it out"
    )))
}

/// [`sdsweep::sweep::SweepSpec::validate`], and `--period` only where some
/// lane has w = 0.
pub fn spec(spec: &sdsweep::sweep::SweepSpec, period: Option<f64>) -> Result<(), Failure> {
    use sdsweep::model::Param;
    use sdsweep::sweep::Axis;
    spec.validate().map_err(|e| input(&e))?;
    if let Some(t) = period {
        let w_axis = spec.axes.iter().find(|a| a.axis == Axis::Param(Param::W));
        let some_w_zero = match w_axis {
            Some(a) => a.values.contains(&0.0),
            None => spec.base.w == 0.0,
        };
        period_used(t, some_w_zero, spec.base.w)?;
    }
    Ok(())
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
