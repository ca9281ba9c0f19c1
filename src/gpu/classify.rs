//! Device summaries: after a chunk's lanes finish, a classify pass
//! (`shaders/classify.wgsl`) finds each lane's period on the device and
//! writes one 64-byte record per lane (period, status, flags, and the
//! state fields the host's summary and schedule check read), which is all
//! a summary-only run reads back: not the samples (16 bytes each in f32,
//! 32 in f64).
//!
//! Exactness: the host classifies in f64, the device in the lane's `Real`
//! (f32 on most GPUs). Rather than trust device arithmetic near the
//! tolerance, the device decides a pair of samples only when its distance
//! is clearly below or clearly above eps (by a relative margin,
//! [`MARGIN_F32`] / [`MARGIN_F64`], hundreds of times the rounding of the
//! few operations involved), and marks a lane borderline when a period
//! test met an undecided pair and no certain difference, when a sample is
//! not finite, or when eps is too small or too large for the precision to
//! resolve. The host then reads back only those lanes' samples and
//! classifies them with [`crate::classify::period`] itself. Every other
//! lane's period is provably the host's: same scale (abs and max are
//! exact), every comparison on the same side of eps. The stick and above
//! times are not computed on the device at all: the record carries the raw
//! state fields and the host sums them with the same f64 code as
//! [`super::decode`].

use super::buffers::{
    ChunkAt, ChunkBuffers, MapAnswer, bind_group, bytes_to_reals, carries_tangent, map_and_read,
    map_for_reading, real_size, sample_reals, wait_mapped,
};
use super::context::GpuContext;
use super::decode::{checked_status, decode_samples, lane_stats, mode_of};
use super::dispatch::workgroups;
use super::error::{Decoded, GpuError};
use super::layout::*;
use super::pipeline::{
    KernelDesc, PipelineKey, Pipelines, WORKGROUP_SIZE, compute_pipelines, shader_header,
};
use super::runner::{ChunkReader, ChunkRun};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneStats, Status};
use crate::sweep::Precision;
use std::sync::Arc;

/// The classify kernel, written once over `Real` (shaders/classify.wgsl).
pub const CLASSIFY_WGSL: &str = include_str!("../../shaders/classify.wgsl");
/// The classify kernel's entry point: one lane's period, a bounded number
/// of passes per dispatch, its record once done.
pub const ENTRY_CLASSIFY: &str = "classify_lanes";
/// The entry point run after the last classify dispatch: lanes not done
/// get their record, marked unfinished (the host classifies them).
pub const ENTRY_CLASSIFY_UNFINISHED: &str = "classify_unfinished";

/// Bytes of one lane's summary record, f32 and f64 lanes alike.
pub const RECORD_BYTES: usize = 64;

/// Record word 0, bits 0..4: the lane's status flag (15 for 15 or more).
const STATUS_MASK: u32 = 0xf;
/// Record word 0, bits 4..8: the lane's mode flag (15 for 15 or more).
const MODE_SHIFT: u32 = 4;
/// Record flag: the lane's kernel pass was cut (SU_CUT set).
pub const FLAG_CUT: u32 = 1 << 8;
/// Record flag: the device could not decide the period exactly (a pair of
/// samples within the margin of eps, a sample not finite, eps beyond what
/// the precision resolves, a period beyond [`PERIOD_MAX`]); the host
/// classifies the lane from its samples.
pub const FLAG_BORDERLINE: u32 = 1 << 9;
/// Record flag: the classify passes ran out, or a pass's loop ended without
/// its clean exit; the host classifies the lane from its samples.
pub const FLAG_UNFINISHED: u32 = 1 << 10;
/// Record flag: a sample's tag is not mode + 4 j at its place j; the host
/// reads the samples and reports it as the normal path does.
pub const FLAG_BAD_TAG: u32 = 1 << 11;
/// Record flag: a state word the record leaves out (f64 lanes' fixed-point
/// times, always 0 there) was not 0.
pub const FLAG_STATE_NONZERO: u32 = 1 << 12;
/// Record word 0, bits 16..32: the period.
const PERIOD_SHIFT: u32 = 16;
/// The largest period a record holds.
pub const PERIOD_MAX: u32 = 0xffff;
/// Flags that leave a lane's period to the host.
const HOST_FLAGS: u32 = FLAG_BORDERLINE | FLAG_UNFINISHED | FLAG_BAD_TAG;

/// State words every record carries after its flag word, in record order:
/// the schedule check (period, step, samples, sampled steps) and the whole
/// steps and episodes of the time shares.
const RECORD_STATE_WORDS: [usize; 7] = [
    SU_PERIOD,
    SU_STEP,
    SU_SAMPLES,
    SU_SAMPLED_STEPS,
    SU_STICK_STEPS,
    SU_ABOVE_STEPS,
    SU_EPISODES,
];
/// The f32 lanes' folded times (64-bit fixed point); always 0 in f64 lanes,
/// whose records leave them out (and flag them if not 0).
const FIXED_POINT_WORDS: [usize; 4] = [SU_STICK_Q, SU_STICK_Q + 1, SU_ABOVE_Q, SU_ABOVE_Q + 1];
/// State reals every record carries: the partial stick and above times.
const RECORD_STATE_REALS: [usize; 4] = [
    SR_STICK_FRAC,
    SR_ABOVE_FRAC,
    SR_STICK_PERIOD,
    SR_ABOVE_PERIOD,
];

/// The state words a record of `p` lanes carries, in record order.
fn record_state_words(p: Precision) -> Vec<usize> {
    let mut w = RECORD_STATE_WORDS.to_vec();
    if p == Precision::F32 {
        w.extend(FIXED_POINT_WORDS);
    }
    w
}

/// The state words a record of `p` lanes leaves out because they are 0.
fn omitted_state_words(p: Precision) -> &'static [usize] {
    match p {
        Precision::F32 => &[],
        Precision::F64 => &FIXED_POINT_WORDS,
    }
}

/// u32 words of one record of `p` lanes (its flag word included).
pub fn record_words(p: Precision) -> usize {
    1 + RECORD_STATE_WORDS.len()
        + if p == Precision::F32 {
            FIXED_POINT_WORDS.len()
        } else {
            0
        }
}

const _: () = assert!((1 + 7 + 4) * 4 + 4 * 4 == RECORD_BYTES);
const _: () = assert!((1 + 7) * 4 + 4 * 8 == RECORD_BYTES);

/// Relative margin around eps within which f32 device comparisons are not
/// trusted: 2^-12, while the device's relative error in the scale, eps and
/// a distance is at most about 4 roundings, 2^-22 (abs, max exact; a
/// subtraction, the rounding of rel to f32 and one product): a thousand
/// times that, for a driver that rounds worse than IEEE.
pub const MARGIN_F32: f64 = 1.0 / 4096.0;
/// The same margin for f64 device lanes, 2^-30 (rounding about 2^-51).
pub const MARGIN_F64: f64 = 1.0 / 1_073_741_824.0;

/// Classify loop passes per lane per dispatch on software adapters, below
/// their silent 65535 back-edge limit (the pass is one flat loop).
const SOFTWARE_PASSES_PER_DISPATCH: u64 = 60_000;
/// Classify loop passes per lane per dispatch elsewhere.
const DEVICE_PASSES_PER_DISPATCH: u64 = 1 << 20;
/// Most classify dispatches per chunk; lanes that need more are left to the
/// host (unfinished).
const MAX_DISPATCHES: u64 = 1024;

/// Passes the classify loop may take for a lane of `samples` samples with
/// `p_max`: a scan pass per sample and one after, a pass per pair for every
/// p <= min(p_max, samples / 2), and one to spare.
pub fn worst_passes(samples: u32, p_max: u32) -> u64 {
    let n = u64::from(samples);
    let top = u64::from(p_max).min(n / 2);
    n + 2 + top * n - top * (top + 1) / 2
}

/// The header the classify kernel needs beyond [`shader_header`] (which
/// declares the lane-state layout of [`super::layout`] for both kernels):
/// the record's size and flag bits, and the two
/// functions that copy the record's state fields and test the omitted
/// ones, one line per field from this file's lists.
pub fn classify_header(p: Precision) -> String {
    let mut h = String::new();
    for (name, v) in [
        ("RECORD_WORDS", record_words(p) as u32),
        ("RECORD_REALS", RECORD_STATE_REALS.len() as u32),
        ("FLAG_CUT", FLAG_CUT),
        ("FLAG_BORDERLINE", FLAG_BORDERLINE),
        ("FLAG_UNFINISHED", FLAG_UNFINISHED),
        ("FLAG_BAD_TAG", FLAG_BAD_TAG),
        ("FLAG_STATE_NONZERO", FLAG_STATE_NONZERO),
        ("PERIOD_MAX", PERIOD_MAX),
    ] {
        h.push_str(&format!("const {name}: u32 = {v}u;\n"));
    }
    h.push_str("fn copy_record(local: u32, w: u32, r: u32) {\n");
    h.push_str("    let o = local * RECORD_WORDS;\n");
    for (k, su) in record_state_words(p).iter().enumerate() {
        h.push_str(&format!(
            "    record_word[o + {}u] = state_word[w + {su}u];\n",
            k + 1
        ));
    }
    h.push_str("    let q = local * RECORD_REALS;\n");
    for (k, sr) in RECORD_STATE_REALS.iter().enumerate() {
        h.push_str(&format!(
            "    record_real[q + {k}u] = state_real[r + {sr}u];\n"
        ));
    }
    h.push_str("}\nfn omitted_nonzero(w: u32) -> bool {\n    return false");
    for su in omitted_state_words(p) {
        h.push_str(&format!(" || state_word[w + {su}u] != 0u"));
    }
    h.push_str(";\n}\n");
    h
}

/// The full WGSL of one classify variant: the lane kernel's header, the
/// classify header, the classify kernel.
pub fn classify_source(key: PipelineKey) -> String {
    format!(
        "{}{}{}",
        shader_header(key),
        classify_header(key.precision),
        CLASSIFY_WGSL
    )
}

/// [`classify_source`], or the headers plus the file named by
/// `SDSWEEP_CLASSIFY_FILE` (kernel work and mutants, as
/// `SDSWEEP_KERNEL_FILE` for the lane kernel; loud, since the numbers then
/// come from another kernel than the one built in).
fn classify_kernel_source(key: PipelineKey) -> String {
    let Some(path) = std::env::var_os("SDSWEEP_CLASSIFY_FILE") else {
        return classify_source(key);
    };
    let shown = path.to_string_lossy();
    match std::fs::read_to_string(&path) {
        Ok(body) => {
            eprintln!(
                "sdsweep: SDSWEEP_CLASSIFY_FILE={shown}: compiling this classify kernel instead of the built-in one"
            );
            format!(
                "{}{}{body}",
                shader_header(key),
                classify_header(key.precision)
            )
        }
        Err(e) => {
            eprintln!(
                "sdsweep: SDSWEEP_CLASSIFY_FILE={shown} unreadable ({e}); using the built-in classify kernel"
            );
            classify_source(key)
        }
    }
}

/// Bytes of the classify kernel's uniform block (`struct Classify`): eight
/// u32 and two `Real`, 40 in f32 and 48 in f64; the buffer holds 48.
pub fn classify_uniforms_size(p: Precision) -> usize {
    8 * 4 + 2 * real_size(p)
}
const CLASSIFY_UNIFORMS_BYTES: u64 = 48;

/// The classify pipelines of one variant.
pub(crate) struct ClassifyPipeline {
    layout: wgpu::BindGroupLayout,
    classify: wgpu::ComputePipeline,
    unfinished: wgpu::ComputePipeline,
}

impl ClassifyPipeline {
    fn new(device: &wgpu::Device, key: PipelineKey) -> Result<Self, GpuError> {
        let desc = KernelDesc {
            module_label: "sdsweep classify kernel",
            layout_label: "sdsweep classify",
            source: classify_kernel_source(key),
            uniform_size: None,
            // state words and reals, samples (read); records (words and
            // reals), work between dispatches (words and reals) (written).
            read_only: 3,
            read_write: 4,
            entry_points: [ENTRY_CLASSIFY, ENTRY_CLASSIFY_UNFINISHED],
        };
        let (layout, [classify, unfinished]) = compute_pipelines(device, desc, || {
            format!(
                "classify, {}{}",
                key.precision.name(),
                if key.subgroups { ", subgroups" } else { "" }
            )
        })?;
        Ok(ClassifyPipeline {
            layout,
            classify,
            unfinished,
        })
    }
}

/// The classify pipeline of `pipelines`' variant, compiled on first use.
fn classify_pipeline(
    ctx: &GpuContext,
    pipelines: &Pipelines,
) -> Result<Arc<ClassifyPipeline>, GpuError> {
    pipelines
        .classify
        .get_or_init(|| ClassifyPipeline::new(&ctx.device, pipelines.key).map(Arc::new))
        .clone()
}

/// One lane of [`super::GpuEngine::run_summaries`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SummaryLane {
    /// What [`crate::integrate::LaneResult::summary`] gives for this lane
    /// on the host (its `status` is the lane's final status).
    pub summary: LaneSummary,
    /// Whether the host classified this lane from its samples, read back
    /// for it alone, because the device could not decide its period exactly
    /// (borderline, unfinished, or a bad sample tag).
    pub host_classified: bool,
}

/// A slot's classify buffers: uniforms, records (words and reals), the
/// lanes' places between dispatches, and the records' readback.
struct SummaryBuffers {
    lanes: usize,
    uniforms: wgpu::Buffer,
    record_word: wgpu::Buffer,
    record_real: wgpu::Buffer,
    work_word: wgpu::Buffer,
    work_real: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Where the record reals start in `readback`.
    real_offset: u64,
}

impl SummaryBuffers {
    fn new(ctx: &GpuContext, lanes: usize, precision: Precision) -> Result<Self, GpuError> {
        let n = lanes as u64;
        let rs = real_size(precision) as u64;
        let size = |bytes: u64| bytes.max(16).div_ceil(16) * 16;
        let words = size(n * record_words(precision) as u64 * 4);
        let reals = size(n * RECORD_STATE_REALS.len() as u64 * rs);
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let storage = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let b = SummaryBuffers {
            lanes,
            uniforms: buffer(
                "sdsweep classify uniforms",
                CLASSIFY_UNIFORMS_BYTES,
                U::UNIFORM | U::COPY_DST,
            ),
            record_word: buffer("sdsweep summary records (u32)", words, storage),
            record_real: buffer("sdsweep summary records (real)", reals, storage),
            work_word: buffer("sdsweep classify places", size(n * 16), storage),
            work_real: buffer("sdsweep classify scales", size(n * rs), storage),
            readback: buffer(
                "sdsweep summary readback",
                words + reals,
                U::MAP_READ | U::COPY_DST,
            ),
            real_offset: words,
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Runtime(format!(
                "allocating summary buffers for {lanes} lanes: {e}"
            )));
        }
        Ok(b)
    }
}

/// A chunk's records on their way to the host.
pub(super) struct SummaryPending {
    slot: usize,
    start: usize,
    count: usize,
    /// Bytes of record words and record reals.
    lens: [u64; 2],
    index: wgpu::SubmissionIndex,
    mapped: MapAnswer,
}

/// The [`ChunkReader`] of device summaries: after each chunk the classify
/// pass, then its records read back and decoded; the samples of the lanes
/// the device left to the host read back and classified there.
pub(super) struct SummaryReader {
    tol: PeriodTolerance,
    /// Classify loop passes per lane per dispatch.
    passes: u64,
    slots: [Option<SummaryBuffers>; 2],
}

impl SummaryReader {
    /// A reader classifying with `tol`; `passes` caps the classify loop's
    /// passes per lane per dispatch below the adapter's default.
    pub(super) fn new(ctx: &GpuContext, tol: PeriodTolerance, passes: Option<u64>) -> Self {
        let base = if ctx.adapter_info().device_type == wgpu::DeviceType::Cpu {
            SOFTWARE_PASSES_PER_DISPATCH
        } else {
            DEVICE_PASSES_PER_DISPATCH
        };
        SummaryReader {
            tol,
            passes: passes.map_or(base, |n| n.min(base)).max(1),
            slots: [None, None],
        }
    }

    /// The classify kernel's uniform block for a chunk of `count` lanes.
    fn uniforms(&self, run: &ChunkRun, count: usize, row_lanes: u32) -> Vec<u8> {
        let margin = match run.precision {
            Precision::F32 => MARGIN_F32,
            Precision::F64 => MARGIN_F64,
        };
        let words = [
            count as u32,
            row_lanes,
            run.spec.schedule.samples,
            self.tol.p_max,
            self.passes as u32,
            0,
            0,
            0,
        ];
        let mut bytes: Vec<u8> = bytemuck::cast_slice(&words).to_vec();
        let rel = [
            self.tol.relative * (1.0 - margin),
            self.tol.relative * (1.0 + margin),
        ];
        bytes.extend(super::buffers::to_real_bytes(&rel, run.precision));
        bytes.resize(CLASSIFY_UNIFORMS_BYTES as usize, 0);
        bytes
    }
}

impl ChunkReader for SummaryReader {
    type Lane = SummaryLane;
    type Pending = SummaryPending;

    fn full_readback(&self) -> bool {
        false
    }

    fn begin(&mut self, run: &ChunkRun, at: ChunkAt) -> Result<SummaryPending, GpuError> {
        let (ctx, b) = (run.ctx, at.buffers);
        let (slot, start, count) = (at.slot, at.start, at.count);
        let pipe = classify_pipeline(ctx, run.pipelines)?;
        if self.slots[slot].as_ref().is_none_or(|s| s.lanes < count) {
            self.slots[slot] = Some(SummaryBuffers::new(ctx, count, run.precision)?);
        }
        let sb = self.slots[slot]
            .as_ref()
            .ok_or_else(|| GpuError::Runtime("no summary buffers".into()))?;
        let (gx, gy) = workgroups(ctx, count)?;
        let uniforms = self.uniforms(run, count, gx * WORKGROUP_SIZE);
        ctx.queue.write_buffer(&sb.uniforms, 0, &uniforms);
        let bind = bind_group(
            ctx,
            "sdsweep classify",
            &pipe.layout,
            &[
                &sb.uniforms,
                &b.state_word,
                &b.state_real,
                &b.sample_real,
                &sb.record_word,
                &sb.record_real,
                &sb.work_word,
                &sb.work_real,
            ],
        );
        let sched = &run.spec.schedule;
        let dispatches = worst_passes(sched.samples, self.tol.p_max)
            .div_ceil(self.passes)
            .clamp(1, MAX_DISPATCHES);
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sdsweep classify"),
            });
        // Every lane starts at PHASE_START.
        enc.clear_buffer(&sb.work_word, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sdsweep classify"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind, &[]);
            pass.set_pipeline(&pipe.classify);
            for _ in 0..dispatches {
                pass.dispatch_workgroups(gx, gy, 1);
            }
            pass.set_pipeline(&pipe.unfinished);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        let rs = real_size(run.precision) as u64;
        let n = count as u64;
        let lens = [
            n * record_words(run.precision) as u64 * 4,
            n * RECORD_STATE_REALS.len() as u64 * rs,
        ];
        enc.copy_buffer_to_buffer(&sb.record_word, 0, &sb.readback, 0, lens[0]);
        enc.copy_buffer_to_buffer(&sb.record_real, 0, &sb.readback, sb.real_offset, lens[1]);
        let index = ctx.queue.submit(Some(enc.finish()));
        ctx.count(|s| {
            s.submits += 1;
            s.dispatches += dispatches + 1;
            s.bytes_uploaded += uniforms.len() as u64;
        });
        let rx = map_for_reading(&sb.readback);
        Ok(SummaryPending {
            slot,
            start,
            count,
            lens,
            index,
            mapped: rx,
        })
    }

    fn slot(p: &SummaryPending) -> usize {
        p.slot
    }

    fn finish(&self, run: &ChunkRun, b: &ChunkBuffers, p: SummaryPending) -> Decoded<SummaryLane> {
        let ctx = run.ctx;
        let sb = self.slots[p.slot]
            .as_ref()
            .ok_or_else(|| GpuError::Runtime("no summary buffers".into()))?;
        let (words, reals) = map_records(ctx, sb, &p, run.precision)?;
        let rw = record_words(run.precision);
        let rr = RECORD_STATE_REALS.len();
        // A cut lane's state may be inside a step: the chunk is not trusted
        // (the runner recomputes it), as in decode::finish_readback.
        let cut = (0..p.count)
            .filter(|i| words[i * rw] & FLAG_CUT != 0)
            .count();
        if cut > 0 {
            return Err(GpuError::Cut {
                first: p.start,
                lanes: cut,
            });
        }
        let mut out = Vec::with_capacity(p.count);
        let mut host = Vec::new();
        for i in 0..p.count {
            let lane = p.start + i;
            let rec = &words[i * rw..(i + 1) * rw];
            let d = decode_record(run, lane, rec, &reals[i * rr..(i + 1) * rr])?;
            if d.lane.host_classified {
                host.push(HostLane {
                    i,
                    samples: (d.samples as usize).min(run.spec.schedule.samples as usize),
                    stats: d.stats,
                });
            }
            out.push(d.lane);
        }
        if !host.is_empty() {
            classify_on_host(ctx, run, b, p.start, &host, &self.tol, &mut out)?;
        }
        Ok(out)
    }
}

/// Waits for a chunk's records (their copies only, not later work) and
/// copies them out of the mapped readback: words, and reals as f64.
fn map_records(
    ctx: &GpuContext,
    sb: &SummaryBuffers,
    p: &SummaryPending,
    precision: Precision,
) -> Result<(Vec<u32>, Vec<f64>), GpuError> {
    wait_mapped(ctx, Some(p.index.clone()), &p.mapped)?;
    let region = |off: u64, len: u64| {
        sb.readback
            .get_mapped_range(off..off + len)
            .map(|v| v.to_vec())
            .map_err(|e| GpuError::Runtime(format!("mapped range: {e}")))
    };
    let words = region(0, p.lens[0])?;
    let reals = region(sb.real_offset, p.lens[1])?;
    sb.readback.unmap();
    ctx.count(|s| {
        s.blocking_waits += 1;
        s.bytes_read_back += p.lens[0] + p.lens[1];
    });
    Ok((
        bytemuck::pod_collect_to_vec(&words),
        bytes_to_reals(&reals, precision),
    ))
}

/// A record decoded: the lane's summary, its time shares and the samples
/// it wrote.
struct DecodedRecord {
    lane: SummaryLane,
    stats: LaneStats,
    samples: u32,
}

/// Lane `lane`'s summary from its record (`rec` words, `reals`), checked
/// as [`super::decode`] checks a lane's state (status and mode flags, the
/// schedule), its time shares summed by the same code.
fn decode_record(
    run: &ChunkRun,
    lane: usize,
    rec: &[u32],
    reals: &[f64],
) -> Result<DecodedRecord, GpuError> {
    let spec = run.spec;
    let flags = rec[0];
    // The lane's state as decode reads it: the record's fields in their
    // places, the fields it leaves out 0 (checked on the device).
    let mut w = [0u32; STATE_WORDS];
    let mut r = [0f64; STATE_REALS];
    w[SU_STATUS] = flags & STATUS_MASK;
    w[SU_MODE] = (flags >> MODE_SHIFT) & STATUS_MASK;
    for (k, &su) in record_state_words(run.precision).iter().enumerate() {
        w[su] = rec[1 + k];
    }
    for (k, &sr) in RECORD_STATE_REALS.iter().enumerate() {
        r[sr] = reals[k];
    }
    let status = checked_status(spec, lane, &w)?;
    mode_of(w[SU_MODE])?;
    if flags & FLAG_STATE_NONZERO != 0 {
        return Err(GpuError::Runtime(format!(
            "lane {lane}: the kernel left state words {:?} nonzero in an f64 lane",
            omitted_state_words(run.precision)
        )));
    }
    let (p, _, _) = spec.lane(lane);
    let stats = lane_stats(&w, &r, spec.schedule.dt(&p));
    let period = if status == Status::Ok {
        flags >> PERIOD_SHIFT
    } else {
        0
    };
    let summary = LaneSummary::with_period(period, &stats, status, spec.schedule.samples);
    Ok(DecodedRecord {
        lane: SummaryLane {
            summary,
            host_classified: flags & HOST_FLAGS != 0,
        },
        stats,
        samples: w[SU_SAMPLES],
    })
}

/// A lane the host classifies: its place in the chunk, its samples and its
/// time shares.
struct HostLane {
    i: usize,
    samples: usize,
    stats: LaneStats,
}

/// Reads back the samples of the chunk's lanes `host` (from the chunk's
/// sample buffer, untouched since its lanes finished) and classifies them
/// as the normal path does: [`decode_samples`] (tags checked) and
/// [`LaneSummary::new`].
fn classify_on_host(
    ctx: &GpuContext,
    run: &ChunkRun,
    b: &ChunkBuffers,
    start: usize,
    host: &[HostLane],
    tol: &PeriodTolerance,
    out: &mut [SummaryLane],
) -> Result<(), GpuError> {
    let spec = run.spec;
    let per_sample = sample_reals(carries_tangent(spec)) as usize;
    let record = per_sample as u64 * real_size(run.precision) as u64;
    let stride = u64::from(spec.schedule.samples) * record;
    let total: u64 = host.iter().map(|h| h.samples as u64 * record).sum();
    let bytes = if total > 0 {
        let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdsweep borderline samples"),
            size: total.div_ceil(16) * 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sdsweep borderline samples"),
            });
        let mut at = 0;
        for h in host.iter().filter(|h| h.samples > 0) {
            let len = h.samples as u64 * record;
            enc.copy_buffer_to_buffer(&b.sample_real, h.i as u64 * stride, &staging, at, len);
            at += len;
        }
        ctx.queue.submit(Some(enc.finish()));
        ctx.count(|s| s.submits += 1);
        map_and_read(ctx, &staging, total)?
    } else {
        Vec::new()
    };
    let all = bytes_to_reals(&bytes, run.precision);
    let mut at = 0;
    for h in host {
        let lane = start + h.i;
        let records = &all[at..at + h.samples * per_sample];
        at += h.samples * per_sample;
        let samples = decode_samples(spec, records, lane, h.samples)?;
        let status = out[h.i].summary.status;
        out[h.i].summary = LaneSummary::new(&samples, &h.stats, status, spec.schedule.samples, tol);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_64_bytes_in_both_precisions() {
        for p in [Precision::F32, Precision::F64] {
            let bytes = record_words(p) * 4 + RECORD_STATE_REALS.len() * real_size(p);
            assert_eq!(bytes, RECORD_BYTES, "{}", p.name());
            assert_eq!(record_words(p), 1 + record_state_words(p).len());
        }
    }

    #[test]
    fn the_classify_kernel_validates_and_its_uniforms_match() {
        for p in [Precision::F32, Precision::F64] {
            for subgroups in [true, false] {
                let key = PipelineKey {
                    precision: p,
                    events: true,
                    lyapunov: false,
                    subgroups,
                    test_cut_at: 0,
                    forcing_table: false,
                    stream_density: false,
                };
                let src = classify_source(key);
                let module = super::super::naga_check::parse_and_validate(&src, p)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.name()));
                assert_eq!(
                    super::super::naga_check::struct_size(&module, "Classify"),
                    Some(classify_uniforms_size(p) as u32)
                );
                assert!(classify_uniforms_size(p) as u64 <= CLASSIFY_UNIFORMS_BYTES);
                for name in [ENTRY_CLASSIFY, ENTRY_CLASSIFY_UNFINISHED] {
                    let ep = module.entry_points.iter().find(|e| e.name == name);
                    assert_eq!(
                        ep.map(|e| e.workgroup_size),
                        Some([WORKGROUP_SIZE, 1, 1]),
                        "{name}"
                    );
                }
            }
        }
    }

    #[test]
    fn worst_passes_cover_every_pair_of_every_period() {
        // 10 samples, p <= 5: 10 + 2 scan passes, 9 + 8 + 7 + 6 + 5 pairs.
        assert_eq!(worst_passes(10, 64), 12 + 35);
        assert_eq!(worst_passes(10, 2), 12 + 17);
        assert_eq!(worst_passes(1, 64), 3);
        assert_eq!(worst_passes(0, 64), 2);
    }
}
