//! The library API in one example: a sweep of the forcing amplitude f over
//! the paper's Fig. 12 range, on the GPU if one is found (else the CPU
//! reference), summarised per lane.
//!
//! `cargo run --release --example fig12_sweep`

use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::engine::{Backend, PrecisionChoice, select};
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::{Precision, SweepSpec, linspace};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        (0.12, 0.01),
        Param::F,
        linspace(0.0, 1.4, 29),
        Schedule::new(250, 300, 64),
    );
    spec.validate()?;
    // A GPU with f64 lanes where it has them, else f32, else the CPU.
    let sel = select(Backend::Auto, PrecisionChoice::Auto, None)?.selected;
    let (engine, precision) = (sel.engine, sel.precision);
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
