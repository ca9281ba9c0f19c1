//! Engines report lane-steps as they go, so a progress bar moves within one
//! engine call (one chunk), not only between chunks. One test in its own
//! binary: the count is process-wide.

use sdsweep::gpu::GpuEngine;
use sdsweep::integrate::Schedule;
use sdsweep::sweep::progress::lane_steps_reported;
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision, SweepSpec};
use std::sync::atomic::{AtomicBool, Ordering};

mod common;
use common::{context, fig12_sweep, grid};

/// Runs `engine` over all lanes of `spec` in one call while watching the
/// reported count; returns the distinct partial counts seen (strictly
/// between nothing and everything) and checks the total.
fn partial_counts(
    engine: &(dyn LaneEngine + Sync),
    spec: &SweepSpec,
    precision: Precision,
) -> usize {
    let total = spec.lane_steps();
    let base = lane_steps_reported();
    let finished = AtomicBool::new(false);
    let seen = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| {
            let mut seen = Vec::new();
            while !finished.load(Ordering::Relaxed) {
                let done = lane_steps_reported() - base;
                if done > 0 && done < total && seen.last() != Some(&done) {
                    seen.push(done);
                }
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            seen
        });
        let results = engine.run(spec, 0..spec.lanes(), precision).expect("run");
        finished.store(true, Ordering::Relaxed);
        assert_eq!(results.len(), spec.lanes());
        watcher.join().expect("watcher")
    });
    assert_eq!(
        lane_steps_reported() - base,
        total,
        "{}: every lane-step reported once",
        engine.describe()
    );
    eprintln!(
        "  {}: partial counts seen {seen:?} of {total}",
        engine.describe()
    );
    seen.len()
}

#[test]
fn engines_report_progress_within_one_call() {
    // CPU: 256 lanes in groups of 32, each reported when it finishes.
    let spec = fig12_sweep(&grid(0.3, 0.5, 256, true), Schedule::new(200, 50, 50));
    assert!(partial_counts(&CpuEngine, &spec, Precision::F64) >= 1);
    let Some(ctx) = context("engines_report_progress_within_one_call") else {
        return;
    };
    // GPU: one chunk of 64 lanes, 1000 steps per dispatch: the first batch
    // of dispatches is reported before the rest runs.
    let spec = fig12_sweep(&grid(0.3, 0.5, 64, true), Schedule::new(500, 200, 200));
    let engine = GpuEngine::new(ctx).with_steps_per_dispatch(1000);
    assert!(partial_counts(&engine, &spec, Precision::F32) >= 1);
}
