//! `bifurcations` and `--multipliers` through the binary: the points and
//! the summary columns as the library computes them, the same bytes however
//! the lanes are chunked, and one clear line for bad input.

mod common;

use common::binary::{Cli, assert_bad_input};
use common::scratch;
use sdsweep::integrate::Schedule;
use sdsweep::model::Params;
use sdsweep::output::rows::CsvRows;
use sdsweep::stability::{NewtonOptions, Seed, floquet};
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision};

/// Every row of a CSV as (column name -> cell) lookups.
fn table(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let t = CsvRows::open(path).expect("a CSV");
    let names = t.names().to_vec();
    let rows = t
        .rows()
        .map(|r| {
            let r = r.expect("a row");
            (0..names.len())
                .map(|c| r.get(c).unwrap_or("").to_string())
                .collect()
        })
        .collect();
    (names, rows)
}

fn col(names: &[String], name: &str) -> usize {
    names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name} in {names:?}"))
}

#[test]
fn bifurcations_writes_the_points_the_library_locates() {
    let dir = scratch("cli-stability", "points");
    let out = dir.join("points.csv");
    let png = dir.join("points.png");
    let cli = Cli::new("bifurcations")
        .args(&["--vary", "f", "0.10:0.36:261", "--backend", "cpu"])
        .schedule(300, 64, 500)
        .path("--out", &out)
        .path("--png", &png);
    cli.run_ok();
    let (names, rows) = table(&out);
    assert_eq!(
        names,
        [
            "f",
            "kind",
            "mechanism",
            "period_before",
            "period_after",
            "mult_before",
            "mult_after",
            "sequence_before",
            "sequence_after",
            "bracket"
        ]
    );
    let found = |kind: &str, near: f64, within: f64| {
        rows.iter()
            .find(|r| r[1] == kind && (r[0].parse::<f64>().unwrap() - near).abs() <= within)
            .unwrap_or_else(|| panic!("no {kind} near {near} in {rows:?}"))
            .clone()
    };
    let c = found("crossing_onset", 0.12004, 1e-6);
    assert_eq!(c[2], "basin_switch");
    let e = found("stick_end", 0.1595, 1e-3);
    assert_eq!((e[3].as_str(), e[4].as_str()), ("1", "1"));
    let d = found("period_doubling", 0.34226, 1e-4);
    let (mb, ma): (f64, f64) = (d[5].parse().unwrap(), d[6].parse().unwrap());
    assert!(mb > -1.0 && ma < -1.0, "{d:?}");
    assert!(d[7].contains("slip+"), "the sequence is written: {d:?}");
    for r in &rows {
        assert!(r[9].parse::<f64>().unwrap() <= 1e-7 * 0.37, "bracket {r:?}");
    }
    assert!(png.exists() && dir.join("points.csv.manifest.json").exists());
}

#[test]
fn bifurcations_refuses_bad_input_in_one_line() {
    let dir = scratch("cli-stability", "bad");
    let out = dir.join("p.csv");
    let o = out.to_str().unwrap();
    let base = ["bifurcations", "--backend", "cpu", "--out", o];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    assert_bad_input(
        &with(&["--vary", "f", "0.1:0.1:1"]),
        "allowed: 2 or more",
        &dir,
    );
    assert_bad_input(&with(&["--vary", "q", "0:1:4"]), "--vary q", &dir);
    assert_bad_input(
        &with(&["--vary", "f", "0:1:4", "--rel-tol", "0"]),
        "--rel-tol",
        &dir,
    );
    assert_bad_input(
        &with(&["--vary", "f", "0:1:4", "--shard", "1/2"]),
        "--shard",
        &dir,
    );
    let txt = dir.join("p.txt");
    let args = [
        "bifurcations",
        "--vary",
        "f",
        "0:1:4",
        "--out",
        txt.to_str().unwrap(),
    ];
    assert_bad_input(&args, "--out", &dir);
}

/// The 24-lane f sweep with multipliers the invariance tests cut.
fn multiplier_sweep() -> Cli {
    Cli::new("bifurcation")
        .args(&[
            "--vary",
            "f",
            "0.04:1.3:24",
            "--backend",
            "cpu",
            "--multipliers",
        ])
        .schedule(200, 32, 300)
}

/// Its summary, chunked `chunk` lanes at a time (0: the default).
fn multiplier_summary(dir: &std::path::Path, chunk: usize) -> Vec<u8> {
    let out = dir.join(format!("s{chunk}.csv"));
    let mut cli = multiplier_sweep().path("--summary", &out);
    if chunk > 0 {
        cli = cli.flag("--chunk-lanes", chunk);
    }
    cli.run_ok();
    std::fs::read(&out).expect("the summary")
}

#[test]
fn multiplier_columns_hold_the_librarys_floquet_data_whatever_the_chunks() {
    let dir = scratch("cli-stability", "mult");
    let whole = multiplier_summary(&dir, 0);
    for chunk in [1, 5, 7] {
        assert!(
            multiplier_summary(&dir, chunk) == whole,
            "--chunk-lanes {chunk} changed the summary bytes"
        );
    }
    let (names, rows) = table(&dir.join("s0.csv"));
    let [period, m1, m2, max, det, newton, seq] = [
        "period", "mult1_re", "mult2_re", "mult_max", "det", "newton", "sequence",
    ]
    .map(|n| col(&names, n));
    let mut periodic = 0;
    for r in &rows {
        let f: f64 = r[0].parse().unwrap();
        if r[period] == "0" || r[period].is_empty() {
            assert!(r[m1].is_empty() && r[newton].is_empty(), "f = {f}: {r:?}");
            continue;
        }
        periodic += 1;
        assert_eq!(r[newton], "converged", "f = {f}");
        // The library's refinement of the same lane's orbit, on the
        // reference: the same numbers (the CLI's engine is the CPU path).
        let p = Params::fig12(f);
        let sched = Schedule::new(300, 200, 32);
        let lane = sdsweep::sweep::SweepSpec::one_param(
            Params::fig12(0.0),
            (0.12, 0.01),
            sdsweep::model::Param::F,
            vec![f],
            sched,
        );
        let res = CpuEngine
            .run(&lane, 0..1, Precision::F64)
            .unwrap()
            .remove(0);
        let last = res.samples.last().unwrap();
        let seed = Seed {
            params: p,
            point: (last.x, last.y),
            mode: last.mode,
            period: r[period].parse().unwrap(),
        };
        let q = floquet(
            &CpuEngine,
            Precision::F64,
            &sched,
            &[seed],
            &NewtonOptions::for_precision(Precision::F64),
        )
        .unwrap()
        .remove(0)
        .unwrap();
        let num = |c: usize| r[c].parse::<f64>().unwrap();
        assert_eq!(num(m1), q.multipliers[0].re, "f = {f}");
        assert_eq!(num(m2), q.multipliers[1].re, "f = {f}");
        assert_eq!(num(max), q.mult_max(), "f = {f}");
        assert_eq!(num(det), q.det(), "f = {f}");
        assert_eq!(r[seq], q.sequence.to_string(), "f = {f}");
    }
    assert!(periodic >= 8, "{periodic} periodic lanes");
}

#[test]
fn multipliers_need_a_summary() {
    let dir = scratch("cli-stability", "mult-bad");
    let out = dir.join("s.csv");
    let o = out.to_str().unwrap();
    assert_bad_input(
        &[
            "bifurcation",
            "--vary",
            "f",
            "0:1:4",
            "--multipliers",
            "--out",
            o,
        ],
        "--summary",
        &dir,
    );
}

#[test]
fn a_continuation_walk_writes_each_values_multipliers() {
    let dir = scratch("cli-stability", "mult-walk");
    let out = dir.join("walk.csv");
    Cli::new("bifurcation")
        .args(&[
            "--vary",
            "f",
            "0.30:0.36:13",
            "--backend",
            "cpu",
            "--multipliers",
        ])
        .args(&["--continuation", "both", "--runs", "1"])
        .schedule(200, 32, 300)
        .path("--summary", &out)
        .run_ok();
    let (names, rows) = table(&out);
    let [period, direction, newton, max] =
        ["period", "direction", "newton", "mult_max"].map(|n| col(&names, n));
    assert_eq!(rows.len(), 26, "both directions");
    for r in &rows {
        assert!(r[direction] == "up" || r[direction] == "down", "{r:?}");
        if r[period] != "0" {
            assert_eq!(r[newton], "converged", "{r:?}");
            // Every attractor a walk settles on is stable.
            assert!(r[max].parse::<f64>().unwrap() < 1.0, "{r:?}");
        }
    }
    assert!(
        rows.iter().any(|r| r[period] == "2"),
        "the walk passes the period doubling"
    );
}

#[test]
fn multiplier_columns_are_the_same_bytes_through_shards_and_a_resume() {
    let dir = scratch("cli-stability", "mult-shards");
    let sweep = || multiplier_sweep().args(&["--quiet"]);
    let whole = dir.join("whole.csv");
    sweep().path("--summary", &whole).run_ok();
    let whole = std::fs::read(&whole).unwrap();
    // Three shards, merged.
    let shards: Vec<std::path::PathBuf> = (0..3).map(|i| dir.join(format!("s{i}.csv"))).collect();
    for (i, s) in shards.iter().enumerate() {
        sweep()
            .flag("--shard", format!("{i}/3"))
            .path("--summary", s)
            .run_ok();
    }
    let merged = dir.join("merged.csv");
    let mut merge = vec![
        "merge".to_string(),
        "--out".into(),
        merged.display().to_string(),
    ];
    merge.extend(shards.iter().map(|s| s.display().to_string()));
    common::binary::run_ok(&merge, &[]);
    assert!(
        std::fs::read(&merged).unwrap() == whole,
        "merged shards differ"
    );
    // A run directory killed at its second chunk, then resumed.
    let (rd, out) = (dir.join("rd"), dir.join("resumed.csv"));
    let chunked = sweep()
        .flag("--chunk-lanes", 5)
        .path("--run-dir", &rd)
        .path("--summary", &out);
    let o = chunked.run(&[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "2")]);
    assert_eq!(o.status.code(), Some(1), "the failure hook stops the run");
    chunked.clone().args(&["--resume"]).run_ok();
    assert!(
        std::fs::read(&out).unwrap() == whole,
        "the resumed run differs"
    );
}
