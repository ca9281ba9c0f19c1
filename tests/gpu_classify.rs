//! Device summaries (`GpuEngine::run_summaries`, shaders/classify.wgsl)
//! equal the host's classification of the same lanes
//! (`LaneResult::summary` on the normal run's results), lane by lane and
//! bit for bit: period, status, stick and above-belt fractions, stick
//! episodes. Lanes the device leaves to the host (borderline) are counted
//! and printed; a tolerance put on a lane's own largest repeat distance
//! forces them.

use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::gpu::{GpuContext, GpuEngine, SummaryLane};
use sdsweep::integrate::{LaneResult, Schedule, Status};
use sdsweep::sweep::{LaneEngine, Precision, SweepSpec};
use std::sync::Arc;

mod common;
use common::{FIG12_PERIODIC, context, fig12_sweep, grid, lost_contact_spec, precisions};

/// The tolerance the CLI gives `precision`, p_max capped at samples / 2.
fn tolerance(precision: Precision, samples: u32) -> PeriodTolerance {
    let mut tol = PeriodTolerance::for_precision(precision == Precision::F32);
    tol.p_max = tol.p_max.min(samples / 2);
    tol
}

/// Every field of a summary as bits (0.0 and -0.0 differ, NaN equals NaN).
fn bits(s: &LaneSummary) -> [u64; 5] {
    [
        u64::from(s.period),
        s.stick_fraction.to_bits(),
        s.above_fraction.to_bits(),
        s.stick_episodes.to_bits(),
        s.status as u64,
    ]
}

/// Asserts the device summaries equal the host's summaries of `lanes`
/// (the normal run's results) lane by lane; returns the borderline count.
fn assert_equal(
    what: &str,
    lanes: &[LaneResult],
    device: &[SummaryLane],
    sampled: u32,
    tol: &PeriodTolerance,
) -> usize {
    assert_eq!(lanes.len(), device.len(), "{what}: lane count");
    for (i, (r, d)) in lanes.iter().zip(device).enumerate() {
        let host = r.summary(sampled, tol);
        assert!(
            bits(&host) == bits(&d.summary),
            "{what}: lane {i}: host {host:?}, device {:?} (host classified: {})",
            d.summary,
            d.host_classified
        );
    }
    device.iter().filter(|d| d.host_classified).count()
}

/// Runs `spec` both ways on `engine` and compares; returns the host
/// summaries and the borderline count.
fn compare(
    what: &str,
    engine: &GpuEngine,
    spec: &SweepSpec,
    precision: Precision,
    tol: &PeriodTolerance,
) -> (Vec<LaneSummary>, usize) {
    let n = spec.lanes();
    let lanes = engine.run(spec, 0..n, precision).expect("normal run");
    let device = engine
        .run_summaries(spec, 0..n, precision, tol)
        .expect("summary run");
    let what = format!("{what} ({})", precision.name());
    let borderline = assert_equal(&what, &lanes, &device, spec.schedule.samples, tol);
    eprintln!("  {what}: {n} lanes equal, {borderline} borderline");
    let host = lanes
        .iter()
        .map(|r| r.summary(spec.schedule.samples, tol))
        .collect();
    (host, borderline)
}

#[test]
fn the_4000_lane_f_sweep_classifies_on_the_device_as_on_the_host() {
    // The sweep of tests/invariance.rs's issue-10 repro: `bifurcation
    // --vary f --from 0 --to 1.4 --lanes 4000 --transient 300` (500 steps
    // per period, 100 samples), stick-slip, pure slip, chaos, doublings.
    let Some(ctx) = context("the_4000_lane_f_sweep") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = fig12_sweep(&grid(0.0, 1.4, 4000, true), Schedule::new(500, 300, 100));
    for precision in precisions(&ctx, "the_4000_lane_f_sweep") {
        let tol = tolerance(precision, 100);
        let (host, _) = compare("4000-lane f sweep", &engine, &spec, precision, &tol);
        let periodic = host.iter().filter(|s| s.period > 0).count();
        let chaotic = host.iter().filter(|s| s.period == 0).count();
        assert!(
            periodic > 1000 && chaotic > 100,
            "{periodic} periodic, {chaotic} period-0 lanes: the sweep shows both"
        );
    }
}

#[test]
fn fig12_cases_classify_on_the_device_as_on_the_host() {
    let Some(ctx) = context("fig12_cases") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let fs = [0.06, 0.35, 0.372, 0.42, 0.7, 1.3];
    let spec = fig12_sweep(&fs, Schedule::new(500, 400, 200));
    for precision in precisions(&ctx, "fig12_cases") {
        let tol = tolerance(precision, 200);
        let (host, borderline) = compare("Fig. 12 cases", &engine, &spec, precision, &tol);
        // Settled orbits repeat far inside eps and chaos leaves it far
        // behind: the device decides every one of these lanes.
        assert_eq!(borderline, 0, "{}", precision.name());
        for &(f, p) in &FIG12_PERIODIC {
            let lane = fs.iter().position(|&g| g == f).expect("a periodic case");
            assert_eq!(host[lane].period, p, "f = {f} ({})", precision.name());
        }
        for f in [0.42, 0.7] {
            let lane = fs.iter().position(|&g| g == f).expect("a chaotic case");
            assert_eq!(host[lane].period, 0, "f = {f} ({})", precision.name());
        }
    }
}

#[test]
fn a_lane_that_leaves_the_domain_keeps_its_status_and_shares() {
    let Some(ctx) = context("lost_contact_summaries") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = lost_contact_spec();
    for precision in precisions(&ctx, "lost_contact_summaries") {
        let tol = tolerance(precision, spec.schedule.samples);
        let (host, _) = compare("lost contact", &engine, &spec, precision, &tol);
        let lost = host
            .iter()
            .filter(|s| s.status == Status::LostContact)
            .count();
        assert!(lost >= 2, "{lost} lanes lost contact: {host:?}");
        assert!(host.iter().any(|s| s.status == Status::Ok));
    }
}

#[test]
fn p_max_edges_and_too_few_samples_give_the_hosts_periods() {
    let Some(ctx) = context("p_max_edges") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    // Period 1, 2 and 4 orbits and chaos, with 1 to 9 samples: fewer than
    // 2p samples cannot show p; p_max from 0 (nothing searched) to past
    // samples / 2.
    let fs = [0.06, 0.35, 0.372, 0.7];
    for precision in precisions(&ctx, "p_max_edges") {
        for samples in [1, 2, 3, 4, 7, 8, 9] {
            let spec = fig12_sweep(&fs, Schedule::new(200, 300, samples));
            let lanes = engine
                .run(&spec, 0..fs.len(), precision)
                .expect("normal run");
            for p_max in [0, 1, 2, 3, 4, 64] {
                let tol = PeriodTolerance {
                    p_max,
                    ..PeriodTolerance::for_precision(precision == Precision::F32)
                };
                let device = engine
                    .run_summaries(&spec, 0..fs.len(), precision, &tol)
                    .expect("summary run");
                let what = format!("{} samples, p_max {p_max} ({})", samples, precision.name());
                assert_equal(&what, &lanes, &device, samples, &tol);
            }
        }
        // The one case that shows each edge: period 4 needs 8 samples.
        let spec = fig12_sweep(&[0.372], Schedule::new(200, 300, 7));
        let d = engine
            .run_summaries(&spec, 0..1, precision, &tolerance(precision, 7))
            .expect("summary run");
        assert_eq!(d[0].summary.period, 0, "7 samples cannot show period 4");
    }
}

#[test]
fn a_tolerance_on_a_lanes_own_repeat_distance_is_left_to_the_host() {
    // eps set to the largest distance between a period-2 orbit's repeating
    // samples: the decisive comparison sits on eps itself, the device must
    // not decide it, and the host's answer comes back.
    let Some(ctx) = context("borderline_lanes") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = fig12_sweep(&[0.35, 0.06], Schedule::new(500, 60, 40));
    for precision in precisions(&ctx, "borderline_lanes") {
        let lanes = engine.run(&spec, 0..2, precision).expect("normal run");
        let s = &lanes[0].samples;
        let scale = s
            .iter()
            .fold(1.0f64, |m, s| m.max(s.x.abs()).max(s.y.abs()));
        let d = (0..s.len() - 2)
            .map(|i| (s[i].x - s[i + 2].x).abs().max((s[i].y - s[i + 2].y).abs()))
            .fold(0.0f64, f64::max);
        assert!(d > 0.0, "the transient is short enough to leave a distance");
        for relative in [
            d / scale,
            (d / scale) * (1.0 + 1e-15),
            (d / scale) * (1.0 - 1e-15),
        ] {
            let tol = PeriodTolerance { relative, p_max: 8 };
            let device = engine
                .run_summaries(&spec, 0..2, precision, &tol)
                .expect("summary run");
            let what = format!("relative = {relative:e} ({})", precision.name());
            assert_equal(&what, &lanes, &device, 40, &tol);
            assert!(device[0].host_classified, "{what}: decided on the device");
            eprintln!(
                "  {what}: period {} from the host",
                device[0].summary.period
            );
        }
        // relative = 0: eps 0, which no precision resolves: every lane with
        // samples to compare goes to the host, and comes back the same.
        let tol = PeriodTolerance {
            relative: 0.0,
            p_max: 8,
        };
        let device = engine
            .run_summaries(&spec, 0..2, precision, &tol)
            .expect("summary run");
        assert_eq!(assert_equal("relative = 0", &lanes, &device, 40, &tol), 2);
    }
}

/// Largest |dx| and |dy| between samples `p` apart.
fn repeat_distances(r: &LaneResult, p: usize) -> (f64, f64) {
    let s = &r.samples;
    (0..s.len().saturating_sub(p)).fold((0.0f64, 0.0f64), |(dx, dy), i| {
        (
            dx.max((s[i].x - s[i + p].x).abs()),
            dy.max((s[i].y - s[i + p].y).abs()),
        )
    })
}

#[test]
fn a_velocity_that_does_not_repeat_rejects_a_period_whose_positions_do() {
    // Lanes still converging (a short transient) whose x' moves more than
    // x between samples p apart (a few percent more on lavapipe; x not at
    // all on one stick-slip lane); eps between the two distances: the
    // period test must look at x' too.
    let Some(ctx) = context("velocity_decides") else {
        return;
    };
    let engine = GpuEngine::new(ctx.clone());
    let spec = fig12_sweep(&grid(0.05, 1.35, 40, true), Schedule::new(200, 20, 24));
    for precision in precisions(&ctx, "velocity_decides") {
        let lanes = engine.run(&spec, 0..40, precision).expect("normal run");
        let mut found = 0;
        for (lane, r) in lanes.iter().enumerate() {
            let scale = r
                .samples
                .iter()
                .fold(1.0f64, |m, s| m.max(s.x.abs()).max(s.y.abs()));
            let Some((p, dx, dy)) = (1..=4)
                .map(|p| {
                    let (dx, dy) = repeat_distances(r, p);
                    (p, dx, dy)
                })
                .find(|&(_, dx, dy)| dy > 1.02 * dx)
            else {
                continue;
            };
            // eps 1% from either distance, 40 times the device's margin.
            let tol = PeriodTolerance {
                relative: (dx + dy) / 2.0 / scale,
                p_max: p as u32,
            };
            let device = engine
                .run_summaries(&spec, lane..lane + 1, precision, &tol)
                .expect("summary run");
            let what = format!("lane {lane}, p = {p}, dx {dx:e}, dy {dy:e}");
            assert_equal(&what, std::slice::from_ref(r), &device, 24, &tol);
            assert!(!device[0].host_classified, "{what}: left to the host");
            found += 1;
            if found == 3 {
                break;
            }
        }
        eprintln!("  {}: {found} lanes decided by x'", precision.name());
        assert!(found > 0, "no lane whose x' moves more than its x");
    }
}

#[test]
fn chunks_dispatch_caps_and_cut_passes_do_not_change_the_summaries() {
    let Some(ctx) = context("summary_partitions") else {
        return;
    };
    let spec = fig12_sweep(&grid(0.0, 1.4, 300, true), Schedule::new(100, 40, 60));
    let n = spec.lanes();
    for precision in precisions(&ctx, "summary_partitions") {
        let tol = tolerance(precision, 60);
        // A lane needs at most 1,397 classify passes (60 samples, p <= 30).
        assert_eq!(sdsweep::gpu::worst_passes(60, tol.p_max), 1397);
        let whole = GpuEngine::new(ctx.clone())
            .run_summaries(&spec, 0..n, precision, &tol)
            .expect("summary run");
        let lanes = GpuEngine::new(ctx.clone())
            .run(&spec, 0..n, precision)
            .expect("normal run");
        assert_equal("whole", &lanes, &whole, 60, &tol);
        // Chunks of 37 lanes, a sub-range, 1500 lane-kernel passes and 7
        // classify passes per dispatch: every lane resumes its
        // classification over dozens of dispatches.
        let small = GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(37)
            .with_iterations_per_dispatch(1500)
            .with_classify_passes_per_dispatch(7);
        let got = small
            .run_summaries(&spec, 0..n, precision, &tol)
            .expect("summary run");
        assert_eq!(got, whole, "chunks of 37, 7 classify passes per dispatch");
        let part = small
            .run_summaries(&spec, 100..250, precision, &tol)
            .expect("summary run");
        assert_eq!(part, whole[100..250], "lanes 100..250");

        // Lane-kernel passes cut after 8,000 loop passes (a lane's 10,000
        // steps take about 12,000): the first chunk is cut until the runner
        // halves its passes per dispatch three times; recomputed, same lanes.
        let cut = GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(64)
            .with_test_cut_at(8_000);
        let got = cut
            .run_summaries(&spec, 0..n, precision, &tol)
            .expect("recomputed run");
        assert!(cut.retried_chunks() >= 1, "the cut was not seen");
        assert_eq!(got, whole, "cut at 8000 passes");
        let err = GpuEngine::new(ctx.clone())
            .with_test_cut_at(300)
            .run_summaries(&spec, 0..n, precision, &tol)
            .expect_err("a run whose every pass is cut must fail");
        assert!(err.to_string().contains("ended early"), "{err}");
    }
}

#[test]
fn lanes_whose_classify_dispatches_run_out_are_left_to_the_host() {
    // 1,100 samples: the scan alone takes 1,101 passes, more than the
    // 1,024 dispatches of one pass each give; with two passes a dispatch the
    // chaotic lanes (rejected after a few pairs a period) finish on the
    // device and the periodic ones (1,100 more passes) do not.
    let Some(ctx) = context("unfinished_lanes") else {
        return;
    };
    let spec = fig12_sweep(&[0.06, 0.35, 0.42, 0.7], Schedule::new(100, 50, 1100));
    for precision in precisions(&ctx, "unfinished_lanes") {
        let tol = PeriodTolerance {
            p_max: 8,
            ..tolerance(precision, 1100)
        };
        let lanes = GpuEngine::new(ctx.clone())
            .run(&spec, 0..4, precision)
            .expect("normal run");
        let mut left = Vec::new();
        for passes in [1, 2] {
            let got = GpuEngine::new(ctx.clone())
                .with_classify_passes_per_dispatch(passes)
                .run_summaries(&spec, 0..4, precision, &tol)
                .expect("summary run");
            let what = format!("{passes} passes per dispatch ({})", precision.name());
            left.push(assert_equal(&what, &lanes, &got, 1100, &tol));
        }
        eprintln!(
            "  {}: lanes left to the host with 1, 2 passes per dispatch: {left:?}",
            precision.name()
        );
        assert_eq!(left[0], 4, "one pass per dispatch finishes no lane");
        assert!(left[1] < 4, "two passes per dispatch finish some lane");
    }
}

#[test]
fn lyapunov_lanes_are_refused_and_f64_needs_the_adapter() {
    let Some(ctx) = context("summary_refusals") else {
        return;
    };
    let mut spec = fig12_sweep(&[0.35], Schedule::new(100, 10, 10));
    spec.lyapunov = true;
    let engine = GpuEngine::new(ctx.clone());
    let tol = PeriodTolerance::default();
    let err = engine
        .run_summaries(&spec, 0..1, Precision::F32, &tol)
        .expect_err("Lyapunov lanes need their samples");
    assert!(err.to_string().contains("Lyapunov"), "{err}");
    spec.lyapunov = false;
    assert!(
        engine
            .run_summaries(&spec, 0..0, Precision::F32, &tol)
            .expect("an empty range")
            .is_empty()
    );
    if !ctx.supports_f64() {
        assert!(
            engine
                .run_summaries(&spec, 0..1, Precision::F64, &tol)
                .is_err()
        );
    }
}

#[test]
fn every_adapter_classifies_as_the_host() {
    // lavapipe (Vulkan, subgroups) and llvmpipe (GL, no subgroups here).
    let Some(_) = context("every_adapter_classifies") else {
        return;
    };
    let spec = fig12_sweep(&grid(0.0, 1.4, 200, true), Schedule::new(100, 60, 40));
    for ctx in GpuContext::all() {
        let ctx = Arc::new(ctx);
        let engine = GpuEngine::new(ctx.clone());
        let tol = tolerance(Precision::F32, 40);
        compare(&ctx.describe(), &engine, &spec, Precision::F32, &tol);
    }
}
