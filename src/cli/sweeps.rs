//! The sweep subcommands that write rows per lane: `bifurcation` and
//! `regime`. Lanes run in chunks (a deterministic plan), optionally only a
//! shard of them, optionally through a run directory that survives a kill;
//! the PNG is drawn from the finished CSV, so a resumed run draws the same
//! picture as an uninterrupted one.

use super::commands::{
    RunInfo, Selected, check_csv, check_outputs, chunk_lanes, describe_params, schedule,
    select_engine, write_manifests, write_str,
};
use super::*;
use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::integrate::{LaneResult, Status};
use sdsweep::output::npy::{NpyWriter, write_matrix};
use sdsweep::output::{AtomicFile, OutputSet, check_output_path, push_f64};
use sdsweep::plot;
use sdsweep::run::{ChunkPlan, RunDir, RunState};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::maps::{Continuation, Direction};
use sdsweep::sweep::{Axis, AxisValues, SweepSpec};
use std::path::{Path, PathBuf};

/// Where rows go: CSV text as rendered, or the same rows as .npy float64.
enum Sink {
    Csv(AtomicFile),
    Npy(NpyWriter),
}

impl Sink {
    fn open(path: &Path, header: &str) -> Result<Sink, CliError> {
        let cols = header.trim_end().split(',').count();
        if is_npy(path) {
            Ok(Sink::Npy(
                NpyWriter::create(path, cols).map_err(CliError::runtime)?,
            ))
        } else {
            let mut file = AtomicFile::create(path).map_err(CliError::runtime)?;
            let mut h = header.to_string();
            write_str(&mut file, &mut h, path)?;
            Ok(Sink::Csv(file))
        }
    }

    /// Writes CSV rows (no header); for .npy each field becomes a number:
    /// mode, status and direction by their codes, an empty field NaN.
    fn write(&mut self, text: &str, path: &Path) -> Result<(), CliError> {
        match self {
            Sink::Csv(file) => {
                let mut t = text.to_string();
                write_str(file, &mut t, path)
            }
            Sink::Npy(w) => {
                let mut row = Vec::new();
                for line in text.lines() {
                    row.clear();
                    row.extend(line.split(',').map(npy_value));
                    w.row(&row).map_err(CliError::runtime)?;
                }
                Ok(())
            }
        }
    }

    fn commit(self) -> Result<(), CliError> {
        match self {
            Sink::Csv(f) => f.commit().map_err(CliError::runtime),
            Sink::Npy(w) => w.commit().map_err(CliError::runtime),
        }
    }
}

fn is_npy(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
}

/// A CSV field as the number .npy stores.
fn npy_value(field: &str) -> f64 {
    match field {
        "slip+" | "ok" | "up" => 0.0,
        "slip-" | "lost_contact" | "down" => 1.0,
        "stick" | "diverged" => 2.0,
        "" => f64::NAN,
        v => v.parse().unwrap_or(f64::NAN),
    }
}

/// Sample and summary rows of a sweep: rendered per lane into buffers,
/// flushed per chunk into files that appear only when the whole sweep
/// succeeded (or into a run directory's chunk files).
struct SweepWriter {
    samples: Option<(Sink, PathBuf, String)>,
    summary: Option<(Sink, PathBuf, String)>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    continuation: bool,
    lyapunov: bool,
    not_ok: usize,
    /// The density grid (`--density`), filled by the engine
    /// ([`LaneEngine::run_density`]) or, for continuation runs, lane by lane.
    density: Option<DensityGrid>,
}

impl SweepWriter {
    fn new(
        samples: Option<&PathBuf>,
        summary: Option<&PathBuf>,
        coords: &[&str],
        tol: PeriodTolerance,
        sampled_periods: u32,
        continuation: bool,
        lyapunov: bool,
    ) -> Result<Self, CliError> {
        // The header goes straight into the file; buffers hold rows only, so
        // a chunk's text is the same whether it is computed or resumed.
        let open = |path: Option<&PathBuf>, header: String| -> Result<_, CliError> {
            path.map(|p| Ok((Sink::open(p, &header)?, p.clone(), String::new())))
                .transpose()
        };
        let dir = if continuation { ",direction" } else { "" };
        let c = coords.join(",");
        let lyap = if lyapunov { ",lyapunov" } else { "" };
        Ok(SweepWriter {
            samples: open(samples, format!("{c},lane,k,x,y,mode{dir}\n"))?,
            summary: open(
                summary,
                format!(
                    "{c},lane,period,stick_fraction,above_fraction,stick_episodes,status{dir}{lyap}\n"
                ),
            )?,
            tol,
            sampled_periods,
            continuation,
            lyapunov,
            not_ok: 0,
            density: None,
        })
    }

    /// The file kinds this writer has, as chunk files name them.
    fn kinds(&self) -> Vec<String> {
        [
            ("samples", self.samples.is_some()),
            ("summary", self.summary.is_some()),
        ]
        .iter()
        .filter(|(_, on)| *on)
        .map(|(k, _)| k.to_string())
        .collect()
    }

    /// Appends one lane's rows.
    fn lane(&mut self, coords: &[f64], lane: usize, r: &LaneResult, direction: Option<Direction>) {
        let status = r.status();
        let sum = LaneSummary::new(
            &r.samples,
            &r.stats,
            status,
            self.sampled_periods,
            &self.tol,
        );
        let mut prefix = String::new();
        for &c in coords {
            push_f64(&mut prefix, c);
            prefix.push(',');
        }
        prefix.push_str(&lane.to_string());
        let dir = direction
            .map(|d| format!(",{}", d.name()))
            .unwrap_or_default();
        if status != Status::Ok {
            self.not_ok += 1;
        }
        if let Some((_, _, buf)) = self.samples.as_mut()
            && status == Status::Ok
        {
            for s in &r.samples {
                buf.push_str(&prefix);
                buf.push_str(&format!(",{},", s.k));
                push_f64(buf, s.x);
                buf.push(',');
                push_f64(buf, s.y);
                buf.push(',');
                buf.push_str(s.mode.name());
                buf.push_str(&dir);
                buf.push('\n');
            }
        }
        if let Some((_, _, buf)) = self.summary.as_mut() {
            buf.push_str(&prefix);
            buf.push(',');
            if status == Status::Ok {
                buf.push_str(&format!("{},", sum.period));
                push_f64(buf, sum.stick_fraction);
                buf.push(',');
                push_f64(buf, sum.above_fraction);
                buf.push(',');
                push_f64(buf, sum.stick_episodes);
                buf.push(',');
            } else {
                // A lane outside the model's domain has no numbers, only a status.
                buf.push_str(",,,,");
            }
            buf.push_str(status.name());
            if self.continuation {
                buf.push_str(&dir);
            }
            if self.lyapunov {
                buf.push(',');
                if let Some(l) = r.lyapunov.filter(|_| status == Status::Ok) {
                    push_f64(buf, l);
                }
            }
            buf.push('\n');
        }
    }

    /// The buffered rows, one text per kind, emptied.
    fn take(&mut self) -> Vec<String> {
        [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
            .map(|(_, _, buf)| std::mem::take(buf))
            .collect()
    }

    /// Appends finished rows (one text per kind) to the files.
    fn append(&mut self, texts: &[String]) -> Result<(), CliError> {
        let files = [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten();
        for ((sink, path, _), text) in files.zip(texts) {
            sink.write(text, path)?;
        }
        Ok(())
    }

    /// Writes the buffered rows out.
    fn flush(&mut self) -> Result<(), CliError> {
        for (sink, path, buf) in [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
        {
            sink.write(buf, path)?;
            buf.clear();
        }
        Ok(())
    }

    /// Flushes and renames every file into place.
    fn commit(mut self, lanes: usize) -> Result<(), CliError> {
        self.flush()?;
        for (sink, _, _) in [self.samples, self.summary].into_iter().flatten() {
            sink.commit()?;
        }
        if self.not_ok > 0 {
            eprintln!(
                "sdsweep: {} of {lanes} lanes left the model's domain (see the status column)",
                self.not_ok
            );
        }
        Ok(())
    }
}

impl ScaleArgs {
    /// The lanes this run computes: all, or this shard's.
    fn lanes(&self, total: usize) -> std::ops::Range<usize> {
        self.shard.map_or(0..total, |s| s.lanes(total))
    }

    /// Lanes per chunk: --chunk-lanes, else sized from --max-memory (MiB of
    /// host memory for one chunk's rows and results), else the default.
    fn chunk(&self, spec: &SweepSpec) -> Result<usize, CliError> {
        if self.chunk_lanes == Some(0) {
            return Err(CliError::Input("--chunk-lanes = 0; allowed: N >= 1".into()));
        }
        let n = self.chunk_inner(spec)?;
        check_chunk_memory(n, spec.lanes(), spec.schedule.samples)?;
        Ok(n)
    }

    fn chunk_inner(&self, spec: &SweepSpec) -> Result<usize, CliError> {
        if let Some(n) = self.chunk_lanes {
            return Ok(n);
        }
        match self.max_memory {
            Some(mib) if mib < 1 => Err(CliError::Input(format!(
                "--max-memory {mib}: allowed: >= 1 (MiB)"
            ))),
            Some(mib) => {
                let per_lane = 160 * spec.schedule.samples as usize + 512;
                Ok((((mib as usize) << 20) / per_lane).max(1))
            }
            None => Ok(chunk_lanes(spec)),
        }
    }

    fn check(&self) -> Result<(), CliError> {
        if self.resume && self.run_dir.is_none() {
            return Err(CliError::Input(
                "--resume needs --run-dir DIR (the directory of the run to continue)".into(),
            ));
        }
        Ok(())
    }
}

/// The run-directory file kind of a chunk's density grid.
const DENSITY_KIND: &str = "density";

/// What [`run_chunks`] did.
struct ChunksDone {
    /// The run directory, to be finished once the outputs are committed.
    rundir: Option<RunDir>,
    /// Lanes integrated by this process.
    computed: usize,
    /// Lanes taken from a run directory's finished chunks.
    reused: usize,
}

impl ChunksDone {
    /// The lane counts the manifest records (runs through a run directory).
    fn counts(&self) -> Option<sdsweep::output::manifest::LaneCounts> {
        self.rundir
            .as_ref()
            .map(|_| sdsweep::output::manifest::LaneCounts {
                computed: self.computed as u64,
                reused: self.reused as u64,
            })
    }

    /// After the outputs are committed: the run directory records them and
    /// drops its chunk files (a failure there loses nothing: warned).
    fn finish(self, outputs: &[PathBuf]) {
        if let Some(mut rd) = self.rundir
            && let Err(e) = rd.finish(outputs)
        {
            eprintln!(
                "sdsweep: the outputs are complete, but {} could not be tidied: {e}",
                rd.dir().display()
            );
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
fn run_chunks(
    command: &str,
    sel: &Selected,
    spec: &SweepSpec,
    lanes: std::ops::Range<usize>,
    chunk: usize,
    scale: &ScaleArgs,
    w: &mut SweepWriter,
    quiet: bool,
    outputs: &[&Path],
) -> Result<Option<ChunksDone>, CliError> {
    let chunk =
        if scale.run_dir.is_some() && scale.chunk_lanes.is_none() && scale.max_memory.is_none() {
            time_chunk(sel, spec, chunk)
        } else {
            chunk
        };
    let mut plan = ChunkPlan { lanes, chunk };
    // A run directory keeps each chunk's density grid as one more file kind
    // (its text names the grid's shape and ranges), summed at the end.
    let mut kinds = w.kinds();
    if w.density.is_some() {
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
            let rd = RunDir::open(dir, state, scale.resume)?;
            if rd.plan().lanes != plan.lanes {
                return Err(CliError::Input(format!(
                    "--resume {}: the run computed lanes {:?}, this one {:?}; allowed: the same --shard",
                    dir.display(),
                    rd.plan().lanes,
                    plan.lanes
                )));
            }
            // The plan of the run that made the directory is kept: another
            // chunking would make its finished chunks useless.
            if let Some(n) = scale.chunk_lanes
                && n != rd.plan().chunk
            {
                return Err(CliError::Input(format!(
                    "--resume {}: --chunk-lanes {n}, the run was cut into chunks of {} lanes; allowed: --chunk-lanes {} or none (the run's own is kept)",
                    dir.display(),
                    rd.plan().chunk,
                    rd.plan().chunk
                )));
            }
            if let Some(done) = rd.complete() {
                let names: Vec<String> = done.iter().map(|p| p.display().to_string()).collect();
                // Its rows are gone: only the files it wrote can be asked for.
                if let Some(new) = outputs
                    .iter()
                    .find(|o| !done.iter().any(|d| sdsweep::output::same_file(d, o)))
                {
                    return Err(CliError::Input(format!(
                        "--resume {}: the run is complete and wrote {}, not {}; allowed: a new --run-dir for other outputs",
                        dir.display(),
                        names.join(", "),
                        new.display()
                    )));
                }
                eprintln!(
                    "sdsweep: --resume {}: the run is complete (its outputs: {}); nothing to do",
                    dir.display(),
                    names.join(", ")
                );
                return Ok(None);
            }
            plan = rd.plan().clone();
            Some(rd)
        }
        None => None,
    };
    let density_mismatch = |rd: &RunDir, c: usize, e: String| {
        CliError::Input(format!(
            "--resume {}: chunk {c} holds a {e}; allowed: the run's own --density and --x-range",
            rd.dir().display()
        ))
    };
    // A resumed run's chunk grids must be of this run's grid: checked on the
    // first finished chunk before any lane runs.
    if let (Some(rd), Some(grid)) = (&rundir, &w.density)
        && let Some(c) = (0..plan.count()).find(|&c| rd.has(c))
    {
        grid.empty_like()
            .add_text(&rd.read_chunk(c, DENSITY_KIND)?)
            .map_err(|e| density_mismatch(rd, c, e))?;
    }
    let progress =
        super::progress::Progress::new(plan.lanes.len() as u64, spec.schedule.total_steps(), quiet);
    let (mut computed, mut reused) = (0, 0);
    let (mut chunks_computed, mut chunks_reused) = (0, 0);
    for c in 0..plan.count() {
        let range = plan.range(c);
        if rundir.as_ref().is_some_and(|rd| rd.has(c)) {
            progress.advance(range.len() as u64);
            reused += range.len();
            chunks_reused += 1;
            continue;
        }
        computed += range.len();
        chunks_computed += 1;
        // Samples are read back only where something writes them or
        // classifies them (the summary's period).
        let keep_samples = w.samples.is_some() || w.summary.is_some();
        let mut chunk_grid = w
            .density
            .as_ref()
            .filter(|_| rundir.is_some())
            .map(DensityGrid::empty_like);
        let results = fail_hook(c)
            .map_or_else(
                || match chunk_grid.as_mut().or(w.density.as_mut()) {
                    Some(grid) => {
                        sel.engine
                            .run_density(spec, range.clone(), sel.precision, grid, keep_samples)
                    }
                    None => sel.engine.run(spec, range.clone(), sel.precision),
                },
                Err,
            )
            .map_err(|e| match &rundir {
                Some(rd) => CliError::Runtime(format!(
                    "{e} (chunk {c}); the finished chunks are kept: rerun with --resume to continue {}",
                    rd.dir().display()
                )),
                None => CliError::from(e),
            })?;
        for (lane, r) in range.clone().zip(&results) {
            w.lane(&spec.lane_coords(lane), lane, r, None);
        }
        match rundir.as_mut() {
            Some(rd) => {
                let mut texts = w.take();
                texts.extend(chunk_grid.as_ref().map(DensityGrid::to_text));
                rd.write_chunk(c, &texts.iter().map(String::as_str).collect::<Vec<_>>())?;
            }
            None => w.flush()?,
        }
        progress.advance(range.len() as u64);
    }
    progress.finish();
    if let Some(rd) = &rundir
        && scale.resume
    {
        eprintln!(
            "sdsweep: --resume {}: reused {chunks_reused} finished chunks ({reused} lanes), computed {chunks_computed} ({computed} lanes)",
            rd.dir().display()
        );
    }
    if let Some(rd) = &rundir {
        for c in 0..plan.count() {
            let mut texts = kinds
                .iter()
                .map(|k| rd.read_chunk(c, k))
                .collect::<Result<Vec<_>, _>>()?;
            if let Some(grid) = w.density.as_mut() {
                let text = texts.pop().unwrap_or_default();
                grid.add_text(&text)
                    .map_err(|e| density_mismatch(rd, c, e))?;
            }
            w.append(&texts)?;
        }
    }
    Ok(Some(ChunksDone {
        rundir,
        computed,
        reused,
    }))
}

/// A test hook: the engine fails at chunk `SDSWEEP_FAIL_ENGINE_AT_CHUNK`,
/// as a lost device would.
fn fail_hook(chunk: usize) -> Option<sdsweep::sweep::EngineError> {
    let k = std::env::var("SDSWEEP_FAIL_ENGINE_AT_CHUNK").ok()?;
    (k.trim().parse::<usize>().ok()? == chunk).then(|| {
        sdsweep::sweep::EngineError::Gpu("device lost (SDSWEEP_FAIL_ENGINE_AT_CHUNK)".into())
    })
}

/// `bifurcation`.
pub fn bifurcation(a: &BifurcationArgs) -> Result<(), CliError> {
    let (param, mut values) = a.sweep_values()?;
    if a.samples == 0 {
        return Err(CliError::Input("--samples = 0; allowed: N >= 1".into()));
    }
    let p_max = super::p_max(a.p_max, a.samples)?;
    if a.continuation.is_some() {
        // A walk goes through the values in order.
        values.sort_by(f64::total_cmp);
        if a.scale.run_dir.is_some() || a.scale.shard.is_some() {
            return Err(CliError::Input(
                "--continuation walks values in sequence; allowed without --run-dir and --shard"
                    .into(),
            ));
        }
    }
    let mut spec = SweepSpec::one_param(
        a.params.params(),
        (a.start.x0, a.start.y0),
        param,
        values,
        schedule(&a.steps, a.transient, a.samples),
    );
    spec.lyapunov = a.lyapunov;
    let values = &spec.axes[0].values;
    super::validate_spec(&spec, &a.steps)?;
    for (flag, path) in [("--out", &a.out), ("--summary", &a.summary)] {
        if let Some(p) = path {
            check_output_path(flag, p, &["csv", "npy"], "a .csv or .npy file")
                .map_err(CliError::input)?;
        }
    }
    if let Some(p) = &a.density_out {
        check_output_path("--density-out", p, &["npy"], "a .npy file").map_err(CliError::input)?;
    }
    if a.out.is_none() && a.summary.is_none() && a.density_out.is_none() {
        return Err(CliError::Input(
            "nothing to write: give --out FILE, --summary FILE or --density WxH --density-out FILE.npy".into(),
        ));
    }
    if a.png.png.is_some() && a.density.is_none() && a.out.as_ref().is_none_or(|p| is_npy(p)) {
        return Err(CliError::Input(
            "--png of a bifurcation needs --out samples.csv or --density WxH".into(),
        ));
    }
    let density = match a.density {
        Some(size) => {
            if a.density_out.is_none() && a.png.png.is_none() {
                return Err(CliError::Input(
                    "--density needs --density-out FILE.npy or --png FILE.png".into(),
                ));
            }
            let bins = u64::from(size.width) * u64::from(size.height);
            if size.width == 0 || size.height == 0 || bins > 1 << 28 {
                return Err(CliError::Input(format!(
                    "--density {}x{}: allowed: W, H >= 1 and W x H <= 2^28 bins",
                    size.width, size.height
                )));
            }
            // Counts and stuck counts on the host and the device, and the
            // f64 matrix written.
            sdsweep::sweep::limits::check_host_bytes(
                &format!("--density {}x{}", size.width, size.height),
                bins,
                24,
                "bins",
            )
            .map_err(CliError::input)?;
            let x_range = (a.x_range.lo, a.x_range.hi);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (nx, ny) = (size.width as usize, size.height as usize);
            Some(DensityGrid::new(nx, ny, (lo, hi), x_range))
        }
        None => None,
    };
    if let Some(runs) = a.runs
        && (runs == 0 || runs > values.len())
    {
        return Err(CliError::Input(format!(
            "--runs = {runs} with {} values; allowed: 1 ..= {} (one run walks at least one value)",
            values.len(),
            values.len()
        )));
    }
    if a.continuation.is_some() {
        // Each stage runs one lane per run at once.
        let runs = a.runs.unwrap_or_else(|| default_runs(values.len()));
        check_chunk_memory(runs, runs, a.samples)?;
    }
    a.scale.check()?;
    let chunk = a.scale.chunk(&spec)?;
    let plot_opts = a.png.options()?;
    let named = [
        ("--out", a.out.as_deref()),
        ("--summary", a.summary.as_deref()),
        ("--density-out", a.density_out.as_deref()),
        ("--png", a.png.png.as_deref()),
    ];
    check_outputs(&named)?;
    // Every file of the run (manifests and PNG included) appears at the end,
    // together, or none does.
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let sel = select_engine(&a.engine)?;
    let tol = sel.tolerance(p_max);
    let mut w = SweepWriter::new(
        a.out.as_ref(),
        a.summary.as_ref(),
        &[param.name()],
        tol,
        a.samples,
        a.continuation.is_some(),
        a.lyapunov,
    )?;
    w.density = density;
    let lanes = a.scale.lanes(spec.lanes());
    let total = lanes.len();
    let mut computed = total;
    let mut done = None;
    match a.continuation {
        None => {
            let Some(d) = run_chunks(
                "bifurcation",
                &sel,
                &spec,
                lanes,
                chunk,
                &a.scale,
                &mut w,
                a.engine.quiet,
                &named.iter().filter_map(|n| n.1).collect::<Vec<_>>(),
            )?
            else {
                return Ok(());
            };
            computed = d.computed;
            done = Some(d);
        }
        Some(choice) => {
            let directions: &[Direction] = match choice {
                ContinuationChoice::Up => &[Direction::Up],
                ContinuationChoice::Down => &[Direction::Down],
                ContinuationChoice::Both => &[Direction::Up, Direction::Down],
            };
            let runs = a.runs.unwrap_or_else(|| default_runs(values.len()));
            let steps = spec.schedule.total_steps();
            let progress = super::progress::Progress::new(
                (values.len() * directions.len()) as u64,
                steps,
                a.engine.quiet,
            );
            for &direction in directions {
                let c = Continuation {
                    base: spec.base,
                    start: spec.start,
                    param,
                    values: values.clone(),
                    runs,
                    direction,
                    schedule: spec.schedule,
                    lyapunov: a.lyapunov,
                };
                let mut buffered = 0usize;
                c.run(sel.engine.as_ref(), sel.precision, |i, r| {
                    if let Some(d) = w.density.as_mut() {
                        d.add_lane(values[i], r);
                    }
                    w.lane(&[values[i]], i, r, Some(direction));
                    progress.advance(1);
                    // Rows go to the file as they come: memory stays bounded
                    // by one batch of lanes, not the whole walk.
                    buffered += 1;
                    if buffered >= CONTINUATION_FLUSH_LANES {
                        buffered = 0;
                        w.flush()?;
                    }
                    Ok::<(), CliError>(())
                })?;
                w.flush()?;
            }
            progress.finish();
        }
    }
    let sweeps: u64 = match a.continuation {
        Some(ContinuationChoice::Both) => 2,
        _ => 1,
    };
    let density = w.density.take();
    w.commit(total)?;
    let title = format!("bifurcation diagram, {}", describe_params(&spec.base));
    if let Some(d) = &density {
        if let Some(path) = &a.density_out {
            let data: Vec<f64> = d.counts.iter().map(|&c| f64::from(c)).collect();
            write_matrix(path, d.ny, d.nx, &data).map_err(CliError::runtime)?;
        }
        if let Some(png) = &a.png.png {
            let grid = plot::DensityGrid {
                counts: &d.counts,
                stuck_counts: Some(&d.stuck),
                nx: d.nx,
                ny: d.ny,
                param_range: d.param_range,
                x_range: d.x_range,
            };
            plot::bifurcation_density(png, &plot_opts, &title, param.name(), &grid)
                .map_err(CliError::runtime)?;
        }
    } else if let Some(png) = &a.png.png {
        let samples = a.out.as_ref().filter(|p| !is_npy(p)).ok_or_else(|| {
            CliError::Input(
                "--png of a bifurcation needs --out samples.csv or --density WxH".into(),
            )
        })?;
        let points = bifurcation_points(&OutputSet::readable(samples))?;
        let (lo, hi) = (values[0], values[values.len() - 1]);
        let range = (lo < hi).then_some((lo.min(hi), lo.max(hi)));
        plot::bifurcation(png, &plot_opts, &title, param.name(), &points, range)
            .map_err(CliError::runtime)?;
    }
    let mut outputs: Vec<&Path> = a.out.iter().map(PathBuf::as_path).collect();
    outputs.extend(a.summary.as_deref());
    outputs.extend(a.density_out.as_deref());
    outputs.extend(a.png.png.as_deref());
    let density_output = density
        .as_ref()
        .zip(a.density_out.as_ref())
        .map(|(d, file)| sdsweep::output::manifest::DensityOutput {
            file: file.clone(),
            width: d.nx,
            height: d.ny,
            param_range: d.param_range,
            x_range: d.x_range,
        });
    write_manifests(
        &RunInfo {
            command: "bifurcation",
            sweep: Some(&spec),
            sel: Some(&sel),
            shard: a.scale.shard,
            started,
            lane_steps: sweeps * computed as u64 * spec.schedule.total_steps(),
            steps_per_period: spec.schedule.steps_per_period,
            density: density_output.as_ref(),
            lanes: done.as_ref().and_then(ChunksDone::counts),
        },
        &outputs,
    )?;
    let committed = set.commit().map_err(CliError::runtime)?;
    if let Some(d) = done {
        d.finish(&committed);
    }
    Ok(())
}

/// Most samples drawn in a bifurcation PNG; past it every k-th row is drawn.
const MAX_PLOT_POINTS: usize = 20_000_000;

/// The lines of a finished file, read as a stream (a sweep's CSV may be
/// far larger than memory).
fn stream_lines(path: &Path) -> Result<impl Iterator<Item = Result<String, CliError>>, CliError> {
    use std::io::BufRead;
    let file = std::fs::File::open(path).map_err(CliError::runtime)?;
    Ok(std::io::BufReader::with_capacity(1 << 20, file)
        .lines()
        .map(|l| l.map_err(CliError::runtime)))
}

/// (parameter, x, stuck) of every row of a samples CSV (every k-th past
/// [`MAX_PLOT_POINTS`]), for the PNG; the file is read twice as a stream.
fn bifurcation_points(samples: &Path) -> Result<Vec<plot::BifPoint>, CliError> {
    let mut rows = 0usize;
    for line in stream_lines(samples)? {
        line?;
        rows += 1;
    }
    let rows = rows.saturating_sub(1);
    let every = rows.div_ceil(MAX_PLOT_POINTS).max(1);
    let mut points = Vec::with_capacity(rows / every + 1);
    for line in stream_lines(samples)?.skip(1).step_by(every) {
        let line = line?;
        let cells: Vec<&str> = line.split(',').collect();
        let (Some(p), Some(x), Some(mode)) = (cells.first(), cells.get(3), cells.get(5)) else {
            continue;
        };
        if let (Ok(param), Ok(x)) = (p.parse(), x.parse()) {
            points.push(plot::BifPoint {
                param,
                x,
                stuck: *mode == "stick",
            });
        }
    }
    Ok(points)
}

/// Lanes of a continuation whose rows are buffered before they are written.
const CONTINUATION_FLUSH_LANES: usize = 4096;

/// Runs of a continuation when --runs is not given: walks of 50 values, so
/// that branches are followed over a stretch and runs still fill the lanes.
fn default_runs(values: usize) -> usize {
    values.div_ceil(50).max(1)
}

/// `regime`.
pub fn regime(a: &RegimeArgs) -> Result<(), CliError> {
    let [(p1, v1), (p2, v2)] = a.axes()?;
    if a.samples == 0 {
        return Err(CliError::Input("--samples = 0; allowed: N >= 1".into()));
    }
    let p_max = super::p_max(a.p_max, a.samples)?;
    if a.png.png.is_some() {
        sdsweep::sweep::limits::check_host_bytes(
            "regime --png",
            (v1.len() * v2.len()) as u64,
            sdsweep::sweep::limits::REGIME_PLOT_BYTES_PER_LANE,
            "cells",
        )
        .map_err(CliError::input)?;
    }
    let spec = SweepSpec {
        base: a.params.params(),
        start: (a.start.x0, a.start.y0),
        axes: vec![
            AxisValues {
                axis: Axis::Param(p1),
                values: v1,
            },
            AxisValues {
                axis: Axis::Param(p2),
                values: v2,
            },
        ],
        starts: None,
        lyapunov: a.lyapunov,
        schedule: schedule(&a.steps, a.transient, a.samples),
    };
    super::validate_spec(&spec, &a.steps)?;
    check_csv(&a.out, "--out")?;
    a.scale.check()?;
    let chunk = a.scale.chunk(&spec)?;
    let plot_opts = a.png.options()?;
    let mut named = vec![("--out".to_string(), a.out.clone())];
    if let Some(png) = &a.png.png {
        named.push(("--png".into(), png.clone()));
        for layer in ["stick_fraction", "lyapunov"]
            .iter()
            .take(a.lyapunov as usize + 1)
        {
            named.push((format!("--png ({layer} layer)"), layer_path(png, layer)));
        }
    }
    check_outputs(
        &named
            .iter()
            .map(|(f, p)| (f.as_str(), Some(p.as_path())))
            .collect::<Vec<_>>(),
    )?;
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let sel = select_engine(&a.engine)?;
    let tol = sel.tolerance(p_max);
    let mut w = SweepWriter::new(
        None,
        Some(&a.out),
        &[p1.name(), p2.name()],
        tol,
        a.samples,
        false,
        a.lyapunov,
    )?;
    let lanes = a.scale.lanes(spec.lanes());
    let all = lanes.len();
    let Some(done) = run_chunks(
        "regime",
        &sel,
        &spec,
        lanes,
        chunk,
        &a.scale,
        &mut w,
        a.engine.quiet,
        &named.iter().map(|n| n.1.as_path()).collect::<Vec<_>>(),
    )?
    else {
        return Ok(());
    };
    let computed = done.computed;
    w.commit(all)?;
    let mut outputs = vec![a.out.clone()];
    if let Some(png) = &a.png.png {
        let layers = regime_layers(&OutputSet::readable(&a.out), spec.lanes())?;
        let names = ["period", "stick_fraction", "lyapunov"];
        let count = if a.lyapunov { 3 } else { 2 };
        for (k, name) in names.iter().enumerate().take(count) {
            let path = if k == 0 {
                png.clone()
            } else {
                layer_path(png, name)
            };
            let map = plot::RegimeMap {
                p1: p1.name(),
                v1: &spec.axes[0].values,
                p2: p2.name(),
                v2: &spec.axes[1].values,
                layer: name,
                values: &layers[k],
                kind: if k == 0 {
                    plot::LayerKind::Categorical
                } else {
                    plot::LayerKind::Continuous
                },
            };
            let title = format!("regime map: {name}, {}", describe_params(&spec.base));
            plot::regime(&path, &plot_opts, &title, &map).map_err(CliError::runtime)?;
            outputs.push(path);
        }
    }
    let outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    write_manifests(
        &RunInfo {
            command: "regime",
            sweep: Some(&spec),
            sel: Some(&sel),
            shard: a.scale.shard,
            started,
            lane_steps: computed as u64 * spec.schedule.total_steps(),
            steps_per_period: spec.schedule.steps_per_period,
            density: None,
            lanes: done.counts(),
        },
        &outputs,
    )?;
    let committed = set.commit().map_err(CliError::runtime)?;
    done.finish(&committed);
    Ok(())
}

/// Period, stick fraction and Lyapunov exponent per lane from a regime CSV
/// (NaN where a lane has none: not computed, or left the domain).
fn regime_layers(summary: &Path, lanes: usize) -> Result<[Vec<f64>; 3], CliError> {
    let mut layers: [Vec<f64>; 3] = std::array::from_fn(|_| vec![f64::NAN; lanes]);
    for line in stream_lines(summary)?.skip(1) {
        let line = line?;
        let c: Vec<&str> = line.split(',').collect();
        let Some(lane) = c
            .get(2)
            .and_then(|l| l.parse::<usize>().ok())
            .filter(|&l| l < lanes)
        else {
            continue;
        };
        let num = |i: usize| {
            c.get(i)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        layers[0][lane] = num(3);
        layers[1][lane] = num(4);
        layers[2][lane] = num(8);
    }
    Ok(layers)
}

/// `map.png` -> `map-<layer>.png`: the file of one more regime layer.
fn layer_path(png: &Path, layer: &str) -> PathBuf {
    let stem = png
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    png.with_file_name(format!("{stem}-{layer}.png"))
}
