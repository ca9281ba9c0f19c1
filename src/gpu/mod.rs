//! The GPU engine: the CPU reference algorithm (`crate::integrate`) run per
//! lane in WGSL (`shaders/lane.wgsl`), in f32 everywhere and in f64 where
//! the adapter has SHADER_F64.
//!
//! - [`GpuContext`]: adapter choice, device, limits, cached pipelines; built
//!   once ([`GpuContext::shared`] or [`GpuContext::new`]) and reused.
//! - [`GpuEngine`]: a [`crate::sweep::LaneEngine`] that uploads the sweep
//!   descriptor, runs lanes in chunks that fit the adapter's buffer limits,
//!   and returns the same [`crate::integrate::LaneResult`]s as the CPU;
//!   [`GpuEngine::run_summaries`] classifies the lanes on the device
//!   (`shaders/classify.wgsl`) and reads back a 64-byte record per lane.
//! - [`list_adapters`] for `sdsweep devices`; [`require_gpu`] for tests.

mod buffers;
mod classify;
mod context;
mod decode;
mod dispatch;
mod error;
pub mod layout;
pub mod naga_check;
mod pipeline;
mod runner;

pub use classify::{
    CLASSIFY_WGSL, ENTRY_CLASSIFY, ENTRY_CLASSIFY_UNFINISHED, FLAG_BAD_TAG, FLAG_BORDERLINE,
    FLAG_CUT, FLAG_STATE_NONZERO, FLAG_UNFINISHED, MARGIN_F32, MARGIN_F64, PERIOD_MAX,
    RECORD_BYTES, SummaryLane, classify_header, classify_source, classify_uniforms_size,
    record_words, worst_passes,
};
pub use context::{
    AdapterRow, GpuContext, device_type_words, ensure_runtime_dir, list_adapters, pick_adapter,
    require_gpu, unique_names,
};
pub use error::GpuError;
pub use pipeline::{
    ENTRY_ADVANCE, ENTRY_BIN, ENTRY_INIT, LANE_WGSL, PipelineKey, STATE_REALS, STATE_WORDS,
    UNIFORMS_SIZE, Uniforms, WORKGROUP_SIZE, forcing_table_for, shader_header, shader_source,
};
pub use runner::{GpuEngine, RunOptions};
