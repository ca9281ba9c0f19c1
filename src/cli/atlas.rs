//! `sdsweep atlas`: the flags checked into an [`AtlasSpec`], its lanes run
//! through the library's chunk loop ([`sdsweep::run::run_atlas`]: chunks,
//! --run-dir, --resume, --shard over values), the atlas and its files
//! written, a table of its attractors printed.

use super::commands::{RunInfo, check_csv, describe_params, emit};
use super::sweeps::start;
use super::*;
use sdsweep::atlas::{Atlas, AtlasSpec, Direction, Starts, pictures};
use serde::Serialize;
use std::path::Path;

/// `atlas`.
pub fn atlas(a: &AtlasArgs) -> Result<(), CliError> {
    let spec = atlas_spec(a)?;
    let sweep = spec.sweep();
    let values = a.sweep.scale.lanes(spec.values.len());
    if values.is_empty() {
        return Err(CliError::Input(format!(
            "--shard {}: no values of the {} fall in it; allowed: at most as many shards as values",
            a.sweep
                .scale
                .shard
                .map_or(String::new(), |s| format!("{}/{}", s.index, s.count)),
            spec.values.len()
        )));
    }
    let chunk = a.sweep.scale.chunk(&sweep, true)?;
    check_csv(&a.out, "--out")?;
    if let Some(p) = &a.metrics {
        check_csv(p, "--metrics")?;
    }
    if let Some(p) = &a.points {
        sdsweep::output::check_output_path("--points", p, &["npy"], "a .npy file")
            .map_err(CliError::input)?;
    }
    if let Some(p) = &a.diagram_png {
        sdsweep::output::check_output_path("--diagram-png", p, &["png"], "a .png file")
            .map_err(CliError::input)?;
    }
    let plot_opts = a.sweep.png.options()?;
    let named = [
        ("--out", Some(a.out.as_path())),
        ("--points", a.points.as_deref()),
        ("--metrics", a.metrics.as_deref()),
        ("--png", a.sweep.png.png.as_deref()),
        ("--diagram-png", a.diagram_png.as_deref()),
    ];
    let running = start(&named, &a.sweep.engine)?;
    let outputs: Vec<&Path> = named.iter().filter_map(|n| n.1).collect();
    let ran = running.chunks(&a.sweep, chunk, &outputs, |job| {
        sdsweep::run::run_atlas(&spec, values.clone(), job)
    })?;
    let Some((atlas, done)) = ran else {
        return Ok(());
    };
    sdsweep::run::write_atlas_csv(&a.out, &atlas)?;
    if let Some(p) = &a.points {
        sdsweep::run::write_atlas_points(p, &atlas)?;
    }
    if let Some(p) = &a.metrics {
        sdsweep::run::write_atlas_metrics(p, &atlas)?;
    }
    let title = format!(
        "attractor atlas over {}, {}",
        spec.param.name(),
        describe_params(&spec.params, &[spec.param])
    );
    if let Some(p) = &a.sweep.png.png {
        pictures::fractions(p, &plot_opts, &title, &atlas).map_err(CliError::runtime)?;
    }
    if let Some(p) = &a.diagram_png {
        pictures::diagram(p, &plot_opts, &title, &atlas).map_err(CliError::runtime)?;
    }
    let run = RunInfo {
        lane_steps: done.computed as u64 * sweep.schedule.total_steps(),
        lanes: done.counts(),
        shard: a.sweep.scale.shard,
        atlas: Some(&spec),
        ..RunInfo::of("atlas", &sweep)
    };
    running.commit(&run, &outputs, Some(done))?;
    emit(&table(&atlas), a.format.format)
}

/// One printed row: an attractor at a value, or a value's unsettled or
/// lost share.
#[derive(Serialize)]
struct Row {
    value: f64,
    attractor: i32,
    kind: &'static str,
    period: u32,
    fraction: f64,
    stderr: f64,
    mult_max: Option<f64>,
    sequence: String,
}

fn table(atlas: &Atlas) -> Vec<Row> {
    let mut rows = Vec::new();
    for v in &atlas.values {
        for a in &v.attractors {
            let (fraction, stderr) = a.fraction(v.lanes);
            rows.push(Row {
                value: v.value,
                attractor: a.id,
                kind: sdsweep::atlas::pictures::kind_word(a.kind),
                period: a.period,
                fraction,
                stderr,
                mult_max: a.stability.as_ref().map(|s| s.mult_max),
                sequence: a
                    .stability
                    .as_ref()
                    .map_or(String::new(), |s| s.sequence.clone()),
            });
        }
        for (id, kind, n) in [(-2, "unsettled", v.unsettled), (-1, "lost", v.lost)] {
            if n > 0 {
                let (fraction, stderr) = sdsweep::atlas::share(n, v.lanes);
                rows.push(Row {
                    value: v.value,
                    attractor: id,
                    kind,
                    period: 0,
                    fraction,
                    stderr,
                    mult_max: None,
                    sequence: String::new(),
                });
            }
        }
    }
    rows
}

/// The atlas's flags, checked: the parameter's values and the starts
/// (their count first), the schedule, the tolerances.
fn atlas_spec(a: &AtlasArgs) -> Result<AtlasSpec, CliError> {
    let (param, values, starts) = parse_axes(a)?;
    let k = starts.len();
    check_grid_lanes("atlas values by starts", values.len(), k)?;
    limits::check_host_bytes(
        &format!("atlas starts ({k} per value)"),
        k as u64,
        limits::BASIN_BYTES_PER_LANE,
        "starts",
    )
    .map_err(CliError::input)?;
    for (flag, v) in [
        ("--match-tol", a.match_tol),
        ("--match-distance", a.match_distance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Input(format!(
                "{flag} = {v}; allowed: a finite tolerance > 0"
            )));
        }
    }
    let spec = AtlasSpec {
        params: a.sweep.params.params(),
        param,
        values,
        starts,
        schedule: a.sweep.schedule(),
        p_max: a.sweep.p_max()?,
        match_tol: a.match_tol,
        match_distance: a.match_distance,
        direction: match a.direction {
            WalkChoice::Up => Direction::Up,
            WalkChoice::Down => Direction::Down,
        },
    };
    validate_spec(&spec.sweep(), &a.sweep.steps)?;
    Ok(spec)
}

/// The parameter and its values, and the starts: a grid (--vary x0/y0 or
/// --x/--y A:B:N) or --starts K in the box --x A:B by --y A:B.
fn parse_axes(a: &AtlasArgs) -> Result<(Param, Vec<f64>, Starts), CliError> {
    let mut param: Option<(Param, Vec<f64>)> = None;
    let mut grid: [Option<Vec<f64>>; 2] = [None, None];
    for pair in a.vary.chunks(2) {
        let (name, range) = (&pair[0], &pair[1]);
        let g: GridRange = range
            .parse()
            .map_err(|e: String| CliError::Input(format!("--vary {name} {e}")))?;
        let values = g.values(&format!("--vary {name}"))?;
        let slot = match name.as_str() {
            "x0" => &mut grid[0],
            "y0" => &mut grid[1],
            _ => {
                let p = Param::parse(name).ok_or_else(|| {
                    CliError::Input(format!(
                        "--vary {name}: unknown parameter; allowed: alpha, g1, mu-s, mu-k, v0, c, f, w (and x0, y0 for the start grid)"
                    ))
                })?;
                if param.replace((p, values)).is_some() {
                    return Err(CliError::Input(
                        "--vary: two parameters given; allowed: one parameter (and the x0, y0 start grid)"
                            .into(),
                    ));
                }
                continue;
            }
        };
        if slot.replace(values).is_some() {
            return Err(CliError::Input(format!(
                "--vary {name} twice; allowed: once"
            )));
        }
    }
    let Some((param, values)) = param else {
        return Err(CliError::Input(
            "atlas needs the parameter to vary; allowed: --vary P A:B:N (P one of alpha, g1, mu-s, mu-k, v0, c, f, w)"
                .into(),
        ));
    };
    let starts = match a.starts {
        Some(count) => random_starts(a, count, &grid)?,
        None => grid_starts(a, grid)?,
    };
    Ok((param, values, starts))
}

fn random_starts(
    a: &AtlasArgs,
    count: usize,
    grid: &[Option<Vec<f64>>; 2],
) -> Result<Starts, CliError> {
    if grid.iter().any(Option::is_some) {
        return Err(CliError::Input(
            "--starts and --vary x0/y0: random starts and a grid given together; allowed: one of them"
                .into(),
        ));
    }
    if count == 0 {
        return Err(CliError::Input("--starts 0; allowed: K >= 1".into()));
    }
    let span = |flag: &str, v: &Option<String>| -> Result<(f64, f64), CliError> {
        let s = v.as_deref().ok_or_else(|| {
            CliError::Input(format!("--starts needs the box: {flag} A:B is missing"))
        })?;
        parse_span(s).map_err(|e| CliError::Input(format!("{flag} {e}")))
    };
    Ok(Starts::Random {
        count,
        x: span("--x", &a.x)?,
        y: span("--y", &a.y)?,
        seed: a.seed,
    })
}

fn grid_starts(a: &AtlasArgs, grid: [Option<Vec<f64>>; 2]) -> Result<Starts, CliError> {
    let [gx, gy] = grid;
    let short = |flag: &str, v: &Option<String>| -> Result<Option<Vec<f64>>, CliError> {
        v.as_deref()
            .map(|s| {
                let g: GridRange = s
                    .parse()
                    .map_err(|e: String| CliError::Input(format!("{flag} {e}")))?;
                g.values(flag)
            })
            .transpose()
    };
    let pick = |vary: Option<Vec<f64>>, flag: &str, given: &Option<String>, name: &str| match (
        vary,
        short(flag, given)?,
    ) {
        (Some(_), Some(_)) => Err(CliError::Input(format!(
            "--vary {name} and {flag}: the {name} grid given twice; allowed: one of them"
        ))),
        (Some(v), None) | (None, Some(v)) => Ok(v),
        (None, None) => Err(CliError::Input(format!(
            "atlas needs its starts; allowed: a grid, --vary x0 A:B:N --vary y0 A:B:N (or --x A:B:N --y A:B:N), or --starts K --x A:B --y A:B [--seed S] ({name} is missing)"
        ))),
    };
    Ok(Starts::Grid {
        x: pick(gx, "--x", &a.x, "x0")?,
        y: pick(gy, "--y", &a.y, "y0")?,
    })
}
