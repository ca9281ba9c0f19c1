//! `bifurcations`: the flags checked into a [`Problem`], the library's
//! [`locate`] on the chosen engine, the points written as CSV (and drawn).

use super::commands::{RunInfo, describe_params, swept_params};
use super::sweeps::start;
use super::{BifurcationsArgs, CliError, WalkChoice};
use sdsweep::output::{AtomicFile, check_output_path};
use sdsweep::plot;
use sdsweep::stability::bifurcations::{Options, Problem, locate, points_csv};
use sdsweep::stability::refine_precision;
use sdsweep::sweep::SweepSpec;
use sdsweep::sweep::maps::{Direction, continuation_runs};
use std::path::Path;

/// `bifurcations`.
pub fn bifurcations(a: &BifurcationsArgs) -> Result<(), CliError> {
    let (param, mut values) = a.axis.sweep_values()?;
    values.sort_by(f64::total_cmp);
    values.dedup();
    if values.len() < 2 {
        return Err(CliError::Input(format!(
            "--vary {}: {} value; allowed: 2 or more (changes are found between neighbours)",
            param.name(),
            values.len()
        )));
    }
    if !(a.rel_tol > 0.0 && a.rel_tol < 1.0) {
        return Err(CliError::Input(format!(
            "--rel-tol {}: allowed: 0 < tol < 1 (relative width of the final bracket)",
            a.rel_tol
        )));
    }
    let scale = &a.sweep.scale;
    if scale.run_dir.is_some() || scale.shard.is_some() {
        return Err(CliError::Input(
            "bifurcations bisects across the whole range; allowed without --run-dir and --shard"
                .into(),
        ));
    }
    let p_max = a.sweep.p_max()?;
    let spec = SweepSpec::one_param(
        a.sweep.params.params(),
        (a.start.x0, a.start.y0),
        param,
        values,
        a.sweep.schedule(),
    );
    super::validate_spec(&spec, &a.sweep.steps)?;
    let runs = continuation_runs(a.runs, spec.lanes()).map_err(CliError::input)?;
    check_output_path("--out", &a.out, &["csv"], "a .csv file").map_err(CliError::input)?;
    let png = a.sweep.png.png.as_deref();
    let plot_opts = a.sweep.png.options()?;
    let named = [("--out", Some(a.out.as_path())), ("--png", png)];
    let running = start(&named, &a.sweep.engine)?;
    let sel = &running.sel;
    let walk = a.continuation.map(|c| match c {
        WalkChoice::Up => Direction::Up,
        WalkChoice::Down => Direction::Down,
    });
    let tol = sel.tolerance(p_max);
    let mut opts = Options::for_sweep(
        sel.precision,
        a.rel_tol,
        tol,
        walk,
        Some(runs),
        spec.lanes(),
    );
    let problem = Problem::of_sweep(&spec, param);
    let engine = sel.engine.as_ref();
    opts.refine = Some(refine_precision(engine, sel.precision, &problem.schedule)?);
    if opts.refine == Some(sdsweep::sweep::Precision::F32) {
        // Measured on the Fig. 12 sweep over [0.05, 0.40] (lavapipe): f32
        // refinement puts the first period doubling 6e-4 from the f64 one.
        eprintln!(
            "sdsweep: {} has no f64: orbits are refined in f32, which locates points to \
             about 1e-3 in the parameter (f64: the bracket)",
            engine.describe()
        );
    }
    let found = locate(engine, sel.precision, &problem, &opts)?;
    eprintln!(
        "sdsweep: {} points over {} values in {} rounds",
        found.points.len(),
        problem.values.len(),
        found.rounds
    );
    AtomicFile::write_all(&a.out, points_csv(param.name(), &found.points).as_bytes())
        .map_err(CliError::runtime)?;
    if let Some(png) = png {
        let samples: Vec<plot::BifPoint> = found
            .coarse
            .iter()
            .flat_map(|c| {
                c.result.samples.iter().map(move |s| plot::BifPoint {
                    param: c.value,
                    x: s.x,
                    stuck: s.mode == sdsweep::model::Mode::Stick,
                })
            })
            .collect();
        let title = format!(
            "bifurcation points ({}), {}",
            found.points.len(),
            describe_params(&spec.base, &swept_params(&spec))
        );
        let lo = problem.values[0];
        let hi = problem.values[problem.values.len() - 1];
        plot::bifurcation(
            png,
            &plot_opts,
            &title,
            param.name(),
            &samples,
            Some((lo, hi)),
        )
        .map_err(CliError::runtime)?;
    }
    let outputs: Vec<&Path> = named.iter().filter_map(|n| n.1).collect();
    let run = RunInfo::of("bifurcations", &spec);
    running.commit(&run, &outputs, None)
}
