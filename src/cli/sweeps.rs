//! The sweep subcommands that write rows per lane: `bifurcation` and
//! `regime`. Lanes run in chunks (a deterministic plan), optionally only a
//! shard of them, optionally through a run directory that survives a kill;
//! the PNG is drawn from the finished CSV, so a resumed run draws the same
//! picture as an uninterrupted one.

use super::commands::{
    RunInfo, Selected, check_csv, check_outputs, chunk_lanes, describe_params, schedule,
    select_engine, write_manifests,
};
use super::*;
use sdsweep::output::npy::write_matrix;
use sdsweep::output::rows::CsvRows;
use sdsweep::output::{OutputSet, check_output_path};
use sdsweep::plot;
use sdsweep::run::{ChunkEvent, ChunkOptions, ChunksDone, SweepWriter, is_npy};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::maps::{Continuation, Direction};
use sdsweep::sweep::{Axis, AxisValues, SweepSpec};
use std::path::{Path, PathBuf};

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

/// The library's chunk loop ([`sdsweep::run::run_chunks`]) with the
/// progress bar (unless `quiet`) and its notices on stderr.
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
    let options = ChunkOptions {
        run_dir: scale.run_dir.clone(),
        resume: scale.resume,
        chunk_lanes: scale.chunk_lanes,
        max_memory_given: scale.max_memory.is_some(),
    };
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
    Ok(sdsweep::run::run_chunks(
        command,
        sel,
        spec,
        lanes,
        chunk,
        &options,
        w,
        outputs,
        &mut events,
    )?)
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

/// After the outputs are committed: the run directory records them and
/// drops its chunk files (a failure there loses nothing: warned).
fn finish(done: ChunksDone, committed: &[PathBuf]) {
    if let Err((dir, e)) = done.finish(committed) {
        eprintln!(
            "sdsweep: the outputs are complete, but {} could not be tidied: {e}",
            dir.display()
        );
    }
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
    commit_rows(w, total)?;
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
        let points = bifurcation_points(&OutputSet::readable(samples), param.name())?;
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
        finish(d, &committed);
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
    commit_rows(w, all)?;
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
    finish(done, &committed);
    Ok(())
}

/// Period, stick fraction and Lyapunov exponent per lane from a regime CSV,
/// its columns found by name (NaN where a lane has none: not computed, or
/// left the domain).
fn regime_layers(summary: &Path, lanes: usize) -> Result<[Vec<f64>; 3], CliError> {
    let mut layers: [Vec<f64>; 3] = std::array::from_fn(|_| vec![f64::NAN; lanes]);
    let table = CsvRows::open(summary).map_err(CliError::runtime)?;
    let column = |name| table.column(name).map_err(CliError::runtime);
    let (lane, period, stick) = (
        column("lane")?,
        column("period")?,
        column("stick_fraction")?,
    );
    let lyapunov = table.find("lyapunov");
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
