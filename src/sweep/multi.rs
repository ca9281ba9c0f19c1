//! Several engines as one: a lane range is cut into contiguous parts, one
//! per engine, run concurrently, and the results joined in lane order
//! (`--adapter all`: every GPU adapter of the machine).

use super::density::DensityGrid;
use super::{EngineError, EngineResult, EngineStats, LaneEngine, Precision, SweepSpec};
use crate::classify::{LaneSummary, PeriodTolerance};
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
    /// `f` on every engine with its part of `range` (not on an empty part),
    /// concurrently; the parts' results in lane order, or the first error.
    fn scatter<T: Send>(
        &self,
        range: Range<usize>,
        f: impl Fn(&(dyn LaneEngine + Send + Sync), Range<usize>) -> Result<T, EngineError> + Sync,
    ) -> Result<Vec<T>, EngineError> {
        let parts = self.split(range);
        let f = &f;
        std::thread::scope(|s| {
            let handles: Vec<_> = self
                .engines
                .iter()
                .zip(parts)
                .filter(|(_, part)| !part.is_empty())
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

    fn run(&self, spec: &SweepSpec, range: Range<usize>, precision: Precision) -> EngineResult {
        let parts = self.scatter(range, |e, part| e.run(spec, part, precision))?;
        Ok(parts.into_iter().flatten().collect())
    }

    /// Each engine bins its own lanes into a grid of its own; the grids add up.
    fn run_density(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        grid: &mut DensityGrid,
        keep_samples: bool,
    ) -> EngineResult {
        let empty = grid.empty_like();
        let parts = self.scatter(range, |e, part| {
            let mut g = empty.clone();
            let lanes = e.run_density(spec, part, precision, &mut g, keep_samples)?;
            Ok((lanes, g))
        })?;
        let mut out = Vec::new();
        for (lanes, g) in parts {
            grid.add_counts(&g.counts, &g.stuck);
            out.extend(lanes);
        }
        Ok(out)
    }

    fn summarise(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        tol: &PeriodTolerance,
        mut grid: Option<&mut DensityGrid>,
    ) -> Result<Vec<LaneSummary>, EngineError> {
        let empty = grid.as_deref().map(DensityGrid::empty_like);
        let parts = self.scatter(range, |e, part| {
            let mut g = empty.clone();
            let lanes = e.summarise(spec, part, precision, tol, g.as_mut())?;
            Ok((lanes, g))
        })?;
        let mut out = Vec::new();
        for (lanes, g) in parts {
            if let (Some(grid), Some(g)) = (grid.as_deref_mut(), g) {
                grid.add_counts(&g.counts, &g.stuck);
            }
            out.extend(lanes);
        }
        Ok(out)
    }

    fn stats(&self) -> EngineStats {
        self.engines
            .iter()
            .fold(EngineStats::default(), |sum, (e, _)| sum.plus(&e.stats()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Schedule;
    use crate::model::{Param, Params};
    use crate::sweep::CpuEngine;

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
