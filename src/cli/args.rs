//! The raw flags: clap structs, one per subcommand, built from shared
//! groups so that a flag means the same and defaults the same wherever it
//! appears. Defaults come from the library where it has one
//! ([`Params::default`], [`Schedule::default`], [`limits`]).

use super::GridRange;
use super::report::Format;
use clap::{Args, Parser, Subcommand, ValueEnum};
use sdsweep::integrate::Schedule;
use sdsweep::model::Params;
use std::path::PathBuf;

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
    Devices(DevicesArgs),
    /// Equilibria of eq. 8 (closed form of eq. 10, checked by the quartic eq. 9) and their type.
    Equilibria(EquilibriaArgs),
    /// The centre-saddle point alpha* (for mu_k) or mu_k* (for alpha).
    Fold(FoldArgs),
    /// h0, E_b, E_s, x_r1, x_r2, x_l1, x_l2, v0*, v0** of the unforced undamped system.
    Energies(EnergiesArgs),
    /// One trajectory, densely: every step and every mode switch, CSV t,x,y,mode.
    Orbit(OrbitArgs),
    /// A one-parameter sweep: Poincaré samples and per-lane summaries.
    Bifurcation(BifurcationArgs),
    /// Bifurcation points along a one-parameter sweep, located by bisection
    /// and named (period_doubling, saddle_node, stick_end, crossing_onset, ...).
    Bifurcations(BifurcationsArgs),
    /// Basins of attraction: one lane per (x0, y0), labelled by the attractor it reaches.
    Basin(BasinArgs),
    /// The attractor atlas: every attractor a set of starts reaches at each
    /// value of one parameter, matched across values, with basin fractions.
    Atlas(AtlasArgs),
    /// A two-parameter regime map: period, stick fraction, Lyapunov exponent per cell.
    Regime(RegimeArgs),
    /// The stick region of the forced system over one period: parts, crossing ovals, x extent.
    #[command(name = "sliding-region")]
    SlidingRegion(SlidingRegionArgs),
    /// Every figure of the paper, with CSVs and an index, in one go.
    Figures(FiguresArgs),
    /// Lane-steps per second per backend and precision on the Fig. 12 sweep
    /// (--format table: machine, adapter, GPU lanes, workload, rows; csv:
    /// the rows, each with machine and adapter; json: all).
    Bench(BenchArgs),
    /// Join the outputs of --shard runs; refuses a missing or doubled shard.
    Merge(MergeArgs),
}

/// How a result printed on stdout looks.
#[derive(Debug, Clone, Args)]
pub struct FormatArgs {
    /// Format of what is printed on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// What the static system (eq. 8) depends on: the equilibria and their
/// fold. Defaults: the paper's Fig. 12 case ([`Params::default`]).
#[derive(Debug, Clone, Args)]
pub struct StaticArgs {
    /// H/L, spring anchor height.
    #[arg(long, default_value_t = Params::default().alpha, allow_negative_numbers = true)]
    pub alpha: f64,
    /// g/(L w0^2).
    #[arg(long, default_value_t = Params::default().g1, allow_negative_numbers = true)]
    pub g1: f64,
    /// Static friction coefficient (mu_k <= mu_s is required).
    #[arg(long = "mu-s", default_value_t = Params::default().mu_s, allow_negative_numbers = true)]
    pub mu_s: f64,
    /// Kinetic friction coefficient.
    #[arg(long = "mu-k", default_value_t = Params::default().mu_k, allow_negative_numbers = true)]
    pub mu_k: f64,
}

impl StaticArgs {
    /// The parameters, the unused ones at their defaults; unvalidated.
    pub fn params(&self) -> Params {
        Params {
            alpha: self.alpha,
            g1: self.g1,
            mu_s: self.mu_s,
            mu_k: self.mu_k,
            ..Params::default()
        }
    }
}

/// The static system and the belt: what the energies of the unforced,
/// undamped system (section 4) depend on.
#[derive(Debug, Clone, Args)]
pub struct BeltArgs {
    #[command(flatten)]
    pub statics: StaticArgs,
    /// Belt speed.
    #[arg(long, default_value_t = Params::default().v0, allow_negative_numbers = true)]
    pub v0: f64,
}

impl BeltArgs {
    /// The unforced, undamped parameters (c = f = 0); unvalidated.
    pub fn params(&self) -> Params {
        Params {
            v0: self.v0,
            c: 0.0,
            f: 0.0,
            ..self.statics.params()
        }
    }
}

/// Every parameter of eq. 34, defaulting to the paper's Fig. 12 case.
#[derive(Debug, Clone, Args)]
pub struct ParamArgs {
    #[command(flatten)]
    pub belt: BeltArgs,
    /// Viscous damping.
    #[arg(long, default_value_t = Params::default().c, allow_negative_numbers = true)]
    pub c: f64,
    /// Forcing amplitude.
    #[arg(long, default_value_t = Params::default().f, allow_negative_numbers = true)]
    pub f: f64,
    /// Forcing frequency omega.
    #[arg(long, default_value_t = Params::default().w, allow_negative_numbers = true)]
    pub w: f64,
}

impl ParamArgs {
    /// The parameter struct, unvalidated.
    pub fn params(&self) -> Params {
        Params {
            v0: self.belt.v0,
            c: self.c,
            f: self.f,
            w: self.w,
            ..self.belt.statics.params()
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
    #[arg(long = "steps-per-period", default_value_t = Schedule::default().steps_per_period)]
    pub steps_per_period: u32,
    /// Sampling period T when w = 0 (with w > 0, T = 2 pi / w).
    #[arg(long, allow_negative_numbers = true)]
    pub period: Option<f64>,
}

/// How long every lane of a sweep runs: the same defaults in every sweep
/// and in `bench` ([`Schedule::default`]).
#[derive(Debug, Clone, Args)]
pub struct PeriodArgs {
    /// Periods integrated before sampling (the lanes settle).
    #[arg(long, default_value_t = Schedule::default().transient)]
    pub transient: u32,
    /// Periods sampled (one Poincaré sample each).
    #[arg(long, default_value_t = Schedule::default().samples)]
    pub samples: u32,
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
    /// The adapter: a backend (`vulkan`, `gl`, `metal`, `dx12`: its best
    /// adapter), a name as `sdsweep devices` lists it, or part of one
    /// (case-insensitive); `all` splits the lanes across every adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Chunking, sharding and run directories: the same in every sweep.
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
    /// Host memory for one chunk's results, MiB; with --run-dir and no
    /// --max-memory, chunks of about 20 s of work within it [default: 64].
    #[arg(long = "max-memory", value_name = "MIB")]
    pub max_memory: Option<u64>,
    /// Lanes per chunk (overrides --max-memory).
    #[arg(long = "chunk-lanes")]
    pub chunk_lanes: Option<usize>,
}

/// PNG size and resolution.
#[derive(Debug, Clone, Args)]
pub struct PngStyleArgs {
    /// PNG size in pixels, WxH.
    #[arg(long = "png-size", default_value = "1200x800")]
    pub png_size: PngSize,
    /// PNG resolution: text and lines scale with dpi / 100.
    #[arg(long, default_value_t = 100.0)]
    pub dpi: f64,
}

/// PNG output shared by the data-writing subcommands: `--png FILE` alone
/// asks for the picture.
#[derive(Debug, Clone, Args)]
pub struct PngArgs {
    /// Also draw the result as a PNG here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    #[command(flatten)]
    pub style: PngStyleArgs,
}

/// `WxH` in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PngSize {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// What every sweep subcommand (`bifurcation`, `basin`, `regime`) takes
/// besides its grid and its outputs.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub periods: PeriodArgs,
    /// Largest period searched, 1 ..= samples / 2 (default 64, or samples / 2
    /// when fewer samples are taken).
    #[arg(long = "p-max")]
    pub p_max: Option<u32>,
    #[command(flatten)]
    pub params: ParamArgs,
    #[command(flatten)]
    pub steps: StepArgs,
    #[command(flatten)]
    pub png: PngArgs,
    #[command(flatten)]
    pub scale: ScaleArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// A sweep whose lanes all start from one (x0, y0) (`bifurcation`,
/// `regime`): the start, the Lyapunov exponent, and every sweep's flags.
#[derive(Debug, Clone, Args)]
pub struct StartSweepArgs {
    /// Add the largest Lyapunov exponent of each lane (a summary column, a
    /// regime layer).
    #[arg(long)]
    pub lyapunov: bool,
    /// Add each periodic lane's Floquet multipliers, at its orbit refined
    /// by Newton (summary columns mult1_re, mult1_im, mult2_re, mult2_im,
    /// mult_max, det, newton, residual, sequence; a regime layer).
    #[arg(long)]
    pub multipliers: bool,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// Flags of `devices`.
#[derive(Debug, Clone, Args)]
pub struct DevicesArgs {
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Flags of `equilibria`.
#[derive(Debug, Clone, Args)]
pub struct EquilibriaArgs {
    #[command(flatten)]
    pub params: StaticArgs,
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Which parameter the fold varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FoldVary {
    /// alpha* for the given mu_k and g1 (0.6765 at the default mu_k 0.05;
    /// the paper's 0.4955 is at --mu-k 0.1).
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
    pub params: StaticArgs,
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Flags of `energies`.
#[derive(Debug, Clone, Args)]
pub struct EnergiesArgs {
    #[command(flatten)]
    pub params: BeltArgs,
    #[command(flatten)]
    pub format: FormatArgs,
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
    /// Periods integrated before the written part starts (0: the orbit from
    /// its start, the approach included; the sweeps settle for 200).
    #[arg(long, default_value_t = 0)]
    pub transient: u32,
    /// Output CSV (t,x,y,mode).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub png: PngArgs,
}

/// The one swept parameter of `bifurcation` and `bifurcations`, and its values.
#[derive(Debug, Clone, Args)]
pub struct OneAxisArgs {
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
}

/// Flags of `bifurcation`.
#[derive(Debug, Clone, Args)]
pub struct BifurcationArgs {
    #[command(flatten)]
    pub axis: OneAxisArgs,
    /// Samples, .csv (<param>,lane,k,x,y,mode) or .npy (float64 rows; mode
    /// 0 slip+, 1 slip-, 2 stick).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Summary, .csv (<param>,lane,period,stick_fraction,above_fraction,stick_episodes,status)
    /// or .npy (status 0 ok, 1 lost_contact, 2 diverged; direction 0 up, 1 down).
    /// period 0: no period found up to --p-max (chaotic, longer, or the lane
    /// not ok); stick_fraction, above_fraction: shares of the sampled time
    /// stuck and with x' > v0; stick_episodes: entries into stick per
    /// forcing period (0.25: once every 4 periods). With --continuation a
    /// direction column (up, down) names the walk, rows sorted by the
    /// parameter within each direction.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Accumulate the samples into a WxH (parameter bin x x bin) count grid
    /// instead of keeping them: no per-sample output needed (a --png
    /// without --out samples.csv draws such a grid, at the PNG's size, at
    /// most a column per value).
    #[arg(long)]
    pub density: Option<PngSize>,
    /// Where the density grid goes (.npy, shape (H, W), x bins from low x).
    #[arg(long = "density-out", requires = "density")]
    pub density_out: Option<PathBuf>,
    /// x range of the density grid, A:B (wide enough for the attractors'
    /// samples up to f = 1.4).
    #[arg(long = "x-range", default_value = "-5:5", allow_hyphen_values = true, value_parser = super::parse_span)]
    pub x_range: (f64, f64),
    /// Walk the values, each started from the previous value's final state.
    #[arg(long, value_enum)]
    pub continuation: Option<ContinuationChoice>,
    /// Continuation runs walked in parallel (default: walks of 50 values).
    #[arg(long, requires = "continuation")]
    pub runs: Option<usize>,
    #[command(flatten)]
    pub run: StartSweepArgs,
}

/// Flags of `bifurcations`.
#[derive(Debug, Clone, Args)]
pub struct BifurcationsArgs {
    #[command(flatten)]
    pub axis: OneAxisArgs,
    /// The points found, .csv (<param>,kind,mechanism,period_before,period_after,
    /// mult_before,mult_after,sequence_before,sequence_after,bracket).
    #[arg(long)]
    pub out: PathBuf,
    /// Follow the attractor a continuation walk reaches (each value from
    /// the previous value's final state) instead of the one reached from
    /// the start at every value.
    #[arg(long, value_enum)]
    pub continuation: Option<WalkChoice>,
    /// Continuation runs (default: walks of 50 values).
    #[arg(long, requires = "continuation")]
    pub runs: Option<usize>,
    /// Width at which a bisection stops, relative to the value.
    #[arg(long = "rel-tol", default_value_t = 1e-7)]
    pub rel_tol: f64,
    #[command(flatten)]
    pub start: StartArgs,
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// The direction of one continuation walk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WalkChoice {
    /// Increasing values.
    Up,
    /// Decreasing values.
    Down,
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
    /// Basin CSV: x0,y0,label,period,stick_fraction,status.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Label table CSV: one row per attractor.
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// Basin metrics, .csv: basin entropy and boundary basin entropy (boxes
    /// of 5 x 5 cells), uncertainty exponent and its fit error (also
    /// printed under the table with --format table).
    #[arg(long)]
    pub metrics: Option<PathBuf>,
    /// Orbit matching tolerance, relative to the orbit size.
    #[arg(long = "match-tol", default_value_t = sdsweep::classify::labels::DEFAULT_MATCH_TOLERANCE)]
    pub match_tol: f64,
    #[command(flatten)]
    pub format: FormatArgs,
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// Flags of `atlas`.
#[derive(Debug, Clone, Args)]
pub struct AtlasArgs {
    /// The parameter and its values, `--vary f 0.36:0.38:21`; the start
    /// grid as `--vary x0 A:B:N --vary y0 A:B:N` (or --x A:B:N --y A:B:N).
    #[arg(long, num_args = 2, value_names = ["NAME", "A:B:N"], allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub vary: Vec<String>,
    /// Seeded random starts instead of a grid: K points in the box --x A:B by --y A:B.
    #[arg(long)]
    pub starts: Option<usize>,
    /// x0 range: A:B:N (a grid) or A:B (the box of --starts).
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<String>,
    /// x'0 range: A:B:N (a grid) or A:B (the box of --starts).
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    /// Seed of the random starts (SplitMix64).
    #[arg(long, default_value_t = 1, requires = "starts")]
    pub seed: u64,
    /// The atlas, .csv: <param>,attractor,label,kind,period,fraction,
    /// fraction_stderr,lanes,stick_fraction,sequence,mult_max,mult1_re,...,
    /// x_min,x_max,y_min,y_max,occupancy,points; one row per attractor per
    /// value, then its unsettled (-2) and lost (-1) shares.
    #[arg(long)]
    pub out: PathBuf,
    /// The attractors' Poincaré points, .npy: value,attractor,label,k,x,y.
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Basin metrics per value of a start grid, .csv: basin entropy,
    /// boundary basin entropy (boxes of 5 x 5 starts), uncertainty exponent.
    #[arg(long)]
    pub metrics: Option<PathBuf>,
    /// The bifurcation diagram of every attractor, coloured by id, .png
    /// (--png draws the basin fractions, stacked).
    #[arg(long = "diagram-png")]
    pub diagram_png: Option<PathBuf>,
    /// Orbit matching tolerance within one value, relative to the orbit size.
    #[arg(long = "match-tol", default_value_t = sdsweep::classify::labels::DEFAULT_MATCH_TOLERANCE)]
    pub match_tol: f64,
    /// Largest distance (max norm in x, x') between one attractor's
    /// descriptions at neighbouring values.
    #[arg(long = "match-distance", default_value_t = sdsweep::atlas::DEFAULT_MATCH_DISTANCE)]
    pub match_distance: f64,
    /// Order in which ids are given along the parameter.
    #[arg(long, value_enum, default_value_t = WalkChoice::Up)]
    pub direction: WalkChoice,
    #[command(flatten)]
    pub format: FormatArgs,
    #[command(flatten)]
    pub sweep: SweepArgs,
}

/// Flags of `regime`.
#[derive(Debug, Clone, Args)]
pub struct RegimeArgs {
    /// A swept parameter and its grid: `--vary f 0:1.4:100 --vary w 0.8:1.4:80`.
    #[arg(long, num_args = 2, value_names = ["PARAM", "A:B:N"], allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub vary: Vec<String>,
    /// Regime CSV: P1,P2,lane,period,stick_fraction,above_fraction,stick_episodes,status[,lyapunov]
    /// (the PNG is drawn from it; period 0: none found up to --p-max;
    /// stick_episodes per forcing period). --png r.png draws the period
    /// map and beside it r-stick_fraction.png, with --lyapunov
    /// r-lyapunov.png, with --multipliers r-mult_max.png.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: StartSweepArgs,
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
    /// x range of the grid, A:B (the stick region's extent at the paper's
    /// parameters, with a margin).
    #[arg(long = "x-range", default_value = "-3:3", allow_hyphen_values = true, value_parser = super::parse_span)]
    pub x_range: (f64, f64),
    /// Also locate every f in [0, F] where the region's shape changes.
    #[arg(long = "transitions-to", allow_negative_numbers = true)]
    pub transitions_to: Option<f64>,
    #[command(flatten)]
    pub format: FormatArgs,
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
    /// The adapter: a backend (`vulkan`, `gl`, ...), a name as `sdsweep
    /// devices` lists it, or part of one (case-insensitive).
    #[arg(long)]
    pub adapter: Option<String>,
    #[command(flatten)]
    pub style: PngStyleArgs,
    /// Write every row of every table (about 50 MB in all): by default a
    /// table of more than 6000 rows (trajectories, sample sets) holds every
    /// k-th row, marked so in index.md; the pictures use every row either way.
    #[arg(long)]
    pub whole_tables: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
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
    /// Lanes on the GPU (f evenly in [0.3, 0.5]) [default: 1048576 on a
    /// discrete, integrated or virtual GPU, 8192 on a CPU adapter
    /// (lavapipe) or one of unknown type]
    #[arg(long = "gpu-lanes")]
    pub gpu_lanes: Option<usize>,
    /// Lanes on the CPU reference.
    #[arg(long = "cpu-lanes", default_value_t = 512)]
    pub cpu_lanes: usize,
    #[command(flatten)]
    pub periods: PeriodArgs,
    /// RK4 steps per period.
    #[arg(long = "steps-per-period", default_value_t = Schedule::default().steps_per_period)]
    pub steps_per_period: u32,
    #[command(flatten)]
    pub format: FormatArgs,
    /// The old spelling of --format json.
    #[arg(long, hide = true, conflicts_with = "format")]
    pub json: bool,
    /// Skip the GPU.
    #[arg(long = "cpu-only")]
    pub cpu_only: bool,
    /// The adapter: a backend (`vulkan`, `gl`, ...), a name as `sdsweep
    /// devices` lists it, or part of one (case-insensitive).
    #[arg(long)]
    pub adapter: Option<String>,
}
