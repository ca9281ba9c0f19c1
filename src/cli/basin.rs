//! `sdsweep basin`: the start grid checked into a [`BasinSpec`], its lanes
//! run through the library's chunk loop ([`sdsweep::run::run_basin`]:
//! chunks, --run-dir, --resume), the map written and its basin fractions
//! printed.

use super::commands::{check_csv, describe_params, emit};
use super::sweeps::start;
use super::*;
use sdsweep::atlas::ValueMetrics;
use sdsweep::output::AtomicFile;
use sdsweep::plot;
use sdsweep::sweep::maps::BasinSpec;

/// `basin`.
pub fn basin(a: &BasinArgs) -> Result<(), CliError> {
    let spec = basin_spec(a)?;
    let sweep = spec.sweep();
    if a.sweep.scale.shard.is_some() {
        return Err(CliError::Input(
            "--shard: a basin's labels are numbered over the whole grid, so shards' labels would not agree; allowed: the whole grid, with --run-dir DIR to survive a kill"
                .into(),
        ));
    }
    // The labeller reads every lane's samples.
    let chunk = a.sweep.scale.chunk(&sweep, true)?;
    for (flag, path) in [
        ("--out", &a.out),
        ("--labels", &a.labels),
        ("--metrics", &a.metrics),
    ] {
        if let Some(p) = path {
            check_csv(p, flag)?;
        }
    }
    let plot_opts = a.sweep.png.options()?;
    let named = [
        ("--out", a.out.as_deref()),
        ("--labels", a.labels.as_deref()),
        ("--metrics", a.metrics.as_deref()),
        ("--png", a.sweep.png.png.as_deref()),
    ];
    let running = start(&named, &a.sweep.engine)?;
    let outputs: Vec<&std::path::Path> = named.iter().filter_map(|n| n.1).collect();
    let ran = running.chunks(&a.sweep, chunk, &outputs, |job| {
        sdsweep::run::run_basin(&spec, job)
    })?;
    let Some((map, done)) = ran else {
        return Ok(());
    };
    if let Some(path) = &a.out {
        sdsweep::run::write_basin_csv(path, &map)?;
    }
    let rows = map.labelling.table();
    let metrics = ValueMetrics::of(&map.labelling.labels, map.x.len(), map.y.len());
    if let Some(path) = &a.metrics {
        sdsweep::run::write_basin_metrics(path, &metrics)?;
    }
    if let Some(path) = &a.labels {
        let text = super::report::render(&rows, report::Format::Csv).map_err(CliError::runtime)?;
        AtomicFile::write_all(path, text.as_bytes()).map_err(CliError::runtime)?;
    }
    if let Some(png) = &a.sweep.png.png {
        let legend: Vec<(i32, String)> = rows.iter().map(|r| (r.label, r.name.clone())).collect();
        let picture = plot::BasinMap {
            x_values: &map.x,
            y_values: &map.y,
            labels: &map.labelling.labels,
            legend: &legend,
        };
        let title = format!(
            "basins of attraction, {}",
            describe_params(&spec.params, &[])
        );
        plot::basin(png, &plot_opts, &title, &picture).map_err(CliError::runtime)?;
    }
    let run = super::commands::RunInfo {
        lane_steps: done.computed as u64 * sweep.schedule.total_steps(),
        lanes: done.counts(),
        ..super::commands::RunInfo::of("basin", &sweep)
    };
    running.commit(&run, &outputs, Some(done))?;
    emit(&rows, a.format.format)?;
    if a.format.format == report::Format::Table {
        println!("\n{}", metrics_report(&metrics));
    }
    Ok(())
}

/// The metrics as the printed report says them, one line each.
pub(super) fn metrics_report(m: &ValueMetrics) -> String {
    let entropy = match &m.entropy {
        Ok(e) => format!(
            "basin entropy {:.4}, boundary basin entropy {:.4} ({} boxes of {} x {} cells, {} on a boundary; above ln 2 = 0.6931 the boundary is fractal)",
            e.entropy, e.boundary_entropy, e.boxes, e.box_cells, e.box_cells, e.boundary_boxes
        ),
        Err(why) => format!("basin entropy: none ({why})"),
    };
    let uncertainty = match &m.uncertainty {
        Ok(u) => format!(
            "uncertainty exponent {:.4} +- {:.4} (fit over eps = {}..{} cells; 1 for a smooth boundary, below 1 for a fractal one)",
            u.exponent,
            u.stderr,
            u.eps_cells.first().copied().unwrap_or(0),
            u.eps_cells.last().copied().unwrap_or(0)
        ),
        Err(why) => format!("uncertainty exponent: none ({why})"),
    };
    format!("{entropy}\n{uncertainty}")
}

/// A basin's flags, checked: the grid (its size first: every cell's label
/// and summary are held until the labels are final), the schedule, the
/// tolerances.
fn basin_spec(a: &BasinArgs) -> Result<BasinSpec, CliError> {
    let (gx, gy) = a.grids()?;
    let cells = check_grid_lanes("basin --x by --y", gx.n, gy.n)?;
    limits::check_host_bytes(
        &format!("basin {} x {}", gx.n, gy.n),
        cells,
        limits::BASIN_BYTES_PER_LANE,
        "cells",
    )
    .map_err(CliError::input)?;
    let x = gx.values("--x")?;
    let y = gy.values("--y")?;
    let p_max = a.sweep.p_max()?;
    if !(a.match_tol.is_finite() && a.match_tol > 0.0) {
        return Err(CliError::Input(format!(
            "--match-tol = {}; allowed: a finite tolerance > 0",
            a.match_tol
        )));
    }
    let spec = BasinSpec {
        params: a.sweep.params.params(),
        x,
        y,
        schedule: a.sweep.schedule(),
        p_max,
        match_tol: a.match_tol,
    };
    validate_spec(&spec.sweep(), &a.sweep.steps)?;
    Ok(spec)
}
