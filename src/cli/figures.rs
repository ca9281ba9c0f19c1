//! `sdsweep figures`: the output directory checked, the engine chosen, and
//! the library's [`sdsweep::paper::write_figures`] run with its progress on
//! stderr.

use super::commands::select_engine;
use super::{CliError, EngineArgs, FiguresArgs, PngArgs, PrecisionChoice};
use sdsweep::paper::{Tables, write_figures};

/// Writes every figure of the paper into `a.out`.
pub fn figures(a: &FiguresArgs) -> Result<(), CliError> {
    let opts = PngArgs {
        png: None,
        style: a.style.clone(),
    }
    .options()?;
    if a.out.exists() && !a.out.is_dir() {
        return Err(CliError::Input(format!(
            "--out {}: is a file; allowed: a directory (created if missing)",
            a.out.display()
        )));
    }
    // Checked before any figure is computed: the directory can be made and
    // written (an exclusive temporary is created there and removed).
    std::fs::create_dir_all(&a.out)
        .and_then(|()| sdsweep::output::probe_dir(&a.out))
        .map_err(|e| {
            CliError::Input(format!(
                "--out {}: cannot write figures there ({}); allowed: a writable directory (created if missing)",
                a.out.display(),
                e.kind()
            ))
        })?;
    let sel = select_engine(&EngineArgs {
        backend: a.backend,
        precision: PrecisionChoice::Auto,
        adapter: a.adapter.clone(),
        quiet: a.quiet,
    })?;
    let log = |line: &str| {
        if !a.quiet {
            eprintln!("sdsweep figures: {line}");
        }
    };
    let tables = if a.whole_tables {
        Tables::Whole
    } else {
        Tables::default()
    };
    let written = write_figures(&a.out, opts, tables, &sel, &log)?;
    if !a.quiet {
        eprintln!(
            "sdsweep figures: {} PNGs in {:.1} s",
            written.pngs, written.seconds
        );
    }
    println!("{}", written.index.display());
    Ok(())
}
