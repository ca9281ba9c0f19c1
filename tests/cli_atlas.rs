//! `sdsweep atlas` through the binary: the same atlas.csv and metrics.csv
//! bytes from one run, from shards joined by `merge`, and from a run
//! directory killed mid-run and resumed; its PNGs and points; and one
//! clear line (exit 2, no file) for bad input.

mod common;

use common::binary::{Cli, assert_bad_input, run_ok};
use common::scratch;
use sdsweep::output::npy::read_matrix;
use std::path::Path;

fn atlas() -> Cli {
    Cli::new("atlas")
        .args(&[
            "--vary",
            "f",
            "0.34:0.376:5",
            "--vary",
            "x0",
            "-2:2:12",
            "--vary",
            "y0",
            "-1.5:1.5:8",
            "--backend",
            "cpu",
            "--quiet",
        ])
        .schedule(100, 64, 500)
}

fn merge(out: &Path, parts: &[&Path]) {
    let mut args = vec![
        "merge".to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(parts.iter().map(|p| p.display().to_string()));
    run_ok(&args, &[]);
}

#[test]
fn shards_merged_and_a_killed_run_resumed_write_one_runs_bytes() {
    let dir = scratch("cli-atlas", "invariance");
    let (out, metrics) = (dir.join("atlas.csv"), dir.join("metrics.csv"));
    let (points, png, diagram) = (
        dir.join("points.npy"),
        dir.join("fractions.png"),
        dir.join("diagram.png"),
    );
    atlas()
        .path("--out", &out)
        .path("--metrics", &metrics)
        .path("--points", &points)
        .path("--png", &png)
        .path("--diagram-png", &diagram)
        .run_ok();
    let whole = std::fs::read(&out).unwrap();
    let whole_metrics = std::fs::read(&metrics).unwrap();
    let text = String::from_utf8(whole.clone()).unwrap();
    assert!(text.starts_with("f,attractor,label,kind,period,fraction,fraction_stderr,lanes,"));
    // 5 values, each with its attractors and its unsettled and lost rows.
    assert_eq!(text.matches(",unsettled,").count(), 5);
    assert_eq!(String::from_utf8_lossy(&whole_metrics).lines().count(), 6);
    for p in [&png, &diagram] {
        assert!(std::fs::read(p).unwrap().starts_with(b"\x89PNG"), "{p:?}");
    }
    // Every attractor's points, each row value, attractor, label, k, x, y.
    let bytes = std::fs::read(&points).unwrap();
    let m = read_matrix(&bytes).unwrap();
    assert_eq!(m.cols, 6);
    let period_sum: usize = text
        .lines()
        .skip(1)
        .filter(|l| l.contains(",periodic,"))
        .map(|l| l.split(',').nth(4).unwrap().parse::<usize>().unwrap())
        .sum();
    assert!(
        m.rows >= period_sum,
        "{} rows, {period_sum} periodic points",
        m.rows
    );
    for n in [2, 3] {
        let parts: Vec<_> = (0..n)
            .map(|i| {
                let (a, b) = (
                    dir.join(format!("a{i}of{n}.csv")),
                    dir.join(format!("m{i}of{n}.csv")),
                );
                atlas()
                    .flag("--shard", format!("{i}/{n}"))
                    .path("--out", &a)
                    .path("--metrics", &b)
                    .run_ok();
                (a, b)
            })
            .collect();
        let (merged, merged_metrics) = (
            dir.join(format!("merged{n}.csv")),
            dir.join(format!("mm{n}.csv")),
        );
        let atlases: Vec<&Path> = parts.iter().map(|p| p.0.as_path()).collect();
        let metric_parts: Vec<&Path> = parts.iter().map(|p| p.1.as_path()).collect();
        merge(&merged, &atlases);
        merge(&merged_metrics, &metric_parts);
        assert!(
            std::fs::read(&merged).unwrap() == whole,
            "{n} shards merged differ"
        );
        assert!(
            std::fs::read(&merged_metrics).unwrap() == whole_metrics,
            "{n} shards' metrics"
        );
        // A shard missing is refused, nothing written.
        let lacking = dir.join(format!("lacking{n}.csv"));
        let mut args = vec![
            "merge".to_string(),
            "--out".into(),
            lacking.display().to_string(),
        ];
        args.push(parts[0].0.display().to_string());
        let o = common::run_binary(&args, &[]);
        common::binary::assert_exit(&o, 2, "is missing", &args);
        assert!(!lacking.exists());
    }
    // A run directory killed at its second chunk, then resumed.
    let (rd, resumed) = (dir.join("rd"), dir.join("resumed.csv"));
    let chunked = atlas()
        .flag("--chunk-lanes", 37)
        .path("--run-dir", &rd)
        .path("--out", &resumed);
    let o = chunked.run(&[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "2")]);
    assert_eq!(o.status.code(), Some(1), "the failure hook stops the run");
    assert!(!resumed.exists());
    chunked.clone().args(&["--resume"]).run_ok();
    assert!(
        std::fs::read(&resumed).unwrap() == whole,
        "the resumed atlas differs"
    );
}

#[test]
fn bad_atlas_flags_get_one_line_and_no_file() {
    let dir = scratch("cli-atlas", "bad");
    let out = dir.join("atlas.csv");
    let o = out.display().to_string();
    let base = ["atlas", "--backend", "cpu", "--out", o.as_str()];
    let with =
        |more: &[&str]| -> Vec<String> { base.iter().chain(more).map(|s| s.to_string()).collect() };
    let cases: [(&[&str], &str); 8] = [
        (
            &["--x", "-2:2:4", "--y", "-1:1:4"],
            "atlas needs the parameter to vary",
        ),
        (
            &[
                "--vary", "f", "0:1:3", "--vary", "w", "1:2:3", "--x", "-2:2:4", "--y", "-1:1:4",
            ],
            "two parameters given",
        ),
        (&["--vary", "f", "0:1:3", "--x", "-2:2:4"], "y0 is missing"),
        (
            &["--vary", "zeta", "0:1:3"],
            "--vary zeta: unknown parameter",
        ),
        (
            &[
                "--vary", "f", "0:1:3", "--starts", "10", "--vary", "x0", "0:1:3",
            ],
            "random starts and a grid given together",
        ),
        (
            &[
                "--vary", "f", "0:1:3", "--starts", "10", "--x", "1:0", "--y", "0:1",
            ],
            "--x 1:0: expected A:B",
        ),
        (
            &[
                "--vary",
                "f",
                "0:1:3",
                "--x",
                "-2:2:4",
                "--y",
                "-1:1:4",
                "--match-distance",
                "0",
            ],
            "--match-distance = 0; allowed: a finite tolerance > 0",
        ),
        (
            &[
                "--vary", "f", "0:1:2", "--x", "-2:2:4", "--y", "-1:1:4", "--shard", "0/3",
            ],
            "no values of the 2 fall in it",
        ),
    ];
    for (more, needle) in cases {
        assert_bad_input(&with(more), needle, &dir);
    }
}
