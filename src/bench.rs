//! The benchmark behind `sdsweep bench`: lane-steps per second of every
//! backend and precision on the Fig. 12 benchmark workload (README, "Performance"), all measured in one
//! call so ratios are fair. The binary only prints the report.

use crate::gpu::GpuEngine;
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
    /// Lanes on the GPU (f evenly in [0.3, 0.5]).
    pub gpu_lanes: usize,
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
        if self.gpu_lanes == 0 || self.cpu_lanes == 0 || self.samples == 0 {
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
    /// The CPU this ran on (from /proc/cpuinfo) and its core count.
    pub machine: String,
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
/// its core count.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// Measures the reference (one thread, f64 and f32), the CPU engine (f64
/// and f32) and, given an engine, the GPU (f32, and f64 where the adapter
/// has it; events on and off), in that row order.
pub fn measure(cfg: &BenchConfig, gpu: Option<&GpuEngine>) -> Result<BenchReport, BenchError> {
    let a = cfg;
    a.check()?;
    let mut rows = Vec::new();
    let cpu_spec = workload(a.cpu_lanes, a.steps_per_period, a.transient, a.samples);

    // The reference, one core, lanes one after another (interleaved), in
    // f64 (the rate every row is compared with) and in f32.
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
    let ref_rate = rate_row(
        &mut rows,
        reference.into(),
        Precision::F64,
        true,
        &cpu_spec,
        reference_seconds(Precision::F64),
        None,
    );
    rate_row(
        &mut rows,
        reference.into(),
        Precision::F32,
        true,
        &cpu_spec,
        reference_seconds(Precision::F32),
        Some(ref_rate),
    );

    for precision in [Precision::F64, Precision::F32] {
        let t = Stopwatch::start();
        CpuEngine.run(&cpu_spec, 0..cpu_spec.lanes(), precision)?;
        rate_row(
            &mut rows,
            CpuEngine.describe(),
            precision,
            true,
            &cpu_spec,
            t.stop(),
            Some(ref_rate),
        );
    }

    if let Some(gpu) = gpu {
        gpu_rows(a, gpu, &mut rows, ref_rate)?;
    }
    let report = BenchReport {
        machine: machine(),
        workload: format!(
            "Fig. 12 parameters, f evenly in [0.3, 0.5], {} steps/period, {} transient + {} sampled periods, start (0.12, 0.01)",
            a.steps_per_period, a.transient, a.samples
        ),
        rows,
    };
    Ok(report)
}

fn rate_row(
    rows: &mut Vec<BenchRow>,
    backend: String,
    precision: Precision,
    events: bool,
    spec: &SweepSpec,
    (seconds, cpu_seconds): (f64, Option<f64>),
    reference: Option<f64>,
) -> f64 {
    let rate = spec.lane_steps() as f64 / seconds.max(1e-12);
    rows.push(BenchRow {
        backend,
        precision: precision.name(),
        events,
        lanes: spec.lanes(),
        seconds,
        cpu_seconds,
        lane_steps_per_s: rate,
        speedup_vs_cpu_1_thread: reference.map_or(1.0, |r| rate / r),
    });
    rate
}

fn gpu_rows(
    a: &BenchConfig,
    gpu: &GpuEngine,
    rows: &mut Vec<BenchRow>,
    ref_rate: f64,
) -> Result<(), BenchError> {
    let spec = workload(a.gpu_lanes, a.steps_per_period, a.transient, a.samples);
    let mut precisions = vec![Precision::F32];
    if gpu.context().supports_f64() {
        precisions.push(Precision::F64);
    }
    for precision in precisions {
        for events in [true, false] {
            // One small warm-up run compiles the pipeline outside the timing.
            gpu.run_with(
                &spec,
                0..spec.lanes().min(64),
                precision,
                crate::gpu::RunOptions { events },
            )?;
            let t = Stopwatch::start();
            gpu.run_with(
                &spec,
                0..spec.lanes(),
                precision,
                crate::gpu::RunOptions { events },
            )?;
            rate_row(
                rows,
                gpu.describe(),
                precision,
                events,
                &spec,
                t.stop(),
                Some(ref_rate),
            );
        }
    }
    Ok(())
}
