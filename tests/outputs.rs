//! Outputs that cannot be corrupted (README, "One lane, one answer"): exclusive temporaries
//! under unpredictable names, every path checked before any work, all files
//! of a run committed together or none, no temporary outliving the process,
//! `merge` checking content, run directories that protect and tidy up.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

fn scratch(name: &str) -> PathBuf {
    common::scratch("outputs", name)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The Fig. 12 f sweep on the CPU, short; [`sweep`] runs 30 lanes of it
/// (well under a second), the signal tests many more.
const SWEEP: [&str; 15] = [
    "bifurcation",
    "--vary",
    "f",
    "--from",
    "0",
    "--to",
    "1.4",
    "--transient",
    "20",
    "--samples",
    "12",
    "--steps-per-period",
    "100",
    "--backend",
    "cpu",
];

fn sweep(extra: &[&str]) -> Output {
    let mut args: Vec<&str> = SWEEP.to_vec();
    args.extend_from_slice(&["--lanes", "30"]);
    args.extend_from_slice(extra);
    common::run_binary(&args, &[])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The names in `dir` that are temporaries (`*.partial`).
fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial"))
        .collect()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[cfg(unix)]
#[test]
fn a_planted_symlink_at_a_temporary_name_is_never_written_through() {
    let d = scratch("symlink");
    let victim = d.join("victim");
    std::fs::write(&victim, "precious\n").unwrap();
    // The old predictable name (for the pid the run will likely get and for
    // pids around it), the manifest's, and a guessed name of the new form.
    let out = d.join("out.csv");
    for pid in [0u32, 1, 12345, std::process::id(), std::process::id() + 1] {
        std::os::unix::fs::symlink(&victim, d.join(format!(".out.csv.{pid}.partial"))).unwrap();
        std::os::unix::fs::symlink(
            &victim,
            d.join(format!(".out.csv.manifest.json.{pid}.partial")),
        )
        .unwrap();
    }
    std::os::unix::fs::symlink(&victim, d.join(".out.csv.1-host.0000000000000000.partial"))
        .unwrap();
    // The reproduction: the link at the exact old name of the run's
    // own pid (exec keeps the shell's pid).
    let script = format!(
        "ln -s {v} .out.csv.$$.partial && ln -s {v} .out.csv.manifest.json.$$.partial && exec {bin} {args} --lanes 30 --out out.csv",
        v = p(&victim),
        bin = env!("CARGO_BIN_EXE_sdsweep"),
        args = SWEEP.join(" ")
    );
    let o = Command::new("sh")
        .arg("-c")
        .arg(&script)
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .starts_with("f,lane,k,x,y,mode\n")
    );
    // The planted links are still links (kept, not followed, not removed).
    assert!(
        std::fs::symlink_metadata(d.join(".out.csv.0.partial"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // A link planted at the target itself is replaced by the rename, not
    // followed.
    std::fs::remove_file(&out).unwrap();
    std::os::unix::fs::symlink(&victim, &out).unwrap();
    let o = sweep(&["--out", p(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
    assert!(std::fs::symlink_metadata(&out).unwrap().is_file());
}

#[test]
fn bad_output_paths_are_refused_before_any_lane_runs() {
    let d = scratch("checks");
    let a = d.join("a.csv");
    // A lane count that would take minutes: each refusal must come first.
    let long = [
        "bifurcation",
        "--vary",
        "f",
        "--from",
        "0",
        "--to",
        "1.4",
        "--lanes",
        "2000000",
        "--backend",
        "cpu",
    ];
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--out".into(), "/proc/x.csv".into()],
            "--out /proc/x.csv",
        ),
        (
            vec!["--out".into(), p(&d).to_string() + "/"],
            "is a directory",
        ),
        (
            vec![
                "--out".into(),
                p(&a).into(),
                "--summary".into(),
                p(&a).into(),
            ],
            "--summary",
        ),
        (
            vec![
                "--out".into(),
                p(&a).into(),
                "--summary".into(),
                format!("{}/./a.csv", p(&d)),
            ],
            "is also the file of --out",
        ),
        (
            vec![
                "--out".into(),
                p(&a).into(),
                "--png".into(),
                "/proc/b.png".into(),
            ],
            "--png /proc/b.png",
        ),
    ];
    for (extra, needle) in cases {
        let mut args: Vec<&str> = long.to_vec();
        args.extend(extra.iter().map(String::as_str));
        let t = Instant::now();
        let o = common::run_binary(&args, &[]);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{args:?} took {:?}",
            t.elapsed()
        );
        let err = stderr(&o);
        assert!(err.contains(needle) && err.contains("allowed"), "{err}");
        assert_eq!(err.lines().count(), 1, "one line: {err}");
    }
    assert!(names(&d).is_empty(), "nothing written: {:?}", names(&d));
    let figs = common::run_binary(&["figures", "--out", "/proc/figs", "--backend", "cpu"], &[]);
    assert_eq!(figs.status.code(), Some(2), "{}", stderr(&figs));
}

#[test]
fn a_run_whose_last_output_fails_commits_none_of_its_files() {
    let d = scratch("together");
    let (ok, sum) = (d.join("ok.csv"), d.join("sum.csv"));
    // The PNG's directory disappears while the sweep runs: found only when
    // the PNG is written, after both CSVs are complete.
    let sub = d.join("gone");
    std::fs::create_dir(&sub).unwrap();
    let png = sub.join("b.png");
    let child = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
        .args(SWEEP)
        .args([
            "--lanes",
            "30000",
            "--out",
            p(&ok),
            "--summary",
            p(&sum),
            "--png",
            p(&png),
        ])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run has started writing (its temporaries exist).
    let t = Instant::now();
    while partials(&d).is_empty() && t.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::fs::remove_dir(&sub).unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        names(&d),
        Vec::<String>::new(),
        "no file of the run is left"
    );
}

/// Starts a long sweep writing into `d`, waits until its temporaries exist,
/// sends `signal`, and returns the exit status.
#[cfg(unix)]
fn interrupted(d: &Path, signal: &str, extra: &[&str]) -> std::process::ExitStatus {
    let out = d.join("s.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
        .args(SWEEP)
        .args(["--lanes", "200000", "--out", p(&out), "--summary"])
        .arg(d.join("sum.csv"))
        .args(extra)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while partials(d).len() < 2 && t.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(partials(d).len() >= 2, "the run started writing");
    std::thread::sleep(Duration::from_millis(300));
    let kill = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait().unwrap()
}

#[cfg(unix)]
#[test]
fn sigint_and_sigterm_leave_no_temporary_file() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let d = scratch(&format!("signal{signal}"));
        let status = interrupted(&d, signal, &[]);
        assert_eq!(status.code(), Some(code), "{signal}");
        assert_eq!(names(&d), Vec::<String>::new(), "{signal}: nothing left");
    }
}

#[cfg(unix)]
#[test]
fn a_resume_after_kill_9_removes_the_dead_runs_temporaries() {
    let d = scratch("kill9");
    let run = d.join("run");
    let status = interrupted(
        &d,
        "-KILL",
        &["--run-dir", p(&run), "--chunk-lanes", "100000"],
    );
    assert_eq!(status.code(), None, "killed by a signal");
    assert!(partials(&d).len() >= 2, "kill -9 leaves temporaries");
    // Another, unrelated output's temporary of a dead process is kept: only
    // names derived from this run's outputs go.
    std::fs::write(
        d.join(".other.csv.999999999-x.0123456789abcdef.partial"),
        "x",
    )
    .unwrap();
    // Resume it, cut short by the test hook at the chunk that was in flight:
    // the stale temporaries go before any lane runs.
    let o = common::run_binary(
        &[
            SWEEP.as_slice(),
            &[
                "--lanes",
                "200000",
                "--out",
                p(&d.join("s.csv")),
                "--summary",
                p(&d.join("sum.csv")),
                "--run-dir",
                p(&run),
                "--resume",
            ],
        ]
        .concat(),
        &[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "0")],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("left by killed runs"), "{}", stderr(&o));
    assert_eq!(
        partials(&d),
        vec![".other.csv.999999999-x.0123456789abcdef.partial".to_string()]
    );
    assert!(partials(&run).is_empty());
}

/// Three shards of the 30-lane sweep (samples and summaries) and the
/// unsharded run, in `d`.
fn shards(d: &Path) {
    let o = sweep(&[
        "--out",
        p(&d.join("all.csv")),
        "--summary",
        p(&d.join("all-sum.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for i in 0..3 {
        let o = sweep(&[
            "--out",
            p(&d.join(format!("s{i}.csv"))),
            "--summary",
            p(&d.join(format!("sum{i}.csv"))),
            "--shard",
            &format!("{i}/3"),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

fn merge(d: &Path, out: &str, inputs: &[&str]) -> Output {
    let mut args = vec!["merge".to_string(), "--out".into(), p(&d.join(out)).into()];
    args.extend(inputs.iter().map(|i| p(&d.join(i)).to_string()));
    common::run_binary(&args.iter().map(String::as_str).collect::<Vec<_>>(), &[])
}

/// Copies shard file `from` (and its manifest) to `to`, letting `edit`
/// change the bytes.
fn tampered(d: &Path, from: &str, to: &str, edit: impl Fn(&mut Vec<u8>)) {
    let mut bytes = std::fs::read(d.join(from)).unwrap();
    edit(&mut bytes);
    std::fs::write(d.join(to), bytes).unwrap();
    std::fs::copy(
        d.join(format!("{from}.manifest.json")),
        d.join(format!("{to}.manifest.json")),
    )
    .unwrap();
}

#[test]
fn merge_of_good_shards_equals_the_unsharded_run_and_has_its_own_manifest() {
    let d = scratch("merge-good");
    shards(&d);
    let o = merge(&d, "m.csv", &["s2.csv", "s0.csv", "s1.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("m.csv")).unwrap(),
        std::fs::read(d.join("all.csv")).unwrap()
    );
    let o = merge(&d, "ms.csv", &["sum0.csv", "sum1.csv", "sum2.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("ms.csv")).unwrap(),
        std::fs::read(d.join("all-sum.csv")).unwrap()
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m.csv.manifest.json")).unwrap())
            .unwrap();
    assert!(m["shard"].is_null());
    assert_eq!(m["outputs"][0].as_str(), Some(p(&d.join("m.csv"))));
    assert_eq!(m["merged_from"].as_array().map(Vec::len), Some(3));
    assert_eq!(
        m["output_bytes"][0].as_u64(),
        Some(std::fs::metadata(d.join("m.csv")).unwrap().len())
    );
}

/// The .npy bytes `b` with their header written again as NumPy's format
/// `version` (2 and 3: a 4-byte header length) and its dict edited by `edit`.
fn npy_header_as(b: &[u8], version: u8, edit: impl Fn(&str) -> String) -> Vec<u8> {
    let hlen = usize::from(u16::from_le_bytes([b[8], b[9]]));
    let dict = edit(std::str::from_utf8(&b[10..10 + hlen]).unwrap().trim_end());
    let len_bytes = if version == 1 { 2 } else { 4 };
    let mut body = dict.into_bytes();
    while !(8 + len_bytes + body.len() + 1).is_multiple_of(64) {
        body.push(b' ');
    }
    body.push(b'\n');
    let mut out = b"\x93NUMPY".to_vec();
    out.extend_from_slice(&[version, 0]);
    match version {
        1 => out.extend_from_slice(&(body.len() as u16).to_le_bytes()),
        _ => out.extend_from_slice(&(body.len() as u32).to_le_bytes()),
    }
    out.extend_from_slice(&body);
    out.extend_from_slice(&b[10 + hlen..]);
    out
}

#[test]
fn merge_reads_npy_shards_of_any_header_version_and_refuses_fortran_order_and_other_dtypes() {
    let d = scratch("merge-npy");
    let o = sweep(&["--summary", p(&d.join("all.npy"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    for i in 0..3 {
        let shard = format!("{i}/3");
        let o = sweep(&[
            "--summary",
            p(&d.join(format!("n{i}.npy"))),
            "--shard",
            &shard,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for version in [2, 3] {
        let name = format!("v{version}.npy");
        tampered(&d, "n1.npy", &name, |b| {
            *b = npy_header_as(b, version, str::to_string)
        });
        let out = format!("m{version}.npy");
        let o = merge(&d, &out, &["n0.npy", &name, "n2.npy"]);
        assert!(o.status.success(), "version {version}: {}", stderr(&o));
        assert_eq!(
            std::fs::read(d.join(&out)).unwrap(),
            std::fs::read(d.join("all.npy")).unwrap(),
            "a version {version} header reads as the shard's own"
        );
    }
    tampered(&d, "n1.npy", "fortran.npy", |b| {
        *b = npy_header_as(b, 1, |h| {
            h.replace("'fortran_order': False", "'fortran_order': True")
        })
    });
    tampered(&d, "n1.npy", "big.npy", |b| {
        *b = npy_header_as(b, 1, |h| h.replace("'<f8'", "'>f8'"))
    });
    tampered(&d, "n1.npy", "f4.npy", |b| {
        *b = npy_header_as(b, 1, |h| h.replace("'<f8'", "'<f4'"))
    });
    for (name, needle) in [
        ("fortran.npy", "fortran_order is True"),
        ("big.npy", "dtype '>f8'; allowed: '<f8'"),
        ("f4.npy", "dtype '<f4'; allowed: '<f8'"),
    ] {
        let o = merge(&d, "x.npy", &["n0.npy", name, "n2.npy"]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{name}: {}", stderr(&o));
        assert!(!d.join("x.npy").exists());
    }
}

#[test]
fn a_killed_npy_run_resumes_to_the_uninterrupted_runs_bytes() {
    let d = scratch("npy-resume");
    let o = sweep(&[
        "--out",
        p(&d.join("plain.npy")),
        "--summary",
        p(&d.join("plain-sum.npy")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (run, out, sum) = (d.join("run"), d.join("r.npy"), d.join("r-sum.npy"));
    let chunked = |more: &[&str], env: &[(&str, &str)]| {
        let mut args: Vec<&str> = SWEEP.to_vec();
        args.extend_from_slice(&["--lanes", "30", "--chunk-lanes", "7"]);
        args.extend_from_slice(&["--out", p(&out), "--summary", p(&sum)]);
        args.extend_from_slice(&["--run-dir", p(&run)]);
        args.extend_from_slice(more);
        common::run_binary(&args, env)
    };
    let lost = chunked(&[], &[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "2")]);
    assert_eq!(lost.status.code(), Some(1), "{}", stderr(&lost));
    // The finished chunks hold the rows as the .npy files will: float64.
    let chunk = std::fs::read(run.join("chunk-000001.summary.f8")).unwrap();
    assert_eq!(chunk.len(), 7 * 7 * 8, "7 lanes of 7 float64 columns");
    let o = chunked(&["--resume"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (a, b) in [("plain.npy", "r.npy"), ("plain-sum.npy", "r-sum.npy")] {
        assert_eq!(
            std::fs::read(d.join(a)).unwrap(),
            std::fs::read(d.join(b)).unwrap(),
            "{b}"
        );
    }
}

#[test]
fn merge_refuses_bad_shards_with_exit_2_and_writes_nothing() {
    let d = scratch("merge-bad");
    shards(&d);
    // Truncated in place at a line end (the manifest's size no longer holds),
    // and truncated mid-line under another name (its manifest copied).
    let s1 = std::fs::read(d.join("s1.csv")).unwrap();
    let cut = s1[..s1.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    tampered(&d, "s1.csv", "trunc.csv", |b| b.truncate(cut));
    tampered(&d, "s1.csv", "part.csv", |b| b.truncate(b.len() - 7));
    // A summary row of another lane (lane 0 is shard 0's).
    tampered(&d, "sum1.csv", "range.csv", |b| {
        let t = String::from_utf8(b.clone()).unwrap();
        let row0 = std::fs::read_to_string(d.join("sum0.csv")).unwrap();
        let first = row0.lines().nth(1).unwrap().to_string();
        let mut lines: Vec<&str> = t.lines().collect();
        lines[1] = &first;
        *b = (lines.join("\n") + "\n").into_bytes();
    });
    // A lane given twice and one missing, sizes kept equal.
    tampered(&d, "sum1.csv", "dup.csv", |b| {
        let t = String::from_utf8(b.clone()).unwrap();
        let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
        lines[2] = lines[1].clone();
        *b = (lines.join("\n") + "\n").into_bytes();
    });
    let cases: [(&str, &[&str], &str); 7] = [
        ("x.csv", &["s0.csv", "s1.csv", "sum2.csv"], "header"),
        ("x.csv", &["sum0.csv", "s1.csv", "s2.csv"], "header"),
        ("x.csv", &["s0.csv", "trunc.csv", "s2.csv"], ""),
        ("x.csv", &["s0.csv", "part.csv", "s2.csv"], "cut short"),
        (
            "x.csv",
            &["sum0.csv", "range.csv", "sum2.csv"],
            "outside the shard",
        ),
        ("x.csv", &["sum0.csv", "dup.csv", "sum2.csv"], "twice"),
        (
            "sum0.csv",
            &["sum0.csv", "sum1.csv", "sum2.csv"],
            "is also the input",
        ),
    ];
    let before = std::fs::read(d.join("sum0.csv")).unwrap();
    for (out, inputs, needle) in cases {
        let o = merge(&d, out, inputs);
        assert_eq!(o.status.code(), Some(2), "{inputs:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{inputs:?}: {}", stderr(&o));
        assert!(!d.join("x.csv").exists() && !d.join("x.csv.manifest.json").exists());
        assert!(partials(&d).is_empty());
    }
    assert_eq!(
        std::fs::read(d.join("sum0.csv")).unwrap(),
        before,
        "shard 0 intact"
    );
    // Missing and doubled shards, and the manifest of an input as output.
    for (out, inputs, needle) in [
        ("x.csv", &["s0.csv", "s1.csv"][..], "missing"),
        (
            "x.csv",
            &["s0.csv", "s1.csv", "s1.csv", "s2.csv"][..],
            "twice",
        ),
        (
            "s0.csv.manifest.json",
            &["s0.csv", "s1.csv", "s2.csv"][..],
            "is also the input",
        ),
    ] {
        let o = merge(&d, out, inputs);
        assert_eq!(o.status.code(), Some(2), "{inputs:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
    }
    assert!(!d.join("x.csv").exists());
    // Truncated in place at a line end: the size its manifest recorded fails.
    std::fs::write(d.join("s1.csv"), &s1[..cut]).unwrap();
    let o = merge(&d, "x.csv", &["s0.csv", "s1.csv", "s2.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
    assert!(!d.join("x.csv").exists());
}

#[test]
fn run_dir_resume_reports_reuse_keeps_its_chunking_and_tidies_up() {
    let d = scratch("rundir");
    let run = d.join("run");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    assert!(sweep(&["--out", p(&a)]).status.success());
    let chunked = |extra: &[&str], env: &[(&str, &str)]| {
        let mut args: Vec<&str> = SWEEP.to_vec();
        args.extend_from_slice(&["--lanes", "30", "--out", p(&b), "--run-dir", p(&run)]);
        args.extend_from_slice(extra);
        common::run_binary(&args, env)
    };
    let killed = chunked(
        &["--chunk-lanes", "7"],
        &[("SDSWEEP_ABORT_AFTER_CHUNK", "1")],
    );
    assert_eq!(killed.status.code(), Some(1));
    // Another chunking is refused, naming the run's own.
    let other = chunked(&["--resume", "--chunk-lanes", "5"], &[]);
    assert_eq!(other.status.code(), Some(2));
    assert!(
        stderr(&other).contains("--chunk-lanes 7"),
        "{}",
        stderr(&other)
    );
    // Without the flag the run's own chunking is kept.
    let resumed = chunked(&["--resume"], &[]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert!(
        stderr(&resumed).contains("reused 2 finished chunks (14 lanes), computed 3 (16 lanes)"),
        "{}",
        stderr(&resumed)
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("b.csv.manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["lanes"]["computed"].as_u64(), Some(16));
    assert_eq!(m["lanes"]["reused"].as_u64(), Some(14));
    // The run directory keeps its state, not a second copy of the rows.
    assert_eq!(names(&run), vec!["run.json".to_string()]);
    let again = chunked(&["--resume"], &[]);
    assert!(again.status.success());
    assert!(
        stderr(&again).contains("the run is complete"),
        "{}",
        stderr(&again)
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn run_dir_default_chunks_hold_seconds_of_work_not_the_whole_run() {
    let d = scratch("rundir-default");
    let run = d.join("run");
    // 200000 lanes x 3002 periods x 500 steps, two samples each: hours of
    // CPU work, though the memory-based chunk (the old default) would hold
    // it all in one chunk. The test hook stops the run at its first chunk.
    let o = common::run_binary(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1.4",
            "--lanes",
            "200000",
            "--transient",
            "3000",
            "--samples",
            "2",
            "--p-max",
            "1",
            "--backend",
            "cpu",
            "--summary",
            p(&d.join("s.csv")),
            "--run-dir",
            p(&run),
        ],
        &[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "0")],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap();
    let chunk = state["plan"]["chunk"].as_u64().unwrap();
    assert!((1..50_000).contains(&chunk), "chunk of {chunk} lanes");
}
