//! Sweeps: which lanes exist (a descriptor, not per-lane copies), and the
//! engines that run them: the GPU lanes (`crate::gpu`) and the native CPU
//! path here, both producing the same [`LaneResult`]s.

pub mod atlas;
pub mod checks;
pub mod density;
pub mod limits;
pub mod maps;
pub mod multi;
pub mod progress;
pub mod shard;
pub use shard::Shard;

use crate::classify::PeriodTolerance;
use crate::integrate::{
    LaneOptions, LaneResult, LaneState, Schedule, ScheduleError, run_lanes_in, run_tangent_lanes_in,
};
use crate::model::{Param, ParamError, Params};
use density::DensityGrid;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// What one sweep axis varies: a parameter of eq. 34 or a start coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// A parameter.
    Param(Param),
    /// The start position x0.
    X0,
    /// The start velocity y0.
    Y0,
}

impl Axis {
    /// The GPU kernel's code for the axis: 0..=7 a parameter in field order,
    /// 8 = x0, 9 = y0.
    pub fn code(self) -> u32 {
        match self {
            Axis::Param(p) => p as u32,
            Axis::X0 => 8,
            Axis::Y0 => 9,
        }
    }

    /// The CSV column name.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Param(p) => p.name(),
            Axis::X0 => "x0",
            Axis::Y0 => "y0",
        }
    }
}

/// One axis and its values. Serialised compactly: an evenly spaced axis as
/// `linspace: [A, B, N]` (exactly what [`linspace`] rebuilds), any other as
/// its list, so a million-lane sweep's manifest stays small.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "AxisRepr")]
pub struct AxisValues {
    /// What varies.
    pub axis: Axis,
    /// The values, in lane order.
    pub values: Vec<f64>,
}

/// `n` evenly spaced values from `a` to `b` inclusive (the CLI's A:B:N):
/// value i is a + (b - a) i / (n - 1), the last exactly b.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| linspace_value(a, b, n, i)).collect()
}

fn linspace_value(a: f64, b: f64, n: usize, i: usize) -> f64 {
    if n == 1 || i == 0 {
        a
    } else if i == n - 1 {
        b
    } else {
        a + (b - a) * i as f64 / (n - 1) as f64
    }
}

/// The serialised form of [`AxisValues`] (read side).
#[derive(Serialize, Deserialize)]
struct AxisRepr {
    axis: Axis,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    linspace: Option<(f64, f64, usize)>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<Vec<f64>>,
}

impl Serialize for AxisValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let v = &self.values;
        let n = v.len();
        let even = n > 2
            && v.iter()
                .enumerate()
                .all(|(i, &x)| x == linspace_value(v[0], v[n - 1], n, i));
        let mut st = s.serialize_struct("AxisValues", 2)?;
        st.serialize_field("axis", &self.axis)?;
        if even {
            st.serialize_field("linspace", &(v[0], v[n - 1], n))?;
        } else {
            st.serialize_field("values", v)?;
        }
        st.end()
    }
}

impl TryFrom<AxisRepr> for AxisValues {
    type Error = String;

    fn try_from(r: AxisRepr) -> Result<Self, String> {
        let values = match (r.linspace, r.values) {
            (Some((a, b, n)), None) => linspace(a, b, n),
            (None, Some(v)) => v,
            _ => return Err("an axis needs exactly one of `linspace` and `values`".into()),
        };
        Ok(AxisValues {
            axis: r.axis,
            values,
        })
    }
}

/// A sweep: base parameters and start, up to two axes whose cartesian
/// product gives the lanes (lane = i0 + n0 i1), and the schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Parameters of every lane, before the axes override them.
    pub base: Params,
    /// Start (x0, y0) of every lane, before the axes override it.
    pub start: (f64, f64),
    /// Zero, one or two axes.
    pub axes: Vec<AxisValues>,
    /// Per-lane starts (x0, y0) overriding `start` and the x0/y0 axes: a
    /// continuation stage starts each lane where its previous stage ended.
    /// Fewer starts than lanes repeat (lane i starts at `starts[i % len]`,
    /// `len` dividing the lanes): an atlas runs one set of starts at every
    /// value without storing it once per value.
    #[serde(default)]
    pub starts: Option<Vec<(f64, f64)>>,
    /// Carry a tangent vector per lane and report the largest Lyapunov
    /// exponent.
    #[serde(default)]
    pub lyapunov: bool,
    /// Per-lane tangent starts (dx, dy), for a Floquet pass: each lane
    /// carries its own tangent (not the Lyapunov start) and reports its
    /// final tangent and the modes of its sampled window
    /// ([`LaneResult::tangent`], [`LaneResult::sequence`]). `lyapunov` is
    /// implied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangents: Option<Vec<[f64; 2]>>,
    /// Sampling schedule.
    pub schedule: Schedule,
}

/// Float width of the lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// f32 lanes.
    F32,
    /// f64 lanes.
    F64,
}

impl Precision {
    /// `f32` or `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// A sweep that cannot run: names the flag, and the lane when the problem
/// lies in a swept value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A lane's parameters or start are invalid, through a swept value.
    #[error("lane {lane} ({coords}): {source}")]
    Lane {
        /// The lane index (the first axis varies fastest, as in [`SweepSpec::lane_index`]).
        lane: usize,
        /// The lane's swept values, `name = value` pairs ([`SweepSpec::describe_lane`]).
        coords: String,
        /// What is wrong with the value.
        source: ParamError,
    },
    /// A parameter or start every lane shares is invalid.
    #[error("{0}")]
    Params(ParamError),
    /// The schedule cannot run a lane through a swept value (w = 0 in a
    /// swept w without --period).
    #[error("lane {lane} ({coords}): {source}")]
    LaneSchedule {
        /// The lane index (the first axis varies fastest, as in [`SweepSpec::lane_index`]).
        lane: usize,
        /// The lane's swept values, `name = value` pairs ([`SweepSpec::describe_lane`]).
        coords: String,
        /// Why the schedule cannot run there.
        source: ScheduleError,
    },
    /// The schedule cannot run any lane.
    #[error("{0}")]
    Schedule(ScheduleError),
    /// A schedule size beyond what the engines count.
    #[error("{0}")]
    Size(#[from] limits::SizeError),
    /// More than two axes or an empty one.
    #[error("{0}")]
    Shape(String),
}

impl SweepSpec {
    /// A sweep of one parameter over `values` from the common start.
    pub fn one_param(
        base: Params,
        start: (f64, f64),
        param: Param,
        values: Vec<f64>,
        schedule: Schedule,
    ) -> Self {
        let axes = vec![AxisValues {
            axis: Axis::Param(param),
            values,
        }];
        SweepSpec::new(base, start, axes, schedule)
    }

    /// A sweep over `axes` (the first fastest), every lane from `start`,
    /// without Lyapunov exponents or tangents.
    pub fn new(base: Params, start: (f64, f64), axes: Vec<AxisValues>, schedule: Schedule) -> Self {
        SweepSpec {
            base,
            start,
            axes,
            starts: None,
            lyapunov: false,
            tangents: None,
            schedule,
        }
    }

    /// A two-parameter map: one lane per (value of `p1`, value of `p2`),
    /// the first fastest, every lane from `start`.
    pub fn two_params(
        base: Params,
        start: (f64, f64),
        (p1, v1): (Param, Vec<f64>),
        (p2, v2): (Param, Vec<f64>),
        schedule: Schedule,
    ) -> Self {
        let mut spec = SweepSpec::one_param(base, start, p1, v1, schedule);
        spec.axes.push(AxisValues {
            axis: Axis::Param(p2),
            values: v2,
        });
        spec
    }

    /// Number of lanes: the product of the axis lengths.
    pub fn lanes(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The axis indices of a lane.
    pub fn lane_index(&self, lane: usize) -> [usize; 2] {
        let n0 = self.axes.first().map_or(1, |a| a.values.len());
        [lane % n0, lane / n0]
    }

    /// Parameters and start of one lane.
    pub fn lane(&self, lane: usize) -> (Params, f64, f64) {
        let mut p = self.base;
        let (mut x0, mut y0) = self.start;
        let idx = self.lane_index(lane);
        for (a, &i) in self.axes.iter().zip(idx.iter()) {
            let v = a.values[i];
            match a.axis {
                Axis::Param(q) => p.set(q, v),
                Axis::X0 => x0 = v,
                Axis::Y0 => y0 = v,
            }
        }
        if let Some(starts) = &self.starts {
            (x0, y0) = starts[lane % starts.len()];
        }
        (p, x0, y0)
    }

    /// The axis values of one lane, in axis order.
    pub fn lane_coords(&self, lane: usize) -> Vec<f64> {
        let idx = self.lane_index(lane);
        self.axes
            .iter()
            .zip(idx.iter())
            .map(|(a, &i)| a.values[i])
            .collect()
    }

    /// Checks the shape, the schedule and every lane's parameters and
    /// start. A problem in a value every lane shares (a global flag) is
    /// named by its flag alone; one that comes from a swept value names the
    /// first bad lane and its coordinates.
    pub fn validate(&self) -> Result<(), SweepError> {
        self.check_shape()?;
        self.check_schedule()?;
        for lane in 0..self.lanes() {
            let (p, x0, y0) = self.lane(lane);
            p.validate_start(x0, y0).map_err(|source| {
                if source_axes(&source).iter().any(|a| self.varies(*a)) {
                    SweepError::Lane {
                        lane,
                        coords: self.describe_lane(lane),
                        source,
                    }
                } else {
                    SweepError::Params(source)
                }
            })?;
        }
        Ok(())
    }

    /// Whether `axis` differs between lanes (a sweep axis over it, or
    /// per-lane starts for x0 and y0).
    pub fn varies(&self, axis: Axis) -> bool {
        self.axes.iter().any(|a| a.axis == axis)
            || (self.starts.is_some() && matches!(axis, Axis::X0 | Axis::Y0))
    }

    /// At most two axes, none empty, at most [`limits::MAX_LANES`] lanes,
    /// one start per lane where per-lane starts are given.
    pub fn check_shape(&self) -> Result<(), SweepError> {
        if self.axes.len() > 2 {
            return Err(SweepError::Shape(format!(
                "{} sweep axes given; allowed: at most 2",
                self.axes.len()
            )));
        }
        if let Some(a) = self.axes.iter().find(|a| a.values.is_empty()) {
            return Err(SweepError::Shape(format!(
                "sweep axis {} has no values; allowed: N >= 1",
                a.axis.name()
            )));
        }
        let dims: Vec<u64> = self.axes.iter().map(|a| a.values.len() as u64).collect();
        let what = self
            .axes
            .iter()
            .map(|a| format!("{} x {}", a.values.len(), a.axis.name()))
            .collect::<Vec<_>>()
            .join(" by ");
        limits::check_lanes(&format!("a sweep of {what}"), &dims)?;
        if let Some(starts) = &self.starts
            && (starts.is_empty() || !self.lanes().is_multiple_of(starts.len()))
        {
            return Err(SweepError::Shape(format!(
                "{} per-lane starts for {} lanes; allowed: one per lane, or a set that repeats (its size dividing the lanes)",
                starts.len(),
                self.lanes()
            )));
        }
        if let Some(t) = &self.tangents
            && t.len() != self.lanes()
        {
            return Err(SweepError::Shape(format!(
                "{} per-lane tangent starts for {} lanes; allowed: one per lane",
                t.len(),
                self.lanes()
            )));
        }
        Ok(())
    }

    /// The schedule, for every lane: steps per period, --period, a period
    /// count the engines can count, and a sampling period for every lane
    /// with w = 0. Zero sampled periods are allowed (a transient-only run: no
    /// samples, no exponent); the subcommands ask for one themselves.
    pub fn check_schedule(&self) -> Result<(), SweepError> {
        let s = &self.schedule;
        // Steps and --period do not depend on the lane: checked with w > 0.
        s.validate(&Params {
            w: 1.0,
            ..self.base
        })
        .map_err(SweepError::Schedule)?;
        limits::check_periods("--transient + --samples", s.transient, s.samples)?;
        if s.user_period.is_some() {
            return Ok(());
        }
        match self.axes.iter().find(|a| a.axis == Axis::Param(Param::W)) {
            None if self.base.w == 0.0 => Err(SweepError::Schedule(ScheduleError::NoPeriod)),
            None => Ok(()),
            Some(axis) => match axis.values.iter().position(|&w| w == 0.0) {
                None => Ok(()),
                Some(i) => {
                    // The first lane with that w value.
                    let lane = if std::ptr::eq(axis, &self.axes[0]) {
                        i
                    } else {
                        i * self.axes[0].values.len()
                    };
                    Err(SweepError::LaneSchedule {
                        lane,
                        coords: self.describe_lane(lane),
                        source: ScheduleError::NoPeriod,
                    })
                }
            },
        }
    }

    /// What an engine checks before any lane of `range` runs: the shape,
    /// the schedule, and that `range` lies inside the sweep. Both engines
    /// call it, so a spec one refuses the other refuses too.
    pub fn check_runnable(&self, range: &Range<usize>) -> Result<(), EngineError> {
        let spec = |e: SweepError| EngineError::Spec(e.to_string());
        self.check_shape().map_err(spec)?;
        self.check_schedule().map_err(spec)?;
        if range.start > range.end || range.end > self.lanes() {
            return Err(EngineError::Spec(format!(
                "lane range {range:?} outside the sweep's {} lanes",
                self.lanes()
            )));
        }
        Ok(())
    }

    /// `f = 0.35` style description of a lane.
    pub fn describe_lane(&self, lane: usize) -> String {
        self.axes
            .iter()
            .zip(self.lane_coords(lane))
            .map(|(a, v)| format!("{} = {v}", a.axis.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Lane-steps of the whole sweep.
    pub fn lane_steps(&self) -> u64 {
        self.lanes() as u64 * self.schedule.total_steps()
    }
}

/// Which lanes an engine call runs: lanes `range` of `spec`, in
/// `precision`. What every [`LaneEngine`] method takes first.
#[derive(Clone, Debug)]
pub struct Lanes<'a> {
    /// The sweep the lanes belong to.
    pub spec: &'a SweepSpec,
    /// The lanes to run, in order.
    pub range: Range<usize>,
    /// The arithmetic they run in.
    pub precision: Precision,
}

impl<'a> Lanes<'a> {
    /// Lanes `range` of `spec`, in `precision`.
    pub fn new(spec: &'a SweepSpec, range: Range<usize>, precision: Precision) -> Self {
        Lanes {
            spec,
            range,
            precision,
        }
    }

    /// The same request for lanes `range` (a part of this one).
    pub fn part(&self, range: Range<usize>) -> Lanes<'a> {
        Lanes::new(self.spec, range, self.precision)
    }
}

/// What [`LaneEngine::summarise_lanes`] returns: a summary per lane of
/// the range, in order, or why none.
pub type Summaries = Result<Vec<crate::classify::LaneSummary>, EngineError>;

/// Something that runs lanes of a sweep: the GPU or the CPU. An engine
/// implements the methods that take [`Lanes`]; callers may use either
/// those or the provided [`LaneEngine::run`], [`LaneEngine::run_density`]
/// and [`LaneEngine::summarise`], which take the request's parts.
pub trait LaneEngine {
    /// What runs the lanes (`cpu (rayon, 2 threads)`, an adapter's name).
    fn describe(&self) -> String;

    /// Runs `lanes` to the end of the schedule, in order.
    fn run_lanes(&self, lanes: Lanes) -> EngineResult;

    /// [`LaneEngine::run_lanes`], also counting every sample of the lanes
    /// that end `ok` into `grid` (column: the lane's axis-0 value; row: x).
    /// Without `keep` the results come back without samples (a
    /// density-only sweep). This default bins on the host, running the
    /// lanes in parts whose samples fit the default chunk memory when they
    /// are not kept; the GPU bins on the device and then reads back no
    /// samples it is not asked for.
    fn density_lanes(&self, lanes: Lanes, grid: &mut DensityGrid, keep: bool) -> EngineResult {
        let part = if keep {
            lanes.range.len()
        } else {
            limits::chunk_lanes_in(
                limits::DEFAULT_CHUNK_MEMORY_MIB,
                lanes.spec.schedule.samples,
            )
        };
        in_parts(lanes.range.clone(), part, |range| {
            let mut results = self.run_lanes(lanes.part(range.clone()))?;
            for (lane, r) in range.zip(results.iter_mut()) {
                let param = lanes.spec.lane_coords(lane).first().copied();
                grid.add_lane(param.unwrap_or(f64::NAN), r);
                if !keep {
                    r.samples = Vec::new();
                }
            }
            Ok(results)
        })
    }

    /// Runs `lanes` and returns only each lane's summary (its period found
    /// with `tol` over the schedule's samples, time shares, episodes,
    /// status: [`LaneSummary::new`]), counting the samples into `grid` as
    /// [`LaneEngine::density_lanes`] does. For sweeps whose lanes are
    /// written as summaries alone. This default summarises on the host
    /// ([`summarise_on_host`]); the GPU classifies on the device and reads
    /// back a record per lane.
    ///
    /// [`LaneSummary::new`]: crate::classify::LaneSummary::new
    fn summarise_lanes(&self, lanes: Lanes, tol: &PeriodTolerance, grid: GridRef) -> Summaries {
        summarise_on_host(self, lanes, tol, grid)
    }

    /// What the engine did so far (over its lifetime; zero where it does
    /// not count, as on the CPU path, which has no device to meet).
    fn stats(&self) -> EngineStats {
        EngineStats::default()
    }

    /// Runs lanes `range` of `spec` in `precision`: [`LaneEngine::run_lanes`].
    fn run(&self, spec: &SweepSpec, range: Range<usize>, precision: Precision) -> EngineResult {
        self.run_lanes(Lanes::new(spec, range, precision))
    }

    /// [`LaneEngine::density_lanes`] of lanes `range` of `spec` in `precision`.
    fn run_density(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        grid: &mut DensityGrid,
        keep_samples: bool,
    ) -> EngineResult {
        self.density_lanes(Lanes::new(spec, range, precision), grid, keep_samples)
    }

    /// [`LaneEngine::summarise_lanes`] of lanes `range` of `spec` in `precision`.
    fn summarise(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        tol: &PeriodTolerance,
        grid: GridRef<'_>,
    ) -> Summaries {
        self.summarise_lanes(Lanes::new(spec, range, precision), tol, grid)
    }
}

/// The density grid a summary run counts samples into, if any.
pub type GridRef<'a> = Option<&'a mut DensityGrid>;

/// `f` over `range` in consecutive parts of at most `part` lanes (one
/// call for an empty range), the results joined in order.
pub fn in_parts<T>(
    range: Range<usize>,
    part: usize,
    mut f: impl FnMut(Range<usize>) -> Result<Vec<T>, EngineError>,
) -> Result<Vec<T>, EngineError> {
    if range.is_empty() {
        return f(range);
    }
    let mut out = Vec::with_capacity(range.len());
    let mut start = range.start;
    while start < range.end {
        let end = start.saturating_add(part.max(1)).min(range.end);
        out.extend(f(start..end)?);
        start = end;
    }
    Ok(out)
}

/// [`LaneEngine::summarise`] on the host: `engine` runs the lanes with
/// their samples, in parts whose samples fit the default chunk memory, and
/// each lane is summarised by [`host_summary`].
pub fn summarise_on_host<E: LaneEngine + ?Sized>(
    engine: &E,
    lanes: Lanes<'_>,
    tol: &PeriodTolerance,
    mut grid: GridRef<'_>,
) -> Summaries {
    let samples = lanes.spec.schedule.samples;
    let part = limits::chunk_lanes_in(limits::DEFAULT_CHUNK_MEMORY_MIB, samples);
    in_parts(lanes.range.clone(), part, |range| {
        let part = lanes.part(range);
        let results = match grid.as_deref_mut() {
            Some(g) => engine.density_lanes(part, g, true)?,
            None => engine.run_lanes(part)?,
        };
        Ok(results
            .iter()
            .map(|r| host_summary(r, samples, tol))
            .collect())
    })
}

/// A lane's summary on the host, as a sweep's summary rows give it.
pub fn host_summary(
    r: &LaneResult,
    sampled_periods: u32,
    tol: &crate::classify::PeriodTolerance,
) -> crate::classify::LaneSummary {
    crate::classify::LaneSummary::new(&r.samples, &r.stats, r.status(), sampled_periods, tol)
}

/// What an engine did to run its lanes, summed over its calls: how the
/// work was cut and how often the host and the device met. A run reports
/// the difference of two readings ([`EngineStats::since`]) in its manifest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EngineStats {
    /// Calls of [`LaneEngine::run`] or [`LaneEngine::run_density`].
    pub calls: u64,
    /// Chunks of lanes run on the device (a recomputed chunk counts again).
    pub chunks: u64,
    /// Compute dispatches (init, advance and bin passes).
    pub dispatches: u64,
    /// Queue submissions.
    pub submits: u64,
    /// Times the host blocked until the device finished queued work.
    pub blocking_waits: u64,
    /// Bytes written from the host to device buffers.
    pub bytes_uploaded: u64,
    /// Bytes copied from device buffers back to the host.
    pub bytes_read_back: u64,
}

impl EngineStats {
    /// What happened between `earlier` and this reading.
    pub fn since(&self, earlier: &EngineStats) -> EngineStats {
        EngineStats {
            calls: self.calls - earlier.calls,
            chunks: self.chunks - earlier.chunks,
            dispatches: self.dispatches - earlier.dispatches,
            submits: self.submits - earlier.submits,
            blocking_waits: self.blocking_waits - earlier.blocking_waits,
            bytes_uploaded: self.bytes_uploaded - earlier.bytes_uploaded,
            bytes_read_back: self.bytes_read_back - earlier.bytes_read_back,
        }
    }

    /// The sum of two readings (engines that split one run).
    pub fn plus(&self, other: &EngineStats) -> EngineStats {
        EngineStats {
            calls: self.calls + other.calls,
            chunks: self.chunks + other.chunks,
            dispatches: self.dispatches + other.dispatches,
            submits: self.submits + other.submits,
            blocking_waits: self.blocking_waits + other.blocking_waits,
            bytes_uploaded: self.bytes_uploaded + other.bytes_uploaded,
            bytes_read_back: self.bytes_read_back + other.bytes_read_back,
        }
    }
}

/// What an engine returns: every lane of the range, in order, or why none.
pub type EngineResult = Result<Vec<LaneResult>, EngineError>;

/// An error of any layer, boxed: the cause an [`EngineError`] keeps from a
/// module this one does not depend on (the GPU's `GpuError`).
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A failure of an engine while running lanes.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The sweep cannot run as given (checked before any lane runs).
    #[error("sweep cannot run: {0}")]
    Spec(String),
    /// The precision is not available on this engine.
    #[error("precision {0} is not available on {1}")]
    Precision(&'static str, String),
    /// The GPU failed: its `crate::gpu::GpuError` kept whole (get it back
    /// with `downcast_ref`), or the runner's own message. Boxed because
    /// `gpu` depends on this module (`LaneEngine`, `SweepSpec`), so naming
    /// `GpuError` here would make the two import each other.
    #[error("GPU: {0}")]
    Gpu(#[source] BoxError),
}

impl EngineError {
    /// Whether the engine refused the sweep before running it (bad input,
    /// not a failure).
    pub fn is_input(&self) -> bool {
        matches!(self, EngineError::Spec(_))
    }

    /// A GPU failure from an error (kept as the source) or a message.
    pub fn gpu(e: impl Into<BoxError>) -> Self {
        EngineError::Gpu(e.into())
    }
}

/// The native CPU path: the reference integrator on rayon, groups of
/// interleaved lanes per task, in f64 (the reference itself) or in f32 (the
/// same algorithm in f32 arithmetic, as f32 GPU lanes run it).
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuEngine;

impl LaneEngine for CpuEngine {
    fn describe(&self) -> String {
        format!(
            "cpu (reference integrator, {} threads)",
            rayon::current_num_threads()
        )
    }

    fn run_lanes(&self, lanes: Lanes) -> EngineResult {
        use rayon::prelude::*;
        let Lanes {
            spec,
            range,
            precision,
        } = lanes;
        spec.check_runnable(&range)?;
        let tangents = spec.tangents.as_ref().map(|t| &t[range.clone()]);
        let lanes: Vec<(Params, LaneState)> = range
            .map(|lane| {
                let (p, x0, y0) = spec.lane(lane);
                (p, LaneState::start(&p, x0, y0))
            })
            .collect();
        // Groups of lanes per task: enough to interleave, small enough to balance.
        let group_lanes = 4 * crate::integrate::INTERLEAVE;
        Ok(lanes
            .par_chunks(group_lanes)
            .enumerate()
            .flat_map_iter(|(g, group)| {
                let opts = LaneOptions {
                    lyapunov: spec.lyapunov,
                    ..LaneOptions::default()
                };
                let sched = &spec.schedule;
                let at = g * group_lanes;
                let done = match (precision, tangents) {
                    (Precision::F32, None) => run_lanes_in::<f32>(group, sched, opts),
                    (Precision::F64, None) => run_lanes_in::<f64>(group, sched, opts),
                    (Precision::F32, Some(t)) => {
                        run_tangent_lanes_in::<f32>(group, &t[at..at + group.len()], sched)
                    }
                    (Precision::F64, Some(t)) => {
                        run_tangent_lanes_in::<f64>(group, &t[at..at + group.len()], sched)
                    }
                };
                crate::sweep::progress::report_lane_steps(
                    group.len() as u64 * spec.schedule.total_steps(),
                );
                done
            })
            .collect())
    }
}

/// The axes a parameter error depends on: a swept one among them makes the
/// error a lane's, not a flag's.
fn source_axes(e: &ParamError) -> Vec<Axis> {
    let of_flag = |flag: &str| match flag {
        "x0" => Some(Axis::X0),
        "y0" => Some(Axis::Y0),
        f => Param::parse(f).map(Axis::Param),
    };
    match e {
        ParamError::NotFinite { flag, .. } => of_flag(flag).into_iter().collect(),
        // mu_k is checked against mu_s too.
        ParamError::OutOfRange { flag, .. } if *flag == "mu-k" => {
            vec![Axis::Param(Param::MuK), Axis::Param(Param::MuS)]
        }
        ParamError::OutOfRange { flag, .. } => of_flag(flag).into_iter().collect(),
        ParamError::NoContactAtStart { .. } => {
            vec![Axis::X0, Axis::Param(Param::Alpha), Axis::Param(Param::G1)]
        }
    }
}
