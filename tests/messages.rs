//! What the binary says about where it runs: adapters with unique names
//! that `--adapter` picks by name or backend, one `running on` line that
//! names the adapter's type and the precision once, no stray driver
//! warnings, and the bench table in three significant digits.

use common::binary::{assert_exit, run_ok, stderr};
use std::path::Path;
use std::process::{Command, Output};

mod common;

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("messages", name)
}

/// `sdsweep devices --format json`, one object per adapter.
fn devices() -> Vec<serde_json::Value> {
    let out = run_ok(&["devices", "--format", "json"], &[]);
    if out.stdout.is_empty() {
        assert!(
            !sdsweep::gpu::require_gpu(),
            "SDSWEEP_REQUIRE_GPU=1 but no adapter: {}",
            stderr(&out)
        );
        return Vec::new();
    }
    serde_json::from_slice::<serde_json::Value>(&out.stdout)
        .expect("JSON")
        .as_array()
        .cloned()
        .expect("an array of adapters")
}

/// A four-lane sweep into `dir` on `adapter`.
fn tiny_sweep(dir: &Path, adapter: &str) -> Output {
    let out = dir.join(format!("s-{adapter}.csv"));
    common::run_binary(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "4",
            "--transient",
            "4",
            "--samples",
            "4",
            "--quiet",
            "--adapter",
            adapter,
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    )
}

/// The `running on` line of a run's stderr.
fn running_line(err: &str) -> &str {
    err.lines()
        .find(|l| l.starts_with("sdsweep: running on "))
        .unwrap_or_else(|| panic!("no `running on` line in: {err}"))
}

#[test]
fn every_adapter_has_a_unique_name_that_carries_its_backend() {
    let rows = devices();
    let names: Vec<&str> = rows.iter().map(|r| r["name"].as_str().unwrap()).collect();
    let mut unique = names.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "names repeat: {names:?}");
    for r in &rows {
        let (name, backend) = (r["name"].as_str().unwrap(), r["backend"].as_str().unwrap());
        assert!(
            name.contains(&format!("[{backend}]")),
            "{name} lacks [{backend}]"
        );
    }
}

#[test]
fn unique_names_add_the_backend_and_count_identical_cards() {
    let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
        v.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    };
    let names = sdsweep::gpu::unique_names(&pairs(&[
        ("llvmpipe (LLVM 15.0.6, 256 bits)", "vulkan"),
        ("llvmpipe (LLVM 15.0.6, 256 bits)", "gl"),
        ("RTX 4090", "vulkan"),
        ("RTX 4090", "vulkan"),
    ]));
    assert_eq!(
        names,
        [
            "llvmpipe (LLVM 15.0.6, 256 bits) [vulkan]",
            "llvmpipe (LLVM 15.0.6, 256 bits) [gl]",
            "RTX 4090 [vulkan] #1",
            "RTX 4090 [vulkan] #2",
        ]
    );
    let backends: Vec<String> = ["vulkan", "gl", "vulkan", "vulkan"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let pick = |f: &str| sdsweep::gpu::pick_adapter(&names, &backends, f);
    assert_eq!(pick("gl"), Some(1), "a backend picks its best adapter");
    assert_eq!(pick("VULKAN"), Some(0));
    assert_eq!(pick("llvmpipe (LLVM 15.0.6, 256 bits) [gl]"), Some(1));
    assert_eq!(
        pick("4090"),
        Some(2),
        "part of a name: the first that has it"
    );
    assert_eq!(pick("#2"), Some(3));
    assert_eq!(pick("metal"), None);
}

#[test]
fn adapter_vulkan_and_adapter_gl_select_that_backends_adapter() {
    let rows = devices();
    let d = scratch("backend");
    let backends: Vec<&str> = rows
        .iter()
        .map(|r| r["backend"].as_str().unwrap())
        .collect();
    if sdsweep::gpu::require_gpu() {
        // This machine's lavapipe and Mesa GL llvmpipe (the case).
        for want in ["vulkan", "gl"] {
            assert!(backends.contains(&want), "no {want} adapter: {rows:?}");
        }
    }
    for r in &rows {
        let backend = r["backend"].as_str().unwrap();
        let name = r["name"].as_str().unwrap();
        let o = tiny_sweep(&d, backend);
        let err = stderr(&o);
        assert!(o.status.success(), "--adapter {backend}: {err}");
        let line = running_line(&err);
        assert!(
            line.contains(&format!("[{backend}]")),
            "--adapter {backend} ran elsewhere: {line}"
        );
        // The first adapter listed of a backend is the one it picks.
        let first = rows
            .iter()
            .find(|x| x["backend"] == backend)
            .map(|x| x["name"].as_str().unwrap());
        if first == Some(name) {
            assert!(line.contains(name), "{line} is not {name}");
            let manifest =
                std::fs::read_to_string(d.join(format!("s-{backend}.csv.manifest.json")))
                    .expect("the manifest");
            let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
            assert!(
                m["adapter"].as_str().unwrap().starts_with(name),
                "manifest adapter {}",
                m["adapter"]
            );
        }
    }
}

#[test]
fn the_running_line_names_the_adapter_type_and_the_precision_once() {
    let rows = devices();
    let d = scratch("running");
    for r in &rows {
        let name = r["name"].as_str().unwrap();
        let o = tiny_sweep(&d, name);
        let err = stderr(&o);
        assert!(o.status.success(), "--adapter {name}: {err}");
        let line = running_line(&err);
        assert!(!line.contains("running on gpu "), "{line}");
        let words = match r["device_type"].as_str().unwrap() {
            "cpu" => "a software (CPU) adapter",
            "discrete_gpu" => "a discrete GPU",
            "integrated_gpu" => "an integrated GPU",
            "virtual_gpu" => "a virtual GPU",
            _ => "an adapter of unknown type",
        };
        assert!(line.contains(words), "{line} lacks {words:?}");
        let precision = line.matches("f64").count() + line.matches("f32").count();
        assert_eq!(precision, 1, "the precision once: {line}");
    }
    // The CPU path names itself, and its precision once too.
    let out = d.join("cpu.csv");
    let o = run_ok(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "2",
            "--transient",
            "2",
            "--samples",
            "2",
            "--quiet",
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let err = stderr(&o);
    let line = running_line(&err);
    assert!(line.contains("cpu"), "{line}");
    assert_eq!(line.matches("f64").count(), 1, "{line}");
}

#[test]
fn run_json_names_the_engine_once() {
    let d = scratch("runjson");
    let out = d.join("s.csv");
    let rd = d.join("rd");
    let o = run_ok(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "4",
            "--transient",
            "2",
            "--samples",
            "2",
            "--quiet",
            "--run-dir",
            rd.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rd.join("run.json")).expect("run.json"))
            .unwrap();
    let engine = run["engine"].as_str().unwrap();
    assert!(!engine.contains("gpu gpu"), "{engine}");
    let line = running_line(&stderr(&o)).to_string();
    let adapter = engine.split("; lanes in ").next().unwrap();
    assert!(
        line.contains(adapter),
        "run.json's {engine:?} against {line:?}"
    );
    assert_eq!(
        engine.matches("f64").count() + engine.matches("f32").count(),
        1,
        "{engine}"
    );
}

#[test]
fn an_adapter_no_device_has_is_refused_in_one_line_that_lists_the_names() {
    let rows = devices();
    let d = scratch("noadapter");
    let o = tiny_sweep(&d, "no-such-adapter");
    // A runtime error, as the Python package's tests hold it (exit 1).
    let err = assert_exit(&o, 1, "--adapter no-such-adapter", "unknown adapter");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    for r in &rows {
        assert!(err.contains(r["name"].as_str().unwrap()), "{err}");
    }
}

#[test]
fn adapter_all_says_when_it_runs_f32_for_want_of_f64_on_one_adapter() {
    let rows = devices();
    let has = |f: bool| rows.iter().any(|r| r["f64"] == f);
    if !(has(true) && has(false)) {
        eprintln!("SKIPPED adapter_all note: not a mix of f64 and f32-only adapters");
        return;
    }
    let d = scratch("all");
    let o = tiny_sweep(&d, "all");
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("--adapter all runs every adapter in f32"),
        "no word of the drop to f32: {err}"
    );
}

#[test]
fn without_xdg_runtime_dir_no_driver_warning_reaches_stderr() {
    let d = scratch("xdg");
    let out = d.join("s.csv");
    for args in [
        vec!["devices"],
        vec![
            "bifurcation",
            "--vary",
            "f",
            "--from",
            "0",
            "--to",
            "1",
            "--lanes",
            "2",
            "--transient",
            "2",
            "--samples",
            "2",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
            .args(&args)
            .env_remove("XDG_RUNTIME_DIR")
            .output()
            .expect("the binary runs");
        let err = stderr(&o);
        assert!(o.status.success(), "{args:?}: {err}");
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{args:?}: {err}");
        // An invalid value is replaced as well.
        let o = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
            .args(&args)
            .env("XDG_RUNTIME_DIR", d.join("missing"))
            .output()
            .expect("the binary runs");
        let err = stderr(&o);
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{args:?}: {err}");
    }
}

/// Significant digits of a decimal number as printed (`0.0123`: 3).
fn significant_digits(token: &str) -> usize {
    let mantissa = token.split(['e', 'E']).next().unwrap_or("");
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').len()
}

#[test]
fn the_bench_table_prints_three_significant_digits_and_json_every_one() {
    let args = [
        "bench",
        "--cpu-only",
        "--cpu-lanes",
        "8",
        "--transient",
        "2",
        "--samples",
        "2",
        "--steps-per-period",
        "20",
    ];
    let table = String::from_utf8(run_ok(&args, &[]).stdout).unwrap();
    let mut numbers = 0;
    for line in table
        .lines()
        .skip_while(|l| !l.starts_with("backend"))
        .skip(1)
    {
        for token in line.split_whitespace() {
            let fractional = token.contains('.') || token.contains('e');
            if fractional && token.parse::<f64>().is_ok() {
                numbers += 1;
                assert!(significant_digits(token) <= 3, "{token} in {line}");
            }
        }
    }
    assert!(numbers >= 3, "no timings in: {table}");
    let json: serde_json::Value =
        serde_json::from_slice(&run_ok(&[&args[..], &["--format", "json"]].concat(), &[]).stdout)
            .unwrap();
    let rate = json["rows"][0]["lane_steps_per_s"].as_f64().unwrap();
    assert!(
        significant_digits(&rate.to_string()) > 3,
        "JSON keeps full precision: {rate}"
    );
}
