//! Samples binned into a (parameter bin, x bin) count grid: the bifurcation
//! diagram of a sweep too large to write sample by sample
//! (`bifurcation --density WxH`). Engines fill it through
//! [`LaneEngine::run_density`](super::LaneEngine::run_density): the GPU on
//! the device, others on the host, with the same bin rule.

use crate::integrate::{LaneResult, Status};
use crate::model::Mode;

/// Counts of Poincaré samples per (parameter, x) bin, and of the stuck ones
/// among them. Row-major, `ny` rows of `nx` parameter bins, row 0 at the low
/// end of `x_range`.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGrid {
    /// Parameter bins (columns).
    pub nx: usize,
    /// x bins (rows).
    pub ny: usize,
    /// Parameter range the columns cover, inclusive.
    pub param_range: (f64, f64),
    /// x range the rows cover, inclusive.
    pub x_range: (f64, f64),
    /// Samples per bin.
    pub counts: Vec<u32>,
    /// Samples per bin taken while stuck.
    pub stuck: Vec<u32>,
}

impl DensityGrid {
    /// An empty grid of `nx` x `ny` bins.
    pub fn new(nx: usize, ny: usize, param_range: (f64, f64), x_range: (f64, f64)) -> Self {
        DensityGrid {
            nx,
            ny,
            param_range,
            x_range,
            counts: vec![0; nx * ny],
            stuck: vec![0; nx * ny],
        }
    }

    /// The bin of `v` among `n` equal bins over `[lo, hi]` (inclusive at
    /// both ends), or `None` outside it. The GPU's bin pass applies the
    /// same rule: f = (v - lo) / (hi - lo), bin = min(floor(f n), n - 1).
    pub fn bin(v: f64, (lo, hi): (f64, f64), n: usize) -> Option<usize> {
        let span = if hi > lo { hi - lo } else { 1.0 };
        let f = (v - lo) / span;
        (0.0..=1.0)
            .contains(&f)
            .then(|| ((f * n as f64) as usize).min(n - 1))
    }

    /// The column of parameter value `param`.
    pub fn param_bin(&self, param: f64) -> Option<usize> {
        Self::bin(param, self.param_range, self.nx)
    }

    /// Counts one sample.
    pub fn add(&mut self, param: f64, x: f64, stuck: bool) {
        if let (Some(i), Some(j)) = (self.param_bin(param), Self::bin(x, self.x_range, self.ny)) {
            self.counts[j * self.nx + i] += 1;
            if stuck {
                self.stuck[j * self.nx + i] += 1;
            }
        }
    }

    /// Counts the samples of one lane, if it ended inside the model's
    /// domain (a lane that lost contact or diverged has no numbers).
    pub fn add_lane(&mut self, param: f64, r: &LaneResult) {
        if r.status() == Status::Ok {
            for s in &r.samples {
                self.add(param, s.x, s.mode == Mode::Stick);
            }
        }
    }

    /// Adds counts in the same layout (counts then stuck counts, as the GPU
    /// writes them).
    pub fn add_counts(&mut self, counts: &[u32], stuck: &[u32]) {
        for (a, b) in self.counts.iter_mut().zip(counts) {
            *a += b;
        }
        for (a, b) in self.stuck.iter_mut().zip(stuck) {
            *a += b;
        }
    }

    /// Takes away counts of the same shape (samples counted that should not
    /// have been: a streamed grid's lanes that left the domain later);
    /// refuses, changing nothing, counts that were never added.
    pub fn subtract(&mut self, other: &DensityGrid) -> Result<(), String> {
        let short =
            |a: &[u32], b: &[u32]| a.len() != b.len() || a.iter().zip(b).any(|(x, y)| y > x);
        if short(&self.counts, &other.counts) || short(&self.stuck, &other.stuck) {
            return Err("a density correction takes away samples the grid never counted".into());
        }
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a -= b;
        }
        for (a, b) in self.stuck.iter_mut().zip(&other.stuck) {
            *a -= b;
        }
        Ok(())
    }

    /// Samples counted in all.
    pub fn total(&self) -> u64 {
        self.counts.iter().map(|&c| u64::from(c)).sum()
    }

    /// An empty grid of the same shape and ranges.
    pub fn empty_like(&self) -> Self {
        Self::new(self.nx, self.ny, self.param_range, self.x_range)
    }
}
