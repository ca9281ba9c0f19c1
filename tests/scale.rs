//! Sweeps of any size: resumable run directories, shards and merge, bounded
//! memory, and one clear error per bad-input class.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

fn sdsweep(args: &[&str], env: &[(&str, &str)]) -> Output {
    common::run_binary(args, env)
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("scale", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

const SWEEP: [&str; 15] = [
    "bifurcation",
    "--vary",
    "f",
    "--from",
    "0",
    "--to",
    "1.4",
    "--lanes",
    "120",
    "--transient",
    "20",
    "--samples",
    "12",
    "--backend",
    "cpu",
];

fn sweep(extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut args: Vec<&str> = SWEEP.to_vec();
    args.extend_from_slice(&["--steps-per-period", "100", "--chunk-lanes", "9"]);
    args.extend_from_slice(extra);
    sdsweep(&args, env)
}

#[test]
fn a_killed_run_resumes_to_byte_identical_output() {
    let d = scratch("resume");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let (sa, sb) = (d.join("a-summary.csv"), d.join("b-summary.csv"));
    let run = d.join("run");
    assert!(
        sweep(&["--out", p(&a), "--summary", p(&sa)], &[])
            .status
            .success()
    );
    let killed = sweep(
        &["--out", p(&b), "--summary", p(&sb), "--run-dir", p(&run)],
        &[("SDSWEEP_ABORT_AFTER_CHUNK", "4")],
    );
    assert_eq!(killed.status.code(), Some(1));
    assert!(!b.exists(), "a killed run leaves no output file");
    let chunks = std::fs::read_dir(&run).unwrap().filter(|e| {
        e.as_ref()
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".samples.csv")
    });
    assert_eq!(chunks.count(), 5, "chunks 0..=4 are on disk");
    // Make one finished chunk's file older than its checksum: it is recomputed.
    let resumed = sweep(
        &[
            "--out",
            p(&b),
            "--summary",
            p(&sb),
            "--run-dir",
            p(&run),
            "--resume",
        ],
        &[],
    );
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(std::fs::read(&sa).unwrap(), std::fs::read(&sb).unwrap());
}

#[test]
fn a_lost_device_fails_clearly_and_leaves_a_resumable_run_directory() {
    let d = scratch("lost");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let run = d.join("run");
    assert!(sweep(&["--out", p(&a)], &[]).status.success());
    let lost = sweep(
        &["--out", p(&b), "--run-dir", p(&run)],
        &[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "3")],
    );
    assert_eq!(lost.status.code(), Some(1));
    let err = String::from_utf8_lossy(&lost.stderr);
    assert!(
        err.contains("device lost") && err.contains("--resume"),
        "{err}"
    );
    assert!(!b.exists());
    let resumed = sweep(&["--out", p(&b), "--run-dir", p(&run), "--resume"], &[]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn resume_recomputes_a_corrupted_chunk_and_refuses_another_sweep() {
    let d = scratch("corrupt");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let run = d.join("run");
    assert!(sweep(&["--out", p(&a)], &[]).status.success());
    assert_eq!(
        sweep(
            &["--out", p(&b), "--run-dir", p(&run)],
            &[("SDSWEEP_ABORT_AFTER_CHUNK", "2")]
        )
        .status
        .code(),
        Some(1)
    );
    std::fs::write(run.join("chunk-000001.samples.csv"), "garbage\n").unwrap();
    let other = sweep(
        &[
            "--out",
            p(&b),
            "--run-dir",
            p(&run),
            "--resume",
            "--c",
            "0.05",
        ],
        &[],
    );
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("another sweep"));
    let again = sweep(&["--out", p(&b), "--run-dir", p(&run)], &[]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "an existing run needs --resume"
    );
    let ok = sweep(&["--out", p(&b), "--run-dir", p(&run), "--resume"], &[]);
    assert!(ok.status.success());
    assert!(String::from_utf8_lossy(&ok.stderr).contains("fails its checksum"));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn shards_merge_to_the_unsharded_run_and_merge_refuses_gaps_and_doubles() {
    let d = scratch("shards");
    let whole = d.join("whole.csv");
    assert!(sweep(&["--out", p(&whole)], &[]).status.success());
    let shard = |i: usize| d.join(format!("s{i}.csv"));
    for i in 0..4 {
        let spec = format!("{i}/4");
        assert!(
            sweep(&["--out", p(&shard(i)), "--shard", &spec], &[])
                .status
                .success()
        );
    }
    let merged = d.join("merged.csv");
    let ok = sdsweep(
        &[
            "merge",
            "--out",
            p(&merged),
            p(&shard(3)),
            p(&shard(1)),
            p(&shard(0)),
            p(&shard(2)),
        ],
        &[],
    );
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    let bad = d.join("bad.csv");
    let gap = sdsweep(
        &[
            "merge",
            "--out",
            p(&bad),
            p(&shard(0)),
            p(&shard(1)),
            p(&shard(3)),
        ],
        &[],
    );
    assert_eq!(gap.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&gap.stderr).contains("shard 2/4 is missing"));
    let double = sdsweep(
        &[
            "merge",
            "--out",
            p(&bad),
            p(&shard(0)),
            p(&shard(1)),
            p(&shard(1)),
            p(&shard(2)),
            p(&shard(3)),
        ],
        &[],
    );
    assert_eq!(double.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&double.stderr).contains("given twice"));
    assert!(!bad.exists());
}

fn peak_rss_kib(lanes: &str, chunk: &str, dir: &Path) -> u64 {
    let out = dir.join(format!("rss-{lanes}-{chunk}.csv"));
    let o = sdsweep(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1.4",
            "--lanes",
            lanes,
            "--transient",
            "0",
            "--samples",
            "40",
            "--steps-per-period",
            "16",
            "--backend",
            "cpu",
            "--chunk-lanes",
            chunk,
            "--out",
            p(&out),
        ],
        &[("SDSWEEP_REPORT_PEAK_RSS", "1")],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err
        .lines()
        .find(|l| l.contains("VmHWM"))
        .expect("peak RSS reported");
    line.split_whitespace()
        .rev()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn peak_memory_grows_with_the_chunk_not_with_the_lanes() {
    let d = scratch("rss");
    let small = peak_rss_kib("2000", "500", &d);
    let large = peak_rss_kib("40000", "500", &d);
    let big_chunk = peak_rss_kib("40000", "40000", &d);
    eprintln!(
        "peak RSS: 2000 lanes {small} KiB, 40000 lanes {large} KiB, one 40000-lane chunk {big_chunk} KiB"
    );
    // 40000 lanes x 40 samples of rows is ~90 MiB of CSV: held, it would show.
    assert!(large < small + 16 * 1024, "{small} -> {large} KiB");
    assert!(
        big_chunk > large + 16 * 1024,
        "a larger chunk costs memory: {large} -> {big_chunk} KiB"
    );
}

/// One line naming the flag, exit code 2, and no file in `dir`.
fn assert_bad(args: &[&str], needle: &str, dir: &Path) {
    let o = sdsweep(args, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
    assert!(
        err.lines().filter(|l| !l.trim().is_empty()).count() <= 3,
        "{err}"
    );
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(files.iter().all(|f| f.is_dir()), "{args:?} left {files:?}");
}

#[test]
fn every_bad_input_class_gets_one_line_exit_2_and_no_file() {
    let d = scratch("bad");
    let out = d.join("o.csv");
    let o = p(&out);
    let sub = d.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    let base = |extra: &[&str]| {
        let mut v: Vec<String> = SWEEP.iter().map(|s| s.to_string()).collect();
        v.extend(["--out".to_string(), o.to_string()]);
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let check = |extra: &[&str], needle: &str| {
        let v = base(extra);
        let args: Vec<&str> = v.iter().map(String::as_str).collect();
        assert_bad(&args, needle, &d);
    };
    // Parameters: non-finite, out of range, no contact at the start.
    check(&["--g1", "inf"], "--g1");
    check(&["--c", "-1"], "--c");
    check(
        &["--alpha", "3", "--g1", "2.5", "--x0", "6"],
        "normal force",
    );
    // Ranges: empty, N = 0, steps per period.
    assert_bad(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "1",
            "--to",
            "1",
            "--lanes",
            "3",
            "--out",
            o,
        ],
        "empty range",
        &d,
    );
    assert_bad(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "0",
            "--out",
            o,
        ],
        "N = 0",
        &d,
    );
    check(&["--steps-per-period", "8"], "--steps-per-period");
    assert_bad(
        &["basin", "--x", "-1:1:0", "--y", "0:1:3", "--out", o],
        "N = 0",
        &d,
    );
    assert_bad(
        &["regime", "--vary", "f", "0:1:3", "--out", o],
        "exactly twice",
        &d,
    );
    // Output paths: a directory, a missing directory, a wrong extension.
    assert_bad(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--values",
            "0.1",
            "--out",
            p(&sub),
        ],
        "is a directory",
        &d,
    );
    assert_bad(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--values",
            "0.1",
            "--out",
            "/nonexistent/x.csv",
        ],
        "does not exist",
        &d,
    );
    assert_bad(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--values",
            "0.1",
            "--out",
            p(&d.join("x.txt")),
        ],
        "unsupported",
        &d,
    );
    // A resume without a run, and a run directory that is a file.
    check(&["--resume"], "--resume needs --run-dir");
    check(
        &["--run-dir", p(&d.join("none")), "--resume"],
        "no such run directory",
    );
    check(&["--shard", "4/4"], "i/N");
    check(
        &["--png-size", "10x10", "--png", p(&d.join("x.png"))],
        "--png-size",
    );
}

/// (shape, data) of a float64 .npy file.
fn read_npy(path: &Path) -> ((usize, usize), Vec<f64>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY");
    let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
    let header = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    let shape = header
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let dims: Vec<usize> = shape
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let data: Vec<f64> = b[10 + hlen..]
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1]);
    ((dims[0], dims[1]), data)
}

#[test]
fn npy_outputs_and_the_density_grid_hold_the_same_samples_as_the_csv() {
    let d = scratch("npy");
    let (csv, npy, dens) = (d.join("s.csv"), d.join("s.npy"), d.join("d.npy"));
    assert!(sweep(&["--out", p(&csv)], &[]).status.success());
    let o = sweep(
        &[
            "--out",
            p(&npy),
            "--density",
            "50x40",
            "--density-out",
            p(&dens),
            "--x-range",
            "-5:2",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let ((n, cols), data) = read_npy(&npy);
    assert_eq!((n, cols), (rows.len(), 6));
    for (r, row) in rows.iter().enumerate() {
        assert_eq!(
            data[r * 6 + 3],
            row[3].parse::<f64>().unwrap(),
            "x of row {r}"
        );
        let mode = match row[5] {
            "slip+" => 0.0,
            "slip-" => 1.0,
            _ => 2.0,
        };
        assert_eq!(data[r * 6 + 5], mode);
    }
    let ((h, w), counts) = read_npy(&dens);
    assert_eq!((h, w), (40, 50));
    let inside = rows
        .iter()
        .filter(|r| (-5.0..=2.0).contains(&r[3].parse::<f64>().unwrap()))
        .count();
    assert_eq!(
        counts.iter().sum::<f64>() as usize,
        inside,
        "every sample in range is counted once"
    );
}

#[test]
fn density_grids_of_shards_merge_by_addition_to_the_unsharded_grid() {
    let d = scratch("density-shards");
    let grid = |path: &Path| {
        [
            "--density",
            "30x20",
            "--density-out",
            path.to_str().unwrap(),
            "--x-range",
            "-3:3",
        ]
        .map(String::from)
    };
    let whole = d.join("whole.npy");
    let o = sweep(&grid(&whole).each_ref().map(String::as_str), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shard = |i: usize| d.join(format!("d{i}.npy"));
    for i in 0..3 {
        let spec = format!("{i}/3");
        let mut args: Vec<String> = grid(&shard(i)).to_vec();
        args.extend(["--shard".to_string(), spec]);
        let o = sweep(&args.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = d.join("merged.npy");
    let o = sdsweep(
        &[
            "merge",
            "--out",
            p(&merged),
            p(&shard(2)),
            p(&shard(0)),
            p(&shard(1)),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ((h, w), sum) = read_npy(&merged);
    assert_eq!((h, w), (20, 30), "a grid, not the shards' rows joined");
    let (_, one) = read_npy(&whole);
    assert!(one.iter().sum::<f64>() > 0.0);
    assert_eq!(sum, one, "the shards' grids add up to the whole run's");
    // A density grid and a samples file of the same sweep do not merge.
    let samples = d.join("s1.csv");
    let o = sweep(&["--out", p(&samples), "--shard", "1/3"], &[]);
    assert!(o.status.success());
    let o = sdsweep(
        &[
            "merge",
            "--out",
            p(&d.join("bad.npy")),
            p(&shard(0)),
            p(&samples),
            p(&shard(2)),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("density grid"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!d.join("bad.npy").exists());
}

#[test]
fn a_killed_density_run_resumes_to_the_same_grid() {
    let d = scratch("density-resume");
    let (plain, resumed) = (d.join("plain.npy"), d.join("resumed.npy"));
    let run = d.join("run");
    let grid = ["--density", "30x20", "--x-range", "-3:3", "--density-out"];
    let with = |out: &Path, more: &[&str]| {
        let mut args: Vec<&str> = grid.to_vec();
        args.push(p(out));
        args.extend_from_slice(more);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let args = with(&plain, &[]);
    let o = sweep(&args.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let args = with(&resumed, &["--run-dir", p(&run)]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let killed = sweep(&args, &[("SDSWEEP_ABORT_AFTER_CHUNK", "4")]);
    assert_eq!(killed.status.code(), Some(1));
    assert!(!resumed.exists(), "no grid from a killed run");
    let mut again = args.clone();
    again.push("--resume");
    let o = sweep(&again, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ((h, w), counts) = read_npy(&resumed);
    assert_eq!((h, w), (20, 30));
    assert!(counts.iter().sum::<f64>() > 0.0);
    assert_eq!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&resumed).unwrap(),
        "the resumed grid is the uninterrupted run's, byte for byte"
    );
    // Resuming with another grid is refused, and writes nothing.
    let other = d.join("other.npy");
    let mut args: Vec<&str> = vec!["--density", "10x10", "--x-range", "-3:3"];
    args.extend(["--density-out", p(&other), "--run-dir", p(&run), "--resume"]);
    let o = sweep(&args, &[]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The run finished, so its chunk files are gone (no second copy of the
    // output is kept): the refusal names the files the run wrote.
    assert!(String::from_utf8_lossy(&o.stderr).contains("the run is complete"));
    assert!(!other.exists());
}

#[test]
fn a_density_only_sweep_of_ten_million_lanes_peaks_under_1_gib() {
    let d = scratch("rss-1e7");
    let grid = d.join("d.npy");
    let backend = if sdsweep::gpu::GpuContext::shared().is_ok() {
        "gpu"
    } else {
        "cpu"
    };
    let o = sdsweep(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0.3",
            "--to",
            "0.5",
            "--lanes",
            "10000000",
            "--transient",
            "1",
            "--samples",
            "2",
            "--p-max",
            "1",
            "--steps-per-period",
            "16",
            "--density",
            "200x100",
            "--density-out",
            p(&grid),
            "--backend",
            backend,
            "--precision",
            "f32",
            "--quiet",
        ],
        &[("SDSWEEP_REPORT_PEAK_RSS", "1")],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let kib: u64 = err
        .lines()
        .find(|l| l.contains("VmHWM"))
        .and_then(|l| l.split_whitespace().rev().nth(1)?.parse().ok())
        .expect("peak RSS reported");
    eprintln!("  1e7-lane density-only sweep on {backend}: peak RSS {kib} KiB");
    assert!(kib < 1024 * 1024, "peak RSS {kib} KiB");
    assert!(grid.exists());
}
