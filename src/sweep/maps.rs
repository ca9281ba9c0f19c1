//! Sweeps built on the lane engine: basin maps (initial states -> attractor
//! labels), two-parameter regime maps, and continuation walks.

use super::{Axis, AxisValues, EngineError, LaneEngine, Precision, SweepSpec};
use crate::analysis;
use crate::classify::labels::{Labeller, Labelling, LaneObservation};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, Schedule};
use crate::model::{Param, Params};
use serde::{Deserialize, Serialize};

/// Runs `spec` in chunks of at most `chunk` lanes, handing each finished
/// lane to `each` in lane order, and `done(lanes)` after every chunk.
pub fn for_each_lane<E: From<EngineError>>(
    engine: &dyn LaneEngine,
    spec: &SweepSpec,
    precision: Precision,
    chunk: usize,
    mut done: impl FnMut(usize),
    mut each: impl FnMut(usize, &LaneResult) -> Result<(), E>,
) -> Result<(), E> {
    let n = spec.lanes();
    let mut first = 0;
    while first < n {
        let end = (first + chunk.max(1)).min(n);
        let results = engine.run(spec, first..end, precision)?;
        for (i, r) in results.iter().enumerate() {
            each(first + i, r)?;
        }
        done(end - first);
        first = end;
    }
    Ok(())
}

/// The saddle x0 of `p`, when eq. 8 has three equilibria.
pub fn saddle_x(p: &Params) -> Option<f64> {
    let e = analysis::equilibria(p);
    (e.len() == 3).then(|| e[1].x)
}

/// A basin map: labels on an (x0, y0) grid, x fastest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinMap {
    /// x0 values (grid columns).
    pub x: Vec<f64>,
    /// y0 values (grid rows).
    pub y: Vec<f64>,
    /// Labels and attractors.
    pub labelling: Labelling,
    /// Per-cell summaries.
    pub summaries: Vec<LaneSummary>,
}

/// `basins_fractions`: maps the initial states of `spec`'s lanes to
/// attractor labels (see [`crate::classify::labels`]).
///
/// Returns the labelling and each lane's summary, lane order. Keywords:
/// `tol` the period tolerance, `match_tol` the orbit-matching tolerance.
/// See also [`basin_map`].
pub fn basins_fractions(
    engine: &dyn LaneEngine,
    spec: &SweepSpec,
    precision: Precision,
    tol: &PeriodTolerance,
    match_tol: f64,
    chunk: usize,
    done: impl FnMut(usize),
) -> Result<(Labelling, Vec<LaneSummary>), EngineError> {
    let mut labeller = Labeller::new(match_tol);
    let mut summaries = Vec::with_capacity(spec.lanes());
    let saddle = saddle_x(&spec.base);
    for_each_lane(
        engine,
        spec,
        precision,
        chunk,
        done,
        |lane, r: &LaneResult| {
            let (p, _, _) = spec.lane(lane);
            let summary = r.summary(spec.schedule.samples, tol);
            labeller.push(&LaneObservation {
                summary,
                samples: &r.samples,
                last_stick: r.last_stick,
                autonomous: p.f == 0.0,
                saddle_x: saddle,
            });
            summaries.push(summary);
            Ok::<(), EngineError>(())
        },
    )?;
    Ok((labeller.finish(), summaries))
}

/// A basin map to compute: the start grid (x0 fastest), the parameters
/// every cell shares, the schedule, and how periods and orbits are told
/// apart. [`basin_map`] runs it.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinSpec {
    /// Parameters of every cell.
    pub params: Params,
    /// x0 values (grid columns).
    pub x: Vec<f64>,
    /// x'0 values (grid rows).
    pub y: Vec<f64>,
    /// Transient and sampled periods of every cell.
    pub schedule: Schedule,
    /// Largest period searched ([`crate::classify::DEFAULT_P_MAX`] unless
    /// fewer than twice as many samples are taken).
    pub p_max: u32,
    /// Orbit matching tolerance, relative to the orbit's size
    /// ([`crate::classify::labels::DEFAULT_MATCH_TOLERANCE`]).
    pub match_tol: f64,
}

impl BasinSpec {
    /// The sweep of the grid: one lane per (x0, y0), axes x0 then y0.
    pub fn sweep(&self) -> SweepSpec {
        let axes = vec![
            AxisValues {
                axis: Axis::X0,
                values: self.x.clone(),
            },
            AxisValues {
                axis: Axis::Y0,
                values: self.y.clone(),
            },
        ];
        SweepSpec::new(self.params, (0.0, 0.0), axes, self.schedule)
    }

    /// The period tolerance for lanes of `precision`, up to `p_max`.
    pub fn tolerance(&self, precision: Precision) -> PeriodTolerance {
        PeriodTolerance {
            p_max: self.p_max,
            ..PeriodTolerance::for_precision(precision == Precision::F32)
        }
    }
}

/// `basin_of_attraction`: one lane per (x0, y0) of `spec`'s grid (x
/// fastest), in chunks of at most `chunk` lanes (`done(lanes)` after each),
/// labelled by [`basins_fractions`].
pub fn basin_map(
    engine: &dyn LaneEngine,
    spec: &BasinSpec,
    precision: Precision,
    chunk: usize,
    done: impl FnMut(usize),
) -> Result<BasinMap, EngineError> {
    let tol = spec.tolerance(precision);
    let (labelling, summaries) = basins_fractions(
        engine,
        &spec.sweep(),
        precision,
        &tol,
        spec.match_tol,
        chunk,
        done,
    )?;
    Ok(BasinMap {
        x: spec.x.clone(),
        y: spec.y.clone(),
        labelling,
        summaries,
    })
}

/// Direction of a continuation walk through the parameter values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Increasing values.
    Up,
    /// Decreasing values.
    Down,
}

impl Direction {
    /// `up` or `down`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// `--runs` outside 1 ..= the values: a run walks at least one value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "--runs = {runs} with {values} values; allowed: 1 ..= {values} (one run walks at least one value)"
)]
pub struct RunsError {
    /// The runs asked for.
    pub runs: usize,
    /// The values to walk.
    pub values: usize,
}

/// The runs a continuation over `values` values is cut into: `runs`,
/// checked, or by default one per 50 values.
pub fn continuation_runs(runs: Option<usize>, values: usize) -> Result<usize, RunsError> {
    match runs {
        Some(r) if r == 0 || r > values => Err(RunsError { runs: r, values }),
        Some(r) => Ok(r),
        None => Ok(values.div_ceil(50).max(1)),
    }
}

/// A continuation sweep: the values of `param` (ascending) cut into `runs`
/// contiguous runs that go in parallel; each run walks its values in
/// `direction`, every value started from the previous value's final state.
#[derive(Clone, Debug, PartialEq)]
pub struct Continuation {
    /// Parameters besides the walked one.
    pub base: Params,
    /// Start of each run's first value.
    pub start: (f64, f64),
    /// The walked parameter.
    pub param: Param,
    /// Its values, ascending.
    pub values: Vec<f64>,
    /// Number of runs the values are cut into.
    pub runs: usize,
    /// Walk direction.
    pub direction: Direction,
    /// Schedule at each value (transient then samples).
    pub schedule: Schedule,
    /// Carry tangents for the Lyapunov exponent.
    pub lyapunov: bool,
}

impl Continuation {
    /// Value indices of each run, in walk order.
    pub fn run_order(&self) -> Vec<Vec<usize>> {
        let n = self.values.len();
        let runs = self.runs.clamp(1, n.max(1));
        (0..runs)
            .map(|r| {
                let (a, b) = (r * n / runs, (r + 1) * n / runs);
                let mut idx: Vec<usize> = (a..b).collect();
                if self.direction == Direction::Down {
                    idx.reverse();
                }
                idx
            })
            .collect()
    }

    /// Walks every run; calls `each(value index, result)` for every value,
    /// stage by stage (all runs' first values, then their second, ...).
    pub fn run<E: From<EngineError>>(
        &self,
        engine: &dyn LaneEngine,
        precision: Precision,
        mut each: impl FnMut(usize, &LaneResult) -> Result<(), E>,
    ) -> Result<(), E> {
        let order = self.run_order();
        let stages = order.iter().map(Vec::len).max().unwrap_or(0);
        let mut state: Vec<(f64, f64)> = vec![self.start; order.len()];
        for stage in 0..stages {
            let active: Vec<usize> = (0..order.len())
                .filter(|&r| stage < order[r].len())
                .collect();
            let idx: Vec<usize> = active.iter().map(|&r| order[r][stage]).collect();
            let values = idx.iter().map(|&i| self.values[i]).collect();
            let spec = SweepSpec {
                starts: Some(active.iter().map(|&r| state[r]).collect()),
                lyapunov: self.lyapunov,
                ..SweepSpec::one_param(self.base, self.start, self.param, values, self.schedule)
            };
            let results = engine.run(&spec, 0..spec.lanes(), precision)?;
            for ((&r, &i), res) in active.iter().zip(&idx).zip(&results) {
                state[r] = (res.final_state.x, res.final_state.y);
                each(i, res)?;
            }
        }
        Ok(())
    }
}
