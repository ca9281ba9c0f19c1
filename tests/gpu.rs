//! The GPU engine against the CPU reference, lane by lane.
//!
//! Every GPU test takes the shared context; without an adapter it skips
//! loudly (eprintln), or fails when SDSWEEP_REQUIRE_GPU=1.

use sdsweep::classify::{PeriodTolerance, period};
use sdsweep::gpu::{self, GpuContext, GpuEngine, RunOptions};
use sdsweep::integrate::{LaneResult, Schedule, Status};
use sdsweep::model::Params;
use sdsweep::sweep::{CpuEngine, EngineError, LaneEngine, Precision, SweepSpec};
use std::sync::Arc;
use std::time::Instant;

mod common;
use common::{
    FIG12_PERIODIC, FIG12_START, context, fig12_sweep, lane_bits, lost_contact_spec,
    orbit_distance, precisions, quiet_lavapipe, start_by_f_spec,
};

fn tolerance(p: Precision) -> PeriodTolerance {
    PeriodTolerance::for_precision(p == Precision::F32)
}

fn run_both(
    spec: &SweepSpec,
    engine: &GpuEngine,
    p: Precision,
) -> (Vec<LaneResult>, Vec<LaneResult>) {
    let t = Instant::now();
    let gpu = engine.run(spec, 0..spec.lanes(), p).expect("gpu run");
    let tg = t.elapsed();
    let t = Instant::now();
    let cpu = CpuEngine
        .run(spec, 0..spec.lanes(), Precision::F64)
        .expect("cpu run");
    eprintln!(
        "  {} lanes, {} lane-steps: gpu {} {:.2?}, cpu {:.2?}",
        spec.lanes(),
        spec.lane_steps(),
        p.name(),
        tg,
        t.elapsed()
    );
    (gpu, cpu)
}

/// Two-sample Kolmogorov-Smirnov distance.
fn ks_distance(a: &mut [f64], b: &mut [f64]) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

#[test]
fn shader_parses_and_validates_for_f32_and_f64_and_layout_matches() {
    use gpu::naga_check::*;
    for (precision, real) in [(Precision::F32, 4u32), (Precision::F64, 8)] {
        for (events, lyapunov, subgroups) in [
            (true, false, true),
            (true, false, false),
            (false, false, true),
            (true, true, true),
            (false, true, false),
        ] {
            let src = gpu::shader_source(gpu::PipelineKey {
                precision,
                events,
                lyapunov,
                subgroups,
                test_cut_at: 0,
                forcing_table: false,
                stream_density: events && !lyapunov,
            });
            let module = parse_and_validate(&src, precision)
                .unwrap_or_else(|e| panic!("{}: {e}", precision.name()));
            assert_eq!(
                struct_size(&module, "Uniforms"),
                Some(gpu::UNIFORMS_SIZE as u32)
            );
            assert_eq!(struct_size(&module, "Params"), Some(8 * real));
            assert_eq!(
                std::mem::size_of::<Params>() as u32,
                8 * 8,
                "Params is the f64 host mirror of the kernel's Params"
            );
            for entry in [gpu::ENTRY_INIT, gpu::ENTRY_ADVANCE, gpu::ENTRY_BIN] {
                let ep = module
                    .entry_points
                    .iter()
                    .find(|e| e.name == entry)
                    .unwrap_or_else(|| panic!("entry point {entry} missing"));
                assert_eq!(ep.workgroup_size, [gpu::WORKGROUP_SIZE, 1, 1]);
            }
        }
    }
    // The layout has one definition: the kernel file declares none of the
    // host's constants, the generated header declares each once with the
    // host's value, and the kernel uses each lane-state and descriptor index.
    let own = kernel_u32_constants(gpu::LANE_WGSL);
    let header = gpu::shader_header(key(Precision::F32));
    let declared = kernel_u32_constants(&header);
    for &(name, v) in gpu::layout::SHADER_CONSTANTS {
        assert!(
            !own.contains_key(name),
            "{name} declared in lane.wgsl itself"
        );
        assert_eq!(declared.get(name), Some(&v), "{name}: host {v}");
        assert_eq!(
            header.matches(&format!("const {name}: ")).count(),
            1,
            "{name} declared once"
        );
        if ["SR_", "SU_", "DESC_"].iter().any(|p| name.starts_with(p)) {
            assert!(uses(gpu::LANE_WGSL, name), "{name} unused by the kernel");
        }
    }
    for &(name, v) in gpu::layout::REAL_CONSTANTS {
        let line = header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("const {name}: Real = ")));
        let value = line.and_then(|l| l.strip_suffix(';')?.parse::<f64>().ok());
        assert_eq!(value, Some(v), "{name}: host {v}, header {line:?}");
        assert!(uses(gpu::LANE_WGSL, name), "{name} unused by the kernel");
    }
    // Every lane-state or descriptor constant the kernel names is the host's.
    for name in code_words(gpu::LANE_WGSL) {
        if ["SR_", "SU_", "DESC_", "STATE_"]
            .iter()
            .any(|p| name.starts_with(p))
        {
            assert!(
                gpu::layout::SHADER_CONSTANTS.iter().any(|c| c.0 == name),
                "kernel name {name} is no constant of gpu::layout"
            );
        }
    }
    // No transcendental function in any variant (lavapipe's f64 cos, sin and exp are silently wrong).
    for name in ["cos(", "sin(", "exp(", "log(", "pow(", "tan("] {
        let hits: Vec<_> = gpu::LANE_WGSL
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .filter(|l| {
                l.split(|c: char| !c.is_alphanumeric() && c != '_' && c != '(')
                    .any(|w| w == name)
            })
            .collect();
        assert!(hits.is_empty(), "{name} used in the kernel: {hits:?}");
    }
}

/// The words of `src` outside its comments.
fn code_words(src: &str) -> impl Iterator<Item = &str> {
    src.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .flat_map(|l| l.split(|c: char| !c.is_alphanumeric() && c != '_'))
}

/// Whether `src` names `name` outside its comments (as a whole word).
fn uses(src: &str, name: &str) -> bool {
    code_words(src).any(|w| w == name)
}

/// A variant of the lane kernel with events, in `precision`.
fn key(precision: Precision) -> gpu::PipelineKey {
    gpu::PipelineKey {
        precision,
        events: true,
        lyapunov: false,
        subgroups: true,
        test_cut_at: 0,
        forcing_table: false,
        stream_density: false,
    }
}

/// The `const NAME: u32 = ...;` definitions of `src` whose value is a
/// literal or a sum of literals (`1137u + 8u`, `0xffffffffu`).
fn kernel_u32_constants(src: &str) -> std::collections::BTreeMap<String, u64> {
    src.lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("const ")?;
            let (name, rest) = rest.split_once(": u32 = ")?;
            let expr = rest.split(';').next()?;
            let value = expr
                .split('+')
                .map(|t| {
                    let t = t.trim().trim_end_matches('u');
                    match t.strip_prefix("0x") {
                        Some(h) => u64::from_str_radix(h, 16).ok(),
                        None => t.parse().ok(),
                    }
                })
                .sum::<Option<u64>>()?;
            Some((name.to_string(), value))
        })
        .collect()
}

#[test]
fn fig12_periodic_cases_match_the_cpu_reference_in_f32_and_f64() {
    let Some(ctx) = context("fig12_periodic_cases") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let fs: Vec<f64> = FIG12_PERIODIC.iter().map(|c| c.0).collect();
    let spec = fig12_sweep(&fs, Schedule::new(500, 400, 200));
    for precision in precisions(&ctx, "fig12_periodic_cases") {
        let (gpu, cpu) = run_both(&spec, &engine, precision);
        // Observed on lavapipe: f32 points 4.1e-6 and time shares 1.6e-6
        // from the f64 reference; f64 points 1.6e-14, shares 6.5e-13.
        let (point_tol, share_tol) = if precision == Precision::F32 {
            (4e-5, 2e-5)
        } else {
            (1e-12, 1e-11)
        };
        for (lane, &(f, expected)) in FIG12_PERIODIC.iter().enumerate() {
            let (g, c) = (&gpu[lane], &cpu[lane]);
            assert_eq!(c.status(), Status::Ok);
            assert_eq!(g.status(), Status::Ok, "f = {f} {}", precision.name());
            assert_eq!(g.samples.len(), 200);
            assert_eq!(
                g.samples.iter().map(|s| s.k).collect::<Vec<_>>(),
                c.samples.iter().map(|s| s.k).collect::<Vec<_>>()
            );
            let pc = period(&c.samples, &PeriodTolerance::default());
            let pg = period(&g.samples, &tolerance(precision));
            assert_eq!(pc, expected, "CPU reference at f = {f}");
            assert_eq!(pg, pc, "period at f = {f} ({})", precision.name());
            let d = orbit_distance(g, c, pc);
            let (sg, sc) = (g.stats.stick_fraction(), c.stats.stick_fraction());
            let (ag, ac) = (g.stats.above_fraction(), c.stats.above_fraction());
            eprintln!(
                "  f = {f}: period {pg}, orbit distance {d:.3e}, stick {sg:.6} ({:.1e} off), above {ag:.6} ({:.1e} off), episodes {} vs {}",
                (sg - sc).abs(),
                (ag - ac).abs(),
                g.stats.stick_episodes,
                c.stats.stick_episodes
            );
            assert!(
                d <= point_tol,
                "f = {f} ({}): Poincaré points {d:e} apart",
                precision.name()
            );
            assert!(
                (sg - sc).abs() <= share_tol,
                "f = {f}: stick fraction {sg} vs {sc}"
            );
            match (g.last_stick, c.last_stick) {
                (Some(a), Some(b)) => assert!(
                    (a.0 - b.0).abs().max((a.1 - b.1).abs()) <= 10.0 * point_tol,
                    "f = {f}: last stick segment {a:?} vs {b:?}"
                ),
                (a, b) => assert_eq!(
                    a.is_some(),
                    b.is_some(),
                    "f = {f}: last stick segment {a:?} vs {b:?}"
                ),
            }
            assert!(
                (ag - ac).abs() <= share_tol,
                "f = {f}: above fraction {ag} vs {ac}"
            );
            assert!(
                (g.stats.sampled_time - c.stats.sampled_time).abs() <= 1e-9 * c.stats.sampled_time
            );
        }
    }
}

#[test]
fn fig12_chaotic_cases_are_period_0_with_the_cpu_distribution() {
    let Some(ctx) = context("fig12_chaotic_cases") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    // 20 starts near the paper's times 2 chaotic amplitudes, 100 samples
    // each: 2000 samples of x(kT) per amplitude.
    let starts: Vec<f64> = (0..20).map(|i| FIG12_START.0 + 1e-3 * i as f64).collect();
    let fs = [0.42, 0.7];
    let spec = start_by_f_spec(&starts, &fs, Schedule::new(500, 300, 100), false);
    for precision in precisions(&ctx, "fig12_chaotic_cases") {
        let (gpu, cpu) = run_both(&spec, &engine, precision);
        for (i1, f) in fs.iter().enumerate() {
            let lanes = i1 * starts.len()..(i1 + 1) * starts.len();
            let mut xg = Vec::new();
            let mut xc = Vec::new();
            for lane in lanes {
                let (g, c) = (&gpu[lane], &cpu[lane]);
                assert_eq!(spec.lane(lane).0.f, *f);
                assert_eq!(
                    (g.status(), c.status()),
                    (Status::Ok, Status::Ok),
                    "lane {lane}"
                );
                assert_eq!(
                    period(&c.samples, &PeriodTolerance::default()),
                    0,
                    "CPU lane {lane} f = {f}"
                );
                assert_eq!(
                    period(&g.samples, &tolerance(precision)),
                    0,
                    "GPU lane {lane} f = {f}"
                );
                xg.extend(g.samples.iter().map(|s| s.x));
                xc.extend(c.samples.iter().map(|s| s.x));
            }
            assert!(xg.len() >= 2000 && xc.len() >= 2000);
            let sg: f64 = (0..starts.len())
                .map(|k| gpu[i1 * starts.len() + k].stats.stick_fraction())
                .sum::<f64>()
                / starts.len() as f64;
            let sc: f64 = (0..starts.len())
                .map(|k| cpu[i1 * starts.len() + k].stats.stick_fraction())
                .sum::<f64>()
                / starts.len() as f64;
            let d = ks_distance(&mut xg, &mut xc);
            eprintln!(
                "  f = {f} ({}): KS distance {d:.4}, mean stick fraction {sg:.4} vs {sc:.4}",
                precision.name()
            );
            assert!(d < 0.1, "f = {f}: x(kT) distributions differ, KS = {d}");
            assert!(sg > 0.0 && sc > 0.0, "f = {f} is stick-slip chaos");
        }
    }
}

#[test]
fn f_sweep_of_2000_lanes_gives_the_cpu_periods() {
    let Some(ctx) = context("f_sweep_of_2000_lanes") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let n = 2000;
    let fs: Vec<f64> = (0..n).map(|i| 1.4 * i as f64 / (n - 1) as f64).collect();
    // A long transient: near the period doublings (f ~ 0.34, 1.22) f32
    // lanes settle more slowly than the f64 reference (98.05% agree after
    // 300 periods, 98.55% after 600 on lavapipe).
    let spec = fig12_sweep(&fs, Schedule::new(250, 600, 64));
    let (gpu, cpu) = run_both(&spec, &engine, Precision::F32);
    let pc: Vec<u32> = cpu
        .iter()
        .map(|c| {
            // Both engines' orbits classified with the f32 lanes' tolerance:
            // the period of a sampled orbit must not depend on the engine.
            if c.status() == Status::Ok {
                period(&c.samples, &tolerance(Precision::F32))
            } else {
                u32::MAX
            }
        })
        .collect();
    let pc64: Vec<u32> = cpu
        .iter()
        .map(|c| period(&c.samples, &PeriodTolerance::default()))
        .collect();
    let pg: Vec<u32> = gpu
        .iter()
        .map(|g| {
            if g.status() == Status::Ok {
                period(&g.samples, &tolerance(Precision::F32))
            } else {
                u32::MAX
            }
        })
        .collect();
    let mut agree = 0;
    for i in 0..n {
        if pg[i] == pc[i] {
            agree += 1;
            continue;
        }
        // Chaotic, or not settled: the reference finds no period at its own
        // f64 tolerance (near a period doubling the orbit still converges
        // slowly after the transient, and f32 lanes settle differently).
        let chaotic = pg[i] == 0 || pc[i] == 0 || pc64[i] == 0;
        // Next to a period change: a CPU period within 5 lanes (3.5e-3 in f)
        // differs. Just past a period doubling the f32 lanes may still show
        // the split after the transient where the f64 reference has closed it.
        let edge = (i.saturating_sub(5)..(i + 6).min(n)).any(|j| pc[j] != pc[i]);
        eprintln!(
            "  lane {i} (f = {:.5}): GPU period {} vs CPU {} (chaotic {chaotic}, edge {edge})",
            fs[i], pg[i], pc[i]
        );
        assert!(
            chaotic || edge,
            "lane {i} (f = {}): GPU period {} vs CPU {}, neither chaotic nor next to a period change",
            fs[i],
            pg[i],
            pc[i]
        );
    }
    let share = agree as f64 / n as f64;
    eprintln!(
        "  periods agree on {agree}/{n} lanes ({:.2}%)",
        100.0 * share
    );
    assert!(share >= 0.98, "only {agree}/{n} lanes agree");
    let summary = |r: &LaneResult| r.summary(spec.schedule.samples, &tolerance(Precision::F32));
    let worst = gpu
        .iter()
        .zip(&cpu)
        .zip(pg.iter().zip(&pc))
        .filter(|(_, (a, b))| a == b && **a != 0)
        .map(|((g, c), _)| (summary(g).stick_fraction - summary(c).stick_fraction).abs())
        .fold(0.0f64, f64::max);
    eprintln!("  largest stick-fraction gap on periodic lanes: {worst:.2e}");
    // f64 lanes do the reference's arithmetic in another order: rounding
    // differences of 1e-16 still grow through a chaotic transient, and where
    // attractors coexist (period 3 and 4 near f = 1.125) the two may settle
    // on different ones: the same rule holds, at the reference's own
    // tolerance (98.85% agree on lavapipe: the f32 lanes' disagreements are
    // this system's sensitivity, not an f32 artefact).
    if !ctx.supports_f64() {
        eprintln!("SKIPPED f64 part of f_sweep_of_2000_lanes: no SHADER_F64");
        return;
    }
    let g64 = engine
        .run(&spec, 0..n, Precision::F64)
        .expect("gpu f64 run");
    let period_of = |r: &LaneResult| {
        if r.status() == Status::Ok {
            period(&r.samples, &PeriodTolerance::default())
        } else {
            u32::MAX
        }
    };
    let mut same = 0;
    for i in 0..n {
        let (g, c) = (period_of(&g64[i]), period_of(&cpu[i]));
        if g == c {
            same += 1;
            continue;
        }
        let edge = (i.saturating_sub(5)..(i + 6).min(n)).any(|j| pc64[j] != pc64[i]);
        eprintln!(
            "  f64 lane {i} (f = {:.5}): GPU period {g} vs CPU {c} (edge {edge})",
            fs[i]
        );
        assert!(
            g == 0 || c == 0 || edge,
            "f64 lane {i} (f = {}): GPU period {g} vs CPU {c}, neither chaotic nor next to a period change",
            fs[i]
        );
    }
    eprintln!(
        "  f64 periods agree on {same}/{n} lanes ({:.2}%)",
        100.0 * same as f64 / n as f64
    );
    assert!(same * 100 >= n * 98, "only {same}/{n} f64 lanes agree");
}

#[test]
fn stick_is_exact_on_the_gpu() {
    let Some(ctx) = context("stick_is_exact_on_the_gpu") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    common::check_stick_exact_on(&ctx, &engine, "stick_is_exact_on_the_gpu");
}

#[test]
fn lost_contact_is_reported_as_the_lane_status() {
    let Some(ctx) = context("lost_contact_is_reported") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = lost_contact_spec();
    let ys = spec.axes[0].values.clone();
    let cpu = CpuEngine
        .run(&spec, 0..spec.lanes(), Precision::F64)
        .expect("cpu run");
    let lost = cpu
        .iter()
        .filter(|c| c.status() == Status::LostContact)
        .count();
    assert!(
        lost > 0 && lost < ys.len(),
        "the case must mix ok and lost-contact lanes: {:?}",
        cpu.iter().map(|c| c.status()).collect::<Vec<_>>()
    );
    for precision in precisions(&ctx, "lost_contact_is_reported") {
        let gpu = engine
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        for (lane, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            assert_eq!(
                g.status(),
                c.status(),
                "lane {lane} (y0 = {}) {}",
                ys[lane],
                precision.name()
            );
            if c.status() != Status::Ok {
                assert_eq!(
                    (g.final_state.period, g.final_state.step),
                    (c.final_state.period, c.final_state.step),
                    "lane {lane}: where it stopped"
                );
                assert_eq!(g.samples.len(), c.samples.len());
            }
        }
    }
}

#[test]
fn a_sweep_over_many_chunks_is_byte_identical_to_one_chunk() {
    let Some(ctx) = context("many_chunks_byte_identical") else {
        return;
    };
    let fs: Vec<f64> = (0..50).map(|i| 0.3 + 0.2 * i as f64 / 49.0).collect();
    let spec = fig12_sweep(&fs, Schedule::new(100, 20, 16));
    let one = GpuEngine::new(ctx.clone());
    let many = GpuEngine::new(ctx.clone()).with_max_chunk_lanes(7);
    assert_eq!(many.chunk_lanes(16, Precision::F32), 7);
    for precision in precisions(&ctx, "many_chunks_byte_identical") {
        let a = one
            .run(&spec, 0..spec.lanes(), precision)
            .expect("one chunk");
        let b = many
            .run(&spec, 0..spec.lanes(), precision)
            .expect("many chunks");
        assert_eq!(lane_bits(&a), lane_bits(&b), "{}", precision.name());
        // A sub-range gives the same lanes as the whole sweep.
        let c = many.run(&spec, 13..31, precision).expect("sub-range");
        assert_eq!(lane_bits(&a[13..31]), lane_bits(&c));
    }
}

#[test]
fn events_off_kernel_runs_and_f64_is_refused_where_absent() {
    let Some(ctx) = context("events_off_kernel") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = fig12_sweep(&[1.3], Schedule::new(500, 100, 20));
    // f = 1.3 is pure slip: the smooth kernel (friction sign switched at
    // step boundaries, no event location) follows the same period-1 orbit
    // to O(dt).
    let smooth = engine
        .run_with(&spec, 0..1, Precision::F32, RunOptions { events: false })
        .expect("smooth run");
    let cpu = CpuEngine.run(&spec, 0..1, Precision::F64).expect("cpu");
    assert_eq!(smooth[0].status(), Status::Ok);
    assert_eq!(period(&smooth[0].samples, &tolerance(Precision::F32)), 1);
    let d = orbit_distance(&smooth[0], &cpu[0], 1);
    assert!(d < 0.05, "smooth kernel {d} from the event-driven orbit");
    if !ctx.supports_f64() {
        assert!(matches!(
            engine.run(&spec, 0..1, Precision::F64),
            Err(EngineError::Precision(..))
        ));
    }
}

/// Lane-steps per second on the benchmark workload (README, "Performance"); run with
/// `cargo test --release --test gpu -- --ignored --nocapture bench`.
#[test]
#[ignore]
fn bench_lane_steps_per_second() {
    let Some(ctx) = context("bench") else { return };
    let engine = GpuEngine::new(ctx.clone());
    let lanes: usize = std::env::var("SDSWEEP_BENCH_LANES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8192);
    let fs: Vec<f64> = (0..lanes)
        .map(|i| 0.3 + 0.2 * i as f64 / (lanes - 1).max(1) as f64)
        .collect();
    let spec = fig12_sweep(&fs, Schedule::new(500, 50, 50));
    for precision in precisions(&ctx, "bench") {
        for events in [true, false] {
            let _ = engine.run_with(
                &fig12_sweep(&fs[..1], Schedule::new(500, 1, 1)),
                0..1,
                precision,
                RunOptions { events },
            );
            let t = Instant::now();
            engine
                .run_with(&spec, 0..lanes, precision, RunOptions { events })
                .expect("bench run");
            let s = t.elapsed().as_secs_f64();
            eprintln!(
                "BENCH {} {lanes} lanes {} events {}: {:.3} s, {:.3e} lane-steps/s",
                ctx.describe(),
                precision.name(),
                if events { "on" } else { "off" },
                s,
                spec.lane_steps() as f64 / s
            );
        }
    }
}

#[test]
fn per_lane_starts_override_the_common_start() {
    let Some(ctx) = context("per_lane_starts") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let fs: Vec<f64> = (0..8).map(|i| 0.3 + 0.05 * i as f64).collect();
    let mut spec = fig12_sweep(&fs, Schedule::new(200, 0, 4));
    spec.starts = Some(
        (0..8)
            .map(|i| (0.1 * i as f64 - 0.3, 0.2 - 0.05 * i as f64))
            .collect(),
    );
    spec.validate().expect("valid continuation stage");
    let cpu = CpuEngine.run(&spec, 0..8, Precision::F64).expect("cpu");
    for precision in precisions(&ctx, "per_lane_starts") {
        let gpu = engine.run(&spec, 0..8, precision).expect("gpu");
        let tol = if precision == Precision::F32 {
            1e-3
        } else {
            1e-9
        };
        for (lane, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
            let d = orbit_distance(g, c, 1);
            assert!(d <= tol, "lane {lane} ({}): {d:e}", precision.name());
        }
    }
}

/// Kernel A/B benchmark (kernel work, not a test): each file of
/// `SDSWEEP_BENCH_KERNELS` (comma-separated WGSL bodies, read through
/// `SDSWEEP_KERNEL_FILE` at pipeline creation, without the layout constants
/// the header declares) gets its own context; the
/// variants of `SDSWEEP_BENCH_VARIANTS` (`f32on,f32off,f64on,f64off`) run
/// `SDSWEEP_BENCH_ROUNDS` times, the kernels alternating, so that a change
/// and its baseline share the machine's load.
/// `SDSWEEP_BENCH_KERNELS=a.wgsl,b.wgsl cargo test --release --test gpu
/// -- --ignored --nocapture bench_kernels`.
#[test]
#[ignore]
fn bench_kernels() {
    quiet_lavapipe();
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let files: Vec<String> = var("SDSWEEP_BENCH_KERNELS", "")
        .split(',')
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    let variants = var("SDSWEEP_BENCH_VARIANTS", "f32on,f32off");
    let rounds: usize = var("SDSWEEP_BENCH_ROUNDS", "2").parse().unwrap_or(2);
    let periods: u32 = var("SDSWEEP_BENCH_PERIODS", "50").parse().unwrap_or(50);
    let lanes: usize = var("SDSWEEP_BENCH_LANES", "8192").parse().unwrap_or(8192);
    let fs: Vec<f64> = (0..lanes)
        .map(|i| 0.3 + 0.2 * i as f64 / (lanes - 1).max(1) as f64)
        .collect();
    let spec = fig12_sweep(&fs, Schedule::new(500, periods, periods));
    let mut engines = Vec::new();
    for file in &files {
        // SAFETY: this ignored bench runs alone; the variable is read only
        // at pipeline creation, on this thread.
        unsafe { std::env::set_var("SDSWEEP_KERNEL_FILE", file) };
        let engine = GpuEngine::new(Arc::new(GpuContext::new(None).expect("adapter")));
        for v in variants.split(',') {
            let (precision, events) = bench_variant(v);
            engine
                .run_with(
                    &fig12_sweep(&fs[..1], Schedule::new(500, 1, 1)),
                    0..1,
                    precision,
                    RunOptions { events },
                )
                .expect("warm-up");
        }
        engines.push(engine);
    }
    for round in 0..rounds {
        for v in variants.split(',') {
            let (precision, events) = bench_variant(v);
            for (file, engine) in files.iter().zip(&engines) {
                let (t, cpu) = (Instant::now(), cpu_seconds());
                engine
                    .run_with(&spec, 0..lanes, precision, RunOptions { events })
                    .expect("bench run");
                let s = t.elapsed().as_secs_f64();
                let cpu = cpu_seconds() - cpu;
                // CPU time is what a kernel costs when other work shares the
                // cores; per core it is the rate one core would give.
                eprintln!(
                    "KBENCH round {round} {v} {file}: {s:.3} s, {:.3e} lane-steps/s, {:.3e} per CPU second",
                    spec.lane_steps() as f64 / s,
                    spec.lane_steps() as f64 / cpu
                );
            }
        }
    }
}

fn cpu_seconds() -> f64 {
    sdsweep::bench::process_cpu_seconds().expect("process CPU time (Linux)")
}

fn bench_variant(v: &str) -> (Precision, bool) {
    let precision = if v.starts_with("f64") {
        Precision::F64
    } else {
        Precision::F32
    };
    (precision, v.ends_with("on"))
}

#[test]
fn every_adapter_runs_and_a_multi_engine_over_them_matches_one_engine() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<GpuEngine>();
    let Some(ctx) = context("multi_engine") else {
        return;
    };
    let all = GpuContext::all();
    assert!(!all.is_empty(), "GpuContext::all() found no adapter");
    let names: Vec<String> = all.iter().map(|c| c.describe()).collect();
    eprintln!("adapters: {names:?}");
    // Periodic Fig. 12 lanes (f = 0.06, 0.35, 0.372, 1.3 and neighbours),
    // where f32 on any backend stays within the f32 tolerance.
    let fs = [0.06, 0.061, 0.35, 0.351, 0.372, 1.3, 1.29, 0.059];
    let spec = fig12_sweep(&fs, Schedule::new(200, 40, 8));
    let one = GpuEngine::new(ctx.clone())
        .run(&spec, 0..fs.len(), Precision::F32)
        .expect("one engine");
    let multi = sdsweep::sweep::multi::MultiEngine::new(
        all.into_iter()
            .map(|c| {
                (
                    Box::new(GpuEngine::new(Arc::new(c))) as Box<dyn LaneEngine + Send + Sync>,
                    1.0,
                )
            })
            .collect(),
    );
    let got = multi
        .run(&spec, 0..fs.len(), Precision::F32)
        .expect("multi engine");
    assert_eq!(got.len(), one.len());
    for (lane, (g, o)) in got.iter().zip(&one).enumerate() {
        assert_eq!(g.final_state.status, o.final_state.status, "lane {lane}");
        assert_eq!(g.samples.len(), o.samples.len(), "lane {lane}");
        let d = orbit_distance(g, o, 1);
        assert!(d <= 1e-3, "lane {lane} (f = {}): {d:e}", fs[lane]);
    }
}

#[test]
fn f32_time_shares_keep_their_increments_over_200000_sampled_periods() {
    let Some(ctx) = context("f32_time_shares_long_run") else {
        return;
    };
    // Periodic stick-slip orbits (f = 0.06: period 1, stuck 14% of the
    // time; f = 0.372: period 4, stuck and above): the share of a long
    // window is the share of a short one. 200,000 sampled periods at 20
    // steps a period fold partial times up to 1e5, where an f32 ulp is
    // 0.008 (seen: 3.1e-5 lost from the stick share); the kernel folds them
    // as fixed-point integers, so nothing is lost (seen: 3.6e-10).
    let fs = [0.06, 0.372];
    let engine = GpuEngine::new(ctx.clone());
    let run = |samples: u32| {
        let spec = fig12_sweep(&fs, Schedule::new(20, 400, samples));
        engine
            .run(&spec, 0..fs.len(), Precision::F32)
            .expect("gpu run")
    };
    let (long, short) = (run(200_000), run(400));
    for (lane, (l, s)) in long.iter().zip(&short).enumerate() {
        let ds = (l.stats.stick_fraction() - s.stats.stick_fraction()).abs();
        let da = (l.stats.above_fraction() - s.stats.above_fraction()).abs();
        eprintln!(
            "  f = {}: stick {:.9} vs {:.9} ({ds:.1e}), above {:.9} vs {:.9} ({da:.1e})",
            fs[lane],
            l.stats.stick_fraction(),
            s.stats.stick_fraction(),
            l.stats.above_fraction(),
            s.stats.above_fraction()
        );
        assert!(l.stats.stick_fraction() > 0.01, "f = {} sticks", fs[lane]);
        assert!(ds <= 4e-9 && da <= 4e-9, "f = {}: {ds:e}, {da:e}", fs[lane]);
    }
}

#[test]
fn start_modes_on_the_gpu_are_decided_in_f64_as_the_reference_does() {
    let Some(ctx) = context("start_modes_f64") else {
        return;
    };
    // Starts within an f32 rounding of the belt speed v0 = 0.2: above,
    // below and on it. f32 sees all three as y0 == v0 (on the surface,
    // where the static force at x0 would hold the mass stuck).
    let v0 = Params::fig12(0.0).v0;
    let ys = [v0 + 1e-12, v0 - 1e-12, v0];
    let mut spec = fig12_sweep(&[0.06, 0.06, 0.06], Schedule::new(500, 0, 3));
    spec.starts = Some(ys.iter().map(|&y| (0.12, y)).collect());
    for precision in precisions(&ctx, "start_modes_f64") {
        let gpu = GpuEngine::new(ctx.clone())
            .run(&spec, 0..3, precision)
            .expect("gpu run");
        let cpu = CpuEngine.run(&spec, 0..3, precision).expect("cpu run");
        for lane in 0..3 {
            let (g, c) = (&gpu[lane], &cpu[lane]);
            let d = orbit_distance(g, c, 1);
            let ds = (g.stats.stick_fraction() - c.stats.stick_fraction()).abs();
            eprintln!(
                "  {} y0 = v0 {:+e}: samples {d:.1e} apart, stick {ds:.1e}",
                precision.name(),
                ys[lane] - v0
            );
            assert!(
                d <= 4e-5 && ds <= 2e-5,
                "lane {lane} ({}): {d:e}, {ds:e}",
                precision.name()
            );
        }
    }
}
