//! One chunk on the device: how its lanes are dispatched (workgroups, steps
//! and loop passes per dispatch), its uniforms and start modes uploaded,
//! dispatches in batches until every lane has finished its schedule, and
//! the density bin pass.

use super::buffers::*;
use super::context::GpuContext;
use super::error::GpuError;
use super::layout::*;
use super::pipeline::{Pipelines, WORKGROUP_SIZE};
use crate::integrate::LaneState;
use crate::sweep::SweepSpec;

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
pub(super) const WORST_STEP: u64 = WORST_STEP_ITERATIONS as u64;
/// Lane-steps per queue submission.
const LANE_STEPS_PER_SUBMIT: u64 = 1 << 28;
/// Seconds of work per batch of dispatches (one submission, one progress
/// readback), after the first batch has measured the rate.
const BATCH_SECONDS: f64 = 0.5;

/// Workgroups along x and y for `count` lanes (a 2-D grid past the
/// per-dimension limit): the layout every pass over a chunk's lanes uses.
pub(super) fn workgroups(ctx: &GpuContext, count: usize) -> Result<(u32, u32), GpuError> {
    let groups = (count as u64).div_ceil(u64::from(WORKGROUP_SIZE));
    let max_dim = u64::from(ctx.limits().max_compute_workgroups_per_dimension).max(1);
    let gx = groups.min(max_dim);
    let gy = groups.div_ceil(gx.max(1));
    if gy > max_dim {
        return Err(GpuError::Runtime(format!(
            "{count} lanes exceed the dispatch limits"
        )));
    }
    Ok((gx as u32, gy as u32))
}

/// Overrides of the dispatch bounds (tests and benches set them).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct DispatchLimits {
    /// Most aligned steps per lane per dispatch.
    pub(super) steps: Option<u64>,
    /// Most loop passes per subgroup per dispatch.
    pub(super) iterations: Option<u64>,
}

/// How one chunk is dispatched.
#[derive(Clone, Copy, Debug)]
pub(super) struct DispatchPlan {
    /// Workgroups along x and y (a 2-D grid past the per-dimension limit).
    gx: u64,
    gy: u64,
    /// Steps per lane per dispatch, at most.
    steps_per_dispatch: u64,
    /// Loop passes per subgroup per dispatch, at most.
    iterations: u64,
    /// Lanes in the chunk.
    count: usize,
    /// Steps of every lane's schedule.
    total_steps: u64,
}

impl DispatchPlan {
    /// The plan for `count` lanes of `total_steps` steps each; `cap_shift`
    /// halves the loop passes per dispatch that many times (after a cut).
    pub(super) fn new(
        ctx: &GpuContext,
        count: usize,
        total_steps: u64,
        limits: DispatchLimits,
        cap_shift: u32,
    ) -> Result<Self, GpuError> {
        let steps_per_dispatch = limits
            .steps
            .unwrap_or_else(|| {
                (LANE_STEPS_PER_DISPATCH / count as u64).clamp(1, total_steps.max(1))
            })
            .min(u64::from(u32::MAX));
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
        if let Some(n) = limits.iterations {
            iterations = iterations.min(n);
        }
        // After a cut: fewer passes per dispatch (never below two worst
        // steps, so that lanes still progress, nor above the cap).
        if cap_shift > 0 {
            iterations = (iterations >> cap_shift)
                .max(2 * WORST_STEP)
                .min(iterations);
        }
        let (gx, gy) = workgroups(ctx, count)?;
        Ok(DispatchPlan {
            gx: u64::from(gx),
            gy: u64::from(gy),
            steps_per_dispatch,
            iterations,
            count,
            total_steps,
        })
    }

    /// Writes the chunk's uniforms and its lanes' start modes (lanes
    /// `offset..` of the run, `start..` of the sweep) and binds its buffers.
    pub(super) fn upload(
        &self,
        ctx: &GpuContext,
        spec: &SweepSpec,
        shared: &SharedBuffers,
        b: &ChunkBuffers,
        pipelines: &Pipelines,
        offset: usize,
    ) -> Result<wgpu::BindGroup, GpuError> {
        let start = shared.range_start + offset;
        let mut u = shared.uniforms;
        u.lane_offset =
            u32::try_from(start).map_err(|_| GpuError::Runtime("lane index beyond u32".into()))?;
        u.lane_count = self.count as u32;
        u.row_lanes = (self.gx * u64::from(WORKGROUP_SIZE)) as u32;
        u.steps_per_dispatch = self.steps_per_dispatch as u32;
        u.iterations_per_dispatch = self.iterations as u32;
        u.density_lane0 = offset as u32;
        ctx.queue
            .write_buffer(&b.uniforms, 0, bytemuck::bytes_of(&u));
        // Each lane's starting mode, decided in f64 as the reference decides
        // it (LaneState::start); init_lanes takes it from the state words.
        let mut words = vec![0u32; self.count * STATE_WORDS];
        for (i, w) in words.chunks_exact_mut(STATE_WORDS).enumerate() {
            let (p, x0, y0) = spec.lane(start + i);
            w[SU_MODE] = LaneState::start(&p, x0, y0).mode.as_u32();
        }
        ctx.queue
            .write_buffer(&b.state_word, 0, bytemuck::cast_slice(&words));
        ctx.count(|s| {
            s.chunks += 1;
            s.bytes_uploaded += (std::mem::size_of_val(&u) + words.len() * 4) as u64;
        });
        Ok(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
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
        }))
    }

    /// Encodes one compute pass: the init entry first when `init`, then
    /// `n` advance dispatches.
    fn encode(
        &self,
        enc: &mut wgpu::CommandEncoder,
        bind: &wgpu::BindGroup,
        pipelines: &Pipelines,
        n: u64,
        init: bool,
    ) {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sdsweep advance"),
            timestamp_writes: None,
        });
        pass.set_bind_group(0, bind, &[]);
        if init {
            pass.set_pipeline(&pipelines.init);
            pass.dispatch_workgroups(self.gx as u32, self.gy as u32, 1);
        }
        pass.set_pipeline(&pipelines.advance);
        for _ in 0..n {
            pass.dispatch_workgroups(self.gx as u32, self.gy as u32, 1);
        }
    }

    /// Dispatches in batches until no lane has steps left; `after_first_submit`
    /// runs once the first batch is queued (the previous chunk's readback,
    /// overlapping this chunk's work).
    ///
    /// A dispatch may end before `steps_per_dispatch` steps (the kernel's
    /// loop bound, `iterations_per_dispatch`), so the host reads the most
    /// steps any lane still has after each batch and sizes the next one
    /// from the progress seen. Batches after the first (one dispatch, which
    /// measures the rate) hold about BATCH_SECONDS of work: progress is
    /// reported that often and the host waits on the device about twice a
    /// second.
    pub(super) fn run(
        &self,
        ctx: &GpuContext,
        b: &ChunkBuffers,
        bind: &wgpu::BindGroup,
        pipelines: &Pipelines,
        after_first_submit: impl FnOnce() -> Result<(), GpuError>,
    ) -> Result<(), GpuError> {
        let count = self.count as u64;
        let per_submit = (LANE_STEPS_PER_SUBMIT / (self.steps_per_dispatch * count)).max(1);
        let mut hook = Some(after_first_submit);
        let mut remaining = self.total_steps;
        let mut rate = self.steps_per_dispatch; // steps per dispatch, as observed
        let mut first = true;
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
            let init = first;
            if first {
                // The chunk's cut flag (progress[1]) starts clear.
                enc.clear_buffer(&b.progress, 0, None);
            }
            if k > 1 || first {
                self.encode(&mut enc, bind, pipelines, k - 1, first);
            }
            enc.clear_buffer(&b.progress, 0, Some(4));
            self.encode(&mut enc, bind, pipelines, 1, false);
            first = false;
            enc.copy_buffer_to_buffer(&b.progress, 0, &b.progress_staging, 0, PROGRESS_BYTES);
            ctx.queue.submit(Some(enc.finish()));
            ctx.count(|s| {
                s.submits += 1;
                s.dispatches += k + u64::from(init);
            });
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
            crate::sweep::progress::report_lane_steps((remaining - left) * count);
            remaining = left;
        }
        Ok(())
    }

    /// Queues the bin pass that counts the chunk's finished samples into
    /// the density grid (blocks of BIN_BLOCK samples along z).
    pub(super) fn bin(
        &self,
        ctx: &GpuContext,
        bind: &wgpu::BindGroup,
        pipelines: &Pipelines,
        samples: u32,
    ) {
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
            pass.set_bind_group(0, bind, &[]);
            pass.set_pipeline(&pipelines.bin);
            pass.dispatch_workgroups(self.gx as u32, self.gy as u32, samples.div_ceil(BIN_BLOCK));
        }
        ctx.queue.submit(Some(enc.finish()));
        ctx.count(|s| {
            s.submits += 1;
            s.dispatches += 1;
        });
    }
}
