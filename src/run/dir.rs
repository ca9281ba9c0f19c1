//! Run directories: `--run-dir DIR` keeps every finished chunk as its own
//! file (temporary name, fsync, rename) with a checksum in `run.json`;
//! `--resume` finishes a killed run without recomputing its chunks.
//! `Shard` and `ChunkPlan` are the deterministic lane plans both use.

use super::RunError;
use crate::output::AtomicFile;
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The chunks a lane range is cut into.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChunkPlan {
    /// Lanes computed.
    pub lanes: Range<usize>,
    /// Lanes per chunk.
    pub chunk: usize,
}

impl ChunkPlan {
    /// Number of chunks.
    pub fn count(&self) -> usize {
        self.lanes.len().div_ceil(self.chunk.max(1))
    }

    /// Lanes of chunk `c`.
    pub fn range(&self, c: usize) -> Range<usize> {
        let a = self.lanes.start + c * self.chunk;
        a..(a + self.chunk).min(self.lanes.end)
    }
}

/// 64-bit FNV-1a: a stable checksum of a chunk file's bytes.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// One finished chunk.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChunkRecord {
    /// Chunk index.
    pub chunk: usize,
    /// FNV-1a of each of its files, in `files` order, as hex.
    pub checksums: Vec<String>,
}

/// `run.json`: what the run directory holds and for which sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The subcommand.
    pub command: String,
    /// The sweep.
    pub sweep: SweepSpec,
    /// The chunking.
    pub plan: ChunkPlan,
    /// Engine identity: backend, adapter, precision; a resume must match it.
    pub engine: String,
    /// File kinds each chunk has (`samples`, `summary` as CSV text;
    /// `samples.f8`, `summary.f8` as the raw float64 rows of a .npy output;
    /// `density`).
    pub files: Vec<String>,
    /// Finished chunks.
    pub done: Vec<ChunkRecord>,
    /// Once the run's outputs are committed: those files. The chunk files
    /// are then removed (no second copy of the output is kept), and a
    /// `--resume` says the run is complete.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub complete: Option<Vec<PathBuf>>,
}

/// A run directory being written.
pub struct RunDir {
    dir: PathBuf,
    state: RunState,
}

impl RunDir {
    /// Opens `dir` for `state` (without `done`). A fresh directory is
    /// created; an existing one needs `resume`, must hold a run of the same
    /// sweep on the same engine, and keeps the chunks whose checksums hold.
    pub fn open(dir: &Path, mut state: RunState, resume: bool) -> Result<RunDir, RunError> {
        let json = dir.join("run.json");
        // Every file of a run directory is this run's: what a killed process
        // (kill -9) left half-written goes, a live one's stays.
        let (n, bytes) = crate::output::temp::remove_stale_in(dir, &|_| true);
        if n > 0 {
            eprintln!(
                "sdsweep: removed {n} temporary files ({bytes} bytes) of a killed run from {}",
                dir.display()
            );
        }
        if dir.exists() && !dir.is_dir() {
            return Err(RunError::Input(format!(
                "--run-dir {}: is a file; allowed: a directory",
                dir.display()
            )));
        }
        if json.exists() {
            if !resume {
                return Err(RunError::Input(format!(
                    "--run-dir {}: holds a run already; allowed: --resume to continue it, or a new directory",
                    dir.display()
                )));
            }
            let text = std::fs::read_to_string(&json).map_err(RunError::runtime)?;
            let old: RunState = serde_json::from_str(&text).map_err(|e| {
                RunError::Input(format!(
                    "--resume {}: run.json is not a sdsweep run state ({e})",
                    dir.display()
                ))
            })?;
            if old.command != state.command || old.sweep != state.sweep || old.files != state.files
            {
                return Err(RunError::Input(format!(
                    "--resume {}: the run directory holds another sweep; allowed: the same command and flags as the run that made it",
                    dir.display()
                )));
            }
            if old.engine != state.engine {
                return Err(RunError::Input(format!(
                    "--resume {}: the run was made on {}, this one runs on {}; allowed: the same --backend, --adapter and --precision",
                    dir.display(),
                    old.engine,
                    state.engine
                )));
            }
            state.plan = old.plan;
            state.complete = old.complete;
            let mut rd = RunDir {
                dir: dir.to_path_buf(),
                state,
            };
            for rec in old.done {
                // A finished run's chunk files are gone by design.
                if rd.state.complete.is_some() || rd.verify(&rec) {
                    rd.state.done.push(rec);
                } else {
                    eprintln!(
                        "sdsweep: chunk {} in {} fails its checksum; recomputing it",
                        rec.chunk,
                        dir.display()
                    );
                }
            }
            return Ok(rd);
        }
        if resume && !dir.exists() {
            return Err(RunError::Input(format!(
                "--resume {}: no such run directory; allowed: a --run-dir of an earlier run",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| RunError::io(format_args!("--run-dir {}", dir.display()), e))?;
        state.done.clear();
        let rd = RunDir {
            dir: dir.to_path_buf(),
            state,
        };
        rd.save()?;
        Ok(rd)
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The chunking (from the earlier run when resuming).
    pub fn plan(&self) -> &ChunkPlan {
        &self.state.plan
    }

    /// A kind with a dot names its file's extension (`summary.f8`); one
    /// without is CSV text (`summary` -> `chunk-000000.summary.csv`).
    fn chunk_path(&self, chunk: usize, kind: &str) -> PathBuf {
        let csv = if kind.contains('.') { "" } else { ".csv" };
        self.dir.join(format!("chunk-{chunk:06}.{kind}{csv}"))
    }

    fn verify(&self, rec: &ChunkRecord) -> bool {
        rec.checksums.len() == self.state.files.len()
            && self
                .state
                .files
                .iter()
                .zip(&rec.checksums)
                .all(|(kind, sum)| {
                    std::fs::read(self.chunk_path(rec.chunk, kind))
                        .is_ok_and(|b| format!("{:016x}", fnv1a(&b)) == *sum)
                })
    }

    /// The outputs of a run that finished, if it did.
    pub fn complete(&self) -> Option<&[PathBuf]> {
        self.state.complete.as_deref()
    }

    /// Records that the run's outputs are committed and removes the chunk
    /// files: the outputs are the only copy of the rows from now on.
    pub fn finish(&mut self, outputs: &[PathBuf]) -> Result<(), RunError> {
        self.state.complete = Some(outputs.to_vec());
        self.save()?;
        for c in 0..self.state.plan.count() {
            for kind in &self.state.files {
                let _ = std::fs::remove_file(self.chunk_path(c, kind));
            }
        }
        Ok(())
    }

    /// Whether chunk `c` is finished.
    pub fn has(&self, c: usize) -> bool {
        self.state.done.iter().any(|r| r.chunk == c)
    }

    /// Writes chunk `c`'s files (one per file kind: the bytes that go into
    /// the output) and records it.
    pub fn write_chunk(&mut self, c: usize, files: &[&[u8]]) -> Result<(), RunError> {
        let mut checksums = Vec::new();
        for (kind, bytes) in self.state.files.iter().zip(files) {
            AtomicFile::write_all_now(&self.chunk_path(c, kind), bytes)
                .map_err(RunError::runtime)?;
            checksums.push(format!("{:016x}", fnv1a(bytes)));
        }
        self.state.done.retain(|r| r.chunk != c);
        self.state.done.push(ChunkRecord {
            chunk: c,
            checksums,
        });
        self.save()?;
        // A test hook: die right after chunk k is safely on disk.
        if let Ok(k) = std::env::var("SDSWEEP_ABORT_AFTER_CHUNK")
            && k.trim().parse::<usize>().is_ok_and(|k| k == c)
        {
            eprintln!("sdsweep: SDSWEEP_ABORT_AFTER_CHUNK={c}: stopping as if killed");
            std::process::exit(1);
        }
        Ok(())
    }

    /// The bytes of chunk `c`'s file of `kind`.
    pub fn read_chunk(&self, c: usize, kind: &str) -> Result<Vec<u8>, RunError> {
        std::fs::read(self.chunk_path(c, kind)).map_err(RunError::runtime)
    }

    fn save(&self) -> Result<(), RunError> {
        let text = serde_json::to_string_pretty(&self.state).map_err(RunError::runtime)?;
        AtomicFile::write_all_now(&self.dir.join("run.json"), text.as_bytes())
            .map_err(RunError::runtime)
    }
}
