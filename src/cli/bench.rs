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
        Format::Table => render(&table_rows(&report.rows), Format::Table).map(|rows| {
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

/// A row as the table prints it: times, rates and speed-ups in three
/// significant digits (a benchmark's noise is larger than the fourth);
/// JSON and CSV keep every digit.
#[derive(Serialize)]
struct TableRow<'a> {
    backend: &'a str,
    precision: &'a str,
    events: bool,
    lanes: usize,
    lanes_rule: &'a str,
    seconds: String,
    cpu_seconds: String,
    lane_steps_per_s: String,
    speedup_vs_cpu_1_thread: String,
}

fn table_rows(rows: &[BenchRow]) -> Vec<TableRow<'_>> {
    rows.iter()
        .map(|r| TableRow {
            backend: &r.backend,
            precision: r.precision,
            events: r.events,
            lanes: r.lanes,
            lanes_rule: &r.lanes_rule,
            seconds: sig3(r.seconds),
            cpu_seconds: r.cpu_seconds.map_or_else(String::new, sig3),
            lane_steps_per_s: sig3(r.lane_steps_per_s),
            speedup_vs_cpu_1_thread: sig3(r.speedup_vs_cpu_1_thread),
        })
        .collect()
}

/// `v` in three significant digits: `0.0123`, `12.3`, `456`, and
/// `2.29e7` beyond 1e4 or below 1e-3.
pub(super) fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor();
    if !(-3.0..4.0).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2.0 - mag).max(0.0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::sig3;

    #[test]
    fn the_bench_table_shows_three_significant_digits() {
        for (v, want) in [
            (0.012345678, "0.0123"),
            (1.23456789, "1.23"),
            (12.3456789, "12.3"),
            (456.789, "457"),
            (22_912_345.678, "2.29e7"),
            (0.000123456, "1.23e-4"),
            (0.0, "0"),
        ] {
            assert_eq!(sig3(v), want, "{v}");
        }
    }
}
