//! The sweep subcommands that write rows per lane, `bifurcation` and
//! `regime`, and what every sweep shares (`basin` too): the scale flags,
//! the chunk loop with its progress bar, the run's outputs committed
//! together. Lanes run in chunks (a deterministic plan), optionally only a
//! shard of them, optionally through a run directory that survives a kill;
//! the PNG is drawn from the finished CSV, so a resumed run draws the same
//! picture as an uninterrupted one.

use super::commands::{
    RunInfo, Selected, check_csv, check_outputs, schedule, select_engine, sweep_title,
    write_manifests,
};
use super::*;
use sdsweep::integrate::Schedule;
use sdsweep::output::npy::write_matrix;
use sdsweep::output::rows::CsvRows;
use sdsweep::output::{OutputSet, check_output_path};
use sdsweep::plot;
use sdsweep::run::{
    ChunkEvent, ChunkOptions, ChunksDone, Job, RowSpec, RunError, SummaryExtras, SweepWriter,
    is_npy,
};
use sdsweep::sweep::SweepSpec;
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::maps::{Continuation, Direction, continuation_runs};
use std::path::{Path, PathBuf};

impl ScaleArgs {
    /// The lanes this run computes: all, or this shard's.
    pub(super) fn lanes(&self, total: usize) -> std::ops::Range<usize> {
        self.shard.map_or(0..total, |s| s.lanes(total))
    }

    /// Lanes per chunk: --chunk-lanes, else sized from --max-memory
    /// ([`sdsweep::run::chunk_size`], the lanes' samples counted where the
    /// host holds them); and --resume only with --run-dir.
    pub(super) fn chunk(&self, spec: &SweepSpec, host_samples: bool) -> Result<usize, CliError> {
        if self.resume && self.run_dir.is_none() {
            return Err(CliError::Input(
                "--resume needs --run-dir DIR (the directory of the run to continue)".into(),
            ));
        }
        Ok(sdsweep::run::chunk_size(
            self.chunk_lanes,
            self.max_memory,
            spec,
            host_samples,
        )?)
    }

    /// The chunk loop's options.
    fn options(&self) -> ChunkOptions {
        ChunkOptions {
            run_dir: self.run_dir.clone(),
            resume: self.resume,
            chunk_lanes: self.chunk_lanes,
            max_memory_given: self.max_memory.is_some(),
        }
    }
}

impl SweepArgs {
    /// The largest period searched: --p-max within --samples (>= 1).
    pub(super) fn p_max(&self) -> Result<u32, CliError> {
        sdsweep::sweep::checks::p_max(self.p_max, self.periods.samples).map_err(CliError::input)
    }

    /// Every lane's schedule.
    pub(super) fn schedule(&self) -> Schedule {
        schedule(&self.steps, self.periods.transient, self.periods.samples)
    }
}

/// A sweep under way: its engine, its clock, and its files, which appear
/// together at [`Running::commit`] or not at all.
pub(super) struct Running {
    set: OutputSet,
    started: std::time::Instant,
    /// The engine the lanes run on.
    pub sel: Selected,
}

/// Checks the outputs asked for (by flag), stages every file of the run
/// from here on, and chooses the engine.
pub(super) fn start(
    named: &[(&str, Option<&Path>)],
    engine: &EngineArgs,
) -> Result<Running, CliError> {
    check_outputs(named)?;
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let sel = select_engine(engine)?;
    Ok(Running { set, started, sel })
}

impl Running {
    /// Writes the run's manifest beside each of `outputs`, commits every
    /// file, and (`done`) lets the run directory record them and drop its
    /// chunk files (a failure there loses nothing: warned).
    pub(super) fn commit(
        self,
        run: &RunInfo,
        outputs: &[&Path],
        done: Option<ChunksDone>,
    ) -> Result<(), CliError> {
        write_manifests(run, Some(&self.sel), self.started, outputs)?;
        let committed = self.set.commit().map_err(CliError::runtime)?;
        if let Some(Err((dir, e))) = done.map(|d| d.finish(&committed)) {
            eprintln!(
                "sdsweep: the outputs are complete, but {} could not be tidied: {e}",
                dir.display()
            );
        }
        Ok(())
    }

    /// The library's chunk loop (`run`: [`sdsweep::run::run_chunks`],
    /// [`sdsweep::run::run_basin`] or [`sdsweep::run::run_atlas`]) as a
    /// [`Job`] in chunks of `chunk` lanes writing `outputs`, with the scale
    /// choices of `a`, the progress bar (unless quiet) and its notices on
    /// stderr.
    pub(super) fn chunks<T>(
        &self,
        a: &SweepArgs,
        chunk: usize,
        outputs: &[&Path],
        run: impl FnOnce(Job) -> Result<T, RunError>,
    ) -> Result<T, CliError> {
        let quiet = a.engine.quiet;
        let mut progress = None;
        let mut events = |e: ChunkEvent| match e {
            ChunkEvent::Start {
                lanes,
                steps_per_lane,
            } => progress = Some(super::progress::Progress::new(lanes, steps_per_lane, quiet)),
            ChunkEvent::Advance(n) => {
                if let Some(p) = &progress {
                    p.advance(n);
                }
            }
            ChunkEvent::Finish => {
                if let Some(p) = &progress {
                    p.finish();
                }
            }
            ChunkEvent::Notice(line) => eprintln!("sdsweep: {line}"),
        };
        let options = a.scale.options();
        let job = Job::new(&self.sel, chunk, &options).writing(outputs);
        Ok(run(job.telling(&mut events))?)
    }

    /// The rows of `spec`'s lanes (this shard's) into `w`, chunk by chunk.
    /// `None`: a --resume of a run that finished already.
    fn rows(
        &self,
        command: &str,
        spec: &SweepSpec,
        a: &SweepArgs,
        chunk: usize,
        w: &mut SweepWriter,
        outputs: &[&Path],
    ) -> Result<Option<ChunksDone>, CliError> {
        let lanes = a.scale.lanes(spec.lanes());
        self.chunks(a, chunk, outputs, |job| {
            sdsweep::run::run_chunks(command, spec, lanes, w, job)
        })
    }
}

/// Commits the rows' files and says how many of `lanes` left the model's
/// domain.
fn commit_rows(w: SweepWriter, lanes: usize) -> Result<(), CliError> {
    let not_ok = w.commit()?;
    if not_ok > 0 {
        eprintln!(
            "sdsweep: {not_ok} of {lanes} lanes left the model's domain (see the status column)"
        );
    }
    Ok(())
}

/// A bifurcation's flags, checked before anything runs.
struct BifPlan {
    param: Param,
    spec: SweepSpec,
    p_max: u32,
    density: Option<DensityGrid>,
    chunk: usize,
    plot: sdsweep::plot::PlotOptions,
}

/// Checks every flag of a bifurcation, in the order the errors say them.
fn bifurcation_plan(a: &BifurcationArgs) -> Result<BifPlan, CliError> {
    let (param, mut values) = a.axis.sweep_values()?;
    let p_max = a.run.sweep.p_max()?;
    if a.run.multipliers && a.summary.is_none() {
        return Err(CliError::Input(
            "--multipliers adds summary columns; allowed with --summary FILE".into(),
        ));
    }
    if a.continuation.is_some() {
        // A walk goes through the values in order.
        values.sort_by(f64::total_cmp);
        if a.run.sweep.scale.run_dir.is_some() || a.run.sweep.scale.shard.is_some() {
            return Err(CliError::Input(
                "--continuation walks values in sequence; allowed without --run-dir and --shard"
                    .into(),
            ));
        }
    }
    let params = a.run.sweep.params.params();
    let start = (a.run.start.x0, a.run.start.y0);
    let mut spec = SweepSpec::one_param(params, start, param, values, a.run.sweep.schedule());
    spec.lyapunov = a.run.lyapunov;
    super::validate_spec(&spec, &a.run.sweep.steps)?;
    for (flag, path) in [("--out", &a.out), ("--summary", &a.summary)] {
        if let Some(p) = path {
            check_output_path(flag, p, &["csv", "npy"], "a .csv or .npy file")
                .map_err(CliError::input)?;
        }
    }
    if let Some(p) = &a.density_out {
        check_output_path("--density-out", p, &["npy"], "a .npy file").map_err(CliError::input)?;
    }
    let png = a.run.sweep.png.png.as_ref();
    if a.out.is_none() && a.summary.is_none() && a.density_out.is_none() && png.is_none() {
        return Err(CliError::Input(
            "nothing to write: give --out FILE, --summary FILE, --density WxH --density-out FILE.npy or --png FILE.png".into(),
        ));
    }
    let values = &spec.axes[0].values;
    let density = density_grid(a, values)?;
    let runs = continuation_runs(a.runs, values.len()).map_err(CliError::input)?;
    if a.continuation.is_some() {
        // Each stage runs one lane per run at once.
        let samples = a.run.sweep.periods.samples;
        limits::check_chunk(runs, runs, samples).map_err(CliError::input)?;
    }
    // The host holds samples to write them, or to summarise lanes whose
    // rows need their results (Lyapunov exponents).
    let host_samples = a.out.is_some() || (a.summary.is_some() && a.run.lyapunov);
    let chunk = a.run.sweep.scale.chunk(&spec, host_samples)?;
    let plot = a.run.sweep.png.options()?;
    Ok(BifPlan {
        param,
        spec,
        p_max,
        density,
        chunk,
        plot,
    })
}

/// The density grid: --density WxH, or, for a --png with no samples CSV to
/// draw from, one at the PNG's size (at most a column per value); checked
/// against the host's memory.
fn density_grid(a: &BifurcationArgs, values: &[f64]) -> Result<Option<DensityGrid>, CliError> {
    let png = a.run.sweep.png.png.as_ref();
    let scatter = a.out.as_ref().is_some_and(|p| !is_npy(p));
    let (size, flag) = match (a.density, png) {
        (Some(size), _) => (size, "--density"),
        (None, Some(_)) if !scatter => {
            // A column per value at most: no empty columns between lanes.
            let PngSize { width, height } = a.run.sweep.png.style.png_size;
            let width = width.min(u32::try_from(values.len()).unwrap_or(u32::MAX));
            (PngSize { width, height }, "--png-size")
        }
        (None, _) => return Ok(None),
    };
    if a.density_out.is_none() && png.is_none() {
        return Err(CliError::Input(
            "--density needs --density-out FILE.npy or --png FILE.png".into(),
        ));
    }
    let bins = u64::from(size.width) * u64::from(size.height);
    if size.width == 0 || size.height == 0 || bins > 1 << 28 {
        return Err(CliError::Input(format!(
            "{flag} {}x{}: allowed: W, H >= 1 and W x H <= 2^28 bins",
            size.width, size.height
        )));
    }
    // Counts and stuck counts on the host and the device, and the f64
    // matrix written.
    limits::check_host_bytes(
        &format!("{flag} {}x{}", size.width, size.height),
        bins,
        24,
        "bins",
    )
    .map_err(CliError::input)?;
    let x_range = a.x_range;
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (nx, ny) = (size.width as usize, size.height as usize);
    Ok(Some(DensityGrid::new(nx, ny, (lo, hi), x_range)))
}

/// `bifurcation`.
pub fn bifurcation(a: &BifurcationArgs) -> Result<(), CliError> {
    let plan = bifurcation_plan(a)?;
    let (param, spec) = (plan.param, &plan.spec);
    let named = [
        ("--out", a.out.as_deref()),
        ("--summary", a.summary.as_deref()),
        ("--density-out", a.density_out.as_deref()),
        ("--png", a.run.sweep.png.png.as_deref()),
    ];
    // Every file of the run (manifests and PNG included) appears at the end,
    // together, or none does.
    let running = start(&named, &a.run.sweep.engine)?;
    let rows = RowSpec {
        coords: &[param.name()],
        tol: running.sel.tolerance(plan.p_max),
        sampled_periods: a.run.sweep.periods.samples,
        extra: SummaryExtras {
            continuation: a.continuation.is_some(),
            lyapunov: a.run.lyapunov,
            multipliers: a.run.multipliers,
        },
    };
    let mut w = SweepWriter::new(a.out.as_ref(), a.summary.as_ref(), &rows)?;
    w.density = plan.density;
    let outputs: Vec<&Path> = named.iter().filter_map(|n| n.1).collect();
    let total = a.run.sweep.scale.lanes(spec.lanes()).len();
    let (computed, done) = match a.continuation {
        None => {
            let rows = running.rows(
                "bifurcation",
                spec,
                &a.run.sweep,
                plan.chunk,
                &mut w,
                &outputs,
            )?;
            let Some(d) = rows else {
                return Ok(());
            };
            (d.computed, Some(d))
        }
        Some(choice) => {
            continuation(a, choice, spec, param, &running.sel, &mut w)?;
            (total, None)
        }
    };
    let sweeps: u64 = match a.continuation {
        Some(ContinuationChoice::Both) => 2,
        _ => 1,
    };
    let density = w.density.take();
    commit_rows(w, total)?;
    draw_bifurcation(a, spec, param, density.as_ref(), &plan.plot)?;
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
    let run = RunInfo {
        shard: a.run.sweep.scale.shard,
        lane_steps: sweeps * computed as u64 * spec.schedule.total_steps(),
        density: density_output.as_ref(),
        lanes: done.as_ref().and_then(ChunksDone::counts),
        ..RunInfo::of("bifurcation", spec)
    };
    running.commit(&run, &outputs, done)
}

/// A continuation bifurcation: every direction asked for walked into `w`.
fn continuation(
    a: &BifurcationArgs,
    choice: ContinuationChoice,
    spec: &SweepSpec,
    param: Param,
    sel: &Selected,
    w: &mut SweepWriter,
) -> Result<(), CliError> {
    let directions: &[Direction] = match choice {
        ContinuationChoice::Up => &[Direction::Up],
        ContinuationChoice::Down => &[Direction::Down],
        ContinuationChoice::Both => &[Direction::Up, Direction::Down],
    };
    let values = &spec.axes[0].values;
    let runs = continuation_runs(a.runs, values.len()).map_err(CliError::input)?;
    let progress = super::progress::Progress::new(
        (values.len() * directions.len()) as u64,
        spec.schedule.total_steps(),
        a.run.sweep.engine.quiet,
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
            lyapunov: a.run.lyapunov,
        };
        sdsweep::run::write_continuation(&c, sel, w, &mut |n| progress.advance(n))?;
    }
    progress.finish();
    Ok(())
}

/// The density matrix (--density-out) and the PNG: the density grid's, or
/// every sample of the finished samples CSV.
fn draw_bifurcation(
    a: &BifurcationArgs,
    spec: &SweepSpec,
    param: Param,
    density: Option<&DensityGrid>,
    opts: &plot::PlotOptions,
) -> Result<(), CliError> {
    let title = sweep_title("bifurcation diagram", spec);
    let png = a.run.sweep.png.png.as_ref();
    if let Some(d) = density {
        if let Some(path) = &a.density_out {
            let data: Vec<f64> = d.counts.iter().map(|&c| f64::from(c)).collect();
            write_matrix(path, d.ny, d.nx, &data).map_err(CliError::runtime)?;
        }
        if let Some(png) = png {
            let grid = plot::DensityGrid {
                counts: &d.counts,
                stuck_counts: Some(&d.stuck),
                nx: d.nx,
                ny: d.ny,
                param_range: d.param_range,
                x_range: d.x_range,
            };
            plot::bifurcation_density(png, opts, &title, param.name(), &grid)
                .map_err(CliError::runtime)?;
        }
    } else if let Some(png) = png {
        // Without a density grid there is a samples CSV (density_grid).
        let samples = a.out.as_ref().filter(|p| !is_npy(p)).ok_or_else(|| {
            CliError::Input(
                "--png of a bifurcation needs --out samples.csv or --density WxH".into(),
            )
        })?;
        let points = bifurcation_points(&OutputSet::readable(samples), param.name())?;
        let values = &spec.axes[0].values;
        let (lo, hi) = (values[0], values[values.len() - 1]);
        let range = (lo < hi).then_some((lo.min(hi), lo.max(hi)));
        plot::bifurcation(png, opts, &title, param.name(), &points, range)
            .map_err(CliError::runtime)?;
    }
    Ok(())
}

/// Most samples drawn in a bifurcation PNG; past it every k-th row is drawn.
const MAX_PLOT_POINTS: usize = 20_000_000;

/// (parameter, x, stuck) of every row of a samples CSV (every k-th past
/// [`MAX_PLOT_POINTS`]), its columns found by name (`param`, `x`, `mode`),
/// for the PNG; the file is read twice as a stream.
fn bifurcation_points(samples: &Path, param: &str) -> Result<Vec<plot::BifPoint>, CliError> {
    let mut rows = 0usize;
    for row in CsvRows::open(samples).map_err(CliError::runtime)?.rows() {
        row.map_err(CliError::runtime)?;
        rows += 1;
    }
    let every = rows.div_ceil(MAX_PLOT_POINTS).max(1);
    let table = CsvRows::open(samples).map_err(CliError::runtime)?;
    let column = |name| table.column(name).map_err(CliError::runtime);
    let (p, x, mode) = (column(param)?, column("x")?, column("mode")?);
    let mut points = Vec::with_capacity(rows / every + 1);
    for row in table.rows().step_by(every) {
        let row = row.map_err(CliError::runtime)?;
        if let (Some(param), Some(x)) = (row.number(p), row.number(x)) {
            points.push(plot::BifPoint {
                param,
                x,
                stuck: row.get(mode) == Some("stick"),
            });
        }
    }
    Ok(points)
}

/// `regime`.
pub fn regime(a: &RegimeArgs) -> Result<(), CliError> {
    let (spec, p_max) = regime_spec(a)?;
    // Summaries only, unless Lyapunov exponents need the lanes' results.
    let chunk = a.run.sweep.scale.chunk(&spec, a.run.lyapunov)?;
    let plot_opts = a.run.sweep.png.options()?;
    let mut named = vec![("--out".to_string(), a.out.clone())];
    if let Some(png) = &a.run.sweep.png.png {
        named.push(("--png".into(), png.clone()));
        for layer in ["stick_fraction", "lyapunov"]
            .iter()
            .take(a.run.lyapunov as usize + 1)
        {
            named.push((format!("--png ({layer} layer)"), layer_path(png, layer)));
        }
    }
    let checked: Vec<(&str, Option<&Path>)> = named
        .iter()
        .map(|(f, p)| (f.as_str(), Some(p.as_path())))
        .collect();
    let running = start(&checked, &a.run.sweep.engine)?;
    let [p1, p2] = [0, 1].map(|i| spec.axes[i].axis.name());
    let rows = RowSpec {
        coords: &[p1, p2],
        tol: running.sel.tolerance(p_max),
        sampled_periods: a.run.sweep.periods.samples,
        extra: SummaryExtras {
            continuation: false,
            lyapunov: a.run.lyapunov,
            multipliers: a.run.multipliers,
        },
    };
    let mut w = SweepWriter::new(None, Some(&a.out), &rows)?;
    let all = a.run.sweep.scale.lanes(spec.lanes()).len();
    let outputs: Vec<&Path> = named.iter().map(|n| n.1.as_path()).collect();
    let Some(done) = running.rows("regime", &spec, &a.run.sweep, chunk, &mut w, &outputs)? else {
        return Ok(());
    };
    commit_rows(w, all)?;
    let mut outputs = vec![a.out.clone()];
    if let Some(png) = &a.run.sweep.png.png {
        outputs.extend(draw_regime(a, &spec, p_max, png, &plot_opts)?);
    }
    let outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    let run = RunInfo {
        shard: a.run.sweep.scale.shard,
        lane_steps: done.computed as u64 * spec.schedule.total_steps(),
        lanes: done.counts(),
        ..RunInfo::of("regime", &spec)
    };
    running.commit(&run, &outputs, Some(done))
}

/// A regime map's flags, checked: its sweep and the largest period searched.
fn regime_spec(a: &RegimeArgs) -> Result<(SweepSpec, u32), CliError> {
    let [(p1, v1), (p2, v2)] = a.axes()?;
    let p_max = a.run.sweep.p_max()?;
    if a.run.sweep.png.png.is_some() {
        limits::check_host_bytes(
            "regime --png",
            (v1.len() * v2.len()) as u64,
            limits::REGIME_PLOT_BYTES_PER_LANE,
            "cells",
        )
        .map_err(CliError::input)?;
    }
    let mut spec = SweepSpec::two_params(
        a.run.sweep.params.params(),
        (a.run.start.x0, a.run.start.y0),
        (p1, v1),
        (p2, v2),
        a.run.sweep.schedule(),
    );
    spec.lyapunov = a.run.lyapunov;
    super::validate_spec(&spec, &a.run.sweep.steps)?;
    check_csv(&a.out, "--out")?;
    Ok((spec, p_max))
}

/// The regime map's PNGs, one per layer (period at `png`, the others beside
/// it), drawn from the finished CSV; their paths.
fn draw_regime(
    a: &RegimeArgs,
    spec: &SweepSpec,
    p_max: u32,
    png: &Path,
    opts: &plot::PlotOptions,
) -> Result<Vec<PathBuf>, CliError> {
    let layers = regime_layers(&OutputSet::readable(&a.out), spec.lanes())?;
    let names = ["period", "stick_fraction", "lyapunov", "mult_max"];
    let asked = [true, true, a.run.lyapunov, a.run.multipliers];
    let mut written = Vec::new();
    for (k, name) in names.iter().enumerate().filter(|(k, _)| asked[*k]) {
        let path = if k == 0 {
            png.to_path_buf()
        } else {
            layer_path(png, name)
        };
        let map = plot::RegimeMap {
            p1: spec.axes[0].axis.name(),
            v1: &spec.axes[0].values,
            p2: spec.axes[1].axis.name(),
            v2: &spec.axes[1].values,
            layer: name,
            values: &layers[k],
            kind: match *name {
                "period" => plot::LayerKind::Periods { p_max },
                "lyapunov" => plot::LayerKind::Diverging,
                _ => plot::LayerKind::Continuous,
            },
        };
        let title = sweep_title(&format!("regime map: {name}"), spec);
        plot::regime(&path, opts, &title, &map).map_err(CliError::runtime)?;
        written.push(path);
    }
    Ok(written)
}

/// Period, stick fraction, Lyapunov exponent and largest multiplier
/// modulus per lane from a regime CSV, its columns found by name (NaN where
/// a lane has none: not computed, no period, or left the domain).
fn regime_layers(summary: &Path, lanes: usize) -> Result<[Vec<f64>; 4], CliError> {
    let mut layers: [Vec<f64>; 4] = std::array::from_fn(|_| vec![f64::NAN; lanes]);
    let table = CsvRows::open(summary).map_err(CliError::runtime)?;
    let column = |name| table.column(name).map_err(CliError::runtime);
    let (lane, period, stick) = (
        column("lane")?,
        column("period")?,
        column("stick_fraction")?,
    );
    let lyapunov = table.find("lyapunov");
    let mult_max = table.find("mult_max");
    for row in table.rows() {
        let row = row.map_err(CliError::runtime)?;
        let Some(lane) = row
            .get(lane)
            .and_then(|l| l.parse::<usize>().ok())
            .filter(|&l| l < lanes)
        else {
            continue;
        };
        let num = |col: Option<usize>| col.and_then(|c| row.number(c)).unwrap_or(f64::NAN);
        layers[0][lane] = num(Some(period));
        layers[1][lane] = num(Some(stick));
        layers[2][lane] = num(lyapunov);
        layers[3][lane] = num(mult_max);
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
