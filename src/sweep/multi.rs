//! Several engines as one: a lane range is cut into contiguous parts, one
//! per engine, run concurrently, and the results joined in lane order
//! (`--adapter all`: every GPU adapter of the machine).

use super::density::DensityGrid;
use super::{EngineError, EngineResult, EngineStats, GridRef, LaneEngine, Lanes, Summaries};
use crate::classify::PeriodTolerance;
use std::ops::Range;

/// Engines sharing every run, each taking a share of the lanes in
/// proportion to its weight.
pub struct MultiEngine {
    engines: Vec<(Box<dyn LaneEngine + Send + Sync>, f64)>,
}

impl MultiEngine {
    /// Engines with their weights (relative speeds; any positive numbers).
    pub fn new(engines: Vec<(Box<dyn LaneEngine + Send + Sync>, f64)>) -> Self {
        MultiEngine { engines }
    }

    /// The contiguous part of `range` each engine takes.
    pub fn split(&self, range: Range<usize>) -> Vec<Range<usize>> {
        let total: f64 = self.engines.iter().map(|(_, w)| w.max(0.0)).sum();
        let n = range.len();
        let mut out = Vec::with_capacity(self.engines.len());
        let mut start = range.start;
        let mut acc = 0.0;
        for (i, (_, w)) in self.engines.iter().enumerate() {
            acc += w.max(0.0);
            let end = if i + 1 == self.engines.len() || total <= 0.0 {
                range.end
            } else {
                range.start + ((acc / total) * n as f64).round() as usize
            };
            let end = end.clamp(start, range.end);
            out.push(start..end);
            start = end;
        }
        out
    }
}

impl MultiEngine {
    /// `f` on every engine with its part of `lanes` (not on an empty part),
    /// concurrently; the parts' results in lane order, or the first error.
    fn scatter<T: Send>(
        &self,
        lanes: &Lanes<'_>,
        f: impl Fn(&(dyn LaneEngine + Send + Sync), Lanes<'_>) -> Result<T, EngineError> + Sync,
    ) -> Result<Vec<T>, EngineError> {
        let parts: Vec<Lanes<'_>> = self
            .split(lanes.range.clone())
            .into_iter()
            .map(|part| lanes.part(part))
            .collect();
        let f = &f;
        std::thread::scope(|s| {
            let handles: Vec<_> = self
                .engines
                .iter()
                .zip(parts)
                .filter(|(_, part)| !part.range.is_empty())
                .map(|((engine, _), part)| s.spawn(move || f(engine.as_ref(), part)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(EngineError::gpu("an engine thread panicked")))
                })
                .collect()
        })
    }
}

impl LaneEngine for MultiEngine {
    fn describe(&self) -> String {
        let names: Vec<String> = self.engines.iter().map(|(e, _)| e.describe()).collect();
        format!("{} engines: {}", names.len(), names.join(" + "))
    }

    fn run_lanes(&self, lanes: Lanes) -> EngineResult {
        let parts = self.scatter(&lanes, |e, part| e.run_lanes(part))?;
        Ok(parts.into_iter().flatten().collect())
    }

    /// Each engine bins its own lanes into a grid of its own; the grids add up.
    fn density_lanes(&self, lanes: Lanes, grid: &mut DensityGrid, keep: bool) -> EngineResult {
        let empty = grid.empty_like();
        let parts = self.scatter(&lanes, |e, part| {
            let mut g = empty.clone();
            Ok((e.density_lanes(part, &mut g, keep)?, Some(g)))
        })?;
        Ok(gather(parts, Some(grid)))
    }

    fn summarise_lanes(&self, lanes: Lanes, tol: &PeriodTolerance, grid: GridRef) -> Summaries {
        let empty = grid.as_deref().map(DensityGrid::empty_like);
        let parts = self.scatter(&lanes, |e, part| {
            let mut g = empty.clone();
            Ok((e.summarise_lanes(part, tol, g.as_mut())?, g))
        })?;
        Ok(gather(parts, grid))
    }

    fn stats(&self) -> EngineStats {
        self.engines
            .iter()
            .fold(EngineStats::default(), |sum, (e, _)| sum.plus(&e.stats()))
    }
}

/// The parts' lanes joined in order, their grids added into `grid`.
fn gather<T>(parts: Vec<(Vec<T>, Option<DensityGrid>)>, mut grid: GridRef<'_>) -> Vec<T> {
    let mut out = Vec::new();
    for (lanes, g) in parts {
        if let (Some(grid), Some(g)) = (grid.as_deref_mut(), g) {
            grid.add_counts(&g.counts, &g.stuck);
        }
        out.extend(lanes);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Schedule;
    use crate::model::{Param, Params};
    use crate::sweep::{CpuEngine, Precision, SweepSpec};

    #[test]
    fn split_covers_the_range_in_order_by_weight() {
        let m = MultiEngine::new(vec![(Box::new(CpuEngine), 1.0), (Box::new(CpuEngine), 3.0)]);
        assert_eq!(m.split(10..110), vec![10..35, 35..110]);
    }

    #[test]
    fn several_engines_give_the_results_of_one() {
        let spec = SweepSpec::one_param(
            Params::fig12(0.0),
            (0.12, 0.01),
            Param::F,
            (0..23).map(|i| 0.05 * i as f64).collect(),
            Schedule::new(64, 5, 5),
        );
        let m = MultiEngine::new(vec![
            (Box::new(CpuEngine), 1.0),
            (Box::new(CpuEngine), 1.0),
            (Box::new(CpuEngine), 2.0),
        ]);
        let one = CpuEngine.run(&spec, 0..23, Precision::F64).unwrap();
        let many = m.run(&spec, 0..23, Precision::F64).unwrap();
        assert_eq!(one, many);
    }
}
