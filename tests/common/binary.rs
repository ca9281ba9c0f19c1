//! Running the `sdsweep` binary from a test: a command line built flag by
//! flag, a run that must succeed, and the checks of a refusal (its exit
//! code, its one stderr line, no file left behind).

use super::run_binary;
use std::ffi::OsStr;
use std::fmt::{Debug, Display};
use std::path::Path;
use std::process::Output;

/// The binary's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `args` as [`run_binary`] does and asserts it succeeded (its stderr
/// in the failure message).
pub fn run_ok<S: AsRef<OsStr> + Debug>(args: &[S], env: &[(&str, &str)]) -> Output {
    let o = run_binary(args, env);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// Asserts that `o` exited with `code` and that its stderr contains
/// `needle`; `what` names the run in a failure. Returns the stderr.
pub fn assert_exit(o: &Output, code: i32, needle: &str, what: impl Debug) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{what:?}: {err}");
    assert!(err.contains(needle), "{what:?}: `{needle}` not in: {err}");
    err
}

/// Asserts that `dir` is empty: a refused run leaves no file behind.
pub fn assert_no_files(dir: &Path, what: impl Debug) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .expect("the test's directory")
        .collect();
    assert!(left.is_empty(), "{what:?} left {left:?}");
}

/// Runs `args` and asserts a bad-input exit: code 2, `needle` (the flag at
/// fault, or what is wrong) on stderr in one clear message (at most three
/// lines: clap adds its usage line and hint), and no file in `dir`.
pub fn assert_bad_input<S: AsRef<OsStr> + Debug>(args: &[S], needle: &str, dir: &Path) {
    let err = assert_exit(&run_binary(args, &[]), 2, needle, args);
    let lines = err.lines().filter(|l| !l.is_empty()).count();
    assert!(lines <= 3, "{args:?}: one clear line, got: {err}");
    assert_no_files(dir, args);
}

/// A command line for the binary, built flag by flag:
/// `Cli::new("basin").flag("--x", "0:1:8").schedule(20, 16, 100)`.
#[derive(Clone, Debug)]
pub struct Cli(Vec<String>);

impl Cli {
    /// The command line `sdsweep <subcommand>`.
    pub fn new(subcommand: &str) -> Self {
        Cli(vec![subcommand.to_string()])
    }

    /// Appends `args` as they are.
    pub fn args(mut self, args: &[&str]) -> Self {
        self.0.extend(args.iter().map(|a| a.to_string()));
        self
    }

    /// Appends `flag value`.
    pub fn flag(mut self, flag: &str, value: impl Display) -> Self {
        self.0.extend([flag.to_string(), value.to_string()]);
        self
    }

    /// Appends `flag path`.
    pub fn path(self, flag: &str, path: &Path) -> Self {
        self.flag(flag, path.display())
    }

    /// Appends the schedule: `--transient`, `--samples`, `--steps-per-period`.
    pub fn schedule(self, transient: u32, samples: u32, steps_per_period: u32) -> Self {
        self.flag("--transient", transient)
            .flag("--samples", samples)
            .flag("--steps-per-period", steps_per_period)
    }

    /// The arguments after the binary's name.
    pub fn to_args(&self) -> &[String] {
        &self.0
    }

    /// Runs the command line with extra environment `env` ([`run_binary`]).
    pub fn run(&self, env: &[(&str, &str)]) -> Output {
        run_binary(&self.0, env)
    }

    /// Runs the command line and asserts it succeeded ([`run_ok`]).
    pub fn run_ok(&self) -> Output {
        run_ok(&self.0, &[])
    }
}
