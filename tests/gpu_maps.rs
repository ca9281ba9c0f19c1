//! Lyapunov exponents and maps on the GPU engine, against the CPU reference
//! (tests/maps.rs holds the CPU versions): exponents on the Fig. 12 cases,
//! unforced basins against the closed-form chi_s, forced basins cell by
//! cell, and a property test of random periodic cases.
//!
//! Every test takes the shared context; without an adapter it skips loudly
//! (eprintln), or fails when SDSWEEP_REQUIRE_GPU=1.

use proptest::prelude::*;
use sdsweep::analysis;
use sdsweep::classify::labels::{AttractorKind, DEFAULT_MATCH_TOLERANCE, Labelling};
use sdsweep::classify::{DEFAULT_P_MAX, PeriodTolerance, period};
use sdsweep::gpu::GpuEngine;
use sdsweep::integrate::{LaneResult, Schedule, Status};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::maps::{BasinSpec, basin_map};
use sdsweep::sweep::{Axis, AxisValues, CpuEngine, LaneEngine, Precision, SweepSpec};
use std::time::Instant;

mod common;
use common::{FIG12_START, context, grid, precisions, start_by_f_spec, unforced_basin_agreement};

fn lyapunov_of(r: &LaneResult, what: &str) -> f64 {
    assert_eq!(r.status(), Status::Ok, "{what}");
    r.lyapunov
        .unwrap_or_else(|| panic!("{what}: no Lyapunov exponent"))
}

/// The Fig. 12 amplitudes and the CPU reference's exponents (500 steps per
/// period, 300 transient + 300 sampled periods, start (0.12, 0.01)).
const FIG12_LYAPUNOV: [(f64, f64); 6] = [
    (0.06, -0.2127),
    (0.35, -0.0848),
    (0.372, -0.0290),
    (1.3, -0.0477),
    (0.42, 0.0559),
    (0.7, 0.1132),
];

/// Starts per amplitude: the chaotic exponents are compared as means over
/// this many nearby starts (single chaotic trajectories of the two engines
/// part after ~100 periods, and so do their finite-time exponents).
const ENSEMBLE: usize = 24;

#[test]
fn gpu_lyapunov_exponents_match_the_cpu_on_the_fig12_cases() {
    let Some(ctx) = context("gpu_lyapunov_fig12") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let starts: Vec<f64> = (0..ENSEMBLE)
        .map(|i| FIG12_START.0 + 5e-4 * i as f64)
        .collect();
    let fs: Vec<f64> = FIG12_LYAPUNOV.iter().map(|c| c.0).collect();
    let spec = start_by_f_spec(&starts, &fs, Schedule::new(500, 300, 300), true);
    let t = Instant::now();
    let cpu = CpuEngine
        .run(&spec, 0..spec.lanes(), Precision::F64)
        .expect("cpu run");
    eprintln!("  cpu {} lanes: {:.2?}", spec.lanes(), t.elapsed());
    for precision in precisions(&ctx, "gpu_lyapunov_fig12") {
        let t = Instant::now();
        let gpu = engine
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        eprintln!(
            "  gpu {} {} lanes: {:.2?}",
            precision.name(),
            spec.lanes(),
            t.elapsed()
        );
        for (i1, &(f, paper_cpu)) in FIG12_LYAPUNOV.iter().enumerate() {
            let lanes = i1 * ENSEMBLE..(i1 + 1) * ENSEMBLE;
            let what = |lane: usize| format!("f = {f} lane {lane} ({})", precision.name());
            let chaotic = paper_cpu > 0.0;
            // The paper's start alone on periodic cases; the ensemble mean
            // on chaotic ones.
            let used = if chaotic {
                lanes.clone()
            } else {
                lanes.start..lanes.start + 1
            };
            let mean = |r: &[LaneResult]| {
                used.clone()
                    .map(|l| lyapunov_of(&r[l], &what(l)))
                    .sum::<f64>()
                    / used.len() as f64
            };
            let (lg, lc) = (mean(&gpu), mean(&cpu));
            eprintln!(
                "  f = {f} ({}): lambda gpu {lg:.5}, cpu {lc:.5} (over {} lanes)",
                precision.name(),
                used.len()
            );
            if !chaotic {
                assert!(
                    (lc - paper_cpu).abs() < 5e-4,
                    "CPU reference moved at f = {f}: {lc}"
                );
            }
            assert_eq!(lg > 0.0, chaotic, "f = {f}: sign of {lg}");
            // Periodic cases: the exponent of one orbit, 1e-3 relative in
            // f32 and 1e-12 in f64 (observed: 5.7e-5 and 9.7e-14); chaotic
            // ones: an ensemble mean of a statistic, 10%.
            let rel = match (chaotic, precision) {
                (true, _) => 0.1,
                (false, Precision::F32) => 1e-3,
                (false, Precision::F64) => 1e-12,
            };
            eprintln!("    relative difference {:.2e}", (lg - lc).abs() / lc.abs());
            assert!(
                (lg - lc).abs() <= rel * lc.abs(),
                "f = {f} ({}): gpu {lg} vs cpu {lc}",
                precision.name()
            );
        }
    }
}

#[test]
fn gpu_lyapunov_of_a_damped_linear_oscillator_is_minus_c_over_2() {
    let Some(ctx) = context("gpu_lyapunov_linear") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    // A far anchor makes the spring linear; no friction.
    let p = Params {
        alpha: 1e4,
        g1: 2e4,
        mu_s: 0.0,
        mu_k: 0.0,
        c: 0.048,
        f: 0.3,
        ..Params::fig12(0.0)
    };
    let spec = SweepSpec {
        base: p,
        start: FIG12_START,
        axes: Vec::new(),
        starts: None,
        tangents: None,
        lyapunov: true,
        schedule: Schedule::new(500, 50, 200),
    };
    for precision in precisions(&ctx, "gpu_lyapunov_linear") {
        let r = engine.run(&spec, 0..1, precision).expect("gpu run");
        let l = lyapunov_of(&r[0], precision.name());
        eprintln!("  linear ({}): lambda {l:.6}", precision.name());
        assert!(
            (l + p.c / 2.0).abs() < 1e-3,
            "{l} vs {} ({})",
            -p.c / 2.0,
            precision.name()
        );
    }
}

#[test]
fn gpu_lyapunov_is_none_without_samples_or_off_the_domain() {
    let Some(ctx) = context("gpu_lyapunov_none") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let mut spec = SweepSpec::one_param(
        Params::fig12(0.0),
        FIG12_START,
        Param::F,
        vec![0.06, 0.7],
        Schedule::new(100, 3, 0),
    );
    spec.lyapunov = true;
    let r = engine.run(&spec, 0..2, Precision::F32).expect("gpu run");
    assert!(r.iter().all(|l| l.lyapunov.is_none()), "no samples");
    spec.lyapunov = false;
    spec.schedule = Schedule::new(100, 3, 3);
    let r = engine.run(&spec, 0..2, Precision::F32).expect("gpu run");
    assert!(r.iter().all(|l| l.lyapunov.is_none()), "not asked for");
}

#[test]
fn gpu_unforced_basins_agree_with_the_closed_form_chi_s_on_99_percent_of_cells() {
    let Some(ctx) = context("gpu_unforced_basins") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    for precision in precisions(&ctx, "gpu_unforced_basins") {
        for v0 in [0.9, 0.5, 0.2] {
            let t = Instant::now();
            let (share, map) =
                unforced_basin_agreement(&engine, precision, v0, 200, Schedule::new(100, 10, 10));
            eprintln!(
                "  v0 = {v0} ({}): {share:.4} of cells agree with chi_s, {} labels, {:.2?}",
                precision.name(),
                map.labelling.attractors.len(),
                t.elapsed()
            );
            assert!(share >= 0.99, "v0 = {v0} ({}): {share}", precision.name());
        }
    }
}

#[test]
fn gpu_at_v0_0_2_both_stick_slip_orbits_are_labels_with_closed_form_segments() {
    let Some(ctx) = context("gpu_v0_0_2_stick_slip_orbits") else {
        return;
    };
    if !ctx.supports_f64() {
        eprintln!("SKIPPED gpu_v0_0_2_stick_slip_orbits: no SHADER_F64");
        return;
    }
    let engine = GpuEngine::new(ctx.clone());
    let p = Params::unforced(0.2);
    let (_, map) =
        unforced_basin_agreement(&engine, Precision::F64, 0.2, 60, Schedule::new(200, 10, 10));
    let orbits = analysis::stick_slip_orbits(&p).expect("orbits");
    assert_eq!(orbits.len(), 2);
    for o in &orbits {
        let found = map
            .labelling
            .attractors
            .iter()
            .filter(|a| a.kind == AttractorKind::StickSlipOrbit)
            .find(|a| {
                a.stick_segment.is_some_and(|(s, t)| {
                    (s - o.x_start).abs() < 1e-6 && (t - o.x_end).abs() < 1e-6
                })
            });
        assert!(
            found.is_some(),
            "no label with stick segment [{}, {}]: {:?}",
            o.x_start,
            o.x_end,
            map.labelling.attractors
        );
    }
}

/// Largest distance from a point of `a` to the nearest point of `b`.
fn point_set_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    a.iter()
        .map(|&(x, y)| {
            b.iter()
                .map(|&(u, v)| (x - u).abs().max((y - v).abs()))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0f64, f64::max)
}

/// Share of cells whose GPU label names the same attractor as the CPU label.
/// Labels are numbered by first appearance, so each GPU label is mapped to
/// the CPU label most of its cells carry; the two attractors must then have
/// the same kind and period and points within `point_tol`.
fn label_agreement(gpu: &Labelling, cpu: &Labelling, point_tol: f64) -> f64 {
    assert_eq!(gpu.labels.len(), cpu.labels.len());
    let mut map = Vec::new();
    for a in &gpu.attractors {
        let mut votes = vec![0usize; cpu.attractors.len()];
        for (g, c) in gpu.labels.iter().zip(&cpu.labels) {
            if *g == a.label && *c >= 0 {
                votes[*c as usize] += 1;
            }
        }
        let best = (0..votes.len()).max_by_key(|&i| votes[i]);
        let matched = best.filter(|&i| {
            let b = &cpu.attractors[i];
            b.kind == a.kind
                && b.period == a.period
                && point_set_distance(&a.points, &b.points) <= point_tol
                && point_set_distance(&b.points, &a.points) <= point_tol
        });
        eprintln!(
            "    gpu label {} ({:?}, period {}) -> cpu label {:?}",
            a.label, a.kind, a.period, matched
        );
        map.push(matched.map(|i| i as i32));
    }
    let agree = gpu
        .labels
        .iter()
        .zip(&cpu.labels)
        .filter(|(g, c)| {
            if **g < 0 {
                **c < 0
            } else {
                map[**g as usize] == Some(**c)
            }
        })
        .count();
    agree as f64 / gpu.labels.len() as f64
}

#[test]
fn gpu_forced_basin_maps_match_the_cpu_on_99_percent_of_cells() {
    let Some(ctx) = context("gpu_forced_basins") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let n = 40;
    let xs = grid(-2.0, 2.0, n, true);
    let ys = grid(-1.5, 1.5, n, true);
    let sched = Schedule::new(250, 300, 64);
    for f in [0.06, 0.372] {
        let map = |e: &dyn LaneEngine, precision: Precision| {
            let spec = BasinSpec {
                params: Params::fig12(f),
                x: xs.clone(),
                y: ys.clone(),
                schedule: sched,
                p_max: DEFAULT_P_MAX,
                match_tol: DEFAULT_MATCH_TOLERANCE,
            };
            basin_map(e, &spec, precision, 1 << 20, |_| {}).expect("basin map")
        };
        let t = Instant::now();
        let cpu = map(&CpuEngine, Precision::F64);
        eprintln!(
            "  f = {f}: cpu {} labels, {:.2?}",
            cpu.labelling.attractors.len(),
            t.elapsed()
        );
        for precision in precisions(&ctx, "gpu_forced_basins") {
            let t = Instant::now();
            let gpu = map(&engine, precision);
            let tol = if precision == Precision::F32 {
                1e-3
            } else {
                1e-8
            };
            let share = label_agreement(&gpu.labelling, &cpu.labelling, tol);
            eprintln!(
                "  f = {f} ({}): {} labels, {share:.4} of cells agree with the cpu, {:.2?}",
                precision.name(),
                gpu.labelling.attractors.len(),
                t.elapsed()
            );
            assert!(share >= 0.99, "f = {f} ({}): {share}", precision.name());
        }
    }
}

/// Cases per property-test run: `CASES` amplitudes times `CASES` dampings,
/// one sweep.
const CASES: usize = 4;

fn periodic_f() -> impl Strategy<Value = f64> {
    prop_oneof![0.0..0.3f64, 1.25..1.4f64]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn gpu_f64_lanes_match_the_cpu_samples_on_random_periodic_cases(
        fs in proptest::collection::vec(periodic_f(), CASES),
        cs in proptest::collection::vec(0.03..0.07f64, CASES),
        starts in proptest::collection::vec((-0.02..0.02f64, -0.02..0.02f64), CASES * CASES),
    ) {
        let Some(ctx) = context("gpu_property_periodic") else {
            return Ok(());
        };
        if !ctx.supports_f64() {
            eprintln!("SKIPPED gpu_property_periodic: no SHADER_F64");
            return Ok(());
        }
        let spec = SweepSpec {
            base: Params::fig12(0.0),
            start: FIG12_START,
            axes: vec![
                AxisValues { axis: Axis::Param(Param::F), values: fs.clone() },
                AxisValues { axis: Axis::Param(Param::C), values: cs.clone() },
            ],
            starts: Some(
                starts.iter().map(|&(dx, dy)| (FIG12_START.0 + dx, FIG12_START.1 + dy)).collect(),
            ),
            tangents: None,
            lyapunov: false,
            schedule: Schedule::new(200, 100, 32),
        };
        prop_assert!(spec.validate().is_ok());
        let gpu = GpuEngine::new(ctx.clone()).run(&spec, 0..spec.lanes(), Precision::F64).expect("gpu");
        let cpu = CpuEngine.run(&spec, 0..spec.lanes(), Precision::F64).expect("cpu");
        let tol = PeriodTolerance::default();
        for (lane, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            let what = spec.describe_lane(lane);
            prop_assert_eq!(g.status(), c.status(), "{}", what);
            let pc = period(&c.samples, &tol);
            if pc == 0 {
                continue; // not periodic after all: trajectories may part
            }
            prop_assert_eq!(period(&g.samples, &tol), pc, "{}", what);
            prop_assert_eq!(g.samples.len(), c.samples.len());
            for (s, t) in g.samples.iter().zip(&c.samples) {
                prop_assert_eq!(s.k, t.k);
                prop_assert_eq!(s.mode, t.mode, "{}", what);
                let d = (s.x - t.x).abs().max((s.y - t.y).abs());
                prop_assert!(d <= 1e-9, "{}: sample {} is {:e} from the cpu", what, s.k, d);
            }
        }
    }
}
