//! One lane, one answer (SPEC section 8): a lane's result depends only on
//! its inputs and the precision, never on how the work is cut. Every run
//! below is compared bit for bit with one reference run of the same lanes:
//! chunk sizes, aligned steps per dispatch, loop-pass caps that bind inside
//! event searches, sub-ranges, and kernel passes cut as a driver's loop
//! limit would cut them. GPU tests run on the software adapter in CI.

use sdsweep::gpu::{GpuContext, GpuEngine};
use sdsweep::integrate::{LaneResult, Schedule};
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec};
use std::ops::Range;
use std::sync::Arc;

mod common;
use common::{context, fig12_sweep, first_difference, grid, lane_bits, precisions};

/// The hard sweep: lanes of the 4000-lane f sweep over [0, 1.4] (transient
/// 300, 100 samples, 500 steps per period) where chunking once changed the
/// answer (3896..3912, around the stable period-1 lanes near f = 1.365 that
/// a cut dispatch kicked), and every 125th lane across the whole range
/// (stick-slip, pure slip, chaos, period doublings).
fn hard_sweep(lyapunov: bool) -> SweepSpec {
    let all = grid(0.0, 1.4, 4000, true);
    let mut fs: Vec<f64> = (3896..3912).map(|i| all[i]).collect();
    fs.extend((0..4000).step_by(125).map(|i| all[i]));
    let mut spec = fig12_sweep(&fs, Schedule::new(500, 300, 100));
    spec.lyapunov = lyapunov;
    spec
}

/// A short sweep on which every partition is cheap, one step per dispatch
/// and one lane per chunk included: 600 lanes over [0, 1.4].
fn short_sweep(lyapunov: bool) -> SweepSpec {
    let mut spec = fig12_sweep(&grid(0.0, 1.4, 600, true), Schedule::new(100, 20, 20));
    spec.lyapunov = lyapunov;
    spec
}

fn variants(ctx: &GpuContext, test: &str) -> Vec<(Precision, bool)> {
    precisions(ctx, test)
        .into_iter()
        .flat_map(|p| [(p, false), (p, true)])
        .collect()
}

fn assert_same(what: &str, reference: &[LaneResult], got: &[LaneResult]) {
    assert_eq!(reference.len(), got.len(), "{what}: lane count");
    assert!(
        lane_bits(reference) == lane_bits(got),
        "{what}: lane {:?} differs",
        first_difference(reference, got)
    );
}

/// Runs `range` in engine calls of `piece` lanes (the CLI's chunks).
fn run_pieces(
    engine: &dyn LaneEngine,
    spec: &SweepSpec,
    range: Range<usize>,
    piece: usize,
    precision: Precision,
) -> Vec<LaneResult> {
    let mut out = Vec::new();
    let mut start = range.start;
    while start < range.end {
        let end = (start + piece).min(range.end);
        out.extend(engine.run(spec, start..end, precision).expect("engine run"));
        start = end;
    }
    out
}

/// The partitions of one sweep on the GPU, all against the default run;
/// `step_counts`: the steps per dispatch tried. Returns the runs compared.
fn gpu_partitions(
    ctx: &Arc<GpuContext>,
    spec: &SweepSpec,
    precision: Precision,
    chunks: &[usize],
    step_counts: &[u64],
    caps: &[u64],
) -> usize {
    let n = spec.lanes();
    let name = format!(
        "{} lanes, {}{}",
        n,
        precision.name(),
        if spec.lyapunov { ", lyapunov" } else { "" }
    );
    let base = GpuEngine::new(ctx.clone());
    let reference = base.run(spec, 0..n, precision).expect("default run");
    let mut runs = 0;
    for &c in chunks {
        let e = GpuEngine::new(ctx.clone()).with_max_chunk_lanes(c);
        assert_same(
            &format!("{name}: chunks of {c}"),
            &reference,
            &e.run(spec, 0..n, precision).expect("chunked run"),
        );
        assert_eq!(e.retried_chunks(), 0, "{name}: chunks of {c} were cut");
        runs += 1;
    }
    for &k in step_counts {
        let e = GpuEngine::new(ctx.clone()).with_steps_per_dispatch(k);
        assert_same(
            &format!("{name}: {k} steps per dispatch"),
            &reference,
            &e.run(spec, 0..n, precision).expect("run"),
        );
        assert_eq!(e.retried_chunks(), 0, "{name}: {k} steps per dispatch cut");
        runs += 1;
    }
    for &cap in caps {
        // A cap on loop passes per dispatch that binds inside event
        // searches: lanes stop on step boundaries wherever it falls.
        let e = GpuEngine::new(ctx.clone()).with_iterations_per_dispatch(cap);
        assert_same(
            &format!("{name}: {cap} loop passes per dispatch"),
            &reference,
            &e.run(spec, 0..n, precision).expect("run"),
        );
        runs += 1;
    }
    // Engine calls over pieces that cut SIMD groups and workgroups apart.
    for piece in [13, n / 3 + 1] {
        assert_same(
            &format!("{name}: engine calls of {piece} lanes"),
            &reference,
            &run_pieces(&base, spec, 0..n, piece, precision),
        );
        runs += 1;
    }
    assert_eq!(base.retried_chunks(), 0, "{name}: default run was cut");
    eprintln!("  {name}: {runs} partitions byte-identical to the default run");
    runs
}

#[test]
fn gpu_hard_sweep_is_independent_of_chunks_dispatches_and_loop_caps() {
    let Some(ctx) = context("gpu_hard_sweep_partition_invariance") else {
        return;
    };
    for (precision, lyapunov) in variants(&ctx, "gpu_hard_sweep_partition_invariance") {
        let spec = hard_sweep(lyapunov);
        // u64::MAX: as many steps as the loop-pass cap allows (the
        // software adapter's 60,000 passes bind in every dispatch).
        gpu_partitions(
            &ctx,
            &spec,
            precision,
            &[1, 7, 33],
            &[333, 50_000, u64::MAX],
            &[2_500, 7_777],
        );
    }
}

#[test]
fn gpu_short_sweep_is_independent_of_every_partition() {
    let Some(ctx) = context("gpu_short_sweep_partition_invariance") else {
        return;
    };
    for (precision, lyapunov) in variants(&ctx, "gpu_short_sweep_partition_invariance") {
        let spec = short_sweep(lyapunov);
        gpu_partitions(
            &ctx,
            &spec,
            precision,
            &[1, 7, 333, 500],
            &[1, 7, 333, u64::MAX],
            &[2_300],
        );
    }
}

#[test]
fn a_cut_kernel_pass_is_recomputed_or_an_error_never_a_number() {
    let Some(ctx) = context("cut_kernel_pass") else {
        return;
    };
    for (precision, lyapunov) in variants(&ctx, "cut_kernel_pass") {
        let spec = hard_sweep(lyapunov);
        let n = spec.lanes();
        let reference = GpuEngine::new(ctx.clone())
            .run(&spec, 0..n, precision)
            .expect("uncut run");
        // Passes cut after 20,000 loop passes (the software adapter's cap is
        // 60,000): every chunk is cut until the runner halves its passes per
        // dispatch twice; the recomputed lanes are the uncut ones.
        let cut = GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(16)
            .with_test_cut_at(20_000);
        let got = cut.run(&spec, 0..n, precision).expect("recomputed run");
        assert!(
            cut.retried_chunks() >= 2,
            "the cut was not seen: {} retries",
            cut.retried_chunks()
        );
        assert_same(
            &format!("{} cut at 20000 passes", precision.name()),
            &reference,
            &got,
        );
        // Cut after 300 passes, below any pass count the runner can fall
        // back to: an error naming the cut, no lanes.
        let err = GpuEngine::new(ctx.clone())
            .with_test_cut_at(300)
            .run(&spec, 0..n, precision)
            .expect_err("a run whose every pass is cut must fail");
        let msg = err.to_string();
        assert!(msg.contains("ended early"), "{msg}");
    }
}

#[test]
fn cpu_lanes_are_independent_of_engine_calls_and_threads() {
    for lyapunov in [false, true] {
        let spec = short_sweep(lyapunov);
        let n = spec.lanes();
        for precision in [Precision::F32, Precision::F64] {
            let reference = CpuEngine.run(&spec, 0..n, precision).expect("cpu run");
            for piece in [1, 7, 333, 500] {
                assert_same(
                    &format!("cpu {} in calls of {piece}", precision.name()),
                    &reference,
                    &run_pieces(&CpuEngine, &spec, 0..n, piece, precision),
                );
            }
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .expect("pool");
            let single = one.install(|| CpuEngine.run(&spec, 0..n, precision));
            assert_same(
                &format!("cpu {} on one thread", precision.name()),
                &reference,
                &single.expect("cpu run"),
            );
        }
    }
    let spec = hard_sweep(true);
    let n = spec.lanes();
    let reference = CpuEngine.run(&spec, 0..n, Precision::F64).expect("cpu run");
    assert_same(
        "cpu hard sweep in calls of 7",
        &reference,
        &run_pieces(&CpuEngine, &spec, 0..n, 7, Precision::F64),
    );
}
