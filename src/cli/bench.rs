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
        transient: a.transient,
        samples: a.samples,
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
    let text = if a.json {
        render(&report, Format::Json).map_err(CliError::runtime)?
    } else {
        let mut s = format!(
            "machine: {}\nworkload: {}\n",
            report.machine, report.workload
        );
        s.push_str(&render(&report.rows, Format::Table).map_err(CliError::runtime)?);
        s
    };
    print!("{text}");
    Ok(())
}
