//! The benchmark behind `sdsweep bench`: lane-steps per second of every
//! backend and precision on the Fig. 12 benchmark workload (README, "Performance"), all measured in one
//! call so ratios are fair. The binary only prints the report.

use crate::gpu::{GpuContext, GpuEngine};
use crate::integrate::Schedule;
use crate::integrate::{LaneOptions, LaneState, run_lanes_in};
use crate::model::{Param, Params};
use crate::sweep::{CpuEngine, EngineError, LaneEngine, Precision, SweepSpec};
use serde::Serialize;
use std::time::Instant;

/// What a benchmark measures: lanes per backend and the workload's
/// schedule (the `sdsweep bench` flags).
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Lanes on the GPU (f evenly in [0.3, 0.5]); `None`: the adapter's
    /// default, [`auto_gpu_lanes`].
    pub gpu_lanes: Option<usize>,
    /// Lanes on the CPU reference and the CPU engine.
    pub cpu_lanes: usize,
    /// RK4 steps per period.
    pub steps_per_period: u32,
    /// Transient periods.
    pub transient: u32,
    /// Sampled periods.
    pub samples: u32,
}

impl BenchConfig {
    /// Refuses a zero lane count or sample count and a workload the sweep
    /// validation refuses, before anything is measured.
    pub fn check(&self) -> Result<(), BenchError> {
        if self.gpu_lanes == Some(0) || self.cpu_lanes == 0 || self.samples == 0 {
            return Err(BenchError::Input(
                "--gpu-lanes, --cpu-lanes and --samples must be >= 1".into(),
            ));
        }
        workload(
            self.cpu_lanes,
            self.steps_per_period,
            self.transient,
            self.samples,
        )
        .validate()
        .map_err(BenchError::Workload)
    }
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A lane count or the workload's schedule is not allowed.
    #[error("{0}")]
    Input(String),
    /// The workload's sweep does not validate (its schedule's flags).
    #[error(transparent)]
    Workload(crate::sweep::SweepError),
    /// An engine failed while measured.
    #[error(transparent)]
    Engine(#[from] EngineError),
}

impl BenchError {
    /// Whether this is bad input (a flag), not a failure.
    pub fn is_input(&self) -> bool {
        match self {
            BenchError::Input(_) | BenchError::Workload(_) => true,
            // An engine failure while measured is a failure even when the
            // engine calls it a spec problem (the workload was checked).
            BenchError::Engine(_) => false,
        }
    }
}

/// GPU lanes the benchmark runs on a discrete, integrated or virtual GPU
/// when `--gpu-lanes` is not given: 2^20. An H100 keeps about 270,000
/// threads resident (132 SMs x 2,048), so 8,192 lanes fill 3% of it for
/// about 10 ms (issue 12's estimate; no real GPU has timed it), which launch
/// and readback latency dominate; 2^20 lanes fill it about four times over
/// with 128 times the work.
pub const GPU_AUTO_LANES: usize = 1 << 20;

/// GPU lanes the benchmark runs on a CPU adapter (lavapipe) or one of
/// unknown type when `--gpu-lanes` is not given: 8,192, seconds of work per
/// row on two cores; 2^20 lanes would take minutes per row there, and an
/// adapter of unknown type may be a software one.
pub const SOFTWARE_AUTO_LANES: usize = 8192;

/// How many lanes the GPU rows ran, and which rule chose that number.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GpuLanes {
    /// Lanes per GPU row.
    pub lanes: usize,
    /// `--gpu-lanes`, or `auto: N on a <DeviceType> adapter`.
    pub rule: String,
}

/// The benchmark's default GPU lane count on an adapter of type `device`:
/// [`GPU_AUTO_LANES`] on discrete, integrated and virtual GPUs,
/// [`SOFTWARE_AUTO_LANES`] on CPU adapters and those of unknown type
/// (`Other`). With the rule, for the report.
pub fn auto_gpu_lanes(device: wgpu::DeviceType) -> GpuLanes {
    use wgpu::DeviceType as T;
    let lanes = match device {
        T::DiscreteGpu | T::IntegratedGpu | T::VirtualGpu => GPU_AUTO_LANES,
        T::Cpu | T::Other => SOFTWARE_AUTO_LANES,
    };
    GpuLanes {
        lanes,
        rule: format!("auto: {lanes} on a {device:?} adapter"),
    }
}

/// The GPU lane count: `asked` (`--gpu-lanes`) where given, else
/// [`auto_gpu_lanes`] of `device`.
pub fn gpu_lanes(asked: Option<usize>, device: wgpu::DeviceType) -> GpuLanes {
    match asked {
        Some(lanes) => GpuLanes {
            lanes,
            rule: "--gpu-lanes".into(),
        },
        None => auto_gpu_lanes(device),
    }
}

/// The machine a benchmark ran on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Machine {
    /// The CPU model (/proc/cpuinfo "model name"), else the architecture.
    pub cpu: String,
    /// Cores this process may use (`available_parallelism`: affinity and
    /// cgroup limits included, so a Slurm task shows its share).
    pub cores: usize,
    /// The OS (/etc/os-release PRETTY_NAME), else its family (`linux`).
    pub os: String,
    /// The kernel release (/proc/sys/kernel/osrelease), where there is one.
    pub kernel: Option<String>,
}

impl Machine {
    /// The machine this process runs on.
    pub fn this() -> Machine {
        let read = |path: &str| std::fs::read_to_string(path).ok();
        Machine {
            cpu: read("/proc/cpuinfo")
                .and_then(|s| cpu_model(&s))
                .unwrap_or_else(|| std::env::consts::ARCH.to_string()),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            os: read("/etc/os-release")
                .and_then(|s| os_pretty_name(&s))
                .unwrap_or_else(|| std::env::consts::OS.to_string()),
            kernel: read("/proc/sys/kernel/osrelease")
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty()),
        }
    }

    /// `AMD EPYC 7B13, 2 cores` (the report's `machine` field).
    pub fn cpu_and_cores(&self) -> String {
        format!("{}, {} cores", self.cpu, self.cores)
    }

    /// `AMD EPYC 7B13, 2 cores; Debian GNU/Linux 12 (bookworm), kernel 6.1.0`.
    pub fn describe(&self) -> String {
        match &self.kernel {
            Some(k) => format!("{}; {}, kernel {k}", self.cpu_and_cores(), self.os),
            None => format!("{}; {}", self.cpu_and_cores(), self.os),
        }
    }
}

/// The first "model name" of a /proc/cpuinfo text.
pub fn cpu_model(cpuinfo: &str) -> Option<String> {
    cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, m)| m.trim().to_string())
        .filter(|m| !m.is_empty())
}

/// PRETTY_NAME of an /etc/os-release text, its quotes removed.
pub fn os_pretty_name(os_release: &str) -> Option<String> {
    os_release
        .lines()
        .find_map(|l| l.strip_prefix("PRETTY_NAME="))
        .map(|v| v.trim().trim_matches(|c| c == '"' || c == '\'').to_string())
        .filter(|v| !v.is_empty())
}

/// The adapter the GPU rows ran on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BenchAdapter {
    /// The adapter's unique name, as `sdsweep devices` lists it
    /// (`llvmpipe (LLVM 15.0.6, 256 bits) [vulkan]`).
    pub name: String,
    /// `discrete_gpu`, `integrated_gpu`, `virtual_gpu`, `cpu` or `other`,
    /// as `sdsweep devices` names them.
    pub device_type: &'static str,
    /// The driver's name (`llvmpipe`, `NVIDIA`), empty where not told.
    pub driver: String,
    /// The driver's version text (`Mesa 22.3.6 (LLVM 15.0.6)`).
    pub driver_info: String,
    /// The backend (`vulkan`, `metal`, `dx12`, `gl`).
    pub backend: &'static str,
    /// Whether f64 lanes ran (SHADER_F64).
    pub f64: bool,
}

impl BenchAdapter {
    /// The adapter of `ctx`.
    pub fn of(ctx: &GpuContext) -> BenchAdapter {
        let info = ctx.adapter_info();
        BenchAdapter {
            name: ctx.adapter_name().to_string(),
            device_type: device_type_name(info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            backend: info.backend.to_str(),
            f64: ctx.supports_f64(),
        }
    }

    /// `llvmpipe (...) [vulkan], cpu, driver llvmpipe Mesa 22.3.6` (the
    /// backend is in the name).
    pub fn describe(&self) -> String {
        let driver = format!("{} {}", self.driver, self.driver_info);
        let driver = driver.trim();
        format!(
            "{}, {}, driver {}",
            self.name,
            self.device_type,
            if driver.is_empty() {
                "not told"
            } else {
                driver
            }
        )
    }
}

/// `sdsweep devices`' name of a device type (the same words as
/// `gpu::AdapterRow::device_type`).
fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    use wgpu::DeviceType as T;
    match t {
        T::DiscreteGpu => "discrete_gpu",
        T::IntegratedGpu => "integrated_gpu",
        T::VirtualGpu => "virtual_gpu",
        T::Cpu => "cpu",
        T::Other => "other",
    }
}

/// User + system CPU time of this process so far, all threads included
/// (Linux: /proc/self/stat, in clock ticks of 1/100 s); `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // the fields after the command name (which may hold spaces): utime and
    // stime are the 12th and 13th
    let rest = stat.get(stat.rfind(')')? + 2..)?;
    let mut f = rest.split(' ').skip(11);
    let (utime, stime): (f64, f64) = (f.next()?.parse().ok()?, f.next()?.parse().ok()?);
    Some((utime + stime) / 100.0)
}

/// Wall and process CPU time of one measured span.
pub struct Stopwatch {
    wall: Instant,
    cpu: Option<f64>,
}

impl Stopwatch {
    /// Starts measuring now.
    pub fn start() -> Self {
        Stopwatch {
            wall: Instant::now(),
            cpu: process_cpu_seconds(),
        }
    }

    /// (wall seconds, CPU seconds) since start.
    pub fn stop(&self) -> (f64, Option<f64>) {
        let wall = self.wall.elapsed().as_secs_f64();
        // (whole clock ticks: the difference is rounded to them)
        let cpu = process_cpu_seconds().zip(self.cpu);
        (wall, cpu.map(|(b, a)| ((b - a) * 100.0).round() / 100.0))
    }
}

/// One measured configuration.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    /// What ran the lanes.
    pub backend: String,
    /// Lane float width.
    pub precision: &'static str,
    /// Whether events (switching, stick, break-away) were located.
    pub events: bool,
    /// Lanes run.
    pub lanes: usize,
    /// Why that many: `--cpu-lanes`, `--gpu-lanes` or the adapter's
    /// default (`auto: 8192 on a Cpu adapter`, [`auto_gpu_lanes`]).
    pub lanes_rule: String,
    /// Wall time in seconds.
    pub seconds: f64,
    /// CPU time of this process over the same span (all threads; a
    /// software adapter's workers included), where the OS tells it. On a
    /// CPU it shows whether other work shared the cores: uncontended,
    /// `seconds` x cores.
    pub cpu_seconds: Option<f64>,
    /// Aligned lane-steps per second (wall clock).
    pub lane_steps_per_s: f64,
    /// Rate over the single-thread CPU reference's rate.
    pub speedup_vs_cpu_1_thread: f64,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// The CPU this ran on (from /proc/cpuinfo) and its core count
    /// ([`Machine::cpu_and_cores`]; BENCHMARKS.md's machine column).
    pub machine: String,
    /// The machine in parts: CPU, cores, OS, kernel.
    pub host: Machine,
    /// The adapter of the GPU rows; `None` where none ran.
    pub adapter: Option<BenchAdapter>,
    /// Lanes per GPU row; `None` where no GPU ran.
    pub gpu_lanes: Option<usize>,
    /// Which rule chose `gpu_lanes` ([`GpuLanes::rule`]).
    pub gpu_lanes_rule: Option<String>,
    /// Steps per period, transient and sampled periods of the workload.
    pub workload: String,
    /// The measurements.
    pub rows: Vec<BenchRow>,
}

/// The benchmark workload (README, "Performance"): Fig. 12 parameters, f evenly in [0.3, 0.5].
pub fn workload(lanes: usize, steps_per_period: u32, transient: u32, samples: u32) -> SweepSpec {
    let values = (0..lanes)
        .map(|i| 0.3 + 0.2 * i as f64 / (lanes.max(2) - 1) as f64)
        .collect();
    SweepSpec::one_param(
        Params::fig12(0.0),
        (0.12, 0.01),
        Param::F,
        values,
        Schedule::new(steps_per_period, transient, samples),
    )
}

/// The CPU this runs on (from /proc/cpuinfo, else the architecture) and
/// its core count ([`Machine::cpu_and_cores`] of [`Machine::this`]).
pub fn machine() -> String {
    Machine::this().cpu_and_cores()
}

/// Measures the reference (one thread, f64 and f32), the CPU engine (f64
/// and f32) and, given an engine, the GPU (f32, and f64 where the adapter
/// has it; events on and off) on [`gpu_lanes`] lanes, in that row order.
pub fn measure(cfg: &BenchConfig, gpu: Option<&GpuEngine>) -> Result<BenchReport, BenchError> {
    let a = cfg;
    a.check()?;
    let mut rows = Vec::new();
    let cpu_spec = workload(a.cpu_lanes, a.steps_per_period, a.transient, a.samples);
    let ref_rate = cpu_rows(&cpu_spec, &mut rows)?;
    let lanes = gpu.map(|g| gpu_lanes(a.gpu_lanes, g.context().adapter_info().device_type));
    if let (Some(gpu), Some(lanes)) = (gpu, &lanes) {
        gpu_rows(a, lanes, gpu, &mut rows, ref_rate)?;
    }
    let host = Machine::this();
    Ok(BenchReport {
        machine: host.cpu_and_cores(),
        host,
        adapter: gpu.map(|g| BenchAdapter::of(g.context())),
        gpu_lanes: lanes.as_ref().map(|l| l.lanes),
        gpu_lanes_rule: lanes.map(|l| l.rule),
        workload: format!(
            "Fig. 12 parameters, f evenly in [0.3, 0.5], {} steps/period, {} transient + {} sampled periods, start (0.12, 0.01)",
            a.steps_per_period, a.transient, a.samples
        ),
        rows,
    })
}

/// The reference rows (one core, lanes one after another, in f64, the
/// rate every row is compared with, and in f32) and the CPU engine's;
/// returns the f64 reference rate.
fn cpu_rows(cpu_spec: &SweepSpec, rows: &mut Vec<BenchRow>) -> Result<f64, BenchError> {
    let lanes: Vec<_> = (0..cpu_spec.lanes())
        .map(|lane| {
            let (p, x0, y0) = cpu_spec.lane(lane);
            (p, LaneState::start(&p, x0, y0))
        })
        .collect();
    let reference_seconds = |precision: Precision| {
        let (sched, opts) = (&cpu_spec.schedule, LaneOptions::default());
        let t = Stopwatch::start();
        match precision {
            Precision::F64 => std::hint::black_box(run_lanes_in::<f64>(&lanes, sched, opts)),
            Precision::F32 => std::hint::black_box(run_lanes_in::<f32>(&lanes, sched, opts)),
        };
        t.stop()
    };
    let reference = "cpu reference (1 thread)";
    let row = |backend: String, precision| Measured {
        backend,
        precision,
        events: true,
        spec: cpu_spec,
        lanes_rule: "--cpu-lanes",
    };
    let ref_rate =
        row(reference.into(), Precision::F64).push(rows, reference_seconds(Precision::F64), None);
    row(reference.into(), Precision::F32).push(
        rows,
        reference_seconds(Precision::F32),
        Some(ref_rate),
    );
    for precision in [Precision::F64, Precision::F32] {
        let t = Stopwatch::start();
        CpuEngine.run(cpu_spec, 0..cpu_spec.lanes(), precision)?;
        row(CpuEngine.describe(), precision).push(rows, t.stop(), Some(ref_rate));
    }
    Ok(ref_rate)
}

/// What one row measured, before its times are known.
struct Measured<'a> {
    backend: String,
    precision: Precision,
    events: bool,
    spec: &'a SweepSpec,
    lanes_rule: &'a str,
}

impl Measured<'_> {
    /// Appends the row with its times and rate (over `reference`, the
    /// reference's rate, or 1 for the reference itself); returns the rate.
    fn push(
        self,
        rows: &mut Vec<BenchRow>,
        (seconds, cpu_seconds): (f64, Option<f64>),
        reference: Option<f64>,
    ) -> f64 {
        let rate = self.spec.lane_steps() as f64 / seconds.max(1e-12);
        rows.push(BenchRow {
            backend: self.backend,
            precision: self.precision.name(),
            events: self.events,
            lanes: self.spec.lanes(),
            lanes_rule: self.lanes_rule.to_string(),
            seconds,
            cpu_seconds,
            lane_steps_per_s: rate,
            speedup_vs_cpu_1_thread: reference.map_or(1.0, |r| rate / r),
        });
        rate
    }
}

fn gpu_rows(
    a: &BenchConfig,
    lanes: &GpuLanes,
    gpu: &GpuEngine,
    rows: &mut Vec<BenchRow>,
    ref_rate: f64,
) -> Result<(), BenchError> {
    let spec = workload(lanes.lanes, a.steps_per_period, a.transient, a.samples);
    let mut precisions = vec![Precision::F32];
    if gpu.context().supports_f64() {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        for events in [true, false] {
            let opts = crate::gpu::RunOptions { events };
            // One small warm-up run compiles the pipeline outside the timing.
            gpu.run_with(&spec, 0..spec.lanes().min(64), precision, opts)?;
            let t = Stopwatch::start();
            gpu.run_with(&spec, 0..spec.lanes(), precision, opts)?;
            let row = Measured {
                backend: format!("gpu {}", gpu.describe()),
                precision,
                events,
                spec: &spec,
                lanes_rule: &lanes.rule,
            };
            row.push(rows, t.stop(), Some(ref_rate));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::DeviceType as T;

    /// Every device type; the match fails to compile when wgpu adds one,
    /// so the list below cannot fall behind.
    fn every_device_type() -> [T; 5] {
        let _exhaustive = |t: T| match t {
            T::Other | T::IntegratedGpu | T::DiscreteGpu | T::VirtualGpu | T::Cpu => (),
        };
        [
            T::Other,
            T::IntegratedGpu,
            T::DiscreteGpu,
            T::VirtualGpu,
            T::Cpu,
        ]
    }

    #[test]
    fn auto_gpu_lanes_is_a_million_on_gpus_and_8192_on_cpu_and_unknown_adapters() {
        for t in every_device_type() {
            let want = match t {
                T::DiscreteGpu | T::IntegratedGpu | T::VirtualGpu => 1 << 20,
                T::Cpu | T::Other => 8192,
            };
            let got = auto_gpu_lanes(t);
            assert_eq!(got.lanes, want, "{t:?}");
            assert_eq!(got.rule, format!("auto: {want} on a {t:?} adapter"));
            assert_eq!(gpu_lanes(None, t), got, "{t:?}");
            let asked = gpu_lanes(Some(77), t);
            assert_eq!((asked.lanes, asked.rule.as_str()), (77, "--gpu-lanes"));
        }
        assert_eq!(
            auto_gpu_lanes(T::DiscreteGpu).rule,
            "auto: 1048576 on a DiscreteGpu adapter"
        );
    }

    #[test]
    fn a_zero_gpu_lane_count_is_refused_and_none_is_auto() {
        let cfg = |gpu_lanes| BenchConfig {
            gpu_lanes,
            cpu_lanes: 4,
            steps_per_period: 32,
            transient: 2,
            samples: 4,
        };
        assert!(cfg(Some(0)).check().is_err_and(|e| e.is_input()));
        assert!(cfg(None).check().is_ok());
        assert!(cfg(Some(1)).check().is_ok());
    }

    #[test]
    fn machine_parts_come_from_cpuinfo_and_os_release() {
        let cpuinfo = "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13 64-Core Processor\nflags\t: fpu\n";
        assert_eq!(
            cpu_model(cpuinfo).as_deref(),
            Some("AMD EPYC 7B13 64-Core Processor")
        );
        assert_eq!(cpu_model("processor\t: 0\nmodel name\t:\n"), None);
        let os = "NAME=\"Debian GNU/Linux\"\nPRETTY_NAME=\"Debian GNU/Linux 12 (bookworm)\"\nID=debian\n";
        assert_eq!(
            os_pretty_name(os).as_deref(),
            Some("Debian GNU/Linux 12 (bookworm)")
        );
        assert_eq!(os_pretty_name("ID=alpine\n"), None);
        let m = Machine {
            cpu: "AMD EPYC".into(),
            cores: 2,
            os: "Debian GNU/Linux 12 (bookworm)".into(),
            kernel: Some("6.1.0-18-amd64".into()),
        };
        assert_eq!(m.cpu_and_cores(), "AMD EPYC, 2 cores");
        assert_eq!(
            m.describe(),
            "AMD EPYC, 2 cores; Debian GNU/Linux 12 (bookworm), kernel 6.1.0-18-amd64"
        );
        let this = Machine::this();
        assert!(this.cores >= 1 && !this.cpu.is_empty() && !this.os.is_empty());
        assert_eq!(machine(), this.cpu_and_cores());
    }
}
