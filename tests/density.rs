//! The density grid (`bifurcation --density WxH`): the GPU counts samples on
//! the device (a bin pass after each chunk) and, for a density-only sweep,
//! reads back no sample; checked against the host's binning of the same
//! lanes, across chunks, and for lanes that leave the model's domain.

use sdsweep::gpu::GpuEngine;
use sdsweep::integrate::{LaneResult, Schedule, Status};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::density::DensityGrid;
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec};

mod common;
use common::{FIG12_START, context, grid, lost_contact_spec, precisions};

/// The Fig. 12 f sweep over [0, 1.4]: periodic windows, stick-slip chaos.
fn f_sweep(lanes: usize) -> SweepSpec {
    SweepSpec::one_param(
        Params::fig12(0.0),
        FIG12_START,
        Param::F,
        grid(0.0, 1.4, lanes, true),
        Schedule::new(100, 100, 40),
    )
}

fn empty_grid(spec: &SweepSpec, nx: usize, ny: usize) -> DensityGrid {
    let v = &spec.axes[0].values;
    DensityGrid::new(nx, ny, (v[0], v[v.len() - 1]), (-3.0, 3.0))
}

/// The host's binning of `results` (lanes `0..`) of `spec`.
fn host_grid(spec: &SweepSpec, results: &[LaneResult], nx: usize, ny: usize) -> DensityGrid {
    let mut g = empty_grid(spec, nx, ny);
    for (lane, r) in results.iter().enumerate() {
        g.add_lane(spec.lane_coords(lane)[0], r);
    }
    g
}

/// Cells where two grids differ, and by how many samples in all.
fn differences(a: &DensityGrid, b: &DensityGrid) -> (usize, u64) {
    let cells = a
        .counts
        .iter()
        .zip(&b.counts)
        .filter(|(x, y)| x != y)
        .count()
        + a.stuck.iter().zip(&b.stuck).filter(|(x, y)| x != y).count();
    let samples = a
        .counts
        .iter()
        .zip(&b.counts)
        .map(|(&x, &y)| u64::from(x.abs_diff(y)))
        .sum();
    (cells, samples)
}

#[test]
fn gpu_density_grid_is_the_host_binning_of_the_same_lanes() {
    let Some(ctx) = context("gpu_density_grid_is_the_host_binning") else {
        return;
    };
    let spec = f_sweep(400);
    let (nx, ny) = (80, 60);
    for precision in precisions(&ctx, "gpu_density_grid_is_the_host_binning") {
        let engine = GpuEngine::new(ctx.clone());
        let mut device = empty_grid(&spec, nx, ny);
        let results = engine
            .run_density(&spec, 0..spec.lanes(), precision, &mut device, true)
            .expect("gpu density run");
        let host = host_grid(&spec, &results, nx, ny);
        let samples: u64 = results
            .iter()
            .filter(|r| r.status() == Status::Ok)
            .map(|r| r.samples.len() as u64)
            .sum();
        assert_eq!(samples, 400 * 40, "every lane samples 40 periods");
        assert!(
            device.total() > samples * 9 / 10,
            "x range holds the orbits: {} of {samples}",
            device.total()
        );
        assert!(device.stuck.iter().any(|&c| c > 0), "stuck samples counted");
        let (cells, moved) = differences(&device, &host);
        eprintln!(
            "{}: {} samples binned on the device, host binning differs in {cells} cells ({moved} samples)",
            precision.name(),
            device.total()
        );
        match precision {
            // the device applies the host's rule in f64: the same grid
            Precision::F64 => assert_eq!(device, host),
            // in f32 a sample within an f32 rounding of a bin edge may fall
            // on the other side of it
            Precision::F32 => {
                assert_eq!(device.total(), host.total());
                assert!(moved <= samples / 1000, "{moved} samples in other bins");
            }
        }
        // A density-only run reads back no sample and fills the same grid.
        let mut only = empty_grid(&spec, nx, ny);
        let bare = engine
            .run_density(&spec, 0..spec.lanes(), precision, &mut only, false)
            .expect("density-only run");
        assert!(bare.iter().all(|r| r.samples.is_empty()));
        assert_eq!(only, device);
        for (a, b) in bare.iter().zip(&results) {
            assert_eq!(a.final_state, b.final_state);
        }
        // Many chunks (7 lanes each, two buffer sets in turn) add up to the
        // one-chunk grid, and a sub-range bins only its own lanes.
        let mut chunked = empty_grid(&spec, nx, ny);
        GpuEngine::new(ctx.clone())
            .with_max_chunk_lanes(7)
            .run_density(&spec, 0..spec.lanes(), precision, &mut chunked, false)
            .expect("chunked density run");
        assert_eq!(chunked, device);
        let mut part = empty_grid(&spec, nx, ny);
        engine
            .run_density(&spec, 100..300, precision, &mut part, false)
            .expect("partial run");
        let mut host_part = empty_grid(&spec, nx, ny);
        for (lane, r) in (100..300).zip(&results[100..300]) {
            host_part.add_lane(spec.lane_coords(lane)[0], r);
        }
        if precision == Precision::F64 {
            assert_eq!(part, host_part);
        } else {
            assert_eq!(part.total(), host_part.total());
        }
    }
}

#[test]
fn lanes_that_lose_contact_add_no_sample_to_the_grid() {
    let spec = lost_contact_spec();
    let mut cpu_grid = DensityGrid::new(4, 50, (0.5, 6.0), (-10.0, 10.0));
    let cpu = CpuEngine
        .run_density(&spec, 0..4, Precision::F64, &mut cpu_grid, true)
        .expect("cpu run");
    let ok: Vec<bool> = cpu.iter().map(|r| r.status() == Status::Ok).collect();
    assert!(ok.contains(&true) && ok.contains(&false), "{ok:?}");
    let ok_samples: u64 = cpu
        .iter()
        .filter(|r| r.status() == Status::Ok)
        .map(|r| r.samples.len() as u64)
        .sum();
    assert_eq!(cpu_grid.total(), ok_samples);
    let Some(ctx) = context("lanes_that_lose_contact_add_no_sample_to_the_grid") else {
        return;
    };
    for precision in precisions(&ctx, "lanes_that_lose_contact_add_no_sample_to_the_grid") {
        let mut g = DensityGrid::new(4, 50, (0.5, 6.0), (-10.0, 10.0));
        let gpu = GpuEngine::new(ctx.clone())
            .run_density(&spec, 0..4, precision, &mut g, false)
            .expect("gpu run");
        let gpu_ok: Vec<bool> = gpu.iter().map(|r| r.status() == Status::Ok).collect();
        assert_eq!(gpu_ok, ok, "{}", precision.name());
        assert_eq!(g.total(), ok_samples, "{}", precision.name());
        for (column, &lane_ok) in ok.iter().enumerate() {
            let in_column: u32 = (0..50).map(|row| g.counts[row * 4 + column]).sum();
            assert_eq!(in_column > 0, lane_ok, "lane {column}");
        }
    }
}

#[test]
fn gpu_density_grid_is_the_cpu_reference_grid_on_periodic_lanes() {
    let Some(ctx) = context("gpu_density_grid_is_the_cpu_reference_grid") else {
        return;
    };
    // Robustly periodic windows of the Fig. 12 sweep: stick-slip period-1
    // (f in [0.03, 0.09]) and pure-slip period-1 (f in [1.25, 1.4]).
    let mut fs = grid(0.03, 0.09, 100, true);
    fs.extend(grid(1.25, 1.4, 100, true));
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        FIG12_START,
        Param::F,
        fs,
        Schedule::new(200, 200, 50),
    );
    let (nx, ny) = (100, 80);
    let mut reference = empty_grid(&spec, nx, ny);
    CpuEngine
        .run_density(
            &spec,
            0..spec.lanes(),
            Precision::F64,
            &mut reference,
            false,
        )
        .expect("cpu density run");
    assert_eq!(reference.total(), 200 * 50, "every sample inside the grid");
    for precision in precisions(&ctx, "gpu_density_grid_is_the_cpu_reference_grid") {
        let mut device = empty_grid(&spec, nx, ny);
        GpuEngine::new(ctx.clone())
            .run_density(&spec, 0..spec.lanes(), precision, &mut device, false)
            .expect("gpu density run");
        let (cells, samples) = differences(&device, &reference);
        eprintln!(
            "  {}: {cells} cells, {samples} samples differ from the CPU reference grid",
            precision.name()
        );
        // f64 orbits lie within 1e-12 of the reference: the same bins; f32
        // ones within 4e-5: a sample on a bin edge may move (at most 1%).
        match precision {
            Precision::F64 => assert_eq!((cells, samples), (0, 0)),
            Precision::F32 => assert!(samples * 100 <= reference.total(), "{samples}"),
        }
    }
}

/// An f sweep on the lost-contact base (alpha 0.5, g1 0.3), sampled from
/// the first period: lanes that stay in contact, lanes that lose it at
/// once, and lanes (f about 0.6 to 1.2) that lose it after 1 to 18 sampled
/// periods, whose samples a streamed grid counted as they were taken.
fn late_loss_spec(lanes: usize) -> SweepSpec {
    let mut spec = lost_contact_spec();
    spec.axes = vec![sdsweep::sweep::AxisValues {
        axis: sdsweep::sweep::Axis::Param(Param::F),
        values: grid(0.0, 1.5, lanes, true),
    }];
    spec.schedule = Schedule::new(200, 0, 20);
    spec
}

#[test]
fn a_streamed_grid_takes_away_the_lanes_that_leave_the_domain_after_sampling() {
    let spec = late_loss_spec(90);
    let n = spec.lanes();
    let (nx, ny) = (30, 40);
    let empty = || DensityGrid::new(nx, ny, (0.0, 1.5), (-4.0, 4.0));
    let mut cpu_grid = empty();
    let cpu = CpuEngine
        .run_density(&spec, 0..n, Precision::F64, &mut cpu_grid, true)
        .expect("cpu run");
    let late = cpu
        .iter()
        .filter(|r| r.status() != Status::Ok && r.final_state.period > 0)
        .count();
    let ok = cpu.iter().filter(|r| r.status() == Status::Ok).count();
    assert!(late >= 10 && ok >= 10, "{late} late losses, {ok} ok lanes");
    assert!(cpu_grid.total() > 0);
    let Some(ctx) = context("a_streamed_grid_takes_away_late_losses") else {
        return;
    };
    for precision in precisions(&ctx, "a_streamed_grid_takes_away_late_losses") {
        // The stored samples' grid: the bin pass counts the ok lanes only.
        let mut stored = empty();
        let lanes = GpuEngine::new(ctx.clone())
            .run_density(&spec, 0..n, precision, &mut stored, true)
            .expect("stored-samples density run");
        if precision == Precision::F64 {
            assert_eq!(stored, cpu_grid, "f64 device grid is the reference grid");
        }
        let late_gpu: Vec<usize> = (0..n)
            .filter(|&i| lanes[i].status() != Status::Ok && lanes[i].final_state.period > 0)
            .collect();
        // Streamed, whole and in chunks of 7 lanes (the late losses span
        // chunks), and a sub-range: the late losses are taken away again.
        // (A context of its own, so that other tests' calls do not count.)
        let own = std::sync::Arc::new(sdsweep::gpu::GpuContext::new(None).expect("context"));
        for chunk in [n, 7] {
            let engine = GpuEngine::new(own.clone()).with_max_chunk_lanes(chunk);
            let mut streamed = empty();
            let before = engine.stats();
            let bare = engine
                .run_density(&spec, 0..n, precision, &mut streamed, false)
                .expect("streamed density run");
            let s = engine.stats().since(&before);
            assert!(bare.iter().all(|r| r.samples.is_empty()));
            assert_eq!(
                streamed,
                stored,
                "{} chunks of {chunk}: streamed grid ({} samples) is not the stored one ({})",
                precision.name(),
                streamed.total(),
                stored.total()
            );
            // One streamed call, one more for the late losses (close enough
            // to be one range).
            assert_eq!(s.calls, 2, "{s:?}");
        }
        let mut part = empty();
        GpuEngine::new(ctx.clone())
            .run_density(&spec, 10..70, precision, &mut part, false)
            .expect("partial streamed run");
        let mut host_part = empty();
        for (lane, r) in lanes.iter().enumerate().take(70).skip(10) {
            host_part.add_lane(spec.lane_coords(lane)[0], r);
        }
        assert_eq!(part.total(), host_part.total(), "{}", precision.name());
        assert!(late_gpu.iter().any(|i| (10..70).contains(i)));
    }
}
