//! What a scientist reads off a picture without asking, checked on the
//! rendered PNG's pixels: a distinct colour per period and grey for "no
//! period", a diverging map centred on 0 for signed layers, the two
//! continuation walks in two colours, legends off the data, titles and tick
//! labels inside the image, colour bars beside density shading, and lean
//! (indexed) PNGs.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use sdsweep::plot::{
    self, BasinMap, BifPoint, BifSeries, Curve, LayerKind, PlotOptions, RegimeMap, Rgb,
    SeriesMarker,
};

/// A decoded image, palette images expanded to RGB.
struct Img {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Img {
    fn read(path: &Path) -> Img {
        let (w, h, rgb) = common::png::read_rgb(path);
        Img { w, h, rgb }
    }

    fn px(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.w + x) * 3;
        Rgb(self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }

    /// The black frame lines (left, right, top, bottom) of the plot area:
    /// columns and rows pure black over more than a third of the image; the
    /// left and top the last of the first run of such lines, the right and
    /// bottom the next ones after them (a colour bar's frame lies beyond).
    fn frame(&self) -> (usize, usize, usize, usize) {
        let black = |x: usize, y: usize| self.px(x, y) == Rgb::BLACK;
        let cols: Vec<usize> = (0..self.w)
            .filter(|&x| (0..self.h).filter(|&y| black(x, y)).count() > self.h / 3)
            .collect();
        let rows: Vec<usize> = (0..self.h)
            .filter(|&y| (0..self.w).filter(|&x| black(x, y)).count() > self.w / 3)
            .collect();
        let lines = |v: &[usize]| -> (usize, usize) {
            let mut lo = v[0];
            while v.contains(&(lo + 1)) {
                lo += 1;
            }
            let hi = *v.iter().find(|&&c| c > lo + 10).expect("a far frame line");
            (lo, hi)
        };
        let (l, r) = lines(&cols);
        let (t, b) = lines(&rows);
        (l, r, t, b)
    }

    /// Pixels darker than the light grid lines (any channel under 200).
    fn ink(&self, x: usize, y: usize) -> bool {
        let Rgb(r, g, b) = self.px(x, y);
        r.min(g).min(b) < 200
    }
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sdsweep-pictures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn opts(width: u32, height: u32) -> PlotOptions {
    PlotOptions {
        width,
        height,
        dpi: 100.0,
    }
}

/// No ink in the outermost two pixels of the image: nothing is cut at the
/// edges (titles, tick labels, legends).
fn assert_nothing_cut(img: &Img, what: &str) {
    let edge = |x: usize, y: usize| x < 2 || y < 2 || x + 2 >= img.w || y + 2 >= img.h;
    let mut cut = Vec::new();
    for y in 0..img.h {
        for x in 0..img.w {
            if edge(x, y) && img.ink(x, y) {
                cut.push((x, y));
            }
        }
    }
    assert!(
        cut.is_empty(),
        "{what}: ink at the image's edge at {:?}",
        &cut[..cut.len().min(10)]
    );
}

/// A period map (p_max 50) of `values` over f `v1` by w `v2`, `width` x 600
/// pixels, written into `dir` and read back.
fn period_map(dir: &Path, v1: &[f64], v2: &[f64], values: &[f64], width: u32) -> Img {
    let path = dir.join("r.png");
    let map = RegimeMap {
        p1: "f",
        v1,
        p2: "w",
        v2,
        layer: "period",
        values,
        kind: LayerKind::Periods { p_max: 50 },
    };
    plot::regime(&path, &opts(width, 600), "regime map: period", &map).unwrap();
    Img::read(&path)
}

#[test]
fn regime_periods_each_get_their_own_colour_and_period_0_is_grey() {
    let dir = out_dir("periods");
    // The periods the issue saw sharing colours: 0, 10, 20; 2, 12; 5, 15; 7, 17.
    let periods = [0.0, 1.0, 2.0, 5.0, 7.0, 10.0, 12.0, 15.0, 17.0, 20.0];
    let v1: Vec<f64> = (0..periods.len()).map(|i| i as f64).collect();
    let v2 = [0.0, 1.0];
    let values: Vec<f64> = v2.iter().flat_map(|_| periods).collect();
    let img = period_map(&dir, &v1, &v2, &values, 1000);
    let (l, r, t, b) = img.frame();
    let y = (t + b) / 2;
    let cell = |i: usize| {
        let x = l + ((i as f64 + 0.5) * (r - l) as f64 / periods.len() as f64) as usize;
        img.px(x, y)
    };
    assert_eq!(
        cell(0),
        Rgb::NO_PERIOD,
        "period 0 (none found) is neutral grey"
    );
    let colours: BTreeSet<(u8, u8, u8)> = (1..periods.len())
        .map(|i| {
            let c = cell(i);
            assert_ne!(c, Rgb::NO_PERIOD, "period {} is not grey", periods[i]);
            (c.0, c.1, c.2)
        })
        .collect();
    assert_eq!(
        colours.len(),
        periods.len() - 1,
        "one colour per period: {colours:?}"
    );
    // The legend beside the map holds a swatch of each colour, the grey too.
    for (i, period) in periods.iter().enumerate() {
        let c = cell(i);
        let n = (r + 2..img.w)
            .flat_map(|x| (0..img.h).map(move |y| (x, y)))
            .filter(|&(x, y)| img.px(x, y) == c)
            .count();
        assert!(n > 20, "legend swatch of period {period}: {n} pixels");
    }
    assert_nothing_cut(&img, "regime map");
}

#[test]
fn past_the_palette_periods_share_one_bin_colour_named_in_the_legend() {
    let many = plot::class_colours(1..=40, true);
    let distinct: BTreeSet<(u8, u8, u8)> = (1..=17)
        .map(|k| {
            let c = many.colour(k);
            (c.0, c.1, c.2)
        })
        .collect();
    assert_eq!(distinct.len(), 17);
    assert_eq!(many.binned, (18..=40).collect::<Vec<_>>());
    assert!(
        many.binned
            .iter()
            .all(|&k| many.colour(k) == plot::CLASS_BIN)
    );
    let with_zero = plot::class_colours([0, 3, 3, 0].into_iter(), true);
    assert_eq!(with_zero.colour(0), Rgb::NO_PERIOD);
    assert_ne!(with_zero.colour(3), Rgb::NO_PERIOD);
}

#[test]
fn lyapunov_layer_is_diverging_white_at_zero_with_symmetric_limits_and_a_bar() {
    let dir = out_dir("diverging");
    // -1 .. 0.5 across: 0 sits at column 10 of 16; limits are -1..1.
    let v1: Vec<f64> = (0..16).map(f64::from).collect();
    let v2 = [0.0, 1.0];
    let row: Vec<f64> = (0..16).map(|i| -1.0 + 0.1 * f64::from(i)).collect();
    let values: Vec<f64> = v2.iter().flat_map(|_| row.iter().copied()).collect();
    let o = opts(1000, 600);
    let path = dir.join("l.png");
    let map = RegimeMap {
        p1: "f",
        v1: &v1,
        p2: "w",
        v2: &v2,
        layer: "lyapunov",
        values: &values,
        kind: LayerKind::Diverging,
    };
    plot::regime(&path, &o, "regime map: lyapunov", &map).unwrap();
    let img = Img::read(&path);
    let (l, r, t, b) = img.frame();
    let y = (t + b) / 2;
    let cell = |i: usize| img.px(l + ((i as f64 + 0.5) * (r - l) as f64 / 16.0) as usize, y);
    let zero = cell(10);
    assert!(
        zero.0 > 235 && zero.1 > 235 && zero.2 > 235,
        "0 is near white: {zero:?}"
    );
    let neg = cell(0);
    assert!(neg.2 > neg.0 + 60, "negative is blue: {neg:?}");
    let pos = cell(15);
    assert!(pos.0 > pos.2 + 40, "positive is red: {pos:?}");
    // Symmetric limits: -1 is the bar's darkest blue, +0.5 only half way
    // to red, so it is lighter than -1 is.
    let luma = |c: Rgb| 0.3 * f64::from(c.0) + 0.59 * f64::from(c.1) + 0.11 * f64::from(c.2);
    assert!(luma(pos) > luma(neg) + 40.0, "{pos:?} vs {neg:?}");
    // The colour bar right of the map: blue at its foot, red at its head,
    // near white half way.
    let bar_x = (r + 10..img.w)
        .find(|&x| {
            let c = img.px(x, y);
            c.0 > 235 && c.2 > 235 && img.px(x, b - 5).2 > img.px(x, b - 5).0 + 60
        })
        .expect("a colour bar right of the map");
    let head = img.px(bar_x + 3, t + 5);
    assert!(head.0 > head.2 + 60, "bar head red: {head:?}");
    assert_nothing_cut(&img, "lyapunov map");
}

#[test]
fn continuation_walks_up_and_down_show_in_two_colours_with_the_legend_off_the_data() {
    let dir = out_dir("walks");
    // Up follows x = 1 throughout; down drops to x = -1 below f = 0.5.
    let up: Vec<BifPoint> = (0..100)
        .map(|i| BifPoint {
            param: f64::from(i) / 99.0,
            x: 1.0,
            stuck: false,
        })
        .collect();
    let down: Vec<BifPoint> = up
        .iter()
        .map(|p| BifPoint {
            x: if p.param < 0.5 { -1.0 } else { 1.0 },
            ..*p
        })
        .collect();
    let (blue, orange) = (Rgb(31, 119, 180), Rgb(230, 100, 0));
    let series = [
        BifSeries {
            label: "walked up".into(),
            colour: blue,
            marker: SeriesMarker::Ring,
            points: &up,
        },
        BifSeries {
            label: "walked down".into(),
            colour: orange,
            marker: SeriesMarker::Dot,
            points: &down,
        },
    ];
    let o = opts(900, 600);
    let path = dir.join("c.png");
    plot::bifurcation_series(&path, &o, "continuation", "f", &series, None).unwrap();
    let img = Img::read(&path);
    let (l, r, t, b) = img.frame();
    let count = |c: Rgb, xs: std::ops::Range<usize>, ys: std::ops::Range<usize>| {
        xs.flat_map(|x| ys.clone().map(move |y| (x, y)))
            .filter(|&(x, y)| img.px(x, y) == c)
            .count()
    };
    let mid = (t + b) / 2;
    // Below f = 0.5: the walks apart, blue above, orange below.
    let left = l + 1..(l + r) / 2 - 5;
    assert!(count(blue, left.clone(), t..mid) > 200, "walked up drawn");
    assert_eq!(count(blue, left.clone(), mid..b), 0);
    assert!(
        count(orange, left.clone(), mid..b) > 200,
        "walked down drawn"
    );
    // Above f = 0.5 both on x = 1, both colours show (a dot inside a ring).
    let right = (l + r) / 2 + 5..r;
    assert!(count(blue, right.clone(), t..mid) > 200);
    assert!(count(orange, right, t..mid) > 100);
    // The legend (its swatches) right of the plot area.
    assert!(count(blue, r + 1..img.w, 0..img.h) > 10, "legend swatch up");
    assert!(
        count(orange, r + 1..img.w, 0..img.h) > 10,
        "legend swatch down"
    );
    assert_nothing_cut(&img, "continuation");
}

/// The grey rim of a legend box: the bounding box of the runs of at least
/// 30 pixels of (120, 120, 120) along a row (text's anti-aliased greys make
/// no such runs).
fn legend_box(img: &Img) -> Option<(usize, usize, usize, usize)> {
    let rim = Rgb(120, 120, 120);
    let mut bb: Option<(usize, usize, usize, usize)> = None;
    for y in 0..img.h {
        let mut run = 0;
        for x in 0..img.w {
            run = if img.px(x, y) == rim { run + 1 } else { 0 };
            if run >= 30 {
                let x0 = x + 1 - run;
                bb = Some(match bb {
                    None => (x0, x, y, y),
                    Some((a, b, c, d)) => (a.min(x0), b.max(x), c.min(y), d.max(y)),
                });
            }
        }
    }
    bb
}

/// A phase portrait of `curves` with its legend, and the same without
/// labels (no legend).
fn portraits(dir: &Path, curves: &[Curve]) -> (Img, Img) {
    let o = opts(900, 600);
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    plot::phase_portrait(&a, &o, "with legend", curves, &[], None).unwrap();
    let bare: Vec<Curve> = curves
        .iter()
        .map(|c| Curve {
            label: None,
            ..c.clone()
        })
        .collect();
    plot::phase_portrait(&b, &o, "with legend", &bare, &[], None).unwrap();
    (Img::read(&a), Img::read(&b))
}

fn circle(r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

#[test]
fn a_legend_never_covers_plotted_data() {
    let dir = out_dir("legend");
    // A circle leaves the corners free: the legend sits in one, over no
    // pixel the curve has in the picture without a legend.
    // Single points at the edges' middles widen the axes and leave the
    // corners free.
    let mut ring = vec![
        Curve::new(circle(1.0, 400))
            .with_colour(Rgb::BLUE)
            .with_label("a circle"),
    ];
    for p in [(2.5, 0.0), (-2.5, 0.0), (0.0, 2.5), (0.0, -2.5)] {
        ring.push(Curve::new(vec![p]).with_colour(Rgb::BLUE));
    }
    let (with, without) = portraits(&dir, &ring);
    let (x0, x1, y0, y1) = legend_box(&with).expect("a legend");
    let (l, r, t, b) = with.frame();
    assert!(x0 > l && x1 < r && y0 > t && y1 < b, "inside the plot area");
    for y in y0..=y1 {
        for x in x0..=x1 {
            assert_ne!(
                without.px(x, y),
                Rgb::BLUE,
                "the legend hides the curve at ({x}, {y})"
            );
        }
    }
    // A curve through every corner: the legend goes beside the plot area.
    let full = [
        Curve::new(vec![(-1.0, -1.0), (1.0, 1.0)])
            .with_colour(Rgb::BLUE)
            .with_label("one diagonal"),
        Curve::new(vec![(-1.0, 1.0), (1.0, -1.0)])
            .with_colour(Rgb::RED)
            .with_label("the other"),
    ];
    let (with, _) = portraits(&dir, &full);
    let (x0, _, _, _) = legend_box(&with).expect("a legend");
    let (_, r, _, _) = with.frame();
    assert!(x0 > r, "legend right of the plot area: {x0} vs {r}");
    assert_nothing_cut(&with, "portrait with side legend");
}

#[test]
fn long_titles_and_legends_stay_inside_the_image() {
    let dir = out_dir("titles");
    let xs: Vec<f64> = (0..30).map(|i| -3.0 + 6.0 * f64::from(i) / 29.0).collect();
    let ys: Vec<f64> = (0..20).map(|i| -2.0 + 4.0 * f64::from(i) / 19.0).collect();
    let labels: Vec<i32> = (0..600).map(|k| k % 30 / 10).collect();
    let legend = vec![
        (
            0,
            "stick-slip orbit, stick on [-0.8204, -0.6480], left well".to_string(),
        ),
        (1, "pure-slip level sets, right well".to_string()),
        (2, "pure-slip level sets, left well".to_string()),
    ];
    let title = "basins of attraction, alpha 0.4, g1 2, mu_s 0.1, mu_k 0.05, v0 0.2, c 0.048, f 0, w 1.08, a title longer than the image is wide at any size";
    for (w, h) in [(800, 600), (640, 480), (1200, 800)] {
        let path = dir.join(format!("b{w}.png"));
        let map = BasinMap {
            x_values: &xs,
            y_values: &ys,
            labels: &labels,
            legend: &legend,
        };
        plot::basin(&path, &opts(w, h), title, &map).unwrap();
        let img = Img::read(&path);
        assert_nothing_cut(&img, &format!("basin {w}x{h}"));
        let (_, _, t, _) = img.frame();
        let title_ink = (0..t.saturating_sub(4))
            .flat_map(|y| (0..img.w).map(move |x| (x, y)))
            .filter(|&(x, y)| img.ink(x, y))
            .count();
        assert!(title_ink > 200, "a title is drawn at {w}x{h}: {title_ink}");
    }
}

#[test]
fn an_axis_over_0_to_1_4_has_its_end_tick() {
    let dir = out_dir("ticks");
    let path = dir.join("t.png");
    let pts: Vec<BifPoint> = (0..=140)
        .map(|i| BifPoint {
            param: f64::from(i) / 100.0,
            x: (f64::from(i) / 20.0).sin(),
            stuck: false,
        })
        .collect();
    plot::bifurcation(&path, &opts(900, 600), "ticks", "f", &pts, Some((0.0, 1.4))).unwrap();
    let img = Img::read(&path);
    let (l, r, _, b) = img.frame();
    // Tick marks hang below the axis at both ends of [0, 1.4].
    for x in [l, r] {
        let below = (b + 2..b + 6)
            .filter(|&y| (x.saturating_sub(1)..=x + 1).any(|c| img.px(c, y) == Rgb::BLACK));
        assert_eq!(below.count(), 4, "a tick mark under column {x}");
    }
    assert_nothing_cut(&img, "bifurcation");
}

#[test]
fn density_shading_has_its_colour_bar_and_sparse_bins_show() {
    let dir = out_dir("density");
    let path = dir.join("d.png");
    // A dense band and single samples elsewhere.
    let mut pts = Vec::new();
    for i in 0..1500 {
        let f = f64::from(i) / 1500.0;
        for k in 0..200 {
            pts.push(BifPoint {
                param: f,
                x: 0.5 + 0.001 * f64::from(k % 3),
                stuck: false,
            });
        }
        pts.push(BifPoint {
            param: f,
            x: -1.0 + f,
            stuck: false,
        });
    }
    plot::bifurcation(
        &path,
        &opts(900, 600),
        "density",
        "f",
        &pts,
        Some((0.0, 1.0)),
    )
    .unwrap();
    let img = Img::read(&path);
    let (l, r, t, b) = img.frame();
    let luma = |c: Rgb| 0.3 * f64::from(c.0) + 0.59 * f64::from(c.1) + 0.11 * f64::from(c.2);
    // A lone sample is drawn clearly darker than the grid (luma < 160).
    let lone = (l + 5..r - 5)
        .filter(|&x| (t + 1..b).any(|y| luma(img.px(x, y)) < 160.0))
        .count();
    assert!(
        lone > (r - l) * 8 / 10,
        "sparse samples visible in {lone} of {} columns",
        r - l
    );
    // The bar right of the plot: a column running light to dark upwards.
    let bar = (r + 2..img.w).find(|&x| {
        let (foot, head) = (img.px(x, b - 3), img.px(x, t + 3));
        luma(head) + 80.0 < luma(foot) && luma(foot) < 200.0
    });
    assert!(bar.is_some(), "a colour bar beside the density");
    assert_nothing_cut(&img, "density");
}

#[test]
fn plots_with_few_colours_are_written_as_indexed_pngs() {
    let dir = out_dir("indexed");
    let path = dir.join("c.png");
    let ring = [Curve::new(circle(1.0, 200)).with_label("a circle")];
    plot::phase_portrait(&path, &opts(640, 480), "indexed", &ring, &[], None).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // IHDR: colour type at byte 25 (3 = indexed).
    assert_eq!(bytes[25], 3, "colour type {}", bytes[25]);
    assert!(bytes.len() < 60_000, "{} bytes", bytes.len());
    let img = Img::read(&path);
    assert_eq!((img.w, img.h), (640, 480));
}

#[test]
fn a_dense_curve_is_drawn_without_gaps_whichever_way_it_runs() {
    // The level curves and orbits are dense polylines (a pixel or two per
    // segment): every column the circle spans has it above and below its
    // centre, traced either way round (plotters' one-pixel lines dropped
    // the ends of segments that climb on screen: the lower arcs of Fig. 3a
    // came out dotted).
    let dir = out_dir("dense");
    let o = opts(900, 600);
    for (name, points) in [
        ("ccw", circle(1.0, 20_000)),
        ("cw", circle(1.0, 20_000).into_iter().rev().collect()),
    ] {
        let path = dir.join(format!("{name}.png"));
        let curve = Curve::new(points).with_colour(Rgb::BLUE);
        plot::phase_portrait(&path, &o, name, &[curve], &[], None).unwrap();
        let img = Img::read(&path);
        let blue = |x: usize, y: usize| {
            let c = img.px(x, y);
            i32::from(c.2) > i32::from(c.0) + 60
        };
        let cols: Vec<usize> = (0..img.w)
            .filter(|&x| (0..img.h).any(|y| blue(x, y)))
            .collect();
        let rows: Vec<usize> = (0..img.h)
            .filter(|&y| (0..img.w).any(|x| blue(x, y)))
            .collect();
        let (left, right) = (cols[0], cols[cols.len() - 1]);
        let mid = (rows[0] + rows[rows.len() - 1]) / 2;
        assert!(
            right - left > 200,
            "{name}: the circle spans {left}..{right}"
        );
        for x in left + 2..right - 1 {
            assert!(
                (0..mid).any(|y| blue(x, y)) && (mid..img.h).any(|y| blue(x, y)),
                "{name}: column {x} misses an arc of the circle"
            );
        }
    }
}

#[test]
fn a_curve_of_lone_points_has_a_dot_in_the_legend_and_a_line_a_line() {
    // A Poincaré section is a curve of single points between breaks: its
    // legend swatch is a dot (as wide as it is tall), a line's a stroke.
    let dir = out_dir("dots");
    let mut section = Vec::new();
    for p in circle(1.0, 40) {
        section.push(p);
        section.push((f64::NAN, f64::NAN));
    }
    let curves = [
        Curve::new(section)
            .with_colour(Rgb::RED)
            .with_label("x(kT), x'(kT)"),
        Curve::new(circle(0.5, 400))
            .with_colour(Rgb::BLUE)
            .with_label("an orbit"),
    ];
    let (img, _) = portraits(&dir, &curves);
    let (x0, x1, y0, y1) = legend_box(&img).expect("a legend");
    let extent = |c: Rgb| {
        let xs: Vec<usize> = (x0..=x1)
            .filter(|&x| (y0..=y1).any(|y| img.px(x, y) == c))
            .collect();
        xs.last().unwrap() - xs[0] + 1
    };
    let (dot, line) = (extent(Rgb::RED), extent(Rgb::BLUE));
    assert!(dot <= 12, "the section's swatch is a dot: {dot} px wide");
    assert!(
        line >= 2 * dot,
        "the orbit's swatch is a line: {line} px wide"
    );
}

#[test]
fn cells_without_a_value_add_no_class_to_a_period_map() {
    // NaN cells (lanes that lost contact) are light grey and not in the
    // legend: no "no period" class appears where every finite cell has one.
    let dir = out_dir("nan-cells");
    let v1: Vec<f64> = (0..4).map(f64::from).collect();
    let v2 = [0.0, 1.0];
    let values = [1.0, 2.0, f64::NAN, 1.0, 2.0, 1.0, f64::NAN, 2.0];
    let img = period_map(&dir, &v1, &v2, &values, 900);
    let (_, r, _, _) = img.frame();
    let count = |c: Rgb, xs: std::ops::Range<usize>| {
        xs.flat_map(|x| (0..img.h).map(move |y| (x, y)))
            .filter(|&(x, y)| img.px(x, y) == c)
            .count()
    };
    assert!(
        count(Rgb::NO_VALUE, 0..r) > 100,
        "the NaN cells are light grey"
    );
    // A swatch is a filled block; the legend's rims are one-pixel lines.
    let block = |c: Rgb| {
        (r + 2..img.w - 5).any(|x| {
            (0..img.h - 5).any(|y| (0..5).all(|i| (0..5).all(|j| img.px(x + i, y + j) == c)))
        })
    };
    assert!(block(Rgb::NO_VALUE), "a 'no value' swatch");
    assert!(!block(Rgb::NO_PERIOD), "no 'no period' swatch");
}
