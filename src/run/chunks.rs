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

/// How a run goes, whatever it computes: on which engine, in chunks of how
/// many lanes, cut and kept how (`options`), which output files a finished
/// run directory must have written (`outputs`, checked on `--resume`), and
/// who hears of its progress (`events`).
pub struct Job<'a> {
    /// The engine and the precision its lanes run in.
    pub sel: &'a Selected,
    /// Lanes per chunk (a run directory without `--chunk-lanes` or
    /// `--max-memory` plans its own).
    pub chunk: usize,
    /// The run directory, resume and chunk choices.
    pub options: &'a ChunkOptions,
    /// The files the run writes (none: it writes only to memory).
    pub outputs: &'a [&'a Path],
    /// Called with every [`ChunkEvent`] (none: nobody listens).
    pub events: Option<&'a mut dyn FnMut(ChunkEvent)>,
}

impl<'a> Job<'a> {
    /// A run on `sel` in chunks of `chunk` lanes as `options` say, writing
    /// no files and telling nobody.
    pub fn new(sel: &'a Selected, chunk: usize, options: &'a ChunkOptions) -> Self {
        Job {
            sel,
            chunk,
            options,
            outputs: &[],
            events: None,
        }
    }

    /// The same job, writing `outputs`.
    pub fn writing(self, outputs: &'a [&'a Path]) -> Self {
        Job { outputs, ..self }
    }

    /// The same job, telling `events` of its progress.
    pub fn telling(self, events: &'a mut dyn FnMut(ChunkEvent)) -> Self {
        Job {
            events: Some(events),
            ..self
        }
    }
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

/// Runs `lanes` of `spec` chunk by chunk into `w` as `job` says: straight
/// into the files, or through a run directory (`--run-dir`) whose finished
/// chunks are kept, skipped on `--resume`, and joined into the files at
/// the end. `None`: a `--resume` of a run that finished already (said
/// through the job's events).
pub fn run_chunks(
    command: &str,
    spec: &SweepSpec,
    lanes: std::ops::Range<usize>,
    w: &mut dyn LaneSink,
    job: Job,
) -> Result<Option<ChunksDone>, RunError> {
    let Job {
        sel,
        chunk,
        options: scale,
        outputs,
        events,
    } = job;
    let mut nobody = |_| {};
    let events: &mut dyn FnMut(ChunkEvent) = match events {
        Some(events) => events,
        None => &mut nobody,
    };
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
                // The adapter and the lanes' precision, each once (the
                // engine's name already says what runs the lanes).
                engine: format!(
                    "{}; lanes in {}",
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
    let tally = run_plan(sel, spec, &plan, w, rundir.as_mut(), events)?;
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

/// Runs the chunks of `plan` that `rundir` does not hold, in order, into
/// `w`: while a chunk's lanes are rendered and written on this thread, the
/// engine already runs the next one on another, so the device (or the CPU
/// engine's threads) does not wait for the host's rows. Two chunks' results
/// are held at once, the one written and the one computed.
fn run_plan(
    sel: &Selected,
    spec: &SweepSpec,
    plan: &ChunkPlan,
    w: &mut dyn LaneSink,
    mut rundir: Option<&mut RunDir>,
    events: &mut dyn FnMut(ChunkEvent),
) -> Result<Tally, RunError> {
    let mut tally = Tally::default();
    let todo: Vec<usize> = (0..plan.count())
        .filter(|&c| !rundir.as_ref().is_some_and(|rd| rd.has(c)))
        .collect();
    // The refinement's lane float, asked of the engine once per run.
    let multipliers = match w.multipliers() {
        Some(tol) => Some((
            tol,
            crate::stability::refine_precision(sel.engine.as_ref(), sel.precision, &spec.schedule)?,
        )),
        None => None,
    };
    let ask = ChunkAsk {
        summary_only: w.summary_only(),
        keep_samples: w.keeps_samples(),
        multipliers,
        grid: w.density().map(DensityGrid::empty_like),
    };
    std::thread::scope(|scope| {
        let start = |c: usize| {
            let ask = &ask;
            scope.spawn(move || compute_chunk(sel, spec, c, plan.range(c), ask))
        };
        let mut next = todo.first().map(|&c| (c, start(c)));
        for c in 0..plan.count() {
            let range = plan.range(c);
            let Some((_, running)) = next.take_if(|(n, _)| *n == c) else {
                tally.reused += range.len();
                tally.chunks_reused += 1;
                events(ChunkEvent::Advance(range.len() as u64));
                continue;
            };
            let done = running.join().unwrap_or_else(|_| {
                Err(crate::sweep::EngineError::gpu("the engine thread panicked"))
            });
            let done = done.map_err(|source| match &rundir {
                Some(rd) => RunError::Chunk {
                    chunk: c,
                    dir: rd.dir().to_path_buf(),
                    source,
                },
                None => RunError::from(source),
            })?;
            // The next chunk runs while this one is written.
            next = todo.iter().find(|&&n| n > c).map(|&n| (n, start(n)));
            tally.computed += range.len();
            tally.chunks_computed += 1;
            write_chunk(spec, c, range.clone(), done, w, rundir.as_deref_mut())?;
            events(ChunkEvent::Advance(range.len() as u64));
        }
        Ok(tally)
    })
}

/// What the chunk loop asks the engine for each chunk: summaries alone
/// (with the tolerance), or the lanes' results with or without samples;
/// and the shape of the density grid to count into, if any.
struct ChunkAsk {
    summary_only: Option<crate::classify::PeriodTolerance>,
    keep_samples: bool,
    grid: Option<DensityGrid>,
    /// Refine each periodic lane's orbit and find its multipliers, its
    /// period found with this tolerance, in this lane float.
    multipliers: Option<(crate::classify::PeriodTolerance, crate::sweep::Precision)>,
}

/// One chunk's lanes as the engine gave them, its density grid, and each
/// lane's orbit stability where asked.
struct ComputedChunk {
    lanes: ChunkLanes,
    grid: Option<DensityGrid>,
    floquet: Option<Vec<Option<crate::stability::Floquet>>>,
}

/// A chunk's lanes: their summaries, or their results.
enum ChunkLanes {
    Summaries(Vec<crate::classify::LaneSummary>),
    Results(Vec<crate::integrate::LaneResult>),
}

/// Runs chunk `c` (lanes `range`) on the engine: summaries alone where
/// they are all the sink renders, else the lanes' results (their samples
/// read back only where something writes them or classifies them), the
/// samples counted into a grid of the chunk's own.
fn compute_chunk(
    sel: &Selected,
    spec: &SweepSpec,
    c: usize,
    range: std::ops::Range<usize>,
    ask: &ChunkAsk,
) -> Result<ComputedChunk, crate::sweep::EngineError> {
    if let Some(e) = fail_hook(c) {
        return Err(e);
    }
    let engine = &sel.engine;
    let mut grid = ask.grid.clone();
    let lanes = match (&ask.summary_only, grid.as_mut()) {
        (Some(tol), g) => {
            ChunkLanes::Summaries(engine.summarise(spec, range.clone(), sel.precision, tol, g)?)
        }
        (None, Some(g)) => ChunkLanes::Results(engine.run_density(
            spec,
            range.clone(),
            sel.precision,
            g,
            ask.keep_samples,
        )?),
        (None, None) => ChunkLanes::Results(engine.run(spec, range.clone(), sel.precision)?),
    };
    let floquet = match (&lanes, &ask.multipliers) {
        (ChunkLanes::Results(results), Some((tol, refine))) => {
            Some(chunk_floquet(sel, spec, range, results, tol, *refine)?)
        }
        _ => None,
    };
    Ok(ComputedChunk {
        lanes,
        grid,
        floquet,
    })
}

/// The Floquet data of a chunk's periodic lanes (None for the others):
/// each lane's last sample refined by Newton on the chunk's engine in
/// `refine`.
fn chunk_floquet(
    sel: &Selected,
    spec: &SweepSpec,
    range: std::ops::Range<usize>,
    results: &[crate::integrate::LaneResult],
    tol: &crate::classify::PeriodTolerance,
    refine: crate::sweep::Precision,
) -> Result<Vec<Option<crate::stability::Floquet>>, crate::sweep::EngineError> {
    let lanes: Vec<(crate::model::Params, &crate::integrate::LaneResult)> = range
        .zip(results)
        .map(|(lane, r)| (spec.lane(lane).0, r))
        .collect();
    super::lanes_floquet(sel, &spec.schedule, &lanes, tol, refine)
}

/// Renders computed chunk `c` (lanes `range`) into `w`: its rows flushed
/// into the files and its grid added into the sink's, or both kept as the
/// run directory's chunk files.
fn write_chunk(
    spec: &SweepSpec,
    c: usize,
    range: std::ops::Range<usize>,
    done: ComputedChunk,
    w: &mut dyn LaneSink,
    rundir: Option<&mut RunDir>,
) -> Result<(), RunError> {
    match &done.lanes {
        ChunkLanes::Summaries(sums) => {
            for (lane, s) in range.zip(sums) {
                w.summary(&spec.lane_coords(lane), lane, s);
            }
        }
        ChunkLanes::Results(results) => {
            for (i, (lane, r)) in range.zip(results).enumerate() {
                let floquet = done.floquet.as_ref().and_then(|f| f.get(i)?.as_ref());
                w.lane(&spec.lane_coords(lane), lane, r, floquet);
            }
        }
    }
    match rundir {
        Some(rd) => {
            let mut files = w.take();
            files.extend(done.grid.as_ref().map(grid_text::write));
            rd.write_chunk(c, &files.iter().map(Vec::as_slice).collect::<Vec<_>>())
        }
        None => {
            if let (Some(sink), Some(g)) = (w.density_mut(), &done.grid) {
                sink.add_counts(&g.counts, &g.stuck);
            }
            w.flush()
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::LaneResult;
    use crate::sweep::{CpuEngine, EngineResult, LaneEngine, Lanes, Precision};
    use std::sync::{Arc, Mutex};
    use std::time::Duration;

    type Log = Arc<Mutex<Vec<String>>>;

    /// The CPU engine, logging each call's start.
    struct Logged(Log);

    impl LaneEngine for Logged {
        fn describe(&self) -> String {
            "logged cpu".into()
        }

        fn run_lanes(&self, lanes: Lanes) -> EngineResult {
            self.0
                .lock()
                .unwrap()
                .push(format!("run {}", lanes.range.start));
            CpuEngine.run_lanes(lanes)
        }
    }

    /// A sink that takes 300 ms to write each chunk, logging it.
    struct Slow(Log, usize);

    impl LaneSink for Slow {
        fn kinds(&self) -> Vec<String> {
            Vec::new()
        }
        fn keeps_samples(&self) -> bool {
            false
        }
        fn lane(
            &mut self,
            _: &[f64],
            _: usize,
            _: &LaneResult,
            _: Option<&crate::stability::Floquet>,
        ) {
            self.1 += 1;
        }
        fn take(&mut self) -> Vec<Vec<u8>> {
            Vec::new()
        }
        fn append(&mut self, _: &[Vec<u8>]) -> Result<(), RunError> {
            Ok(())
        }
        fn flush(&mut self) -> Result<(), RunError> {
            std::thread::sleep(Duration::from_millis(300));
            self.0.lock().unwrap().push(format!("written {}", self.1));
            Ok(())
        }
    }

    #[test]
    fn the_next_chunk_runs_while_a_chunk_is_written() {
        let log: Log = Arc::default();
        let sel = Selected {
            engine: Box::new(Logged(log.clone())),
            precision: Precision::F64,
            backend: "cpu",
            precision_reason: "asked",
        };
        let spec = crate::bench::workload(12, 16, 1, 2);
        let mut sink = Slow(log.clone(), 0);
        let options = ChunkOptions::default();
        let done = run_chunks("test", &spec, 0..12, &mut sink, Job::new(&sel, 4, &options))
            .unwrap()
            .unwrap();
        assert_eq!((done.computed, sink.1), (12, 12));
        // Chunk k + 1 starts before chunk k is written, every time.
        let log = log.lock().unwrap().clone();
        assert_eq!(
            log,
            [
                "run 0",
                "run 4",
                "written 4",
                "run 8",
                "written 8",
                "written 12"
            ],
            "{log:?}"
        );
    }
}
