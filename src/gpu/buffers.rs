//! The GPU runner's buffers: the ones every chunk of a run reads (uniform
//! template, sweep descriptor, density columns and grid), a chunk's own
//! (lane state, samples, readback, progress), and reading them back.

use super::context::GpuContext;
use super::error::GpuError;
use super::layout::*;
use super::pipeline::Uniforms;
use crate::sweep::density::DensityGrid;
use crate::sweep::{Precision, SweepSpec};
use std::ops::Range;
use std::sync::{Arc, Mutex};
use wgpu::util::DeviceExt;

pub(super) fn real_size(p: Precision) -> usize {
    match p {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

pub(super) fn to_real_bytes(v: &[f64], p: Precision) -> Vec<u8> {
    match p {
        Precision::F32 => {
            bytemuck::cast_slice(&v.iter().map(|&x| x as f32).collect::<Vec<f32>>()).to_vec()
        }
        Precision::F64 => bytemuck::cast_slice(v).to_vec(),
    }
}

pub(super) fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

/// A bind group of `layout` with `buffers` bound whole at bindings 0, 1, ...
/// in order (the order of the kernel's `@binding`s and of the pipeline's
/// layout entries).
pub(super) fn bind_group(
    ctx: &GpuContext,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> =
        (0u32..).zip(buffers).map(|(i, b)| entry(i, b)).collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// The forcing table of a period of `n` aligned steps: (cos, sin) of
/// pi i / n for i = 0 ..= 2 n (every half step of the period and its end),
/// interleaved, in f64; the descriptor's upload rounds it to the lane
/// precision. Step j's forcing vector is entries 2 j, 2 j + 1 and 2 j + 2.
pub(super) fn forcing_table(n: u32) -> Vec<f64> {
    (0..=2 * u64::from(n))
        .flat_map(|i| {
            let (s, c) = (std::f64::consts::PI * i as f64 / f64::from(n)).sin_cos();
            [c, s]
        })
        .collect()
}

/// Buffers every chunk of a run reads: the uniform template and the sweep
/// descriptor (with the forcing table where the kernel reads it; else the
/// kernel computes the forcing of each aligned step itself), and for a
/// density run each lane's grid column and the grid.
pub(super) struct SharedBuffers {
    pub(super) uniforms: Uniforms,
    pub(super) desc: Arc<wgpu::Buffer>,
    /// The run's first lane.
    pub(super) range_start: usize,
    /// Per lane of the run, its lane word: its start mode (above
    /// [`LANE_MODE_SHIFT`]) and density column ([`NO_BIN`] outside the grid
    /// or without one). The lanes' only per-lane upload: 4 bytes each.
    pub(super) lane_word: wgpu::Buffer,
    /// Counts, then stuck counts, per bin (a 16-byte placeholder without
    /// a grid).
    pub(super) density: wgpu::Buffer,
    /// Whether each chunk ends with a bin pass (a density run whose samples
    /// are stored; a streamed one counts them as they are taken).
    pub(super) binning: bool,
}

impl SharedBuffers {
    pub(super) fn new(
        ctx: &GpuContext,
        spec: &SweepSpec,
        precision: Precision,
        range: &Range<usize>,
        grid: Option<(&DensityGrid, u32)>,
        forcing: bool,
        cache: &DescriptorCache,
    ) -> Result<Self, GpuError> {
        let sched = &spec.schedule;
        let b = &spec.base;
        let mut desc = vec![b.alpha, b.g1, b.mu_s, b.mu_k, b.v0, b.c, b.f, b.w];
        desc.extend([spec.start.0, spec.start.1, sched.user_period.unwrap_or(0.0)]);
        debug_assert_eq!(desc.len(), DESC_AXIS_VALUES);
        let mut u = Uniforms {
            steps_per_period: sched.steps_per_period,
            transient: sched.transient,
            samples: sched.samples,
            n0: 1,
            axis0: AXIS_NONE,
            axis1: AXIS_NONE,
            has_user_period: u32::from(sched.user_period.is_some()),
            starts: AXIS_NONE,
            forcing_table: AXIS_NONE,
            tangents: AXIS_NONE,
            sample_reals: sample_reals(carries_tangent(spec)),
            ..Uniforms::default()
        };
        for (i, a) in spec.axes.iter().enumerate() {
            if a.values.is_empty() {
                return Err(GpuError::Runtime(format!(
                    "sweep axis {} has no values",
                    a.axis.name()
                )));
            }
            let offset = desc.len() as u32;
            desc.extend(&a.values);
            if i == 0 {
                u.axis0 = a.axis.code();
                u.axis_values0 = offset;
                u.n0 = a.values.len() as u32;
            } else {
                u.axis1 = a.axis.code();
                u.axis_values1 = offset;
            }
        }
        // Per-lane starts (continuation stages) are state, not parameters:
        // one (x0, y0) pair per lane of the whole sweep.
        // A repeating set (an atlas's) is laid out once per lane.
        if let Some(starts) = &spec.starts {
            u.starts = desc.len() as u32;
            let lanes = spec.lanes();
            desc.extend(starts.iter().cycle().take(lanes).flat_map(|&(x, y)| [x, y]));
        }
        // A Floquet pass's tangent starts: one (dx, dy) pair per lane of the
        // whole sweep, as the starts.
        if let Some(tangents) = &spec.tangents {
            u.tangents = desc.len() as u32;
            desc.extend(tangents.iter().flatten());
        }
        let cap = ctx
            .limits()
            .max_storage_buffer_binding_size
            .min(ctx.limits().max_buffer_size);
        let rs = real_size(precision) as u64;
        if let Some((g, mode)) = grid {
            u.density_mode = mode;
            u.density_nx = g.nx as u32;
            u.density_ny = g.ny as u32;
            u.density_desc = desc.len() as u32;
            desc.extend([g.x_range.0, g.x_range.1]);
        }
        let lane_words = lane_words(spec, range, grid.map(|(g, _)| g));
        if forcing {
            u.forcing_table = desc.len() as u32;
            desc.extend(forcing_table(sched.steps_per_period));
        }
        let len = desc.len();
        if len as u64 * rs > cap {
            return Err(GpuError::Runtime(format!(
                "sweep descriptor of {len} values exceeds the adapter's {cap}-byte buffer limit"
            )));
        }
        let density_bytes = grid.map_or(0, |(g, _)| 2 * g.nx as u64 * g.ny as u64 * 4);
        if density_bytes > cap || lane_words.len() as u64 * 4 > cap {
            return Err(GpuError::Runtime(format!(
                "density grid of {density_bytes} bytes or {} lane columns exceed the adapter's {cap}-byte buffer limit",
                lane_words.len()
            )));
        }
        let density = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sdsweep density grid"),
            size: density_bytes.max(16).div_ceil(16) * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            // wgpu zero-initializes buffers: the grid starts empty
            mapped_at_creation: false,
        });
        ctx.count(|s| s.bytes_uploaded += lane_words.len() as u64 * 4);
        Ok(SharedBuffers {
            uniforms: u,
            range_start: range.start,
            lane_word: ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("sdsweep lane words"),
                    contents: bytemuck::cast_slice(&lane_words),
                    usage: wgpu::BufferUsages::STORAGE,
                }),
            density,
            binning: grid.is_some_and(|(_, mode)| mode != DENSITY_STREAM),
            desc: cache.buffer(ctx, precision, desc),
        })
    }
}

/// The lane words of lanes `range` of `spec` (at least 4 words: a binding
/// is not empty): each lane's start mode, decided in f64 as the reference
/// decides it ([`LaneState::start`]; `init_lanes` takes it from here), and
/// its column of `grid`.
///
/// [`LaneState::start`]: crate::integrate::LaneState::start
fn lane_words(spec: &SweepSpec, range: &Range<usize>, grid: Option<&DensityGrid>) -> Vec<u32> {
    let mut words: Vec<u32> = range
        .clone()
        .map(|lane| {
            let (p, x0, y0) = spec.lane(lane);
            let mode = crate::integrate::LaneState::start(&p, x0, y0).mode.as_u32();
            let column = grid
                .and_then(|g| {
                    g.param_bin(spec.lane_coords(lane).first().copied().unwrap_or(f64::NAN))
                })
                .map_or(NO_BIN, |b| b as u32);
            (mode << LANE_MODE_SHIFT) | column
        })
        .collect();
    words.resize(words.len().max(4), NO_BIN);
    words
}

/// The last sweep descriptor uploaded, kept across engine calls, so that
/// the calls of one sweep (a run's chunks, each an engine call) upload it
/// once: a call whose descriptor has the same bits and precision reuses
/// the buffer.
#[derive(Default)]
pub(super) struct DescriptorCache(Mutex<Option<CachedDescriptor>>);

struct CachedDescriptor {
    precision: Precision,
    values: Vec<f64>,
    buffer: Arc<wgpu::Buffer>,
}

impl std::fmt::Debug for DescriptorCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let values = self
            .0
            .lock()
            .map_or(0, |c| c.as_ref().map_or(0, |c| c.values.len()));
        write!(f, "DescriptorCache({values} values)")
    }
}

impl DescriptorCache {
    fn buffer(
        &self,
        ctx: &GpuContext,
        precision: Precision,
        values: Vec<f64>,
    ) -> Arc<wgpu::Buffer> {
        let mut cached = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let same = |c: &CachedDescriptor| {
            c.precision == precision
                && c.values.len() == values.len()
                && c.values
                    .iter()
                    .zip(&values)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if let Some(c) = cached.as_ref().filter(|c| same(c)) {
            return c.buffer.clone();
        }
        let contents = to_real_bytes(&values, precision);
        ctx.count(|s| s.bytes_uploaded += contents.len() as u64);
        let buffer = Arc::new(
            ctx.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("sdsweep descriptor"),
                    contents: &contents,
                    usage: wgpu::BufferUsages::STORAGE,
                }),
        );
        *cached = Some(CachedDescriptor {
            precision,
            values,
            buffer: buffer.clone(),
        });
        buffer
    }
}

/// A chunk's results on their way to the host: the copies into its
/// readback buffer (submission `index`) and the map request.
pub(super) struct Readback {
    pub(super) slot: usize,
    pub(super) start: usize,
    pub(super) count: usize,
    /// Whether the samples were copied (not in a density-only run).
    pub(super) samples: bool,
    /// Bytes of state reals, state words and samples.
    pub(super) lens: [u64; 3],
    pub(super) index: wgpu::SubmissionIndex,
    pub(super) mapped: MapAnswer,
}

/// Per-chunk buffers: lane state, samples, and a readback buffer that holds
/// a copy of all three (mapped once per chunk; a 16-byte placeholder in a
/// run whose chunks read back other buffers, device summaries).
pub(super) struct ChunkBuffers {
    pub(super) lanes: usize,
    pub(super) precision: Precision,
    pub(super) uniforms: wgpu::Buffer,
    pub(super) state_real: wgpu::Buffer,
    pub(super) state_word: wgpu::Buffer,
    pub(super) sample_real: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    /// Where state reals, state words and samples start in `readback`.
    pub(super) readback_offsets: [u64; 3],
    pub(super) progress: wgpu::Buffer,
    pub(super) progress_staging: wgpu::Buffer,
}

/// Size of the kernel's `progress` buffer.
pub(super) const PROGRESS_BYTES: u64 = 16;

impl ChunkBuffers {
    pub(super) fn new(
        ctx: &GpuContext,
        lanes: usize,
        samples: u32,
        sample_reals: u32,
        precision: Precision,
        full_readback: bool,
    ) -> Result<Self, GpuError> {
        let rs = real_size(precision) as u64;
        let n = lanes as u64;
        let s = u64::from(samples);
        // Bindings may not be empty (nor smaller than one f64 sample record,
        // 32 bytes, in a streamed run that stores none); sizes are kept
        // multiples of 16.
        let size = |bytes: u64| bytes.max(32).div_ceil(16) * 16;
        let sizes = [
            size(n * STATE_REALS as u64 * rs),
            size(n * STATE_WORDS as u64 * 4),
            size(n * s * u64::from(sample_reals) * rs),
        ];
        let storage = |label: &str, bytes: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let readback_offsets = [0, sizes[0], sizes[0] + sizes[1]];
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let b = ChunkBuffers {
            lanes,
            precision,
            readback_offsets,
            uniforms: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdsweep uniforms"),
                size: super::pipeline::UNIFORMS_SIZE as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            state_real: storage("sdsweep state (real)", sizes[0]),
            state_word: storage("sdsweep state (u32)", sizes[1]),
            sample_real: storage("sdsweep samples (x, y, mode, growth)", sizes[2]),
            readback: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdsweep readback"),
                size: if full_readback {
                    sizes.iter().sum()
                } else {
                    16
                },
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            progress: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdsweep progress"),
                size: PROGRESS_BYTES,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            progress_staging: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sdsweep progress staging"),
                size: PROGRESS_BYTES,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Runtime(format!(
                "allocating buffers for {lanes} lanes: {e}"
            )));
        }
        Ok(b)
    }
}

/// Copies `len` bytes of `src` (a COPY_SRC buffer) to a new mappable buffer
/// and reads them, waiting for all work queued before.
pub(super) fn read_buffer(
    ctx: &GpuContext,
    src: &wgpu::Buffer,
    len: u64,
) -> Result<Vec<u8>, GpuError> {
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sdsweep readback (one-off)"),
        size: len.div_ceil(16) * 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sdsweep readback"),
        });
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, len.div_ceil(16) * 16);
    ctx.queue.submit(Some(enc.finish()));
    ctx.count(|s| s.submits += 1);
    map_and_read(ctx, &staging, len)
}

/// The answer of a map request ([`map_for_reading`]).
pub(super) type MapAnswer = std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>;

/// Asks for `buffer` to be mapped for reading once the queued work is done;
/// does not wait ([`wait_mapped`] does).
pub(super) fn map_for_reading(buffer: &wgpu::Buffer) -> MapAnswer {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    rx
}

/// Waits for the device to finish submission `index` (all queued work
/// when `None`) and for the map request `mapped` to succeed.
pub(super) fn wait_mapped(
    ctx: &GpuContext,
    index: Option<wgpu::SubmissionIndex>,
    mapped: &MapAnswer,
) -> Result<(), GpuError> {
    ctx.device
        .poll(wgpu::PollType::Wait {
            submission_index: index,
            timeout: None,
        })
        .map_err(|e| GpuError::Runtime(format!("device poll: {e}")))?;
    mapped
        .recv()
        .map_err(|_| GpuError::Runtime("buffer map callback dropped".into()))?
        .map_err(|e| GpuError::Runtime(format!("buffer map: {e}")))
}

/// Maps `buffer` after the queued work and copies out its first `len` bytes.
pub(super) fn map_and_read(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    len: u64,
) -> Result<Vec<u8>, GpuError> {
    let rx = map_for_reading(buffer);
    wait_mapped(ctx, None, &rx)?;
    let data = buffer
        .get_mapped_range(..len)
        .map_err(|e| GpuError::Runtime(format!("mapped range: {e}")))?
        .to_vec();
    buffer.unmap();
    ctx.count(|s| {
        s.blocking_waits += 1;
        s.bytes_read_back += len;
    });
    Ok(data)
}

/// Waits for the submitted batch and reads `progress[0]`.
pub(super) fn read_progress(ctx: &GpuContext, b: &ChunkBuffers) -> Result<u32, GpuError> {
    let v = map_and_read(ctx, &b.progress_staging, 4)?;
    Ok(u32::from_le_bytes([v[0], v[1], v[2], v[3]]))
}

pub(super) fn bytes_to_reals(bytes: &[u8], p: Precision) -> Vec<f64> {
    match p {
        Precision::F32 => bytemuck::pod_collect_to_vec::<u8, f32>(bytes)
            .into_iter()
            .map(f64::from)
            .collect(),
        Precision::F64 => bytemuck::pod_collect_to_vec::<u8, f64>(bytes),
    }
}

/// Whether the lanes of `spec` carry a tangent: Lyapunov exponents, or a
/// Floquet pass (per-lane tangent starts, which imply them). Their pipeline
/// is the `LYAPUNOV` variant.
pub(super) fn carries_tangent(spec: &SweepSpec) -> bool {
    spec.lyapunov || spec.tangents.is_some()
}

/// Reals per sample record (mirror of `u.sample_reals` in the kernel):
/// (x, y, mode, tangent growth), one vector store per sample (lavapipe
/// pays for every store instruction in every loop iteration, masked or
/// not), the growth 1 without Lyapunov exponents.
pub(super) fn sample_reals(_lyapunov: bool) -> u32 {
    4
}

/// A finished chunk: lanes `start..start + count` of the sweep, in the
/// buffers of slot `slot`.
pub(super) struct ChunkAt<'a> {
    pub(super) buffers: &'a ChunkBuffers,
    pub(super) slot: usize,
    pub(super) start: usize,
    pub(super) count: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the device gets of `table` in `p`: the descriptor's upload.
    fn uploaded(table: &[f64], p: Precision) -> Vec<f64> {
        let bytes = to_real_bytes(table, p);
        match p {
            Precision::F32 => bytes
                .chunks_exact(4)
                .map(|b| f64::from(f32::from_le_bytes(b.try_into().expect("4 bytes"))))
                .collect(),
            Precision::F64 => bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect(),
        }
    }

    #[test]
    fn the_forcing_table_is_f64_cos_and_sin_of_every_half_step_rounded_to_the_lane_precision() {
        use std::f64::consts::{PI, TAU};
        for n in [4u32, 7, 64, 250, 500, 1000] {
            let table = forcing_table(n);
            assert_eq!(table.len(), 2 * (2 * n as usize + 1), "n = {n}");
            let (t32, t64) = (
                uploaded(&table, Precision::F32),
                uploaded(&table, Precision::F64),
            );
            for i in 0..=2 * n {
                let (s, c) = (PI * f64::from(i) / f64::from(n)).sin_cos();
                let k = 2 * i as usize;
                assert_eq!((t64[k], t64[k + 1]), (c, s), "n = {n}, entry {i}");
                // Rounded to nearest, not truncated: the f32 of the f64.
                assert_eq!(
                    (t32[k], t32[k + 1]),
                    (f64::from(c as f32), f64::from(s as f32)),
                    "n = {n}, entry {i}"
                );
            }
            // Step j's forcing vector (cos, sin at j, cos at j + 1/2 and
            // j + 1) sits at 4 j, 4 j + 1, 4 j + 2, 4 j + 4: the angles
            // 2 pi j / N, 2 pi (j + 1/2) / N, 2 pi (j + 1) / N of the
            // kernel's step_forcing, computed another way.
            for j in 0..n as usize {
                let at = |steps: f64| TAU * (j as f64 + steps) / f64::from(n);
                let want = [at(0.0).cos(), at(0.0).sin(), at(0.5).cos(), at(1.0).cos()];
                let got = [t64[4 * j], t64[4 * j + 1], t64[4 * j + 2], t64[4 * j + 4]];
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (g - w).abs() <= 4.0 * f64::EPSILON,
                        "n = {n}, step {j}: {got:?} vs {want:?}"
                    );
                }
            }
            // The period closes: the last entry is step N, angle 2 pi.
            assert_eq!(t32[4 * n as usize], 1.0);
            assert!(t64[4 * n as usize + 1].abs() < 1e-15);
        }
    }
}
