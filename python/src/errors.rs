//! Library errors as Python exceptions: bad input is a `ValueError`, a
//! failure while running a `RuntimeError`, each with the one line the CLI
//! prints after `sdsweep: ` (the error and the causes its text does not
//! already show). A `KeyboardInterrupt` raised between chunks is kept whole.

use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

/// Why a call failed, sorted as the CLI sorts exit codes (2 and 1), or the
/// Python exception a progress callback or a signal handler raised.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: `ValueError`.
    Input(String),
    /// A failure while running: `RuntimeError`.
    Runtime(String),
    /// An exception from Python (Ctrl-C, a progress callback's).
    Python(PyErr),
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::Input(m) => PyValueError::new_err(m),
            Failure::Runtime(m) => PyRuntimeError::new_err(m),
            Failure::Python(e) => e,
        }
    }
}

/// The error and its causes on one line, as the CLI's `one_line` prints
/// them (a mirror of `cli::one_line`, which lives in the binary).
pub fn one_line(e: &dyn std::error::Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": caused by ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Bad input from a library check.
pub fn input(e: &dyn std::error::Error) -> Failure {
    Failure::Input(one_line(e))
}

/// A runtime failure from the library.
pub fn runtime(e: &dyn std::error::Error) -> Failure {
    Failure::Runtime(one_line(e))
}

macro_rules! sorted {
    ($($t:ty),*) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Failure {
                if e.is_input() { input(&e) } else { runtime(&e) }
            }
        }
    )*};
}

sorted!(
    sdsweep::run::RunError,
    sdsweep::sweep::EngineError,
    sdsweep::engine::SelectError
);
