//! The `sdsweep` binary: parse, run, print the error once, exit 0/1/2.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = sdsweep::cli::Cli::parse();
    match sdsweep::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sdsweep: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
