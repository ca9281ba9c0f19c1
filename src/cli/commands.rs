//! One function per subcommand: validate, run, write.

use super::report::{Format, render};
use super::*;
use sdsweep::analysis;
use sdsweep::integrate::{LaneState, Schedule, Status, run_lane};
use sdsweep::output::manifest::Manifest;
use sdsweep::output::{AtomicFile, OutputError, OutputSet, check_output_path, push_f64};
use sdsweep::plot;
use sdsweep::sweep::maps::{BasinSpec, basin_map};
use sdsweep::sweep::{Precision, SweepSpec};
use serde::Serialize;
use std::io::Write;

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Devices => devices(),
        Command::Equilibria(a) => equilibria(&a),
        Command::Fold(a) => fold(&a),
        Command::Energies(a) => energies(&a),
        Command::Orbit(a) => orbit(&a),
        Command::Bifurcation(a) => super::sweeps::bifurcation(&a),
        Command::Basin(a) => basin(&a),
        Command::Regime(a) => super::sweeps::regime(&a),
        Command::Merge(a) => Ok(sdsweep::run::merge(&a.out, &a.shards)?),
        Command::SlidingRegion(a) => sliding_region(&a),
        Command::Figures(a) => super::figures::figures(&a),
        Command::Bench(a) => super::bench::bench(&a),
    }
}

fn print(s: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(s.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        // A closed pipe (`| head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::runtime(e)),
    }
}

fn emit<T: Serialize>(value: &T, format: Format) -> Result<(), CliError> {
    print(&render(value, format).map_err(CliError::runtime)?)
}

fn valid_params(a: &ParamArgs) -> Result<Params, CliError> {
    let p = a.params();
    p.validate().map_err(CliError::input)?;
    Ok(p)
}

/// One adapter as `devices` prints it.
#[derive(Serialize)]
struct DeviceRow {
    name: String,
    backend: String,
    device_type: String,
    f64: bool,
}

fn devices() -> Result<(), CliError> {
    let rows: Vec<DeviceRow> = sdsweep::gpu::list_adapters()
        .into_iter()
        .map(|a| DeviceRow {
            name: a.name,
            backend: a.backend,
            device_type: a.device_type,
            f64: a.f64,
        })
        .collect();
    if rows.is_empty() {
        eprintln!(
            "sdsweep: no GPU adapter found; sweeps will run on the native CPU path (--backend cpu)"
        );
        return Ok(());
    }
    emit(&rows, Format::Table)
}

/// The GPU engine on the adapter `filter` picks (or the best one).
pub(super) use sdsweep::engine::gpu_engine;

/// One equilibrium as `equilibria` prints it: the quartic's root, the
/// closed form's, their type and eigenvalues.
#[derive(Serialize)]
struct EquilibriumRow {
    x: f64,
    x_closed_form: Option<f64>,
    kind: analysis::EquilibriumKind,
    eigenvalue_1_re: f64,
    eigenvalue_1_im: f64,
    eigenvalue_2_re: f64,
    eigenvalue_2_im: f64,
}

fn equilibria(a: &AnalysisArgs) -> Result<(), CliError> {
    let p = valid_params(&a.params)?;
    let closed = analysis::equilibria_closed_form(&p);
    let rows: Vec<EquilibriumRow> = analysis::equilibria(&p)
        .into_iter()
        .map(|e| EquilibriumRow {
            x: e.x,
            x_closed_form: closed
                .iter()
                .copied()
                .min_by(|u, v| (u - e.x).abs().total_cmp(&(v - e.x).abs())),
            kind: e.kind,
            eigenvalue_1_re: e.eigenvalues[0].0,
            eigenvalue_1_im: e.eigenvalues[0].1,
            eigenvalue_2_re: e.eigenvalues[1].0,
            eigenvalue_2_im: e.eigenvalues[1].1,
        })
        .collect();
    emit(&rows, a.format)
}

fn fold(a: &FoldArgs) -> Result<(), CliError> {
    let p = valid_params(&a.analysis.params)?;
    let (key, result) = match a.vary {
        FoldVary::Alpha => ("alpha_star", analysis::fold_alpha(&p)),
        FoldVary::MuK => ("mu_k_star", analysis::fold_mu_k(&p)),
    };
    let fold = result.map_err(CliError::runtime)?;
    let mut m = serde_json::Map::new();
    m.insert(key.into(), fold.value.into());
    m.insert("x".into(), fold.x.into());
    m.insert("residual".into(), fold.residual.into());
    match a.vary {
        FoldVary::Alpha => m.insert("mu_k".into(), p.mu_k.into()),
        FoldVary::MuK => m.insert("alpha".into(), p.alpha.into()),
    };
    m.insert("g1".into(), p.g1.into());
    emit(&m, a.analysis.format)
}

fn energies(a: &AnalysisArgs) -> Result<(), CliError> {
    let p = valid_params(&a.params)?;
    let e = analysis::energies(&p).map_err(CliError::runtime)?;
    emit(&e, a.format)
}

pub(super) fn schedule(steps: &StepArgs, transient: u32, samples: u32) -> Schedule {
    Schedule {
        user_period: steps.period,
        ..Schedule::new(steps.steps_per_period, transient, samples)
    }
}

/// Periods of an orbit integrated at a time: the rows of one segment are
/// written before the next is computed, so memory stays bounded however
/// long the orbit (about 64k trajectory points per segment).
fn orbit_segment_periods(steps_per_period: u32) -> u32 {
    (65_536 / steps_per_period.max(1)).max(1)
}

/// Most trajectory points an orbit's PNG draws: the last ones (the settled
/// orbit); a shorter orbit is drawn whole.
const ORBIT_PLOT_POINTS: usize = 2_000_000;

fn orbit(a: &OrbitArgs) -> Result<(), CliError> {
    let p = a.params.params();
    p.validate_start(a.start.x0, a.start.y0)
        .map_err(CliError::input)?;
    if a.periods == 0 {
        return Err(CliError::Input("--periods = 0; allowed: N >= 1".into()));
    }
    let sched = schedule(&a.steps, a.transient, a.periods);
    sched.validate(&p).map_err(CliError::input)?;
    if let Some(t) = a.steps.period {
        check_period_used(t, p.w == 0.0, p.w)?;
    }
    check_csv(&a.out, "--out")?;
    let plot_opts = a.png.options()?;
    check_outputs(&[
        ("--out", Some(a.out.as_path())),
        ("--png", a.png.png.as_deref()),
    ])?;
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let t_from = f64::from(a.transient) * sched.period(&p);
    let mut file = AtomicFile::create(&a.out).map_err(CliError::runtime)?;
    let mut line = String::from("t,x,y,mode\n");
    let mut plot_points: std::collections::VecDeque<(f64, f64, bool)> =
        std::collections::VecDeque::new();
    let mut dropped = 0u64;
    // The orbit in segments of whole periods, each continued from the last
    // one's final state (the state carries the time, so the points are the
    // same as one run's), its rows streamed to the file.
    let total = sched.total_periods();
    let segment = u64::from(orbit_segment_periods(sched.steps_per_period));
    let mut state = LaneState::start(&p, a.start.x0, a.start.y0);
    let mut done = 0u64;
    let mut first = true;
    while done < total && state.status == Status::Ok {
        let n = segment.min(total - done);
        let seg = Schedule {
            transient: 0,
            samples: n as u32,
            ..sched
        };
        let r = run_lane(&p, &seg, state, true);
        // Each segment starts with the point the previous one ended on.
        let skip = usize::from(!first);
        first = false;
        for pt in r
            .trajectory
            .iter()
            .flatten()
            .skip(skip)
            .filter(|pt| pt.t >= t_from)
        {
            push_f64(&mut line, pt.t);
            line.push(',');
            push_f64(&mut line, pt.x);
            line.push(',');
            push_f64(&mut line, pt.y);
            line.push(',');
            line.push_str(pt.mode.name());
            line.push('\n');
            if line.len() > 1 << 16 {
                write_str(&mut file, &mut line, &a.out)?;
            }
            if a.png.png.is_some() {
                if plot_points.len() == ORBIT_PLOT_POINTS {
                    plot_points.pop_front();
                    dropped += 1;
                }
                plot_points.push_back((pt.x, pt.y, pt.mode == sdsweep::model::Mode::Stick));
            }
        }
        state = r.final_state;
        done += n;
    }
    write_str(&mut file, &mut line, &a.out)?;
    file.commit().map_err(CliError::runtime)?;
    if let Some(png) = &a.png.png {
        let curve = plot::Curve::new(plot_points.iter().map(|&(x, y, _)| (x, y)).collect())
            .with_stuck(plot_points.iter().map(|&(_, _, s)| s).collect());
        let mut title = format!("orbit, {}", describe_params(&p));
        if dropped > 0 {
            title.push_str(&format!(", last {ORBIT_PLOT_POINTS} points"));
        }
        plot::phase_portrait(png, &plot_opts, &title, &[curve], &[], Some(p.v0))
            .map_err(CliError::runtime)?;
    }
    let mut outputs = vec![a.out.as_path()];
    outputs.extend(a.png.png.as_deref());
    write_manifests(
        &RunInfo {
            command: "orbit",
            sweep: None,
            sel: None,
            shard: None,
            started,
            lane_steps: state.period * u64::from(sched.steps_per_period),
            steps_per_period: sched.steps_per_period,
            density: None,
            lanes: None,
        },
        &outputs,
    )?;
    set.commit().map_err(CliError::runtime)?;
    if state.status != Status::Ok {
        eprintln!(
            "sdsweep: the orbit stopped at t = {}: {}",
            state.period as f64 * sched.period(&p),
            state.status
        );
    }
    Ok(())
}

pub(super) fn write_str(
    file: &mut AtomicFile,
    buf: &mut String,
    path: &std::path::Path,
) -> Result<(), CliError> {
    file.writer().write_all(buf.as_bytes()).map_err(|source| {
        CliError::runtime(OutputError::Io {
            path: path.to_path_buf(),
            source,
        })
    })?;
    buf.clear();
    Ok(())
}

/// Checks, before any work, that no two of a run's outputs (their
/// manifests included) are one file, and removes the temporaries that
/// killed runs left for them.
/// Checks a run's outputs, by flag (`None`: not asked for), before any
/// work: no two on one file (manifests included); and removes dead runs'
/// temporaries of their names.
pub(super) fn check_outputs(named: &[(&str, Option<&std::path::Path>)]) -> Result<(), CliError> {
    let outputs: Vec<(&str, &std::path::Path)> = named
        .iter()
        .filter_map(|&(f, p)| p.map(|p| (f, p)))
        .collect();
    let all = sdsweep::output::with_manifests(&outputs);
    sdsweep::output::check_distinct(&all).map_err(CliError::input)?;
    let targets: Vec<&std::path::Path> = all.iter().map(|(_, p)| p.as_path()).collect();
    sdsweep::output::remove_stale_temporaries(&targets);
    Ok(())
}

pub(super) fn check_csv(path: &std::path::Path, flag: &str) -> Result<(), CliError> {
    check_output_path(flag, path, &["csv"], "a .csv file").map_err(CliError::input)
}

pub(super) use sdsweep::engine::Selected;

/// The engine `--backend` asks for, and the precision its lanes run in;
/// says on stderr where the lanes run (and why not on a GPU, when `auto`
/// found none).
pub(super) fn select_engine(e: &EngineArgs) -> Result<Selected, CliError> {
    use sdsweep::engine::{Backend, PrecisionChoice as P};
    let backend = match e.backend {
        BackendChoice::Auto => Backend::Auto,
        BackendChoice::Gpu => Backend::Gpu,
        BackendChoice::Cpu => Backend::Cpu,
    };
    let precision = match e.precision {
        PrecisionChoice::Auto => P::Auto,
        PrecisionChoice::F32 => P::F32,
        PrecisionChoice::F64 => P::F64,
    };
    let chosen = sdsweep::engine::select(backend, precision, e.adapter.as_deref())?;
    if let Some(err) = &chosen.fell_back {
        eprintln!("sdsweep: no GPU adapter ({err}); falling back to the native CPU path");
    }
    let sel = chosen.selected;
    eprintln!(
        "sdsweep: running on {} ({})",
        sel.engine.describe(),
        sel.precision.name()
    );
    Ok(sel)
}

/// What a run was, for its manifest.
#[derive(Clone, Copy)]
pub(super) struct RunInfo<'a> {
    /// The subcommand.
    pub command: &'a str,
    /// The sweep, when there is one.
    pub sweep: Option<&'a SweepSpec>,
    /// The engine, when one ran (else the single-thread reference).
    pub sel: Option<&'a Selected>,
    /// The shard computed.
    pub shard: Option<sdsweep::run::Shard>,
    /// When the run started.
    pub started: std::time::Instant,
    /// Aligned lane-steps computed.
    pub lane_steps: u64,
    /// Steps per period.
    pub steps_per_period: u32,
    /// The density grid written, if any.
    pub density: Option<&'a sdsweep::output::manifest::DensityOutput>,
    /// Lanes computed and reused, for runs through a run directory.
    pub lanes: Option<sdsweep::output::manifest::LaneCounts>,
}

/// Writes the run's manifest beside each of its outputs.
pub(super) fn write_manifests(run: &RunInfo, outputs: &[&std::path::Path]) -> Result<(), CliError> {
    let RunInfo {
        command,
        sweep,
        sel,
        shard,
        started,
        lane_steps,
        steps_per_period,
        density,
        lanes,
    } = *run;
    let wall = started.elapsed().as_secs_f64();
    let m = Manifest {
        tool: sdsweep::output::manifest::tool_version(),
        command: command.to_string(),
        args: std::env::args().skip(1).collect(),
        sweep: sweep.cloned(),
        backend: sel.map_or("cpu", |s| s.backend).to_string(),
        adapter: sel.map_or_else(
            || "cpu (f64 reference, 1 thread)".to_string(),
            |s| s.engine.describe(),
        ),
        precision: sel
            .map_or(Precision::F64, |s| s.precision)
            .name()
            .to_string(),
        steps_per_period,
        wall_time_s: wall,
        lane_steps_per_s: lane_steps as f64 / wall.max(1e-9),
        outputs: outputs.iter().map(|p| p.to_path_buf()).collect(),
        shard,
        density: density.cloned(),
        // Sizes of the files as written (still staged in the run's output
        // set, so read at their temporaries).
        output_bytes: outputs
            .iter()
            .map(|p| {
                std::fs::metadata(sdsweep::output::OutputSet::readable(p)).map_or(0, |m| m.len())
            })
            .collect(),
        merged_from: Vec::new(),
        lanes,
    };
    for out in outputs {
        m.write_beside(out).map_err(CliError::runtime)?;
    }
    Ok(())
}

fn basin(a: &BasinArgs) -> Result<(), CliError> {
    // The labels and summaries of every cell are held until the labels are
    // final: the grid's size is checked before anything is built.
    let (gx, gy) = a.grids()?;
    let cells = check_grid_lanes("basin --x by --y", gx.n, gy.n)?;
    sdsweep::sweep::limits::check_host_bytes(
        &format!("basin {} x {}", gx.n, gy.n),
        cells,
        sdsweep::sweep::limits::BASIN_BYTES_PER_LANE,
        "cells",
    )
    .map_err(CliError::input)?;
    let x = gx.values("--x")?;
    let y = gy.values("--y")?;
    if a.samples == 0 {
        return Err(CliError::Input("--samples = 0; allowed: N >= 1".into()));
    }
    let p_max = super::p_max(a.p_max, a.samples)?;
    if !(a.match_tol.is_finite() && a.match_tol > 0.0) {
        return Err(CliError::Input(format!(
            "--match-tol = {}; allowed: a finite tolerance > 0",
            a.match_tol
        )));
    }
    let basin = BasinSpec {
        params: a.params.params(),
        x,
        y,
        schedule: schedule(&a.steps, a.transient, a.samples),
        p_max,
        match_tol: a.match_tol,
    };
    let spec = basin.sweep();
    validate_spec(&spec, &a.steps)?;
    let chunk = sdsweep::run::chunk_size(None, None, &spec)?;
    for (flag, path) in [("--out", &a.out), ("--labels", &a.labels)] {
        if let Some(p) = path {
            check_csv(p, flag)?;
        }
    }
    let plot_opts = a.png.options()?;
    let named = [
        ("--out", a.out.as_deref()),
        ("--labels", a.labels.as_deref()),
        ("--png", a.png.png.as_deref()),
    ];
    check_outputs(&named)?;
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let sel = select_engine(&a.engine)?;
    let (engine, precision) = (&sel.engine, sel.precision);
    let progress = super::progress::Progress::new(
        spec.lanes() as u64,
        spec.schedule.total_steps(),
        a.engine.quiet,
    );
    let map = basin_map(engine.as_ref(), &basin, precision, chunk, |n| {
        progress.advance(n as u64)
    })?;
    let (labelling, summaries) = (map.labelling, map.summaries);
    progress.finish();
    if let Some(path) = &a.out {
        // Rows streamed to the file in blocks, not rendered whole.
        let mut file = AtomicFile::create(path).map_err(CliError::runtime)?;
        let mut text = String::from("x0,y0,label,period,stick_fraction,status\n");
        for (lane, (label, s)) in labelling.labels.iter().zip(&summaries).enumerate() {
            let c = spec.lane_coords(lane);
            push_f64(&mut text, c[0]);
            text.push(',');
            push_f64(&mut text, c[1]);
            text.push_str(&format!(",{label},"));
            if s.status == Status::Ok {
                text.push_str(&format!("{},", s.period));
                push_f64(&mut text, s.stick_fraction);
            } else {
                text.push(',');
            }
            text.push(',');
            text.push_str(s.status.name());
            text.push('\n');
            if text.len() > 1 << 16 {
                write_str(&mut file, &mut text, path)?;
            }
        }
        write_str(&mut file, &mut text, path)?;
        file.commit().map_err(CliError::runtime)?;
    }
    let rows = label_rows(&labelling);
    if let Some(path) = &a.labels {
        let text = render(&rows, Format::Csv).map_err(CliError::runtime)?;
        AtomicFile::write_all(path, text.as_bytes()).map_err(CliError::runtime)?;
    }
    if let Some(png) = &a.png.png {
        let legend: Vec<(i32, String)> = rows.iter().map(|r| (r.label, r.name.clone())).collect();
        let map = plot::BasinMap {
            x_values: &basin.x,
            y_values: &basin.y,
            labels: &labelling.labels,
            legend: &legend,
        };
        let title = format!("basins of attraction, {}", describe_params(&spec.base));
        plot::basin(png, &plot_opts, &title, &map).map_err(CliError::runtime)?;
    }
    let outputs: Vec<&std::path::Path> =
        [a.out.as_deref(), a.labels.as_deref(), a.png.png.as_deref()]
            .into_iter()
            .flatten()
            .collect();
    write_manifests(
        &RunInfo {
            command: "basin",
            sweep: Some(&spec),
            sel: Some(&sel),
            shard: None,
            started,
            lane_steps: spec.lane_steps(),
            steps_per_period: spec.schedule.steps_per_period,
            density: None,
            lanes: None,
        },
        &outputs,
    )?;
    set.commit().map_err(CliError::runtime)?;
    emit(&rows, a.format)
}

/// One attractor as the label table and the basin fractions print it.
#[derive(Serialize)]
struct LabelRow {
    label: i32,
    name: String,
    kind: sdsweep::classify::labels::AttractorKind,
    period: u32,
    stick_fraction: f64,
    above_fraction: f64,
    well: sdsweep::classify::labels::WellSide,
    stick_in: Option<f64>,
    stick_out: Option<f64>,
    cells: usize,
    fraction: f64,
    points: String,
}

fn label_rows(l: &sdsweep::classify::labels::Labelling) -> Vec<LabelRow> {
    let (fractions, lost) = l.fractions();
    let mut rows: Vec<LabelRow> = l
        .attractors
        .iter()
        .zip(fractions)
        .map(|(a, fraction)| LabelRow {
            label: a.label,
            name: a.describe(),
            kind: a.kind,
            period: a.period,
            stick_fraction: a.stick_fraction,
            above_fraction: a.above_fraction,
            well: a.well,
            stick_in: a.stick_segment.map(|s| s.0),
            stick_out: a.stick_segment.map(|s| s.1),
            cells: a.lanes,
            fraction,
            points: a
                .points
                .iter()
                .map(|(x, y)| format!("{x:?} {y:?}"))
                .collect::<Vec<_>>()
                .join(";"),
        })
        .collect();
    if l.lost > 0 {
        rows.push(LabelRow {
            label: -1,
            name: "lost contact or diverged".into(),
            kind: sdsweep::classify::labels::AttractorKind::Aperiodic,
            period: 0,
            stick_fraction: f64::NAN,
            above_fraction: f64::NAN,
            well: sdsweep::classify::labels::WellSide::Single,
            stick_in: None,
            stick_out: None,
            cells: l.lost,
            fraction: lost,
            points: String::new(),
        });
    }
    rows
}

/// `alpha 0.4, g1 2, ...`: a plot subtitle naming every parameter.
pub(super) fn describe_params(p: &Params) -> String {
    sdsweep::model::Param::ALL
        .iter()
        .map(|&q| format!("{} {}", q.name(), p.get(q)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn sliding_region(a: &SlidingRegionArgs) -> Result<(), CliError> {
    let p = valid_params(&a.params)?;
    if p.w == 0.0 {
        return Err(CliError::Input(
            "--w = 0: the stick region is drawn over one forcing period; allowed: w > 0".into(),
        ));
    }
    let (x_lo, x_hi) = (a.x_range.lo, a.x_range.hi);
    if a.nx < 3 || a.nt < 3 {
        return Err(CliError::Input(format!(
            "--nx {} --nt {}: allowed: each >= 3",
            a.nx, a.nt
        )));
    }
    let plot_opts = a.png.options()?;
    let report = analysis::sliding_region_topology(&p, a.nx, a.nt, (x_lo, x_hi))
        .map_err(CliError::runtime)?;
    let mut out = serde_json::to_value(report).map_err(CliError::runtime)?;
    if let Some(f_hi) = a.transitions_to {
        if !(f_hi.is_finite() && f_hi > 0.0) {
            return Err(CliError::Input(format!(
                "--transitions-to {f_hi}: allowed: a finite F > 0"
            )));
        }
        let grid = analysis::SlidingGrid {
            nx: a.nx,
            nt: a.nt,
            x_min: x_lo,
            x_max: x_hi,
        };
        let tr = analysis::sliding_region_transitions(
            &Params { f: 0.0, ..p },
            0.0,
            f_hi,
            0.01,
            1e-5,
            &grid,
        )
        .map_err(CliError::runtime)?;
        let rows: Vec<serde_json::Value> = tr
            .iter()
            .map(|t| {
                serde_json::json!({
                    "f": t.f,
                    "components_below": t.below.components, "components_above": t.above.components,
                    "holes_below": t.below.holes, "holes_above": t.above.holes,
                })
            })
            .collect();
        out["transitions"] = serde_json::Value::Array(rows);
    }
    if let Some(png) = &a.png.png {
        let period = std::f64::consts::TAU / p.w;
        let inside = analysis::sliding_region_mask(&p, (x_lo, x_hi), a.nx, a.nt);
        let region = plot::SlidingRegion {
            x_range: (x_lo, x_hi),
            t_range: (0.0, period),
            nx: a.nx,
            nt: a.nt,
            inside: &inside,
            overlays: &[],
        };
        let title = format!("stick region over one period, f = {}", p.f);
        plot::sliding_region(png, &plot_opts, &title, &region).map_err(CliError::runtime)?;
    }
    emit(&out, a.format)
}
