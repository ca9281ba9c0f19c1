//! The library API in a dozen lines: a sweep of the forcing amplitude f over
//! the paper's Fig. 12 range, on the GPU if one is found (else the CPU
//! reference), summarised per lane.
//!
//! `cargo run --release --example fig12_sweep`

use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::gpu::{GpuContext, GpuEngine};
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec, linspace};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        (0.12, 0.01),
        Param::F,
        linspace(0.0, 1.4, 29),
        Schedule::new(250, 300, 64),
    );
    spec.validate()?;
    let (engine, precision): (Box<dyn LaneEngine>, Precision) = match GpuContext::new(None) {
        Ok(ctx) if ctx.supports_f64() => (Box::new(GpuEngine::new(Arc::new(ctx))), Precision::F64),
        Ok(ctx) => (Box::new(GpuEngine::new(Arc::new(ctx))), Precision::F32),
        Err(_) => (Box::new(CpuEngine), Precision::F64),
    };
    eprintln!("running on {} ({})", engine.describe(), precision.name());
    let tol = PeriodTolerance::for_precision(precision == Precision::F32);
    println!("f,period,stick_fraction,above_fraction,status");
    for (lane, r) in engine
        .run(&spec, 0..spec.lanes(), precision)?
        .iter()
        .enumerate()
    {
        let s = LaneSummary::new(
            &r.samples,
            &r.stats,
            r.status(),
            spec.schedule.samples,
            &tol,
        );
        let f = spec.lane_coords(lane)[0];
        println!(
            "{f},{},{},{},{}",
            s.period, s.stick_fraction, s.above_fraction, s.status
        );
    }
    Ok(())
}
