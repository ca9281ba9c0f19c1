//! The JSON manifest written beside every output: what ran, on what, how
//! fast, so that a result can be traced and rerun.

use super::{AtomicFile, OutputError};
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Everything needed to know what produced a file and to run it again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// `sdsweep` and the crate version that wrote it.
    pub tool: String,
    /// The subcommand.
    pub command: String,
    /// The full command line (argv without the program name): rerunning it
    /// reproduces the run.
    pub args: Vec<String>,
    /// The sweep: parameters, axes, start, schedule.
    pub sweep: Option<SweepSpec>,
    /// `gpu` or `cpu`.
    pub backend: String,
    /// The adapter or CPU that ran the lanes.
    pub adapter: String,
    /// `f32` or `f64`.
    pub precision: String,
    /// Why the lanes ran in `precision`: `asked`, or the `--precision
    /// auto` rule that chose it (by adapter type).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision_reason: Option<String>,
    /// What the engine did: chunks, dispatches, submits, blocking waits,
    /// bytes uploaded and read back (zero counts on the CPU path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engine_stats: Option<crate::sweep::EngineStats>,
    /// RK4 steps per sampling period.
    pub steps_per_period: u32,
    /// Wall time of the run in seconds.
    pub wall_time_s: f64,
    /// Aligned lane-steps per second.
    pub lane_steps_per_s: f64,
    /// The files the run wrote.
    pub outputs: Vec<PathBuf>,
    /// The shard this run computed (`--shard i/N`), if any.
    #[serde(default)]
    pub shard: Option<crate::sweep::Shard>,
    /// The density grid the run wrote (`--density WxH --density-out`), if
    /// any: `merge` adds the grids of shards instead of joining rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<DensityOutput>,
    /// The byte size of each of `outputs`, in order, as written: `merge`
    /// refuses a shard that was truncated or appended to since.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub output_bytes: Vec<u64>,
    /// The shard files a `merge` joined into this output (`shard` is then
    /// none and the rate 0: no lane was computed by the merge).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<PathBuf>,
    /// Lanes this process computed, and lanes a `--resume` took from
    /// finished chunks of the run directory; the rate counts the computed
    /// ones only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lanes: Option<LaneCounts>,
    /// The atlas an `atlas` run computed (its values, starts and matching
    /// choices): `merge` matches its shards' values again with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atlas: Option<crate::sweep::atlas::AtlasSpec>,
}

/// How many lanes a run computed and how many it reused (`--resume`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LaneCounts {
    /// Lanes integrated by this process.
    pub computed: u64,
    /// Lanes read back from the run directory's finished chunks.
    pub reused: u64,
}

/// A density grid output: its file, shape and the ranges it bins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DensityOutput {
    /// The .npy file (rows: x bins, columns: parameter bins).
    pub file: PathBuf,
    /// Parameter bins.
    pub width: usize,
    /// x bins.
    pub height: usize,
    /// Parameter range of the columns.
    pub param_range: (f64, f64),
    /// x range of the rows.
    pub x_range: (f64, f64),
}

impl Manifest {
    /// The manifest path beside an output: `samples.csv` -> `samples.csv.manifest.json`.
    pub fn path_for(output: &Path) -> PathBuf {
        let mut name = output.as_os_str().to_owned();
        name.push(".manifest.json");
        PathBuf::from(name)
    }

    /// Writes the manifest beside `output`, atomically.
    pub fn write_beside(&self, output: &Path) -> Result<PathBuf, OutputError> {
        let path = Self::path_for(output);
        let mut text = serde_json::to_string_pretty(self).map_err(|e| OutputError::Io {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        text.push('\n');
        AtomicFile::write_all(&path, text.as_bytes())?;
        Ok(path)
    }

    /// The recorded byte size of `output`, if the manifest has one.
    pub fn bytes_of(&self, output: &Path) -> Option<u64> {
        // By file name: the manifest lies beside the file, and the run may
        // have named it relative to another working directory.
        let i = self
            .outputs
            .iter()
            .position(|o| o.file_name() == output.file_name())?;
        self.output_bytes.get(i).copied()
    }

    /// Reads a manifest.
    pub fn read(path: &Path) -> Result<Manifest, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a sdsweep manifest: {e}", path.display()))
    }
}

/// `sdsweep <version>`.
pub fn tool_version() -> String {
    format!("sdsweep {}", env!("CARGO_PKG_VERSION"))
}
