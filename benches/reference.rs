//! The CPU reference integrator on the SPEC section 7 workload (Fig. 12
//! parameters, f evenly in [0.3, 0.5], 500 steps per period, events on), one
//! thread. Throughput is in lane-steps (aligned RK4 steps).
//!
//! `cargo bench --bench reference`; SDSWEEP_BENCH_QUICK=1 runs a small
//! sample for CI.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sdsweep::integrate::{LaneOptions, LaneState, Schedule, run_lanes};
use sdsweep::model::Params;

fn reference(c: &mut Criterion) {
    let quick = std::env::var_os("SDSWEEP_BENCH_QUICK").is_some();
    let (lanes, periods) = if quick { (16, 4) } else { (64, 20) };
    let sched = Schedule::new(500, periods / 2, periods / 2);
    let starts: Vec<(Params, LaneState)> = (0..lanes)
        .map(|i| {
            let p = Params::fig12(0.3 + 0.2 * i as f64 / (lanes - 1) as f64);
            (p, LaneState::start(&p, 0.12, 0.01))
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
