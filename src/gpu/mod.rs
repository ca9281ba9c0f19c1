//! The GPU engine: the CPU reference algorithm (`crate::integrate`) run per
//! lane in WGSL (`shaders/lane.wgsl`), in f32 everywhere and in f64 where
//! the adapter has SHADER_F64.
//!
//! - [`GpuContext`]: adapter choice, device, limits, cached pipelines; built
//!   once ([`GpuContext::shared`] or [`GpuContext::new`]) and reused.
//! - [`GpuEngine`]: a [`crate::sweep::LaneEngine`] that uploads the sweep
//!   descriptor, runs lanes in chunks that fit the adapter's buffer limits,
//!   and returns the same [`crate::integrate::LaneResult`]s as the CPU.
//! - [`list_adapters`] for `sdsweep devices`; [`require_gpu`] for tests.

mod buffers;
mod context;
mod decode;
mod dispatch;
mod error;
pub mod layout;
pub mod naga_check;
mod pipeline;
mod runner;

pub use context::{AdapterRow, GpuContext, list_adapters, require_gpu};
pub use error::GpuError;
pub use pipeline::{
    ENTRY_ADVANCE, ENTRY_BIN, ENTRY_INIT, LANE_WGSL, PipelineKey, STATE_REALS, STATE_WORDS,
    UNIFORMS_SIZE, Uniforms, WORKGROUP_SIZE, shader_header, shader_source,
};
pub use runner::{GpuEngine, RunOptions};
