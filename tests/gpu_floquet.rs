//! Floquet passes on the GPU against the CPU reference, lane by lane: each
//! lane's own tangent start (`SweepSpec::tangents`), its final tangent with
//! the log growth taken out of it (`LaneResult::tangent`) and the modes of
//! its sampled window (`LaneResult::sequence`), in f64 against the f64
//! reference and in f32 against the CPU's f32 lanes; and the same bits
//! however the work is cut.

use sdsweep::classify::PeriodTolerance;
use sdsweep::gpu::{GpuContext, GpuEngine};
use sdsweep::integrate::{LaneResult, MAX_SEQUENCE, Schedule, Status};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::multi::MultiEngine;
use sdsweep::sweep::{CpuEngine, EngineError, LaneEngine, Precision, SweepSpec, host_summary};
use std::sync::Arc;

mod common;
use common::{FIG12_START, context, first_difference, lane_bits, precisions};

/// The forcing amplitudes of the Fig. 12 cases (period 1 stick-slip, chaos,
/// period 2 and 4 pure slip, period 1 pure slip) and a few between.
const FS: [f64; 8] = [0.06, 0.12, 0.35, 0.372, 1.3, 0.2, 0.5, 0.9];

/// The tangent starts every amplitude gets: the two unit vectors, whose
/// final tangents are the columns of the monodromy matrix.
const UNIT_STARTS: [[f64; 2]; 2] = [[1.0, 0.0], [0.0, 1.0]];

/// A Floquet pass over the Fig. 12 parameters from the paper's start: for
/// every f of `fs` one lane per tangent start of UNIT_STARTS (f repeated on
/// the axis), then one lane at fs[0] whose tangent starts at (0, 0).
fn floquet_spec(fs: &[f64], schedule: Schedule) -> SweepSpec {
    let mut values: Vec<f64> = fs.iter().flat_map(|&f| [f; UNIT_STARTS.len()]).collect();
    let mut tangents: Vec<[f64; 2]> = fs.iter().flat_map(|_| UNIT_STARTS).collect();
    values.push(fs[0]);
    tangents.push([0.0, 0.0]);
    SweepSpec {
        tangents: Some(tangents),
        ..SweepSpec::one_param(Params::fig12(0.0), FIG12_START, Param::F, values, schedule)
    }
}

/// The schedules of the comparisons: 500 steps per period, no transient and
/// 4 sampled periods (the sequence starts at the lane's start), and a
/// transient of 3 with 2 sampled periods (it starts at a period end).
fn schedules() -> [Schedule; 2] {
    [Schedule::new(500, 0, 4), Schedule::new(500, 3, 2)]
}

/// The largest differences over the lanes of two Floquet passes: of the
/// tangent directions (componentwise) and of the log growths.
#[derive(Debug, Default, Clone, Copy)]
struct Differences {
    direction: f64,
    log_growth: f64,
    /// The lane of the largest difference of either.
    worst: usize,
}

/// Compares a GPU Floquet pass with the CPU's lane by lane: both report a
/// tangent and a sequence on every lane, the sequences are equal, the
/// statuses and Lyapunov presence agree; returns the largest differences.
fn compare(what: &str, spec: &SweepSpec, gpu: &[LaneResult], cpu: &[LaneResult]) -> Differences {
    assert_eq!(gpu.len(), cpu.len(), "{what}: lane count");
    let mut d = Differences::default();
    for (lane, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        let at = || format!("{what}, lane {lane} ({})", spec.describe_lane(lane));
        assert_eq!(g.status(), c.status(), "{}: status", at());
        let (tg, tc) = (
            g.tangent
                .unwrap_or_else(|| panic!("{}: no GPU tangent", at())),
            c.tangent
                .unwrap_or_else(|| panic!("{}: no CPU tangent", at())),
        );
        let (sg, sc) = (
            g.sequence.as_ref().expect("a GPU sequence"),
            c.sequence.as_ref().expect("a CPU sequence"),
        );
        assert_eq!(sg, sc, "{}: mode sequence {sg} vs {sc}", at());
        assert_eq!(g.lyapunov.is_some(), c.lyapunov.is_some(), "{}", at());
        assert_eq!(g.samples.len(), c.samples.len(), "{}: samples", at());
        assert!(
            tg.direction.iter().all(|v| v.is_finite()) && tg.log_growth.is_finite(),
            "{}: {tg:?}",
            at()
        );
        let direction = (0..2)
            .map(|k| (tg.direction[k] - tc.direction[k]).abs())
            .fold(0.0, f64::max);
        let log_growth = (tg.log_growth - tc.log_growth).abs();
        if direction > d.direction || log_growth > d.log_growth {
            d.worst = lane;
        }
        d.direction = d.direction.max(direction);
        d.log_growth = d.log_growth.max(log_growth);
    }
    d
}

/// Runs `spec` on the GPU and on the CPU in `precision` (the CPU's f32
/// lanes for f32) and compares them; the tolerances hold the largest
/// differences.
fn gpu_against_cpu(
    engine: &GpuEngine,
    spec: &SweepSpec,
    precision: Precision,
    tol: Differences,
) -> Differences {
    let what = format!(
        "{} {:?}",
        precision.name(),
        (spec.schedule.transient, spec.schedule.samples)
    );
    let gpu = engine
        .run(spec, 0..spec.lanes(), precision)
        .expect("gpu run");
    let cpu = CpuEngine
        .run(spec, 0..spec.lanes(), precision)
        .expect("cpu run");
    let d = compare(&what, spec, &gpu, &cpu);
    eprintln!(
        "  {what}: largest |direction| difference {:.2e}, |log growth| {:.2e} (worst: lane {}, {}, {:?})",
        d.direction,
        d.log_growth,
        d.worst,
        spec.describe_lane(d.worst),
        gpu[d.worst].tangent,
    );
    assert!(
        d.direction <= tol.direction && d.log_growth <= tol.log_growth,
        "{what}: {d:?} beyond {tol:?}"
    );
    d
}

/// The tolerances of the comparisons, about ten times the largest
/// differences observed on lavapipe over both schedules (f64 against the
/// reference: direction 1.2e-13, log growth 2.0e-13; f32 against the CPU's
/// f32 lanes: 2.0e-5 and 6.8e-5, both at f = 0.372, where either f32 path
/// is about 1e-4 from the f64 reference).
fn tolerance(precision: Precision) -> Differences {
    match precision {
        Precision::F64 => Differences {
            direction: 1.5e-12,
            log_growth: 2.5e-12,
            worst: 0,
        },
        Precision::F32 => Differences {
            direction: 2e-4,
            log_growth: 7e-4,
            worst: 0,
        },
    }
}

fn engine(ctx: &Arc<GpuContext>) -> GpuEngine {
    GpuEngine::new(ctx.clone())
}

#[test]
fn floquet_pass_matches_the_cpu_reference_in_f64() {
    let test = "floquet_pass_matches_the_cpu_reference_in_f64";
    let Some(ctx) = context(test) else {
        return;
    };
    if !ctx.supports_f64() {
        eprintln!("SKIPPED {test}: {} has no SHADER_F64", ctx.describe());
        return;
    }
    for schedule in schedules() {
        let spec = floquet_spec(&FS, schedule);
        gpu_against_cpu(
            &engine(&ctx),
            &spec,
            Precision::F64,
            tolerance(Precision::F64),
        );
    }
}

#[test]
fn floquet_pass_in_f32_matches_the_cpu_f32_lanes() {
    let Some(ctx) = context("floquet_pass_in_f32_matches_the_cpu_f32_lanes") else {
        return;
    };
    for schedule in schedules() {
        let spec = floquet_spec(&FS, schedule);
        gpu_against_cpu(
            &engine(&ctx),
            &spec,
            Precision::F32,
            tolerance(Precision::F32),
        );
    }
}

#[test]
fn each_lane_carries_its_own_tangent_start_through_a_linear_map() {
    let Some(ctx) = context("floquet_tangent_start") else {
        return;
    };
    // Two periods in stick-slip (f = 0.06) and in pure slip (f = 1.3), per
    // amplitude the starts (1, 0), (0, 1) and (3, -2): the tangent map is
    // linear (the saltations too), so the third tangent, growth put back,
    // is 3 times the first minus 2 times the second. A start of (0, 0)
    // stays (0, 0), no growth counted (a norm of 0 is not taken out).
    let starts = [[1.0, 0.0], [0.0, 1.0], [3.0, -2.0]];
    let mut values: Vec<f64> = [0.06, 1.3].iter().flat_map(|&f| [f; 3]).collect();
    let mut tangents: Vec<[f64; 2]> = (0..2).flat_map(|_| starts).collect();
    values.push(0.06);
    tangents.push([0.0, 0.0]);
    let spec = SweepSpec {
        tangents: Some(tangents),
        ..SweepSpec::one_param(
            Params::fig12(0.0),
            FIG12_START,
            Param::F,
            values,
            Schedule::new(500, 0, 2),
        )
    };
    for precision in precisions(&ctx, "floquet_tangent_start") {
        let r = engine(&ctx)
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        let rel = match precision {
            Precision::F32 => 1e-4,
            Precision::F64 => 1e-11,
        };
        for f in 0..2 {
            let v = |i: usize| r[3 * f + i].tangent.expect("tangent").vector();
            let (a, b, c) = (v(0), v(1), v(2));
            let want = [3.0 * a[0] - 2.0 * b[0], 3.0 * a[1] - 2.0 * b[1]];
            let scale = want[0].hypot(want[1]);
            let err = (c[0] - want[0]).hypot(c[1] - want[1]) / scale;
            eprintln!(
                "  {} {}: columns {a:?} {b:?}, (3, -2) off linearity by {err:.2e}",
                precision.name(),
                spec.describe_lane(3 * f)
            );
            assert!(a != b && scale > 0.0 && err <= rel, "{a:?} {b:?} {c:?}");
        }
        let zero = r[6].tangent.expect("tangent");
        assert_eq!(zero.direction, [0.0, 0.0]);
        assert_eq!(zero.log_growth.to_bits(), 0f64.to_bits());
        // A lane with samples whose tangent never grows has a Lyapunov
        // exponent of 0, as on the CPU.
        assert_eq!(r[6].lyapunov, Some(0.0));
    }
}

#[test]
fn long_sequences_keep_their_first_32_modes_and_count_them_all() {
    let Some(ctx) = context("floquet_long_sequence") else {
        return;
    };
    // Stick-slip of period 1 at f = 0.06: two switches a period (stuck,
    // broke away), so 20 periods go through more modes than the kernel
    // keeps, and the second sequence word fills.
    let spec = floquet_spec(&[0.06, 0.12], Schedule::new(500, 2, 20));
    for precision in precisions(&ctx, "floquet_long_sequence") {
        let gpu = engine(&ctx)
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        let cpu = CpuEngine
            .run(&spec, 0..spec.lanes(), precision)
            .expect("cpu run");
        compare(precision.name(), &spec, &gpu, &cpu);
        let s = gpu[0].sequence.as_ref().expect("sequence");
        eprintln!("  {}: {} modes, {s}", precision.name(), s.len);
        assert!(s.len as usize > MAX_SEQUENCE && !s.complete(), "{s}");
        assert_eq!(s.modes.len(), MAX_SEQUENCE);
    }
}

#[test]
fn lanes_without_tangent_starts_report_no_tangent_nor_sequence() {
    let Some(ctx) = context("floquet_none") else {
        return;
    };
    let mut spec = floquet_spec(&[0.06, 0.35], Schedule::new(500, 1, 2));
    spec.tangents = None;
    spec.lyapunov = true;
    for precision in precisions(&ctx, "floquet_none") {
        let r = engine(&ctx)
            .run(&spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        assert!(
            r.iter()
                .all(|l| l.tangent.is_none() && l.sequence.is_none())
        );
        assert!(r.iter().all(|l| l.lyapunov.is_some()));
    }
}

/// A lane's tangent and sequence as bits (after [`lane_bits`]'s fields):
/// equal vectors mean byte-identical Floquet results.
fn floquet_bits(r: &[LaneResult]) -> Vec<u64> {
    let mut v = lane_bits(r);
    for l in r {
        let t = l.tangent.expect("a tangent");
        v.extend([
            t.direction[0].to_bits(),
            t.direction[1].to_bits(),
            t.log_growth.to_bits(),
        ]);
        let s = l.sequence.as_ref().expect("a sequence");
        v.push(u64::from(s.len));
        v.extend(s.modes.iter().map(|&m| m as u64));
    }
    v
}

fn assert_same(what: &str, reference: &[LaneResult], got: &[LaneResult]) {
    assert!(
        floquet_bits(reference) == floquet_bits(got),
        "{what}: lane {:?} differs",
        first_difference(reference, got).or_else(|| (0..reference.len())
            .find(|&i| floquet_bits(&reference[i..=i]) != floquet_bits(&got[i..=i])))
    );
}

#[test]
fn floquet_results_are_independent_of_chunks_dispatches_and_entry_points() {
    let Some(ctx) = context("floquet_invariance") else {
        return;
    };
    let spec = floquet_spec(&FS, Schedule::new(500, 3, 2));
    let n = spec.lanes();
    for precision in precisions(&ctx, "floquet_invariance") {
        let reference = engine(&ctx).run(&spec, 0..n, precision).expect("run");
        let name = precision.name();
        for c in [1, 2, 5] {
            let e = engine(&ctx).with_max_chunk_lanes(c);
            let got = e.run(&spec, 0..n, precision).expect("run");
            assert_same(&format!("{name}: chunks of {c}"), &reference, &got);
        }
        for k in [1, 333] {
            let e = engine(&ctx).with_steps_per_dispatch(k);
            let got = e.run(&spec, 0..n, precision).expect("run");
            assert_same(&format!("{name}: {k} steps per dispatch"), &reference, &got);
        }
        // A cap that binds inside event searches.
        let e = engine(&ctx).with_iterations_per_dispatch(2_300);
        let got = e.run(&spec, 0..n, precision).expect("run");
        assert_same(&format!("{name}: 2300 loop passes"), &reference, &got);
        // Engine calls over sub-ranges, and two engines sharing the lanes:
        // each lane takes its own tangent start, wherever its range starts.
        let e = engine(&ctx);
        let mut pieces = e.run(&spec, 0..5, precision).expect("run");
        pieces.extend(e.run(&spec, 5..n, precision).expect("run"));
        assert_same(&format!("{name}: two engine calls"), &reference, &pieces);
        let multi = MultiEngine::new(vec![
            (Box::new(engine(&ctx)), 1.0),
            (Box::new(engine(&ctx).with_max_chunk_lanes(3)), 2.0),
        ]);
        let got = multi.run(&spec, 0..n, precision).expect("run");
        assert_same(&format!("{name}: two engines"), &reference, &got);
        // A density run, samples kept or not: the same tangents, and the
        // same grid.
        let mut grids = Vec::new();
        for keep in [true, false] {
            let mut grid = DensityGrid::new(8, 16, (0.0, 1.4), (-2.0, 2.0));
            let mut got = e
                .run_density(&spec, 0..n, precision, &mut grid, keep)
                .expect("density run");
            if !keep {
                assert!(got.iter().all(|l| l.samples.is_empty()));
                for (g, r) in got.iter_mut().zip(&reference) {
                    g.samples = r.samples.clone();
                }
            }
            assert_same(&format!("{name}: density run ({keep})"), &reference, &got);
            grids.push(grid);
        }
        assert_eq!(grids[0], grids[1], "{name}: density grids");
        assert!(grids[0].counts.iter().sum::<u32>() > 0);
    }
}

#[test]
fn device_summaries_refuse_floquet_passes_and_summarise_takes_them_on_the_host() {
    let Some(ctx) = context("floquet_summaries") else {
        return;
    };
    let spec = floquet_spec(&[0.06, 0.35], Schedule::new(500, 2, 4));
    let n = spec.lanes();
    let tol = PeriodTolerance::for_precision(true);
    let e = engine(&ctx);
    match e.run_summaries(&spec, 0..n, Precision::F32, &tol) {
        Err(EngineError::Spec(msg)) => assert!(msg.contains("Floquet"), "{msg}"),
        other => panic!("device summaries of a Floquet pass: {other:?}"),
    }
    let lanes = e.run(&spec, 0..n, Precision::F32).expect("run");
    let summaries = e
        .summarise(&spec, 0..n, Precision::F32, &tol, None)
        .expect("summaries");
    let host: Vec<_> = lanes
        .iter()
        .map(|r| host_summary(r, spec.schedule.samples, &tol))
        .collect();
    assert_eq!(summaries, host);
    assert!(lanes.iter().all(|l| l.status() == Status::Ok));
}
