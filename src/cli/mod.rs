//! The command line: clap structs (raw flags), their validation into run
//! specs, and one function per subcommand.

mod args;
mod atlas;
mod basin;
pub mod bench;
mod bifurcations;
mod commands;
mod figures;
mod progress;
pub mod report;
mod sweeps;

use sdsweep::model::{Param, Params};
use sdsweep::sweep::{checks, limits};

pub use args::*;
pub use commands::run;

/// A failure, sorted by exit code: bad input (2) or a runtime failure (1).
/// The library's errors are kept whole, as the source of the chain that
/// `main` prints on one line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input the command line found itself: one line naming the flag
    /// and what is allowed.
    #[error("{0}")]
    Input(String),
    /// A run: a library check that refused the flags, a file, a plot, the
    /// run directory, `merge` (its kind says which exit code).
    #[error(transparent)]
    Run(#[from] sdsweep::run::RunError),
    /// An engine (a spec it refuses before running is bad input).
    #[error(transparent)]
    Engine(#[from] sdsweep::sweep::EngineError),
    /// Choosing the engine.
    #[error(transparent)]
    Select(#[from] sdsweep::engine::SelectError),
    /// The benchmark.
    #[error(transparent)]
    Bench(#[from] sdsweep::bench::BenchError),
    /// The paper's figures.
    #[error(transparent)]
    Paper(#[from] sdsweep::paper::PaperError),
}

impl CliError {
    /// The process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        let input = match self {
            CliError::Input(_) => true,
            CliError::Run(e) => e.is_input(),
            CliError::Engine(e) => e.is_input(),
            CliError::Select(e) => e.is_input(),
            CliError::Bench(e) => e.is_input(),
            CliError::Paper(e) => matches!(e, sdsweep::paper::PaperError::Input(_)),
        };
        if input { 2 } else { 1 }
    }

    /// Bad input from a library check, its error kept as the source
    /// ([`sdsweep::run::RunError::input`]).
    pub fn input(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Run(sdsweep::run::RunError::input(e))
    }

    /// A runtime failure, its error kept as the source
    /// ([`sdsweep::run::RunError::runtime`]).
    pub fn runtime(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Run(sdsweep::run::RunError::runtime(e))
    }
}

pub use sdsweep::run::one_line;

impl OneAxisArgs {
    /// The swept parameter and its values, validated.
    pub fn sweep_values(&self) -> Result<(Param, Vec<f64>), CliError> {
        let name = self.vary.first().map_or("", String::as_str);
        let param = Param::parse(name).ok_or_else(|| {
            CliError::Input(format!(
                "--vary {name}: unknown parameter; allowed: alpha, g1, mu-s, mu-k, v0, c, f, w"
            ))
        })?;
        let given = self.values.is_some() || self.from.is_some();
        let values = match (
            self.vary.get(1),
            &self.values,
            self.from,
            self.to,
            self.lanes,
        ) {
            (Some(_), ..) if given => {
                return Err(CliError::Input(format!(
                    "--vary {name} {} and --from/--values: values given twice; allowed: one of --vary {name} A:B:N, --vary {name} a,b,c, --from A --to B --lanes N, --values a,b,c",
                    self.vary[1]
                )));
            }
            (Some(v), ..) if v.contains(':') => {
                let r: GridRange = v
                    .parse()
                    .map_err(|e: String| CliError::Input(format!("--vary {name} {e}")))?;
                r.values(&format!("--vary {name}"))?
            }
            (Some(v), ..) => v
                .split(',')
                .map(|t| t.trim().parse::<f64>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|_| {
                    CliError::Input(format!(
                        "--vary {name} {v}: expected A:B:N or a,b,c (numbers)"
                    ))
                })?,
            (None, Some(v), None, None, None) => {
                if v.is_empty() {
                    return Err(CliError::Input(
                        "--values is empty; allowed: one or more numbers a,b,c".into(),
                    ));
                }
                v.clone()
            }
            (None, None, Some(a), Some(b), Some(n)) => linspace("--from/--to/--lanes", a, b, n)?,
            _ => {
                return Err(CliError::Input(format!(
                    "--vary {name}: no values; allowed: --vary {name} A:B:N, --vary {name} a,b,c, --from A --to B --lanes N, or --values a,b,c"
                )));
            }
        };
        checks::finite(&values).map_err(CliError::input)?;
        Ok((param, values))
    }
}

/// `n` evenly spaced values from `a` to `b` inclusive (the A:B:N of every
/// axis), checked ([`sdsweep::sweep::checks::linspace`]).
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, CliError> {
    checks::linspace(flag, a, b, n).map_err(CliError::input)
}

/// The lane count of a two-axis grid, checked against
/// [`limits::MAX_LANES`] before either axis is materialised.
pub fn check_grid_lanes(what: &str, n0: usize, n1: usize) -> Result<u64, CliError> {
    limits::check_lanes(&format!("{what} ({n0} x {n1})"), &[n0 as u64, n1 as u64])
        .map_err(CliError::input)
}

/// [`SweepSpec::validate`], and `--period` only where some lane has w = 0
/// ([`sdsweep::sweep::checks::spec`]).
pub fn validate_spec(spec: &sdsweep::sweep::SweepSpec, steps: &StepArgs) -> Result<(), CliError> {
    checks::spec(spec, steps.period).map_err(CliError::input)
}

/// `A:B`: an interval (lo, hi) with finite ends, A < B (`--x-range`).
pub fn parse_span(s: &str) -> Result<(f64, f64), String> {
    s.split_once(':')
        .and_then(|(l, h)| Some((l.trim().parse::<f64>().ok()?, h.trim().parse::<f64>().ok()?)))
        .filter(|(l, h)| l.is_finite() && h.is_finite() && l < h)
        .ok_or_else(|| format!("{s}: expected A:B with finite A < B, e.g. -3:3"))
}

/// `A:B:N`: N points from A to B inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridRange {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of points.
    pub n: usize,
}

impl std::str::FromStr for GridRange {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let bad = || format!("{s}: expected A:B:N (N points from A to B inclusive, e.g. -2:2:200)");
        if parts.len() != 3 {
            return Err(bad());
        }
        Ok(GridRange {
            from: parts[0].trim().parse().map_err(|_| bad())?,
            to: parts[1].trim().parse().map_err(|_| bad())?,
            n: parts[2].trim().parse().map_err(|_| bad())?,
        })
    }
}

impl GridRange {
    /// The values, validated (`flag` names the option in errors).
    pub fn values(&self, flag: &str) -> Result<Vec<f64>, CliError> {
        linspace(flag, self.from, self.to, self.n)
    }
}

impl BasinArgs {
    /// The x0 and x'0 grids, from --vary x0/y0 or the --x/--y shorthands,
    /// each given once.
    pub fn grids(&self) -> Result<(GridRange, GridRange), CliError> {
        let mut x = self.x.map(|g| ("--x", g));
        let mut y = self.y.map(|g| ("--y", g));
        for pair in self.vary.chunks(2) {
            let (name, range) = (&pair[0], &pair[1]);
            let g: GridRange = range
                .parse()
                .map_err(|e: String| CliError::Input(format!("--vary {name} {e}")))?;
            let slot = match name.as_str() {
                "x0" => &mut x,
                "y0" => &mut y,
                _ => {
                    return Err(CliError::Input(format!(
                        "--vary {name}: not a start coordinate; allowed in basin: x0, y0"
                    )));
                }
            };
            if let Some((flag, _)) = slot {
                return Err(CliError::Input(format!(
                    "--vary {name} and {flag}: the {name} grid given twice; allowed: one of them"
                )));
            }
            *slot = Some(("--vary", g));
        }
        match (x, y) {
            (Some((_, x)), Some((_, y))) => Ok((x, y)),
            _ => Err(CliError::Input(
                "basin needs both grids; allowed: --vary x0 A:B:N --vary y0 A:B:N (or --x A:B:N --y A:B:N)"
                    .into(),
            )),
        }
    }
}

impl RegimeArgs {
    /// The two axes, validated.
    pub fn axes(&self) -> Result<[(Param, Vec<f64>); 2], CliError> {
        if self.vary.len() != 4 {
            return Err(CliError::Input(format!(
                "--vary given {} times; allowed: exactly twice, --vary P1 A:B:N --vary P2 A:B:N",
                self.vary.len() / 2
            )));
        }
        let axis = |name: &str, range: &str| -> Result<(Param, GridRange), CliError> {
            let p = Param::parse(name).ok_or_else(|| {
                CliError::Input(format!(
                    "--vary {name}: unknown parameter; allowed: alpha, g1, mu-s, mu-k, v0, c, f, w"
                ))
            })?;
            let r: GridRange = range
                .parse()
                .map_err(|e: String| CliError::Input(format!("--vary {name} {e}")))?;
            Ok((p, r))
        };
        let (na, nb) = (&self.vary[0], &self.vary[2]);
        let (pa, ra) = axis(na, &self.vary[1])?;
        let (pb, rb) = axis(nb, &self.vary[3])?;
        check_grid_lanes(&format!("--vary {na} x --vary {nb}"), ra.n, rb.n)?;
        let a = (pa, ra.values(&format!("--vary {na}"))?);
        let b = (pb, rb.values(&format!("--vary {nb}"))?);
        if a.0 == b.0 {
            return Err(CliError::Input(format!(
                "--vary {} twice; allowed: two different parameters",
                a.0
            )));
        }
        Ok([a, b])
    }
}

impl std::str::FromStr for PngSize {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s}: expected WxH in pixels, e.g. 1200x800");
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        Ok(PngSize {
            width: w.trim().parse().map_err(|_| bad())?,
            height: h.trim().parse().map_err(|_| bad())?,
        })
    }
}

impl PngArgs {
    /// The plot options, checked against the plotter's limits.
    pub fn options(&self) -> Result<sdsweep::plot::PlotOptions, CliError> {
        let o = sdsweep::plot::PlotOptions {
            width: self.style.png_size.width,
            height: self.style.png_size.height,
            dpi: self.style.dpi,
        };
        let (lo, hi) = sdsweep::plot::PlotOptions::SIDE_RANGE;
        let (dlo, dhi) = sdsweep::plot::PlotOptions::DPI_RANGE;
        if !(lo..=hi).contains(&o.width) || !(lo..=hi).contains(&o.height) {
            return Err(CliError::Input(format!(
                "--png-size {}x{}: allowed: each side {lo} ..= {hi} pixels",
                o.width, o.height
            )));
        }
        if !(o.dpi.is_finite() && (dlo..=dhi).contains(&o.dpi)) {
            return Err(CliError::Input(format!(
                "--dpi {}: allowed: {dlo} ..= {dhi}",
                o.dpi
            )));
        }
        if let Some(p) = &self.png {
            sdsweep::output::check_output_path("--png", p, &["png"], "a .png file")
                .map_err(CliError::input)?;
        }
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flags_are_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }

    #[test]
    fn one_line_shows_every_cause_once_on_one_line() {
        // A cause the message shows is not repeated; the kind gives the
        // exit code.
        let e = CliError::from(sdsweep::run::RunError::io(
            "--run-dir d",
            std::io::Error::other("denied"),
        ));
        assert_eq!(one_line(&e), "--run-dir d: denied");
        assert_eq!(e.exit_code(), 1);
        let e = CliError::input(sdsweep::model::ParamError::NotFinite {
            flag: "alpha",
            value: f64::NAN,
            allowed: "alpha > 0",
        });
        assert_eq!(e.exit_code(), 2);
        assert!(std::error::Error::source(&e).is_none(), "transparent");
    }
}
