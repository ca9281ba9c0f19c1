//! Outputs byte for byte as the binary wrote them before the library-first
//! restructuring (commit 30413ad, built from that tree): the README's main
//! command, a CSV and a .npy sweep, a continuation sweep, a basin map, a
//! regime map, a resumed run, a merged shard set and every figure (CSV and
//! PNG), each with every flag given explicitly so that changed defaults do
//! not count as changes, on the native CPU path (f64; the GPU's bits
//! depend on the adapter, and the GPU is checked against this path
//! elsewhere). Manifests are left out (they hold times and versions), and
//! so are index.md's wall times and rates and a run directory's chunk
//! files (its working state, not an output).
//!
//! `tests/golden/outputs.txt` holds one line per file: `case/file bytes
//! fnv1a64`. It is written only on purpose, by a named binary:
//!
//!     SDSWEEP_GOLDEN_WRITE=1 SDSWEEP_GOLDEN_BIN=/path/to/old/sdsweep \
//!         cargo test --release --test golden
//!
//! A change that is meant to change numbers regenerates it and says so in
//! its commit; any other change must leave it as it is.

use sdsweep::run::fnv1a;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const GOLDEN: &str = "tests/golden/outputs.txt";

/// The model and start, every flag given.
const MODEL: &[&str] = &[
    "--steps-per-period",
    "200",
    "--alpha",
    "0.4",
    "--g1",
    "2",
    "--mu-s",
    "0.1",
    "--mu-k",
    "0.05",
    "--v0",
    "0.2",
    "--c",
    "0.048",
    "--w",
    "1.08",
    "--x0",
    "0.12",
    "--y0",
    "0.01",
];
const ENGINE: &[&str] = &["--backend", "cpu", "--precision", "f64", "--quiet"];
const SHORT: &[&str] = &["--transient", "40", "--samples", "16", "--p-max", "8"];

/// One run of the binary: its arguments (`{D}` is the case's directory)
/// and environment.
struct Step {
    args: Vec<String>,
    env: Vec<(&'static str, &'static str)>,
}

fn step(parts: &[&[&str]]) -> Step {
    Step {
        args: parts.concat().iter().map(|s| s.to_string()).collect(),
        env: Vec::new(),
    }
}

fn cases() -> Vec<(&'static str, Vec<Step>)> {
    let f_range: &[&str] = &["--vary", "f", "--from", "0", "--to", "1.4"];
    let mut resume_first = step(&[
        &["bifurcation"],
        f_range,
        &[
            "--lanes",
            "80",
            "--chunk-lanes",
            "20",
            "--run-dir",
            "{D}/rd",
        ],
        SHORT,
        ENGINE,
        &["--summary", "{D}/summary.csv"],
    ]);
    resume_first.env.push(("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "2"));
    let mut resume_rest = step(&[]);
    resume_rest.args = resume_first.args.clone();
    resume_rest.args.push("--resume".into());
    let shard = |i: usize| {
        let mut s = step(&[&["bifurcation"], f_range, &["--lanes", "90"], SHORT, ENGINE]);
        s.args.extend([
            "--shard".into(),
            format!("{i}/3"),
            "--summary".into(),
            format!("{{D}}/s{i}.csv"),
            "--out".into(),
            format!("{{D}}/o{i}.npy"),
        ]);
        s
    };
    vec![
        (
            "readme",
            vec![step(&[
                &["bifurcation"],
                f_range,
                &[
                    "--lanes",
                    "1400",
                    "--transient",
                    "200",
                    "--samples",
                    "100",
                    "--p-max",
                    "50",
                ],
                &MODEL[2..],
                &["--steps-per-period", "500"],
                ENGINE,
                &[
                    "--out",
                    "{D}/samples.csv",
                    "--summary",
                    "{D}/summary.csv",
                    "--png",
                    "{D}/bifurcation.png",
                ],
                &["--png-size", "1200x800", "--dpi", "100"],
            ])],
        ),
        (
            "bif",
            vec![step(&[
                &["bifurcation"],
                f_range,
                &["--lanes", "120"],
                SHORT,
                MODEL,
                ENGINE,
                &[
                    "--summary",
                    "{D}/summary.csv",
                    "--out",
                    "{D}/samples.csv",
                    "--png",
                    "{D}/bif.png",
                ],
                &["--png-size", "400x300", "--dpi", "96"],
            ])],
        ),
        (
            "bifnpy",
            vec![step(&[
                &["bifurcation"],
                f_range,
                &["--lanes", "60"],
                SHORT,
                MODEL,
                ENGINE,
                &["--summary", "{D}/summary.npy", "--out", "{D}/samples.npy"],
            ])],
        ),
        (
            "cont",
            vec![step(&[
                &[
                    "bifurcation",
                    "--vary",
                    "f",
                    "--values",
                    "0.36,0.365,0.37,0.375,0.38",
                ],
                &["--continuation", "both", "--runs", "2"],
                SHORT,
                MODEL,
                ENGINE,
                &["--summary", "{D}/summary.csv", "--out", "{D}/samples.csv"],
            ])],
        ),
        (
            "basin",
            vec![step(&[
                &[
                    "basin",
                    "--x",
                    "-0.4:0.4:12",
                    "--y",
                    "-0.3:0.3:10",
                    "--f",
                    "0",
                ],
                &[
                    "--transient",
                    "40",
                    "--samples",
                    "32",
                    "--p-max",
                    "16",
                    "--match-tol",
                    "0.001",
                ],
                ENGINE,
                &[
                    "--out",
                    "{D}/basin.csv",
                    "--labels",
                    "{D}/labels.csv",
                    "--png",
                    "{D}/basin.png",
                ],
                &["--png-size", "300x300", "--dpi", "96"],
            ])],
        ),
        (
            "regime",
            vec![step(&[
                &[
                    "regime",
                    "--vary",
                    "f",
                    "0:1.4:12",
                    "--vary",
                    "w",
                    "0.8:1.3:6",
                ],
                SHORT,
                ENGINE,
                &["--out", "{D}/regime.csv"],
            ])],
        ),
        ("resume", vec![resume_first, resume_rest]),
        (
            "merge",
            vec![
                shard(0),
                shard(1),
                shard(2),
                step(&[&[
                    "merge",
                    "--out",
                    "{D}/summary.csv",
                    "{D}/s0.csv",
                    "{D}/s1.csv",
                    "{D}/s2.csv",
                ]]),
                step(&[&[
                    "merge",
                    "--out",
                    "{D}/samples.npy",
                    "{D}/o0.npy",
                    "{D}/o1.npy",
                    "{D}/o2.npy",
                ]]),
            ],
        ),
        (
            "figures",
            vec![step(&[
                &[
                    "figures",
                    "--out",
                    "{D}/figs",
                    "--backend",
                    "cpu",
                    "--quiet",
                ],
                &["--png-size", "640x480", "--dpi", "96"],
            ])],
        ),
    ]
}

/// Runs every case with `bin` under `root`; one line per output file.
fn outputs(bin: &Path, root: &Path) -> Vec<String> {
    let mut lines = Vec::new();
    for (name, steps) in cases() {
        let dir = root.join(name);
        fs::create_dir_all(&dir).unwrap();
        let d = dir.to_str().unwrap();
        let mut stdout = Vec::new();
        for s in steps {
            let args: Vec<String> = s.args.iter().map(|a| a.replace("{D}", d)).collect();
            let out = Command::new(bin)
                .args(&args)
                .envs(s.env.iter().copied())
                .env("XDG_RUNTIME_DIR", std::env::temp_dir())
                .output()
                .unwrap();
            stdout.extend(
                String::from_utf8_lossy(&out.stdout)
                    .replace(d, "{D}")
                    .bytes(),
            );
            stdout.extend(format!("exit {:?}\n", out.status.code()).bytes());
        }
        fs::write(dir.join("stdout.txt"), stdout).unwrap();
        let mut found = Vec::new();
        collect(&dir, &mut found);
        found.sort();
        for f in found {
            let rel = f.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            // Manifests hold times; a run directory's chunk files are its
            // working state (a finished one drops them), not outputs.
            if rel.ends_with(".json") || rel.contains("/rd/") {
                continue;
            }
            let mut bytes = fs::read(&f).unwrap();
            if rel.ends_with("index.md") {
                bytes = without_times(&String::from_utf8_lossy(&bytes)).into_bytes();
            }
            lines.push(format!("{rel} {} {:016x}", bytes.len(), fnv1a(&bytes)));
        }
    }
    lines
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// index.md with its wall times and rates replaced by `T`: the words
/// `N s wall time`, `N s on` and `N lane-steps/s`.
fn without_times(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let words: Vec<&str> = line.split(' ').collect();
        for (i, w) in words.iter().enumerate() {
            let next = words.get(i + 1).copied().unwrap_or("");
            let after = words.get(i + 2).copied().unwrap_or("");
            let timed = (next == "s" && (after.starts_with("wall") || after.starts_with("on")))
                || next.starts_with("lane-steps/s");
            let number = w.trim_start_matches(['(', '~']);
            if timed && number.parse::<f64>().is_ok() {
                out.push_str(&w[..w.len() - number.len()]);
                out.push('T');
            } else {
                out.push_str(w);
            }
            if i + 1 < words.len() {
                out.push(' ');
            }
        }
    }
    out
}

#[test]
fn index_times_are_masked_and_nothing_else() {
    let t = "ran in 12.5 s wall time, (3.1e8 lane-steps/s); 4 s on cpu\nperiod 3 s of data\n";
    assert_eq!(
        without_times(t),
        "ran in T s wall time, (T lane-steps/s); T s on cpu\nperiod 3 s of data\n"
    );
}

#[test]
fn outputs_are_byte_identical_to_the_golden_set() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("golden");
    let _ = fs::remove_dir_all(&root);
    let write = std::env::var_os("SDSWEEP_GOLDEN_WRITE").is_some();
    let bin = match std::env::var_os("SDSWEEP_GOLDEN_BIN") {
        Some(b) => PathBuf::from(b),
        None => PathBuf::from(env!("CARGO_BIN_EXE_sdsweep")),
    };
    let got = outputs(&bin, &root);
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if write {
        fs::create_dir_all(golden.parent().unwrap()).unwrap();
        fs::write(&golden, got.join("\n") + "\n").unwrap();
        return;
    }
    let want: Vec<String> = fs::read_to_string(&golden)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert!(
        want.len() > 40,
        "the golden set lists only {} files",
        want.len()
    );
    let missing: Vec<_> = want.iter().filter(|w| !got.contains(w)).collect();
    let extra: Vec<_> = got.iter().filter(|g| !want.contains(g)).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "outputs differ from {GOLDEN} (under {}):\nexpected, not written:\n{missing:#?}\nwritten, not expected:\n{extra:#?}",
        root.display()
    );
}
