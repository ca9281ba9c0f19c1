use sdsweep::gpu::*;
use sdsweep::integrate::Schedule;
use sdsweep::model::{Param, Params};
use sdsweep::sweep::*;
#[test]
fn dbg() {
    let ctx = GpuContext::shared().unwrap();
    let e = GpuEngine::new(ctx);
    for (n, ev) in [(1usize, true), (64, true), (256, true), (1, false), (256, false)] {
        let fs: Vec<f64> = (0..n).map(|i| 0.06 + 0.001 * i as f64).collect();
        let spec = SweepSpec::one_param(Params::fig12(0.0), (0.12, 0.01), Param::F, fs, Schedule::new(500, 4000, 2));
        let t = std::time::Instant::now();
        let g = e.run_with(&spec, 0..n, Precision::F32, RunOptions { events: ev }).unwrap();
        let st = g[0].final_state;
        eprintln!("{n} lanes events {ev}: {} steps, {:?}", st.period * 500 + st.step as u64, t.elapsed());
    }
}
