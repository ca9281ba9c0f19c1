//! `sdsweep figures`: every figure of the paper (being written).

use super::{CliError, FiguresArgs};

/// Writes every figure of the paper into `a.out`.
pub fn figures(a: &FiguresArgs) -> Result<(), CliError> {
    Err(CliError::Runtime(format!("figures into {}: not built yet", a.out.display())))
}
