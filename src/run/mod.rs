//! Runs that survive being killed and runs split across machines: shard
//! and chunk plans, run directories with checksummed chunk files and their
//! `run.json` state, and `merge`, which joins shard outputs and refuses
//! gaps and doubles. `--shard i/N` computes lanes [i L / N, (i + 1) L / N).

mod atlas;
mod basin;
mod chunks;
mod continuation;
mod dir;
mod grid_text;
mod merge;
mod rows;
mod sink;

pub use crate::sweep::Shard;
pub use atlas::{
    atlas, atlas_columns, atlas_csv, atlas_metrics_csv, metrics_cells, metrics_columns,
    read_atlas_csv, run_atlas, write_atlas_csv, write_atlas_metrics, write_atlas_points,
};
pub use basin::{run_basin, write_basin_csv, write_basin_metrics};
pub use chunks::{ChunkEvent, ChunkOptions, ChunksDone, Job, run_chunks};
pub use continuation::{InLaneOrder, write_continuation};
pub use dir::{ChunkPlan, ChunkRecord, RunDir, RunState, fnv1a};
pub use merge::merge;
pub use rows::{
    LaneRows, MemoryRows, RowDestination, RowFiles, RowSink, RowSpec, RowTables, SummaryExtras,
    SweepWriter, is_npy, multiplier_cells, sample_columns, summary_columns,
    with_multiplier_columns,
};
pub use sink::LaneSink;

use crate::sweep::{BoxError, EngineError, SweepSpec, limits};
use std::path::PathBuf;

/// A run-directory or merge failure, sorted as the command line sorts its
/// exit codes: bad input (a flag, a directory or a shard that does not
/// fit) or a failure while running. Every variant's message is whole (it
/// shows its cause); the cause is also kept as the error's `source()`.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input: one line naming the flag or file and what is allowed.
    #[error("{0}")]
    Input(String),
    /// Bad input a check below refused (an output path): its error.
    #[error(transparent)]
    Refused(BoxError),
    /// A failure while running (I/O, JSON): its error.
    #[error(transparent)]
    Failed(BoxError),
    /// An I/O failure, and what was being done (`--run-dir DIR`).
    #[error("{context}: {source}")]
    Io {
        /// What failed, naming the flag or the file.
        context: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The engine failed (a spec it refuses is bad input).
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The engine failed in a chunk of a run directory, whose finished
    /// chunks are kept for `--resume`.
    #[error(
        "{source} (chunk {chunk}); the finished chunks are kept: rerun with --resume to continue {}",
        dir.display()
    )]
    Chunk {
        /// The chunk that failed.
        chunk: usize,
        /// The run directory.
        dir: PathBuf,
        /// The engine's error.
        source: EngineError,
    },
}

impl RunError {
    /// Wraps an error as bad input, keeping it as the source.
    pub fn input(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        RunError::Refused(Box::new(e))
    }

    /// Wraps an error as a runtime failure, keeping it as the source.
    pub fn runtime(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        RunError::Failed(Box::new(e))
    }

    /// An I/O failure while doing `context` (`--run-dir DIR`, a file).
    pub fn io(context: impl std::fmt::Display, source: std::io::Error) -> Self {
        RunError::Io {
            context: context.to_string(),
            source,
        }
    }

    /// Whether this is bad input (exit code 2 on the command line).
    pub fn is_input(&self) -> bool {
        match self {
            RunError::Input(_) | RunError::Refused(_) => true,
            RunError::Engine(e) => e.is_input(),
            RunError::Failed(_) | RunError::Io { .. } | RunError::Chunk { .. } => false,
        }
    }
}

/// Lanes per chunk as a run asks for them: `chunk_lanes` (`--chunk-lanes`)
/// when given, else as many as fit `max_memory_mib` MiB (`--max-memory`,
/// default [`limits::DEFAULT_CHUNK_MEMORY_MIB`]) by
/// [`limits::chunk_lanes_in`], counting the lanes' samples only where the
/// host holds them (`host_samples`: sample rows are written, or summaries
/// need the results); then checked against the host's memory
/// ([`limits::check_chunk`]). A density-only or summary-only sweep's
/// chunks are then hundreds of thousands of lanes: an engine call that a
/// GPU can fill.
pub fn chunk_size(
    chunk_lanes: Option<usize>,
    max_memory_mib: Option<u64>,
    spec: &SweepSpec,
    host_samples: bool,
) -> Result<usize, RunError> {
    let samples = spec.schedule.samples;
    let held = if host_samples { samples } else { 0 };
    let n = match (chunk_lanes, max_memory_mib) {
        (Some(0), _) => {
            return Err(RunError::Input("--chunk-lanes = 0; allowed: N >= 1".into()));
        }
        (Some(n), _) => n,
        (None, Some(0)) => {
            return Err(RunError::Input(
                "--max-memory 0: allowed: >= 1 (MiB)".into(),
            ));
        }
        (None, mib) => {
            limits::chunk_lanes_in(mib.unwrap_or(limits::DEFAULT_CHUNK_MEMORY_MIB), held)
        }
    };
    // One lane's samples must fit (an engine holds them while it runs the
    // lane), then the chunk's results as the host holds them.
    limits::check_chunk(1, 1, samples).map_err(RunError::input)?;
    limits::check_chunk(n, spec.lanes(), held).map_err(RunError::input)?;
    Ok(n)
}

/// The Floquet data of finished lanes (None for those without a period):
/// each lane's period found with `tol` over the schedule's samples, its
/// last sample refined by Newton on `sel`'s engine in `precision` (a run
/// asks [`crate::stability::refine_precision`] once, f64 where the engine
/// has it) ([`crate::stability::floquet`]).
pub fn lanes_floquet(
    sel: &crate::engine::Selected,
    schedule: &crate::integrate::Schedule,
    lanes: &[(crate::model::Params, &crate::integrate::LaneResult)],
    tol: &crate::classify::PeriodTolerance,
    precision: crate::sweep::Precision,
) -> Result<Vec<Option<crate::stability::Floquet>>, crate::sweep::EngineError> {
    use crate::stability::{NewtonOptions, Seed, floquet};
    let seeds: Vec<Seed> = lanes
        .iter()
        .map(|(p, r)| {
            let sum = crate::sweep::host_summary(r, schedule.samples, tol);
            Seed::of_lane(*p, r, sum.period)
        })
        .collect();
    let newton = NewtonOptions::for_precision(precision);
    floquet(sel.engine.as_ref(), precision, schedule, &seeds, &newton)
}

/// The error and its causes on one line: `X: caused by Y`, leaving out a
/// cause whose text the line already shows (the library's messages are
/// whole, so that `{e}` alone says everything), newlines folded.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_appends_a_cause_it_does_not_show_and_folds_lines() {
        #[derive(Debug, thiserror::Error)]
        #[error("reading run.json")]
        struct Outer(#[source] std::io::Error);
        let e = Outer(std::io::Error::other("disk gone\n  second line"));
        assert_eq!(
            one_line(&e),
            "reading run.json: caused by disk gone second line"
        );
    }
    use std::error::Error;

    #[test]
    fn run_errors_keep_their_causes_and_their_kind() {
        let io = std::io::Error::new(std::io::ErrorKind::PermissionDenied, "denied");
        let e = RunError::io("--run-dir /x", io);
        assert_eq!(e.to_string(), "--run-dir /x: denied");
        assert!(
            e.source()
                .unwrap()
                .downcast_ref::<std::io::Error>()
                .is_some()
        );
        assert!(!e.is_input());
        let e = RunError::Chunk {
            chunk: 2,
            dir: "/rd".into(),
            source: EngineError::gpu("device lost"),
        };
        assert!(e.to_string().starts_with("GPU: device lost (chunk 2); "));
        assert!(e.source().unwrap().downcast_ref::<EngineError>().is_some());
        let spec = RunError::from(EngineError::Spec("no lanes".into()));
        assert!(spec.is_input());
        let out = crate::output::OutputError::BadExtension {
            flag: "--out".into(),
            path: "a.txt".into(),
            allowed: "a .csv file",
        };
        let e = RunError::input(out);
        assert!(e.is_input());
        assert_eq!(
            e.to_string(),
            "--out a.txt: unsupported file type; allowed: a .csv file"
        );
    }

    #[test]
    fn one_memory_model_sizes_the_default_chunk_and_max_memory() {
        let spec = SweepSpec::one_param(
            crate::model::Params::default(),
            (0.12, 0.01),
            crate::model::Param::F,
            vec![0.1; 10],
            crate::integrate::Schedule::default(),
        );
        let default = limits::chunk_lanes_in(limits::DEFAULT_CHUNK_MEMORY_MIB, 100);
        assert_eq!(chunk_size(None, None, &spec, true).unwrap(), default);
        assert_eq!(
            chunk_size(None, Some(64), &spec, true).unwrap(),
            chunk_size(None, None, &spec, true).unwrap()
        );
        assert_eq!(chunk_size(Some(7), Some(1), &spec, true).unwrap(), 7);
        for (lanes, mib) in [(Some(0), None), (None, Some(0))] {
            assert!(chunk_size(lanes, mib, &spec, true).unwrap_err().is_input());
        }
        // Samples the host does not hold do not count: a density-only or
        // summary-only sweep of 1M lanes runs in at most 4 chunks.
        let bare = chunk_size(None, None, &spec, false).unwrap();
        assert_eq!(
            bare,
            limits::chunk_lanes_in(limits::DEFAULT_CHUNK_MEMORY_MIB, 0)
        );
        assert!(
            bare > 40 * default && bare >= (1 << 20) / 4,
            "{bare} vs {default}"
        );
    }
}
