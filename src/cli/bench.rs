//! `sdsweep bench`: the library's benchmark ([`sdsweep::bench::measure`])
//! run and printed.

use super::report::{Format, render};
use super::{BenchArgs, CliError};
use sdsweep::bench::{BenchConfig, measure};

/// Runs the benchmark and prints it.
pub fn bench(a: &BenchArgs) -> Result<(), CliError> {
    let cfg = BenchConfig {
        gpu_lanes: a.gpu_lanes,
        cpu_lanes: a.cpu_lanes,
        steps_per_period: a.steps_per_period,
        transient: a.periods.transient,
        samples: a.periods.samples,
    };
    cfg.check()?;
    let gpu = if a.cpu_only {
        None
    } else {
        match super::commands::gpu_engine(a.adapter.as_deref()) {
            Ok(g) => Some(g),
            Err(e) => {
                eprintln!("sdsweep bench: no GPU adapter ({e}); GPU rows skipped");
                None
            }
        }
    };
    let report = measure(&cfg, gpu.as_ref())?;
    let format = if a.json {
        Format::Json
    } else {
        a.format.format
    };
    let text = match format {
        Format::Json => render(&report, Format::Json),
        Format::Csv => render(&report.rows, Format::Csv),
        Format::Table => render(&report.rows, Format::Table).map(|rows| {
            format!(
                "machine: {}\nworkload: {}\n{rows}",
                report.machine, report.workload
            )
        }),
    };
    super::commands::print(&text.map_err(CliError::runtime)?)
}
