//! `sdsweep bench`: the library's benchmark ([`sdsweep::bench::measure`])
//! run and printed.

use super::report::{Format, render};
use super::{BenchArgs, CliError};
use sdsweep::bench::{BenchConfig, BenchReport, BenchRow, measure};
use serde::Serialize;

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
        Format::Csv => render(&csv_rows(&report), Format::Csv),
        Format::Table => render(&report.rows, Format::Table).map(|rows| {
            format!(
                "machine: {}\nadapter: {}\ngpu lanes: {}\nworkload: {}\n{rows}",
                report.host.describe(),
                adapter(&report).unwrap_or_else(|| "none (no GPU rows)".into()),
                match (report.gpu_lanes, &report.gpu_lanes_rule) {
                    (Some(n), Some(rule)) => format!("{n} ({rule})"),
                    _ => "none".into(),
                },
                report.workload
            )
        }),
    };
    super::commands::print(&text.map_err(CliError::runtime)?)
}

/// A CSV row: the measurement and, on every row, the machine and adapter
/// the report ran on (CSV has no place for a header line).
#[derive(Serialize)]
struct CsvRow<'a> {
    #[serde(flatten)]
    row: &'a BenchRow,
    machine: String,
    adapter: String,
}

fn csv_rows(report: &BenchReport) -> Vec<CsvRow<'_>> {
    let (machine, adapter) = (report.host.describe(), adapter(report).unwrap_or_default());
    let row = |row| CsvRow {
        row,
        machine: machine.clone(),
        adapter: adapter.clone(),
    };
    report.rows.iter().map(row).collect()
}

fn adapter(report: &BenchReport) -> Option<String> {
    report.adapter.as_ref().map(|a| a.describe())
}
