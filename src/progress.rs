//! Progress of long sweeps on stderr: lanes done, lane-steps per second, ETA.
//! Quiet when stderr is not a terminal or with --quiet.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A bar over the lanes of a sweep.
pub struct Progress {
    bar: ProgressBar,
    steps_per_lane: u64,
    start: std::time::Instant,
}

impl Progress {
    /// A bar for `lanes` lanes of `steps_per_lane` steps each; hidden when
    /// `quiet` or when stderr is not a terminal.
    pub fn new(lanes: u64, steps_per_lane: u64, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(lanes), ProgressDrawTarget::stderr());
        if quiet || !std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} lanes  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Progress {
            bar,
            steps_per_lane,
            start: std::time::Instant::now(),
        }
    }

    /// Marks `lanes` more lanes done.
    pub fn advance(&self, lanes: u64) {
        self.bar.inc(lanes);
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = (self.bar.position() * self.steps_per_lane) as f64 / secs;
        self.bar.set_message(format!("{rate:.3e} lane-steps/s"));
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
