//! One function per subcommand: validate, run, write.

use super::report::{Format, render};
use super::*;
use crate::analysis;
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneState, Schedule, Status, run_lane};
use crate::output::{AtomicFile, OutputError, check_output_path, push_f64};
use crate::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec};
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
        Command::Bifurcation(a) => bifurcation(&a),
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
    let rows: Vec<DeviceRow> = crate::gpu::list_adapters()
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
pub(super) fn gpu_engine(
    filter: Option<&str>,
) -> Result<crate::gpu::GpuEngine, crate::gpu::GpuError> {
    let ctx = crate::gpu::GpuContext::new(filter)?;
    Ok(crate::gpu::GpuEngine::new(std::sync::Arc::new(ctx)))
}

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

fn schedule(steps: &StepArgs, transient: u32, samples: u32) -> Schedule {
    Schedule {
        user_period: steps.period,
        ..Schedule::new(steps.steps_per_period, transient, samples)
    }
}

fn orbit(a: &OrbitArgs) -> Result<(), CliError> {
    let p = a.params.params();
    p.validate_start(a.start.x0, a.start.y0)
        .map_err(CliError::input)?;
    if a.periods == 0 {
        return Err(CliError::Input("--periods = 0; allowed: N >= 1".into()));
    }
    let sched = schedule(&a.steps, a.transient, a.periods);
    sched.validate(&p).map_err(CliError::input)?;
    check_csv(&a.out, "--out")?;
    let start = LaneState::start(&p, a.start.x0, a.start.y0);
    let r = run_lane(&p, &sched, start, true);
    let t_from = f64::from(a.transient) * sched.period(&p);
    let mut file = AtomicFile::create(&a.out).map_err(CliError::runtime)?;
    let mut line = String::from("t,x,y,mode\n");
    for pt in r.trajectory.iter().flatten().filter(|pt| pt.t >= t_from) {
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
    }
    write_str(&mut file, &mut line, &a.out)?;
    file.commit().map_err(CliError::runtime)?;
    if r.status() != Status::Ok {
        eprintln!(
            "sdsweep: the orbit stopped at t = {}: {}",
            r.final_state.period as f64 * sched.period(&p),
            r.status()
        );
    }
    Ok(())
}

fn write_str(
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

fn check_csv(path: &std::path::Path, flag: &str) -> Result<(), CliError> {
    check_output_path(flag, path, &["csv"], "a .csv file").map_err(CliError::input)
}

/// The engine `--backend` asks for, and the precision its lanes run in.
pub(super) fn select_engine(e: &EngineArgs) -> Result<(Box<dyn LaneEngine>, Precision), CliError> {
    let want_gpu = e.backend != BackendChoice::Cpu;
    if want_gpu {
        match gpu_engine(e.adapter.as_deref()) {
            Ok(gpu) => {
                let precision = match e.precision {
                    PrecisionChoice::F32 => Precision::F32,
                    PrecisionChoice::F64 if !gpu.context().supports_f64() => {
                        return Err(CliError::Input(format!(
                            "--precision f64: adapter {} has no SHADER_F64; allowed: f32 or auto here",
                            gpu.describe()
                        )));
                    }
                    PrecisionChoice::F64 => Precision::F64,
                    PrecisionChoice::Auto if gpu.context().supports_f64() => Precision::F64,
                    PrecisionChoice::Auto => Precision::F32,
                };
                eprintln!(
                    "sdsweep: running on {} ({})",
                    gpu.describe(),
                    precision.name()
                );
                return Ok((Box::new(gpu), precision));
            }
            Err(err) if e.backend == BackendChoice::Gpu || e.adapter.is_some() => {
                return Err(CliError::runtime(format!("--backend gpu: {err}")));
            }
            Err(err) => {
                eprintln!("sdsweep: no GPU adapter ({err}); falling back to the native CPU path");
            }
        }
    }
    if e.precision == PrecisionChoice::F32 {
        eprintln!(
            "sdsweep: the CPU path runs the f64 reference; --precision f32 applies to GPU lanes only"
        );
    }
    let cpu = CpuEngine;
    eprintln!("sdsweep: running on {}", cpu.describe());
    Ok((Box::new(cpu), Precision::F64))
}

fn bifurcation(a: &BifurcationArgs) -> Result<(), CliError> {
    let (param, values) = a.sweep_values()?;
    if a.samples == 0 {
        return Err(CliError::Input("--samples = 0; allowed: N >= 1".into()));
    }
    if a.p_max == 0 {
        return Err(CliError::Input(
            "--p-max = 0; allowed: 1 ..= samples / 2".into(),
        ));
    }
    let spec = SweepSpec::one_param(
        a.params.params(),
        (a.start.x0, a.start.y0),
        param,
        values,
        schedule(&a.steps, a.transient, a.samples),
    );
    spec.validate().map_err(CliError::input)?;
    check_csv(&a.out, "--out")?;
    if let Some(s) = &a.summary {
        check_csv(s, "--summary")?;
    }
    let (engine, precision) = select_engine(&a.engine)?;
    let tol = PeriodTolerance {
        p_max: a.p_max,
        ..PeriodTolerance::for_precision(precision == Precision::F32)
    };
    let name = param.name();
    let mut samples_file = AtomicFile::create(&a.out).map_err(CliError::runtime)?;
    let mut summary_file = match &a.summary {
        Some(s) => Some(AtomicFile::create(s).map_err(CliError::runtime)?),
        None => None,
    };
    let mut sbuf = format!("{name},lane,k,x,y,mode\n");
    let mut ubuf =
        format!("{name},lane,period,stick_fraction,above_fraction,stick_episodes,status\n");
    let progress = crate::progress::Progress::new(
        spec.lanes() as u64,
        spec.schedule.total_steps(),
        a.engine.quiet,
    );
    let chunk = chunk_lanes(&spec);
    let mut first = 0;
    let mut not_ok = 0usize;
    while first < spec.lanes() {
        let end = (first + chunk).min(spec.lanes());
        let results = engine
            .run(&spec, first..end, precision)
            .map_err(CliError::runtime)?;
        for (i, r) in results.iter().enumerate() {
            let lane = first + i;
            let v = spec.lane_coords(lane)[0];
            let status = r.status();
            if status == Status::Ok {
                for s in &r.samples {
                    push_f64(&mut sbuf, v);
                    sbuf.push_str(&format!(",{lane},{},", s.k));
                    push_f64(&mut sbuf, s.x);
                    sbuf.push(',');
                    push_f64(&mut sbuf, s.y);
                    sbuf.push(',');
                    sbuf.push_str(s.mode.name());
                    sbuf.push('\n');
                }
            } else {
                not_ok += 1;
            }
            let sum = LaneSummary::new(&r.samples, &r.stats, status, spec.schedule.samples, &tol);
            push_f64(&mut ubuf, v);
            ubuf.push_str(&format!(",{lane},"));
            if status == Status::Ok {
                ubuf.push_str(&format!("{},", sum.period));
                push_f64(&mut ubuf, sum.stick_fraction);
                ubuf.push(',');
                push_f64(&mut ubuf, sum.above_fraction);
                ubuf.push(',');
                push_f64(&mut ubuf, sum.stick_episodes);
                ubuf.push(',');
            } else {
                // A lane outside the model's domain has no numbers, only a status.
                ubuf.push_str(",,,,");
            }
            ubuf.push_str(status.name());
            ubuf.push('\n');
        }
        write_str(&mut samples_file, &mut sbuf, &a.out)?;
        if let (Some(f), Some(path)) = (summary_file.as_mut(), a.summary.as_ref()) {
            write_str(f, &mut ubuf, path)?;
        } else {
            ubuf.clear();
        }
        progress.advance((end - first) as u64);
        first = end;
    }
    progress.finish();
    samples_file.commit().map_err(CliError::runtime)?;
    if let Some(f) = summary_file {
        f.commit().map_err(CliError::runtime)?;
    }
    if not_ok > 0 {
        eprintln!(
            "sdsweep: {not_ok} of {} lanes left the model's domain (see the status column)",
            spec.lanes()
        );
    }
    Ok(())
}

/// Lanes handed to an engine at a time: enough to fill it, few enough that a
/// chunk's samples stay within ~64 MiB of host memory and progress moves.
fn chunk_lanes(spec: &SweepSpec) -> usize {
    let per_lane = 40 * spec.schedule.samples as usize + 200;
    ((64usize << 20) / per_lane).clamp(256, 1 << 20)
}
