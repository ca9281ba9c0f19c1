//! Sizes and the small gaps of issue 10 (items 8 and 11): every request the
//! engines cannot address or the host cannot hold is refused up front with
//! the limit named; long orbits stream; the engines check the schedule
//! before any lane runs; flags are checked against each other.

use sdsweep::integrate::{LaneState, Schedule, run_lane};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::{CpuEngine, EngineError, LaneEngine, Precision, SweepSpec};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

mod common;

fn sdsweep(args: &[&str], env: &[(&str, &str)]) -> Output {
    common::run_binary(args, env)
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("limits", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs `args`, asserts exit 2 within a loose bound, one stderr line
/// containing every needle, and no file left in `dir`; returns the line.
fn refused(args: &[&str], env: &[(&str, &str)], needles: &[&str], dir: &Path) -> String {
    let t = Instant::now();
    let o = sdsweep(args, env);
    let took = t.elapsed();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        took < Duration::from_secs(5),
        "{args:?} took {took:?} to refuse"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one line, got: {err}");
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
    lines[0].to_string()
}

/// A short, cheap bifurcation sweep over f on the CPU, plus `extra` (whose
/// --transient, --samples or --steps-per-period replace the defaults).
fn bif(out: &str, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["bifurcation", "--vary", "f"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for (flag, value) in [
        ("--transient", "2"),
        ("--samples", "4"),
        ("--steps-per-period", "16"),
    ] {
        if !extra.contains(&flag) {
            v.extend([flag.to_string(), value.to_string()]);
        }
    }
    v.extend(
        ["--backend", "cpu", "--quiet", "--out", out]
            .iter()
            .map(|s| s.to_string()),
    );
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn sizes_past_the_u32_lane_index_are_refused_at_once_naming_the_limit() {
    let d = scratch("lanes");
    let out = d.join("a.csv");
    let o = p(&out);
    let limit = "more than the 4294967295 lanes a sweep may have";
    for lanes in ["1000000000000", "18446744073709551615", "4294967297"] {
        let v = bif(o, &["--from", "0", "--to", "1", "--lanes", lanes]);
        let line = refused(&strs(&v), &[], &[limit, &format!("--lanes {lanes}")], &d);
        assert!(line.contains("allowed: 1..=4294967295"), "{line}");
    }
    // Density mode does not lift the lane limit.
    let npy = d.join("d.npy");
    let v = bif(
        o,
        &[
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "4294967297",
            "--density",
            "10x10",
            "--density-out",
            p(&npy),
        ],
    );
    refused(&strs(&v), &[], &[limit], &d);
    // Two axes of 10^6: their product is checked before either is built.
    refused(
        &[
            "basin",
            "--x=-2:2:1000000",
            "--y=-1:1:1000000",
            "--backend",
            "cpu",
        ],
        &[],
        &[limit, "1000000 x 1000000"],
        &d,
    );
    refused(
        &[
            "regime",
            "--vary",
            "f",
            "0:1:1000000",
            "--vary",
            "w",
            "0.5:1.5:1000000",
            "--out",
            o,
            "--backend",
            "cpu",
        ],
        &[],
        &[limit, "--vary f x --vary w"],
        &d,
    );
    // Periods past the GPU's u32 period counter.
    let v = bif(
        o,
        &[
            "--values",
            "0.1",
            "--transient",
            "4000000000",
            "--samples",
            "1000000000",
        ],
    );
    refused(&strs(&v), &[], &["4294967294", "periods"], &d);
}

#[test]
fn sizes_the_host_cannot_hold_are_refused_with_the_budget_named() {
    let d = scratch("memory");
    let out = d.join("a.csv");
    let o = p(&out);
    // 64 MiB of host memory: 10^7 axis values (32 bytes each, with their
    // GPU copies) do not fit, and the most that do is named.
    let small = [("SDSWEEP_HOST_MEMORY_MIB", "64")];
    let v = bif(o, &["--from", "0", "--to", "1", "--lanes", "10000000"]);
    let line = refused(&strs(&v), &small, &["host memory", "64.0 MiB"], &d);
    assert!(
        line.contains("allowed: at most 2097152 values here"),
        "{line}"
    );
    // A basin keeps every cell's label and summary until the labels are final.
    refused(
        &[
            "basin",
            "--x=-2:2:2000",
            "--y=-1:1:2000",
            "--backend",
            "cpu",
        ],
        &small,
        &["basin 2000 x 2000", "4000000 cells", "host memory"],
        &d,
    );
    // One lane's samples alone.
    let v = bif(o, &["--values", "0.1", "--samples", "4000000000"]);
    refused(
        &strs(&v),
        &small,
        &["--samples 4000000000", "one lane's samples"],
        &d,
    );
    // A chunk asked for by hand.
    let v = bif(
        o,
        &[
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "1000000",
            "--samples",
            "100",
            "--chunk-lanes",
            "1000000",
        ],
    );
    refused(
        &strs(&v),
        &small,
        &["a chunk of 1000000 lanes", "held at once"],
        &d,
    );
}

/// The orbit CSV's rows as (t, x, y, mode).
fn orbit_rows(path: &Path) -> Vec<(f64, f64, f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x,y,mode"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 4, "{l}");
            (
                c[0].parse().unwrap(),
                c[1].parse().unwrap(),
                c[2].parse().unwrap(),
                c[3].to_string(),
            )
        })
        .collect()
}

#[test]
fn a_streamed_orbit_holds_every_point_of_one_uninterrupted_run() {
    let d = scratch("orbit");
    let out = d.join("o.csv");
    // 16384 steps per period: the orbit is computed four periods at a time,
    // so 13 periods (1 transient) take four segments.
    let steps = 16384u32;
    let o = sdsweep(
        &[
            "orbit",
            "--f",
            "0.35",
            "--periods",
            "12",
            "--transient",
            "1",
            "--steps-per-period",
            &steps.to_string(),
            "--out",
            p(&out),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = orbit_rows(&out);
    // The reference: one run of the whole schedule, its dense trajectory.
    let params = Params::fig12(0.35);
    let sched = Schedule::new(steps, 1, 12);
    let r = run_lane(&params, &sched, LaneState::start(&params, 0.12, 0.01), true);
    let t_from = sched.period(&params);
    let want: Vec<_> = r
        .trajectory
        .unwrap()
        .into_iter()
        .filter(|pt| pt.t >= t_from)
        .collect();
    assert!(want.len() > 12 * steps as usize);
    assert_eq!(rows.len(), want.len(), "row count");
    for (i, (row, pt)) in rows.iter().zip(&want).enumerate() {
        assert_eq!(
            (row.0, row.1, row.2, row.3.as_str()),
            (pt.t, pt.x, pt.y, pt.mode.name()),
            "row {i}"
        );
    }
}

#[test]
fn a_long_orbit_runs_in_bounded_memory() {
    let d = scratch("orbit-rss");
    let out = d.join("o.csv");
    // 200000 periods x 16 steps: 3.2 million rows (~210 MB of CSV, ~100 MB
    // of trajectory points had they been held).
    let o = sdsweep(
        &[
            "orbit",
            "--periods",
            "200000",
            "--steps-per-period",
            "16",
            "--out",
            p(&out),
        ],
        &[("SDSWEEP_REPORT_PEAK_RSS", "1")],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let kib: u64 = err
        .lines()
        .find(|l| l.contains("VmHWM"))
        .and_then(|l| l.split_whitespace().rev().nth(1))
        .and_then(|v| v.parse().ok())
        .expect("peak RSS reported");
    let text = std::fs::read_to_string(&out).unwrap();
    // Every step boundary, and a point at each mode switch.
    let rows = text.lines().count() - 1;
    assert!(rows > 200000 * 16, "{rows} rows");
    drop(text);
    std::fs::remove_file(&out).unwrap();
    assert!(kib < 48 * 1024, "peak RSS {kib} KiB for a streamed orbit");
}

/// A one-lane sweep of the Fig. 12 case with `sched`.
fn spec_with(base: Params, sched: Schedule) -> SweepSpec {
    SweepSpec::one_param(base, (0.12, 0.01), Param::F, vec![0.3, 0.4], sched)
}

/// Specs no engine may run, each with a word its error must contain.
fn unrunnable() -> Vec<(SweepSpec, &'static str)> {
    let fig12 = Params::fig12(0.0);
    let unforced_w0 = Params { w: 0.0, ..fig12 };
    vec![
        (spec_with(unforced_w0, Schedule::new(64, 2, 4)), "--period"),
        (
            spec_with(fig12, Schedule::new(0, 2, 4)),
            "--steps-per-period",
        ),
        (
            spec_with(fig12, Schedule::new(8, 2, 4)),
            "--steps-per-period",
        ),
        (
            spec_with(
                fig12,
                Schedule {
                    user_period: Some(-1.0),
                    ..Schedule::new(64, 2, 4)
                },
            ),
            "--period",
        ),
        (spec_with(fig12, Schedule::new(64, u32::MAX, 4)), "periods"),
    ]
}

fn assert_refused(engine: &dyn LaneEngine, precision: Precision) {
    for (spec, word) in unrunnable() {
        match engine.run(&spec, 0..spec.lanes(), precision) {
            Err(EngineError::Spec(m)) => assert!(m.contains(word), "{}: {m}", engine.describe()),
            other => panic!(
                "{}: {:?} with {:?}: expected a refusal naming {word}",
                engine.describe(),
                other.map(|r| r.iter().map(|l| l.status()).collect::<Vec<_>>()),
                spec.schedule
            ),
        }
    }
    // A range outside the sweep.
    let ok = spec_with(Params::fig12(0.0), Schedule::new(64, 2, 4));
    assert!(matches!(
        engine.run(&ok, 1..5, precision),
        Err(EngineError::Spec(_))
    ));
    // And the spec they are derived from runs.
    let r = engine.run(&ok, 0..2, precision).expect("a valid spec runs");
    assert_eq!(r.len(), 2);
}

#[test]
fn both_engines_refuse_a_schedule_they_cannot_run_before_any_lane_runs() {
    assert_refused(&CpuEngine, Precision::F64);
    assert_refused(&CpuEngine, Precision::F32);
    let Some(ctx) = common::context("both_engines_refuse_a_schedule") else {
        return;
    };
    let gpu = sdsweep::gpu::GpuEngine::new(ctx.clone());
    for precision in common::precisions(&ctx, "both_engines_refuse_a_schedule") {
        assert_refused(&gpu, precision);
    }
}

#[test]
fn p_max_beyond_half_the_samples_is_refused_like_p_max_0() {
    let d = scratch("pmax");
    let out = d.join("a.csv");
    let o = p(&out);
    for p_max in ["1000", "3", "0"] {
        let v = bif(o, &["--values", "0.1", "--p-max", p_max]);
        refused(
            &strs(&v),
            &[],
            &[
                &format!("--p-max = {p_max}"),
                "allowed: 1 ..= samples / 2 = 2",
            ],
            &d,
        );
    }
    // At the limit, and by default (64, capped at samples / 2), it runs.
    for extra in [&["--p-max", "2"][..], &[]] {
        let mut v = bif(o, &["--values", "0.1"]);
        v.extend(extra.iter().map(|s| s.to_string()));
        let r = sdsweep(&strs(&v), &[]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        std::fs::remove_file(&out).unwrap();
        std::fs::remove_file(d.join("a.csv.manifest.json")).unwrap();
    }
    refused(
        &[
            "regime",
            "--vary",
            "f",
            "0:1:2",
            "--vary",
            "c",
            "0:0.1:2",
            "--samples",
            "8",
            "--p-max",
            "5",
            "--out",
            o,
        ],
        &[],
        &["--p-max = 5 with --samples 8", "= 4"],
        &d,
    );
}

#[test]
fn period_is_refused_where_the_forcing_defines_the_period() {
    let d = scratch("period");
    let out = d.join("a.csv");
    let o = p(&out);
    let v = bif(o, &["--values", "0.1", "--period", "3"]);
    refused(&strs(&v), &[], &["--period 3", "only for w = 0"], &d);
    refused(
        &["orbit", "--period", "3", "--periods", "2", "--out", o],
        &[],
        &["--period is only for w = 0"],
        &d,
    );
    // Where some lane has w = 0 it is the sampling period, and accepted.
    let mut v = bif(o, &["--values", "0,1", "--period", "3"]);
    v[2] = "w".into();
    let r = sdsweep(&strs(&v), &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn a_range_of_one_lane_is_refused_and_more_runs_than_values_too() {
    let d = scratch("range");
    let out = d.join("a.csv");
    let o = p(&out);
    let v = bif(o, &["--from", "0", "--to", "1", "--lanes", "1"]);
    refused(
        &strs(&v),
        &[],
        &["N = 1", "allowed: N >= 2 for a range", "--values 0"],
        &d,
    );
    refused(
        &["basin", "--x=-1:1:1", "--y=0:0.1:3", "--backend", "cpu"],
        &[],
        &["--x", "N = 1"],
        &d,
    );
    let v = bif(
        o,
        &[
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "100",
            "--continuation",
            "up",
            "--runs",
            "200",
        ],
    );
    refused(
        &strs(&v),
        &[],
        &["--runs = 200 with 100 values", "allowed: 1 ..= 100"],
        &d,
    );
}

#[test]
fn a_missing_adapter_names_what_the_user_asked_for() {
    let d = scratch("adapter");
    let out = d.join("a.csv");
    let o = p(&out);
    let run = |extra: &[&str]| {
        let mut v = bif(o, &["--values", "0.1"]);
        v.retain(|a| a != "--backend" && a != "cpu");
        v.extend(extra.iter().map(|s| s.to_string()));
        let r = sdsweep(&strs(&v), &[]);
        (
            r.status.code(),
            String::from_utf8_lossy(&r.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["--adapter", "nonexistent-xyz"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("sdsweep: --adapter nonexistent-xyz: "),
        "{err}"
    );
    assert!(
        !err.contains("--backend gpu"),
        "the user did not write it: {err}"
    );
    let (code, err) = run(&["--backend", "gpu", "--adapter", "nonexistent-xyz"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("sdsweep: --backend gpu --adapter nonexistent-xyz: "),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn errors_about_global_flags_name_the_flag_and_swept_values_name_the_lane() {
    let d = scratch("lane0");
    let out = d.join("a.csv");
    let o = p(&out);
    let global = |extra: &[&str], flag: &str| {
        let mut args = vec!["--values", "0.1,0.2"];
        args.extend(extra);
        let v = bif(o, &args);
        let line = refused(&strs(&v), &[], &[flag], &d);
        assert!(
            line.starts_with(&format!("sdsweep: {flag}")),
            "a global flag's error names the flag first: {line}"
        );
        assert!(!line.contains("lane"), "{line}");
    };
    global(&["--c", "-1"], "--c");
    global(&["--steps-per-period", "8"], "--steps-per-period");
    global(&["--w", "0"], "--w = 0");
    global(&["--x0", "nan"], "--x0");
    let swept = |vary: &str, values: &str, needle: &str| {
        let mut v = bif(o, &["--values", values]);
        v[2] = vary.into();
        refused(&strs(&v), &[], &[needle], &d);
    };
    swept("c", "0.1,-1", "lane 1 (c = -1): --c = -1");
    swept("w", "1,0", "lane 1 (w = 0): --w = 0");
    // The library says the same.
    let mut spec = spec_with(
        Params {
            mu_k: 0.5,
            ..Params::fig12(0.0)
        },
        Schedule::new(64, 2, 4),
    );
    let e = spec.validate().unwrap_err().to_string();
    assert!(e.starts_with("--mu-k"), "{e}");
    spec.base.mu_k = 0.05;
    spec.axes[0].values = vec![0.1, f64::NAN];
    let e = spec.validate().unwrap_err().to_string();
    assert!(e.starts_with("lane 1 (f = NaN)"), "{e}");
}
