//! What the test files share: the GPU context (one per process, a loud
//! skip without an adapter, a failure instead under SDSWEEP_REQUIRE_GPU=1),
//! the paper's sweeps, lane comparisons, and running the binary
//! ([`binary`]).

#![allow(dead_code)]

pub mod binary;
pub mod markdown;
pub mod png;

use sdsweep::gpu::{self, GpuContext};
use sdsweep::integrate::{LaneResult, Schedule};
use sdsweep::model::{Mode, Param, Params, normal_force};
use sdsweep::sweep::{Axis, AxisValues, Precision, SweepSpec};
use std::sync::Arc;

/// The paper's start (x, x') = (0.12, 0.01).
pub const FIG12_START: (f64, f64) = (0.12, 0.01);

/// Points XDG_RUNTIME_DIR at a private directory where it is unset
/// (lavapipe warns otherwise): the library's own per-user directory, so
/// test processes leave no directory each behind.
pub fn quiet_lavapipe() {
    sdsweep::gpu::ensure_runtime_dir();
}

/// The shared context, or `None` (after a loud skip line) without an
/// adapter; panics instead under SDSWEEP_REQUIRE_GPU=1.
pub fn context(test: &str) -> Option<Arc<GpuContext>> {
    quiet_lavapipe();
    match GpuContext::shared() {
        Ok(ctx) => Some(ctx),
        Err(e) if gpu::require_gpu() => panic!("{test}: SDSWEEP_REQUIRE_GPU=1 but {e}"),
        Err(e) => {
            eprintln!("SKIPPED {test}: {e} (set SDSWEEP_REQUIRE_GPU=1 to fail instead)");
            None
        }
    }
}

/// The precisions this adapter runs: f32, and f64 where it has SHADER_F64.
pub fn precisions(ctx: &GpuContext, test: &str) -> Vec<Precision> {
    if ctx.supports_f64() {
        vec![Precision::F32, Precision::F64]
    } else {
        eprintln!(
            "SKIPPED f64 part of {test}: {} has no SHADER_F64",
            ctx.describe()
        );
        vec![Precision::F32]
    }
}

/// `n` values from `a` to `b`: inclusive of `b`, or stopping one step short.
pub fn grid(a: f64, b: f64, n: usize, inclusive: bool) -> Vec<f64> {
    let d = if inclusive { (n - 1) as f64 } else { n as f64 };
    (0..n).map(|i| a + (b - a) * i as f64 / d).collect()
}

/// Share of the n x n cells over x0 in [-2, 2], y0 in [-1.5, v0) whose label
/// class (pure slip or stick-slip) on `engine` agrees with the closed-form
/// chi_s (Params::unforced(v0)), cells cut by the chi_s boundary excepted;
/// and the map.
pub fn unforced_basin_agreement(
    engine: &dyn sdsweep::sweep::LaneEngine,
    precision: Precision,
    v0: f64,
    n: usize,
    sched: sdsweep::integrate::Schedule,
) -> (f64, sdsweep::sweep::maps::BasinMap) {
    use sdsweep::classify::labels::{AttractorKind, DEFAULT_MATCH_TOLERANCE};
    let p = sdsweep::model::Params::unforced(v0);
    let e = sdsweep::analysis::energies(&p).expect("energies");
    let xs = grid(-2.0, 2.0, n, true);
    let ys = grid(-1.5, v0, n, false);
    let (dx, dy) = (xs[1] - xs[0], ys[1] - ys[0]);
    let spec = sdsweep::sweep::maps::BasinSpec {
        params: p,
        x: xs.clone(),
        y: ys.clone(),
        schedule: sched,
        p_max: sdsweep::classify::DEFAULT_P_MAX,
        match_tol: DEFAULT_MATCH_TOLERANCE,
    };
    let map = sdsweep::sweep::maps::basin_map(engine, &spec, precision, 1 << 20, |_| {})
        .expect("basin map");
    let (mut agree, mut counted) = (0usize, 0usize);
    for (j, &y) in ys.iter().enumerate() {
        for (i, &x) in xs.iter().enumerate() {
            let inside = |x: f64, y: f64| e.contains_pure_slip(&p, x, y);
            let corners = [
                inside(x - dx / 2.0, y - dy / 2.0),
                inside(x + dx / 2.0, y - dy / 2.0),
                inside(x - dx / 2.0, y + dy / 2.0),
                inside(x + dx / 2.0, y + dy / 2.0),
                inside(x, y),
            ];
            if corners.iter().any(|&c| c != corners[0]) {
                continue; // cut by the boundary
            }
            let label = map.labelling.labels[i + n * j];
            assert!(label >= 0, "cell ({x}, {y}) lost");
            let kind = map.labelling.attractors[label as usize].kind;
            counted += 1;
            if (kind == AttractorKind::PureSlipLevelSets) == corners[0] {
                agree += 1;
            }
        }
    }
    (agree as f64 / counted as f64, map)
}

/// Runs the `sdsweep` binary with `args` and extra environment `env`, lavapipe
/// quieted through a private XDG_RUNTIME_DIR.
pub fn run_binary<S: AsRef<std::ffi::OsStr>>(
    args: &[S],
    env: &[(&str, &str)],
) -> std::process::Output {
    quiet_lavapipe();
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_sdsweep"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the sdsweep binary runs")
}

/// A fresh empty directory for one test: `<tmp>/sdsweep-<tag>-<pid>-<name>`.
pub fn scratch(tag: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sdsweep-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch directory");
    d
}

/// Four lanes over the start velocity x'0 = 0.5, 3, 4, 6 with g1 < alpha:
/// fn(x) turns negative for |x| beyond ~2.4 while fn(0) > 0, and the fast
/// starts carry the mass there (lost contact); the slow one stays.
pub fn lost_contact_spec() -> SweepSpec {
    let base = Params {
        alpha: 0.5,
        g1: 0.3,
        ..Params::fig12(0.0)
    };
    let spec = SweepSpec {
        base,
        start: (0.0, 0.0),
        axes: vec![AxisValues {
            axis: Axis::Y0,
            values: vec![0.5, 3.0, 4.0, 6.0],
        }],
        starts: None,
        tangents: None,
        lyapunov: false,
        schedule: Schedule::new(200, 5, 10),
    };
    spec.validate().expect("fn(x0) > 0 at every start");
    assert!(normal_force(&base, 0.0) > 0.0);
    spec
}

/// Fig. 12 lanes over (x0, f): every start in `starts` (x'0 as the paper's)
/// for every forcing amplitude in `fs`, x0 the fast axis.
pub fn start_by_f_spec(
    starts: &[f64],
    fs: &[f64],
    schedule: Schedule,
    lyapunov: bool,
) -> SweepSpec {
    SweepSpec {
        base: Params::fig12(0.0),
        start: FIG12_START,
        axes: vec![
            AxisValues {
                axis: Axis::X0,
                values: starts.to_vec(),
            },
            AxisValues {
                axis: Axis::Param(Param::F),
                values: fs.to_vec(),
            },
        ],
        starts: None,
        tangents: None,
        lyapunov,
        schedule,
    }
}

/// The Fig. 12 periodic cases: (f, period) as the f64 reference gives them.
pub const FIG12_PERIODIC: [(f64, u32); 4] = [(0.06, 1), (0.35, 2), (0.372, 4), (1.3, 1)];

/// The Fig. 12 parameters with f over `fs`, from the paper's start.
pub fn fig12_sweep(fs: &[f64], sched: Schedule) -> SweepSpec {
    SweepSpec::one_param(
        Params::fig12(0.0),
        FIG12_START,
        Param::F,
        fs.to_vec(),
        sched,
    )
}

/// Largest distance between two sampled orbits, index by index, or after the
/// cyclic shift (up to the period) that matches them best.
pub fn orbit_distance(a: &LaneResult, b: &LaneResult, p: u32) -> f64 {
    let n = a.samples.len().min(b.samples.len());
    let dist = |shift: usize| {
        (0..n.saturating_sub(shift))
            .map(|i| {
                let (s, t) = (&a.samples[i + shift], &b.samples[i]);
                (s.x - t.x).abs().max((s.y - t.y).abs())
            })
            .fold(0.0f64, f64::max)
    };
    (0..p.max(1) as usize)
        .map(dist)
        .fold(f64::INFINITY, f64::min)
}

/// Runs a 32-lane Fig. 12 f sweep on `engine` in every precision the
/// context has, and checks each with [`assert_stick_exact`] (v0 = 0.2 in the
/// lane float).
pub fn check_stick_exact_on(ctx: &GpuContext, engine: &sdsweep::gpu::GpuEngine, test: &str) {
    let fs: Vec<f64> = (0..32).map(|i| 0.02 + 0.025 * i as f64).collect();
    let spec = fig12_sweep(&fs, Schedule::new(64, 20, 40));
    for precision in precisions(ctx, test) {
        let res = sdsweep::sweep::LaneEngine::run(engine, &spec, 0..spec.lanes(), precision)
            .expect("gpu run");
        let v0 = match precision {
            Precision::F32 => f64::from(0.2f32),
            Precision::F64 => 0.2,
        };
        assert_stick_exact(&res, v0, precision.name());
    }
}

/// Checks that every stuck sample and stuck final state of `res` has x'
/// equal to `v0` bit for bit, and that stick times lie in the sampled time;
/// returns how many stuck states were seen.
pub fn assert_stick_exact(res: &[LaneResult], v0: f64, what: &str) -> usize {
    let mut stuck = 0;
    for r in res {
        let states = r
            .samples
            .iter()
            .map(|s| (s.mode, s.y))
            .chain([(r.final_state.mode, r.final_state.y)]);
        for (mode, y) in states {
            if mode == Mode::Stick {
                stuck += 1;
                assert_eq!(
                    y.to_bits(),
                    v0.to_bits(),
                    "stuck sample with y = {y:e} != v0 ({what})"
                );
            }
        }
        assert!(
            r.stats.stick_time >= 0.0 && r.stats.stick_time <= r.stats.sampled_time * (1.0 + 1e-6)
        );
    }
    eprintln!("  {stuck} stuck samples, all with y == v0 exactly ({what})");
    assert!(
        stuck > 0,
        "no sample taken while stuck; the test sees nothing ({what})"
    );
    stuck
}

/// Every number of a lane's result as bits, lane after lane: samples
/// (k, x, y, mode), time shares, final state, Lyapunov exponent and last
/// stick segment. Equal vectors mean byte-identical lanes.
pub fn lane_bits(r: &[LaneResult]) -> Vec<u64> {
    r.iter()
        .flat_map(|l| {
            let s = &l.stats;
            let f = &l.final_state;
            let mut v = vec![
                s.stick_time.to_bits(),
                s.above_time.to_bits(),
                s.sampled_time.to_bits(),
                s.stick_episodes,
                f.x.to_bits(),
                f.y.to_bits(),
                f.mode as u64,
                f.period,
                u64::from(f.step),
                f.status as u64,
                l.lyapunov.map_or(u64::MAX, f64::to_bits),
            ];
            let (a, b) = l.last_stick.unwrap_or((f64::NAN, f64::NAN));
            v.extend([a.to_bits(), b.to_bits(), l.samples.len() as u64]);
            v.extend(
                l.samples
                    .iter()
                    .flat_map(|s| [s.k, s.x.to_bits(), s.y.to_bits(), s.mode as u64]),
            );
            v
        })
        .collect()
}

/// The first lane where two runs differ, for a failure message.
pub fn first_difference(a: &[LaneResult], b: &[LaneResult]) -> Option<usize> {
    (0..a.len().max(b.len())).find(|&i| {
        a.get(i).map(|l| lane_bits(std::slice::from_ref(l)))
            != b.get(i).map(|l| lane_bits(std::slice::from_ref(l)))
    })
}
