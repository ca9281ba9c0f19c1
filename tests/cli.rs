//! The binary: every analytic number it prints is the library's number, bad
//! input gets one line and exit code 2 with no file left behind.

use common::binary::{Cli, assert_bad_input, assert_exit, run_ok, stderr};
use sdsweep::analysis;
use sdsweep::model::Params;
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

fn sdsweep(args: &[&str]) -> Output {
    common::run_binary(args, &[])
}

/// What a successful run of `args` prints on stdout, as JSON.
fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&run_ok(args, &[]).stdout).expect("JSON on stdout")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

#[test]
fn fold_prints_the_librarys_alpha_star_0_4955() {
    let v = json(&[
        "fold", "--vary", "alpha", "--mu-k", "0.1", "--format", "json",
    ]);
    let lib = analysis::fold_alpha(&Params {
        mu_k: 0.1,
        ..Params::default()
    })
    .unwrap();
    let printed = v["alpha_star"].as_f64().unwrap();
    assert_eq!(printed, lib.value, "one code path, every digit");
    assert!((printed - 0.4955).abs() < 5e-5, "{printed}");
}

#[test]
fn fold_prints_the_librarys_mu_k_star_0_1331() {
    let v = json(&[
        "fold", "--vary", "mu-k", "--alpha", "0.4", "--format", "json",
    ]);
    let lib = analysis::fold_mu_k(&Params::default()).unwrap();
    let printed = v["mu_k_star"].as_f64().unwrap();
    assert_eq!(printed, lib.value);
    assert!((printed - 0.1331).abs() < 5e-5, "{printed}");
}

#[test]
fn energies_prints_the_librarys_numbers() {
    // The energies are those of the unforced, undamped system: c = f = 0.
    let v = json(&["energies", "--v0", "0.2", "--format", "json"]);
    let e = analysis::energies(&Params::unforced(0.2)).unwrap();
    for (key, want) in [
        ("h0", e.h0),
        ("e_b", e.e_b),
        ("e_s", e.e_s),
        ("x_r1", e.x_r1),
        ("x_r2", e.x_r2),
        ("v0_star", e.v0_star),
        ("v0_star2", e.v0_star2),
        ("x_l1", e.x_l1.unwrap()),
        ("x_l2", e.x_l2.unwrap()),
    ] {
        assert_eq!(v[key].as_f64(), Some(want), "{key}");
    }
}

#[test]
fn equilibria_csv_lists_the_three_equilibria_of_the_library() {
    let out = run_ok(&["equilibria", "--format", "csv"], &[]);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("x,x_closed_form,kind"));
    let xs: Vec<f64> = lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let lib: Vec<f64> = analysis::equilibria(&Params::default())
        .iter()
        .map(|e| e.x)
        .collect();
    assert_eq!(xs, lib);
    assert_eq!(xs.len(), 3);
}

#[test]
fn orbit_writes_t_x_y_mode_with_exact_stick() {
    let d = scratch("orbit");
    let path = d.join("orbit.csv");
    Cli::new("orbit")
        .flag("--f", 0.06)
        .flag("--periods", 10)
        .path("--out", &path)
        .run_ok();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x,y,mode"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 5000);
    let stuck: Vec<_> = rows.iter().filter(|r| r[3] == "stick").collect();
    assert!(!stuck.is_empty());
    assert!(stuck.iter().all(|r| r[2].parse::<f64>().unwrap() == 0.2));
}

#[test]
fn bifurcation_writes_both_csvs_on_the_cpu_path() {
    // The command, with the GPU ruled out as on a machine without one.
    let d = scratch("bif");
    let (s, u) = (d.join("samples.csv"), d.join("summary.csv"));
    Cli::new("bifurcation")
        .args(&[
            "--vary", "f", "--from", "0", "--to", "1.4", "--lanes", "1400",
        ])
        .flag("--backend", "cpu")
        .path("--out", &s)
        .path("--summary", &u)
        .run_ok();
    let samples = std::fs::read_to_string(&s).unwrap();
    assert!(samples.starts_with("f,lane,k,x,y,mode\n"));
    assert_eq!(samples.lines().count(), 1 + 1400 * 100);
    let summary = std::fs::read_to_string(&u).unwrap();
    assert!(
        summary.starts_with("f,lane,period,stick_fraction,above_fraction,stick_episodes,status\n")
    );
    assert_eq!(summary.lines().count(), 1401);
    assert!(summary.lines().skip(1).all(|l| l.ends_with(",ok")));
    // The summary shows the paper's regimes: period 1 at f = 0.06 (lane 60).
    let lane60: Vec<&str> = summary.lines().nth(61).unwrap().split(',').collect();
    assert_eq!((lane60[1], lane60[2]), ("60", "1"), "{lane60:?}");
}

#[test]
fn bad_input_gets_one_line_exit_2_and_no_file() {
    let d = scratch("bad");
    let out = d.join("o.csv");
    let o = out.to_str().unwrap();
    let dir = d.to_str().unwrap();
    assert_bad_input(
        &["fold", "--vary", "alpha", "--alpha", "nan"],
        "--alpha",
        &d,
    );
    assert_bad_input(&["equilibria", "--mu-k", "0.2"], "--mu-k", &d);
    assert_bad_input(&["orbit", "--periods", "0", "--out", o], "--periods", &d);
    assert_bad_input(&["orbit", "--out", dir], "is a directory", &d);
    assert_bad_input(
        &[
            "orbit", "--alpha", "3", "--g1", "2.5", "--x0", "6", "--out", o,
        ],
        "normal force",
        &d,
    );
    assert_bad_input(
        &["orbit", "--steps-per-period", "3", "--out", o],
        "--steps-per-period",
        &d,
    );
    assert_bad_input(&["orbit", "--w", "0", "--out", o], "--period", &d);
    assert_bad_input(
        &["bifurcation", "--vary", "beta", "--values", "1", "--out", o],
        "--vary",
        &d,
    );
    assert_bad_input(
        &[
            "bifurcation",
            "--vary",
            "v0",
            "--values",
            "0.2,-0.1",
            "--out",
            o,
        ],
        "--v0",
        &d,
    );
    let bif = Cli::new("bifurcation")
        .args(&["--vary", "f", "--from", "0", "--to", "1", "--lanes", "4"])
        .path("--out", &out)
        .flag("--p-max", 0);
    assert_bad_input(bif.to_args(), "--p-max", &d);
}

#[test]
fn manifests_parse_and_round_trip_into_the_same_run() {
    use sdsweep::output::manifest::Manifest;
    let d = scratch("manifest");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    Cli::new("bifurcation")
        .args(&["--vary", "f", "--values", "0.06,0.35,1.3"])
        .flag("--transient", 30)
        .flag("--samples", 8)
        .flag("--backend", "cpu")
        .path("--out", &a)
        .run_ok();
    let m = Manifest::read(&Manifest::path_for(&a)).unwrap();
    assert_eq!(m.command, "bifurcation");
    assert_eq!(m.backend, "cpu");
    assert_eq!(m.steps_per_period, 500);
    assert!(m.lane_steps_per_s > 0.0 && m.wall_time_s > 0.0);
    assert_eq!(m.tool, format!("sdsweep {}", env!("CARGO_PKG_VERSION")));
    // JSON round trip.
    let text = serde_json::to_string(&m).unwrap();
    assert_eq!(serde_json::from_str::<Manifest>(&text).unwrap(), m);
    let sweep = m.sweep.clone().unwrap();
    assert_eq!(sweep.axes[0].values, vec![0.06, 0.35, 1.3]);
    assert_eq!(
        sweep.axes[0].axis,
        sdsweep::sweep::Axis::Param(sdsweep::model::Param::F)
    );
    // Its command line, run again (to another file), parses back to the
    // same sweep and reproduces the output byte for byte.
    let mut rerun: Vec<String> = m.args.clone();
    let i = rerun.iter().position(|s| s == "--out").unwrap();
    rerun[i + 1] = b.to_str().unwrap().to_string();
    run_ok(&rerun, &[]);
    let again = Manifest::read(&Manifest::path_for(&b)).unwrap();
    assert_eq!(again.sweep, m.sweep);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn auto_backend_says_on_stderr_where_lanes_run() {
    let d = scratch("auto");
    let path = d.join("s.csv");
    let out = Cli::new("bifurcation")
        .args(&["--vary", "f", "--values", "0.06"])
        .flag("--transient", 5)
        .flag("--samples", 4)
        .path("--out", &path)
        .run_ok();
    let err = stderr(&out);
    assert!(err.contains("running on"), "{err}");
}

#[test]
fn regime_map_writes_period_stick_and_lyapunov_layers() {
    let d = scratch("regime");
    let (csv, png) = (d.join("r.csv"), d.join("r.png"));
    Cli::new("regime")
        .args(&["--vary", "f", "0.06:1.3:3", "--vary", "c", "0.04:0.048:2"])
        .schedule(200, 32, 250)
        .args(&["--lyapunov", "--backend", "cpu"])
        .path("--out", &csv)
        .path("--png", &png)
        .flag("--png-size", "400x300")
        .run_ok();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("f,c,lane,period,stick_fraction,above_fraction,stick_episodes,status,lyapunov")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    // At c = 0.048, f = 0.06 is stick-slip P1 and f = 1.3 pure-slip P1, both with lambda < 0.
    for r in rows
        .iter()
        .filter(|r| r[1] == "0.048" && (r[0] == "0.06" || r[0] == "1.3"))
    {
        assert_eq!(r[3], "1", "{r:?}");
        assert!(r[8].parse::<f64>().unwrap() < 0.0, "{r:?}");
    }
    for layer in ["r.png", "r-stick_fraction.png", "r-lyapunov.png"] {
        assert!(d.join(layer).exists(), "{layer}");
    }
}

#[test]
fn adapter_all_splits_lanes_across_every_adapter() {
    let d = scratch("all");
    let (all, one) = (d.join("all.csv"), d.join("one.csv"));
    let run = |adapter: &str, path: &Path| {
        let cli = Cli::new("bifurcation")
            .args(&["--vary", "f", "--values", "0.06,0.35,0.372,1.3"])
            .flag("--transient", 200)
            .flag("--samples", 16)
            .flag("--precision", "f32")
            .path("--summary", path)
            .path("--out", &d.join(format!("s-{adapter}.csv")));
        let cli = if adapter == "all" {
            cli.flag("--adapter", "all")
        } else {
            cli
        };
        cli.run(&[])
    };
    let o = run("all", &all);
    if !o.status.success() {
        let err = stderr(&o);
        assert!(
            err.contains("no GPU adapter")
                && std::env::var("SDSWEEP_REQUIRE_GPU").as_deref() != Ok("1"),
            "{err}"
        );
        eprintln!("SKIPPED adapter_all: {err}");
        return;
    }
    assert!(stderr(&o).contains("engines:"));
    assert!(run("one", &one).status.success());
    let periods = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().to_string())
            .collect()
    };
    assert_eq!(periods(&all), vec!["1", "2", "4", "1"]);
    assert_eq!(periods(&all), periods(&one));
}

#[test]
fn the_vary_grammar_and_the_old_spellings_give_the_same_outputs() {
    let d = scratch("grammar");
    // The same sweep with its axis spelled two ways: the outputs' bytes.
    let run = |name: &str, axis: &[&str]| {
        let (out, sum) = (
            d.join(format!("{name}.csv")),
            d.join(format!("{name}-sum.csv")),
        );
        Cli::new("bifurcation")
            .args(axis)
            .schedule(20, 10, 100)
            .args(&["--backend", "cpu", "--quiet"])
            .path("--out", &out)
            .path("--summary", &sum)
            .run_ok();
        (std::fs::read(out).unwrap(), std::fs::read(sum).unwrap())
    };
    let range_old = run(
        "range-old",
        &["--vary", "f", "--from", "0", "--to", "1.4", "--lanes", "30"],
    );
    let range_new = run("range-new", &["--vary", "f", "0:1.4:30"]);
    assert!(
        range_old == range_new,
        "--vary f 0:1.4:30 differs from --from/--to/--lanes"
    );
    let list_old = run(
        "list-old",
        &["--vary", "mu-k", "--values", "0.03,0.05,0.07"],
    );
    let list_new = run("list-new", &["--vary", "mu-k", "0.03,0.05,0.07"]);
    assert!(
        list_old == list_new,
        "--vary mu-k a,b,c differs from --values"
    );
    // basin: --vary x0/y0 and the --x/--y shorthands.
    let basin = |name: &str, grid: &[&str]| {
        let out = d.join(format!("{name}.csv"));
        let o = basin_cli(grid).path("--out", &out).run_ok();
        (std::fs::read(out).unwrap(), o.stdout)
    };
    let old = basin("basin-old", &["--x", "0:1:8", "--y", "0:0.5:6"]);
    let new = basin(
        "basin-new",
        &["--vary", "x0", "0:1:8", "--vary", "y0", "0:0.5:6"],
    );
    assert!(old == new, "basin --vary x0/y0 differs from --x/--y");
    let twice = ["--vary", "x0", "0:1:8", "--x", "0:1:8", "--y", "0:1:4"];
    let o = Cli::new("basin")
        .args(&twice)
        .flag("--backend", "cpu")
        .run(&[]);
    assert_exit(&o, 2, "given twice", twice);
    // Values given twice, or not at all: one line, exit 2.
    for axis in [
        &["--vary", "f", "0:1:5", "--values", "0.1"][..],
        &["--vary", "f"],
        &["--vary", "f", "0:1"],
    ] {
        let o = Cli::new("bifurcation")
            .args(axis)
            .flag("--backend", "cpu")
            .flag("--summary", "/tmp/never-written.csv")
            .run(&[]);
        assert_exit(&o, 2, "--vary f", axis);
    }
}

/// The small CPU basin map over `grid` that the basin tests run: p_max 8,
/// 20 transient and 16 sampled periods of 100 steps, quiet.
fn basin_cli(grid: &[&str]) -> Cli {
    Cli::new("basin").args(grid).schedule(20, 16, 100).args(&[
        "--p-max",
        "8",
        "--backend",
        "cpu",
        "--quiet",
    ])
}

#[test]
fn errors_print_their_chain_on_one_line_with_the_exit_code_of_their_kind() {
    let d = scratch("chain");
    let (rd, s) = (d.join("rd"), d.join("s.csv"));
    let sweep = Cli::new("bifurcation")
        .args(&["--vary", "f", "0:1:8"])
        .schedule(2, 4, 32)
        .args(&[
            "--p-max",
            "2",
            "--chunk-lanes",
            "2",
            "--backend",
            "cpu",
            "--quiet",
        ])
        .path("--summary", &s);
    // A failure while running: exit 1, the engine's error and what is kept.
    let o = sweep
        .clone()
        .path("--run-dir", &rd)
        .run(&[("SDSWEEP_FAIL_ENGINE_AT_CHUNK", "1")]);
    let err = assert_exit(&o, 1, "the finished chunks are kept", "a lost device");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("sdsweep: ")).collect();
    assert_eq!(lines.len(), 2, "{err}"); // "running on", then the error
    assert!(
        lines[1].starts_with(
            "sdsweep: GPU: device lost (SDSWEEP_FAIL_ENGINE_AT_CHUNK) (chunk 1); the finished chunks are kept"
        ),
        "{err}"
    );
    // Bad input found below the command line (a run directory that is a
    // file): exit 2, one line naming the flag.
    let o = sweep.path("--run-dir", &rd.join("run.json")).run(&[]);
    let err = assert_exit(&o, 2, "--run-dir", "a run directory that is a file");
    assert!(
        err.lines().any(|l| l.starts_with("sdsweep: --run-dir ")),
        "{err}"
    );
}

/// The `--help` text of a subcommand.
fn help(command: &str) -> String {
    String::from_utf8(run_ok(&[command, "--help"], &[]).stdout).unwrap()
}

/// The help paragraph of `flag` (from its line to the next flag's).
fn flag_help<'a>(help: &'a str, flag: &str) -> &'a str {
    let start = help
        .find(&format!("      {flag} "))
        .or_else(|| help.find(&format!("      {flag}\n")))
        .unwrap_or_else(|| panic!("{flag} in\n{help}"));
    let rest = &help[start + 6..];
    let end = rest[2..].find("\n      --").map_or(rest.len(), |e| e + 2);
    &rest[..end]
}

#[test]
fn every_sweep_takes_the_same_scale_flags_and_every_shared_flag_has_one_default() {
    for command in ["bifurcation", "basin", "regime"] {
        let h = help(command);
        for flag in [
            "--run-dir",
            "--resume",
            "--shard",
            "--chunk-lanes",
            "--max-memory",
        ] {
            flag_help(&h, flag);
        }
        let mib = sdsweep::sweep::limits::DEFAULT_CHUNK_MEMORY_MIB;
        assert!(
            flag_help(&h, "--max-memory").contains(&format!("[default: {mib}]")),
            "{command}: {}",
            flag_help(&h, "--max-memory")
        );
    }
    let d = sdsweep::integrate::Schedule::default();
    for command in ["bifurcation", "basin", "regime", "bench"] {
        let h = help(command);
        for (flag, value) in [
            ("--samples", d.samples),
            ("--transient", d.transient),
            ("--steps-per-period", d.steps_per_period),
        ] {
            assert!(
                flag_help(&h, flag).contains(&format!("[default: {value}]")),
                "{command} {flag}: {}",
                flag_help(&h, flag)
            );
        }
    }
    for command in ["bifurcation", "basin", "regime", "orbit", "sliding-region"] {
        let h = help(command);
        assert!(
            flag_help(&h, "--png-size").contains("[default: 1200x800]"),
            "{command}"
        );
        assert!(
            flag_help(&h, "--alpha").contains("[default: 0.4]"),
            "{command}"
        );
    }
}

#[test]
fn every_table_on_stdout_takes_format_and_bench_keeps_json_as_an_alias() {
    for command in [
        "devices",
        "equilibria",
        "fold",
        "energies",
        "basin",
        "sliding-region",
        "bench",
    ] {
        assert!(
            flag_help(&help(command), "--format").contains("json"),
            "{command}"
        );
    }
    assert!(
        !help("bench").contains("--json"),
        "the old spelling is hidden"
    );
    let bench = Cli::new("bench")
        .args(&["--cpu-only", "--cpu-lanes", "4"])
        .schedule(2, 4, 32);
    let keys = |format: &[&str]| -> Vec<String> {
        let o = bench.clone().args(format).run_ok();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        v.as_object().unwrap().keys().cloned().collect()
    };
    assert_eq!(keys(&["--json"]), keys(&["--format", "json"]));
    let csv = bench.clone().args(&["--format", "csv"]).run_ok();
    let text = String::from_utf8(csv.stdout).unwrap();
    assert!(
        text.lines().next().unwrap().contains("lane_steps_per_s"),
        "{text}"
    );
    let table = String::from_utf8(bench.run_ok().stdout).unwrap();
    assert!(table.starts_with("machine: "), "{table}");
    let both = bench.args(&["--json", "--format", "csv"]).run(&[]);
    assert_exit(&both, 2, "--format", "--json with --format csv");
    let devices = run_ok(&["devices", "--format", "json"], &[]);
    if !devices.stdout.is_empty() {
        let v: serde_json::Value = serde_json::from_slice(&devices.stdout).expect("JSON");
        assert!(
            v.as_array().is_some_and(|a| a[0]["name"].is_string()),
            "{v}"
        );
    }
}

/// stdout of `sdsweep bench` on a small workload with `extra` flags.
fn small_bench(extra: &[&str]) -> String {
    let mut args = vec![
        "bench",
        "--cpu-lanes",
        "4",
        "--transient",
        "2",
        "--samples",
        "4",
        "--steps-per-period",
        "32",
    ];
    args.extend(extra);
    let o = sdsweep(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// [`small_bench`] with `--format json`, parsed.
fn bench_json(extra: &[&str]) -> serde_json::Value {
    let text = small_bench(&[&["--format", "json"], extra].concat());
    serde_json::from_str(&text).expect("JSON on stdout")
}

#[test]
fn bench_json_names_the_machine_the_adapter_and_why_it_ran_so_many_gpu_lanes() {
    use sdsweep::bench::{GPU_AUTO_LANES, SOFTWARE_AUTO_LANES, auto_gpu_lanes};
    let bench_help = help("bench");
    let h = flag_help(&bench_help, "--gpu-lanes");
    for lanes in [GPU_AUTO_LANES, SOFTWARE_AUTO_LANES] {
        assert!(h.contains(&lanes.to_string()), "{h}");
    }
    let cpu_only = bench_json(&["--cpu-only"]);
    assert!(cpu_only["adapter"].is_null() && cpu_only["gpu_lanes"].is_null());
    let auto = bench_json(&[]);
    let host = &auto["host"];
    let (cpu, cores) = (
        host["cpu"].as_str().unwrap(),
        host["cores"].as_u64().unwrap(),
    );
    assert!(
        !cpu.is_empty() && cores >= 1 && host["os"].is_string(),
        "{host}"
    );
    assert_eq!(auto["machine"], format!("{cpu}, {cores} cores"));
    let adapter = &auto["adapter"];
    if adapter.is_null() {
        assert!(
            std::env::var("SDSWEEP_REQUIRE_GPU").as_deref() != Ok("1"),
            "SDSWEEP_REQUIRE_GPU=1 but bench ran no GPU rows"
        );
        eprintln!("SKIPPED bench_json adapter part: no GPU adapter");
        return;
    }
    for field in ["name", "driver", "driver_info", "backend"] {
        assert!(adapter[field].is_string(), "{field} in {adapter}");
    }
    // The adapter's type in `sdsweep devices`' words, and the rule for it.
    let devices = json(&["devices", "--format", "json"]);
    let listed = devices
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"] == adapter["name"])
        .expect("the bench adapter among `sdsweep devices`");
    assert_eq!(adapter["device_type"], listed["device_type"]);
    use wgpu::DeviceType as T;
    let device = match adapter["device_type"].as_str().unwrap() {
        "discrete_gpu" => T::DiscreteGpu,
        "integrated_gpu" => T::IntegratedGpu,
        "virtual_gpu" => T::VirtualGpu,
        "cpu" => T::Cpu,
        "other" => T::Other,
        other => panic!("device_type {other}"),
    };
    let want = auto_gpu_lanes(device);
    if device == T::Cpu {
        assert_eq!(want.rule, "auto: 8192 on a Cpu adapter");
    }
    let gpu_rows = |v: &serde_json::Value, lanes: usize, rule: &str| {
        assert_eq!(
            (v["gpu_lanes"].as_u64(), v["gpu_lanes_rule"].as_str()),
            (Some(lanes as u64), Some(rule))
        );
        let rows = v["rows"].as_array().unwrap();
        let (gpu, cpu): (Vec<_>, Vec<_>) = rows
            .iter()
            .partition(|r| r["backend"].as_str().unwrap().starts_with("gpu"));
        assert!(!gpu.is_empty() && cpu.len() == 4, "{v}");
        for r in gpu {
            assert_eq!(
                (r["lanes"].as_u64(), r["lanes_rule"].as_str()),
                (Some(lanes as u64), Some(rule))
            );
        }
        for r in cpu {
            assert_eq!(
                (r["lanes"].as_u64(), r["lanes_rule"].as_str()),
                (Some(4), Some("--cpu-lanes"))
            );
        }
    };
    gpu_rows(&auto, want.lanes, &want.rule);
    gpu_rows(&bench_json(&["--gpu-lanes", "16"]), 16, "--gpu-lanes");
    let text = |format| small_bench(&["--gpu-lanes", "16", "--format", format]);
    let csv = text("csv");
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "backend,precision,events,lanes,lanes_rule,seconds,cpu_seconds,\
         lane_steps_per_s,speedup_vs_cpu_1_thread,machine,adapter"
    );
    assert!(csv.contains(adapter["name"].as_str().unwrap()), "{csv}");
    let table = text("table");
    assert!(
        table.starts_with(&format!("machine: {cpu}, {cores} cores")),
        "{table}"
    );
    assert!(table.contains("\ngpu lanes: 16 (--gpu-lanes)\n"), "{table}");
}

#[test]
fn subcommands_refuse_the_model_flags_they_do_not_use() {
    for args in [
        &["energies", "--c", "0"][..],
        &["energies", "--f", "0.3"],
        &["equilibria", "--v0", "0.3"],
        &["equilibria", "--w", "1"],
        &["fold", "--vary", "alpha", "--c", "0.1"],
        &["merge", "--alpha", "0.3", "--out", "x.csv", "a.csv"],
        &["bench", "--alpha", "0.3"],
        &["devices", "--alpha", "0.3"],
        &["basin", "--x0", "0.1", "--x", "0:1:2", "--y", "0:1:2"],
    ] {
        assert_exit(&sdsweep(args), 2, "unexpected argument", args);
    }
    // What they use they take (mu_s decides whether mu_k is allowed).
    for args in [
        &["equilibria", "--mu-s", "0.3", "--mu-k", "0.2"][..],
        &["energies", "--v0", "0.1"],
        &["fold", "--vary", "mu-k", "--alpha", "0.3"],
    ] {
        run_ok(args, &[]);
    }
}

#[test]
fn a_png_alone_asks_for_a_picture() {
    let d = scratch("png-alone");
    let png = d.join("b.png");
    Cli::new("bifurcation")
        .args(&["--vary", "f", "0:1.4:40"])
        .schedule(20, 8, 64)
        .args(&["--p-max", "4", "--backend", "cpu", "--quiet"])
        .path("--png", &png)
        .flag("--png-size", "300x200")
        .run_ok();
    assert!(png.exists());
    let png = d.join("o.png");
    Cli::new("orbit")
        .flag("--periods", 4)
        .path("--png", &png)
        .flag("--png-size", "300x200")
        .run_ok();
    assert!(png.exists());
    // Nothing asked for at all is still refused.
    let nothing = ["orbit", "--periods", "4"];
    assert_exit(&sdsweep(&nothing), 2, "nothing to write", nothing);
}

#[test]
fn basin_runs_through_chunks_run_dirs_and_resume_to_the_same_bytes() {
    let d = scratch("basin-scale");
    let run = |name: &str, extra: &[&str], env: &[(&str, &str)]| {
        let (out, labels) = (
            d.join(format!("{name}.csv")),
            d.join(format!("{name}-labels.csv")),
        );
        let o = basin_cli(&["--x=-0.4:0.4:6", "--y=-0.3:0.3:5"])
            .path("--out", &out)
            .path("--labels", &labels)
            .args(extra)
            .run(env);
        let files = (std::fs::read(&out).ok(), std::fs::read(&labels).ok());
        (o, files)
    };
    let (whole, want) = run("whole", &[], &[]);
    assert!(whole.status.success(), "{}", stderr(&whole));
    let rd = d.join("rd");
    let rd = rd.to_str().unwrap();
    let chunked = ["--run-dir", rd, "--chunk-lanes", "7"];
    let (killed, files) = run("resumed", &chunked, &[("SDSWEEP_ABORT_AFTER_CHUNK", "1")]);
    assert_eq!(killed.status.code(), Some(1), "{}", stderr(&killed));
    assert_eq!(files, (None, None), "a killed basin writes nothing");
    let mut resume = chunked.to_vec();
    resume.push("--resume");
    let (resumed, files) = run("resumed", &resume, &[]);
    let err = stderr(&resumed);
    assert!(resumed.status.success(), "{err}");
    assert!(err.contains("reused 2 finished chunks (14 lanes)"), "{err}");
    assert!(files == want, "a resumed basin differs from a whole one");
    assert_eq!(resumed.stdout, whole.stdout, "the same basin fractions");
    let (small, files) = run("small", &["--max-memory", "1"], &[]);
    assert!(small.status.success(), "{}", stderr(&small));
    assert!(
        files == want,
        "--max-memory changes the chunks, not the map"
    );
    let (sharded, _) = run("shard", &["--shard", "0/2"], &[]);
    assert_exit(&sharded, 2, "--shard: a basin's labels", "basin --shard");
}
