//! How far engines are: a process-wide count of lane-steps, added to as
//! engines go (the GPU after each batch of dispatches, the CPU after each
//! group of lanes), so that a progress bar moves within an engine call.
//! Concurrent runs in one process add to the same count.

use std::sync::atomic::{AtomicU64, Ordering};

static LANE_STEPS: AtomicU64 = AtomicU64::new(0);

/// Adds `n` lane-steps to the process's count.
pub fn report_lane_steps(n: u64) {
    LANE_STEPS.fetch_add(n, Ordering::Relaxed);
}

/// Lane-steps every engine of this process reported so far.
pub fn lane_steps_reported() -> u64 {
    LANE_STEPS.load(Ordering::Relaxed)
}
