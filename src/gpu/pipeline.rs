//! The WGSL source (one file over `alias Real`), its generated header, the
//! uniform block shared with the kernel, and the compiled pipelines.

use super::classify::ClassifyPipeline;
use super::error::GpuError;
use crate::sweep::Precision;
use bytemuck::{Pod, Zeroable};
use std::sync::{Arc, OnceLock};

/// The kernel, written once over `Real` (shaders/lane.wgsl).
pub const LANE_WGSL: &str = include_str!("../../shaders/lane.wgsl");

/// Invocations per workgroup; written into the shader header, nowhere else.
pub const WORKGROUP_SIZE: u32 = 64;

/// The kernel's entry point that puts every lane at its start.
pub const ENTRY_INIT: &str = "init_lanes";
/// The kernel's entry point that advances lanes by a bounded number of steps.
pub const ENTRY_ADVANCE: &str = "advance";
/// The kernel's entry point that counts finished lanes' samples into the
/// density grid.
pub const ENTRY_BIN: &str = "bin_samples";

pub use super::layout::{STATE_REALS, STATE_WORDS};

/// The uniform block (mirror of `struct Uniforms` in the kernel): scalar
/// u32 fields only, 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct Uniforms {
    /// Global index of the chunk's first lane.
    pub lane_offset: u32,
    /// Lanes in this chunk.
    pub lane_count: u32,
    /// Invocations per row of the 2D dispatch.
    pub row_lanes: u32,
    /// Most aligned steps one dispatch takes per lane.
    pub steps_per_dispatch: u32,
    /// Schedule::steps_per_period.
    pub steps_per_period: u32,
    /// Schedule::transient.
    pub transient: u32,
    /// Schedule::samples (also the per-lane sample stride).
    pub samples: u32,
    /// Length of axis 0 (1 when there is none).
    pub n0: u32,
    /// Axis code of axis 0 (`Axis::code`), or [`AXIS_NONE`](super::layout::AXIS_NONE).
    pub axis0: u32,
    /// Axis code of axis 1, or [`AXIS_NONE`](super::layout::AXIS_NONE).
    pub axis1: u32,
    /// Index of axis 0's first value in the descriptor.
    pub axis_values0: u32,
    /// Index of axis 1's first value in the descriptor.
    pub axis_values1: u32,
    /// 1 when the schedule gives a user period.
    pub has_user_period: u32,
    /// Index of the per-lane starts (x0, y0 pairs) in the descriptor, or
    /// [`AXIS_NONE`](super::layout::AXIS_NONE) when every lane starts from the spec's start and axes.
    pub starts: u32,
    /// Reals per sample record: 4, (x, y, mode, the tangent's growth over
    /// the period); the growth is 1 without Lyapunov lanes.
    pub sample_reals: u32,
    /// Most evaluations (RK4 stage sets or margins) per lane per dispatch,
    /// over the kernel's loops; a step without events takes one.
    pub iterations_per_dispatch: u32,
    /// Density grid columns (parameter bins), for `bin_samples`.
    pub density_nx: u32,
    /// Density grid rows (x bins).
    pub density_ny: u32,
    /// Index of the grid's x range (lo, hi) in the descriptor.
    pub density_desc: u32,
    /// Index of this chunk's first lane in the run's lane words.
    pub lane_word0: u32,
    /// How samples are counted: [`DENSITY_STORE`](super::layout::DENSITY_STORE),
    /// [`DENSITY_STREAM`](super::layout::DENSITY_STREAM) or
    /// [`DENSITY_FAILED`](super::layout::DENSITY_FAILED).
    pub density_mode: u32,
    /// Index of the forcing table in the descriptor ((cos, sin) of pi i / N,
    /// i = 0 ..= 2 N, interleaved), or [`AXIS_NONE`](super::layout::AXIS_NONE)
    /// when the variant computes the forcing ([`PipelineKey::forcing_table`]).
    pub forcing_table: u32,
    /// Index of the per-lane tangent starts (dx, dy pairs, one per lane of
    /// the sweep, laid out like `starts`) of a Floquet pass in the
    /// descriptor, or [`AXIS_NONE`](super::layout::AXIS_NONE): every
    /// tangent starts at `integrate::TANGENT_START`.
    pub tangents: u32,
    /// Padding to a multiple of 16 bytes.
    pub pad: u32,
}

/// Size of [`Uniforms`] as WGSL lays it out (checked by a naga test).
pub const UNIFORMS_SIZE: usize = 96;
const _: () = assert!(std::mem::size_of::<Uniforms>() == UNIFORMS_SIZE);

/// One compiled variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// Real = f32 or f64.
    pub precision: Precision,
    /// Event-driven kernel (true) or the smooth benchmark kernel.
    pub events: bool,
    /// Lanes carry a tangent vector (largest Lyapunov exponent).
    pub lyapunov: bool,
    /// The device has subgroup operations (Features::SUBGROUP): the
    /// kernel's fast loop then runs while no lane of the subgroup is inside
    /// an event search, and the event loop only while one is.
    pub subgroups: bool,
    /// Test hook (0: off): every pass of `advance` ends without its clean
    /// exit once its subgroup made this many loop passes, as a driver's
    /// loop limit would (`SDSWEEP_TEST_CUT_AT`).
    pub test_cut_at: u32,
    /// The kernel reads each step's forcing vector from the host's table in
    /// the descriptor (true: cheaper on GPUs) or computes it by an exact
    /// octant reduction (false: on CPU adapters a storage load indexed per
    /// lane is a loop over the SIMD lanes); see [`forcing_table_for`].
    pub forcing_table: bool,
    /// A streamed density run's variant: `write_sample` counts each sample
    /// into the grid instead of storing it (`DENSITY_STREAM`). Other runs'
    /// kernels do not carry the binning code in their step loop (on a CPU
    /// adapter it costs f64 lanes about a tenth of their rate).
    pub stream_density: bool,
}

/// The forcing path an adapter of type `device` gets by default: the table
/// ([`PipelineKey::forcing_table`]) on discrete, integrated and virtual
/// GPUs; the computed octant reduction on CPU adapters and on those of
/// unknown type (`Other`), which `bench::auto_gpu_lanes` treats as
/// software too.
pub fn forcing_table_for(device: wgpu::DeviceType) -> bool {
    use wgpu::DeviceType as T;
    match device {
        T::DiscreteGpu | T::IntegratedGpu | T::VirtualGpu => true,
        T::Cpu | T::Other => false,
    }
}

/// The header that defines `Real` and the variant's constants.
pub fn shader_header(key: PipelineKey) -> String {
    let (real, eps, min_pos, max) = match key.precision {
        Precision::F32 => ("f32", "0x1p-23", "0x1p-126", "0x1.fffffep+127"),
        Precision::F64 => ("f64", "0x1p-52", "0x1p-1022", "0x1.fffffffffffffp+1023"),
    };
    let PipelineKey {
        events,
        lyapunov,
        subgroups,
        test_cut_at,
        forcing_table,
        stream_density,
        ..
    } = key;
    // any_lane: whether the condition holds on any active lane of the
    // subgroup; without subgroups, on this lane (the loops then wait for
    // every lane of a SIMD group instead of leaving together).
    // (naga takes subgroup built-ins without `enable subgroups;`, which it
    // rejects as not yet implemented.)
    let is_f64 = key.precision == Precision::F64;
    let any_lane = if subgroups { "subgroupAny(b)" } else { "b" };
    // lanes_max / lanes_first: the largest value over the subgroup's active
    // lanes and whether this is its first active lane (so that one lane per
    // subgroup meets a shared atomic); without subgroups, this lane alone.
    let (lanes_max, lanes_first) = if subgroups {
        ("subgroupMax(v)", "subgroupBroadcastFirst(id) == id")
    } else {
        ("v", "true")
    };
    format!(
        "alias Real = {real};\n\
         const REAL_EPS: Real = {eps};\n\
         const REAL_MIN_POSITIVE: Real = {min_pos};\n\
         const REAL_MAX: Real = {max};\n\
         const WORKGROUP_SIZE: u32 = {WORKGROUP_SIZE}u;\n\
         const EVENTS: bool = {events};\n\
         const LYAPUNOV: bool = {lyapunov};\n\
         const REAL_IS_F64: bool = {is_f64};\n\
         const TEST_CUT_AT: u32 = {test_cut_at}u;\n\
         const FORCING_TABLE: bool = {forcing_table};\n\
         const STREAM_DENSITY: bool = {stream_density};\n\
         fn any_lane(b: bool) -> bool {{ return {any_lane}; }}\n\
         fn lanes_max(v: u32) -> u32 {{ return {lanes_max}; }}\n\
         fn lanes_first(id: u32) -> bool {{ return {lanes_first}; }}\n\
         {layout}",
        layout = super::layout::wgsl_constants(),
    )
}

/// The full WGSL of one variant: header + kernel.
pub fn shader_source(key: PipelineKey) -> String {
    format!("{}{}", shader_header(key), LANE_WGSL)
}

/// The kernel's pipelines and their shared bind group layout, and the
/// classify pipeline of the same variant, compiled on first use (a run
/// without device summaries never builds it).
pub(crate) struct Pipelines {
    pub(crate) layout: wgpu::BindGroupLayout,
    pub(crate) init: wgpu::ComputePipeline,
    pub(crate) advance: wgpu::ComputePipeline,
    pub(crate) bin: wgpu::ComputePipeline,
    pub(crate) key: PipelineKey,
    pub(crate) classify: OnceLock<Result<Arc<ClassifyPipeline>, GpuError>>,
}

/// What [`compute_pipelines`] compiles: one WGSL module, its bind group
/// layout and the entry points that share it. Both kernels lay out their
/// bindings the same way: the uniform block at binding 0, then the
/// read-only storage buffers, then the read-write ones.
pub(super) struct KernelDesc<'a, const N: usize> {
    /// Label of the shader module ("sdsweep lane kernel").
    pub(super) module_label: &'static str,
    /// Label of the bind group layout and of the pipeline layout.
    pub(super) layout_label: &'static str,
    /// The WGSL, header included.
    pub(super) source: String,
    /// Smallest uniform buffer binding 0 takes (`None`: not checked).
    pub(super) uniform_size: Option<wgpu::BufferSize>,
    /// Read-only storage buffers, at bindings 1 to `read_only`.
    pub(super) read_only: u32,
    /// Read-write storage buffers, at the bindings after the read-only ones.
    pub(super) read_write: u32,
    /// The entry points, one pipeline each, in this order.
    pub(super) entry_points: [&'a str; N],
}

/// A storage buffer binding visible to compute shaders.
fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Compiles `desc`'s module and one compute pipeline per entry point over
/// one bind group layout, inside a validation error scope: a shader or
/// pipeline the device rejects is [`GpuError::Pipeline`] naming `variant`
/// (no override constants: the variant's constants are in the header).
pub(super) fn compute_pipelines<const N: usize>(
    device: &wgpu::Device,
    desc: KernelDesc<'_, N>,
    variant: impl FnOnce() -> String,
) -> Result<(wgpu::BindGroupLayout, [wgpu::ComputePipeline; N]), GpuError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(desc.module_label),
        source: wgpu::ShaderSource::Wgsl(desc.source.into()),
    });
    let uniforms = wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: desc.uniform_size,
        },
        count: None,
    };
    let first_write = 1 + desc.read_only;
    let entries: Vec<_> = std::iter::once(uniforms)
        .chain((1..first_write).map(|b| storage_entry(b, true)))
        .chain((first_write..first_write + desc.read_write).map(|b| storage_entry(b, false)))
        .collect();
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(desc.layout_label),
        entries: &entries,
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(desc.layout_label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipelines = desc.entry_points.map(|entry| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        })
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Pipeline {
            variant: variant(),
            reason: e.to_string(),
        });
    }
    Ok((layout, pipelines))
}

impl Pipelines {
    pub(crate) fn new(device: &wgpu::Device, key: PipelineKey) -> Result<Self, GpuError> {
        let desc = KernelDesc {
            module_label: "sdsweep lane kernel",
            layout_label: "sdsweep lanes",
            source: kernel_source(key),
            uniform_size: wgpu::BufferSize::new(UNIFORMS_SIZE as u64),
            // descriptor, parameter bins (read); state reals and words,
            // samples, density grid, progress (written).
            read_only: 2,
            read_write: 5,
            entry_points: [ENTRY_INIT, ENTRY_ADVANCE, ENTRY_BIN],
        };
        let (layout, [init, advance, bin]) = compute_pipelines(device, desc, || {
            let variant = format!(
                "{}, events {}{}{}{}",
                key.precision.name(),
                if key.events { "on" } else { "off" },
                if key.lyapunov { ", lyapunov" } else { "" },
                if key.subgroups { ", subgroups" } else { "" },
                if key.forcing_table {
                    ", forcing table"
                } else {
                    ""
                },
            ) + if key.stream_density {
                ", streamed density"
            } else {
                ""
            };
            if key.test_cut_at > 0 {
                format!("{variant}, cut at {}", key.test_cut_at)
            } else {
                variant
            }
        })?;
        Ok(Pipelines {
            layout,
            init,
            advance,
            bin,
            key,
            classify: OnceLock::new(),
        })
    }
}

/// The WGSL a pipeline compiles: [`shader_source`], or, for kernel work,
/// the header plus the file named by `SDSWEEP_KERNEL_FILE` (read at
/// pipeline creation, so a kernel edit needs no rebuild). The file must not
/// declare the layout constants the header declares
/// ([`super::layout::wgsl_constants`]): a kernel from before they moved
/// there needs its own declarations of them deleted.
/// The override is loud: results then come from another kernel than the
/// one built in, and a manifest would not say so otherwise.
fn kernel_source(key: PipelineKey) -> String {
    let Some(path) = std::env::var_os("SDSWEEP_KERNEL_FILE") else {
        return shader_source(key);
    };
    match std::fs::read_to_string(&path) {
        Ok(body) => {
            eprintln!(
                "sdsweep: SDSWEEP_KERNEL_FILE={}: compiling this kernel instead of the built-in one",
                path.to_string_lossy()
            );
            format!("{}{}", shader_header(key), body)
        }
        Err(e) => {
            eprintln!(
                "sdsweep: SDSWEEP_KERNEL_FILE={} unreadable ({e}); using the built-in kernel",
                path.to_string_lossy()
            );
            shader_source(key)
        }
    }
}
