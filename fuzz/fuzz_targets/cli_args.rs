//! Fuzzes the command line: arbitrary argument lists must parse or fail
//! with a clap error, and the analytic subcommands (which write no files)
//! must return a result or a clean error, never panic.
#![no_main]

// The command line belongs to the binary, not the library: the fuzz target
// compiles the binary's own module tree.
#[allow(dead_code)]
#[path = "../../src/cli/mod.rs"]
mod cli;

use clap::Parser;
use cli::{Cli, Command};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let args = std::iter::once("sdsweep").chain(text.split('\0'));
    let Ok(cli) = Cli::try_parse_from(args) else {
        return;
    };
    match &cli.command {
        Command::Equilibria(_) | Command::Fold(_) | Command::Energies(_) => {
            let _ = cli::run(cli);
        }
        Command::Bifurcation(b) => {
            // The validation stage only: values, then the sweep descriptor.
            if let Ok((param, values)) = b.sweep_values() {
                let (run, sweep) = (&b.run, &b.run.sweep);
                let spec = sdsweep::sweep::SweepSpec::one_param(
                    sweep.params.params(),
                    (run.start.x0, run.start.y0),
                    param,
                    values,
                    sdsweep::integrate::Schedule::new(
                        sweep.steps.steps_per_period,
                        sweep.periods.transient,
                        sweep.periods.samples,
                    ),
                );
                let _ = spec.validate();
            }
        }
        _ => {}
    }
});
