//! The `sdsweep` binary: parse, run, print the error chain on one line,
//! exit 0/1/2.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    // SIGINT, SIGTERM (Slurm's) and SIGHUP remove this run's temporary files
    // and exit 130 / 143 / 129; without the handler a run still works.
    if let Err(e) = sdsweep::output::temp::remove_on_signals() {
        eprintln!(
            "sdsweep: cannot install signal handlers ({e}); an interrupted run may leave .partial files"
        );
    }
    let code = match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sdsweep: {}", cli::one_line(&e));
            ExitCode::from(e.exit_code())
        }
    };
    // Every temporary is removed by its owner's drop; this catches any that
    // an early exit path left.
    sdsweep::output::temp::remove_all();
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
