//! One function per subcommand: validate, run, write.

use super::report::{Format, render};
use super::*;
use sdsweep::analysis;
use sdsweep::integrate::{LaneState, Schedule, Status, TrajectoryPoint, dense_orbit};
use sdsweep::output::manifest::Manifest;
use sdsweep::output::{AtomicFile, OutputError, OutputSet, check_output_path, push_f64};
use sdsweep::plot;
use sdsweep::sweep::{Precision, SweepSpec};
use serde::Serialize;
use std::io::Write;

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Devices(a) => devices(&a),
        Command::Equilibria(a) => equilibria(&a),
        Command::Fold(a) => fold(&a),
        Command::Energies(a) => energies(&a),
        Command::Orbit(a) => orbit(&a),
        Command::Bifurcation(a) => super::sweeps::bifurcation(&a),
        Command::Bifurcations(a) => super::bifurcations::bifurcations(&a),
        Command::Basin(a) => super::basin::basin(&a),
        Command::Atlas(a) => super::atlas::atlas(&a),
        Command::Regime(a) => super::sweeps::regime(&a),
        Command::Merge(a) => Ok(sdsweep::run::merge(&a.out, &a.shards)?),
        Command::SlidingRegion(a) => sliding_region(&a),
        Command::Figures(a) => super::figures::figures(&a),
        Command::Bench(a) => super::bench::bench(&a),
    }
}

/// Writes `s` to stdout; a closed pipe (`| head`) is not an error.
pub(super) fn print(s: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(s.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        // A closed pipe (`| head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::runtime(e)),
    }
}

/// Prints `value` on stdout in `format`.
pub(super) fn emit<T: Serialize>(value: &T, format: Format) -> Result<(), CliError> {
    print(&render(value, format).map_err(CliError::runtime)?)
}

fn valid_params(p: Params) -> Result<Params, CliError> {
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

fn devices(a: &DevicesArgs) -> Result<(), CliError> {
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
    emit(&rows, a.format.format)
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

fn equilibria(a: &EquilibriaArgs) -> Result<(), CliError> {
    let p = valid_params(a.params.params())?;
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
    emit(&rows, a.format.format)
}

fn fold(a: &FoldArgs) -> Result<(), CliError> {
    let p = valid_params(a.params.params())?;
    let (key, result) = match a.vary {
        FoldVary::Alpha => ("alpha_star", analysis::fold_alpha(&p)),
        FoldVary::MuK => ("mu_k_star", analysis::fold_mu_k(&p)),
    };
    let fold = result.map_err(CliError::runtime)?;
    // The parameters held fixed first: alpha* depends on mu_k (0.6765 at
    // the default 0.05, the paper's 0.4955 at 0.1), so it is read with it.
    let mut m = serde_json::Map::new();
    match a.vary {
        FoldVary::Alpha => m.insert("mu_k".into(), p.mu_k.into()),
        FoldVary::MuK => m.insert("alpha".into(), p.alpha.into()),
    };
    m.insert("g1".into(), p.g1.into());
    m.insert(key.into(), fold.value.into());
    m.insert("x".into(), fold.x.into());
    m.insert("residual".into(), fold.residual.into());
    emit(&m, a.format.format)
}

fn energies(a: &EnergiesArgs) -> Result<(), CliError> {
    let p = valid_params(a.params.params())?;
    let e = analysis::energies(&p).map_err(CliError::runtime)?;
    emit(&e, a.format.format)
}

pub(super) fn schedule(steps: &StepArgs, transient: u32, samples: u32) -> Schedule {
    Schedule {
        user_period: steps.period,
        ..Schedule::new(steps.steps_per_period, transient, samples)
    }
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
        sdsweep::sweep::checks::period_used(t, p.w == 0.0, p.w).map_err(CliError::input)?;
    }
    if let Some(out) = &a.out {
        check_csv(out, "--out")?;
    } else if a.png.png.is_none() {
        return Err(CliError::Input(
            "nothing to write: give --out FILE.csv or --png FILE.png".into(),
        ));
    }
    let plot_opts = a.png.options()?;
    let named = [("--out", a.out.as_deref()), ("--png", a.png.png.as_deref())];
    check_outputs(&named)?;
    let set = OutputSet::begin();
    let started = std::time::Instant::now();
    let mut file = a.out.as_deref().map(OrbitCsv::create).transpose()?;
    let mut points = a.png.png.as_ref().map(|_| PlotTail::default());
    let t_from = f64::from(a.transient) * sched.period(&p);
    let start = LaneState::start(&p, a.start.x0, a.start.y0);
    let state = dense_orbit(&p, &sched, start, t_from, |pt| {
        if let Some(tail) = points.as_mut() {
            tail.push((pt.x, pt.y, pt.mode == sdsweep::model::Mode::Stick));
        }
        file.as_mut().map_or(Ok(()), |f| f.row(pt))
    })?;
    if let Some(f) = file {
        f.commit()?;
    }
    if let (Some(png), Some(tail)) = (&a.png.png, points) {
        let curve = plot::Curve::new(tail.points.iter().map(|&(x, y, _)| (x, y)).collect())
            .with_stuck(tail.points.iter().map(|&(_, _, s)| s).collect());
        let mut title = format!("orbit, {}", describe_params(&p, &[]));
        if tail.dropped > 0 {
            title.push_str(&format!(", last {ORBIT_PLOT_POINTS} points"));
        }
        plot::phase_portrait(png, &plot_opts, &title, &[curve], &[], Some(p.v0))
            .map_err(CliError::runtime)?;
    }
    let outputs: Vec<&std::path::Path> = named.iter().filter_map(|n| n.1).collect();
    let run = RunInfo {
        lane_steps: state.period * u64::from(sched.steps_per_period),
        steps_per_period: sched.steps_per_period,
        ..RunInfo::new("orbit")
    };
    write_manifests(&run, None, started, &outputs)?;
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

/// The last [`ORBIT_PLOT_POINTS`] points of an orbit, for its PNG.
#[derive(Default)]
struct PlotTail {
    points: std::collections::VecDeque<(f64, f64, bool)>,
    dropped: u64,
}

impl PlotTail {
    fn push(&mut self, point: (f64, f64, bool)) {
        if self.points.len() == ORBIT_PLOT_POINTS {
            self.points.pop_front();
            self.dropped += 1;
        }
        self.points.push_back(point);
    }
}

/// An orbit's CSV (t,x,y,mode), its rows streamed to the file in blocks.
struct OrbitCsv {
    file: AtomicFile,
    path: std::path::PathBuf,
    text: String,
}

impl OrbitCsv {
    fn create(path: &std::path::Path) -> Result<Self, CliError> {
        Ok(OrbitCsv {
            file: AtomicFile::create(path).map_err(CliError::runtime)?,
            path: path.to_path_buf(),
            text: String::from("t,x,y,mode\n"),
        })
    }

    fn row(&mut self, pt: &TrajectoryPoint) -> Result<(), CliError> {
        let line = &mut self.text;
        push_f64(line, pt.t);
        line.push(',');
        push_f64(line, pt.x);
        line.push(',');
        push_f64(line, pt.y);
        line.push(',');
        line.push_str(pt.mode.name());
        line.push('\n');
        if line.len() > 1 << 16 {
            self.write()?;
        }
        Ok(())
    }

    fn write(&mut self) -> Result<(), CliError> {
        let path = &self.path;
        self.file
            .writer()
            .write_all(self.text.as_bytes())
            .map_err(|source| {
                CliError::runtime(OutputError::Io {
                    path: path.clone(),
                    source,
                })
            })?;
        self.text.clear();
        Ok(())
    }

    fn commit(mut self) -> Result<(), CliError> {
        self.write()?;
        self.file.commit().map_err(CliError::runtime)
    }
}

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
    for note in &chosen.notes {
        eprintln!("sdsweep: {note}");
    }
    let sel = chosen.selected;
    eprintln!("sdsweep: running on {}", sel.describe());
    Ok(sel)
}

/// What a run was, for its manifest.
#[derive(Clone, Copy)]
pub(super) struct RunInfo<'a> {
    /// The subcommand.
    pub command: &'a str,
    /// The sweep, when there is one.
    pub sweep: Option<&'a SweepSpec>,
    /// The shard computed.
    pub shard: Option<sdsweep::run::Shard>,
    /// Aligned lane-steps computed.
    pub lane_steps: u64,
    /// Steps per period.
    pub steps_per_period: u32,
    /// The density grid written, if any.
    pub density: Option<&'a sdsweep::output::manifest::DensityOutput>,
    /// Lanes computed and reused, for runs through a run directory.
    pub lanes: Option<sdsweep::output::manifest::LaneCounts>,
    /// The atlas of an `atlas` run.
    pub atlas: Option<&'a sdsweep::atlas::AtlasSpec>,
}

impl<'a> RunInfo<'a> {
    /// A run of `command` without a sweep, nothing computed yet.
    pub fn new(command: &'a str) -> Self {
        RunInfo {
            command,
            sweep: None,
            shard: None,
            lane_steps: 0,
            steps_per_period: 0,
            density: None,
            lanes: None,
            atlas: None,
        }
    }

    /// A run of `command` over every lane of `spec`.
    pub fn of(command: &'a str, spec: &'a SweepSpec) -> Self {
        RunInfo {
            sweep: Some(spec),
            lane_steps: spec.lane_steps(),
            steps_per_period: spec.schedule.steps_per_period,
            ..RunInfo::new(command)
        }
    }
}

/// Writes the run's manifest beside each of its outputs: the run, the
/// engine it ran on (`None`: the single-thread reference), since `started`.
pub(super) fn write_manifests(
    run: &RunInfo,
    sel: Option<&Selected>,
    started: std::time::Instant,
    outputs: &[&std::path::Path],
) -> Result<(), CliError> {
    let RunInfo {
        command,
        sweep,
        shard,
        lane_steps,
        steps_per_period,
        density,
        lanes,
        atlas,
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
        precision_reason: sel.map(|s| s.precision_reason.to_string()),
        engine_stats: sel.map(|s| s.engine.stats()),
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
        atlas: atlas.cloned(),
    };
    for out in outputs {
        m.write_beside(out).map_err(CliError::runtime)?;
    }
    Ok(())
}

/// `alpha 0.4, g1 2, ...`: a plot subtitle naming every parameter but the
/// `swept` ones, whose base values the picture does not show (its axes
/// do).
pub(super) fn describe_params(p: &Params, swept: &[sdsweep::model::Param]) -> String {
    sdsweep::model::Param::ALL
        .iter()
        .filter(|q| !swept.contains(q))
        .map(|&q| format!("{} {}", q.name(), p.get(q)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The parameters a sweep's axes vary (start coordinates are no
/// parameters).
pub(super) fn swept_params(spec: &SweepSpec) -> Vec<sdsweep::model::Param> {
    spec.axes
        .iter()
        .filter_map(|a| match a.axis {
            sdsweep::sweep::Axis::Param(q) => Some(q),
            _ => None,
        })
        .collect()
}

/// A picture's title: `what`, then the parameters the sweep holds fixed.
pub(super) fn sweep_title(what: &str, spec: &SweepSpec) -> String {
    format!(
        "{what}, {}",
        describe_params(&spec.base, &swept_params(spec))
    )
}

fn sliding_region(a: &SlidingRegionArgs) -> Result<(), CliError> {
    let p = valid_params(a.params.params())?;
    if p.w == 0.0 {
        return Err(CliError::Input(
            "--w = 0: the stick region is drawn over one forcing period; allowed: w > 0".into(),
        ));
    }
    let (x_lo, x_hi) = a.x_range;
    if a.nx < 3 || a.nt < 3 {
        return Err(CliError::Input(format!(
            "--nx {} --nt {}: allowed: each >= 3",
            a.nx, a.nt
        )));
    }
    let plot_opts = a.png.options()?;
    if let Some(f_hi) = a.transitions_to
        && !(f_hi.is_finite() && f_hi > 0.0)
    {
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
    let out =
        analysis::sliding_region_json(&p, &grid, a.transitions_to).map_err(CliError::runtime)?;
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
    emit(&out, a.format.format)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sdsweep::model::Param;
    use sdsweep::sweep::{Axis, AxisValues};

    fn sweep_over(axes: &[(Param, &[f64])]) -> SweepSpec {
        let mut spec = SweepSpec::one_param(
            Params::fig12(0.0),
            (0.12, 0.01),
            axes[0].0,
            axes[0].1.to_vec(),
            Schedule::default(),
        );
        spec.axes = axes
            .iter()
            .map(|(q, v)| AxisValues {
                axis: Axis::Param(*q),
                values: v.to_vec(),
            })
            .collect();
        spec
    }

    #[test]
    fn a_diagram_over_f_leaves_f_out_of_its_title() {
        let t = sweep_title(
            "bifurcation diagram",
            &sweep_over(&[(Param::F, &[0.0, 1.4])]),
        );
        assert!(!t.contains("f 0"), "{t}");
        assert!(t.starts_with("bifurcation diagram, alpha 0.4"), "{t}");
        assert!(t.contains("w 1.08"), "{t}");
    }

    #[test]
    fn a_regime_map_over_f_and_w_leaves_both_out() {
        let t = sweep_title(
            "regime map: period",
            &sweep_over(&[(Param::F, &[0.0, 1.0]), (Param::W, &[0.5, 1.5])]),
        );
        assert!(!t.contains(", f ") && !t.contains("w 1.08"), "{t}");
        assert!(t.contains("alpha 0.4") && t.contains("mu_k 0.05"), "{t}");
    }

    #[test]
    fn an_orbit_names_every_parameter() {
        let t = describe_params(&Params::fig12(0.3), &[]);
        for q in Param::ALL {
            assert!(
                t.contains(&format!("{} ", q.name())),
                "{t} lacks {}",
                q.name()
            );
        }
    }
}
