//! Runs that survive being killed and runs split across machines: shard
//! and chunk plans, run directories with checksummed chunk files and their
//! `run.json` state, and `merge`, which joins shard outputs and refuses
//! gaps and doubles. `--shard i/N` computes lanes [i L / N, (i + 1) L / N).

mod chunks;
mod dir;
mod grid_text;
mod merge;
mod rows;

pub use crate::sweep::Shard;
pub use chunks::{ChunkEvent, ChunkOptions, ChunksDone, run_chunks};
pub use dir::{ChunkPlan, ChunkRecord, RunDir, RunState, fnv1a};
pub use merge::merge;
pub use rows::{SweepWriter, is_npy, sample_columns, summary_columns};

/// A run-directory or merge failure, sorted as the command line sorts its
/// exit codes: bad input (a flag, a directory or a shard that does not
/// fit) or a failure while running.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input: one line naming the flag or file and what is allowed.
    #[error("{0}")]
    Input(String),
    /// Something failed while running (I/O, the engine).
    #[error("{0}")]
    Runtime(String),
}

impl RunError {
    /// Wraps any displayable error as bad input.
    pub fn input(e: impl std::fmt::Display) -> Self {
        RunError::Input(e.to_string())
    }

    /// Wraps any displayable error as a runtime failure.
    pub fn runtime(e: impl std::fmt::Display) -> Self {
        RunError::Runtime(e.to_string())
    }
}

impl From<crate::sweep::EngineError> for RunError {
    fn from(e: crate::sweep::EngineError) -> Self {
        match e {
            // A spec the engine refuses before running is bad input.
            crate::sweep::EngineError::Spec(_) => RunError::Input(e.to_string()),
            _ => RunError::Runtime(e.to_string()),
        }
    }
}
