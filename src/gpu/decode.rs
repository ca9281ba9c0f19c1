//! A finished chunk back on the host: its state and samples copied into
//! the readback buffer and mapped without waiting on later work, then each
//! lane checked against its schedule and decoded into the reference's
//! [`LaneResult`], through the named state constants of [`super::layout`].

use super::buffers::*;
use super::context::GpuContext;
use super::error::GpuError;
use super::layout::*;
use crate::integrate::{LaneResult, LaneState, LaneStats, ModeSequence, Sample, Status, Tangent};
use crate::model::Mode;
use crate::sweep::{Precision, SweepSpec};

/// Queues the copy of a finished chunk's state and samples (lanes
/// `start..start + count` of the sweep; samples only with `samples`) into
/// its readback buffer and asks for the map; does not wait.
pub(super) fn begin_readback(
    ctx: &GpuContext,
    spec: &SweepSpec,
    at: ChunkAt,
    samples: bool,
) -> Readback {
    let ChunkAt {
        buffers: b,
        slot,
        start,
        count,
    } = at;
    let rs = real_size(b.precision);
    let sample_bytes =
        count * spec.schedule.samples as usize * sample_reals(carries_tangent(spec)) as usize * rs;
    let lens = [
        (count * STATE_REALS * rs) as u64,
        (count * STATE_WORDS * 4) as u64,
        if samples { sample_bytes as u64 } else { 0 },
    ];
    let mut enc = ctx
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
    let index = ctx.queue.submit(Some(enc.finish()));
    ctx.count(|s| s.submits += 1);
    let rx = map_for_reading(&b.readback);
    Readback {
        slot,
        start,
        count,
        samples,
        lens,
        index,
        mapped: rx,
    }
}

/// A chunk's words as read back: state reals, state words, sample reals.
struct ChunkData {
    reals: Vec<f64>,
    words: Vec<u32>,
    samples: Vec<f64>,
}

/// Waits for a readback (its copies only, not later work) and copies its
/// three regions out of the mapped buffer.
fn map_readback(
    ctx: &GpuContext,
    b: &ChunkBuffers,
    rb: &Readback,
    precision: Precision,
) -> Result<ChunkData, GpuError> {
    wait_mapped(ctx, Some(rb.index.clone()), &rb.mapped)?;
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
    let (reals, words, samples) = (region(0)?, region(1)?, region(2)?);
    b.readback.unmap();
    ctx.count(|s| {
        s.blocking_waits += 1;
        s.bytes_read_back += rb.lens.iter().sum::<u64>();
    });
    Ok(ChunkData {
        reals: bytes_to_reals(&reals, precision),
        words: bytemuck::pod_collect_to_vec(&words),
        samples: bytes_to_reals(&samples, precision),
    })
}

/// Waits for a readback and decodes the chunk's lanes; a chunk with a lane
/// whose kernel pass was cut is refused whole ([`GpuError::Cut`]).
pub(super) fn finish_readback(
    ctx: &GpuContext,
    spec: &SweepSpec,
    b: &ChunkBuffers,
    rb: Readback,
    precision: Precision,
) -> Result<Vec<LaneResult>, GpuError> {
    let data = map_readback(ctx, b, &rb, precision)?;
    // A pass that ended without its clean exit leaves lanes that may be
    // inside a step: the chunk is not trusted (the runner recomputes it).
    let cut = (0..rb.count)
        .filter(|i| data.words[i * STATE_WORDS + SU_CUT] != 0)
        .count();
    if cut > 0 {
        return Err(GpuError::Cut {
            first: rb.start,
            lanes: cut,
        });
    }
    (0..rb.count)
        .map(|i| decode_lane(spec, &data, i, rb.start + i, rb.samples))
        .collect()
}

pub(super) fn mode_of(v: u32) -> Result<Mode, GpuError> {
    Mode::from_u32(v).ok_or_else(|| GpuError::Runtime(format!("kernel wrote mode flag {v}")))
}

/// Lane `lane`'s status from its state words `w`, checked against its
/// schedule: every lane that stayed in the domain took exactly the steps
/// of its schedule and wrote every sample.
pub(super) fn checked_status(spec: &SweepSpec, lane: usize, w: &[u32]) -> Result<Status, GpuError> {
    let sched = &spec.schedule;
    let status = Status::from_u32(w[SU_STATUS])
        .ok_or_else(|| GpuError::Runtime(format!("kernel wrote status flag {}", w[SU_STATUS])))?;
    let s = sched.samples as usize;
    let end_period = sched.total_periods();
    let sampled_steps = u64::from(sched.samples) * u64::from(sched.steps_per_period);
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
    Ok(status)
}

/// A lane's time shares from its state words `w` and reals `r`, with
/// steps of `dt`. Folded partial times: reals in f64 lanes, fixed-point
/// counts of 2^-20 steps in f32 lanes (one of the two is 0).
pub(super) fn lane_stats(w: &[u32], r: &[f64], dt: f64) -> LaneStats {
    let fixed = |at: usize| {
        ((u64::from(w[at + 1]) << 32) | u64::from(w[at])) as f64 / FIXED_UNITS_PER_STEP * dt
    };
    LaneStats {
        stick_time: f64::from(w[SU_STICK_STEPS]) * dt
            + (r[SR_STICK_FRAC] + fixed(SU_STICK_Q) + r[SR_STICK_PERIOD]),
        above_time: f64::from(w[SU_ABOVE_STEPS]) * dt
            + (r[SR_ABOVE_FRAC] + fixed(SU_ABOVE_Q) + r[SR_ABOVE_PERIOD]),
        sampled_time: f64::from(w[SU_SAMPLED_STEPS]) * dt,
        stick_episodes: u64::from(w[SU_EPISODES]),
    }
}

/// Lane `lane` of the sweep, the chunk's `i`-th: checked against its
/// schedule, decoded with its samples when `with_samples`.
fn decode_lane(
    spec: &SweepSpec,
    data: &ChunkData,
    i: usize,
    lane: usize,
    with_samples: bool,
) -> Result<LaneResult, GpuError> {
    let sched = &spec.schedule;
    let (p, _, _) = spec.lane(lane);
    let dt = sched.dt(&p);
    let r = &data.reals[i * STATE_REALS..(i + 1) * STATE_REALS];
    let w = &data.words[i * STATE_WORDS..(i + 1) * STATE_WORDS];
    let status = checked_status(spec, lane, w)?;
    let s = sched.samples as usize;
    let n = if with_samples {
        (w[SU_SAMPLES] as usize).min(s)
    } else {
        0
    };
    let sr = sample_reals(carries_tangent(spec)) as usize;
    let lane_samples = &data.samples[(sr * i * s).min(data.samples.len())..];
    let samples = decode_samples(spec, lane_samples, lane, n)?;
    // Mirror of integrate::LaneRun::finish: the kernel stored the tangent's
    // growth over each sampled period (1 where the CPU skips it, whose
    // logarithm adds 0); the logarithms are taken and summed here, in f64,
    // in period order from 0 as the reference sums them.
    let log_growth = (0..n).fold(0.0, |sum: f64, j| sum + lane_samples[sr * j + 3].ln());
    let lyapunov = (carries_tangent(spec) && n > 0 && status == Status::Ok)
        .then(|| log_growth / (n as f64 * sched.period(&p)));
    // A Floquet pass: the final tangent (renormalised at each period end)
    // with the growth taken out of it, and the modes of the sampled window.
    let floquet = spec.tangents.is_some();
    let tangent = floquet.then(|| Tangent {
        direction: [r[SR_DX], r[SR_DY]],
        log_growth,
    });
    let sequence = floquet.then(|| mode_sequence(w)).transpose()?;
    Ok(LaneResult {
        samples,
        stats: lane_stats(w, r, dt),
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
        tangent,
        sequence,
    })
}

/// A lane's mode sequence from its state words `w` (mirror of
/// `integrate::ModeSequence`): the count, and the first [`SEQ_KEPT`] modes
/// unpacked, 2 bits each, [`SEQ_PER_WORD`] to a word.
fn mode_sequence(w: &[u32]) -> Result<ModeSequence, GpuError> {
    let len = w[SU_SEQ_LEN];
    let kept = (len as usize).min(SEQ_KEPT);
    let modes = (0..kept)
        .map(|i| {
            let word = w[SU_SEQ0 + i / SEQ_PER_WORD];
            mode_of((word >> (2 * (i % SEQ_PER_WORD))) & 3)
        })
        .collect::<Result<_, _>>()?;
    Ok(ModeSequence { modes, len })
}

/// The first `n` samples of lane `lane`, from its sample records
/// `records` (the lane's first record first), each checked to stand in its
/// own place (the tag's index j).
pub(super) fn decode_samples(
    spec: &SweepSpec,
    records: &[f64],
    lane: usize,
    n: usize,
) -> Result<Vec<Sample>, GpuError> {
    let sr = sample_reals(carries_tangent(spec)) as usize;
    let transient = u64::from(spec.schedule.transient);
    (0..n)
        .map(|j| {
            let at = sr * j;
            let tag = records[at + 2];
            let (mode, index) = sample_tag(tag).ok_or_else(|| {
                GpuError::Runtime(format!(
                    "lane {lane} sample {j}: the kernel wrote the tag {tag}"
                ))
            })?;
            if index != j as u64 {
                return Err(GpuError::Runtime(format!(
                    "lane {lane}: the kernel wrote sample {index} in place {j}"
                )));
            }
            Ok(Sample {
                k: transient + 1 + j as u64,
                x: records[at],
                y: records[at + 1],
                mode: mode_of(mode)?,
            })
        })
        .collect()
}

/// A sample's tag as the kernel stores it, mode + 4 j (an exact integer):
/// its mode flag and index j; None for anything else.
pub(super) fn sample_tag(v: f64) -> Option<(u32, u64)> {
    if !(v >= 0.0 && v.fract() == 0.0 && v < 2f64.powi(53)) {
        return None;
    }
    let t = v as u64;
    Some(((t & 3) as u32, t >> 2))
}
