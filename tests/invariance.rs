//! One lane, one answer (README, "One lane, one answer"): a lane's result depends only on
//! its inputs and the precision, never on how the work is cut. Every run
//! below is compared bit for bit with one reference run of the same lanes:
//! chunk sizes, aligned steps per dispatch, loop-pass caps that bind inside
//! event searches, sub-ranges, and kernel passes cut as a driver's loop
//! limit would cut them. GPU tests run on the software adapter in CI.

use sdsweep::gpu::{GpuContext, GpuEngine};
use sdsweep::integrate::{LaneResult, Schedule};
use sdsweep::sweep::density::DensityGrid;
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
    // Each engine runs the lanes once; none may have been cut (the loop-pass
    // counting keeps every dispatch under the driver's limit), and every
    // lane is the default run's.
    let mut check = |what: String, e: GpuEngine| {
        let got = e.run(spec, 0..n, precision).expect("run");
        assert_same(&format!("{name}: {what}"), &reference, &got);
        assert_eq!(e.retried_chunks(), 0, "{name}: {what}: a chunk was cut");
        runs += 1;
    };
    for &c in chunks {
        check(
            format!("chunks of {c}"),
            GpuEngine::new(ctx.clone()).with_max_chunk_lanes(c),
        );
    }
    for &k in step_counts {
        check(
            format!("{k} steps per dispatch"),
            GpuEngine::new(ctx.clone()).with_steps_per_dispatch(k),
        );
    }
    for &cap in caps {
        // A cap on loop passes per dispatch that binds inside event
        // searches: lanes stop on step boundaries wherever it falls.
        check(
            format!("{cap} loop passes per dispatch"),
            GpuEngine::new(ctx.clone()).with_iterations_per_dispatch(cap),
        );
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
        // A density grid counts a cut chunk once: when it is recomputed.
        let v = &spec.axes[0].values;
        let empty = || DensityGrid::new(40, 30, (v[0], v[v.len() - 1]), (-3.0, 3.0));
        let (mut whole, mut recomputed) = (empty(), empty());
        GpuEngine::new(ctx.clone())
            .run_density(&spec, 0..n, precision, &mut whole, false)
            .expect("uncut density run");
        let cut = GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(16)
            .with_test_cut_at(20_000);
        cut.run_density(&spec, 0..n, precision, &mut recomputed, false)
            .expect("recomputed density run");
        assert!(cut.retried_chunks() >= 2);
        assert!(whole.total() > 1000, "the grid's x range holds samples");
        assert!(
            whole.counts == recomputed.counts && whole.stuck == recomputed.stuck,
            "{}: a recomputed chunk changed the density grid ({} vs {} samples)",
            precision.name(),
            recomputed.total(),
            whole.total()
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

/// The outputs of one `bifurcation` run (samples then summary), as bytes.
fn outputs(dir: &std::path::Path, name: &str) -> (Vec<u8>, Vec<u8>) {
    let read = |f: String| std::fs::read(dir.join(&f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    (read(format!("{name}.csv")), read(format!("{name}-sum.csv")))
}

/// `sdsweep bifurcation` of the short sweep with `extra` flags, writing
/// `<name>.csv` and `<name>-sum.csv` in `dir`; panics unless it succeeds.
fn cli_run(dir: &std::path::Path, name: &str, base: &[&str], extra: &[&str], env: &[(&str, &str)]) {
    let out = dir.join(format!("{name}.csv"));
    let sum = dir.join(format!("{name}-sum.csv"));
    let mut args: Vec<&str> = base.to_vec();
    args.extend([
        "--out",
        out.to_str().expect("utf-8 path"),
        "--summary",
        sum.to_str().expect("utf-8 path"),
    ]);
    args.extend(extra);
    let o = common::run_binary(&args, env);
    assert!(
        o.status.success(),
        "{name}: {:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn cli_outputs_are_byte_identical_across_chunks_shards_and_a_resume() {
    let gpu = context("cli_partition_invariance").is_some();
    let mut variants: Vec<(&str, &str, bool)> = vec![("cpu", "f64", true), ("cpu", "f32", false)];
    if gpu {
        variants.extend([
            ("gpu", "f32", false),
            ("gpu", "f64", true),
            ("gpu", "f32", true),
        ]);
    }
    // A seed from the clock, printed, picks the chunk a run is killed at.
    let mut seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(7, |d| d.as_nanos() as u64);
    let mut compared = 0u64;
    for (backend, precision, lyapunov) in variants {
        let tag = format!(
            "{backend}-{precision}{}",
            if lyapunov { "-lyap" } else { "" }
        );
        let dir = common::scratch("invariance", &tag);
        let mut base = vec![
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1.4",
            "--lanes",
            "600",
            "--transient",
            "20",
            "--samples",
            "20",
            "--steps-per-period",
            "100",
            "--backend",
            backend,
            "--precision",
            precision,
            "--quiet",
        ];
        if lyapunov {
            base.push("--lyapunov");
        }
        cli_run(&dir, "default", &base, &[], &[]);
        let reference = outputs(&dir, "default");
        let mut same = |name: &str, what: String| {
            let got = outputs(&dir, name);
            assert!(got.0 == reference.0, "{tag}: samples differ with {what}");
            assert!(got.1 == reference.1, "{tag}: summary differs with {what}");
            compared += (got.0.len() + got.1.len()) as u64;
        };
        for chunk in ["1", "7", "333", "500"] {
            cli_run(
                &dir,
                &format!("chunk{chunk}"),
                &base,
                &["--chunk-lanes", chunk],
                &[],
            );
            same(&format!("chunk{chunk}"), format!("--chunk-lanes {chunk}"));
        }
        for n in [1usize, 3, 7] {
            let mut samples = Vec::new();
            let mut summaries = Vec::new();
            for i in 0..n {
                let shard = format!("{i}/{n}");
                let name = format!("shard{i}of{n}");
                cli_run(&dir, &name, &base, &["--shard", &shard], &[]);
                samples.push(dir.join(format!("{name}.csv")));
                summaries.push(dir.join(format!("{name}-sum.csv")));
            }
            for (files, out) in [
                (&samples, format!("merged{n}.csv")),
                (&summaries, format!("merged{n}-sum.csv")),
            ] {
                let out = dir.join(out);
                let mut args = vec!["merge", "--out", out.to_str().expect("utf-8")];
                args.extend(files.iter().map(|f| f.to_str().expect("utf-8")));
                let o = common::run_binary(&args, &[]);
                assert!(
                    o.status.success(),
                    "{tag} merge: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
            }
            same(&format!("merged{n}"), format!("{n} shards merged"));
        }
        // Killed after a random chunk of 12 (50 lanes each), then resumed.
        let kill_after = (seed % 11).to_string();
        seed /= 11;
        let run = dir.join("run");
        let run_dir = [
            "--run-dir",
            run.to_str().expect("utf-8"),
            "--chunk-lanes",
            "50",
        ];
        let out = dir.join("resumed.csv");
        let sum = dir.join("resumed-sum.csv");
        let mut args: Vec<&str> = base.clone();
        args.extend([
            "--out",
            out.to_str().expect("utf-8"),
            "--summary",
            sum.to_str().expect("utf-8"),
        ]);
        args.extend(run_dir);
        let o = common::run_binary(&args, &[("SDSWEEP_ABORT_AFTER_CHUNK", &kill_after)]);
        assert!(
            !o.status.success(),
            "{tag}: the run was to stop after chunk {kill_after}"
        );
        assert!(!out.exists(), "{tag}: no output from a killed run");
        args.push("--resume");
        let o = common::run_binary(&args, &[]);
        assert!(
            o.status.success(),
            "{tag} resume: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        same(
            "resumed",
            format!("a kill after chunk {kill_after} and --resume"),
        );
        eprintln!(
            "  {tag}: 4 chunk sizes, 1/3/7 shards merged, killed after chunk {kill_after} and resumed: byte-identical"
        );
    }
    eprintln!("  {compared} bytes compared");
}

#[test]
fn the_4000_lane_sweep_that_once_changed_with_the_chunk_size_no_longer_does() {
    // The reproduction of issue 10: 38 of these 4000 summary rows differed
    // with --chunk-lanes 500 on lavapipe (f64), and --shard i/3 merged
    // differed too. Now all three are the same bytes, in f64 and f32.
    if context("the_4000_lane_sweep").is_none() {
        return;
    }
    for precision in ["f64", "f32"] {
        let dir = common::scratch("invariance-4000", precision);
        let sum = |name: &str| dir.join(format!("{name}.csv"));
        let run = |name: &str, extra: &[&str]| {
            let out = sum(name);
            let mut args = vec![
                "bifurcation",
                "--vary",
                "f",
                "--from",
                "0",
                "--to",
                "1.4",
                "--lanes",
                "4000",
                "--transient",
                "300",
                "--backend",
                "gpu",
                "--precision",
                precision,
                "--quiet",
                "--summary",
                out.to_str().expect("utf-8"),
            ];
            args.extend(extra);
            let o = common::run_binary(&args, &[]);
            assert!(
                o.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        };
        run("default", &[]);
        run("chunk500", &["--chunk-lanes", "500"]);
        for i in 0..3 {
            run(&format!("shard{i}"), &["--shard", &format!("{i}/3")]);
        }
        let merged = sum("merged");
        let shards: Vec<_> = (0..3).map(|i| sum(&format!("shard{i}"))).collect();
        let mut args = vec!["merge", "--out", merged.to_str().expect("utf-8")];
        args.extend(shards.iter().map(|s| s.to_str().expect("utf-8")));
        let o = common::run_binary(&args, &[]);
        assert!(
            o.status.success(),
            "merge: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let reference = std::fs::read(sum("default")).expect("default summary");
        assert_eq!(reference.iter().filter(|&&b| b == b'\n').count(), 4001);
        for name in ["chunk500", "merged"] {
            let got = std::fs::read(sum(name)).expect("summary");
            let differ = String::from_utf8_lossy(&reference)
                .lines()
                .zip(String::from_utf8_lossy(&got).lines())
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                differ, 0,
                "{precision}: {differ} summary rows differ in {name}"
            );
            assert!(got == reference, "{precision}: {name} differs");
        }
        eprintln!(
            "  {precision}: 4000 summary rows identical with --chunk-lanes 500 and 3 shards merged"
        );
    }
}

#[test]
fn every_adapter_runs_the_hard_sweep_uncut_and_independent_of_its_dispatches() {
    let Some(_) = context("every_adapter_uncut") else {
        return;
    };
    // lavapipe (Vulkan, subgroups) and llvmpipe (GL, no subgroups here):
    // both end loops silently after 65535 back-edges per invocation.
    let spec = hard_sweep(false);
    let n = spec.lanes();
    for ctx in GpuContext::all() {
        let ctx = Arc::new(ctx);
        let name = format!(
            "{} (subgroups: {})",
            ctx.describe(),
            ctx.supports_subgroups()
        );
        let base = GpuEngine::new(ctx.clone());
        let reference = base.run(&spec, 0..n, Precision::F32).expect("run");
        assert_eq!(base.retried_chunks(), 0, "{name}: a chunk was cut");
        let small = GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(7)
            .with_iterations_per_dispatch(3_000);
        assert_same(
            &format!("{name}: chunks of 7, 3000 loop passes per dispatch"),
            &reference,
            &small.run(&spec, 0..n, Precision::F32).expect("run"),
        );
        eprintln!("  {name}: uncut, independent of chunks and dispatches");
    }
}

#[test]
fn lanes_that_leave_the_domain_first_in_their_subgroup_do_not_hide_its_progress() {
    // Even lanes (f = 0.6 on the lost-contact base) lose contact after a
    // few periods, all in the same dispatch; odd lanes (f = 0.3) run on.
    // Every subgroup's first lane is even: the steps its subgroup has
    // left must still be reported (subgroupMax), or the host would stop
    // with the odd lanes unfinished.
    let mut spec = common::lost_contact_spec();
    let lanes = 64;
    spec.axes = vec![sdsweep::sweep::AxisValues {
        axis: sdsweep::sweep::Axis::Param(sdsweep::model::Param::F),
        values: (0..lanes)
            .map(|i| if i % 2 == 0 { 0.6 } else { 0.3 })
            .collect(),
    }];
    spec.schedule = Schedule::new(200, 0, 20);
    let cpu = CpuEngine.run(&spec, 0..lanes, Precision::F64).unwrap();
    let ok = |r: &LaneResult| r.status() == sdsweep::integrate::Status::Ok;
    assert!(
        cpu.iter()
            .step_by(2)
            .all(|r| !ok(r) && r.final_state.period > 0)
    );
    assert!(cpu.iter().skip(1).step_by(2).all(ok));
    let Some(ctx) = context("lanes_that_leave_the_domain_first") else {
        return;
    };
    for precision in precisions(&ctx, "lanes_that_leave_the_domain_first") {
        let got = GpuEngine::new(ctx.clone())
            .with_steps_per_dispatch(16)
            .run(&spec, 0..lanes, precision)
            .expect("every lane runs its schedule");
        let statuses: Vec<bool> = got.iter().map(ok).collect();
        let expected: Vec<bool> = cpu.iter().map(ok).collect();
        assert_eq!(statuses, expected, "{}", precision.name());
    }
}
