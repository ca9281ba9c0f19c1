//! The attractor atlas of a one-parameter scan: at every value of the
//! parameter, every coexisting attractor, with an id that persists along its
//! branch across values. [`atlas_fractions`] stacks the attractors' basin
//! fractions (as Attractors.jl's `plot_basins_curves` draws them),
//! [`atlas_diagram`] draws each attractor's Poincaré points coloured by id.
//!
//! Both paint the plot area pixel by pixel, as the maps do: the bands of the
//! stacked plot tile it exactly (no blended polygon edges, no one-pixel
//! sliver where a band's fraction is 0), and each legend sits beside the plot
//! area, never over the data.

use std::collections::BTreeSet;
use std::path::Path;

use super::frame::{self, Entry, Swatch};
use super::{PlotError, PlotOptions, Rgb, label_colour, render};

/// The class id of starts that lost contact or diverged (black).
const LOST: i32 = -1;
/// The class id of starts that did not settle on an attractor.
const UNSETTLED: i32 = -2;
/// The colour of [`UNSETTLED`]: a light grey, so that the unsettled share
/// reads as "no attractor" beside the attractors' colours
/// ([`label_colour`] gives other negative ids a dark grey, close to black).
const UNSETTLED_GREY: Rgb = Rgb::NO_VALUE;
/// Side of a Poincaré point's square marker, pixels at 100 dpi.
const MARKER: f64 = 2.5;

/// The colour of an attractor id or class: [`label_colour`], except for
/// [`UNSETTLED`], which is light grey.
fn atlas_colour(id: i32) -> Rgb {
    if id == UNSETTLED {
        UNSETTLED_GREY
    } else {
        label_colour(id)
    }
}

/// One band of the stacked basin-fraction plot: an attractor id (or a
/// class: -1 lost contact / diverged, -2 did not settle) and its basin
/// fraction at each value (0 where it does not exist).
#[derive(Debug, Clone, PartialEq)]
pub struct FractionBand {
    /// The attractor's id along its branch (>= 0), or a class (-1, -2).
    pub id: i32,
    /// The legend text.
    pub name: String,
    /// The basin fraction at each of the plot's values, in [0, 1].
    pub fractions: Vec<f64>,
}

/// Draws basin fractions against the parameter as stacked areas, each id in
/// its colour, as Attractors.jl's `plot_basins_curves` draws them.
///
/// Output: a `opts.width` x `opts.height` PNG at `path`; x is the parameter
/// named `param` over `values[0]..values[n - 1]`, y the basin fraction over
/// [0, 1]. At each value the bands are stacked bottom to top in the order of
/// `bands`; between two values a band's edges are straight lines. The legend,
/// one entry per band in the order given, stands right of the plot area.
///
/// `values` must be finite and strictly increasing, and every band needs one
/// fraction per value. A fraction that is not finite or is negative is drawn
/// as 0, one above 1 as 1, and a stack that sums past 1 is cut at the top of
/// the axis.
///
/// See also [`atlas_diagram`] for the attractors' Poincaré points.
pub fn atlas_fractions(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param: &str,
    values: &[f64],
    bands: &[FractionBand],
) -> Result<(), PlotError> {
    check_values(values)?;
    for band in bands {
        if band.fractions.len() != values.len() {
            return Err(PlotError::LengthMismatch {
                what: "atlas band fractions (one per parameter value)",
                expected: values.len(),
                got: band.fractions.len(),
            });
        }
    }
    let x_range = match values {
        [v] => frame::data_range("atlas parameter values", [*v], 0.0)?,
        _ => (values[0], values[values.len() - 1]),
    };
    let tops = stack_tops(values.len(), bands);
    let colours: Vec<Rgb> = bands.iter().map(|b| atlas_colour(b.id)).collect();
    let entries: Vec<Entry> = bands
        .iter()
        .zip(&colours)
        .map(|(b, c)| Entry::new(Swatch::Block(*c), b.name.clone()))
        .collect();
    render(path, opts, |root, st| {
        let main = frame::with_side_legend(root, st, &entries)?;
        let mut chart = frame::chart(&main, st, title, x_range, (0.0, 1.0))?;
        let (xs, ys) = frame::pixel_centres(&chart);
        let columns: Vec<Vec<f64>> = xs
            .iter()
            .map(|&v| tops_at(values, &tops, bands.len(), v))
            .collect();
        frame::raster_pixels(&chart, |col, row| {
            band_at(&columns[col], ys[row]).map(|k| colours[k])
        })?;
        frame::axes(&mut chart, st, param, "basin fraction", false)?;
        frame::border(&chart, st)?;
        frame::side_legend(root, &chart, st, &entries)
    })
}

/// Checks the parameter values of a fraction plot.
fn check_values(values: &[f64]) -> Result<(), PlotError> {
    const WHAT: &str = "atlas parameter values";
    if values.is_empty() {
        return Err(PlotError::NoData { what: WHAT });
    }
    for (index, v) in values.iter().enumerate() {
        if !v.is_finite() || (index > 0 && *v <= values[index - 1]) {
            return Err(PlotError::NotIncreasing { what: WHAT, index });
        }
    }
    Ok(())
}

/// The top of each band in the stack at each value: `tops[i * nb + k]` is
/// the sum of the fractions of bands `0..=k` at value `i` (`nb` bands).
fn stack_tops(n: usize, bands: &[FractionBand]) -> Vec<f64> {
    let nb = bands.len();
    let mut tops = vec![0.0; n * nb];
    for i in 0..n {
        let mut sum = 0.0;
        for (k, band) in bands.iter().enumerate() {
            let f = band.fractions[i];
            sum += if f.is_finite() {
                f.clamp(0.0, 1.0)
            } else {
                0.0
            };
            tops[i * nb + k] = sum;
        }
    }
    tops
}

/// The band tops at parameter `v`, linear between the two values around it
/// (held at the ends; a single value holds everywhere).
fn tops_at(values: &[f64], tops: &[f64], nb: usize, v: f64) -> Vec<f64> {
    let n = values.len();
    if n == 1 {
        return tops.to_vec();
    }
    let i = values.partition_point(|s| *s <= v).clamp(1, n - 1) - 1;
    let t = ((v - values[i]) / (values[i + 1] - values[i])).clamp(0.0, 1.0);
    let (a, b) = (
        &tops[i * nb..(i + 1) * nb],
        &tops[(i + 1) * nb..(i + 2) * nb],
    );
    a.iter().zip(b).map(|(a, b)| a + (b - a) * t).collect()
}

/// The band whose part of the stack holds height `y`: the first whose top
/// lies above `y` (a band of zero height never holds one); `None` below 0
/// and above the stack.
fn band_at(tops: &[f64], y: f64) -> Option<usize> {
    if y < 0.0 {
        return None;
    }
    tops.iter().position(|&top| y < top)
}

/// One Poincaré point of one attractor at one value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtlasPoint {
    /// The parameter value.
    pub value: f64,
    /// The displacement x at the Poincaré section.
    pub x: f64,
    /// The attractor's id along its branch (>= 0), or a class (-1, -2).
    pub id: i32,
}

/// Draws the bifurcation diagram of all attractors: x of each Poincaré
/// point against the parameter named `param`, each point a small filled
/// square (2.5 pixels at 100 dpi, scaled with dpi) in its id's colour, later
/// points over earlier ones.
///
/// Output: a `opts.width` x `opts.height` PNG at `path`. `range` is the
/// parameter axis' range, by default the span of the finite values; the y
/// axis, "x", spans the finite x values in range with 2% room. Points that
/// are not finite or lie outside `range` are left out. The legend stands
/// right of the plot area: the entries of `legend` (id -> name) in their
/// order, then the ids drawn but not named there ("attractor k", -1 "lost
/// contact / diverged", -2 "did not settle").
///
/// See also [`atlas_fractions`] for the attractors' basin fractions.
pub fn atlas_diagram(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param: &str,
    points: &[AtlasPoint],
    legend: &[(i32, String)],
    range: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let x_range = match range {
        Some(r) => frame::check_range("atlas parameter range", r)?,
        None => frame::data_range(
            "atlas points",
            points.iter().filter(|p| p.x.is_finite()).map(|p| p.value),
            0.0,
        )?,
    };
    let shown: Vec<&AtlasPoint> = points
        .iter()
        .filter(|p| p.x.is_finite() && p.value >= x_range.0 && p.value <= x_range.1)
        .collect();
    let y_range = frame::data_range("atlas points", shown.iter().map(|p| p.x), 0.02)?;
    let entries = diagram_entries(&shown, legend);
    render(path, opts, |root, st| {
        let main = frame::with_side_legend(root, st, &entries)?;
        let mut chart = frame::chart(&main, st, title, x_range, y_range)?;
        frame::axes(&mut chart, st, param, "x", true)?;
        let (w, h) = frame::plot_pixels(&chart);
        let mut ink: Vec<Option<Rgb>> = vec![None; w * h];
        let side = st.px(MARKER) as usize;
        for p in &shown {
            if let (Some(col), Some(row)) = (bin(p.value, x_range, w), bin(p.x, y_range, h)) {
                square(&mut ink, (w, h), (col, row), side, atlas_colour(p.id));
            }
        }
        frame::raster_pixels(&chart, |col, row| ink[row * w + col])?;
        frame::border(&chart, st)?;
        frame::side_legend(root, &chart, st, &entries)
    })
}

/// The legend of a diagram: the named ids in their order, then the ids of
/// `shown` not named, in increasing order.
fn diagram_entries(shown: &[&AtlasPoint], legend: &[(i32, String)]) -> Vec<Entry> {
    let mut entries: Vec<Entry> = legend
        .iter()
        .map(|(id, name)| Entry::new(Swatch::Square(atlas_colour(*id)), name.clone()))
        .collect();
    let present: BTreeSet<i32> = shown.iter().map(|p| p.id).collect();
    for id in present {
        if legend.iter().all(|(k, _)| *k != id) {
            let name = match id {
                LOST => "lost contact / diverged".to_string(),
                UNSETTLED => "did not settle".to_string(),
                k => format!("attractor {k}"),
            };
            entries.push(Entry::new(Swatch::Square(atlas_colour(id)), name));
        }
    }
    entries
}

/// The bin of `v` among `n` equal bins over `[lo, hi]` (the upper edge
/// belongs to the last bin); `None` outside.
fn bin(v: f64, (lo, hi): (f64, f64), n: usize) -> Option<usize> {
    if n == 0 || !(v >= lo && v <= hi) {
        return None;
    }
    Some((((v - lo) / (hi - lo) * n as f64) as usize).min(n - 1))
}

/// Paints a `side` x `side` square of `colour` centred on pixel `at` of a
/// `w` x `h` raster (row 0 at the bottom), cut at its edges.
fn square(
    ink: &mut [Option<Rgb>],
    (w, h): (usize, usize),
    at: (usize, usize),
    side: usize,
    colour: Rgb,
) {
    let span = |c: usize, n: usize| c.saturating_sub((side - 1) / 2)..(c + side / 2 + 1).min(n);
    for row in span(at.1, h) {
        for col in span(at.0, w) {
            ink[row * w + col] = Some(colour);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::PALETTE;
    use super::*;
    use std::path::PathBuf;

    /// A decoded RGB image (as tests/plot.rs decodes them).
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

        /// Pixels of colour `c` in columns `xs`, rows `ys`, as (x, y).
        fn find(
            &self,
            xs: std::ops::Range<usize>,
            ys: std::ops::Range<usize>,
            c: Rgb,
        ) -> Vec<(usize, usize)> {
            ys.flat_map(|y| xs.clone().map(move |x| (x, y)))
                .filter(|&(x, y)| self.px(x, y) == c)
                .collect()
        }

        /// The plot area's frame: the innermost (left, right, top, bottom)
        /// lines that are pure black over more than half the image (the
        /// border, inside the axis lines that touch it).
        fn frame(&self) -> (usize, usize, usize, usize) {
            let black = |xs: std::ops::Range<usize>, ys| self.find(xs, ys, Rgb::BLACK).len();
            let cols: Vec<usize> = (0..self.w)
                .filter(|&x| black(x..x + 1, 0..self.h) > self.h / 2)
                .collect();
            let rows: Vec<usize> = (0..self.h)
                .filter(|&y| black(0..self.w, y..y + 1) > self.w / 2)
                .collect();
            let ((l, r), (t, b)) = (inner(&cols), inner(&rows));
            (l, r, t, b)
        }

        /// Whether a solid `n` x `n` block of colour `c` has its top-left
        /// corner in columns `xs` (a legend swatch, not stray text pixels).
        fn has_block(&self, xs: std::ops::Range<usize>, c: Rgb, n: usize) -> bool {
            xs.filter(|&x| x + n <= self.w)
                .any(|x| (0..self.h - n).any(|y| self.find(x..x + n, y..y + n, c).len() == n * n))
        }
    }

    /// The last line of the first run of adjacent `lines` and the first of
    /// the last run.
    fn inner(lines: &[usize]) -> (usize, usize) {
        let n = lines.len();
        let first = (1..n).find(|&i| lines[i] != lines[i - 1] + 1).unwrap_or(n);
        let last = (1..n)
            .rev()
            .find(|&i| lines[i] != lines[i - 1] + 1)
            .unwrap_or(0);
        (lines[first - 1], lines[last])
    }

    fn decode(path: &Path) -> Img {
        let file = std::fs::File::open(path).expect("plot file exists");
        let mut dec = png::Decoder::new(std::io::BufReader::new(file));
        dec.set_transformations(png::Transformations::EXPAND);
        let mut reader = dec.read_info().expect("PNG header decodes");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("PNG image decodes");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        Img {
            w: info.width as usize,
            h: info.height as usize,
            rgb: buf,
        }
    }

    /// A fresh directory for one test's files; under `$SDSWEEP_PLOT_KEEP`
    /// when that is set (kept, to look at the images), as tests/plot.rs does.
    fn out_dir(name: &str) -> PathBuf {
        let dir = match std::env::var_os("SDSWEEP_PLOT_KEEP") {
            Some(base) => PathBuf::from(base).join(format!("atlas-{name}")),
            None => {
                std::env::temp_dir().join(format!("sdsweep-atlas-{}-{name}", std::process::id()))
            }
        };
        done(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    /// Removes a test's directory unless it is kept.
    fn done(dir: &Path) {
        if std::env::var_os("SDSWEEP_PLOT_KEEP").is_none() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    fn band(id: i32, fractions: Vec<f64>) -> FractionBand {
        FractionBand {
            id,
            name: format!("band {id}"),
            fractions,
        }
    }

    /// Renders `bands` over `values`, returns the image and its frame.
    fn fractions_image(
        name: &str,
        values: &[f64],
        bands: &[FractionBand],
    ) -> (Img, (usize, usize, usize, usize)) {
        let dir = out_dir(name);
        let path = dir.join("fractions.png");
        atlas_fractions(&path, &PlotOptions::default(), "atlas", "f", values, bands)
            .expect("plots");
        let img = decode(&path);
        done(&dir);
        let frame = img.frame();
        (img, frame)
    }

    /// Share of the plot area's inner rows of column `x` in colour `c`,
    /// and the rows it takes.
    fn column_share(
        img: &Img,
        (_, _, t, b): (usize, usize, usize, usize),
        x: usize,
        c: Rgb,
    ) -> (f64, Vec<usize>) {
        let rows: Vec<usize> = img
            .find(x..x + 1, t + 1..b, c)
            .iter()
            .map(|p| p.1)
            .collect();
        (rows.len() as f64 / (b - t - 1) as f64, rows)
    }

    #[test]
    fn fractions_stack_bottom_to_top_in_the_order_given_at_their_share_of_the_height() {
        let values: Vec<f64> = (0..20).map(|i| 0.3 + 0.01 * i as f64).collect();
        let bands = [band(0, vec![0.6; 20]), band(1, vec![0.4; 20])];
        let (img, fr) = fractions_image("stack", &values, &bands);
        let mid = (fr.0 + fr.1) / 2;
        let (s0, rows0) = column_share(&img, fr, mid, PALETTE[0]);
        let (s1, rows1) = column_share(&img, fr, mid, PALETTE[1]);
        assert!(
            (s0 - 0.6).abs() < 0.02,
            "band 0 takes {s0:.3} of the height"
        );
        assert!(
            (s1 - 0.4).abs() < 0.02,
            "band 1 takes {s1:.3} of the height"
        );
        // Image rows grow downwards: the first band is the lower one.
        let lowest1 = rows1.iter().max().copied().unwrap_or(0);
        assert!(rows0.iter().all(|&y| y > lowest1), "band 0 under band 1");
    }

    #[test]
    fn fraction_edges_are_straight_between_values() {
        let bands = [band(0, vec![0.2, 0.8]), band(1, vec![0.8, 0.2])];
        let (img, fr) = fractions_image("edges", &[0.0, 1.0], &bands);
        for (at, want) in [(0.25, 0.35), (0.5, 0.5), (0.75, 0.65)] {
            let x = fr.0 + ((fr.1 - fr.0) as f64 * at).round() as usize;
            let (s0, _) = column_share(&img, fr, x, PALETTE[0]);
            assert!(
                (s0 - want).abs() < 0.02,
                "at {at}: band 0 takes {s0:.3}, want {want}"
            );
        }
    }

    #[test]
    fn fraction_bands_show_their_colours_where_they_exist_and_the_legend_beside_the_plot() {
        let values: Vec<f64> = (0..=10).map(f64::from).collect();
        let right = |f: f64| {
            values
                .iter()
                .map(|&v| if v >= 5.0 { f } else { 0.0 })
                .collect()
        };
        let bands = [
            band(0, vec![0.4; 11]),
            band(3, right(0.3)),
            band(UNSETTLED, vec![0.2; 11]),
            band(LOST, right(0.05)),
        ];
        let (img, fr) = fractions_image("legend", &values, &bands);
        let (l, r, t, b) = fr;
        let inside = |c| img.find(l + 1..r, t + 1..b, c);
        let colours = [PALETTE[0], PALETTE[3], UNSETTLED_GREY];
        for c in colours {
            assert!(inside(c).len() > 1000, "{c:?} fills its band");
        }
        // Band 3 is 0 up to f = 4 and ramps up from there.
        let col4 = l + (r - l) * 4 / 10;
        assert!(
            inside(PALETTE[3]).iter().all(|p| p.0 >= col4),
            "band 3 only where it exists"
        );
        // -1 is black, on top of the stack: rows 0.9..0.95 at f = 7.5.
        let x = l + (r - l) * 3 / 4;
        let (s, rows) = column_share(&img, fr, x, Rgb::BLACK);
        let row_of = |y: f64| t as f64 + (1.0 - y) * (b - t) as f64;
        assert!((s - 0.05).abs() < 0.01, "lost takes {s:.3} of the height");
        assert!(
            rows.iter()
                .all(|&y| (y as f64) > row_of(0.96) && (y as f64) < row_of(0.89)),
            "{rows:?}"
        );
        // The legend: a swatch of each colour right of the plot area, top
        // to bottom in the order given, with no band colour between.
        let swatch_rows: Vec<f64> = colours
            .iter()
            .map(|&c| {
                assert!(img.has_block(r + 1..img.w, c, 6), "legend swatch of {c:?}");
                let px = img.find(r + 1..img.w, 0..img.h, c);
                px.iter().map(|p| p.1 as f64).sum::<f64>() / px.len() as f64
            })
            .collect();
        assert!(
            swatch_rows.windows(2).all(|w| w[0] < w[1]),
            "legend order {swatch_rows:?}"
        );
        for c in [PALETTE[0], PALETTE[3]] {
            assert!(
                img.find(r + 1..r + 12, 0..img.h, c).is_empty(),
                "gap before the legend"
            );
            let outside = img.find(0..l, 0..img.h, c).len()
                + img.find(l..r + 1, 0..t, c).len()
                + img.find(l..r + 1, b + 1..img.h, c).len();
            assert_eq!(outside, 0, "{c:?} only in the plot area and the legend");
        }
        // The legend's grey rim is right of the plot area, not over it.
        let rim = Rgb(120, 120, 120);
        assert!(inside(rim).is_empty(), "no legend over the data");
        assert!(
            !img.find(r + 1..img.w, t..b, rim).is_empty(),
            "the legend's rim"
        );
    }

    /// Renders three points, and one out of range that must not widen the y
    /// axis; returns the image.
    fn diagram_image(name: &str, opts: &PlotOptions) -> Img {
        let dir = out_dir(name);
        let path = dir.join("diagram.png");
        let p = |value, x, id| AtlasPoint { value, x, id };
        let points = [
            p(0.25, 0.8, 0),
            p(0.75, -0.5, 1),
            p(0.5, 0.1, UNSETTLED),
            p(1.5, 5.0, 0),
        ];
        let legend = [(0, "period 1".to_string()), (1, "period 2".to_string())];
        atlas_diagram(
            &path,
            opts,
            "atlas",
            "f",
            &points,
            &legend,
            Some((0.0, 1.0)),
        )
        .expect("plots");
        let img = decode(&path);
        done(&dir);
        img
    }

    #[test]
    fn diagram_draws_each_id_in_its_colour_at_its_point_as_a_square_scaled_by_dpi() {
        for (dpi, side) in [(100.0, 3), (200.0, 5)] {
            let opts = PlotOptions {
                dpi,
                ..PlotOptions::default()
            };
            let img = diagram_image(&format!("diagram{dpi}"), &opts);
            let (l, r, t, b) = img.frame();
            // The y axis spans x in [-0.5, 0.8] with 2% room.
            let (lo, hi) = (-0.5 - 0.026, 0.8 + 0.026);
            let at = |v: f64, x: f64| {
                let col = l as f64 + v * (r - l) as f64;
                (col, t as f64 + (hi - x) / (hi - lo) * (b - t) as f64)
            };
            let ids = [(0.25, 0.8, PALETTE[0]), (0.75, -0.5, PALETTE[1])];
            for (v, x, c) in ids.into_iter().chain([(0.5, 0.1, UNSETTLED_GREY)]) {
                let px = img.find(l + 1..r, t + 1..b, c);
                let (cx, cy) = at(v, x);
                // One square, and nothing else of its colour.
                assert_eq!(px.len(), side * side, "{c:?} at {dpi} dpi: {px:?}");
                let d = side as f64;
                let near = |p: &(usize, usize)| {
                    (p.0 as f64 - cx).abs() <= d && (p.1 as f64 - cy).abs() <= d
                };
                assert!(px.iter().all(near), "{c:?} at ({cx:.0}, {cy:.0}): {px:?}");
            }
            // Each id has a legend dot right of the plot area; -2 is named
            // there though the given legend leaves it out.
            for c in [PALETTE[0], PALETTE[1], UNSETTLED_GREY] {
                assert!(img.has_block(r + 1..img.w, c, 4), "legend dot of {c:?}");
            }
        }
    }

    #[test]
    fn bad_input_is_refused_and_writes_nothing() {
        let dir = out_dir("errors");
        let opts = PlotOptions::default();
        let frac = |values: &[f64], bands: &[FractionBand]| {
            atlas_fractions(&dir.join("f.png"), &opts, "", "f", values, bands)
        };
        let err = frac(&[], &[]);
        assert!(matches!(err, Err(PlotError::NoData { .. })), "{err:?}");
        let err = frac(&[0.0, 1.0], &[band(0, vec![0.5, 0.5]), band(1, vec![0.5])]);
        assert!(
            matches!(err, Err(PlotError::LengthMismatch { got: 1, .. })),
            "{err:?}"
        );
        for values in [
            [0.0, f64::NAN],
            [0.0, f64::INFINITY],
            [1.0, 0.0],
            [1.0, 1.0],
        ] {
            let err = frac(&values, &[band(0, vec![0.5, 0.5])]);
            assert!(
                matches!(err, Err(PlotError::NotIncreasing { index: 1, .. })),
                "{values:?}: {err:?}"
            );
        }
        let diagram = |points: &[AtlasPoint], range| {
            atlas_diagram(&dir.join("d.png"), &opts, "", "f", points, &[], range)
        };
        let err = diagram(&[], None);
        assert!(matches!(err, Err(PlotError::NoData { .. })), "{err:?}");
        let at = |x| {
            [AtlasPoint {
                value: 0.5,
                x,
                id: 0,
            }]
        };
        let err = diagram(&at(f64::NAN), Some((0.0, 1.0)));
        assert!(matches!(err, Err(PlotError::NoData { .. })), "{err:?}");
        let err = diagram(&at(0.0), Some((1.0, 0.0)));
        assert!(matches!(err, Err(PlotError::BadRange { .. })), "{err:?}");
        let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
        done(&dir);
        assert!(left.is_empty(), "no files after failures: {left:?}");
    }
}
