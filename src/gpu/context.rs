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
    /// The adapter's unique name: the driver's name and the backend
    /// (`llvmpipe (LLVM 15.0.6, 256 bits) [vulkan]`), what `--adapter`
    /// matches ([`unique_names`]).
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

/// Points `XDG_RUNTIME_DIR` at a private directory (mode 700) when it is
/// unset or not a directory, before the first wgpu instance: Mesa's
/// software Vulkan otherwise prints "error: XDG_RUNTIME_DIR is invalid or
/// not set" on stderr, which reads like a failure of ours. Once per
/// process; every path to an adapter (the CLI, the examples, the Python
/// package) comes through [`instance`].
pub fn ensure_runtime_dir() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let valid = std::env::var_os("XDG_RUNTIME_DIR")
            .filter(|d| !d.is_empty())
            .is_some_and(|d| std::path::Path::new(&d).is_dir());
        if valid {
            return;
        }
        // One directory per user, reused by every process of theirs.
        let dir = std::env::temp_dir().join(format!("sdsweep-xdg-{}", user_id()));
        if private_dir(&dir).is_ok() {
            // SAFETY: called once, before any wgpu instance (whose driver
            // threads read the environment) exists; the process's other
            // threads do not write the environment.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    });
}

/// This process's user id where the OS tells it (the owner of
/// `/proc/self`), else the user's name.
fn user_id() -> String {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let Ok(m) = std::fs::metadata("/proc/self") {
            return m.uid().to_string();
        }
    }
    std::env::var("USER").unwrap_or_else(|_| "user".into())
}

/// Creates `dir` (or takes it, where it is a directory of ours) readable
/// by its owner only (mode 700 on Unix).
fn private_dir(dir: &std::path::Path) -> std::io::Result<()> {
    let mut b = std::fs::DirBuilder::new();
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut b, 0o700);
    match b.create(dir) {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => return Err(e),
        _ => {}
    }
    // A directory someone else made first is not ours to use (root could
    // set its mode, so its owner is checked), nor is a link.
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let meta = std::fs::symlink_metadata(dir)?;
        if !meta.is_dir() {
            return Err(std::io::Error::other("not a directory"));
        }
        let me = std::fs::metadata("/proc/self")?.uid();
        if meta.uid() != me {
            return Err(std::io::Error::other("owned by another user"));
        }
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))?;
    }
    Ok(())
}

fn instance() -> wgpu::Instance {
    ensure_runtime_dir();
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

/// How a device type reads in a sentence: "a discrete GPU", "a software
/// (CPU) adapter" (a CPU rasteriser such as lavapipe is no GPU).
pub fn device_type_words(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "a discrete GPU",
        wgpu::DeviceType::IntegratedGpu => "an integrated GPU",
        wgpu::DeviceType::VirtualGpu => "a virtual GPU",
        wgpu::DeviceType::Cpu => "a software (CPU) adapter",
        wgpu::DeviceType::Other => "an adapter of unknown type",
    }
}

/// Every adapter of every backend, best first (the order [`GpuContext::new`]
/// picks from), each with its unique name.
fn ranked_adapters() -> Vec<(wgpu::Adapter, String)> {
    let inst = instance();
    let mut adapters: Vec<wgpu::Adapter> =
        pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
            .into_iter()
            .filter(|a| a.get_info().backend != wgpu::Backend::Noop)
            .collect();
    adapters.sort_by_key(rank);
    let named: Vec<(String, String)> = adapters
        .iter()
        .map(|a| {
            let info = a.get_info();
            (info.name, info.backend.to_str().to_string())
        })
        .collect();
    adapters.into_iter().zip(unique_names(&named)).collect()
}

/// Unique adapter names from `(driver name, backend)` pairs, in order:
/// `name [backend]`, and `name [backend] #k` for the k-th of identical
/// ones (two equal cards). Lavapipe (Vulkan) and Mesa's GL llvmpipe share
/// a driver name; with the backend they differ.
pub fn unique_names(adapters: &[(String, String)]) -> Vec<String> {
    let base: Vec<String> = adapters
        .iter()
        .map(|(name, backend)| format!("{name} [{backend}]"))
        .collect();
    base.iter()
        .enumerate()
        .map(|(i, b)| {
            let same = base.iter().filter(|x| *x == b).count();
            let k = base[..i].iter().filter(|x| *x == b).count();
            if same > 1 {
                format!("{b} #{}", k + 1)
            } else {
                b.clone()
            }
        })
        .collect()
}

/// The position in `names` (unique names, best first) of the adapter
/// `filter` picks, case-insensitive: a backend's name (`vulkan`, `gl`,
/// `metal`, `dx12`) picks that backend's best adapter; else an exact
/// unique name; else the first name containing `filter`.
pub fn pick_adapter(names: &[String], backends: &[String], filter: &str) -> Option<usize> {
    let needle = filter.trim().to_lowercase();
    backends
        .iter()
        .position(|b| b.to_lowercase() == needle)
        .or_else(|| names.iter().position(|n| n.to_lowercase() == needle))
        .or_else(|| {
            names
                .iter()
                .position(|n| n.to_lowercase().contains(&needle))
        })
}

/// Every adapter of every backend, best first (the order [`GpuContext::new`]
/// picks from).
pub fn list_adapters() -> Vec<AdapterRow> {
    ranked_adapters()
        .into_iter()
        .map(|(a, name)| {
            let info = a.get_info();
            AdapterRow {
                name,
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
    /// The unique name ([`unique_names`]).
    name: String,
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
            .field("adapter", &self.name)
            .field("backend", &self.info.backend)
            .field("f64", &self.f64)
            .finish()
    }
}

impl GpuContext {
    /// Opens the best adapter, or the one `adapter_filter` picks
    /// ([`pick_adapter`]: a backend's name such as `vulkan` or `gl`, a
    /// unique name, or part of one; case-insensitive). Requests SHADER_F64
    /// when the adapter has it, and the adapter's own limits (storage
    /// binding size, buffer size, workgroups per dimension), which the
    /// runner obeys.
    pub fn new(adapter_filter: Option<&str>) -> Result<GpuContext, GpuError> {
        let mut adapters = ranked_adapters();
        let at = match adapter_filter {
            Some(filter) => {
                let names: Vec<String> = adapters.iter().map(|(_, n)| n.clone()).collect();
                let backends: Vec<String> = adapters
                    .iter()
                    .map(|(a, _)| a.get_info().backend.to_str().to_string())
                    .collect();
                pick_adapter(&names, &backends, filter).ok_or_else(|| {
                    GpuError::NoAdapter(format!(
                        " named or of backend {filter:?}; available: [{}]",
                        names.join(", ")
                    ))
                })?
            }
            None if adapters.is_empty() => return Err(GpuError::NoAdapter(String::new())),
            None => 0,
        };
        let (adapter, name) = adapters.swap_remove(at);
        GpuContext::open(adapter, name)
    }

    /// One context per adapter found (best first, as [`list_adapters`]
    /// orders them), told apart by enumeration and by their unique names.
    /// Adapters whose device request fails are skipped; the result may be
    /// empty.
    pub fn all() -> Vec<GpuContext> {
        ranked_adapters()
            .into_iter()
            .filter_map(|(a, name)| GpuContext::open(a, name).ok())
            .collect()
    }

    /// Device and queue on `adapter`, with SHADER_F64 where it has it and
    /// its own limits.
    fn open(adapter: wgpu::Adapter, name: String) -> Result<GpuContext, GpuError> {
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
            adapter: name.clone(),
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
            name,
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

    /// The adapter's unique name (`llvmpipe (LLVM 15.0.6, 256 bits)
    /// [vulkan]`, [`unique_names`]).
    pub fn adapter_name(&self) -> &str {
        &self.name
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

    /// The adapter and its type in words: `llvmpipe (LLVM 15.0.6, 256
    /// bits) [vulkan], a software (CPU) adapter`. The precision lanes run
    /// in is the engine choice's to say, once.
    pub fn describe(&self) -> String {
        format!(
            "{}, {}",
            self.name,
            device_type_words(self.info.device_type)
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
