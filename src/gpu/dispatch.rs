//! One chunk on the device: how its lanes are dispatched (workgroups, steps
//! and loop passes per dispatch), its uniforms and start modes uploaded,
//! dispatches in batches until every lane has finished its schedule, and
//! the density bin pass.

use super::buffers::*;
use super::context::GpuContext;
use super::error::GpuError;
use super::layout::*;
use super::pipeline::{Pipelines, Uniforms, WORKGROUP_SIZE};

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
/// Seconds of work per batch of dispatches (one submission, one progress
/// readback), after the first batch has measured the rate.
const BATCH_SECONDS: f64 = 0.5;
/// Seconds one dispatch should take once the first has been timed: long
/// enough that a dispatch's fixed costs (launch, each lane's state loaded
/// and stored) are a few per cent of it, short enough for a display
/// watchdog. The first dispatch's [`LANE_STEPS_PER_DISPATCH`] is well under
/// a millisecond on a discrete GPU; later ones take more steps to reach
/// this (never fewer than the first: the software adapters' dispatches
/// are already longer, and bounded by their loop limit).
pub(super) const DISPATCH_SECONDS: f64 = 0.02;

/// Steps per dispatch that make a dispatch of `steps` steps, timed at
/// `secs`, take about `target` seconds: never fewer than `steps`, at most
/// `total` (the whole schedule) and u32::MAX.
pub(super) fn timed_steps(steps: u64, secs: f64, target: f64, total: u64) -> u64 {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(secs) || !positive(target) {
        return steps;
    }
    let scaled = (steps as f64 * target / secs).min(u64::from(u32::MAX) as f64) as u64;
    scaled
        .clamp(steps, total.max(steps))
        .min(u64::from(u32::MAX))
}

/// Loop passes per subgroup a dispatch of `steps` steps needs: twice the
/// steps (a pass a step in the fast loop, its batches' passes, event
/// searches), room for the worst last step and the passes before a lane's
/// first step, so that the steps bound a dispatch.
fn passes_for(steps: u64) -> u64 {
    steps
        .saturating_mul(2)
        .saturating_add(WORST_STEP + 32)
        .min(u64::from(u32::MAX))
}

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
    /// Seconds a dispatch should take once timed (default [`DISPATCH_SECONDS`]).
    pub(super) seconds: Option<f64>,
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
    /// Whether the steps per dispatch are fixed (asked for), not timed.
    fixed_steps: bool,
    /// Seconds a dispatch should take once timed.
    target_seconds: f64,
    /// Loop passes per subgroup per dispatch, at most, whatever the steps
    /// (the software adapters' loop limit, a test's cap, a cut's halving).
    iteration_cap: u64,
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
        // Loop passes per subgroup: what the steps need (passes_for), and
        // software adapters held below their loop limit.
        let mut cap = u64::from(u32::MAX);
        if ctx.adapter_info().device_type == wgpu::DeviceType::Cpu {
            cap = SOFTWARE_ITERATIONS_PER_DISPATCH;
        }
        if let Some(n) = limits.iterations {
            cap = cap.min(n);
        }
        // After a cut: fewer passes per dispatch (never below two worst
        // steps, so that lanes still progress, nor above the cap).
        if cap_shift > 0 {
            let uncut = passes_for(steps_per_dispatch).min(cap);
            cap = (uncut >> cap_shift).max(2 * WORST_STEP).min(uncut);
        }
        let (gx, gy) = workgroups(ctx, count)?;
        Ok(DispatchPlan {
            gx: u64::from(gx),
            gy: u64::from(gy),
            steps_per_dispatch,
            iterations: passes_for(steps_per_dispatch).min(cap),
            count,
            total_steps,
            fixed_steps: limits.steps.is_some(),
            target_seconds: limits.seconds.unwrap_or(DISPATCH_SECONDS),
            iteration_cap: cap,
        })
    }

    /// The plan with `steps` steps per dispatch (and the loop passes they
    /// need, within the cap).
    fn with_steps(mut self, steps: u64) -> Self {
        self.steps_per_dispatch = steps;
        self.iterations = passes_for(steps).min(self.iteration_cap);
        self
    }

    /// Steps and loop passes per dispatch in `u`.
    fn set_dispatch_bounds(&self, u: &mut Uniforms) {
        u.steps_per_dispatch = self.steps_per_dispatch as u32;
        u.iterations_per_dispatch = self.iterations as u32;
    }

    /// Writes the chunk's uniforms (lanes `offset..` of the run, `start..`
    /// of the sweep; their start modes are in the run's lane words) and
    /// binds its buffers; the uniforms written.
    pub(super) fn upload(
        &self,
        ctx: &GpuContext,
        shared: &SharedBuffers,
        b: &ChunkBuffers,
        pipelines: &Pipelines,
        offset: usize,
    ) -> Result<(wgpu::BindGroup, Uniforms), GpuError> {
        let start = shared.range_start + offset;
        let mut u = shared.uniforms;
        u.lane_offset =
            u32::try_from(start).map_err(|_| GpuError::Runtime("lane index beyond u32".into()))?;
        u.lane_count = self.count as u32;
        u.row_lanes = (self.gx * u64::from(WORKGROUP_SIZE)) as u32;
        self.set_dispatch_bounds(&mut u);
        u.lane_word0 = offset as u32;
        ctx.queue
            .write_buffer(&b.uniforms, 0, bytemuck::bytes_of(&u));
        ctx.count(|s| {
            s.chunks += 1;
            s.bytes_uploaded += std::mem::size_of_val(&u) as u64;
        });
        let bind = bind_group(
            ctx,
            "sdsweep lanes",
            &pipelines.layout,
            &[
                &b.uniforms,
                &shared.desc,
                &shared.lane_word,
                &b.state_real,
                &b.state_word,
                &b.sample_real,
                &shared.density,
                &b.progress,
            ],
        );
        Ok((bind, u))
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
    /// from the progress seen. The first batch is one dispatch, timed:
    /// later dispatches take the steps that make one last about
    /// DISPATCH_SECONDS ([`timed_steps`]; the uniforms are rewritten), and
    /// later batches hold about BATCH_SECONDS of work, or all that is left:
    /// progress is reported that often, the host waits on the device about
    /// twice a second, and a chunk whose work is shorter takes two
    /// submissions.
    pub(super) fn run(
        mut self,
        ctx: &GpuContext,
        b: &ChunkBuffers,
        (bind, mut uniforms): (&wgpu::BindGroup, Uniforms),
        pipelines: &Pipelines,
        after_first_submit: impl FnOnce() -> Result<(), GpuError>,
    ) -> Result<(), GpuError> {
        let count = self.count as u64;
        let mut hook = Some(after_first_submit);
        let mut remaining = self.total_steps;
        let mut rate = self.steps_per_dispatch; // steps per dispatch, as observed
        let mut secs_per_dispatch: Option<f64> = None;
        while secs_per_dispatch.is_none() || remaining > 0 {
            let first = secs_per_dispatch.is_none();
            let k = match secs_per_dispatch {
                None => 1,
                Some(t) => {
                    let by_time = if t > 0.0 {
                        (BATCH_SECONDS / t) as u64
                    } else {
                        u64::MAX
                    };
                    remaining.div_ceil(rate).clamp(1, by_time.max(1))
                }
            };
            let batch_start = std::time::Instant::now();
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("sdsweep advance"),
                });
            if first {
                // The chunk's cut flag (progress[1]) starts clear.
                enc.clear_buffer(&b.progress, 0, None);
                self.encode(&mut enc, bind, pipelines, 0, true);
            } else if k > 1 {
                self.encode(&mut enc, bind, pipelines, k - 1, false);
            }
            enc.clear_buffer(&b.progress, 0, Some(4));
            self.encode(&mut enc, bind, pipelines, 1, false);
            enc.copy_buffer_to_buffer(&b.progress, 0, &b.progress_staging, 0, PROGRESS_BYTES);
            ctx.queue.submit(Some(enc.finish()));
            ctx.count(|s| {
                s.submits += 1;
                s.dispatches += k + u64::from(first);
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
            let secs = batch_start.elapsed().as_secs_f64() / k as f64;
            secs_per_dispatch = Some(secs);
            crate::sweep::progress::report_lane_steps((remaining - left) * count);
            remaining = left;
            if first && !self.fixed_steps && remaining > 0 {
                let old = self.steps_per_dispatch;
                let steps = timed_steps(old, secs, self.target_seconds, remaining);
                if steps > old {
                    self = self.with_steps(steps);
                    self.set_dispatch_bounds(&mut uniforms);
                    ctx.queue
                        .write_buffer(&b.uniforms, 0, bytemuck::bytes_of(&uniforms));
                    ctx.count(|s| s.bytes_uploaded += std::mem::size_of_val(&uniforms) as u64);
                    // Progress and time per dispatch grow with the steps
                    // (the iteration cap may keep them from growing).
                    let grown = (self.iterations as f64 / passes_for(old) as f64).max(1.0);
                    rate = ((rate as f64) * grown) as u64;
                    secs_per_dispatch = Some(secs * grown);
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_steps_scale_to_the_target_and_never_shrink() {
        // 512 steps in 1 ms, 20 ms wanted: 20 times as many.
        assert_eq!(timed_steps(512, 0.001, 0.02, 1 << 20), 10_240);
        // never past what is left, never below the first dispatch's steps
        assert_eq!(timed_steps(512, 0.001, 0.02, 4000), 4000);
        assert_eq!(timed_steps(512, 0.5, 0.02, 1 << 20), 512);
        assert_eq!(timed_steps(512, 1e-9, 1e3, u64::MAX), u64::from(u32::MAX));
        // an untimed or instant dispatch keeps its steps
        assert_eq!(timed_steps(512, 0.0, 0.02, 1 << 20), 512);
        assert_eq!(timed_steps(512, f64::NAN, 0.02, 1 << 20), 512);
    }

    #[test]
    fn a_dispatch_has_room_for_twice_its_steps_and_the_worst_step() {
        assert_eq!(passes_for(100), 200 + WORST_STEP + 32);
        assert_eq!(passes_for(u64::MAX), u64::from(u32::MAX));
    }
}
