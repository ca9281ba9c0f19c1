//! The GPU engine's statistics count what happens: one chunk per chunk of
//! lanes, the sweep descriptor uploaded once per sweep whatever the
//! chunking and the engine calls, and exactly the bytes of state, samples, progress words and
//! density grid read back (none of the samples in a density-only run; in a
//! summary-only run a 64-byte record per lane and the samples of the lanes
//! the device left to the host).

mod common;

use sdsweep::classify::PeriodTolerance;
use sdsweep::gpu::{GpuContext, GpuEngine, RECORD_BYTES, STATE_REALS, STATE_WORDS};
use sdsweep::integrate::Status;
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::{EngineStats, LaneEngine, Precision, SweepSpec};
use std::sync::Arc;

const LANES: usize = 1000;
const SAMPLES: u32 = 8;

/// A context of its own, so that other tests' work does not count.
fn engine(test: &str) -> Option<GpuEngine> {
    common::context(test)?;
    Some(GpuEngine::new(Arc::new(GpuContext::new(None).unwrap())))
}

fn spec() -> SweepSpec {
    sdsweep::bench::workload(LANES, 64, 4, SAMPLES)
}

fn run(e: &GpuEngine, spec: &SweepSpec, grid: Option<&mut DensityGrid>) -> EngineStats {
    let before = e.stats();
    let lanes = match grid {
        Some(g) => e.run_density(spec, 0..LANES, Precision::F32, g, false),
        None => e.run(spec, 0..LANES, Precision::F32),
    }
    .unwrap();
    assert_eq!(lanes.len(), LANES);
    e.stats().since(&before)
}

/// Bytes of the forcing table the descriptor carries on `e` (GPUs read
/// the forcing from it; CPU adapters compute it): (cos, sin) at the 2N + 1
/// half steps of a period of `n` steps, in reals of `real` bytes.
fn table_bytes(e: &GpuEngine, n: u64, real: u64) -> u64 {
    if e.forcing_table() {
        (4 * n + 2) * real
    } else {
        0
    }
}

/// An engine on the binary's adapter (the tests' shared context).
fn shared_engine() -> GpuEngine {
    GpuEngine::new(common::context("shared_engine").expect("a GPU context"))
}

/// Bytes of one f32 lane's state read back, and of its samples.
fn lane_bytes() -> (u64, u64) {
    let state = (STATE_REALS * 4 + STATE_WORDS * 4) as u64;
    (state, u64::from(SAMPLES) * 4 * 4)
}

#[test]
fn chunks_uploads_and_readbacks_are_counted_exactly() {
    let Some(e) = engine("chunks_uploads_and_readbacks_are_counted_exactly") else {
        return;
    };
    let spec = spec();
    let whole = run(&e, &spec, None);
    let cut = run(&e.clone().with_max_chunk_lanes(300), &spec, None);
    assert_eq!((whole.calls, whole.chunks), (1, 1), "{whole:?}");
    assert_eq!((cut.calls, cut.chunks), (1, 4), "{cut:?}");
    // The descriptor goes up once per sweep, not per call or chunk: the
    // second call uploads only its lane words (4 bytes a lane: start mode
    // and density column) and its chunks' uniforms.
    let uniforms = sdsweep::gpu::UNIFORMS_SIZE as u64;
    let lane_words = (LANES * 4) as u64;
    assert_eq!(cut.bytes_uploaded, 4 * uniforms + lane_words, "{cut:?}");
    let descriptor = (11 + LANES) as u64 * 4 + table_bytes(&e, 64, 4);
    assert_eq!(
        whole.bytes_uploaded,
        uniforms + lane_words + descriptor,
        "{whole:?}"
    );
    // Another sweep's descriptor goes up again.
    let other = sdsweep::bench::workload(LANES + 1, 64, 4, SAMPLES);
    let before = e.stats();
    e.run(&other, 0..10, Precision::F32).unwrap();
    let s = e.stats().since(&before);
    assert!(s.bytes_uploaded >= descriptor, "{s:?}");
    let (state, samples) = lane_bytes();
    for s in [whole, cut] {
        // Every blocking wait but the chunks' readbacks reads a progress word.
        let progress = 4 * (s.blocking_waits - s.chunks);
        assert_eq!(
            s.bytes_read_back,
            LANES as u64 * (state + samples) + progress,
            "{s:?}"
        );
        assert!(
            s.dispatches >= 2 * s.chunks && s.submits >= 2 * s.chunks,
            "{s:?}"
        );
    }
}

#[test]
fn a_density_only_run_reads_back_no_samples() {
    let Some(e) = engine("a_density_only_run_reads_back_no_samples") else {
        return;
    };
    let spec = spec();
    let (nx, ny) = (40, 30);
    let mut grid = DensityGrid::new(nx, ny, (0.3, 0.5), (-2.0, 2.0));
    let s = run(&e, &spec, Some(&mut grid));
    let (state, _) = lane_bytes();
    let progress = 4 * (s.blocking_waits - s.chunks - 1);
    let density = (2 * nx * ny * 4) as u64;
    assert_eq!(
        s.bytes_read_back,
        LANES as u64 * state + progress + density,
        "{s:?}"
    );
    assert!(grid.counts.iter().any(|&c| c > 0));
}

#[test]
fn a_summary_only_run_reads_back_a_record_per_lane() {
    let Some(e) = engine("a_summary_only_run_reads_back_a_record_per_lane") else {
        return;
    };
    let spec = spec();
    let lanes = run_lanes(&e, &spec);
    let (_, lane_samples) = lane_bytes();
    let sample_bytes = |i: usize| lanes[i].samples.len() as u64 * lane_samples / u64::from(SAMPLES);
    let records = LANES as u64 * RECORD_BYTES as u64;
    for (relative, chunk) in [(2e-4, LANES), (2e-4, 300), (0.0, 300)] {
        let e = e.clone().with_max_chunk_lanes(chunk);
        let tol = PeriodTolerance {
            relative,
            p_max: SAMPLES / 2,
        };
        let before = e.stats();
        let got = e
            .run_summaries(&spec, 0..LANES, Precision::F32, &tol)
            .unwrap();
        let s = e.stats().since(&before);
        assert_eq!(got.len(), LANES);
        let host: Vec<usize> = (0..LANES).filter(|&i| got[i].host_classified).collect();
        let borderline: u64 = host.iter().map(|&i| sample_bytes(i)).sum();
        // Blocking waits: a record readback per chunk, a sample readback
        // per chunk with lanes left to the host, the rest progress words.
        let chunks_with_host = (0..LANES.div_ceil(chunk))
            .filter(|c| host.iter().any(|&i| i / chunk == *c))
            .count() as u64;
        let progress = 4 * (s.blocking_waits - s.chunks - chunks_with_host);
        eprintln!(
            "  relative {relative}, chunks of {chunk}: {} host-classified lanes, {} bytes read back",
            host.len(),
            s.bytes_read_back
        );
        assert_eq!(s.bytes_read_back, records + progress + borderline, "{s:?}");
        assert!(s.bytes_read_back <= 64 * LANES as u64 + progress + borderline);
        if relative == 0.0 {
            // eps = 0 is beyond any precision: every lane that can show a
            // period goes to the host.
            let ok = lanes.iter().filter(|l| l.status() == Status::Ok).count();
            assert_eq!(host.len(), ok);
        } else {
            assert!(host.len() < LANES / 100, "{} borderline lanes", host.len());
        }
    }
}

/// The lanes of `spec` from a normal run.
fn run_lanes(e: &GpuEngine, spec: &SweepSpec) -> Vec<sdsweep::integrate::LaneResult> {
    e.run(spec, 0..LANES, Precision::F32).unwrap()
}

#[test]
fn the_cpu_path_counts_nothing_and_readings_subtract() {
    let a = EngineStats {
        calls: 3,
        chunks: 5,
        dispatches: 9,
        submits: 7,
        blocking_waits: 4,
        bytes_uploaded: 100,
        bytes_read_back: 60,
    };
    let b = EngineStats {
        calls: 1,
        chunks: 1,
        ..EngineStats::default()
    };
    assert_eq!(a.plus(&b).since(&b), a);
    assert_eq!(sdsweep::sweep::CpuEngine.stats(), EngineStats::default());
}

#[test]
fn the_manifest_states_the_precision_rule_and_the_engine_statistics() {
    if common::context("the_manifest_states_the_precision_rule_and_the_engine_statistics").is_none()
    {
        return;
    }
    let dir = common::scratch("engine_stats", "manifest");
    let summary = dir.join("summary.csv");
    let out = common::run_binary(
        &[
            "bifurcation",
            "--vary",
            "f",
            "0.3:0.5:300",
            "--transient",
            "4",
            "--samples",
            "8",
            "--steps-per-period",
            "64",
            "--backend",
            "gpu",
            "--precision",
            "auto",
            "--quiet",
            "--chunk-lanes",
            "100",
            "--summary",
            summary.to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let m = sdsweep::output::manifest::Manifest::read(
        &sdsweep::output::manifest::Manifest::path_for(&summary),
    )
    .unwrap();
    // lavapipe is a CPU adapter with SHADER_F64: auto means f64 there.
    assert_eq!(m.precision, "f64");
    assert_eq!(
        m.precision_reason.as_deref(),
        Some("auto: f64 on a CPU adapter")
    );
    assert!(
        err.contains("; precision auto: f64 on a CPU adapter"),
        "{err}"
    );
    let s = m.engine_stats.expect("engine statistics");
    // Three chunks of 100 lanes, each its own engine call; one descriptor.
    assert_eq!((s.calls, s.chunks), (3, 3), "{s:?}");
    // Uploaded: the descriptor once, each chunk's uniforms (of the lanes
    // and of the classify pass: the summary-only sweep classifies on the
    // device), each lane's word.
    let descriptor = (11 + 300) * 8 + table_bytes(&shared_engine(), 64, 8);
    let per_chunk = sdsweep::gpu::UNIFORMS_SIZE as u64 + 48;
    let lanes = 300 * 4;
    assert_eq!(
        s.bytes_uploaded,
        descriptor + 3 * per_chunk + lanes,
        "{s:?}"
    );
    assert!(
        s.bytes_read_back > 0 && s.submits >= 6 && s.blocking_waits >= 6,
        "{s:?}"
    );
}

/// Runs `bifurcation` over `lanes` f values in [0.3, 0.5] on the GPU (f32,
/// 1 transient + `samples` sampled periods of 16 steps), with `outputs`
/// (flag, file name in a scratch directory); the manifest's statistics and
/// wall time.
fn cli_sweep(
    tag: &str,
    lanes: usize,
    samples: u32,
    outputs: &[(&str, &str)],
) -> (EngineStats, f64, std::path::PathBuf) {
    let dir = common::scratch("engine_stats", tag);
    let mut cli = common::binary::Cli::new("bifurcation")
        .flag("--vary", "f")
        .args(&[&format!("0.3:0.5:{lanes}")])
        .schedule(1, samples, 16)
        .args(&["--backend", "gpu", "--precision", "f32", "--quiet"]);
    // A value with an extension names a file in the scratch directory.
    let mut first = None;
    for (flag, value) in outputs {
        if value.contains('.') {
            let path = dir.join(value);
            first.get_or_insert_with(|| path.clone());
            cli = cli.path(flag, &path);
        } else {
            cli = cli.flag(flag, value);
        }
    }
    cli.run_ok();
    let first = first.expect("an output file");
    let m = sdsweep::output::manifest::Manifest::read(
        &sdsweep::output::manifest::Manifest::path_for(&first),
    )
    .unwrap();
    (
        m.engine_stats.expect("engine statistics"),
        m.wall_time_s,
        dir,
    )
}

/// Lanes of the million-lane sweeps.
const MILLION: usize = 1 << 20;

#[test]
fn a_million_lane_density_only_sweep_runs_in_at_most_4_chunks_with_one_descriptor() {
    if common::context("a_million_lane_density_only_sweep").is_none() {
        return;
    }
    let (s, wall, _) = cli_sweep(
        "density-1m",
        MILLION,
        4,
        &[("--density", "200x100"), ("--density-out", "d.npy")],
    );
    eprintln!("  1M-lane density-only sweep: {s:?}, {wall:.2} s");
    assert!(s.chunks <= 4, "{s:?}");
    // SPEC 7: at most 2 blocking host-device round trips per chunk per
    // second of work.
    let per = s.blocking_waits as f64 / (s.chunks as f64 * wall.max(1.0));
    assert!(
        per <= 2.0,
        "{per:.2} blocking waits per chunk per second: {s:?}"
    );
    // Uploaded: the descriptor (11 values, the f axis, the grid's x range)
    // once; per lane its word (start mode, density column); per chunk its
    // uniforms.
    let descriptor = (11 + MILLION as u64 + 2) * 4 + table_bytes(&shared_engine(), 16, 4);
    let per_lane = 4;
    let uniforms = sdsweep::gpu::UNIFORMS_SIZE as u64;
    assert_eq!(
        s.bytes_uploaded,
        descriptor + MILLION as u64 * per_lane + s.chunks * uniforms,
        "{s:?}"
    );
    // Read back: each lane's state, no sample, the grid once per call.
    let state = (STATE_REALS * 4 + STATE_WORDS * 4) as u64;
    let grid = 2 * 200 * 100 * 4;
    let progress = 4 * (s.blocking_waits - s.chunks - s.calls);
    assert_eq!(
        s.bytes_read_back,
        MILLION as u64 * state + s.calls * grid + progress,
        "{s:?}"
    );
}

#[test]
fn a_million_lane_summary_only_sweep_reads_back_at_most_64_bytes_per_lane() {
    if common::context("a_million_lane_summary_only_sweep").is_none() {
        return;
    }
    let (s, _, dir) = cli_sweep("summary-1m", MILLION, 8, &[("--summary", "s.csv")]);
    eprintln!("  1M-lane summary-only sweep: {s:?}");
    let rows = std::fs::read_to_string(dir.join("s.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, MILLION + 1);
    // A 64-byte record per lane, the samples of none (every lane is clear
    // of the tolerance here), and a progress word per other blocking wait.
    let progress = 4 * (s.blocking_waits - s.chunks);
    assert!(s.bytes_read_back - progress <= 64 * MILLION as u64, "{s:?}");
    assert!(
        s.bytes_read_back <= 64 * MILLION as u64 + MILLION as u64 / 1000,
        "{s:?}"
    );
    assert!(s.chunks <= 8, "{s:?}");
}

#[test]
fn summary_only_rows_are_the_rows_classified_from_the_samples() {
    if common::context("summary_only_rows_are_the_rows_classified_from_the_samples").is_none() {
        return;
    }
    // The 4000-lane f sweep: device summaries alone, and the host's from
    // the samples it reads back to write them, give the same bytes.
    let (alone, _, a) = cli_sweep("summary-alone", 4000, 64, &[("--summary", "s.csv")]);
    let (with, _, b) = cli_sweep(
        "summary-with",
        4000,
        64,
        &[("--summary", "s.csv"), ("--out", "samples.csv")],
    );
    let read = |d: &std::path::Path| std::fs::read(d.join("s.csv")).unwrap();
    assert_eq!(
        read(&a),
        read(&b),
        "summary-only rows differ from the host's"
    );
    // The summary-only run read back records, not samples.
    assert!(
        alone.bytes_read_back * 4 < with.bytes_read_back,
        "{alone:?} vs {with:?}"
    );
}

#[test]
fn timed_dispatches_take_more_steps_and_change_no_lane() {
    let Some(e) = engine("timed_dispatches_take_more_steps_and_change_no_lane") else {
        return;
    };
    // 2^16 lanes: the first dispatch of a chunk takes 2^25 / 2^16 = 512 of
    // the 2560 steps. Timed to last 20 ms (the default), later ones keep
    // 512 here (a software adapter's dispatch is longer already); timed to
    // last 1000 s, they take all that is left, within the loop-pass cap.
    let lanes = 1 << 16;
    let spec = sdsweep::bench::workload(lanes, 64, 8, 32);
    let run = |e: &GpuEngine| {
        let before = e.stats();
        let r = e.run(&spec, 0..lanes, Precision::F32).unwrap();
        (r, e.stats().since(&before))
    };
    // (The descriptor goes up here, so that neither run below counts it.)
    e.run(&spec, 0..1, Precision::F32).unwrap();
    let (base, s0) = run(&e);
    let (grown, s1) = run(&e.clone().with_dispatch_seconds(1000.0));
    eprintln!("  default: {s0:?}\n  timed to 1000 s: {s1:?}");
    assert!(s0.dispatches >= 5, "{s0:?}");
    assert!(s1.dispatches < s0.dispatches, "{s1:?} vs {s0:?}");
    // The uniforms go up once more per chunk whose dispatches grew.
    let uniforms = sdsweep::gpu::UNIFORMS_SIZE as u64;
    assert_eq!(
        s1.bytes_uploaded,
        s0.bytes_uploaded + s1.chunks * uniforms,
        "{s1:?}"
    );
    assert!(base == grown, "longer dispatches changed a lane");
}
