//! Library errors as Python exceptions: bad input is a `ValueError`, a
//! failure while running a `RuntimeError`, each with the one line the CLI
//! prints after `sdsweep: ` (the error and the causes its text does not
//! already show). A `KeyboardInterrupt` raised between chunks is kept whole.

use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use sdsweep::run::one_line;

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
