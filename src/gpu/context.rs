//! The long-lived GPU context: adapter choice, device, queue, limits, and the
//! pipeline cache (wgpu's `repeated_compute` pattern). Built once, reused.

use super::error::GpuError;
use super::pipeline::{PipelineKey, Pipelines};
use crate::sweep::EngineStats;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// One adapter, as `sdsweep devices` lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterRow {
    /// The adapter's name (`llvmpipe (LLVM 15.0.6, 256 bits)`).
    pub name: String,
    /// The backend (`vulkan`, `gl`, `metal`, `dx12`).
    pub backend: String,
    /// `discrete_gpu`, `integrated_gpu`, `virtual_gpu`, `cpu` or `other`.
    pub device_type: String,
    /// Whether the adapter has SHADER_F64 (f64 lanes).
    pub f64: bool,
}

/// Whether the environment demands a GPU (`SDSWEEP_REQUIRE_GPU=1`): tests
/// that would skip for want of an adapter fail instead.
pub fn require_gpu() -> bool {
    std::env::var("SDSWEEP_REQUIRE_GPU").is_ok_and(|v| v.trim() == "1")
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::all(),
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    })
}

fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete_gpu",
        wgpu::DeviceType::IntegratedGpu => "integrated_gpu",
        wgpu::DeviceType::VirtualGpu => "virtual_gpu",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

/// Preference order: discrete, integrated, other (virtual), software; then
/// f64 support; then a native backend before GL.
fn rank(a: &wgpu::Adapter) -> (u8, u8, u8) {
    let info = a.get_info();
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other => 2,
        wgpu::DeviceType::Cpu => 3,
    };
    let f64 = u8::from(!a.features().contains(wgpu::Features::SHADER_F64));
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        wgpu::Backend::Gl => 1,
        _ => 2,
    };
    (kind, f64, backend)
}

fn all_adapters() -> Vec<wgpu::Adapter> {
    let inst = instance();
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .filter(|a| a.get_info().backend != wgpu::Backend::Noop)
        .collect()
}

/// Every adapter of every backend, best first (the order [`GpuContext::new`]
/// picks from).
pub fn list_adapters() -> Vec<AdapterRow> {
    let mut adapters = all_adapters();
    adapters.sort_by_key(rank);
    adapters
        .iter()
        .map(|a| {
            let info = a.get_info();
            AdapterRow {
                name: info.name.clone(),
                backend: info.backend.to_str().to_string(),
                device_type: device_type_name(info.device_type).to_string(),
                f64: a.features().contains(wgpu::Features::SHADER_F64),
            }
        })
        .collect()
}

/// Adapter, device and queue, the adapter's limits, and compiled pipelines
/// (per precision and event variant). Functions take `&GpuContext`; tests
/// inject theirs.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    f64: bool,
    subgroups: bool,
    pipelines: Mutex<HashMap<PipelineKey, Arc<Pipelines>>>,
    errors: Arc<Mutex<Vec<String>>>,
    stats: Mutex<EngineStats>,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.info.name)
            .field("backend", &self.info.backend)
            .field("f64", &self.f64)
            .finish()
    }
}

impl GpuContext {
    /// Opens the best adapter, or the first whose name contains
    /// `adapter_filter` (case-insensitive). Requests SHADER_F64 when the
    /// adapter has it, and the adapter's own limits (storage binding size,
    /// buffer size, workgroups per dimension), which the runner obeys.
    pub fn new(adapter_filter: Option<&str>) -> Result<GpuContext, GpuError> {
        let mut adapters = all_adapters();
        adapters.sort_by_key(rank);
        let adapter = match adapter_filter {
            Some(filter) => {
                let needle = filter.to_lowercase();
                let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&needle))
                    .ok_or_else(|| {
                        GpuError::NoAdapter(format!(
                            " whose name contains {filter:?}; available: [{}]",
                            names.join(", ")
                        ))
                    })?
            }
            None => adapters
                .into_iter()
                .next()
                .ok_or_else(|| GpuError::NoAdapter(String::new()))?,
        };
        GpuContext::open(adapter)
    }

    /// One context per adapter found (best first, as [`list_adapters`]
    /// orders them), told apart by enumeration, not by name: lavapipe
    /// (Vulkan) and Mesa's GL llvmpipe share a name. Adapters whose device
    /// request fails are skipped; the result may be empty.
    pub fn all() -> Vec<GpuContext> {
        let mut adapters = all_adapters();
        adapters.sort_by_key(rank);
        adapters
            .into_iter()
            .filter_map(|a| GpuContext::open(a).ok())
            .collect()
    }

    /// Device and queue on `adapter`, with SHADER_F64 where it has it and
    /// its own limits.
    fn open(adapter: wgpu::Adapter) -> Result<GpuContext, GpuError> {
        let info = adapter.get_info();
        let f64 = adapter.features().contains(wgpu::Features::SHADER_F64);
        let subgroups = adapter.features().contains(wgpu::Features::SUBGROUP);
        let mut required_features = wgpu::Features::empty();
        required_features.set(wgpu::Features::SHADER_F64, f64);
        required_features.set(wgpu::Features::SUBGROUP, subgroups);
        // The adapter's own limits: the defaults would cap storage bindings
        // at 128 MiB and buffers at 256 MiB even on large GPUs.
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sdsweep"),
            required_features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device {
            adapter: info.name.clone(),
            reason: e.to_string(),
        })?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
            f64,
            subgroups,
            pipelines: Mutex::new(HashMap::new()),
            errors,
            stats: Mutex::default(),
        })
    }

    /// One context per process, built on first use with the default adapter
    /// choice (tests and the CLI's default path share it).
    pub fn shared() -> Result<Arc<GpuContext>, GpuError> {
        static SHARED: OnceLock<Result<Arc<GpuContext>, GpuError>> = OnceLock::new();
        SHARED
            .get_or_init(|| GpuContext::new(None).map(Arc::new))
            .clone()
    }

    /// The adapter's name.
    pub fn adapter_name(&self) -> &str {
        &self.info.name
    }

    /// The adapter's full info (backend, device type, driver).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The limits the device was created with (the adapter's own).
    pub fn limits(&self) -> &wgpu::Limits {
        &self.limits
    }

    /// Whether f64 lanes can run (SHADER_F64).
    pub fn supports_f64(&self) -> bool {
        self.f64
    }

    /// Whether the device has subgroup operations (Features::SUBGROUP).
    pub fn supports_subgroups(&self) -> bool {
        self.subgroups
    }

    /// `llvmpipe (...) [vulkan, cpu, f64]` style description.
    pub fn describe(&self) -> String {
        format!(
            "{} [{}, {}{}]",
            self.info.name,
            self.info.backend.to_str(),
            device_type_name(self.info.device_type),
            if self.f64 { ", f64" } else { "" }
        )
    }

    /// The compiled pipelines of one variant, compiled on first use.
    pub(crate) fn pipelines(&self, key: PipelineKey) -> Result<Arc<Pipelines>, GpuError> {
        let mut cache = self
            .pipelines
            .lock()
            .map_err(|_| GpuError::Runtime("pipeline cache poisoned".into()))?;
        if let Some(p) = cache.get(&key) {
            return Ok(p.clone());
        }
        let p = Arc::new(Pipelines::new(&self.device, key)?);
        cache.insert(key, p.clone());
        Ok(p)
    }

    /// What every engine on this context did so far.
    pub fn stats(&self) -> EngineStats {
        self.stats.lock().map(|s| *s).unwrap_or_default()
    }

    /// Counts into [`GpuContext::stats`].
    pub(crate) fn count(&self, f: impl FnOnce(&mut EngineStats)) {
        if let Ok(mut s) = self.stats.lock() {
            f(&mut s);
        }
    }

    /// Errors the device reported outside any error scope since the last call.
    pub(crate) fn take_errors(&self) -> Vec<String> {
        self.errors
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}
