//! Floquet multipliers on the GPU against the CPU reference (SPEC section
//! 9): the same seeds refined by Newton on each engine, their multipliers
//! compared lane by lane, on the Fig. 12 periodic cases and on the periodic
//! lanes of a 2000-lane f sweep; and bifurcation points located on the GPU
//! where the CPU locates them.

mod common;

use common::{FIG12_PERIODIC, FIG12_START, context, precisions};
use sdsweep::classify::PeriodTolerance;
use sdsweep::gpu::GpuEngine;
use sdsweep::integrate::{Schedule, Status};
use sdsweep::model::{Param, Params};
use sdsweep::stability::{Floquet, Multiplier, NewtonOptions, Seed, floquet};
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec, host_summary};

/// The seeds of a sweep's periodic lanes, as the f64 reference settles
/// them: each lane's last sample and its period.
fn seeds(fs: &[f64], sched: Schedule) -> Vec<Seed> {
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        FIG12_START,
        Param::F,
        fs.to_vec(),
        sched,
    );
    let results = CpuEngine
        .run(&spec, 0..spec.lanes(), Precision::F64)
        .expect("runs");
    results
        .iter()
        .zip(fs)
        .filter_map(|(r, &f)| {
            let s = host_summary(r, sched.samples, &PeriodTolerance::default());
            let last = r.samples.last()?;
            (s.status == Status::Ok && s.period > 0).then_some(Seed {
                params: Params::fig12(f),
                point: (last.x, last.y),
                mode: last.mode,
                period: s.period,
            })
        })
        .collect()
}

fn refine(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    steps: u32,
    seeds: &[Seed],
) -> Vec<Option<Floquet>> {
    floquet(
        engine,
        precision,
        &Schedule::new(steps, 0, 1),
        seeds,
        &NewtonOptions::for_precision(precision),
    )
    .expect("runs")
}

fn distance(a: &[Multiplier; 2], b: &[Multiplier; 2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x.re - y.re).abs().max(x.im - y.im).abs())
        .fold(0.0, f64::max)
}

/// What [`compare`] finds.
struct Comparison {
    /// The largest multiplier difference.
    worst: f64,
    /// Seeds refined on both engines.
    both: usize,
    /// Seeds the reference refined.
    refs: usize,
    /// Seeds whose multipliers differ by at most [`tolerance`].
    within: usize,
}

/// The multiplier differences over the seeds both engines refined, and how
/// many the GPU refined of those the CPU did.
fn compare(
    cpu: &[Option<Floquet>],
    gpu: &[Option<Floquet>],
    seeds: &[Seed],
    precision: Precision,
) -> Comparison {
    let mut worst = (0.0f64, 0usize);
    let (mut both, mut refs, mut within) = (0, 0, 0);
    for (k, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        let Some(c) = c.as_ref().filter(|c| c.converged) else {
            continue;
        };
        refs += 1;
        let Some(g) = g.as_ref().filter(|g| g.converged) else {
            eprintln!("  f = {}: not refined on the GPU", seeds[k].params.f);
            continue;
        };
        both += 1;
        let d = distance(&c.multipliers, &g.multipliers);
        within += usize::from(d <= tolerance(precision));
        if d > worst.0 {
            worst = (d, k);
        }
    }
    if refs > 0 {
        let k = worst.1;
        eprintln!(
            "  worst at f = {} (period {}): {:.1e}; {within} of {both} within {:.0e}",
            seeds[k].params.f,
            seeds[k].period,
            worst.0,
            tolerance(precision)
        );
    }
    Comparison {
        worst: worst.0,
        both,
        refs,
        within,
    }
}

/// The tolerance of each precision's multipliers against the f64 reference.
fn tolerance(precision: Precision) -> f64 {
    match precision {
        Precision::F64 => 1e-8,
        Precision::F32 => 1e-4,
    }
}

#[test]
fn multipliers_on_the_gpu_equal_the_cpu_references_on_the_fig12_cases() {
    let Some(ctx) = context("multipliers_on_the_gpu_fig12") else {
        return;
    };
    let gpu = GpuEngine::new(ctx.clone());
    let fs: Vec<f64> = FIG12_PERIODIC.iter().map(|c| c.0).collect();
    let seeds = seeds(&fs, Schedule::new(500, 300, 64));
    let periods: Vec<u32> = seeds.iter().map(|s| s.period).collect();
    assert_eq!(periods, FIG12_PERIODIC.map(|c| c.1), "the paper's periods");
    let cpu = refine(&CpuEngine, Precision::F64, 500, &seeds);
    for precision in precisions(&ctx, "multipliers_on_the_gpu_fig12") {
        let on_gpu = refine(&gpu, precision, 500, &seeds);
        eprintln!("{}:", precision.name());
        let c = compare(&cpu, &on_gpu, &seeds, precision);
        assert_eq!(
            (c.both, c.refs),
            (seeds.len(), seeds.len()),
            "every case refined"
        );
        // Observed: f64 7e-16, f32 6.7e-6 (lavapipe).
        assert!(
            c.worst <= tolerance(precision),
            "{}: {:.1e}",
            precision.name(),
            c.worst
        );
    }
}

#[test]
fn multipliers_on_the_gpu_equal_the_cpu_references_on_a_2000_lane_f_sweep() {
    let Some(ctx) = context("multipliers_on_the_gpu_2000") else {
        return;
    };
    let gpu = GpuEngine::new(ctx.clone());
    let n = 2000;
    let fs: Vec<f64> = (0..n).map(|i| 1.4 * i as f64 / (n - 1) as f64).collect();
    let steps = 250;
    let seeds = seeds(&fs, Schedule::new(steps, 300, 64));
    eprintln!("{} periodic lanes of {n}", seeds.len());
    assert!(
        seeds.len() >= n / 4,
        "a quarter of the lanes or more are periodic"
    );
    let cpu = refine(&CpuEngine, Precision::F64, steps, &seeds);
    for precision in precisions(&ctx, "multipliers_on_the_gpu_2000") {
        let on_gpu = refine(&gpu, precision, steps, &seeds);
        eprintln!("{}:", precision.name());
        let c = compare(&cpu, &on_gpu, &seeds, precision);
        eprintln!("  {} of {} refined on both", c.both, c.refs);
        assert!(
            c.refs * 100 >= seeds.len() * 99,
            "the reference refines its seeds"
        );
        assert!(
            c.both == c.refs,
            "{}: {} of {}",
            precision.name(),
            c.both,
            c.refs
        );
        match precision {
            Precision::F64 => assert_eq!(c.within, c.both, "f64: worst {:.1e}", c.worst),
            Precision::F32 => {
                // Observed on lavapipe: 870 of 884 within 1e-4, the worst
                // 2.1e-3 (a period-14 stick-slip orbit at f = 1.1017: f32
                // rounding of its event times over 14 periods), a few more
                // near-degenerate pairs (sqrt-sensitive) and long orbits.
                assert!(
                    c.within * 100 >= c.both * 97,
                    "f32: {} of {}",
                    c.within,
                    c.both
                );
                assert!(c.worst <= 2e-2, "f32: worst {:.1e}", c.worst);
            }
        }
    }
}

/// The multiplier cells of a summary CSV: lane -> (period, [mult1_re,
/// mult1_im, mult2_re, mult2_im, det]) for the lanes Newton refined.
fn multiplier_cells(path: &std::path::Path) -> Vec<(u32, [f64; 5])> {
    let t = sdsweep::output::rows::CsvRows::open(path).expect("a summary");
    let col = |n: &str| t.column(n).expect("the column");
    let cols = ["mult1_re", "mult1_im", "mult2_re", "mult2_im", "det"].map(col);
    let (period, newton) = (col("period"), col("newton"));
    t.rows()
        .map(|r| {
            let r = r.expect("a row");
            let refined = r.get(newton) == Some("converged");
            let p = r.get(period).and_then(|p| p.parse().ok()).unwrap_or(0);
            let m = cols.map(|c| r.number(c).unwrap_or(f64::NAN));
            (if refined { p } else { 0 }, m)
        })
        .collect()
}

#[test]
fn an_f32_sweeps_multiplier_columns_are_the_f64_references() {
    // The f32 lanes sweep; their orbits are refined in f64 where the
    // adapter has it (lavapipe does), so the columns are the exact orbits'.
    let Some(ctx) = context("an_f32_sweeps_multiplier_columns") else {
        return;
    };
    if !ctx.supports_f64() {
        eprintln!("SKIPPED an_f32_sweeps_multiplier_columns: no SHADER_F64");
        return;
    }
    let dir = common::scratch("gpu-stability", "f32-columns");
    let run = |backend: &[&str], name: &str| {
        let out = dir.join(name);
        common::binary::Cli::new("bifurcation")
            .args(&["--vary", "f", "0.04:1.3:64", "--multipliers"])
            .args(backend)
            .schedule(300, 64, 300)
            .path("--summary", &out)
            .run_ok();
        multiplier_cells(&out)
    };
    let gpu = run(&["--backend", "gpu", "--precision", "f32"], "gpu.csv");
    let cpu = run(&["--backend", "cpu"], "cpu.csv");
    let mut compared = 0;
    let mut worst = 0.0f64;
    for ((pg, mg), (pc, mc)) in gpu.iter().zip(&cpu) {
        if *pg == 0 || pg != pc {
            continue;
        }
        compared += 1;
        for (a, b) in mg.iter().zip(mc) {
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!("{compared} lanes compared, worst {worst:.1e}");
    assert!(compared >= 20, "{compared} periodic lanes of both");
    assert!(worst <= 1e-8, "worst {worst:.1e}");
}

#[test]
fn branch_points_located_on_the_gpu_are_the_cpu_references() {
    use sdsweep::stability::bifurcations::{Kind, Mechanism, Options, Problem, locate};
    let Some(ctx) = context("branch_points_located_on_the_gpu") else {
        return;
    };
    let gpu = GpuEngine::new(ctx.clone());
    let problem = Problem {
        base: Params::fig12(0.0),
        start: FIG12_START,
        param: Param::F,
        values: common::grid(0.10, 0.36, 261, true),
        schedule: Schedule::new(500, 300, 64),
    };
    let branch_points = |engine: &(dyn LaneEngine + Send + Sync), precision| {
        let found = locate(
            engine,
            precision,
            &problem,
            &Options::for_precision(precision),
        )
        .expect("runs");
        found
            .points
            .into_iter()
            .filter(|p| p.mechanism == Mechanism::Branch)
            .map(|p| (p.kind, p.value, p.bracket))
            .collect::<Vec<_>>()
    };
    let cpu = branch_points(&CpuEngine, Precision::F64);
    let kinds: Vec<Kind> = cpu.iter().map(|p| p.0).collect();
    assert!(
        kinds.contains(&Kind::StickEnd) && kinds.contains(&Kind::PeriodDoubling),
        "{cpu:?}"
    );
    // f64 lanes and f32 lanes refined in f64 (where the adapter has it)
    // put every branch point within a bracket of the reference's.
    for precision in precisions(&ctx, "branch_points_located_on_the_gpu") {
        let on_gpu = branch_points(&gpu, precision);
        eprintln!("{}: {on_gpu:?}", precision.name());
        if precision == Precision::F32 && !ctx.supports_f64() {
            continue;
        }
        assert_eq!(
            on_gpu.len(),
            cpu.len(),
            "{}: {on_gpu:?} against {cpu:?}",
            precision.name()
        );
        for (g, c) in on_gpu.iter().zip(&cpu) {
            assert_eq!(g.0, c.0);
            assert!(
                (g.1 - c.1).abs() <= c.2,
                "{}: {g:?} against {c:?}",
                precision.name()
            );
        }
    }
}

#[test]
fn a_2000_lane_f32_sweeps_multipliers_are_the_f64_references() {
    // The f32 sweep on the GPU, its periodic lanes' orbits refined as a
    // sweep refines them (run::lanes_floquet: in f64 where the adapter has
    // it), against the f64 reference's sweep and refinement, on every lane
    // both find the same period for.
    let Some(ctx) = context("a_2000_lane_f32_sweeps_multipliers") else {
        return;
    };
    let gpu = GpuEngine::new(ctx.clone());
    let n = 2000;
    let fs: Vec<f64> = (0..n).map(|i| 1.4 * i as f64 / (n - 1) as f64).collect();
    let sched = Schedule::new(250, 300, 64);
    let spec = SweepSpec::one_param(Params::fig12(0.0), FIG12_START, Param::F, fs.clone(), sched);
    let sweep = |engine: Box<dyn LaneEngine + Send + Sync>, precision: Precision| {
        let results = engine.run(&spec, 0..n, precision).expect("runs");
        let tol = PeriodTolerance::for_precision(precision == Precision::F32);
        let sel = sdsweep::engine::Selected {
            engine,
            precision,
            backend: "test",
            precision_reason: "asked",
        };
        let lanes: Vec<(Params, &sdsweep::integrate::LaneResult)> =
            fs.iter().map(|&f| Params::fig12(f)).zip(&results).collect();
        let refine = sdsweep::stability::refine_precision(sel.engine.as_ref(), precision, &sched)
            .expect("probes");
        sdsweep::run::lanes_floquet(&sel, &sched, &lanes, &tol, refine).expect("refines")
    };
    let on_gpu = sweep(Box::new(gpu), Precision::F32);
    let reference = sweep(Box::new(CpuEngine), Precision::F64);
    let (mut both, mut other, mut worst) = (0, 0, 0.0f64);
    for (g, c) in on_gpu.iter().zip(&reference) {
        let (Some(g), Some(c)) = (g, c) else { continue };
        if g.period != c.period || !(g.converged && c.converged) {
            continue;
        }
        // The same orbit (an f32 lane may settle on a coexisting one of
        // the same period): the GPU's point is one of the reference's.
        let on = c
            .orbit
            .iter()
            .any(|o| (o.0 - g.point.0).abs().max((o.1 - g.point.1).abs()) <= 1e-6);
        if !on {
            other += 1;
            continue;
        }
        both += 1;
        worst = worst.max(distance(&g.multipliers, &c.multipliers));
    }
    eprintln!(
        "{both} lanes on the same orbit, worst {worst:.1e}; {other} on another orbit of the same period"
    );
    assert!(both >= 800, "{both} lanes");
    // Observed on lavapipe: 860 lanes on the same orbit, the worst 2.0e-8
    // (two Newton runs from different seeds, each to a 1e-10 residual);
    // the f32 bound is 1e-4. Without f64 the refinement is f32's
    // (see the test above).
    let limit = if ctx.supports_f64() { 2e-7 } else { 2e-2 };
    assert!(worst <= limit, "worst {worst:.1e}");
}
