//! What labelling and matching cost: the lanes of an atlas run three ways
//! on one engine, in one process: as a plain summary-only sweep (on a GPU,
//! periods found on the device, no sample read back), as a plain sweep
//! whose samples are read back and dropped, and as the atlas (samples read
//! back, each value labelled, every periodic attractor refined by Newton,
//! ids matched).
//!
//! `cargo run --release --example atlas_cost -- [VALUES] [N] [cpu|gpu] [f32|f64]`
//! (default 20 values of f in [0.30, 0.40], an N x N = 32 x 32 start grid
//! on [-2, 2] x [-1.5, 1.5], the GPU in f32; 100 transient and 64 sampled
//! periods at 250 steps per period).

use sdsweep::atlas::{AtlasSpec, DEFAULT_MATCH_DISTANCE, Direction, Starts};
use sdsweep::classify::labels::DEFAULT_MATCH_TOLERANCE;
use sdsweep::engine::{Backend, PrecisionChoice, select};
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::linspace;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let values: usize = args.first().map_or(Ok(20), |s| s.parse())?;
    let n: usize = args.get(1).map_or(Ok(32), |s| s.parse())?;
    let backend = match args.get(2).map(String::as_str) {
        Some("cpu") => Backend::Cpu,
        _ => Backend::Gpu,
    };
    let precision = match args.get(3).map(String::as_str) {
        Some("f64") => PrecisionChoice::F64,
        _ => PrecisionChoice::F32,
    };
    let sel = select(backend, precision, None)?.selected;
    let spec = AtlasSpec {
        params: Params::fig12(0.0),
        param: Param::F,
        values: linspace(0.30, 0.40, values),
        starts: Starts::Grid {
            x: linspace(-2.0, 2.0, n),
            y: linspace(-1.5, 1.5, n),
        },
        schedule: Schedule::new(250, 100, 64),
        p_max: 32,
        match_tol: DEFAULT_MATCH_TOLERANCE,
        match_distance: DEFAULT_MATCH_DISTANCE,
        direction: Direction::Up,
    };
    let sweep = spec.sweep();
    let lanes = sweep.lanes();
    let chunk = sdsweep::run::chunk_size(None, None, &sweep, true)?;
    let steps = sweep.lane_steps() as f64;
    eprintln!(
        "{lanes} lanes ({values} values x {n} x {n} starts) on {} ({}), chunks of {chunk}",
        sel.engine.describe(),
        sel.precision.name()
    );
    let tol = sel.tolerance(spec.p_max);
    let t = Instant::now();
    sdsweep::sweep::in_parts(0..lanes, 1 << 17, |r| {
        sel.engine.summarise(&sweep, r, sel.precision, &tol, None)
    })?;
    let summaries = t.elapsed().as_secs_f64();
    let t = Instant::now();
    sdsweep::sweep::in_parts(0..lanes, chunk, |r| {
        sel.engine
            .run(&sweep, r, sel.precision)
            .map(|_| Vec::<()>::new())
    })?;
    let samples = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let atlas = sdsweep::run::atlas(&spec, &sel, chunk)?;
    let labelled = t.elapsed().as_secs_f64();
    println!("run,seconds,lanes_per_s,lane_steps_per_s,ratio_to_summaries");
    for (name, s) in [
        ("summary_only", summaries),
        ("samples_read_back", samples),
        ("atlas", labelled),
    ] {
        println!(
            "{name},{s:.2},{:.0},{:.3e},{:.2}",
            lanes as f64 / s,
            steps / s,
            s / summaries
        );
    }
    eprintln!("{} attractor ids", atlas.ids().len());
    Ok(())
}
