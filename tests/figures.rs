//! `sdsweep figures`: one run of the binary writes every figure of the
//! paper, each PNG beside the CSV it was drawn from, and an index that names
//! them all; the Fig. 12 image itself shows the chaotic band dense and the
//! period-1 branch thin.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;

/// The size every figure is asked for.
const WIDTH: u32 = 800;
const HEIGHT: u32 = 600;

/// The figure stems that must each have a PNG and a CSV.
const FIGURES: &[&str] = &[
    "atlas",
    "atlas_diagram",
    "fig2b",
    "fig2c",
    "fig3a",
    "fig3b",
    "fig3c",
    "fig4a",
    "fig4b",
    "fig5a",
    "fig5b",
    "fig6a",
    "fig6b",
    "fig10a",
    "fig10b",
    "fig10c",
    "fig10d",
    "fig10e",
    "fig10f",
    "fig11",
    "fig12",
    "fig12_bifurcations",
    "fig13a",
    "fig13b",
    "fig14a",
    "fig14b",
    "fig15a",
    "fig15b",
    "fig16a",
    "fig16b",
    "fig17a",
    "fig17b",
    "fig18a",
    "fig18b",
    "fig18c",
    "fig19a",
    "fig19b",
    "fig19c",
    "fig20a",
    "fig20b",
    "fig14_crossing_a",
    "fig14_crossing_b",
    "fig17_continuation",
    "fig17_continuation_up",
    "fig17_continuation_down",
    "fig17_p8_a",
    "fig17_p8_b",
];

/// The figure names index.md must carry.
const INDEX_IDS: &[&str] = &[
    "Fig. 2b",
    "Fig. 2c",
    "Fig. 3a",
    "Fig. 3b",
    "Fig. 3c",
    "Fig. 4a",
    "Fig. 4b",
    "Fig. 5a",
    "Fig. 5b",
    "Fig. 6a",
    "Fig. 6b",
    "Fig. 10a",
    "Fig. 10b",
    "Fig. 10c",
    "Fig. 10d",
    "Fig. 10e",
    "Fig. 10f",
    "Fig. 11",
    "Fig. 12",
    "Fig. 12 bifurcations",
    "Fig. 13",
    "Fig. 14",
    "Fig. 15",
    "Fig. 16",
    "Fig. 17",
    "Fig. 18",
    "Fig. 19",
    "Fig. 20",
    "Fig. 14 onset",
    "Fig. 17 continuation",
];

/// A private XDG_RUNTIME_DIR (lavapipe warns without one).
fn xdg_dir(root: &Path) -> PathBuf {
    let xdg = root.join("xdg");
    std::fs::create_dir_all(&xdg).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    xdg
}

/// The output directory of the one `figures` run all tests share, and its
/// wall time.
fn figures_run() -> &'static (PathBuf, Duration) {
    static RUN: OnceLock<(PathBuf, Duration)> = OnceLock::new();
    RUN.get_or_init(|| {
        // Under the target directory, replaced by each run (the figures
        // take some 50 MB).
        let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures");
        let _ = std::fs::remove_dir_all(&root);
        let xdg = xdg_dir(&root);
        let out = root.join("figs");
        let started = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
            .args(["figures", "--out"])
            .arg(&out)
            .args(["--backend", "cpu", "--png-size", "800x600", "--quiet"])
            .env("XDG_RUNTIME_DIR", &xdg)
            .output()
            .expect("the binary runs");
        let wall = started.elapsed();
        assert!(
            o.status.success(),
            "figures failed ({:?}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        let printed = stdout.lines().last().unwrap_or("").trim().to_string();
        assert_eq!(
            Path::new(&printed),
            out.join("index.md"),
            "prints the index path last"
        );
        (out, wall)
    })
}

/// An 8-bit RGB image.
struct Image {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let (width, height, rgb) = common::png::read_rgb(path);
        Image { width, height, rgb }
    }

    fn px(&self, col: usize, row: usize) -> [u8; 3] {
        let i = 3 * (row * self.width + col);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Drawn data or text: darker than the light grid lines (222, 242) and
    /// the 3D panels (246) in some channel.
    fn ink(&self, col: usize, row: usize) -> bool {
        self.px(col, row).iter().any(|&c| c < 200)
    }

    /// Strongly coloured (a curve, not grey text, grid or panels).
    fn coloured(&self, col: usize, row: usize) -> bool {
        let [r, g, b] = self.px(col, row);
        r.max(g).max(b) - r.min(g).min(b) > 80
    }

    /// The plot area inside the black axis frame: (left, right, top, bottom)
    /// pixel indices of the innermost frame lines, found as the columns and
    /// rows that are pure black over more than a third of the image (a
    /// legend beside the plot leaves it under half; the axis line and the
    /// border can lie side by side). None for frameless plots
    /// (the 3D state-space view).
    fn frame(&self) -> Option<(usize, usize, usize, usize)> {
        let black = |c: usize, r: usize| self.px(c, r) == [0, 0, 0];
        let cols: Vec<usize> = (0..self.width)
            .filter(|&c| (0..self.height).filter(|&r| black(c, r)).count() > self.height / 3)
            .collect();
        let rows: Vec<usize> = (0..self.height)
            .filter(|&r| (0..self.width).filter(|&c| black(c, r)).count() > self.width / 3)
            .collect();
        let inner = |v: &[usize]| -> Option<(usize, usize)> {
            let (&first, &last) = (v.first()?, v.last()?);
            // The last line of the first run of adjacent lines, and the
            // next line well past it (a colour bar's frame lies beyond).
            let mut lo = first;
            while v.contains(&(lo + 1)) {
                lo += 1;
            }
            let hi = v.iter().copied().find(|&c| c > lo + 10).unwrap_or(last);
            (hi > lo + 10).then_some((lo, hi))
        };
        let (l, r) = inner(&cols)?;
        let (t, b) = inner(&rows)?;
        Some((l, r, t, b))
    }

    /// Ink pixels in column `col` strictly inside the frame rows.
    fn ink_in_column(&self, col: usize, top: usize, bottom: usize) -> usize {
        (top + 1..bottom).filter(|&r| self.ink(col, r)).count()
    }

    /// Anything drawn in column `col` inside the frame rows: ink, or a
    /// light fill that is not a grid grey (the pale blue of a sliding
    /// region's crossing part).
    fn drawn_in_column(&self, col: usize, top: usize, bottom: usize) -> bool {
        (top + 1..bottom).any(|r| {
            let [a, b, c] = self.px(col, r);
            self.ink(col, r) || a.max(b).max(c) - a.min(b).min(c) > 8
        })
    }
}

#[test]
fn figures_writes_every_png_beside_its_csv() {
    let (out, wall) = figures_run();
    for stem in FIGURES {
        for ext in ["png", "csv"] {
            let f = out.join(format!("{stem}.{ext}"));
            let meta = std::fs::metadata(&f).unwrap_or_else(|_| panic!("{} missing", f.display()));
            assert!(meta.len() > 100, "{} is nearly empty", f.display());
        }
    }
    assert!(out.join("fig17_continuation_summary.csv").is_file());
    // No PNG without its CSV, no leftover partial files.
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.ends_with(".partial"), "{name} left behind");
        if let Some(stem) = name.strip_suffix(".png") {
            assert!(
                out.join(format!("{stem}.csv")).is_file(),
                "{name} has no CSV beside it"
            );
        }
    }
    // CSV numbers in round-trip precision: a header, then full-precision rows.
    let csv = std::fs::read_to_string(out.join("fig12.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("f,lane,k,x,y,mode"));
    let row: Vec<&str> = lines.nth(1000).unwrap().split(',').collect();
    assert_eq!(row.len(), 6, "{row:?}");
    assert!(row[3].parse::<f64>().is_ok() && row[3].len() > 8, "{row:?}");
    // Fig. 12's 140 000 samples are thinned to every 24th row, and the
    // index says so beside the file and in its opening paragraph.
    // (rows 0, 24, ..., 139992 and the last, 139999, after the header).
    assert_eq!(csv.lines().count(), 1 + 140_000_usize.div_ceil(24) + 1);
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    assert!(
        index.contains("`fig12.csv` (*thinned*: every 24th of 140000 rows)"),
        "{index}"
    );
    assert!(index.contains("--whole-tables"), "{index}");
    // The directory stays lean: thinned tables, indexed PNGs (it was 48 MB
    // at the default size; the limit is 15 MB there, 10 MB at this size).
    let total: u64 = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    assert!(total < 10_000_000, "figures directory {total} bytes");
    // At the default size (1200x800) it stays under 15 MB: the CSVs do not
    // depend on the size, and a PNG grows at most with its pixel count
    // (1.6 MB here, 2.2 MB there, seen).
    let bytes_of = |ext: &str| -> u64 {
        std::fs::read_dir(out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .map(|p| p.metadata().unwrap().len())
            .sum()
    };
    let scale = (1200 * 800) as f64 / f64::from(WIDTH * HEIGHT);
    let at_default = total as f64 + (scale - 1.0) * bytes_of("png") as f64;
    assert!(
        at_default < 15e6,
        "figures at 1200x800: at most {at_default:.0} bytes"
    );
    // The whole command stays well inside its budget (10 minutes on 2 cores).
    assert!(wall.as_secs() < 300, "figures took {wall:?}");
}

#[test]
fn every_png_decodes_at_the_asked_size_and_is_not_blank() {
    let (out, _) = figures_run();
    for stem in FIGURES {
        let path = out.join(format!("{stem}.png"));
        let img = Image::read(&path);
        assert_eq!(
            (img.width, img.height),
            (WIDTH as usize, HEIGHT as usize),
            "{stem}"
        );
        let (inked, cols) = match img.frame() {
            Some((l, r, t, b)) => (
                (l + 1..r).filter(|&c| img.drawn_in_column(c, t, b)).count(),
                r - l - 1,
            ),
            // The 3D view: coloured curves in the middle of the image.
            None => {
                let (l, r, t, b) = (
                    img.width / 5,
                    4 * img.width / 5,
                    img.height / 5,
                    4 * img.height / 5,
                );
                (
                    (l..r)
                        .filter(|&c| (t..b).any(|row| img.coloured(c, row)))
                        .count(),
                    r - l,
                )
            }
        };
        // The atlas diagram's points stand at its 21 values of f, each a
        // marker 3 pixels wide: at least 2 inked columns per value.
        if *stem == "atlas_diagram" {
            assert!(inked >= 2 * 21, "{stem}: {inked} inked columns");
            continue;
        }
        // A legend alone covers well under 40% of the columns.
        assert!(
            inked * 10 >= cols * 4,
            "{stem}: only {inked} of {cols} plot-area columns have anything drawn"
        );
    }
}

#[test]
fn fig12_image_is_dense_in_the_chaotic_band_and_thin_on_the_period_1_branch() {
    let (out, _) = figures_run();
    let img = Image::read(&out.join("fig12.png"));
    let (l, r, t, b) = img.frame().expect("fig12 has an axis frame");
    // The x axis spans f in [0, 1.4] exactly.
    let col = |f: f64| l + ((f / 1.4) * (r - l) as f64).round() as usize;
    let counts = |lo: f64, hi: f64| -> Vec<usize> {
        (col(lo)..=col(hi))
            .map(|c| img.ink_in_column(c, t, b))
            .collect()
    };
    let chaos = counts(0.45, 0.65);
    let mut sorted = chaos.clone();
    sorted.sort_unstable();
    let median = sorted[sorted.len() / 2];
    assert!(
        median >= 40 && sorted[sorted.len() / 10] >= 15,
        "chaotic band f in [0.45, 0.65]: ink pixels per column {sorted:?}"
    );
    // The branch lies in the upper half (x near 1); the legend may sit in
    // the lower corner, off the data.
    let period_1: Vec<usize> = (col(0.07)..=col(0.30))
        .map(|c| img.ink_in_column(c, t, (t + b) / 2))
        .collect();
    let max = period_1.iter().copied().max().unwrap_or(0);
    let mean = period_1.iter().sum::<usize>() as f64 / period_1.len() as f64;
    assert!(
        max <= 8 && mean <= 4.0,
        "period-1 branch f in [0.07, 0.30]: ink pixels per column {period_1:?}"
    );
    assert!(
        period_1.iter().all(|&n| n >= 1),
        "the period-1 branch is drawn in every column: {period_1:?}"
    );
}

#[test]
fn index_names_every_figure_and_reports_what_we_found() {
    let (out, _) = figures_run();
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    for id in INDEX_IDS {
        assert!(
            index.contains(&format!("## {id}:")),
            "index.md has no section for {id}"
        );
    }
    for stem in FIGURES {
        assert!(
            index.contains(&format!("`{stem}.png`")),
            "index.md does not name {stem}.png"
        );
    }
    assert_eq!(
        index.matches("**What the paper says.**").count(),
        index.matches("**What we found.**").count()
    );
    for needle in [
        "alpha* = 0.4955",
        "mu_k* = 0.1331",
        "f_c = 0.1200",
        "0.066907",
        "0.086107",
        "0.534260",
        "0.553460",
        "Period 8 walking up",
        "| 17 | 0.3734 | P8 | P4 |",
        "| 15 | 0.35 | P2 | P2 |",
    ] {
        assert!(index.contains(needle), "index.md lacks {needle:?}");
    }
}

/// The section of index.md under `## {id}:`, up to the next section.
fn section<'a>(index: &'a str, id: &str) -> &'a str {
    let head = format!("## {id}:");
    let start = index
        .find(&head)
        .unwrap_or_else(|| panic!("index.md has no section {id}"));
    let rest = &index[start + head.len()..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

#[test]
fn fig12_bifurcations_locate_the_crossing_onset_and_the_first_period_doubling() {
    let (out, _) = figures_run();
    let mut csv = csv::Reader::from_path(out.join("fig12_bifurcations.csv")).unwrap();
    assert_eq!(
        csv.headers().unwrap().iter().collect::<Vec<_>>(),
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
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    let f = |r: &csv::StringRecord| r[0].parse::<f64>().unwrap();
    let find = |kind: &str, near: f64, within: f64| {
        rows.iter()
            .find(|r| &r[1] == kind && (f(r) - near).abs() <= within)
            .unwrap_or_else(|| panic!("no {kind} within {within} of {near}: {rows:?}"))
    };
    let c = find("crossing_onset", 0.12004, 1e-5);
    assert!(c[0].len() > 8, "round-trip precision: {c:?}");
    let d = find("period_doubling", 0.3423, 1e-3);
    assert_eq!((&d[3], &d[4]), ("1", "2"), "{d:?}");
    let (mb, ma) = (d[5].parse::<f64>().unwrap(), d[6].parse::<f64>().unwrap());
    assert!(mb > -1.0 && ma < -1.0, "the multiplier through -1: {d:?}");
    // A sequence of phases is one quoted field; a missing multiplier an empty one.
    assert!(rows.iter().all(|r| r.len() == 10));
    assert!(rows.iter().all(|r| r[9].parse::<f64>().unwrap() > 0.0));

    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    let s = section(&index, "Fig. 12 bifurcations");
    assert!(
        s.contains("\n\n| f | kind | mechanism |"),
        "a table with a blank line before it: {s}"
    );
    for (value, kind) in [(&c[0], "crossing_onset"), (&d[0], "period_doubling")] {
        let v: f64 = value.parse().unwrap();
        let row = format!("| {v:.7} | {kind} |");
        assert!(s.contains(&row), "index lists {row}: {s}");
    }
    assert_eq!(
        s.lines().filter(|l| l.starts_with("| 0.")).count(),
        rows.len(),
        "one table row per point"
    );
    let found = s
        .lines()
        .find(|l| l.starts_with("**What we found.**"))
        .unwrap();
    for needle in ["crossing x' = v0", "stick phase", "first period doubling"] {
        assert!(found.contains(needle), "{needle:?} in {found}");
    }
    assert!(found.contains(&format!("{:.7}", f(c))), "{found}");
}

#[test]
fn figures_refuses_an_out_path_that_is_a_file() {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures-bad-out");
    let _ = std::fs::remove_dir_all(&root);
    let xdg = xdg_dir(&root);
    let file = root.join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sdsweep"))
        .args(["figures", "--out"])
        .arg(&file)
        .args(["--backend", "cpu"])
        .env("XDG_RUNTIME_DIR", &xdg)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--out"), "{err}");
    assert_eq!(
        std::fs::read(&file).unwrap(),
        b"x",
        "the file is left alone"
    );
}

/// `index.md` without the lines that state wall times and rates.
fn untimed(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| !l.contains("wall time") && !l.contains("lane-steps/s"))
        .collect()
}

#[test]
fn the_library_writes_every_figure_with_the_bytes_the_binary_writes() {
    let (bin_dir, _) = figures_run();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures-library");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    // What `figures --backend cpu --png-size 800x600` chooses.
    let sel = sdsweep::engine::select(
        sdsweep::engine::Backend::Cpu,
        sdsweep::engine::PrecisionChoice::Auto,
        None,
    )
    .unwrap()
    .selected;
    let opts = sdsweep::plot::PlotOptions {
        width: 800,
        height: 600,
        dpi: 100.0,
    };
    let tables = sdsweep::paper::Tables::default();
    let written = sdsweep::paper::write_figures(&out, opts, tables, &sel, &|_| {}).unwrap();
    assert_eq!(written.index, out.join("index.md"));
    let mut names: Vec<_> = std::fs::read_dir(bin_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    let mut mine: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    mine.sort();
    assert_eq!(names, mine, "the same files");
    assert_eq!(
        written.pngs,
        names
            .iter()
            .filter(|n| n.to_string_lossy().ends_with(".png"))
            .count()
    );
    for name in &names {
        let (a, b) = (
            std::fs::read(bin_dir.join(name)).unwrap(),
            std::fs::read(out.join(name)).unwrap(),
        );
        if name == "index.md" {
            let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
            assert_eq!(untimed(&a), untimed(&b), "index.md apart from its times");
        } else {
            assert!(
                a == b,
                "{} differs from the binary's",
                name.to_string_lossy()
            );
        }
    }
}

#[test]
fn index_md_renders_every_table_and_no_verdict_contradicts_its_numbers() {
    let (out, _) = figures_run();
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    common::markdown::assert_every_table_renders(&index, "the figures' index.md");
    // Fig. 10 and its transitions, 12, 12's points, 13-20, the
    // continuation's window, the atlas.
    assert!(
        common::markdown::tables_rendered(&index).len() >= 7,
        "{index}"
    );
    // The paper's Fig. 14 orbit crosses x' = v0: the verdict says "agrees"
    // only beside an above fraction > 0.
    let s = section(&index, "Fig. 14");
    let above: f64 = s
        .split("above-belt fraction ")
        .nth(1)
        .and_then(|t| t.split(',').next())
        .and_then(|t| t.trim().parse().ok())
        .expect("Fig. 14's above-belt fraction");
    assert_eq!(
        s.contains("agrees with the paper"),
        above > 0.0,
        "Fig. 14's verdict against above fraction {above}: {s}"
    );
}
