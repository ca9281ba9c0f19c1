//! The chunk loop: a sweep's lanes run chunk by chunk into a
//! [`LaneSink`] (a [`super::SweepWriter`], a basin's labeller), straight
//! into the files or through a run directory whose finished chunks survive
//! a kill and are skipped on resume.

use super::grid_text;
use super::sink::LaneSink;
use super::{ChunkPlan, RunDir, RunError, RunState};
use crate::engine::Selected;
use crate::sweep::SweepSpec;
use crate::sweep::density::DensityGrid;
use std::path::{Path, PathBuf};

/// How a sweep is cut and kept: the `--run-dir`, `--resume` and
/// `--chunk-lanes` / `--max-memory` choices.
#[derive(Debug, Clone, Default)]
pub struct ChunkOptions {
    /// The run directory, if the run keeps its chunks.
    pub run_dir: Option<PathBuf>,
    /// Continue the run in `run_dir`.
    pub resume: bool,
    /// Lanes per chunk as asked (a resume must ask the run's own).
    pub chunk_lanes: Option<usize>,
    /// Whether the chunk was sized from a memory budget: a run directory
    /// then keeps that chunk instead of one of about 20 s of work.
    pub max_memory_given: bool,
}

/// What the chunk loop tells its caller as it goes (the binary draws a
/// progress bar and prints notices).
#[derive(Debug, Clone, PartialEq)]
pub enum ChunkEvent {
    /// The lanes to run (finished chunks of a resume included) and the
    /// aligned steps of each.
    Start {
        /// Lanes of the plan.
        lanes: u64,
        /// Aligned steps per lane.
        steps_per_lane: u64,
    },
    /// This many more lanes are done (computed or reused).
    Advance(u64),
    /// Every chunk is done.
    Finish,
    /// A line for the user (a resume's counts, a run already complete).
    Notice(String),
}

/// The run-directory file kind of a chunk's density grid.
const DENSITY_KIND: &str = "density";

/// What [`run_chunks`] did.
pub struct ChunksDone {
    /// The run directory, to be finished once the outputs are committed.
    rundir: Option<RunDir>,
    /// Lanes integrated by this process.
    pub computed: usize,
    /// Lanes taken from a run directory's finished chunks.
    pub reused: usize,
}

impl ChunksDone {
    /// The lane counts the manifest records (runs through a run directory).
    pub fn counts(&self) -> Option<crate::output::manifest::LaneCounts> {
        self.rundir
            .as_ref()
            .map(|_| crate::output::manifest::LaneCounts {
                computed: self.computed as u64,
                reused: self.reused as u64,
            })
    }

    /// After the outputs are committed: the run directory records them and
    /// drops its chunk files. A failure there loses nothing (the outputs
    /// are complete): it comes back with the directory, to be warned of.
    pub fn finish(self, outputs: &[PathBuf]) -> Result<(), (PathBuf, RunError)> {
        match self.rundir {
            Some(mut rd) => rd.finish(outputs).map_err(|e| (rd.dir().to_path_buf(), e)),
            None => Ok(()),
        }
    }
}

/// Seconds of work a `--run-dir` chunk holds by default: what a kill loses
/// at most.
const CHUNK_SECONDS: f64 = 20.0;

/// Lanes per chunk of a run directory by default: [`CHUNK_SECONDS`] of work
/// at a configured rate for the engine (lane-steps/s: the CPU reference
/// about 3e7 per thread, a CPU adapter such as lavapipe about 1.5e8, a
/// discrete GPU taken as 1e10, below what one does), at least one lane and
/// never above `cap`, the memory-based chunk. A configured rather than a
/// measured rate keeps the plan a function of the flags, so a resume plans
/// the same chunks.
fn time_chunk(sel: &Selected, spec: &SweepSpec, cap: usize) -> usize {
    let describe = sel.engine.describe().to_ascii_lowercase();
    let rate = if sel.backend == "cpu" {
        3e7 * rayon::current_num_threads() as f64
    } else if ["llvmpipe", "lavapipe", "swiftshader", "cpu"]
        .iter()
        .any(|k| describe.contains(k))
    {
        1.5e8
    } else {
        1e10
    };
    let per_lane = spec.schedule.total_steps().max(1) as f64;
    ((CHUNK_SECONDS * rate / per_lane) as usize).clamp(1, cap.max(1))
}

/// Runs `lanes` of `spec` chunk by chunk into `w`: straight into the files,
/// or through a run directory (`--run-dir`) whose finished chunks are kept,
/// skipped on `--resume`, and joined into the files at the end. `None`: a
/// `--resume` of a run that finished already (said on stderr).
#[allow(clippy::too_many_arguments)]
pub fn run_chunks(
    command: &str,
    sel: &Selected,
    spec: &SweepSpec,
    lanes: std::ops::Range<usize>,
    chunk: usize,
    scale: &ChunkOptions,
    w: &mut dyn LaneSink,
    outputs: &[&Path],
    events: &mut dyn FnMut(ChunkEvent),
) -> Result<Option<ChunksDone>, RunError> {
    let chunk = if scale.run_dir.is_some() && scale.chunk_lanes.is_none() && !scale.max_memory_given
    {
        time_chunk(sel, spec, chunk)
    } else {
        chunk
    };
    let mut plan = ChunkPlan { lanes, chunk };
    // A run directory keeps each chunk's density grid as one more file kind
    // (its text names the grid's shape and ranges), summed at the end.
    let mut kinds = w.kinds();
    if w.density().is_some() {
        kinds.push(DENSITY_KIND.to_string());
    }
    let mut rundir = match &scale.run_dir {
        Some(dir) => {
            let state = RunState {
                command: command.to_string(),
                sweep: spec.clone(),
                plan: plan.clone(),
                engine: format!(
                    "{} {} {}",
                    sel.backend,
                    sel.engine.describe(),
                    sel.precision.name()
                ),
                files: kinds.clone(),
                done: Vec::new(),
                complete: None,
            };
            let rd = open_run_dir(dir, state, scale)?;
            if let Some(done) = rd.complete() {
                refuse_or_report_complete(dir, done, outputs, events)?;
                return Ok(None);
            }
            plan = rd.plan().clone();
            Some(rd)
        }
        None => None,
    };
    if let (Some(rd), Some(grid)) = (&rundir, w.density()) {
        check_resumed_grid(rd, &plan, grid)?;
    }
    events(ChunkEvent::Start {
        lanes: plan.lanes.len() as u64,
        steps_per_lane: spec.schedule.total_steps(),
    });
    let mut tally = Tally::default();
    for c in 0..plan.count() {
        let range = plan.range(c);
        if rundir.as_ref().is_some_and(|rd| rd.has(c)) {
            tally.reused += range.len();
            tally.chunks_reused += 1;
        } else {
            tally.computed += range.len();
            tally.chunks_computed += 1;
            run_chunk(sel, spec, c, range.clone(), w, rundir.as_mut())?;
        }
        events(ChunkEvent::Advance(range.len() as u64));
    }
    events(ChunkEvent::Finish);
    if let Some(rd) = &rundir {
        if scale.resume {
            events(ChunkEvent::Notice(format!(
                "--resume {}: reused {} finished chunks ({} lanes), computed {} ({} lanes)",
                rd.dir().display(),
                tally.chunks_reused,
                tally.reused,
                tally.chunks_computed,
                tally.computed
            )));
        }
        join_chunks(rd, &plan, &kinds, w)?;
    }
    Ok(Some(ChunksDone {
        rundir,
        computed: tally.computed,
        reused: tally.reused,
    }))
}

/// Lanes and chunks computed by this process and taken from a run
/// directory.
#[derive(Default)]
struct Tally {
    computed: usize,
    reused: usize,
    chunks_computed: usize,
    chunks_reused: usize,
}

/// Opens (or, on `--resume`, reopens) the run directory `dir` for `state`;
/// a resume must compute the same lanes, and keeps the chunking of the run
/// that made the directory.
fn open_run_dir(dir: &Path, state: RunState, scale: &ChunkOptions) -> Result<RunDir, RunError> {
    let lanes = state.plan.lanes.clone();
    let rd = RunDir::open(dir, state, scale.resume)?;
    if rd.plan().lanes != lanes {
        return Err(RunError::Input(format!(
            "--resume {}: the run computed lanes {:?}, this one {:?}; allowed: the same --shard",
            dir.display(),
            rd.plan().lanes,
            lanes
        )));
    }
    // The plan of the run that made the directory is kept: another
    // chunking would make its finished chunks useless.
    if let Some(n) = scale.chunk_lanes
        && n != rd.plan().chunk
    {
        return Err(RunError::Input(format!(
            "--resume {}: --chunk-lanes {n}, the run was cut into chunks of {} lanes; allowed: --chunk-lanes {} or none (the run's own is kept)",
            dir.display(),
            rd.plan().chunk,
            rd.plan().chunk
        )));
    }
    Ok(rd)
}

/// A `--resume` of a run that finished: its rows are gone, so only the
/// files it wrote can be asked for (refused otherwise); says it is done.
fn refuse_or_report_complete(
    dir: &Path,
    done: &[PathBuf],
    outputs: &[&Path],
    events: &mut dyn FnMut(ChunkEvent),
) -> Result<(), RunError> {
    let names: Vec<String> = done.iter().map(|p| p.display().to_string()).collect();
    if let Some(new) = outputs
        .iter()
        .find(|o| !done.iter().any(|d| crate::output::same_file(d, o)))
    {
        return Err(RunError::Input(format!(
            "--resume {}: the run is complete and wrote {}, not {}; allowed: a new --run-dir for other outputs",
            dir.display(),
            names.join(", "),
            new.display()
        )));
    }
    events(ChunkEvent::Notice(format!(
        "--resume {}: the run is complete (its outputs: {}); nothing to do",
        dir.display(),
        names.join(", ")
    )));
    Ok(())
}

/// A resumed run's chunk grids that are not of this run's grid.
fn density_mismatch(rd: &RunDir, c: usize, e: String) -> RunError {
    RunError::Input(format!(
        "--resume {}: chunk {c} holds a {e}; allowed: the run's own --density and --x-range",
        rd.dir().display()
    ))
}

/// Checks, before any lane runs, that a resumed run's chunk grids are of
/// this run's grid (on its first finished chunk).
fn check_resumed_grid(rd: &RunDir, plan: &ChunkPlan, grid: &DensityGrid) -> Result<(), RunError> {
    match (0..plan.count()).find(|&c| rd.has(c)) {
        Some(c) => grid_text::add(&mut grid.empty_like(), &rd.read_chunk(c, DENSITY_KIND)?)
            .map_err(|e| density_mismatch(rd, c, e)),
        None => Ok(()),
    }
}

/// Computes chunk `c` (lanes `range`) into `w`: its rows flushed into the
/// files, or kept with its density grid as the run directory's chunk files.
fn run_chunk(
    sel: &Selected,
    spec: &SweepSpec,
    c: usize,
    range: std::ops::Range<usize>,
    w: &mut dyn LaneSink,
    rundir: Option<&mut RunDir>,
) -> Result<(), RunError> {
    let mut chunk_grid = w
        .density()
        .filter(|_| rundir.is_some())
        .map(DensityGrid::empty_like);
    let computed = match fail_hook(c) {
        Some(e) => Err(e),
        None => compute_chunk(sel, spec, range, w, chunk_grid.as_mut()),
    };
    computed.map_err(|source| match &rundir {
        Some(rd) => RunError::Chunk {
            chunk: c,
            dir: rd.dir().to_path_buf(),
            source,
        },
        None => RunError::from(source),
    })?;
    match rundir {
        Some(rd) => {
            let mut files = w.take();
            files.extend(chunk_grid.as_ref().map(grid_text::write));
            rd.write_chunk(c, &files.iter().map(Vec::as_slice).collect::<Vec<_>>())
        }
        None => w.flush(),
    }
}

/// Runs lanes `range` on the engine into `w`: summaries alone where they
/// are all the sink renders, else the lanes' results (their samples read
/// back only where something writes them or classifies them), the
/// samples counted into `chunk_grid` (a run directory's chunk) or the
/// sink's grid.
fn compute_chunk(
    sel: &Selected,
    spec: &SweepSpec,
    range: std::ops::Range<usize>,
    w: &mut dyn LaneSink,
    chunk_grid: Option<&mut DensityGrid>,
) -> Result<(), crate::sweep::EngineError> {
    let engine = &sel.engine;
    if let Some(tol) = w.summary_only() {
        let grid = match chunk_grid {
            Some(g) => Some(g),
            None => w.density_mut(),
        };
        let sums = engine.summarise(spec, range.clone(), sel.precision, &tol, grid)?;
        for (lane, s) in range.zip(&sums) {
            w.summary(&spec.lane_coords(lane), lane, s);
        }
        return Ok(());
    }
    let keep_samples = w.keeps_samples();
    let results = match chunk_grid.or(w.density_mut()) {
        Some(grid) => engine.run_density(spec, range.clone(), sel.precision, grid, keep_samples)?,
        None => engine.run(spec, range.clone(), sel.precision)?,
    };
    for (lane, r) in range.zip(&results) {
        w.lane(&spec.lane_coords(lane), lane, r);
    }
    Ok(())
}

/// Joins a run directory's chunk files into the files (and its chunk
/// grids into the density grid), in chunk order.
fn join_chunks(
    rd: &RunDir,
    plan: &ChunkPlan,
    kinds: &[String],
    w: &mut dyn LaneSink,
) -> Result<(), RunError> {
    for c in 0..plan.count() {
        let mut files = kinds
            .iter()
            .map(|k| rd.read_chunk(c, k))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(grid) = w.density_mut() {
            let text = files.pop().unwrap_or_default();
            grid_text::add(grid, &text).map_err(|e| density_mismatch(rd, c, e))?;
        }
        w.append(&files)?;
    }
    Ok(())
}

/// A test hook: the engine fails at chunk `SDSWEEP_FAIL_ENGINE_AT_CHUNK`,
/// as a lost device would.
fn fail_hook(chunk: usize) -> Option<crate::sweep::EngineError> {
    let k = std::env::var("SDSWEEP_FAIL_ENGINE_AT_CHUNK").ok()?;
    (k.trim().parse::<usize>().ok()? == chunk)
        .then(|| crate::sweep::EngineError::gpu("device lost (SDSWEEP_FAIL_ENGINE_AT_CHUNK)"))
}
