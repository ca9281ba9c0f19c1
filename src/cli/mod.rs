//! The command line: clap structs (raw flags), their validation into run
//! specs, and one function per subcommand.

pub mod bench;
mod commands;
mod figures;
mod progress;
pub mod report;
mod sweeps;

use clap::{Args, Parser, Subcommand, ValueEnum};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::limits;
use std::path::PathBuf;

pub use commands::run;

/// An error of any layer, boxed, as a [`CliError`] keeps it.
pub type BoxError = sdsweep::sweep::BoxError;

/// A failure, sorted by exit code: bad input (2) or a runtime failure (1).
/// The library's errors are kept whole, as the source of the chain that
/// `main` prints on one line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input the command line found itself: one line naming the flag
    /// and what is allowed.
    #[error("{0}")]
    Input(String),
    /// Bad input a library check refused (a parameter, a path, a size).
    #[error(transparent)]
    Refused(BoxError),
    /// Something failed while running (a file, a plot, stdout).
    #[error(transparent)]
    Failed(BoxError),
    /// A run, its run directory, or `merge`.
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
            CliError::Input(_) | CliError::Refused(_) => true,
            CliError::Failed(_) => false,
            CliError::Run(e) => e.is_input(),
            CliError::Engine(e) => e.is_input(),
            CliError::Select(e) => e.is_input(),
            CliError::Bench(e) => e.is_input(),
            CliError::Paper(e) => matches!(e, sdsweep::paper::PaperError::Input(_)),
        };
        if input { 2 } else { 1 }
    }

    /// Bad input from a library check, its error kept as the source.
    pub fn input(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Refused(Box::new(e))
    }

    /// A runtime failure, its error kept as the source.
    pub fn runtime(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Failed(Box::new(e))
    }
}

/// The error and its causes on one line: `X: caused by Y`, leaving out a
/// cause whose text the line already shows (the library's messages are
/// whole, so that `{e}` alone says everything), newlines folded.
pub fn one_line(e: &dyn std::error::Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": caused by ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// sdsweep: GPU-parallel sweeps of the self-excited SD oscillator with
/// Coulomb friction (stick-slip), every result checkable against an f64 CPU
/// reference.
#[derive(Debug, Parser)]
#[command(name = "sdsweep", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands (README, "What it computes").
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List GPU adapters: name, backend, type, f64 support.
    Devices,
    /// Equilibria of eq. 8 (closed form of eq. 10, checked by the quartic eq. 9) and their type.
    Equilibria(AnalysisArgs),
    /// The centre-saddle point alpha* (for mu_k) or mu_k* (for alpha).
    Fold(FoldArgs),
    /// h0, E_b, E_s, x_r1, x_r2, x_l1, x_l2, v0*, v0** of the unforced undamped system.
    Energies(AnalysisArgs),
    /// One trajectory, densely: every step and every mode switch, CSV t,x,y,mode.
    Orbit(OrbitArgs),
    /// A one-parameter sweep: Poincaré samples and per-lane summaries.
    Bifurcation(BifurcationArgs),
    /// Basins of attraction: one lane per (x0, y0), labelled by the attractor it reaches.
    Basin(BasinArgs),
    /// A two-parameter regime map: period, stick fraction, Lyapunov exponent per cell.
    Regime(RegimeArgs),
    /// The stick region of the forced system over one period: parts, crossing ovals, x extent.
    #[command(name = "sliding-region")]
    SlidingRegion(SlidingRegionArgs),
    /// Every figure of the paper, with CSVs and an index, in one go.
    Figures(FiguresArgs),
    /// Lane-steps per second per backend and precision on the Fig. 12 sweep.
    Bench(BenchArgs),
    /// Join the outputs of --shard runs; refuses a missing or doubled shard.
    Merge(MergeArgs),
}

/// The parameters of eq. 34, defaulting to the paper's Fig. 12 case.
#[derive(Debug, Clone, Args)]
pub struct ParamArgs {
    /// H/L, spring anchor height.
    #[arg(long, default_value_t = 0.4, allow_negative_numbers = true)]
    pub alpha: f64,
    /// g/(L w0^2).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub g1: f64,
    /// Static friction coefficient.
    #[arg(long = "mu-s", default_value_t = 0.1, allow_negative_numbers = true)]
    pub mu_s: f64,
    /// Kinetic friction coefficient.
    #[arg(long = "mu-k", default_value_t = 0.05, allow_negative_numbers = true)]
    pub mu_k: f64,
    /// Belt speed.
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub v0: f64,
    /// Viscous damping.
    #[arg(long, default_value_t = 0.048, allow_negative_numbers = true)]
    pub c: f64,
    /// Forcing amplitude.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub f: f64,
    /// Forcing frequency omega.
    #[arg(long, default_value_t = 1.08, allow_negative_numbers = true)]
    pub w: f64,
}

impl ParamArgs {
    /// The parameter struct, unvalidated.
    pub fn params(&self) -> Params {
        Params {
            alpha: self.alpha,
            g1: self.g1,
            mu_s: self.mu_s,
            mu_k: self.mu_k,
            v0: self.v0,
            c: self.c,
            f: self.f,
            w: self.w,
        }
    }
}

/// Start of a simulation, the paper's (0.12, 0.01) by default.
#[derive(Debug, Clone, Args)]
pub struct StartArgs {
    /// Initial position x(0).
    #[arg(long, default_value_t = 0.12, allow_negative_numbers = true)]
    pub x0: f64,
    /// Initial velocity x'(0).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub y0: f64,
}

/// Time stepping shared by simulations.
#[derive(Debug, Clone, Args)]
pub struct StepArgs {
    /// RK4 steps per sampling period (dt = T / N), 16 ..= 1000000.
    #[arg(long = "steps-per-period", default_value_t = 500)]
    pub steps_per_period: u32,
    /// Sampling period T when w = 0 (with w > 0, T = 2 pi / w).
    #[arg(long, allow_negative_numbers = true)]
    pub period: Option<f64>,
}

/// Where lanes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendChoice {
    /// A GPU adapter if one is found, else the native CPU path.
    Auto,
    /// A GPU adapter (the software adapter counts); fail if none.
    Gpu,
    /// The native CPU path (the reference integrator on every core).
    Cpu,
}

/// Float width of the lanes, on a GPU or on the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrecisionChoice {
    /// f64 where the adapter has SHADER_F64, else f32; f64 on the CPU.
    Auto,
    /// f32 lanes.
    F32,
    /// f64 lanes (needs SHADER_F64 on a GPU).
    F64,
}

/// Engine selection shared by sweeps.
#[derive(Debug, Clone, Args)]
pub struct EngineArgs {
    /// Where the lanes run.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Float width of the lanes.
    #[arg(long, value_enum, default_value_t = PrecisionChoice::Auto)]
    pub precision: PrecisionChoice,
    /// Use the first adapter whose name contains this (case-insensitive);
    /// `all` splits the lanes across every adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Flags of the analytic subcommands.
#[derive(Debug, Clone, Args)]
pub struct AnalysisArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = report::Format::Table)]
    pub format: report::Format,
}

/// Which parameter the fold varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FoldVary {
    /// alpha* for the given mu_k and g1.
    Alpha,
    /// mu_k* for the given alpha and g1.
    #[value(name = "mu-k", alias = "mu_k")]
    MuK,
}

/// Flags of `fold`.
#[derive(Debug, Clone, Args)]
pub struct FoldArgs {
    /// The parameter solved for.
    #[arg(long, value_enum)]
    pub vary: FoldVary,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
}

/// Flags of `orbit`.
#[derive(Debug, Clone, Args)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub steps: StepArgs,
    /// Periods to integrate.
    #[arg(long, default_value_t = 20)]
    pub periods: u32,
    /// Periods integrated before the written part starts.
    #[arg(long, default_value_t = 0)]
    pub transient: u32,
    /// Output CSV (t,x,y,mode).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub png: PngArgs,
}

/// Flags of `bifurcation`.
#[derive(Debug, Clone, Args)]
pub struct BifurcationArgs {
    /// The parameter swept (alpha, g1, mu-s, mu-k, v0, c, f, w), and
    /// optionally its values: `--vary f 0:1.4:4000` (A:B:N) or `--vary f
    /// 0.1,0.2` (the grammar of every sweep); without them,
    /// --from/--to/--lanes or --values give the values (and must, for a
    /// range or list that starts below 0: a leading '-' reads as a flag).
    #[arg(long, num_args = 1..=2, value_names = ["PARAM", "VALUES"], allow_negative_numbers = true)]
    pub vary: Vec<String>,
    /// First value of an evenly spaced range.
    #[arg(long, allow_negative_numbers = true, requires_all = ["to", "lanes"], conflicts_with = "values")]
    pub from: Option<f64>,
    /// Last value of the range (inclusive).
    #[arg(long, allow_negative_numbers = true, requires = "from")]
    pub to: Option<f64>,
    /// Number of values (lanes) in the range.
    #[arg(long, requires = "from")]
    pub lanes: Option<usize>,
    /// An explicit list of values: a,b,c.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub values: Option<Vec<f64>>,
    /// Periods integrated before sampling.
    #[arg(long, default_value_t = 200)]
    pub transient: u32,
    /// Periods sampled (one Poincaré sample each).
    #[arg(long, default_value_t = 100)]
    pub samples: u32,
    /// Samples, .csv (<param>,lane,k,x,y,mode) or .npy (float64 rows; mode
    /// 0 slip+, 1 slip-, 2 stick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Summary, .csv (<param>,lane,period,stick_fraction,above_fraction,stick_episodes,status)
    /// or .npy (status 0 ok, 1 lost_contact, 2 diverged; direction 0 up, 1 down).
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Accumulate the samples into a WxH (parameter bin x x bin) count grid
    /// instead of keeping them: no per-sample output needed.
    #[arg(long)]
    pub density: Option<PngSize>,
    /// Where the density grid goes (.npy, shape (H, W), x bins from low x).
    #[arg(long = "density-out", requires = "density")]
    pub density_out: Option<PathBuf>,
    /// x range of the density grid, A:B.
    #[arg(long = "x-range", default_value = "-5:5", allow_hyphen_values = true)]
    pub x_range: Span,
    /// Largest period searched, 1 ..= samples / 2 (default 64, or samples / 2
    /// when fewer samples are taken).
    #[arg(long = "p-max")]
    pub p_max: Option<u32>,
    /// Walk the values, each started from the previous value's final state.
    #[arg(long, value_enum)]
    pub continuation: Option<ContinuationChoice>,
    /// Continuation runs walked in parallel (default: walks of 50 values).
    #[arg(long, requires = "continuation")]
    pub runs: Option<usize>,
    /// Add the largest Lyapunov exponent of each lane to the summary.
    #[arg(long)]
    pub lyapunov: bool,
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub steps: StepArgs,
    #[command(flatten)]
    pub png: PngArgs,
    #[command(flatten)]
    pub scale: ScaleArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
}

impl BifurcationArgs {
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
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(CliError::Input(format!(
                "--values contains {v}; allowed: finite numbers"
            )));
        }
        Ok((param, values))
    }
}

/// `n` evenly spaced values from `a` to `b` inclusive (the A:B:N of every axis),
/// checked against the sweep size limits before they are materialised.
pub fn linspace(flag: &str, a: f64, b: f64, n: usize) -> Result<Vec<f64>, CliError> {
    if !a.is_finite() || !b.is_finite() {
        return Err(CliError::Input(format!(
            "{flag}: {a}..{b} is not finite; allowed: finite numbers"
        )));
    }
    if n == 0 {
        return Err(CliError::Input(format!("{flag}: N = 0; allowed: N >= 1")));
    }
    if n == 1 && a != b {
        return Err(CliError::Input(format!(
            "{flag}: N = 1 for the range {a}..{b} would run {a} only; \
             allowed: N >= 2 for a range, or a single value ({})",
            if flag.starts_with("--from") {
                format!("--values {a}")
            } else {
                format!("{a}:{a}:1")
            }
        )));
    }
    if n > 1 && a == b {
        return Err(CliError::Input(format!(
            "{flag}: empty range {a}..{b} with N = {n}; allowed: A != B when N > 1"
        )));
    }
    let n64 = n as u64;
    let what = if flag == "--from/--to/--lanes" {
        format!("--lanes {n}")
    } else {
        format!("{flag} N = {n}")
    };
    limits::check_lanes(&what, &[n64]).map_err(CliError::input)?;
    limits::check_host_bytes(&what, n64, limits::AXIS_VALUE_BYTES, "values")
        .map_err(CliError::input)?;
    Ok(sdsweep::sweep::linspace(a, b, n))
}

/// The lane count of a two-axis grid, checked against
/// [`limits::MAX_LANES`] before either axis is materialised.
pub fn check_grid_lanes(what: &str, n0: usize, n1: usize) -> Result<u64, CliError> {
    limits::check_lanes(&format!("{what} ({n0} x {n1})"), &[n0 as u64, n1 as u64])
        .map_err(CliError::input)
}

/// `--p-max`, checked against the samples: a period p is searched only
/// where 2p samples can show it, so p <= samples / 2. Not given, the
/// default (64) is capped at samples / 2.
pub fn p_max(given: Option<u32>, samples: u32) -> Result<u32, CliError> {
    let most = samples / 2;
    match given {
        None => Ok(sdsweep::classify::DEFAULT_P_MAX.min(most).max(1)),
        Some(p) if p == 0 || p > most => Err(CliError::Input(format!(
            "--p-max = {p} with --samples {samples}; allowed: 1 ..= samples / 2 = {most}{}",
            if most == 0 {
                " (give --samples >= 2 to search periods)"
            } else {
                ""
            }
        ))),
        Some(p) => Ok(p),
    }
}

/// [`SweepSpec::validate`], and `--period` only where some lane has w = 0
/// (elsewhere T = 2 pi / w and the flag would be ignored).
pub fn validate_spec(spec: &sdsweep::sweep::SweepSpec, steps: &StepArgs) -> Result<(), CliError> {
    spec.validate().map_err(CliError::input)?;
    if let Some(t) = steps.period {
        let w_axis = spec
            .axes
            .iter()
            .find(|a| a.axis == sdsweep::sweep::Axis::Param(Param::W));
        let some_w_zero = match w_axis {
            Some(a) => a.values.contains(&0.0),
            None => spec.base.w == 0.0,
        };
        check_period_used(t, some_w_zero, spec.base.w)?;
    }
    Ok(())
}

/// Refuses `--period T` where no lane has w = 0.
pub fn check_period_used(t: f64, some_w_zero: bool, w: f64) -> Result<(), CliError> {
    if some_w_zero {
        return Ok(());
    }
    Err(CliError::Input(format!(
        "--period {t}: --period is only for w = 0, where the forcing defines no period \
         (with --w {w} the period is 2 pi / w); allowed: --period with --w 0 (or a w sweep that includes 0), else leave it out"
    )))
}

/// `A:B`: an interval with finite ends, A < B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl std::str::FromStr for Span {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        s.split_once(':')
            .and_then(|(l, h)| Some((l.trim().parse::<f64>().ok()?, h.trim().parse::<f64>().ok()?)))
            .filter(|(l, h)| l.is_finite() && h.is_finite() && l < h)
            .map(|(lo, hi)| Span { lo, hi })
            .ok_or_else(|| format!("{s}: expected A:B with finite A < B, e.g. -3:3"))
    }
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

/// Flags of `basin`.
#[derive(Debug, Clone, Args)]
pub struct BasinArgs {
    /// The start grid in the grammar of every sweep: `--vary x0 A:B:N
    /// --vary y0 A:B:N` (x0 and x'0; a range that starts below 0 takes the
    /// shorthands --x and --y).
    #[arg(long, num_args = 2, value_names = ["COORD", "A:B:N"], allow_negative_numbers = true, action = clap::ArgAction::Append)]
    pub vary: Vec<String>,
    /// x0 grid, A:B:N (shorthand of --vary x0 A:B:N).
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<GridRange>,
    /// x'0 grid, A:B:N (shorthand of --vary y0 A:B:N).
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<GridRange>,
    /// Periods integrated before sampling.
    #[arg(long, default_value_t = 200)]
    pub transient: u32,
    /// Periods sampled.
    #[arg(long, default_value_t = 64)]
    pub samples: u32,
    /// Basin CSV: x0,y0,label,period,stick_fraction,status.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Label table CSV: one row per attractor.
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// Orbit matching tolerance, relative to the orbit size.
    #[arg(long = "match-tol", default_value_t = sdsweep::classify::labels::DEFAULT_MATCH_TOLERANCE)]
    pub match_tol: f64,
    /// Largest period searched, 1 ..= samples / 2 (default 64, or samples / 2
    /// when fewer samples are taken).
    #[arg(long = "p-max")]
    pub p_max: Option<u32>,
    /// Output format of the basin fractions on stdout.
    #[arg(long, value_enum, default_value_t = report::Format::Table)]
    pub format: report::Format,
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub steps: StepArgs,
    #[command(flatten)]
    pub png: PngArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// Flags of `regime`.
#[derive(Debug, Clone, Args)]
pub struct RegimeArgs {
    /// A swept parameter and its grid: `--vary f 0:1.4:100 --vary w 0.8:1.4:80`.
    #[arg(long, num_args = 2, value_names = ["PARAM", "A:B:N"], allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub vary: Vec<String>,
    /// Periods integrated before sampling.
    #[arg(long, default_value_t = 200)]
    pub transient: u32,
    /// Periods sampled.
    #[arg(long, default_value_t = 64)]
    pub samples: u32,
    /// Regime CSV: P1,P2,lane,period,stick_fraction,above_fraction,stick_episodes,status[,lyapunov].
    #[arg(long)]
    pub out: PathBuf,
    /// Add the Lyapunov exponent layer.
    #[arg(long)]
    pub lyapunov: bool,
    /// Largest period searched, 1 ..= samples / 2 (default 64, or samples / 2
    /// when fewer samples are taken).
    #[arg(long = "p-max")]
    pub p_max: Option<u32>,
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub steps: StepArgs,
    #[command(flatten)]
    pub png: PngArgs,
    #[command(flatten)]
    pub scale: ScaleArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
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

/// Directions of a continuation sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ContinuationChoice {
    /// Increasing values.
    Up,
    /// Decreasing values.
    Down,
    /// Up, then down; both written, so hysteresis shows.
    Both,
}

/// PNG output shared by the data-writing subcommands.
#[derive(Debug, Clone, Args)]
pub struct PngArgs {
    /// Also draw the result as a PNG here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// PNG size in pixels, WxH.
    #[arg(long = "png-size", default_value = "1200x800")]
    pub png_size: PngSize,
    /// PNG resolution: text and lines scale with dpi / 100.
    #[arg(long, default_value_t = 100.0)]
    pub dpi: f64,
}

/// `WxH` in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PngSize {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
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
            width: self.png_size.width,
            height: self.png_size.height,
            dpi: self.dpi,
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

/// Flags of `sliding-region`.
#[derive(Debug, Clone, Args)]
pub struct SlidingRegionArgs {
    #[command(flatten)]
    pub params: ParamArgs,
    /// Grid nodes in x.
    #[arg(long, default_value_t = 1200)]
    pub nx: usize,
    /// Grid nodes in t over one period.
    #[arg(long, default_value_t = 720)]
    pub nt: usize,
    /// x range of the grid, A:B.
    #[arg(long = "x-range", default_value = "-3:3", allow_hyphen_values = true)]
    pub x_range: Span,
    /// Also locate every f in [0, F] where the region's shape changes.
    #[arg(long = "transitions-to", allow_negative_numbers = true)]
    pub transitions_to: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = report::Format::Table)]
    pub format: report::Format,
    #[command(flatten)]
    pub png: PngArgs,
}

/// Flags of `figures`.
#[derive(Debug, Clone, Args)]
pub struct FiguresArgs {
    /// Directory to write the figures, their CSVs and index.md into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Where the sweeps run.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Use the first adapter whose name contains this.
    #[arg(long)]
    pub adapter: Option<String>,
    /// PNG size in pixels, WxH.
    #[arg(long = "png-size", default_value = "1200x800")]
    pub png_size: PngSize,
    /// PNG resolution.
    #[arg(long, default_value_t = 100.0)]
    pub dpi: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Chunking, sharding and run directories of the large sweeps.
#[derive(Debug, Clone, Args)]
pub struct ScaleArgs {
    /// Keep every finished chunk in DIR (with checksums in DIR/run.json).
    #[arg(long = "run-dir")]
    pub run_dir: Option<PathBuf>,
    /// Continue the killed run in --run-dir without recomputing finished chunks.
    #[arg(long)]
    pub resume: bool,
    /// Compute only shard i of N (lanes [i L / N, (i + 1) L / N)); join with `merge`.
    #[arg(long)]
    pub shard: Option<sdsweep::run::Shard>,
    /// Host memory budget for one chunk, MiB.
    #[arg(long = "max-memory")]
    pub max_memory: Option<u64>,
    /// Lanes per chunk (overrides --max-memory).
    #[arg(long = "chunk-lanes")]
    pub chunk_lanes: Option<usize>,
}

/// Flags of `merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The joined file.
    #[arg(long)]
    pub out: PathBuf,
    /// The shards' files (each with its .manifest.json beside it), any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

/// Flags of `bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Lanes on the GPU (f evenly in [0.3, 0.5]).
    #[arg(long = "gpu-lanes", default_value_t = 8192)]
    pub gpu_lanes: usize,
    /// Lanes on the CPU reference.
    #[arg(long = "cpu-lanes", default_value_t = 512)]
    pub cpu_lanes: usize,
    /// Periods before sampling.
    #[arg(long, default_value_t = 50)]
    pub transient: u32,
    /// Periods sampled.
    #[arg(long, default_value_t = 50)]
    pub samples: u32,
    /// Steps per period.
    #[arg(long = "steps-per-period", default_value_t = 500)]
    pub steps_per_period: u32,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Skip the GPU.
    #[arg(long = "cpu-only")]
    pub cpu_only: bool,
    /// Use the first adapter whose name contains this.
    #[arg(long)]
    pub adapter: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_shows_every_cause_once_on_one_line() {
        // A cause the message does not show is appended ...
        #[derive(Debug, thiserror::Error)]
        #[error("reading run.json")]
        struct Outer(#[source] std::io::Error);
        let e = Outer(std::io::Error::other("disk gone\n  second line"));
        assert_eq!(
            one_line(&e),
            "reading run.json: caused by disk gone second line"
        );
        // ... one it shows is not repeated; the kind gives the exit code.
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
