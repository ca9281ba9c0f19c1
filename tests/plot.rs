//! crate::plot: every kind writes a PNG of the asked size that decodes and
//! is not blank, and draws where its data says; text comes from the
//! embedded font with no system font lookup.

mod common;

use std::path::{Path, PathBuf};

use sdsweep::plot::{
    self, BasinMap, BifMarker, BifPoint, Branch, Curve, DensityGrid, EnergyLevel, LayerKind, Mark,
    PALETTE, PlotError, PlotOptions, RegimeMap, Rgb, SlidingRegion, StatePoint,
};

/// A decoded RGB image.
struct Img {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Img {
    fn px(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.w + x) * 3;
        Rgb(self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }

    fn count(
        &self,
        xs: std::ops::Range<usize>,
        ys: std::ops::Range<usize>,
        f: impl Fn(Rgb) -> bool,
    ) -> usize {
        let mut n = 0;
        for y in ys {
            for x in xs.clone() {
                n += usize::from(f(self.px(x, y)));
            }
        }
        n
    }

    /// Share of pixels that are not pure white.
    fn ink(&self) -> f64 {
        let n = self.count(0..self.w, 0..self.h, |c| c != Rgb::WHITE);
        n as f64 / (self.w * self.h) as f64
    }
}

fn luma(c: Rgb) -> f64 {
    0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2)
}

fn dark(c: Rgb) -> bool {
    luma(c) < 200.0
}

fn green(c: Rgb) -> bool {
    i32::from(c.1) > i32::from(c.0) + 60 && i32::from(c.1) > i32::from(c.2) + 60
}

fn decode(path: &Path) -> Img {
    let (w, h, rgb) = common::png::read_rgb(path);
    Img { w, h, rgb }
}

/// A fresh directory for one test's files, removed when the test ends;
/// kept under `$SDSWEEP_PLOT_KEEP` when that is set, to look at the images.
struct TestDir {
    path: PathBuf,
    keep: bool,
}

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

fn out_dir(name: &str) -> TestDir {
    let keep = std::env::var_os("SDSWEEP_PLOT_KEEP").map(PathBuf::from);
    let path = match &keep {
        Some(base) => base.join(name),
        None => std::env::temp_dir().join(format!("sdsweep-plot-{}-{name}", std::process::id())),
    };
    let _ = std::fs::remove_dir_all(&path);
    std::fs::create_dir_all(&path).expect("temp dir");
    TestDir {
        path,
        keep: keep.is_some(),
    }
}

/// Decodes `path`, checks the size and that it is not blank.
fn check_png(path: &Path, opts: &PlotOptions) -> Img {
    let img = decode(path);
    assert_eq!(
        (img.w, img.h),
        (opts.width as usize, opts.height as usize),
        "{}",
        path.display()
    );
    let ink = img.ink();
    assert!(ink > 0.01, "{} is nearly blank: {ink}", path.display());
    img
}

/// The columns with at least `min` pixels of colour `c`.
fn columns_of(img: &Img, c: Rgb, min: usize) -> Vec<usize> {
    (0..img.w)
        .filter(|&x| img.count(x..x + 1, 0..img.h, |p| p == c) >= min)
        .collect()
}

/// The rows above the plot area's top border (the first row that is dark
/// across the middle of the image): where the title is.
fn title_band(img: &Img) -> usize {
    let xs = img.w * 40 / 100..img.w * 60 / 100;
    (0..img.h)
        .find(|&y| img.count(xs.clone(), y..y + 1, |p| luma(p) < 128.0) == xs.len())
        .unwrap_or(img.h)
}

/// A small deterministic generator (xorshift), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn bifurcation_band_is_dark_and_single_branch_is_thin() {
    let dir = out_dir("bifurcation");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut points = Vec::with_capacity(1_300_000);
    // A period-1 branch x = 0.5 on [0, 0.5], a chaotic band on [0.5, 1].
    for i in 0..300_000 {
        points.push(BifPoint {
            param: 0.5 * i as f64 / 300_000.0,
            x: 0.5,
            stuck: false,
        });
    }
    for _ in 0..1_000_000 {
        points.push(BifPoint {
            param: 0.5 + 0.5 * rng.next(),
            x: rng.next(),
            stuck: false,
        });
    }
    let opts = PlotOptions::default();
    let path = dir.join("bif.png");
    plot::bifurcation(
        &path,
        &opts,
        "band and branch",
        "f",
        &points,
        Some((0.0, 1.0)),
    )
    .expect("bifurcation plots");
    let img = check_png(&path, &opts);

    let rows = img.h * 25 / 100..img.h * 85 / 100;
    let dark_in = |x: usize| img.count(x..x + 1, rows.clone(), dark);
    // Columns by f over the plot area (a colour bar stands right of it).
    let (l, r, _, _) = plot_frame(&img);
    let col = |f: f64| l + (f * (r - l) as f64) as usize;
    let left: Vec<usize> = (col(0.1)..col(0.45)).map(dark_in).collect();
    let right: Vec<usize> = (col(0.55)..col(0.95)).map(dark_in).collect();
    let left_max = left.iter().copied().max().unwrap_or(0);
    let left_min = left.iter().copied().min().unwrap_or(0);
    let right_min = right.iter().copied().min().unwrap_or(0);
    assert!(
        left_min >= 1,
        "the branch x = 0.5 shows in every left column"
    );
    assert!(
        left_max <= 4,
        "the branch is thin: {left_max} dark pixels in a column"
    );
    assert!(
        right_min > rows.len() * 8 / 10,
        "the band fills its columns: {right_min} of {}",
        rows.len()
    );
}

#[test]
fn bifurcation_draws_stuck_samples_green() {
    let dir = out_dir("bifurcation_stuck");
    let mut points = Vec::new();
    for i in 0..2000 {
        let param = i as f64 / 2000.0;
        points.push(BifPoint {
            param,
            x: 1.0,
            stuck: false,
        });
        points.push(BifPoint {
            param,
            x: 0.0,
            stuck: param < 0.5,
        });
    }
    let opts = PlotOptions {
        width: 800,
        height: 600,
        dpi: 100.0,
    };
    let path = dir.join("bif.png");
    plot::bifurcation(&path, &opts, "", "f", &points, None).expect("plots");
    let img = check_png(&path, &opts);
    // Green only on the stuck branch: lower half, left half of the plot.
    let greens_left = img.count(0..img.w / 2, img.h / 2..img.h, green);
    let greens_upper = img.count(0..img.w, 0..img.h * 45 / 100, green);
    assert!(greens_left > 200, "stuck samples are green: {greens_left}");
    // The legend swatch is the only green allowed in the upper part.
    assert!(
        greens_upper < 400,
        "no green where no sample sticks: {greens_upper}"
    );
}

#[test]
fn bifurcation_density_grid_lands_in_its_row() {
    let dir = out_dir("density");
    let (nx, ny) = (3000, 2000); // more bins than pixels: resampled down
    let mut counts = vec![0u32; nx * ny];
    let j = ny / 4; // x = 0.25 of the range
    for i in 0..nx {
        counts[j * nx + i] = 7;
    }
    let grid = DensityGrid {
        counts: &counts,
        stuck_counts: None,
        nx,
        ny,
        param_range: (0.0, 1.0),
        x_range: (0.0, 1.0),
    };
    let opts = PlotOptions::default();
    let path = dir.join("density.png");
    plot::bifurcation_density(&path, &opts, "grid", "f", &grid).expect("plots");
    let img = check_png(&path, &opts);
    let xs = img.w * 30 / 100..img.w * 70 / 100;
    let dark_rows: Vec<usize> = (img.h * 10 / 100..img.h * 88 / 100)
        .filter(|&y| img.count(xs.clone(), y..y + 1, dark) > xs.len() * 9 / 10)
        .collect();
    assert!(!dark_rows.is_empty(), "the row of counts is drawn");
    for y in &dark_rows {
        assert!(*y > img.h / 2, "x = 0.25 lies in the lower half: row {y}");
    }

    let bad = DensityGrid {
        counts: &counts[1..],
        ..grid
    };
    let err = plot::bifurcation_density(&dir.join("bad.png"), &opts, "", "f", &bad);
    assert!(
        matches!(err, Err(PlotError::LengthMismatch { .. })),
        "{err:?}"
    );
    assert!(!dir.join("bad.png").exists());
}

/// The plot area's frame: the innermost (left, right, top, bottom) lines
/// that are pure black over more than half the image's height or width.
fn plot_frame(img: &Img) -> (usize, usize, usize, usize) {
    let cols: Vec<usize> = (0..img.w)
        .filter(|&x| img.count(x..x + 1, 0..img.h, |p| p == Rgb::BLACK) > img.h / 2)
        .collect();
    let rows: Vec<usize> = (0..img.h)
        .filter(|&y| img.count(0..img.w, y..y + 1, |p| p == Rgb::BLACK) > img.w / 2)
        .collect();
    // The first frame line and the next one well past it (a colour bar's
    // frame may lie beyond).
    let far = |v: &[usize]| {
        *v.iter()
            .find(|&&c| c > v[0] + 10)
            .expect("a far frame line")
    };
    let (l, r) = (cols[0], far(&cols));
    let (t, b) = (rows[0], far(&rows));
    (l, r, t, b)
}

#[test]
fn bifurcation_points_draw_a_line_per_point_in_its_kinds_colour_with_a_legend() {
    let dir = out_dir("bifurcation_points");
    // Samples high up (x in [0.9, 1]), stuck on the right: the lower
    // corners stay empty for the legend.
    let mut points = Vec::new();
    for i in 0..400 {
        let param = i as f64 / 400.0;
        for x in [0.9, 1.0] {
            points.push(BifPoint {
                param,
                x,
                stuck: param > 0.8 && x < 1.0,
            });
        }
    }
    let marker = |value: f64, kind: &str, tag: &str| BifMarker {
        value,
        kind: kind.into(),
        label: format!("{tag} {value:.5}"),
    };
    // Two close points of one kind (their labels would overlap), one of another.
    let markers = [
        marker(0.3, "PD: period_doubling", "PD"),
        marker(0.31, "PD: period_doubling", "PD"),
        marker(0.7, "SE: stick_end", "SE"),
    ];
    let opts = PlotOptions {
        width: 800,
        height: 600,
        dpi: 100.0,
    };
    let path = dir.join("points.png");
    plot::bifurcation_points(
        &path,
        &opts,
        "located",
        "f",
        &points,
        &markers,
        Some((0.0, 1.0)),
    )
    .expect("plots");
    let img = check_png(&path, &opts);
    let (l, r, t, b) = plot_frame(&img);
    let col = |v: f64| l as f64 + v * (r - l) as f64;
    let (pd, se) = (PALETTE[0], PALETTE[1]);
    // Each line runs down most of the plot area at its value's column.
    for (v, c) in [(0.3, pd), (0.31, pd), (0.7, se)] {
        let cols = columns_of(&img, c, (b - t) / 2);
        assert!(
            cols.iter().any(|&x| (x as f64 - col(v)).abs() <= 2.0),
            "a line of {c:?} at f = {v} (column {:.0}): {cols:?}",
            col(v)
        );
    }
    assert!(
        columns_of(&img, pd, (b - t) / 2)
            .iter()
            .all(|&x| (x as f64 - col(0.3)).abs() <= 2.0 || (x as f64 - col(0.31)).abs() <= 2.0),
        "no other line of the first kind's colour"
    );
    // The legend's swatches: a horizontal run of each kind's colour, in
    // the lower half (the upper one holds the labels).
    let swatch = |c: Rgb| (t + (b - t) / 2..b).any(|y| img.count(l..r, y..y + 1, |p| p == c) >= 25);
    assert!(swatch(pd) && swatch(se), "legend swatches of both kinds");
    // The labels of the two close points are staggered: two boxes rimmed
    // in their colour right of the first line, one above the other (two
    // top rims and two bottom rims in different rows).
    let x0 = col(0.31).round() as usize + 3;
    let rims: Vec<usize> = (t..t + (b - t) / 2)
        .filter(|&y| img.count(x0..x0 + 40, y..y + 1, |p| p == pd) >= 30)
        .collect();
    assert!(
        rims.len() >= 4,
        "two label boxes, one above the other: rim rows {rims:?}"
    );
    // The labels sit above the samples: no sample ink between the top of
    // the plot area and the lowest rim.
    let lowest = rims.iter().copied().max().unwrap_or(t);
    let ink = img.count(l + 2..r - 1, t + 2..lowest, |p| p == Rgb(0, 0, 24));
    assert_eq!(ink, 0, "the label band is above the data");
}

#[test]
fn basin_labels_fill_their_halves_in_palette_colours() {
    let dir = out_dir("basin");
    let (nx, ny) = (40, 30);
    let xs: Vec<f64> = (0..nx)
        .map(|i| -1.0 + 2.0 * i as f64 / (nx - 1) as f64)
        .collect();
    let ys: Vec<f64> = (0..ny).map(|j| -0.5 + j as f64 / (ny - 1) as f64).collect();
    let labels: Vec<i32> = (0..nx * ny).map(|k| i32::from(k % nx >= nx / 2)).collect();
    let legend = [
        (0, "period-1 stick-slip".to_string()),
        (1, "pure slip".to_string()),
    ];
    let opts = PlotOptions::default();
    let path = dir.join("basin.png");
    let map = BasinMap {
        x_values: &xs,
        y_values: &ys,
        labels: &labels,
        legend: &legend,
    };
    plot::basin(&path, &opts, "basin", &map).expect("plots");
    let img = check_png(&path, &opts);
    let c0 = columns_of(&img, PALETTE[0], img.h / 3);
    let c1 = columns_of(&img, PALETTE[1], img.h / 3);
    assert!(
        c0.len() > 300 && c1.len() > 300,
        "{} {}",
        c0.len(),
        c1.len()
    );
    let (l_end, r_start) = (*c0.last().unwrap_or(&0), c1[0]);
    assert!(
        l_end < r_start,
        "label 0 left of label 1: {l_end} {r_start}"
    );
    assert!(r_start - l_end <= 2, "the halves meet: {l_end} {r_start}");
    assert!(
        c1.len().abs_diff(c0.len()) <= 3,
        "equal halves: {} {}",
        c0.len(),
        c1.len()
    );
    // The legend names the two labels with their colours beside the map.
    let legend0 = img.count(r_start + c1.len()..img.w, 0..img.h, |p| p == PALETTE[0]);
    assert!(legend0 > 20, "legend swatch for label 0: {legend0}");
}

#[test]
fn basin_lost_contact_is_black() {
    let dir = out_dir("basin_lost");
    let xs = [0.0, 1.0];
    let ys = [0.0, 1.0];
    let labels = [-1, -1, 2, 2];
    let opts = PlotOptions::default();
    let path = dir.join("basin.png");
    let map = BasinMap {
        x_values: &xs,
        y_values: &ys,
        labels: &labels,
        legend: &[],
    };
    plot::basin(&path, &opts, "", &map).expect("plots");
    let img = check_png(&path, &opts);
    // Lower half black (y = 0 row), upper half palette colour 2.
    let black_low = img.count(
        img.w / 4..img.w / 2,
        img.h * 60 / 100..img.h * 80 / 100,
        |p| p == Rgb::BLACK,
    );
    let two_high = img.count(
        img.w / 4..img.w / 2,
        img.h * 15 / 100..img.h * 35 / 100,
        |p| p == PALETTE[2],
    );
    let area = (img.w / 4) * (img.h / 5);
    assert!(black_low > area * 9 / 10, "{black_low} of {area}");
    assert!(two_high > area * 9 / 10, "{two_high} of {area}");

    let err = plot::basin(
        &dir.join("bad.png"),
        &opts,
        "",
        &BasinMap {
            x_values: &[1.0, 0.0],
            ..map
        },
    );
    assert!(
        matches!(err, Err(PlotError::NotIncreasing { .. })),
        "{err:?}"
    );
}

#[test]
fn regime_continuous_runs_dark_to_light_with_grey_nan() {
    let dir = out_dir("regime");
    let v1: Vec<f64> = (0..50).map(|i| 0.3 + 0.2 * i as f64 / 49.0).collect();
    let v2: Vec<f64> = (0..20).map(|j| 0.9 + 0.4 * j as f64 / 19.0).collect();
    // Stick fraction rising with f; the top rows have no value.
    let values: Vec<f64> = (0..v1.len() * v2.len())
        .map(|k| {
            if k / v1.len() >= 15 {
                f64::NAN
            } else {
                (k % v1.len()) as f64 / 49.0
            }
        })
        .collect();
    let opts = PlotOptions::default();
    let path = dir.join("regime.png");
    let map = RegimeMap {
        p1: "f",
        v1: &v1,
        p2: "w",
        v2: &v2,
        layer: "stick_fraction",
        values: &values,
        kind: LayerKind::Continuous,
    };
    plot::regime(&path, &opts, "regime", &map).expect("plots");
    let img = check_png(&path, &opts);
    let y = img.h * 65 / 100;
    let (l, r) = (img.px(img.w * 15 / 100, y), img.px(img.w * 65 / 100, y));
    assert!(
        luma(l) + 60.0 < luma(r),
        "low values dark, high light: {l:?} {r:?}"
    );
    let grey = img.count(0..img.w, 0..img.h / 3, |p| p == Rgb::NO_VALUE);
    assert!(grey > 10_000, "NaN cells grey: {grey}");
    // The colour bar: a column at the right holding the whole viridis range.
    let bar_cols = (img.w * 80 / 100..img.w)
        .filter(|&x| img.count(x..x + 1, 0..img.h, |p| luma(p) < 80.0 && p.2 > p.1) > 20)
        .count();
    assert!(bar_cols > 10, "colour bar drawn: {bar_cols} columns");
}

#[test]
fn regime_categorical_has_one_colour_per_period() {
    let dir = out_dir("regime_cat");
    let v1 = [0.1, 0.2, 0.3, 0.4];
    let v2 = [1.0, 2.0];
    let values = [1.0, 1.0, 2.0, 4.0, 1.0, 0.0, 2.0, f64::NAN];
    let opts = PlotOptions {
        width: 1000,
        height: 700,
        dpi: 100.0,
    };
    let path = dir.join("regime.png");
    let map = RegimeMap {
        p1: "f",
        v1: &v1,
        p2: "w",
        v2: &v2,
        layer: "period",
        values: &values,
        kind: LayerKind::Categorical,
    };
    plot::regime(&path, &opts, "periods", &map).expect("plots");
    let img = check_png(&path, &opts);
    // A distinct colour per class present (plain categorical: 0 is a class).
    let classes = plot::class_colours([0, 1, 2, 4].into_iter(), false);
    for k in [0, 1, 2, 4] {
        let n = img.count(0..img.w, 0..img.h, |p| p == classes.colour(k));
        assert!(n > 1000, "period {k} drawn: {n}");
    }
    assert!(img.count(0..img.w, 0..img.h, |p| p == Rgb::NO_VALUE) > 1000);

    // Hundreds of classes: the legend is cut to fit, the plot still draws.
    let v1: Vec<f64> = (0..300).map(f64::from).collect();
    let values: Vec<f64> = (0..600).map(|k| f64::from(k % 300)).collect();
    let many = RegimeMap {
        v1: &v1,
        values: &values,
        ..map
    };
    let path = dir.join("many.png");
    plot::regime(&path, &opts, "many periods", &many).expect("plots");
    let img = check_png(&path, &opts);
    let bottom_rows = img.count(img.w * 85 / 100..img.w, img.h * 95 / 100..img.h, |p| {
        luma(p) < 128.0
    });
    assert_eq!(bottom_rows, 0, "the legend stays inside the image");
}

/// A unit circle through (0, 1), stuck along its top, belt speed 1.
fn circle_with_stick() -> Curve {
    let n = 400;
    let points: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let stuck = points.iter().map(|p| p.1 > 0.97).collect();
    Curve::new(points)
        .with_stuck(stuck)
        .with_label("stick-slip orbit")
}

#[test]
fn phase_portrait_draws_stick_segments_green_at_the_top() {
    let dir = out_dir("phase");
    let opts = PlotOptions::default();
    let path = dir.join("phase.png");
    let marks = [Mark {
        x: 0.0,
        y: 0.0,
        label: Some("centre".into()),
        colour: Rgb::BLACK,
        legend: None,
    }];
    plot::phase_portrait(
        &path,
        &opts,
        "Fig. 6a",
        &[circle_with_stick()],
        &marks,
        Some(1.0),
    )
    .expect("plots");
    let img = check_png(&path, &opts);
    // Green in the top part of the plot (the stick segment) around the middle.
    let top = img.count(
        img.w * 35 / 100..img.w * 65 / 100,
        0..img.h * 30 / 100,
        green,
    );
    let bottom = img.count(0..img.w, img.h / 2..img.h, green);
    assert!(top > 300, "stick segment green at x' = 1: {top}");
    assert_eq!(bottom, 0, "no green where the orbit slips");

    let bad = Curve {
        stuck: vec![true],
        ..circle_with_stick()
    };
    let err = plot::phase_portrait(&dir.join("bad.png"), &opts, "", &[bad], &[], None);
    assert!(
        matches!(err, Err(PlotError::LengthMismatch { .. })),
        "{err:?}"
    );
}

#[test]
fn energy_curves_draw_the_potential_blue() {
    let dir = out_dir("energy");
    let x: Vec<f64> = (0..400).map(|i| -2.0 + 4.0 * i as f64 / 399.0).collect();
    let v: Vec<f64> = x.iter().map(|x| 0.25 * x.powi(4) - 0.5 * x * x).collect();
    let levels = [
        EnergyLevel {
            label: "E_b".into(),
            points: vec![(-1.0, 0.0), (1.0, 0.0)],
            colour: None,
        },
        EnergyLevel {
            label: "E_k".into(),
            points: vec![(0.8, 1.0), (1.6, 1.0)],
            colour: Some(Rgb::STICK_GREEN),
        },
    ];
    let opts = PlotOptions::default();
    let path = dir.join("energy.png");
    plot::energy_curves(&path, &opts, "Fig. 6b", &x, &v, &levels).expect("plots");
    let img = check_png(&path, &opts);
    let blue = img.count(0..img.w, 0..img.h, |p| p == Rgb::BLUE);
    let greens = img.count(0..img.w / 2, 0..img.h, green);
    assert!(blue > 1000, "V(x) in blue: {blue}");
    assert_eq!(greens, 0, "E_k lies at x > 0.8 only");
    assert!(img.count(img.w / 2..img.w, 0..img.h, green) > 100);
}

#[test]
fn equilibrium_saddles_are_dashed_and_centres_solid() {
    let dir = out_dir("equilibria");
    let line = |y: f64| {
        (0..=100)
            .map(|i| (0.3 + 0.2 * i as f64 / 100.0, y))
            .collect()
    };
    let branches = [
        Branch {
            points: line(1.0),
            saddle: true,
        },
        Branch {
            points: line(0.0),
            saddle: false,
        },
    ];
    let marks = [Mark {
        x: 0.4955,
        y: 0.5,
        label: Some("centre-saddle".into()),
        colour: Rgb::BLUE,
        legend: None,
    }];
    let opts = PlotOptions::default();
    let path = dir.join("eq.png");
    plot::equilibrium_curves(&path, &opts, "Fig. 2b", "alpha", &branches, &marks).expect("plots");
    let img = check_png(&path, &opts);
    let black = |p: Rgb| luma(p) < 100.0;
    let xs = img.w * 20 / 100..img.w * 70 / 100;
    let transitions = |y: usize| {
        xs.clone()
            .zip(xs.clone().skip(1))
            .filter(|&(a, b)| black(img.px(a, y)) != black(img.px(b, y)))
            .count()
    };
    let solid_rows = |ys: std::ops::Range<usize>| {
        ys.filter(|&y| img.count(xs.clone(), y..y + 1, black) == xs.len())
            .count()
    };
    let dashed_upper = (img.h * 5 / 100..img.h / 2)
        .filter(|&y| transitions(y) >= 20)
        .count();
    let dashed_lower = (img.h / 2..img.h * 88 / 100)
        .filter(|&y| transitions(y) >= 20)
        .count();
    assert!(dashed_upper >= 1, "the saddle branch (x = 1) is dashed");
    assert_eq!(dashed_lower, 0, "the centre branch (x = 0) is not");
    assert!(
        solid_rows(img.h / 2..img.h * 88 / 100) >= 1,
        "the centre branch is solid"
    );
}

#[test]
fn sliding_region_is_grey_where_inside() {
    let dir = out_dir("sliding");
    let (nx, nt) = (200, 100);
    let inside: Vec<bool> = (0..nx * nt).map(|k| k % nx < nx / 2).collect();
    let overlay = Curve::new(vec![(-1.0, 0.0), (1.0, 6.0)])
        .with_colour(Rgb::RED)
        .with_label("L1");
    let region = SlidingRegion {
        x_range: (-1.0, 1.0),
        t_range: (0.0, 2.0 * std::f64::consts::PI),
        nx,
        nt,
        inside: &inside,
        overlays: std::slice::from_ref(&overlay),
    };
    let opts = PlotOptions::default();
    let path = dir.join("sliding.png");
    plot::sliding_region(&path, &opts, "Fig. 10a, f = 0", &region).expect("plots");
    let img = check_png(&path, &opts);
    let grey = columns_of(&img, Rgb::STICK_REGION, img.h / 3);
    assert!(grey.len() > 300, "{}", grey.len());
    assert!(
        *grey.last().unwrap_or(&img.w) < img.w * 60 / 100,
        "grey only on the left half"
    );
    // Lines are drawn as anti-aliased one-pixel strokes: red-ish pixels.
    let red = img.count(0..img.w, 0..img.h, |p| p.0 > 150 && p.1 < 110 && p.2 < 110);
    assert!(red > 500, "overlay drawn: {red}");
}

#[test]
fn state_space_draws_slip_and_stick() {
    let dir = out_dir("state_space");
    let points: Vec<StatePoint> = (0..2000)
        .map(|i| {
            let t = i as f64 * 0.01;
            let stuck = (t % 6.0) < 1.0;
            let (x, y) = if stuck {
                (0.2 * (t % 6.0), 0.2)
            } else {
                (t.cos(), 0.2 + t.sin() - 1.0)
            };
            StatePoint { t, x, y, stuck }
        })
        .collect();
    let opts = PlotOptions::default();
    let path = dir.join("space.png");
    plot::state_space(&path, &opts, "Fig. 13b", &points, Some(0.2)).expect("plots");
    let img = check_png(&path, &opts);
    let blue = img.count(0..img.w, 0..img.h, |p| p == Rgb::BLUE);
    let greens = img.count(0..img.w, 0..img.h, |p| p == Rgb::STICK_GREEN);
    assert!(blue > 1000, "slip drawn: {blue}");
    assert!(greens > 200, "stick drawn: {greens}");
}

#[test]
fn options_are_checked_and_bad_input_leaves_no_file() {
    let dir = out_dir("errors");
    let pts = [BifPoint {
        param: 0.0,
        x: 0.0,
        stuck: false,
    }];
    for opts in [
        PlotOptions {
            width: 10,
            ..PlotOptions::default()
        },
        PlotOptions {
            dpi: f64::NAN,
            ..PlotOptions::default()
        },
        PlotOptions {
            width: 300,
            height: 200,
            dpi: 400.0,
        },
    ] {
        let err = plot::bifurcation(&dir.join("a.png"), &opts, "", "f", &pts, None);
        assert!(matches!(err, Err(PlotError::BadOptions { .. })), "{err:?}");
    }
    let err = plot::bifurcation(
        &dir.join("b.png"),
        &PlotOptions::default(),
        "",
        "f",
        &[],
        None,
    );
    assert!(matches!(err, Err(PlotError::NoData { .. })), "{err:?}");
    let err = plot::bifurcation(
        &dir.join("c.png"),
        &PlotOptions::default(),
        "",
        "f",
        &pts,
        Some((1.0, 0.0)),
    );
    assert!(matches!(err, Err(PlotError::BadRange { .. })), "{err:?}");
    let leftovers: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert!(
        leftovers.is_empty(),
        "no files after failures: {leftovers:?}"
    );
    // A missing directory is an output error, not a panic.
    let err = plot::bifurcation(
        &dir.join("missing").join("d.png"),
        &PlotOptions::default(),
        "",
        "f",
        &pts,
        None,
    );
    assert!(matches!(err, Err(PlotError::Output(_))), "{err:?}");
}

#[test]
fn dpi_scales_text_and_size_is_honoured() {
    let dir = out_dir("dpi");
    let curve = circle_with_stick();
    let small = PlotOptions {
        width: 1200,
        height: 800,
        dpi: 100.0,
    };
    let big = PlotOptions {
        width: 2400,
        height: 1600,
        dpi: 200.0,
    };
    plot::phase_portrait(
        &dir.join("a.png"),
        &small,
        "Title",
        std::slice::from_ref(&curve),
        &[],
        None,
    )
    .expect("plots");
    plot::phase_portrait(
        &dir.join("b.png"),
        &big,
        "Title",
        std::slice::from_ref(&curve),
        &[],
        None,
    )
    .expect("plots");
    let a = check_png(&dir.join("a.png"), &small);
    let b = check_png(&dir.join("b.png"), &big);
    let title_ink = |img: &Img| img.count(0..img.w, 0..title_band(img), |p| luma(p) < 128.0);
    let (ta, tb) = (title_ink(&a), title_ink(&b));
    // Twice the dpi: text twice as tall and wide, four times the ink.
    assert!(
        tb > 3 * ta && tb < 5 * ta,
        "title ink {ta} at 100 dpi, {tb} at 200 dpi"
    );
}

#[test]
fn registered_font_is_used() {
    use plotters::style::IntoFont;
    plot::ensure_font().expect("embedded font registers");
    let (w, h) = ("sans-serif", 20.0)
        .into_font()
        .box_size("x(kT)")
        .expect("the sans-serif family resolves to the embedded font");
    assert!(w > 20 && h > 5, "text has a size: {w}x{h}");
}

/// Runs [`font_child`] in a fresh process whose environment offers no
/// fonts at all, so the first text it draws cannot come from the system.
#[test]
fn text_renders_with_no_system_fonts() {
    let empty = out_dir("no_fonts_env");
    let out = out_dir("no_fonts");
    let exe = std::env::current_exe().expect("test binary path");
    let status = std::process::Command::new(exe)
        .args(["--exact", "font_child", "--include-ignored", "--nocapture"])
        .env("SDSWEEP_PLOT_FONT_CHILD", out.as_os_str())
        .env("FONTCONFIG_PATH", empty.as_os_str())
        .env("FONTCONFIG_FILE", empty.join("fonts.conf"))
        .env("XDG_DATA_DIRS", "")
        .env("XDG_DATA_HOME", empty.as_os_str())
        .env("HOME", empty.as_os_str())
        .status()
        .expect("child test runs");
    assert!(status.success(), "plotting with no system fonts failed");
    assert!(out.join("title.png").exists(), "the child ran and plotted");
}

#[test]
#[ignore = "run by text_renders_with_no_system_fonts in a font-less environment"]
fn font_child() {
    let Some(out) = std::env::var_os("SDSWEEP_PLOT_FONT_CHILD").map(PathBuf::from) else {
        return;
    };
    let opts = PlotOptions::default();
    let path = out.join("title.png");
    // The first thing this process does is draw text.
    plot::phase_portrait(
        &path,
        &opts,
        "Stick-slip orbit, v0 = 0.2",
        &[circle_with_stick()],
        &[],
        None,
    )
    .expect("plots without system fonts");
    let img = check_png(&path, &opts);
    // The title band (above the plot area, centred) holds dark glyph pixels.
    let ink = img.count(img.w / 4..img.w * 3 / 4, 0..img.h * 6 / 100, |p| {
        luma(p) < 128.0
    });
    assert!(ink > 150, "title text drawn: {ink} dark pixels");
    // Axis names and tick labels below the plot area too.
    let below = img.count(img.w / 4..img.w * 3 / 4, img.h * 90 / 100..img.h, |p| {
        luma(p) < 128.0
    });
    assert!(below > 100, "tick labels drawn: {below} dark pixels");
}
