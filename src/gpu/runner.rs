//! The chunked lane runner: uploads a sweep descriptor (not per-lane
//! parameter copies), runs the lanes in chunks that fit the adapter's buffer
//! limits, dispatch after dispatch until the schedule ends, and reads back
//! state and samples per chunk.

use super::buffers::*;
use super::context::GpuContext;
use super::error::GpuError;
use super::layout::*;
use super::pipeline::{PipelineKey, WORKGROUP_SIZE};
use crate::integrate::{LaneResult, LaneState, LaneStats, Sample, Status};
use crate::model::Mode;
use crate::sweep::density::DensityGrid;
use crate::sweep::{EngineError, LaneEngine, Precision, SweepSpec};
use std::ops::Range;
use std::sync::Arc;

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

/// Lane-steps one dispatch may take (lanes x steps): bounds the time of a
/// dispatch on slow adapters and under display watchdogs.
const LANE_STEPS_PER_DISPATCH: u64 = 1 << 25;
/// Most loop passes per subgroup per dispatch on software adapters:
/// llvmpipe/lavapipe count the back-edges of all loops of an invocation
/// (one SIMD vector of lanes) together and end every loop silently after
/// 65535. The kernel counts its subgroup's passes over all its loops and
/// stops each lane on a step boundary before this many.
const SOFTWARE_ITERATIONS_PER_DISPATCH: u64 = 60_000;
/// [`WORST_STEP_ITERATIONS`] as the host counts: a lane starts a step only
/// while this many loop passes are left in the dispatch.
const WORST_STEP: u64 = WORST_STEP_ITERATIONS as u64;
/// Times a run recomputes a chunk whose kernel passes were cut (each time
/// with half the loop passes per dispatch) before it reports the cut.
const MAX_CUT_RETRIES: u32 = 4;
/// Most samples per lane in f32: the kernel stores a sample's mode and
/// index j as one real, mode + 4 j, exact in f32 below 2^24.
pub const MAX_F32_SAMPLES: u32 = 1 << 22;
/// Lane-steps per queue submission.
const LANE_STEPS_PER_SUBMIT: u64 = 1 << 28;
/// Seconds of work per batch of dispatches (one submission, one progress
/// readback), after the first batch has measured the rate.
const BATCH_SECONDS: f64 = 0.5;

/// Runs sweep lanes on a GPU adapter; implements [`LaneEngine`].
#[derive(Clone, Debug)]
pub struct GpuEngine {
    ctx: Arc<GpuContext>,
    max_chunk_lanes: Option<usize>,
    steps_per_dispatch: Option<u64>,
    iterations_per_dispatch: Option<u64>,
    test_cut_at: Option<u32>,
    retried: Arc<std::sync::atomic::AtomicU64>,
}

impl GpuEngine {
    /// An engine on `ctx`.
    pub fn new(ctx: Arc<GpuContext>) -> Self {
        GpuEngine {
            ctx,
            max_chunk_lanes: None,
            steps_per_dispatch: None,
            iterations_per_dispatch: None,
            test_cut_at: None,
            retried: Arc::default(),
        }
    }

    /// Caps the kernel's loop passes per subgroup per dispatch below the
    /// default (tests make the cap bind with it; at or below the worst
    /// step, 1145 passes, no lane can progress and the run fails).
    pub fn with_iterations_per_dispatch(mut self, n: u64) -> Self {
        self.iterations_per_dispatch = Some(n.max(1));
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

    /// Chunks this engine recomputed because their kernel passes were cut
    /// (see [`GpuError::Cut`]), over its lifetime.
    pub fn retried_chunks(&self) -> u64 {
        self.retried.load(std::sync::atomic::Ordering::Relaxed)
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
        let limits = self.ctx.limits();
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let per_lane = [
            STATE_REALS as u64 * rs,
            STATE_WORDS as u64 * 4,
            u64::from(sample_reals(lyapunov)) * u64::from(samples) * rs,
        ]
        .into_iter()
        .max()
        .unwrap_or(1)
        .max(1);
        let dim = u64::from(limits.max_compute_workgroups_per_dimension).max(1);
        let by_dispatch = dim
            .saturating_mul(dim)
            .saturating_mul(u64::from(WORKGROUP_SIZE));
        let n = (cap / per_lane)
            .min(by_dispatch)
            .min(u64::from(u32::MAX / 2))
            .max(1) as usize;
        self.max_chunk_lanes.map_or(n, |m| m.min(n))
    }

    /// Runs lanes `range` of `spec` with `opts`.
    pub fn run_with(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        opts: RunOptions,
    ) -> Result<Vec<LaneResult>, EngineError> {
        self.run_inner(spec, range, precision, opts, None)
    }

    /// [`GpuEngine::run_with`], and with a density grid: after each chunk a
    /// bin pass counts its finished lanes' samples on the device; the
    /// samples are read back only with `keep_samples`.
    fn run_inner(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        opts: RunOptions,
        mut density: Option<(&mut DensityGrid, bool)>,
    ) -> Result<Vec<LaneResult>, EngineError> {
        // The same checks as the CPU engine's, before any lane runs.
        spec.check_runnable(&range)?;
        if precision == Precision::F64 && !self.ctx.supports_f64() {
            return Err(EngineError::Precision("f64", self.ctx.describe()));
        }
        if spec.axes.len() > 2 {
            return Err(EngineError::gpu(format!(
                "{} sweep axes; allowed: at most 2",
                spec.axes.len()
            )));
        }
        if range.end > spec.lanes() || range.start > range.end {
            return Err(EngineError::gpu(format!(
                "lane range {range:?} outside the sweep's {} lanes",
                spec.lanes()
            )));
        }
        if let Some(starts) = &spec.starts
            && starts.len() != spec.lanes()
        {
            return Err(EngineError::gpu(format!(
                "{} per-lane starts for {} lanes",
                starts.len(),
                spec.lanes()
            )));
        }
        if range.is_empty() {
            return Ok(Vec::new());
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
        let pipelines = self.ctx.pipelines(PipelineKey {
            precision,
            events: opts.events,
            lyapunov: spec.lyapunov,
            subgroups: self.ctx.supports_subgroups(),
            test_cut_at: self.test_cut_at.unwrap_or_else(test_cut_at),
        })?;
        self.ctx.take_errors();
        let keep_samples = density.as_ref().is_none_or(|(_, keep)| *keep);
        let shared = SharedBuffers::new(
            &self.ctx,
            spec,
            precision,
            &range,
            density.as_ref().map(|(g, _)| &**g),
        )?;
        let chunk = self.chunk_lanes_with(sched.samples, precision, spec.lyapunov);
        // Two sets of chunk buffers, used in turn: a chunk's results are
        // copied out and decoded on the host while the next chunk runs.
        let mut slots: [Option<ChunkBuffers>; 2] = [None, None];
        let mut pending: Option<Readback> = None;
        let mut out = Vec::with_capacity(range.len());
        let mut start = range.start;
        let mut slot = 0;
        // A chunk whose kernel passes were cut runs again, with half the
        // loop passes per dispatch each time (its lanes then stop on step
        // boundaries before the cut), at most MAX_CUT_RETRIES times in a row;
        // later chunks keep the smaller dispatches (a driver that cut once
        // will again). `out` holds the lanes before the cut chunk.
        let mut cap_shift = 0u32;
        let mut tries = 0u32;
        let retry = |e: GpuError, cap_shift: &mut u32, tries: &mut u32| match e {
            GpuError::Cut { first, .. } if *tries < MAX_CUT_RETRIES => {
                *tries += 1;
                *cap_shift = (*cap_shift + 1).min(16);
                self.retried
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                Ok(first)
            }
            e => Err(EngineError::from(e)),
        };
        loop {
            if start >= range.end {
                let Some(rb) = pending.take() else { break };
                let pb = slots[rb.slot]
                    .as_ref()
                    .ok_or_else(|| GpuError::Runtime("no buffers".into()))?;
                match self.finish_readback(spec, pb, rb, precision) {
                    Ok(lanes) => {
                        out.extend(lanes);
                        break;
                    }
                    Err(e) => {
                        start = retry(e, &mut cap_shift, &mut tries)?;
                        continue;
                    }
                }
            }
            let count = chunk.min(range.end - start);
            if slots[slot].as_ref().is_none_or(|b| b.lanes < count) {
                slots[slot] = Some(ChunkBuffers::new(
                    &self.ctx,
                    count,
                    sched.samples,
                    sample_reals(spec.lyapunov),
                    precision,
                )?);
            }
            let b = slots[slot]
                .as_ref()
                .ok_or_else(|| GpuError::Runtime("no buffers".into()))?;
            let previous = pending.take();
            let ran = self.run_chunk(
                spec,
                &shared,
                b,
                &pipelines,
                start - range.start,
                count,
                cap_shift,
                || {
                    if let Some(rb) = previous {
                        let pb = slots[rb.slot]
                            .as_ref()
                            .ok_or_else(|| GpuError::Runtime("no buffers".into()))?;
                        out.extend(self.finish_readback(spec, pb, rb, precision)?);
                        tries = 0;
                    }
                    Ok(())
                },
            );
            if let Err(e) = ran {
                // The previous chunk was cut (its readback runs inside this
                // chunk's first batch): this chunk's queued work is
                // abandoned and both run again.
                start = retry(e, &mut cap_shift, &mut tries)?;
                continue;
            }
            pending = Some(self.begin_readback(spec, b, slot, start, count, keep_samples)?);
            let errors = self.ctx.take_errors();
            if !errors.is_empty() {
                return Err(EngineError::gpu(errors.join("; ")));
            }
            start += count;
            slot ^= 1;
        }
        if let Some((grid, _)) = density.as_mut() {
            let words: Vec<u32> = bytemuck::pod_collect_to_vec(&read_buffer(
                &self.ctx,
                &shared.density,
                (2 * grid.nx * grid.ny * 4) as u64,
            )?);
            let (counts, stuck) = words.split_at(grid.nx * grid.ny);
            grid.add_counts(counts, stuck);
        }
        Ok(out)
    }

    /// Runs one chunk (lanes `offset..offset + count` of the run's range)
    /// to the end of the schedule, then bins its samples when the run has a
    /// density grid; `after_first_submit` runs once the chunk's first batch
    /// is queued (the previous chunk's readback, overlapping this chunk's
    /// work).
    #[allow(clippy::too_many_arguments)]
    fn run_chunk(
        &self,
        spec: &SweepSpec,
        shared: &SharedBuffers,
        b: &ChunkBuffers,
        pipelines: &super::pipeline::Pipelines,
        offset: usize,
        count: usize,
        cap_shift: u32,
        after_first_submit: impl FnOnce() -> Result<(), GpuError>,
    ) -> Result<(), GpuError> {
        let start = shared.range_start + offset;
        let ctx = &self.ctx;
        let sched = &spec.schedule;
        let total_steps = sched.total_steps();
        let mut steps_per_dispatch = (LANE_STEPS_PER_DISPATCH / count as u64)
            .clamp(1, total_steps.max(1))
            .min(u64::from(u32::MAX));
        if let Some(n) = self.steps_per_dispatch {
            steps_per_dispatch = n.min(u64::from(u32::MAX));
        }
        // Loop passes per subgroup: twice the steps (a pass a step in the
        // fast loop, its batches' passes, event searches), room for the
        // worst last step and the passes before a lane's first step, so
        // that the steps bound a dispatch; software adapters are held below
        // their loop limit.
        let mut iterations = steps_per_dispatch
            .saturating_mul(2)
            .saturating_add(WORST_STEP + 32)
            .min(u64::from(u32::MAX));
        if ctx.adapter_info().device_type == wgpu::DeviceType::Cpu {
            iterations = iterations.min(SOFTWARE_ITERATIONS_PER_DISPATCH);
        }
        if let Some(n) = self.iterations_per_dispatch {
            iterations = iterations.min(n);
        }
        // After a cut: fewer passes per dispatch (never below two worst
        // steps, so that lanes still progress, nor above the cap).
        if cap_shift > 0 {
            iterations = (iterations >> cap_shift)
                .max(2 * WORST_STEP)
                .min(iterations);
        }
        let groups = (count as u64).div_ceil(u64::from(WORKGROUP_SIZE));
        let max_dim = u64::from(ctx.limits().max_compute_workgroups_per_dimension).max(1);
        let gx = groups.min(max_dim);
        let gy = groups.div_ceil(gx);
        if gy > max_dim {
            return Err(GpuError::Runtime(format!(
                "{count} lanes exceed the dispatch limits"
            )));
        }
        let mut u = shared.uniforms;
        u.lane_offset =
            u32::try_from(start).map_err(|_| GpuError::Runtime("lane index beyond u32".into()))?;
        u.lane_count = count as u32;
        u.row_lanes = (gx * u64::from(WORKGROUP_SIZE)) as u32;
        u.steps_per_dispatch = steps_per_dispatch as u32;
        u.iterations_per_dispatch = iterations as u32;
        u.density_lane0 = offset as u32;
        ctx.queue
            .write_buffer(&b.uniforms, 0, bytemuck::bytes_of(&u));
        // Each lane's starting mode, decided in f64 as the reference decides
        // it (LaneState::start); init_lanes takes it from the state words.
        let mut words = vec![0u32; count * STATE_WORDS];
        for (i, w) in words.chunks_exact_mut(STATE_WORDS).enumerate() {
            let (p, x0, y0) = spec.lane(start + i);
            w[SU_MODE] = LaneState::start(&p, x0, y0).mode.as_u32();
        }
        ctx.queue
            .write_buffer(&b.state_word, 0, bytemuck::cast_slice(&words));
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sdsweep lanes"),
            layout: &pipelines.layout,
            entries: &[
                entry(0, &b.uniforms),
                entry(1, &shared.desc),
                entry(2, &shared.param_bin),
                entry(3, &b.state_real),
                entry(4, &b.state_word),
                entry(5, &b.sample_real),
                entry(6, &shared.density),
                entry(7, &b.progress),
            ],
        });
        // Dispatch in batches until no lane has steps left. A dispatch may
        // end before `steps_per_dispatch` steps (the kernel's loop
        // bound, `iterations_per_dispatch`), so the host reads the most
        // steps any lane still has after each batch and sizes the next one
        // from the progress seen.
        let per_submit = (LANE_STEPS_PER_SUBMIT / (steps_per_dispatch * count as u64)).max(1);
        let mut hook = Some(after_first_submit);
        let mut remaining = total_steps;
        let mut rate = steps_per_dispatch; // steps per dispatch, as observed
        let mut first = true;
        // Batches after the first (one dispatch, which measures the rate)
        // hold about BATCH_SECONDS of work: progress is reported that often
        // and the host waits on the device about twice a second.
        let mut secs_per_dispatch: Option<f64> = None;
        while first || remaining > 0 {
            let mut k = remaining.div_ceil(rate).clamp(1, per_submit);
            match secs_per_dispatch {
                _ if first => k = 1,
                Some(t) if t > 0.0 => k = k.min(((BATCH_SECONDS / t) as u64).max(1)),
                _ => {}
            }
            let batch_start = std::time::Instant::now();
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("sdsweep advance"),
                });
            let pass = |enc: &mut wgpu::CommandEncoder, n: u64, init: bool| {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("sdsweep advance"),
                    timestamp_writes: None,
                });
                pass.set_bind_group(0, &bind, &[]);
                if init {
                    pass.set_pipeline(&pipelines.init);
                    pass.dispatch_workgroups(gx as u32, gy as u32, 1);
                }
                pass.set_pipeline(&pipelines.advance);
                for _ in 0..n {
                    pass.dispatch_workgroups(gx as u32, gy as u32, 1);
                }
            };
            if first {
                // The chunk's cut flag (progress[1]) starts clear.
                enc.clear_buffer(&b.progress, 0, None);
            }
            if k > 1 || first {
                pass(&mut enc, k - 1, first);
            }
            enc.clear_buffer(&b.progress, 0, Some(4));
            pass(&mut enc, 1, false);
            first = false;
            enc.copy_buffer_to_buffer(&b.progress, 0, &b.progress_staging, 0, PROGRESS_BYTES);
            ctx.queue.submit(Some(enc.finish()));
            if let Some(f) = hook.take() {
                f()?;
            }
            let left = u64::from(read_progress(ctx, b)?);
            if remaining > 0 && left >= remaining {
                return Err(GpuError::Runtime(format!(
                    "lanes made no progress in {k} dispatches ({left} steps left)"
                )));
            }
            rate = ((remaining - left) / k).max(1);
            secs_per_dispatch = Some(batch_start.elapsed().as_secs_f64() / k as f64);
            crate::sweep::progress::report_lane_steps((remaining - left) * count as u64);
            remaining = left;
        }
        if shared.binning {
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("sdsweep bin samples"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("sdsweep bin samples"),
                    timestamp_writes: None,
                });
                pass.set_bind_group(0, &bind, &[]);
                pass.set_pipeline(&pipelines.bin);
                pass.dispatch_workgroups(gx as u32, gy as u32, sched.samples.div_ceil(BIN_BLOCK));
            }
            ctx.queue.submit(Some(enc.finish()));
        }
        Ok(())
    }

    /// Queues the copy of a finished chunk's state and samples into its
    /// readback buffer and asks for the map; does not wait.
    fn begin_readback(
        &self,
        spec: &SweepSpec,
        b: &ChunkBuffers,
        slot: usize,
        start: usize,
        count: usize,
        samples: bool,
    ) -> Result<Readback, GpuError> {
        let rs = real_size(b.precision);
        let sample_bytes =
            count * spec.schedule.samples as usize * sample_reals(spec.lyapunov) as usize * rs;
        let lens = [
            (count * STATE_REALS * rs) as u64,
            (count * STATE_WORDS * 4) as u64,
            if samples { sample_bytes as u64 } else { 0 },
        ];
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sdsweep readback"),
            });
        for ((src, &off), &len) in [&b.state_real, &b.state_word, &b.sample_real]
            .into_iter()
            .zip(&b.readback_offsets)
            .zip(&lens)
        {
            if len > 0 {
                enc.copy_buffer_to_buffer(src, 0, &b.readback, off, len);
            }
        }
        let index = self.ctx.queue.submit(Some(enc.finish()));
        let (tx, rx) = std::sync::mpsc::channel();
        b.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        Ok(Readback {
            slot,
            start,
            count,
            samples,
            lens,
            index,
            mapped: rx,
        })
    }

    /// Waits for a readback (its copies only, not later work) and decodes
    /// the chunk's lanes.
    fn finish_readback(
        &self,
        spec: &SweepSpec,
        b: &ChunkBuffers,
        rb: Readback,
        precision: Precision,
    ) -> Result<Vec<LaneResult>, GpuError> {
        self.ctx
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(rb.index.clone()),
                timeout: None,
            })
            .map_err(|e| GpuError::Runtime(format!("device poll: {e}")))?;
        rb.mapped
            .recv()
            .map_err(|_| GpuError::Runtime("buffer map callback dropped".into()))?
            .map_err(|e| GpuError::Runtime(format!("buffer map: {e}")))?;
        let region = |i: usize| {
            let (off, len) = (b.readback_offsets[i], rb.lens[i]);
            if len == 0 {
                return Ok(Vec::new());
            }
            b.readback
                .get_mapped_range(off..off + len)
                .map(|v| v.to_vec())
                .map_err(|e| GpuError::Runtime(format!("mapped range: {e}")))
        };
        let (reals, words, sreal) = (region(0)?, region(1)?, region(2)?);
        b.readback.unmap();
        let reals = bytes_to_reals(&reals, precision);
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&words);
        let sreal = bytes_to_reals(&sreal, precision);
        let (start, count) = (rb.start, rb.count);
        // A pass that ended without its clean exit leaves lanes that may be
        // inside a step: the chunk is not trusted (run_inner recomputes it).
        let cut = (0..count)
            .filter(|i| words[i * STATE_WORDS + SU_CUT] != 0)
            .count();
        if cut > 0 {
            return Err(GpuError::Cut {
                first: start,
                lanes: cut,
            });
        }
        let s = spec.schedule.samples as usize;
        let sr = sample_reals(spec.lyapunov) as usize;
        let sched = &spec.schedule;
        let transient = u64::from(sched.transient);
        let end_period = sched.total_periods();
        let sampled_steps = u64::from(sched.samples) * u64::from(sched.steps_per_period);
        let mode_of = |v: u32| {
            Mode::from_u32(v)
                .ok_or_else(|| GpuError::Runtime(format!("kernel wrote mode flag {v}")))
        };
        (0..count)
            .map(|i| {
                let lane = start + i;
                let (p, _, _) = spec.lane(lane);
                let dt = sched.dt(&p);
                let r = &reals[i * STATE_REALS..(i + 1) * STATE_REALS];
                let w = &words[i * STATE_WORDS..(i + 1) * STATE_WORDS];
                let status = Status::from_u32(w[SU_STATUS]).ok_or_else(|| {
                    GpuError::Runtime(format!("kernel wrote status flag {}", w[SU_STATUS]))
                })?;
                // Every lane that stayed in the domain took exactly the
                // steps of its schedule and wrote every sample.
                if status == Status::Ok
                    && (u64::from(w[SU_PERIOD]) != end_period
                        || w[SU_STEP] != 0
                        || w[SU_SAMPLES] as usize != s
                        || u64::from(w[SU_SAMPLED_STEPS]) != sampled_steps)
                {
                    return Err(GpuError::Runtime(format!(
                        "lane {lane} ended at period {} step {} with {} samples and {} sampled steps; its schedule is {end_period} periods, {s} samples, {sampled_steps} sampled steps",
                        w[SU_PERIOD], w[SU_STEP], w[SU_SAMPLES], w[SU_SAMPLED_STEPS]
                    )));
                }
                let n = if rb.samples {
                    (w[SU_SAMPLES] as usize).min(s)
                } else {
                    0
                };
                let samples = (0..n)
                    .map(|j| {
                        let k = i * s + j;
                        let (mode, index) = sample_tag(sreal[sr * k + 2]).ok_or_else(|| {
                            GpuError::Runtime(format!(
                                "lane {lane} sample {j}: the kernel wrote the tag {}",
                                sreal[sr * k + 2]
                            ))
                        })?;
                        if index != j as u64 {
                            return Err(GpuError::Runtime(format!(
                                "lane {lane}: the kernel wrote sample {index} in place {j}"
                            )));
                        }
                        Ok(Sample {
                            k: transient + 1 + j as u64,
                            x: sreal[sr * k],
                            y: sreal[sr * k + 1],
                            mode: mode_of(mode)?,
                        })
                    })
                    .collect::<Result<Vec<_>, GpuError>>()?;
                // Mirror of integrate::LaneRun::finish: the kernel stored the
                // tangent's growth over each sampled period (1 where the
                // CPU skips it); the logarithms are taken here, in f64.
                let lyapunov = (spec.lyapunov && n > 0 && status == Status::Ok).then(|| {
                    let log_growth: f64 = (0..n).map(|j| sreal[sr * (i * s + j) + 3].ln()).sum();
                    log_growth / (n as f64 * sched.period(&p))
                });
                // Folded partial times: reals in f64 lanes, fixed-point
                // counts of 2^-20 steps in f32 lanes (one of the two is 0).
                let fixed = |at: usize| {
                    ((u64::from(w[at + 1]) << 32) | u64::from(w[at])) as f64
                        / FIXED_UNITS_PER_STEP
                        * dt
                };
                let stats = LaneStats {
                    stick_time: f64::from(w[SU_STICK_STEPS]) * dt
                        + (r[SR_STICK_FRAC] + fixed(SU_STICK_Q) + r[SR_STICK_PERIOD]),
                    above_time: f64::from(w[SU_ABOVE_STEPS]) * dt
                        + (r[SR_ABOVE_FRAC] + fixed(SU_ABOVE_Q) + r[SR_ABOVE_PERIOD]),
                    sampled_time: f64::from(w[SU_SAMPLED_STEPS]) * dt,
                    stick_episodes: u64::from(w[SU_EPISODES]),
                };
                Ok(LaneResult {
                    samples,
                    stats,
                    final_state: LaneState {
                        x: r[SR_X],
                        y: r[SR_Y],
                        mode: mode_of(w[SU_MODE])?,
                        period: u64::from(w[SU_PERIOD]),
                        step: w[SU_STEP],
                        status,
                    },
                    trajectory: None,
                    lyapunov,
                    last_stick: (w[SU_HAS_LAST] != 0).then_some((r[SR_LAST_STUCK], r[SR_LAST_BROKE])),
                })
            })
            .collect()
    }
}

impl LaneEngine for GpuEngine {
    fn describe(&self) -> String {
        format!("gpu {}", self.ctx.describe())
    }

    fn run(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
    ) -> Result<Vec<LaneResult>, EngineError> {
        self.run_with(spec, range, precision, RunOptions::default())
    }

    fn run_density(
        &self,
        spec: &SweepSpec,
        range: Range<usize>,
        precision: Precision,
        grid: &mut DensityGrid,
        keep_samples: bool,
    ) -> Result<Vec<LaneResult>, EngineError> {
        self.run_inner(
            spec,
            range,
            precision,
            RunOptions::default(),
            Some((grid, keep_samples)),
        )
    }
}

/// A sample's tag as the kernel stores it, mode + 4 j (an exact integer):
/// its mode flag and index j; None for anything else.
fn sample_tag(v: f64) -> Option<(u32, u64)> {
    if !(v >= 0.0 && v.fract() == 0.0 && v < 2f64.powi(53)) {
        return None;
    }
    let t = v as u64;
    Some(((t & 3) as u32, t >> 2))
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
