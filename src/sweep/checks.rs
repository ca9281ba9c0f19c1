//! The checks a sweep's arguments pass before any lane runs, with the one
//! line each refusal prints (naming the command line's flag, which the
//! Python keywords follow: `p_max` is `--p-max`): the binary and the
//! Python package both call them, so a bad input reads the same from
//! either.

use super::{Axis, SweepSpec, limits};
use crate::model::Param;

/// A refused argument: one line naming it and what is allowed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl InputError {
    fn of(e: &dyn std::error::Error) -> Self {
        InputError(e.to_string())
    }
}

/// `n` evenly spaced values from `a` to `b` inclusive (an axis's `A:B:N`,
/// or `--from/--to/--lanes`), checked against the sweep size limits
/// before they are materialised; `flag` names the option in the message.
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, InputError> {
    if !a.is_finite() || !b.is_finite() {
        return Err(InputError(format!(
            "{flag}: {a}..{b} is not finite; allowed: finite numbers"
        )));
    }
    if n == 0 {
        return Err(InputError(format!("{flag}: N = 0; allowed: N >= 1")));
    }
    if n == 1 && a != b {
        let single = if flag.starts_with("--from") {
            format!("--values {a}")
        } else {
            format!("{a}:{a}:1")
        };
        return Err(InputError(format!(
            "{flag}: N = 1 for the range {a}..{b} would run {a} only; \
             allowed: N >= 2 for a range, or a single value ({single})"
        )));
    }
    if n > 1 && a == b {
        return Err(InputError(format!(
            "{flag}: empty range {a}..{b} with N = {n}; allowed: A != B when N > 1"
        )));
    }
    let what = if flag == "--from/--to/--lanes" {
        format!("--lanes {n}")
    } else {
        format!("{flag} N = {n}")
    };
    limits::check_lanes(&what, &[n as u64]).map_err(|e| InputError::of(&e))?;
    limits::check_host_bytes(&what, n as u64, limits::AXIS_VALUE_BYTES, "values")
        .map_err(|e| InputError::of(&e))?;
    Ok(super::linspace(a, b, n))
}

/// Values given as a list (`--values a,b,c`): at least one, all finite,
/// within the lane limit.
pub fn values(v: Vec<f64>) -> Result<Vec<f64>, InputError> {
    if v.is_empty() {
        return Err(InputError(
            "--values is empty; allowed: one or more numbers a,b,c".into(),
        ));
    }
    finite(&v)?;
    limits::check_lanes(&format!("--values ({} values)", v.len()), &[v.len() as u64])
        .map_err(|e| InputError::of(&e))?;
    Ok(v)
}

/// Refuses a value that is not finite (`--values contains inf`).
pub fn finite(v: &[f64]) -> Result<(), InputError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(InputError(format!(
            "--values contains {x}; allowed: finite numbers"
        ))),
        None => Ok(()),
    }
}

/// `--samples` >= 1, and `--p-max` within it: a period p is searched only
/// where 2p samples can show it, so p <= samples / 2. Not given, the
/// default (64) capped at samples / 2.
pub fn p_max(given: Option<u32>, samples: u32) -> Result<u32, InputError> {
    if samples == 0 {
        return Err(InputError("--samples = 0; allowed: N >= 1".into()));
    }
    let most = samples / 2;
    match given {
        None => Ok(crate::classify::DEFAULT_P_MAX.min(most).max(1)),
        Some(p) if p == 0 || p > most => Err(InputError(format!(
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

/// [`SweepSpec::validate`], and `--period` (`period`) only where some lane
/// has w = 0 (elsewhere T = 2 pi / w and the flag would be ignored).
pub fn spec(spec: &SweepSpec, period: Option<f64>) -> Result<(), InputError> {
    spec.validate().map_err(|e| InputError::of(&e))?;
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

/// Refuses `--period T` where no lane has w = 0.
pub fn period_used(t: f64, some_w_zero: bool, w: f64) -> Result<(), InputError> {
    if some_w_zero {
        return Ok(());
    }
    Err(InputError(format!(
        "--period {t}: --period is only for w = 0, where the forcing defines no period \
         (with --w {w} the period is 2 pi / w); allowed: --period with --w 0 (or a w sweep that includes 0), else leave it out"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_refusal_names_the_flag_and_what_is_allowed() {
        let e = linspace("--vary f", 0.0, 1.0, 1).unwrap_err().0;
        assert!(
            e.contains("allowed: N >= 2 for a range, or a single value (0:0:1)"),
            "{e}"
        );
        let e = linspace("--from/--to/--lanes", 0.0, 1.0, 1).unwrap_err().0;
        assert!(e.ends_with("(--values 0)"), "{e}");
        assert_eq!(linspace("--vary f", 0.0, 1.0, 3).unwrap(), [0.0, 0.5, 1.0]);
        assert!(values(vec![]).is_err());
        assert!(values(vec![1.0, f64::NAN]).unwrap_err().0.contains("NaN"));
        assert_eq!(p_max(None, 100), Ok(50));
        assert_eq!(p_max(None, 1000), Ok(64));
        assert!(
            p_max(Some(51), 100)
                .unwrap_err()
                .0
                .contains("samples / 2 = 50")
        );
        assert!(p_max(None, 0).unwrap_err().0.starts_with("--samples = 0"));
        assert!(period_used(6.0, false, 1.08).is_err());
        assert!(period_used(6.0, true, 0.0).is_ok());
    }
}
