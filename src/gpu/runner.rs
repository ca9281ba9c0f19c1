//! The chunked lane runner: uploads a sweep descriptor (not per-lane
//! parameter copies), runs the lanes in chunks that fit the adapter's buffer
//! limits, dispatch after dispatch until the schedule ends, and reads back
//! state and samples per chunk.

use super::buffers::*;
use super::classify::{SummaryLane, SummaryReader};
use super::context::GpuContext;
use super::decode::{begin_readback, finish_readback};
use super::dispatch::{DispatchLimits, DispatchPlan};
use super::error::{Decoded, GpuError};
use super::layout::{DENSITY_FAILED, DENSITY_STORE, DENSITY_STREAM, STATE_REALS, STATE_WORDS};
use super::pipeline::{PipelineKey, Pipelines, WORKGROUP_SIZE, forcing_table_for};
use crate::classify::PeriodTolerance;
use crate::integrate::{LaneResult, Status};
use crate::sweep::density::DensityGrid;
use crate::sweep::{
    EngineError, EngineResult, EngineStats, GridRef, LaneEngine, Lanes, Precision, Summaries,
    SweepSpec,
};
use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Options of one GPU run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// Event-driven kernel (the real algorithm). `false` runs the smooth
    /// benchmark kernel: slip with the sign of the current side, no event
    /// location, no stick; its numbers are not the model's.
    pub events: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { events: true }
    }
}

/// Times a run recomputes a chunk whose kernel passes were cut (each time
/// with half the loop passes per dispatch) before it reports the cut.
const MAX_CUT_RETRIES: u32 = 4;
/// Most samples per lane in f32: the kernel stores a sample's mode and
/// index j as one real, mode + 4 j, exact in f32 below 2^24.
pub const MAX_F32_SAMPLES: u32 = 1 << 22;
/// Runs sweep lanes on a GPU adapter; implements [`LaneEngine`].
#[derive(Clone, Debug)]
pub struct GpuEngine {
    ctx: Arc<GpuContext>,
    max_chunk_lanes: Option<usize>,
    steps_per_dispatch: Option<u64>,
    iterations_per_dispatch: Option<u64>,
    classify_passes: Option<u64>,
    dispatch_seconds: Option<f64>,
    test_cut_at: Option<u32>,
    forcing_table: Option<bool>,
    retried: Arc<AtomicU64>,
    descriptor: Arc<DescriptorCache>,
}

impl GpuEngine {
    /// An engine on `ctx`.
    pub fn new(ctx: Arc<GpuContext>) -> Self {
        GpuEngine {
            ctx,
            max_chunk_lanes: None,
            steps_per_dispatch: None,
            iterations_per_dispatch: None,
            classify_passes: None,
            dispatch_seconds: None,
            test_cut_at: None,
            forcing_table: None,
            retried: Arc::default(),
            descriptor: Arc::default(),
        }
    }

    /// Caps the kernel's loop passes per subgroup per dispatch below the
    /// default (tests make the cap bind with it; at or below the worst
    /// step, 1145 passes, no lane can progress and the run fails). The
    /// classify pass of [`GpuEngine::run_summaries`] takes the same cap.
    pub fn with_iterations_per_dispatch(mut self, n: u64) -> Self {
        self.iterations_per_dispatch = Some(n.max(1));
        self
    }

    /// Caps the classify pass's loop passes per lane per dispatch (one
    /// sample or one pair of samples each) below the default, so that
    /// lanes resume across dispatches, or run out of them and are left to
    /// the host (tests).
    pub fn with_classify_passes_per_dispatch(mut self, n: u64) -> Self {
        self.classify_passes = Some(n.max(1));
        self
    }

    /// Sets the seconds a dispatch should take once the first of a chunk
    /// has been timed (default 20 ms; its steps then grow to take that
    /// long, within the loop-pass cap). Tests make dispatches grow on a
    /// software adapter with it.
    pub fn with_dispatch_seconds(mut self, secs: f64) -> Self {
        self.dispatch_seconds = Some(secs);
        self
    }

    /// Test hook: every kernel pass ends without its clean exit once its
    /// subgroup made `n` loop passes, as a driver's loop limit would (0:
    /// off; default: `SDSWEEP_TEST_CUT_AT`, else off). The runner must see
    /// it and recompute or fail, never return the cut lanes.
    pub fn with_test_cut_at(mut self, n: u32) -> Self {
        self.test_cut_at = Some(n);
        self
    }

    /// Chooses how the kernel gets each aligned step's forcing: from a
    /// (cos, sin) table the host computes in f64 and appends to the sweep
    /// descriptor (`true`), or by the kernel's exact octant reduction
    /// (`false`). Default: `SDSWEEP_FORCING_TABLE` (1 or 0) where set,
    /// else [`forcing_table_for`] the adapter's device type (the table on
    /// GPUs, the reduction on CPU adapters). Both give the reference's
    /// numbers within the lane precision; tests and benches force either.
    pub fn with_forcing_table(mut self, on: bool) -> Self {
        self.forcing_table = Some(on);
        self
    }

    /// Whether this engine's kernels read the forcing table (see
    /// [`GpuEngine::with_forcing_table`]).
    pub fn forcing_table(&self) -> bool {
        self.forcing_table
            .or_else(forcing_table_env)
            .unwrap_or_else(|| forcing_table_for(self.ctx.adapter_info().device_type))
    }

    /// Chunks this engine recomputed because their kernel passes were cut
    /// (see [`GpuError::Cut`]), over its lifetime.
    pub fn retried_chunks(&self) -> u64 {
        self.retried.load(Ordering::Relaxed)
    }

    /// Caps the lanes of one chunk below what the buffer limits allow (tests
    /// force tiny chunks with it).
    pub fn with_max_chunk_lanes(mut self, n: usize) -> Self {
        self.max_chunk_lanes = Some(n.max(1));
        self
    }

    /// Sets the most aligned steps one dispatch takes per lane (default: a
    /// lane-step budget; on software adapters the kernel's loop bound may
    /// end a dispatch sooner).
    pub fn with_steps_per_dispatch(mut self, n: u64) -> Self {
        self.steps_per_dispatch = Some(n.max(1));
        self
    }

    /// The context.
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }

    /// Lanes of one chunk for this schedule and precision (without
    /// Lyapunov exponents): the largest count whose buffers fit the storage
    /// binding and buffer size limits.
    pub fn chunk_lanes(&self, samples: u32, precision: Precision) -> usize {
        self.chunk_lanes_with(samples, precision, false)
    }

    /// [`GpuEngine::chunk_lanes`], for lanes with or without a tangent.
    pub fn chunk_lanes_with(&self, samples: u32, precision: Precision, lyapunov: bool) -> usize {
        let rs = real_size(precision) as u64;
        let per_lane = [
            STATE_REALS as u64 * rs,
            STATE_WORDS as u64 * 4,
            u64::from(sample_reals(lyapunov)) * u64::from(samples) * rs,
        ];
        let n = chunk_lanes_within(self.ctx.limits(), per_lane);
        self.max_chunk_lanes.map_or(n, |m| m.min(n))
    }

    /// Runs lanes `range` of `spec` with `opts`.
    pub fn run_with(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        opts: RunOptions,
    ) -> EngineResult {
        let mut reader = LaneReader { keep_samples: true };
        self.run_inner(spec, range, precision, opts, None, &mut reader)
    }

    /// Runs lanes `range` of `spec` and classifies each on the device
    /// (`shaders/classify.wgsl`): per lane the [`LaneSummary`] that
    /// [`LaneResult::summary`] gives on the host with `tol` and the
    /// schedule's samples (period, stick and above-belt fractions, stick
    /// episodes per sampled period, final status), equal field for field.
    /// Only a 64-byte record per lane comes back, and the samples of the
    /// lanes the device could not decide exactly (see
    /// [`SummaryLane::host_classified`]), which the host classifies itself.
    ///
    /// Lanes with Lyapunov exponents or Floquet tangents
    /// ([`SweepSpec::tangents`]) are refused ([`EngineError::Spec`]): the
    /// exponent and the tangent's log growth are sums of f64 logarithms of
    /// every sample's growth, taken on the host; run them with
    /// [`LaneEngine::run`].
    ///
    /// [`LaneSummary`]: crate::classify::LaneSummary
    pub fn run_summaries(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        tol: &PeriodTolerance,
    ) -> Result<Vec<SummaryLane>, EngineError> {
        self.summaries_into(spec, range, precision, tol, None)
    }

    /// [`GpuEngine::run_summaries`], also counting the lanes' samples into
    /// `grid` (the bin pass reads the stored samples the classify pass reads).
    fn summaries_into(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        tol: &PeriodTolerance,
        grid: Option<&mut DensityGrid>,
    ) -> Result<Vec<SummaryLane>, EngineError> {
        if carries_tangent(spec) {
            return Err(EngineError::Spec(
                "device summaries carry no Lyapunov exponent nor Floquet tangent (they need every sample's growth on the host); run the lanes with samples".into(),
            ));
        }
        let passes = self.classify_passes.or(self.iterations_per_dispatch);
        let mut reader = SummaryReader::new(&self.ctx, *tol, passes);
        self.run_inner(
            spec,
            range,
            precision,
            RunOptions::default(),
            grid.map(|g| (g, DENSITY_STORE)),
            &mut reader,
        )
    }

    /// [`GpuEngine::run_with`] with what `reader` takes from each chunk, and
    /// with a density grid: after each chunk a bin pass counts its finished
    /// lanes' samples on the device.
    fn run_inner<R: ChunkReader>(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        opts: RunOptions,
        mut density: Option<(&mut DensityGrid, u32)>,
        reader: &mut R,
    ) -> Result<Vec<R::Lane>, EngineError> {
        self.check_run(spec, &range, precision)?;
        self.ctx.count(|s| s.calls += 1);
        if range.is_empty() {
            return Ok(Vec::new());
        }
        let forcing_table = self.forcing_table();
        let pipelines = self.ctx.pipelines(PipelineKey {
            precision,
            events: opts.events,
            lyapunov: carries_tangent(spec),
            subgroups: self.ctx.supports_subgroups(),
            test_cut_at: self.test_cut_at.unwrap_or_else(test_cut_at),
            forcing_table,
            stream_density: density.as_ref().is_some_and(|(_, m)| *m == DENSITY_STREAM),
        })?;
        self.ctx.take_errors();
        let shared = SharedBuffers::new(
            &self.ctx,
            spec,
            precision,
            &range,
            density.as_ref().map(|(g, mode)| (&**g, *mode)),
            forcing_table,
            &self.descriptor,
        )?;
        let run = ChunkRun {
            ctx: &self.ctx,
            spec,
            shared: &shared,
            pipelines: &pipelines,
            precision,
            streamed: density.as_ref().is_some_and(|(_, m)| *m == DENSITY_STREAM),
        };
        let out = self.run_chunks(&run, range, reader)?;
        if let Some((grid, _)) = density.as_mut() {
            self.read_density(&shared, grid)?;
        }
        Ok(out)
    }

    /// A density-only run ([`LaneEngine::run_density`] without samples):
    /// each sample is counted into the grid as it is taken, so the chunks
    /// hold no sample buffer and are as large as the lane state allows.
    /// The lanes that took samples and then left the model's domain were
    /// counted but must not be (the grid counts the lanes that end ok):
    /// they run again with their samples stored and a bin pass that counts
    /// only them, and those counts are taken away. A chunk cut by the
    /// driver cannot be recounted in a streamed grid: the run then starts
    /// over with stored samples.
    fn run_density_streamed(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        grid: &mut DensityGrid,
    ) -> EngineResult {
        let mut reader = LaneReader {
            keep_samples: false,
        };
        let opts = RunOptions::default();
        let mut streamed = grid.empty_like();
        let results = match self.run_inner(
            spec,
            range.clone(),
            precision,
            opts,
            Some((&mut streamed, DENSITY_STREAM)),
            &mut reader,
        ) {
            Err(e) if is_cut(&e) => {
                return self.run_inner(
                    spec,
                    range,
                    precision,
                    opts,
                    Some((grid, DENSITY_STORE)),
                    &mut reader,
                );
            }
            r => r?,
        };
        let transient = u64::from(spec.schedule.transient);
        let counted_then_failed =
            |r: &LaneResult| r.status() != Status::Ok && r.final_state.period > transient;
        for failed in lane_runs(&results, counted_then_failed, FAILED_RUN_GAP) {
            let mut extra = grid.empty_like();
            self.run_inner(
                spec,
                range.start + failed.start..range.start + failed.end,
                precision,
                opts,
                Some((&mut extra, DENSITY_FAILED)),
                &mut reader,
            )?;
            streamed.subtract(&extra).map_err(EngineError::gpu)?;
        }
        grid.add_counts(&streamed.counts, &streamed.stuck);
        Ok(results)
    }

    /// The CPU engine's checks (shape, schedule, lane range), then what
    /// the device and the kernel's counters allow, before any lane runs.
    fn check_run(
        &self,
        spec: &SweepSpec,
        range: &Range<usize>,
        precision: Precision,
    ) -> Result<(), EngineError> {
        spec.check_runnable(range)?;
        if precision == Precision::F64 && !self.ctx.supports_f64() {
            return Err(EngineError::Precision("f64", self.ctx.describe()));
        }
        if range.is_empty() {
            return Ok(());
        }
        let sched = &spec.schedule;
        if precision == Precision::F32 && sched.samples > MAX_F32_SAMPLES {
            return Err(EngineError::gpu(format!(
                "{} samples per lane; allowed in f32 on a GPU: at most {MAX_F32_SAMPLES}",
                sched.samples
            )));
        }
        let periods = sched.total_periods();
        if periods >= u64::from(u32::MAX) || sched.steps_per_period == 0 {
            return Err(EngineError::gpu(format!(
                "schedule of {periods} periods x {} steps does not fit the kernel's u32 counters",
                sched.steps_per_period
            )));
        }
        Ok(())
    }

    /// Runs `range` chunk by chunk. Two sets of chunk buffers are used in
    /// turn: a chunk's results are copied out and decoded on the host while
    /// the next chunk runs. A chunk whose kernel passes were cut runs again
    /// (see [`CutRetry`]); `out` holds the lanes before it.
    fn run_chunks<R: ChunkReader>(
        &self,
        run: &ChunkRun,
        range: Range<usize>,
        reader: &mut R,
    ) -> Result<Vec<R::Lane>, EngineError> {
        let spec = run.spec;
        let chunk =
            self.chunk_lanes_with(run.stored_samples(), run.precision, carries_tangent(spec));
        let mut retry = CutRetry {
            // A streamed grid has counted a cut chunk's samples already.
            counted: run.streamed,
            ..CutRetry::default()
        };
        let mut slots: [Option<ChunkBuffers>; 2] = [None, None];
        let mut pending: Option<R::Pending> = None;
        let mut out = Vec::with_capacity(range.len());
        let mut start = range.start;
        let mut slot = 0;
        loop {
            if start >= range.end {
                let Some(rb) = pending.take() else { break };
                match finish(run, reader, &slots, rb) {
                    Ok(lanes) => {
                        out.extend(lanes);
                        break;
                    }
                    Err(e) => {
                        start = retry.after(e, &self.retried)?;
                        continue;
                    }
                }
            }
            let count = chunk.min(range.end - start);
            if slots[slot].as_ref().is_none_or(|b| b.lanes < count) {
                slots[slot] = Some(ChunkBuffers::new(
                    &self.ctx,
                    count,
                    run.stored_samples(),
                    sample_reals(carries_tangent(spec)),
                    run.precision,
                    reader.full_readback(),
                )?);
            }
            let b = slot_buffers(&slots, slot)?;
            let previous = pending.take();
            let ran = self.run_chunk(run, b, start - range.start, count, retry.cap_shift, || {
                if let Some(rb) = previous {
                    out.extend(finish(run, reader, &slots, rb)?);
                    retry.tries = 0;
                }
                Ok(())
            });
            if let Err(e) = ran {
                // The previous chunk was cut (its readback runs inside this
                // chunk's first batch): this chunk's queued work is
                // abandoned and both run again.
                start = retry.after(e, &self.retried)?;
                continue;
            }
            let at = ChunkAt {
                buffers: b,
                slot,
                start,
                count,
            };
            pending = Some(reader.begin(run, at)?);
            let errors = self.ctx.take_errors();
            if !errors.is_empty() {
                return Err(EngineError::gpu(errors.join("; ")));
            }
            start += count;
            slot ^= 1;
        }
        Ok(out)
    }

    /// Runs one chunk (lanes `offset..offset + count` of the run's range)
    /// to the end of the schedule, then bins its samples when the run has a
    /// density grid; `after_first_submit` runs once the chunk's first batch
    /// is queued.
    fn run_chunk(
        &self,
        run: &ChunkRun,
        b: &ChunkBuffers,
        offset: usize,
        count: usize,
        cap_shift: u32,
        after_first_submit: impl FnOnce() -> Result<(), GpuError>,
    ) -> Result<(), GpuError> {
        let limits = DispatchLimits {
            steps: self.steps_per_dispatch,
            iterations: self.iterations_per_dispatch,
            seconds: self.dispatch_seconds,
        };
        let sched = &run.spec.schedule;
        let plan = DispatchPlan::new(&self.ctx, count, sched.total_steps(), limits, cap_shift)?;
        let (bind, uniforms) = plan.upload(&self.ctx, run.shared, b, run.pipelines, offset)?;
        plan.run(
            &self.ctx,
            b,
            (&bind, uniforms),
            run.pipelines,
            after_first_submit,
        )?;
        if run.shared.binning {
            plan.bin(&self.ctx, &bind, run.pipelines, sched.samples);
        }
        Ok(())
    }

    /// Adds the run's device density grid into `grid`.
    fn read_density(&self, shared: &SharedBuffers, grid: &mut DensityGrid) -> Result<(), GpuError> {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&read_buffer(
            &self.ctx,
            &shared.density,
            (2 * grid.nx * grid.ny * 4) as u64,
        )?);
        let (counts, stuck) = words.split_at(grid.nx * grid.ny);
        grid.add_counts(counts, stuck);
        Ok(())
    }
}

/// The most lanes of one chunk whose buffers fit `limits`, given each
/// lane's bytes in the three per-lane buffers (state reals, state words,
/// samples): each buffer within the storage binding and buffer size, the
/// readback buffer that holds a copy of all three within the buffer size,
/// and the workgroups within one 2-D dispatch.
fn chunk_lanes_within(limits: &wgpu::Limits, per_lane: [u64; 3]) -> usize {
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let widest = per_lane.into_iter().max().unwrap_or(1).max(1);
    let readback = per_lane.iter().sum::<u64>().max(1);
    let dim = u64::from(limits.max_compute_workgroups_per_dimension).max(1);
    let by_dispatch = dim
        .saturating_mul(dim)
        .saturating_mul(u64::from(WORKGROUP_SIZE));
    (binding / widest)
        .min(limits.max_buffer_size / readback)
        .min(by_dispatch)
        .min(u64::from(u32::MAX / 2))
        .max(1) as usize
}

/// What every chunk of one run shares.
pub(super) struct ChunkRun<'a> {
    pub(super) ctx: &'a GpuContext,
    pub(super) spec: &'a SweepSpec,
    pub(super) shared: &'a SharedBuffers,
    pub(super) pipelines: &'a Pipelines,
    pub(super) precision: Precision,
    /// A streamed density run: samples are counted as they are taken, and
    /// the chunk buffers hold none.
    pub(super) streamed: bool,
}

impl ChunkRun<'_> {
    /// Samples per lane the chunk buffers hold.
    pub(super) fn stored_samples(&self) -> u32 {
        if self.streamed {
            0
        } else {
            self.spec.schedule.samples
        }
    }
}

/// Lanes between two runs of lanes to recompute that one run covers
/// instead (a recomputed lane costs less than another engine call).
const FAILED_RUN_GAP: usize = 4096;

/// The ranges (indices into `lanes`) that cover every lane `pick` holds
/// for, runs closer than `gap` lanes joined.
fn lane_runs<T>(lanes: &[T], pick: impl Fn(&T) -> bool, gap: usize) -> Vec<Range<usize>> {
    let mut runs: Vec<Range<usize>> = Vec::new();
    for i in (0..lanes.len()).filter(|&i| pick(&lanes[i])) {
        match runs.last_mut() {
            Some(r) if i - r.end < gap => r.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    runs
}

/// Whether `e` is a chunk cut by the driver ([`GpuError::Cut`]).
fn is_cut(e: &EngineError) -> bool {
    match e {
        EngineError::Gpu(b) => matches!(b.downcast_ref::<GpuError>(), Some(GpuError::Cut { .. })),
        _ => false,
    }
}

/// What a run takes from each finished chunk: [`LaneResult`]s from its
/// state and samples ([`LaneReader`]), or device summaries
/// ([`SummaryReader`]).
pub(super) trait ChunkReader {
    /// One lane's result.
    type Lane;
    /// A chunk's results on their way to the host.
    type Pending;
    /// Whether the chunk buffers need a readback buffer for their state and
    /// samples.
    fn full_readback(&self) -> bool;
    /// Queues what the finished chunk `at` needs (passes, copies) and the
    /// map; does not wait.
    fn begin(&mut self, run: &ChunkRun, at: ChunkAt) -> Result<Self::Pending, GpuError>;
    /// The slot a pending chunk was read from.
    fn slot(p: &Self::Pending) -> usize;
    /// Waits for a pending chunk and decodes its lanes; a cut chunk is
    /// refused whole ([`GpuError::Cut`]).
    fn finish(&self, run: &ChunkRun, b: &ChunkBuffers, p: Self::Pending) -> Decoded<Self::Lane>;
}

/// Every lane's [`LaneResult`], its samples only with `keep_samples` (not in
/// a density-only run).
struct LaneReader {
    keep_samples: bool,
}

impl ChunkReader for LaneReader {
    type Lane = LaneResult;
    type Pending = Readback;

    fn full_readback(&self) -> bool {
        true
    }

    fn begin(&mut self, run: &ChunkRun, at: ChunkAt) -> Result<Readback, GpuError> {
        Ok(begin_readback(run.ctx, run.spec, at, self.keep_samples))
    }

    fn slot(p: &Readback) -> usize {
        p.slot
    }

    fn finish(&self, run: &ChunkRun, b: &ChunkBuffers, rb: Readback) -> Decoded<LaneResult> {
        finish_readback(run.ctx, run.spec, b, rb, run.precision)
    }
}

/// Waits for a chunk's readback and decodes its lanes.
fn finish<R: ChunkReader>(
    run: &ChunkRun,
    reader: &R,
    slots: &[Option<ChunkBuffers>; 2],
    p: R::Pending,
) -> Decoded<R::Lane> {
    let b = slot_buffers(slots, R::slot(&p))?;
    reader.finish(run, b, p)
}

fn slot_buffers(slots: &[Option<ChunkBuffers>; 2], slot: usize) -> Result<&ChunkBuffers, GpuError> {
    slots[slot]
        .as_ref()
        .ok_or_else(|| GpuError::Runtime("no buffers".into()))
}

/// A chunk whose kernel passes were cut runs again, with half the loop
/// passes per dispatch each time (its lanes then stop on step boundaries
/// before the cut), at most MAX_CUT_RETRIES times in a row; later chunks
/// keep the smaller dispatches (a driver that cut once will again).
#[derive(Default)]
struct CutRetry {
    cap_shift: u32,
    tries: u32,
    /// A cut is final: the chunk's work counted already (a streamed grid).
    counted: bool,
}

impl CutRetry {
    /// The lane to run again from after `e`, or `e` when it is not a cut
    /// or the retries are spent.
    fn after(&mut self, e: GpuError, retried: &AtomicU64) -> Result<usize, EngineError> {
        match e {
            GpuError::Cut { first, .. } if self.tries < MAX_CUT_RETRIES && !self.counted => {
                self.tries += 1;
                self.cap_shift = (self.cap_shift + 1).min(16);
                retried.fetch_add(1, Ordering::Relaxed);
                Ok(first)
            }
            e => Err(EngineError::from(e)),
        }
    }
}

impl LaneEngine for GpuEngine {
    /// The adapter's name, backend and type ([`GpuContext::describe`]).
    fn describe(&self) -> String {
        self.ctx.describe()
    }

    fn run_lanes(&self, lanes: Lanes) -> EngineResult {
        self.run_with(
            lanes.spec,
            lanes.range,
            lanes.precision,
            RunOptions::default(),
        )
    }

    fn density_lanes(&self, lanes: Lanes, grid: &mut DensityGrid, keep: bool) -> EngineResult {
        if !keep && lanes.spec.tangents.is_none() {
            return self.run_density_streamed(lanes.spec, lanes.range, lanes.precision, grid);
        }
        // A Floquet pass's log growth is a sum over its samples' growth on
        // the host: its samples are stored and read back, then dropped when
        // not asked for.
        let mut reader = LaneReader { keep_samples: true };
        let opts = RunOptions::default();
        let store = Some((grid, DENSITY_STORE));
        let mut results = self.run_inner(
            lanes.spec,
            lanes.range,
            lanes.precision,
            opts,
            store,
            &mut reader,
        )?;
        if !keep {
            results.iter_mut().for_each(|r| r.samples = Vec::new());
        }
        Ok(results)
    }

    /// Classified on the device ([`GpuEngine::run_summaries`]), the density
    /// grid binned from the stored samples before they are classified;
    /// lanes with Lyapunov exponents or Floquet tangents are summarised on
    /// the host.
    fn summarise_lanes(&self, lanes: Lanes, tol: &PeriodTolerance, grid: GridRef) -> Summaries {
        if carries_tangent(lanes.spec) {
            return crate::sweep::summarise_on_host(self, lanes, tol, grid);
        }
        let summaries = self.summaries_into(lanes.spec, lanes.range, lanes.precision, tol, grid)?;
        Ok(summaries.into_iter().map(|s| s.summary).collect())
    }

    /// What every engine on this engine's context did so far.
    fn stats(&self) -> EngineStats {
        self.ctx.stats()
    }
}

/// `SDSWEEP_FORCING_TABLE`: 1 forces the forcing table, 0 the octant
/// reduction, on every engine without [`GpuEngine::with_forcing_table`]
/// (`sdsweep bench` measures either path with it); anything else is unset.
fn forcing_table_env() -> Option<bool> {
    match std::env::var("SDSWEEP_FORCING_TABLE").ok()?.as_str() {
        "1" => Some(true),
        "0" => Some(false),
        _ => None,
    }
}

/// The kernel's test hook `TEST_CUT_AT` (0: off), from
/// `SDSWEEP_TEST_CUT_AT`: every kernel pass then ends without its clean
/// exit after that many loop passes, as a driver's loop limit would.
fn test_cut_at() -> u32 {
    std::env::var("SDSWEEP_TEST_CUT_AT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_of_lanes_to_recompute_cover_every_pick_and_join_close_ones() {
        let picked =
            |v: &[usize], n: usize| -> Vec<bool> { (0..n).map(|i| v.contains(&i)).collect() };
        let lanes = picked(&[2, 3, 9, 10, 40], 50);
        assert_eq!(lane_runs(&lanes, |&b| b, 1), vec![2..4, 9..11, 40..41]);
        assert_eq!(lane_runs(&lanes, |&b| b, 7), vec![2..11, 40..41]);
        assert_eq!(lane_runs(&lanes, |&b| b, 100), vec![2..41]);
        assert!(lane_runs(&picked(&[], 5), |&b| b, 4).is_empty());
    }

    #[test]
    fn the_readback_buffer_fits_the_buffer_size_limit() {
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 1 << 30,
            max_buffer_size: 1 << 30,
            ..wgpu::Limits::default()
        };
        // Samples alone fit 2^30 / 2^12 lanes; the readback holds all three.
        let per_lane = [1 << 10, 1 << 10, 1 << 12];
        let n = chunk_lanes_within(&limits, per_lane) as u64;
        assert_eq!(n, (1u64 << 30) / (6 << 10));
        assert!(n * per_lane.iter().sum::<u64>() <= limits.max_buffer_size);
        // A smaller binding limit binds each buffer.
        let narrow = wgpu::Limits {
            max_storage_buffer_binding_size: 1 << 20,
            ..limits
        };
        assert_eq!(chunk_lanes_within(&narrow, per_lane), 1 << 8);
    }
}
