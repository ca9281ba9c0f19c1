//! The GPU sweep on the benchmark workload (README, "Performance") (Fig. 12 parameters, f
//! evenly in [0.3, 0.5], 500 steps per period), f32 and f64, events on and
//! off, on the adapter wgpu picks (`--adapter`-style filter from
//! SDSWEEP_ADAPTER). Throughput in lane-steps. Skips with a message when no
//! adapter is found.
//!
//! `cargo bench --bench gpu`; SDSWEEP_BENCH_QUICK=1 runs a small sample.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sdsweep::gpu::RunOptions;
use sdsweep::sweep::Precision;

fn gpu(c: &mut Criterion) {
    let filter = std::env::var("SDSWEEP_ADAPTER").ok();
    let engine = match sdsweep::engine::gpu_engine(filter.as_deref()) {
        Ok(engine) => engine,
        Err(e) => {
            eprintln!("benches/gpu: no GPU adapter ({e}); nothing to measure");
            return;
        }
    };
    let quick = std::env::var_os("SDSWEEP_BENCH_QUICK").is_some();
    let (lanes, periods) = if quick { (512, 4) } else { (8192, 20) };
    // The same workload as `sdsweep bench`.
    let spec = sdsweep::bench::workload(lanes, 500, periods / 2, periods / 2);
    let ctx = engine.context();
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
