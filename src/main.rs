//! The `sdsweep` binary: parse, run, print the error once, exit 0/1/2.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = sdsweep::cli::Cli::parse();
    let code = match sdsweep::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sdsweep: {e}");
            ExitCode::from(e.exit_code())
        }
    };
    // Peak resident memory, for the tests that bound it.
    if std::env::var_os("SDSWEEP_REPORT_PEAK_RSS").is_some()
        && let Some(line) = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("VmHWM"))
                    .map(str::to_string)
            })
    {
        eprintln!("sdsweep: peak {line}");
    }
    code
}
