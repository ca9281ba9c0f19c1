//! Engine selection: a backend, a precision and an adapter filter to one
//! chosen [`LaneEngine`] with the precision its lanes run in. The command
//! line, the example, the benches and the tests choose engines here; what
//! is said on stderr about the choice is the caller's.

use crate::classify::PeriodTolerance;
use crate::gpu::{GpuContext, GpuEngine, GpuError};
use crate::sweep::multi::MultiEngine;
use crate::sweep::{CpuEngine, LaneEngine, Precision};
use std::sync::Arc;

/// Where lanes run (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// A GPU adapter if one is found, else the native CPU path.
    Auto,
    /// A GPU adapter (the software adapter counts); fail if none.
    Gpu,
    /// The native CPU path (the reference integrator on every core).
    Cpu,
}

/// Float width asked of the lanes (`--precision`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PrecisionChoice {
    /// By adapter type ([`auto_precision`]): f32 on discrete, integrated
    /// and virtual GPUs (where f64 runs at 1/2 to 1/64 of the f32 rate and
    /// doubles the registers), f64 on CPU adapters with SHADER_F64 and on
    /// the native CPU path.
    Auto,
    /// f32 lanes.
    F32,
    /// f64 lanes (needs SHADER_F64 on a GPU).
    F64,
}

/// The engine a sweep runs on, as chosen.
pub struct Selected {
    /// The engine.
    pub engine: Box<dyn LaneEngine + Send + Sync>,
    /// Lane precision.
    pub precision: Precision,
    /// `gpu` or `cpu`.
    pub backend: &'static str,
    /// Why the lanes run in `precision` (`asked`, or the auto rule that
    /// chose it), for stderr and the manifest.
    pub precision_reason: &'static str,
}

impl Selected {
    /// Where the lanes run and in what, once: `llvmpipe (LLVM 15.0.6, 256
    /// bits) [vulkan], a software (CPU) adapter; precision auto: f64 on a
    /// CPU adapter` (the CLI's `running on` line, the figures' index).
    pub fn describe(&self) -> String {
        let precision = if self.precision_reason.starts_with("auto: ") {
            format!("precision {}", self.precision_reason)
        } else {
            format!(
                "precision {} ({})",
                self.precision.name(),
                self.precision_reason
            )
        };
        format!("{}; {precision}", self.engine.describe())
    }

    /// The period tolerance that suits the lanes' precision.
    pub fn tolerance(&self, p_max: u32) -> PeriodTolerance {
        PeriodTolerance {
            p_max,
            ..PeriodTolerance::for_precision(self.precision == Precision::F32)
        }
    }
}

/// A choice that cannot be met, sorted as the command line sorts exit
/// codes; the messages name the flags.
#[derive(Debug, thiserror::Error)]
pub enum SelectError {
    /// The request itself is not allowed (f64 on an adapter without it,
    /// `--adapter all` on the CPU).
    #[error("{0}")]
    Input(String),
    /// No engine of the kind asked for could be made.
    #[error("{0}")]
    Runtime(String),
    /// The GPU asked for (`asked`: the flags, as the user wrote them) could
    /// not be opened.
    #[error("{asked}: {source}")]
    NoGpu {
        /// The flags that asked for it (`--backend gpu --adapter NAME`).
        asked: String,
        /// Why the adapter could not be opened.
        source: GpuError,
    },
}

impl SelectError {
    /// Whether the request itself is not allowed (bad input, not a failure).
    pub fn is_input(&self) -> bool {
        matches!(self, SelectError::Input(_))
    }
}

/// A choice made: the engine, and the GPU error that made `Backend::Auto`
/// fall back to the CPU, if it did.
pub struct Selection {
    /// The engine chosen.
    pub selected: Selected,
    /// Why `Backend::Auto` runs on the CPU, if it does for want of a GPU.
    pub fell_back: Option<GpuError>,
    /// What the caller should tell the user about the choice (`--adapter
    /// all` running f32 because one adapter lacks f64), a sentence each.
    pub notes: Vec<String>,
}

/// `--precision auto` on an adapter of type `device`: f32 on discrete, integrated and
/// virtual GPUs, whose f64 units run at a fraction of the f32 rate (1/64 on
/// consumer NVIDIA cards; on data-centre parts f64 sqrt and division are
/// multi-instruction and double the registers per lane); f64 on CPU
/// adapters (software Vulkan runs f64 at about 2/3 of the f32 rate) and
/// on adapters of unknown type, where the adapter has SHADER_F64. With the
/// reason, for stderr and the manifest.
pub fn auto_precision(device: wgpu::DeviceType, supports_f64: bool) -> (Precision, &'static str) {
    use wgpu::DeviceType as T;
    match device {
        T::DiscreteGpu => (Precision::F32, "auto: f32 on a discrete GPU"),
        T::IntegratedGpu => (Precision::F32, "auto: f32 on an integrated GPU"),
        T::VirtualGpu => (Precision::F32, "auto: f32 on a virtual GPU"),
        T::Cpu | T::Other if supports_f64 => (Precision::F64, "auto: f64 on a CPU adapter"),
        T::Cpu | T::Other => (Precision::F32, "auto: f32, the adapter has no SHADER_F64"),
    }
}

/// A GPU engine on the adapter `filter` picks (a backend such as `vulkan`
/// or `gl`, a unique adapter name or part of one, case-insensitive:
/// [`crate::gpu::pick_adapter`]), or the default adapter.
pub fn gpu_engine(filter: Option<&str>) -> Result<GpuEngine, GpuError> {
    let ctx = GpuContext::new(filter)?;
    Ok(GpuEngine::new(Arc::new(ctx)))
}

/// The engine `backend` asks for, the precision its lanes run in, and on
/// `adapter` (a name filter; `all` splits lanes across every adapter).
pub fn select(
    backend: Backend,
    precision: PrecisionChoice,
    adapter: Option<&str>,
) -> Result<Selection, SelectError> {
    if adapter.is_some_and(|a| a.eq_ignore_ascii_case("all")) {
        return all_adapters(backend, precision).map(|(selected, notes)| Selection {
            selected,
            fell_back: None,
            notes,
        });
    }
    let mut fell_back = None;
    if backend != Backend::Cpu {
        match gpu_engine(adapter) {
            Ok(gpu) => {
                let ctx = gpu.context();
                let (precision, precision_reason) = match precision {
                    PrecisionChoice::F32 => (Precision::F32, "asked"),
                    PrecisionChoice::F64 if !ctx.supports_f64() => {
                        return Err(SelectError::Input(format!(
                            "--precision f64: adapter {} has no SHADER_F64; allowed: f32 or auto here",
                            ctx.describe()
                        )));
                    }
                    PrecisionChoice::F64 => (Precision::F64, "asked"),
                    PrecisionChoice::Auto => {
                        auto_precision(ctx.adapter_info().device_type, ctx.supports_f64())
                    }
                };
                return Ok(Selection {
                    selected: Selected {
                        engine: Box::new(gpu),
                        precision,
                        backend: "gpu",
                        precision_reason,
                    },
                    fell_back: None,
                    notes: Vec::new(),
                });
            }
            Err(source) if backend == Backend::Gpu || adapter.is_some() => {
                // Name what the user asked for: the adapter, or the backend.
                let asked = match (adapter, backend) {
                    (Some(name), Backend::Gpu) => format!("--backend gpu --adapter {name}"),
                    (Some(name), _) => format!("--adapter {name}"),
                    (None, _) => "--backend gpu".to_string(),
                };
                return Err(SelectError::NoGpu { asked, source });
            }
            Err(err) => fell_back = Some(err),
        }
    }
    // The CPU has f64 everywhere: auto means the reference itself.
    let (precision, precision_reason) = match precision {
        PrecisionChoice::F32 => (Precision::F32, "asked"),
        PrecisionChoice::F64 => (Precision::F64, "asked"),
        PrecisionChoice::Auto => (Precision::F64, "auto: f64 on the native CPU path"),
    };
    Ok(Selection {
        selected: Selected {
            engine: Box::new(CpuEngine),
            precision,
            backend: "cpu",
            precision_reason,
        },
        fell_back,
        notes: Vec::new(),
    })
}

/// `--adapter all`: every GPU adapter of the machine, lanes split across
/// them. f64 only if every adapter has it; where auto runs f32 although an
/// adapter would run f64 alone, a note says so.
fn all_adapters(
    backend: Backend,
    precision: PrecisionChoice,
) -> Result<(Selected, Vec<String>), SelectError> {
    if backend == Backend::Cpu {
        return Err(SelectError::Input(
            "--adapter all with --backend cpu; allowed: --backend gpu or auto".into(),
        ));
    }
    let contexts = GpuContext::all();
    if contexts.is_empty() {
        return Err(SelectError::Runtime(
            "--adapter all: no GPU adapter found".into(),
        ));
    }
    let all_f64 = contexts.iter().all(|c| c.supports_f64());
    // Auto: f64 only where every adapter's own rule says f64.
    let autos: Vec<_> = contexts
        .iter()
        .map(|c| auto_precision(c.adapter_info().device_type, c.supports_f64()))
        .collect();
    let (precision, precision_reason) = match precision {
        PrecisionChoice::F64 if !all_f64 => {
            return Err(SelectError::Input(
                "--precision f64 with --adapter all: not every adapter has SHADER_F64; allowed: f32 or auto".into(),
            ));
        }
        PrecisionChoice::F64 => (Precision::F64, "asked"),
        PrecisionChoice::F32 => (Precision::F32, "asked"),
        PrecisionChoice::Auto => autos
            .iter()
            .copied()
            .find(|(p, _)| *p == Precision::F32)
            .unwrap_or(autos[0]),
    };
    let mut notes = Vec::new();
    if precision == Precision::F32 && autos.iter().any(|(p, _)| *p == Precision::F64) {
        notes.push(all_f32_note(&contexts, &autos));
    }
    let engines: Vec<(Box<dyn LaneEngine + Send + Sync>, f64)> = contexts
        .into_iter()
        .map(|ctx| {
            let engine: Box<dyn LaneEngine + Send + Sync> = Box::new(GpuEngine::new(Arc::new(ctx)));
            (engine, 1.0)
        })
        .collect();
    Ok((
        Selected {
            engine: Box::new(MultiEngine::new(engines)),
            precision,
            backend: "gpu",
            precision_reason,
        },
        notes,
    ))
}

/// Why `--adapter all` runs every adapter in f32 although some would run
/// f64 alone: the adapters that want f64, and those that will not.
fn all_f32_note(contexts: &[GpuContext], autos: &[(Precision, &'static str)]) -> String {
    let names = |want: Precision| -> Vec<String> {
        contexts
            .iter()
            .zip(autos)
            .filter(|(_, (p, _))| *p == want)
            .map(|(c, (_, why))| format!("{} ({why})", c.adapter_name()))
            .collect()
    };
    format!(
        "--adapter all runs every adapter in f32, since one precision serves all: {} would run f64 alone, but not {}; --adapter NAME runs f64 on one adapter",
        names(Precision::F64).join(", "),
        names(Precision::F32).join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::EngineError;
    use std::error::Error;

    #[test]
    fn a_gpu_error_stays_whole_as_the_engine_errors_source() {
        let e: EngineError = GpuError::NoAdapter(" matching \"xyz\"".into()).into();
        assert_eq!(e.to_string(), "GPU: no GPU adapter found matching \"xyz\"");
        let source = e.source().expect("a source");
        assert!(matches!(
            source.downcast_ref::<GpuError>(),
            Some(GpuError::NoAdapter(_))
        ));
        let s = SelectError::NoGpu {
            asked: "--adapter xyz".into(),
            source: GpuError::NoAdapter(String::new()),
        };
        assert_eq!(s.to_string(), "--adapter xyz: no GPU adapter found");
        assert!(s.source().unwrap().downcast_ref::<GpuError>().is_some());
        assert!(!s.is_input());
    }

    #[test]
    fn auto_precision_is_f32_on_gpus_and_f64_on_cpu_adapters() {
        use wgpu::DeviceType as T;
        for (t, f64_ok, want) in [
            (T::DiscreteGpu, true, Precision::F32),
            (T::DiscreteGpu, false, Precision::F32),
            (T::IntegratedGpu, true, Precision::F32),
            (T::VirtualGpu, true, Precision::F32),
            (T::Cpu, true, Precision::F64),
            (T::Cpu, false, Precision::F32),
            (T::Other, true, Precision::F64),
            (T::Other, false, Precision::F32),
        ] {
            let (got, why) = auto_precision(t, f64_ok);
            assert_eq!(got, want, "{t:?} with SHADER_F64 {f64_ok}: {why}");
            assert!(
                why.starts_with("auto: ") && why.contains(got.name()),
                "{why}"
            );
        }
    }
}
