//! Progress of long sweeps on stderr: lanes done, lane-steps per second, ETA.
//! Quiet when stderr is not a terminal or with --quiet.
//!
//! Engines report lane-steps as they go (`sweep::progress`), so the bar
//! moves within an engine call, not only between chunks.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sdsweep::sweep::progress::lane_steps_reported;
use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A bar over the lanes of a sweep.
pub struct Progress {
    bar: ProgressBar,
    steps_per_lane: u64,
    start: std::time::Instant,
    /// Lanes finished (engine calls returned or chunks reused), exactly,
    /// and the reported lane-steps when they were last counted.
    lanes_done: Arc<AtomicU64>,
    steps_at_lanes: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    ticker: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    /// A bar for `lanes` lanes of `steps_per_lane` steps each; hidden when
    /// `quiet` or when stderr is not a terminal. While visible, a ticker
    /// redraws it five times a second from the lane-steps engines report.
    pub fn new(lanes: u64, steps_per_lane: u64, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(lanes), ProgressDrawTarget::stderr());
        let visible = !quiet && std::io::stderr().is_terminal();
        if !visible {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} lanes  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let start = std::time::Instant::now();
        let lanes_done = Arc::new(AtomicU64::new(0));
        let steps_at_lanes = Arc::new(AtomicU64::new(lane_steps_reported()));
        let stop = Arc::new(AtomicBool::new(false));
        let ticker = visible.then(|| {
            let (bar, lanes_done, steps_at_lanes, stop) = (
                bar.clone(),
                lanes_done.clone(),
                steps_at_lanes.clone(),
                stop.clone(),
            );
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    std::thread::sleep(std::time::Duration::from_millis(200));
                    show(&bar, &lanes_done, &steps_at_lanes, steps_per_lane, start);
                }
            })
        });
        Progress {
            bar,
            steps_per_lane,
            start,
            lanes_done,
            steps_at_lanes,
            stop,
            ticker,
        }
    }

    /// Marks `lanes` more lanes done (computed, or reused from a run
    /// directory).
    pub fn advance(&self, lanes: u64) {
        self.lanes_done.fetch_add(lanes, Ordering::Relaxed);
        self.steps_at_lanes
            .store(lane_steps_reported(), Ordering::Relaxed);
        show(
            &self.bar,
            &self.lanes_done,
            &self.steps_at_lanes,
            self.steps_per_lane,
            self.start,
        );
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.stop.store(true, Ordering::Relaxed);
        self.bar.finish_and_clear();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
        }
    }
}

/// Puts the bar at the lanes done plus the part of the engine call under
/// way that the engines' lane-steps reported since say, with the rate.
fn show(
    bar: &ProgressBar,
    lanes_done: &AtomicU64,
    steps_at_lanes: &AtomicU64,
    steps_per_lane: u64,
    start: std::time::Instant,
) {
    let lanes = lanes_done.load(Ordering::Relaxed);
    let running = lane_steps_reported().saturating_sub(steps_at_lanes.load(Ordering::Relaxed));
    let len = bar.length().unwrap_or(u64::MAX);
    let pos = (lanes + running / steps_per_lane.max(1)).min(len);
    if pos > bar.position() {
        bar.set_position(pos);
    }
    let secs = start.elapsed().as_secs_f64().max(1e-9);
    let rate = (bar.position() * steps_per_lane) as f64 / secs;
    bar.set_message(format!("{rate:.3e} lane-steps/s"));
}
