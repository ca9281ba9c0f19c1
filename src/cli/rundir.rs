//! Runs that survive being killed and runs split across machines:
//! `--run-dir DIR` keeps every finished chunk as its own file (temporary
//! name, fsync, rename) with a checksum in `run.json`; `--resume` finishes a
//! killed run without recomputing its chunks; `--shard i/N` computes lanes
//! [i L / N, (i + 1) L / N) only; `sdsweep merge` joins shard outputs and
//! refuses gaps and doubles.

use super::CliError;
use crate::output::AtomicFile;
use crate::output::manifest::Manifest;
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// `i/N`: shard i (0-based) of N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard's index, 0 ..= count - 1.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s}: expected i/N with 0 <= i < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The lanes of this shard among `lanes`: deterministic contiguous ranges.
    pub fn lanes(&self, lanes: usize) -> Range<usize> {
        let (i, n) = (self.index as usize, self.count as usize);
        (i * lanes / n)..((i + 1) * lanes / n)
    }
}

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
    /// File kinds each chunk has (`samples`, `summary`).
    pub files: Vec<String>,
    /// Finished chunks.
    pub done: Vec<ChunkRecord>,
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
    pub fn open(dir: &Path, mut state: RunState, resume: bool) -> Result<RunDir, CliError> {
        let json = dir.join("run.json");
        if dir.exists() && !dir.is_dir() {
            return Err(CliError::Input(format!(
                "--run-dir {}: is a file; allowed: a directory",
                dir.display()
            )));
        }
        if json.exists() {
            if !resume {
                return Err(CliError::Input(format!(
                    "--run-dir {}: holds a run already; allowed: --resume to continue it, or a new directory",
                    dir.display()
                )));
            }
            let text = std::fs::read_to_string(&json).map_err(CliError::runtime)?;
            let old: RunState = serde_json::from_str(&text).map_err(|e| {
                CliError::Input(format!(
                    "--resume {}: run.json is not a sdsweep run state ({e})",
                    dir.display()
                ))
            })?;
            if old.command != state.command || old.sweep != state.sweep || old.files != state.files
            {
                return Err(CliError::Input(format!(
                    "--resume {}: the run directory holds another sweep; allowed: the same command and flags as the run that made it",
                    dir.display()
                )));
            }
            if old.engine != state.engine {
                return Err(CliError::Input(format!(
                    "--resume {}: the run was made on {}, this one runs on {}; allowed: the same --backend, --adapter and --precision",
                    dir.display(),
                    old.engine,
                    state.engine
                )));
            }
            state.plan = old.plan;
            let mut rd = RunDir {
                dir: dir.to_path_buf(),
                state,
            };
            for rec in old.done {
                if rd.verify(&rec) {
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
            return Err(CliError::Input(format!(
                "--resume {}: no such run directory; allowed: a --run-dir of an earlier run",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Runtime(format!("--run-dir {}: {e}", dir.display())))?;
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

    fn chunk_path(&self, chunk: usize, kind: &str) -> PathBuf {
        self.dir.join(format!("chunk-{chunk:06}.{kind}.csv"))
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

    /// Whether chunk `c` is finished.
    pub fn has(&self, c: usize) -> bool {
        self.state.done.iter().any(|r| r.chunk == c)
    }

    /// Writes chunk `c`'s files (one text per file kind) and records it.
    pub fn write_chunk(&mut self, c: usize, texts: &[&str]) -> Result<(), CliError> {
        let mut checksums = Vec::new();
        for (kind, text) in self.state.files.iter().zip(texts) {
            AtomicFile::write_all_now(&self.chunk_path(c, kind), text.as_bytes())
                .map_err(CliError::runtime)?;
            checksums.push(format!("{:016x}", fnv1a(text.as_bytes())));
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

    /// The text of chunk `c`'s file of `kind`.
    pub fn read_chunk(&self, c: usize, kind: &str) -> Result<String, CliError> {
        std::fs::read_to_string(self.chunk_path(c, kind)).map_err(CliError::runtime)
    }

    fn save(&self) -> Result<(), CliError> {
        let text = serde_json::to_string_pretty(&self.state).map_err(CliError::runtime)?;
        AtomicFile::write_all_now(&self.dir.join("run.json"), text.as_bytes())
            .map_err(CliError::runtime)
    }
}

/// `sdsweep merge --out FILE SHARD...`: the shards' rows, header once, in
/// shard order; refuses shards of different sweeps, a missing shard and a
/// shard given twice.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(), CliError> {
    crate::output::check_output_path("--out", out, &[], "a file path").map_err(CliError::input)?;
    if shards.is_empty() {
        return Err(CliError::Input(
            "merge: no shard files given; allowed: one file per shard".into(),
        ));
    }
    let mut parts: Vec<(Shard, &PathBuf, Manifest)> = Vec::new();
    for path in shards {
        let m = Manifest::read(&Manifest::path_for(path)).map_err(|e| {
            CliError::Input(format!(
                "merge: {}: no shard manifest beside it ({e})",
                path.display()
            ))
        })?;
        let shard = m.shard.ok_or_else(|| {
            CliError::Input(format!(
                "merge: {} is not a shard (its manifest has no --shard)",
                path.display()
            ))
        })?;
        parts.push((shard, path, m));
    }
    let first = &parts[0].2;
    let count = parts[0].0.count;
    for (shard, path, m) in &parts {
        if m.sweep != first.sweep || m.command != first.command || shard.count != count {
            return Err(CliError::Input(format!(
                "merge: {} belongs to another sweep than {}; allowed: shards of one sweep",
                path.display(),
                parts[0].1.display()
            )));
        }
    }
    let mut seen = vec![None; count as usize];
    for (shard, path, _) in &parts {
        if let Some(prev) = seen[shard.index as usize].replace(*path) {
            return Err(CliError::Input(format!(
                "merge: shard {}/{count} given twice ({} and {})",
                shard.index,
                prev.display(),
                path.display()
            )));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(CliError::Input(format!(
            "merge: shard {missing}/{count} is missing; allowed: all of 0..{count} exactly once"
        )));
    }
    let files: Vec<&PathBuf> = seen.iter().flatten().copied().collect();
    // A density grid (named so by its manifest) is a sum over the shards,
    // not a table whose rows join.
    let density = |(_, path, m): &(Shard, &PathBuf, Manifest)| {
        m.density
            .as_ref()
            .filter(|d| d.file.file_name() == path.file_name())
            .cloned()
    };
    let grids: Vec<_> = parts.iter().map(density).collect();
    let shape =
        |g: &crate::output::manifest::DensityOutput| (g.width, g.height, g.param_range, g.x_range);
    if let Some(first_grid) = &grids[0] {
        if let Some(i) = grids
            .iter()
            .position(|g| g.as_ref().map(shape) != Some(shape(first_grid)))
        {
            return Err(CliError::Input(format!(
                "merge: {} is not a density grid of {}'s shape and ranges; allowed: the density grids of one sweep's shards",
                parts[i].1.display(),
                parts[0].1.display()
            )));
        }
        return merge_density(out, &files, first_grid);
    }
    if let Some(i) = grids.iter().position(Option::is_some) {
        return Err(CliError::Input(format!(
            "merge: {} is a density grid and {} is not; allowed: files of one kind",
            parts[i].1.display(),
            parts[0].1.display()
        )));
    }
    if out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
    {
        return merge_npy(out, &files);
    }
    let mut text = String::new();
    for (i, path) in seen.iter().flatten().enumerate() {
        let body = std::fs::read_to_string(path)
            .map_err(|e| CliError::Runtime(format!("{}: {e}", path.display())))?;
        let (header, rows) = body.split_once('\n').unwrap_or((body.as_str(), ""));
        if i == 0 {
            text.push_str(header);
            text.push('\n');
        }
        text.push_str(rows);
    }
    AtomicFile::write_all(out, text.as_bytes()).map_err(CliError::runtime)
}

/// The float64 rows of a .npy file written by sdsweep, and its column count.
fn read_npy(path: &Path) -> Result<(usize, Vec<u8>), CliError> {
    let bad = || {
        CliError::Input(format!(
            "merge: {} is not a float64 .npy matrix",
            path.display()
        ))
    };
    let b =
        std::fs::read(path).map_err(|e| CliError::Runtime(format!("{}: {e}", path.display())))?;
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err(bad());
    }
    let hlen = usize::from(u16::from_le_bytes([b[8], b[9]]));
    let header = b
        .get(10..10 + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(bad)?;
    if !header.contains("'descr': '<f8'") {
        return Err(bad());
    }
    let cols = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .and_then(|s| s.split(',').nth(1))
        .and_then(|c| c.trim().parse().ok())
        .ok_or_else(bad)?;
    Ok((cols, b[10 + hlen..].to_vec()))
}

/// Adds the density grids of shards (each H x W counts as float64).
fn merge_density(
    out: &Path,
    shards: &[&PathBuf],
    grid: &crate::output::manifest::DensityOutput,
) -> Result<(), CliError> {
    let mut sum = vec![0.0f64; grid.width * grid.height];
    for path in shards {
        let (cols, data) = read_npy(path)?;
        if cols != grid.width || data.len() != 8 * sum.len() {
            return Err(CliError::Input(format!(
                "merge: {} is not a {}x{} density grid; allowed: the density grids of one sweep's shards",
                path.display(),
                grid.width,
                grid.height
            )));
        }
        for (s, c) in sum.iter_mut().zip(data.chunks_exact(8)) {
            *s += f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        }
    }
    crate::output::npy::write_matrix(out, grid.height, grid.width, &sum).map_err(CliError::runtime)
}

/// Joins .npy shards: the same columns, rows in shard order.
fn merge_npy(out: &Path, shards: &[&PathBuf]) -> Result<(), CliError> {
    let mut w: Option<(usize, crate::output::npy::NpyWriter)> = None;
    for path in shards {
        let (cols, data) = read_npy(path)?;
        let (want, writer) = match w.as_mut() {
            Some((c, wr)) => (*c, wr),
            None => {
                let wr =
                    crate::output::npy::NpyWriter::create(out, cols).map_err(CliError::runtime)?;
                let (c, wr) = w.insert((cols, wr));
                (*c, wr)
            }
        };
        if cols != want {
            return Err(CliError::Input(format!(
                "merge: {} has {cols} columns, the first shard {want}; allowed: shards of one sweep",
                path.display()
            )));
        }
        let values: Vec<f64> = data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect();
        for row in values.chunks(cols.max(1)) {
            writer.row(row).map_err(CliError::runtime)?;
        }
    }
    match w {
        Some((_, wr)) => wr.commit().map_err(CliError::runtime),
        None => Err(CliError::Input("merge: no shard files given".into())),
    }
}
