//! The CPU reference integrator on the benchmark workload (README, "Performance") (Fig. 12
//! parameters, f evenly in [0.3, 0.5], 500 steps per period, events on), one
//! thread. Throughput is in lane-steps (aligned RK4 steps).
//!
//! `cargo bench --bench reference`; SDSWEEP_BENCH_QUICK=1 runs a small
//! sample for CI.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sdsweep::integrate::{LaneOptions, LaneState, run_lanes};
use sdsweep::model::Params;

fn reference(c: &mut Criterion) {
    let quick = std::env::var_os("SDSWEEP_BENCH_QUICK").is_some();
    let (lanes, periods) = if quick { (16, 4) } else { (64, 20) };
    // The same workload as `sdsweep bench`.
    let spec = sdsweep::bench::workload(lanes, 500, periods / 2, periods / 2);
    let sched = spec.schedule;
    let starts: Vec<(Params, LaneState)> = (0..lanes)
        .map(|lane| {
            let (p, x0, y0) = spec.lane(lane);
            (p, LaneState::start(&p, x0, y0))
        })
        .collect();
    let mut g = c.benchmark_group("reference_f64_one_thread");
    g.throughput(Throughput::Elements(lanes as u64 * sched.total_steps()));
    g.sample_size(10);
    g.bench_function("fig12_f_0.3_to_0.5_events_on", |b| {
        b.iter(|| run_lanes(&starts, &sched, LaneOptions::default()))
    });
    g.finish();
}

criterion_group!(benches, reference);
criterion_main!(benches);
