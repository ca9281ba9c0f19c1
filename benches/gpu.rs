//! The GPU sweep on the SPEC section 7 workload (Fig. 12 parameters, f
//! evenly in [0.3, 0.5], 500 steps per period), f32 and f64, events on and
//! off, on the adapter wgpu picks (`--adapter`-style filter from
//! SDSWEEP_ADAPTER). Throughput in lane-steps. Skips with a message when no
//! adapter is found.
//!
//! `cargo bench --bench gpu`; SDSWEEP_BENCH_QUICK=1 runs a small sample.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sdsweep::gpu::{GpuContext, GpuEngine, RunOptions};
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::{Precision, SweepSpec};
use std::sync::Arc;

fn gpu(c: &mut Criterion) {
    let filter = std::env::var("SDSWEEP_ADAPTER").ok();
    let ctx = match GpuContext::new(filter.as_deref()) {
        Ok(ctx) => Arc::new(ctx),
        Err(e) => {
            eprintln!("benches/gpu: no GPU adapter ({e}); nothing to measure");
            return;
        }
    };
    let quick = std::env::var_os("SDSWEEP_BENCH_QUICK").is_some();
    let (lanes, periods) = if quick { (512, 4) } else { (8192, 20) };
    let values = (0..lanes)
        .map(|i| 0.3 + 0.2 * i as f64 / (lanes - 1) as f64)
        .collect();
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        (0.12, 0.01),
        Param::F,
        values,
        Schedule::new(500, periods / 2, periods / 2),
    );
    let engine = GpuEngine::new(ctx.clone());
    let mut g = c.benchmark_group(format!(
        "gpu_sweep_{}",
        ctx.adapter_name().replace(' ', "_")
    ));
    g.throughput(Throughput::Elements(spec.lane_steps()));
    g.sample_size(10);
    let mut precisions = vec![Precision::F32];
    if ctx.supports_f64() {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        for events in [true, false] {
            let name = format!(
                "{}_events_{}",
                precision.name(),
                if events { "on" } else { "off" }
            );
            g.bench_function(name, |b| {
                b.iter(|| {
                    engine
                        .run_with(&spec, 0..spec.lanes(), precision, RunOptions { events })
                        .expect("GPU run")
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, gpu);
criterion_main!(benches);
