//! Maps over a grid: basins of attraction over (x0, x'0), two-parameter
//! regime maps, and the sliding (stick) region in the (x, t) plane. Each plot
//! pixel takes the value of the grid sample nearest to it.

use std::collections::BTreeMap;
use std::path::Path;

use super::frame::{self, Entry, Swatch};
use super::lines::{Curve, draw_curves};
use super::{Area, PlotError, PlotOptions, Rgb, label_colour, render};

/// A basin-of-attraction map: one attractor label per initial condition.
#[derive(Debug, Clone, Copy)]
pub struct BasinMap<'a> {
    /// Initial displacements x0, strictly increasing (grid columns).
    pub x_values: &'a [f64],
    /// Initial velocities x'0, strictly increasing (grid rows).
    pub y_values: &'a [f64],
    /// `labels[j * nx + i]` for `(x_values[i], y_values[j])`, x fastest;
    /// -1 is lost contact / diverged (black).
    pub labels: &'a [i32],
    /// Names of the labels, in legend order; labels found in the data but not
    /// named here are listed after them as "label k" (-1 as "lost contact /
    /// diverged").
    pub legend: &'a [(i32, String)],
}

/// Draws a basin map: categorical colours from [`super::PALETTE`] (see
/// [`label_colour`]), a legend beside the map naming each label, axes x0
/// and x'0.
pub fn basin(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    map: &BasinMap<'_>,
) -> Result<(), PlotError> {
    let entries = basin_entries(map);
    let view = MapView {
        title,
        names: ("x0", "x'0"),
        cells: Cells::checked(
            ["basin labels", "basin x values", "basin y values"],
            map.x_values,
            map.y_values,
            map.labels.len(),
        )?,
    };
    view.render_with_legend(path, opts, &entries, |k| Some(label_colour(map.labels[k])))
}

/// The legend of a basin map: the named labels in their order, then those
/// found in the data but not named.
fn basin_entries(map: &BasinMap<'_>) -> Vec<Entry> {
    let mut entries: Vec<Entry> = map
        .legend
        .iter()
        .map(|(l, name)| Entry::new(Swatch::Block(label_colour(*l)), name.clone()))
        .collect();
    let mut present: Vec<i32> = map.labels.to_vec();
    present.sort_unstable();
    present.dedup();
    for l in present {
        if map.legend.iter().all(|(k, _)| *k != l) {
            let name = if l == -1 {
                "lost contact / diverged".to_string()
            } else {
                format!("label {l}")
            };
            entries.push(Entry::new(Swatch::Block(label_colour(l)), name));
        }
    }
    entries
}

/// How a regime layer's values are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayerKind {
    /// Whole-number classes (status code, attractor id): a distinct colour
    /// for every class present (see [`class_colours`]), named in a legend.
    Categorical,
    /// Periods found up to `p_max`: as [`LayerKind::Categorical`], with
    /// period 0 (none found up to `p_max`: chaotic or longer) in neutral
    /// grey ([`Rgb::NO_PERIOD`]), named so in the legend.
    Periods {
        /// The longest period the detector looked for.
        p_max: u32,
    },
    /// A continuous quantity (stick fraction, multiplier modulus): viridis
    /// from the smallest to the largest finite value, with a colour bar.
    Continuous,
    /// A signed quantity (Lyapunov exponent): a diverging map, white at 0,
    /// blue below and red above, over limits symmetric about 0, with a
    /// colour bar.
    Diverging,
}

/// A two-parameter regime map: one layer value per (p1, p2) cell.
#[derive(Debug, Clone, Copy)]
pub struct RegimeMap<'a> {
    /// Name of the first (horizontal) parameter.
    pub p1: &'a str,
    /// Its values, strictly increasing (grid columns).
    pub v1: &'a [f64],
    /// Name of the second (vertical) parameter.
    pub p2: &'a str,
    /// Its values, strictly increasing (grid rows).
    pub v2: &'a [f64],
    /// Name of the layer shown (legend and colour-bar title).
    pub layer: &'a str,
    /// `values[j * v1.len() + i]` for `(v1[i], v2[j])`, p1 fastest; NaN
    /// (no value: lost contact, diverged) is drawn grey.
    pub values: &'a [f64],
    /// Categorical classes, periods, or a continuous or signed quantity.
    pub kind: LayerKind,
}

/// Draws a regime map: categorical layers with a legend, continuous and
/// signed layers with a colour bar; NaN cells light grey ([`Rgb::NO_VALUE`]).
pub fn regime(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    map: &RegimeMap<'_>,
) -> Result<(), PlotError> {
    let view = MapView {
        title,
        names: (map.p1, map.p2),
        cells: Cells::checked(
            [
                "regime values",
                "regime first parameter values",
                "regime second parameter values",
            ],
            map.v1,
            map.v2,
            map.values.len(),
        )?,
    };
    // No value (lost contact, diverged) is grey whatever the layer.
    let cell = |colour: &dyn Fn(f64) -> Rgb, k: usize| {
        let v = map.values[k];
        Some(if v.is_finite() {
            colour(v)
        } else {
            Rgb::NO_VALUE
        })
    };
    let p_max = match map.kind {
        LayerKind::Categorical => None,
        LayerKind::Periods { p_max } => Some(p_max),
        LayerKind::Continuous | LayerKind::Diverging => {
            let (vr, scale): ((f64, f64), fn(f64) -> Rgb) = if map.kind == LayerKind::Diverging {
                (symmetric_range(map.values), frame::diverging)
            } else {
                let r = frame::data_range("regime values", map.values.iter().copied(), 0.0)
                    .unwrap_or((0.0, 1.0));
                (r, frame::viridis)
            };
            let colour = |v: f64| scale((v - vr.0) / (vr.1 - vr.0));
            return render(path, opts, |root, st| {
                let bar_w = st.ipx(180.0);
                let (main, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - bar_w);
                let chart = view.draw(&main, st, |k| cell(&colour, k))?;
                frame::border(&chart, st)?;
                let font = (!title.is_empty())
                    .then(|| frame::title_style(&main, st, title))
                    .transpose()?;
                colour_bar(&side, st, font, map.layer, vr, scale)
            });
        }
    };
    // Classes of the finite cells only: a NaN cell is grey (no value), not
    // a class of its own.
    let classes = class_colours(
        map.values
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| category(*v)),
        p_max.is_some(),
    );
    let colour = |v: f64| classes.colour(category(v));
    let entries = classes.entries(map, p_max);
    view.render_with_legend(path, opts, &entries, |k| cell(&colour, k))
}

/// Limits symmetric about 0 spanning the finite `values` (-1..1 when none
/// is non-zero).
fn symmetric_range(values: &[f64]) -> (f64, f64) {
    let m = values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let m = if m > 0.0 { m } else { 1.0 };
    (-m, m)
}

/// Distinct colours for the classes of a categorical layer, in order of
/// value; past [`CLASS_COLOURS`]' length the largest classes share one bin
/// colour, which the legend names as a range.
#[derive(Debug, Clone)]
pub struct ClassColours {
    /// Each class present and its colour.
    pub colours: BTreeMap<i32, Rgb>,
    /// The classes that share the bin colour (empty when all are distinct).
    pub binned: Vec<i32>,
    /// Whether class 0 is "no period found" (grey).
    no_period: bool,
}

/// The distinct colours of categorical map classes: Tableau 20 without its
/// two greys (grey means "no period" or "no value"), strong colours first.
pub const CLASS_COLOURS: [Rgb; 18] = Rgb::table([
    0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b, 0xe377c2, 0xbcbd22, 0x17becf,
    0xaec7e8, 0xffbb78, 0x98df8a, 0xff9896, 0xc5b0d5, 0xc49c94, 0xf7b6d2, 0xdbdb8d, 0x9edae5,
]);

/// The colour of the bin of classes past [`CLASS_COLOURS`].
pub const CLASS_BIN: Rgb = Rgb(60, 40, 20);

/// The colours of the classes in `present` (any order, repeats allowed);
/// with `no_period`, class 0 is grey ([`Rgb::NO_PERIOD`]) and takes no
/// palette colour. Negative classes (-1: lost contact) are black or dark
/// grey as [`label_colour`] gives them.
pub fn class_colours(present: impl Iterator<Item = i32>, no_period: bool) -> ClassColours {
    let mut all: Vec<i32> = present.collect();
    all.sort_unstable();
    all.dedup();
    let mut colours = BTreeMap::new();
    let mut ranked = Vec::new();
    for k in all {
        if no_period && k == 0 {
            colours.insert(0, Rgb::NO_PERIOD);
        } else if k < 0 {
            colours.insert(k, label_colour(k));
        } else {
            ranked.push(k);
        }
    }
    let n = CLASS_COLOURS.len();
    let distinct = if ranked.len() <= n {
        ranked.len()
    } else {
        n - 1
    };
    for (i, k) in ranked.iter().enumerate() {
        colours.insert(
            *k,
            CLASS_COLOURS
                .get(i)
                .copied()
                .filter(|_| i < distinct)
                .unwrap_or(CLASS_BIN),
        );
    }
    ClassColours {
        colours,
        binned: ranked[distinct..].to_vec(),
        no_period,
    }
}

impl ClassColours {
    /// The colour of class `k` (the bin colour for a class not present).
    pub fn colour(&self, k: i32) -> Rgb {
        self.colours.get(&k).copied().unwrap_or(CLASS_BIN)
    }

    /// The legend: one row per distinct class, one for the bin, "no
    /// period" and "no value" where present.
    fn entries(&self, map: &RegimeMap<'_>, p_max: Option<u32>) -> Vec<Entry> {
        let mut entries: Vec<Entry> = self
            .colours
            .iter()
            .filter(|(k, _)| !(self.binned.contains(k) || (self.no_period && **k == 0)))
            .map(|(k, c)| Entry::new(Swatch::Block(*c), format!("{} = {k}", map.layer)))
            .collect();
        if let (Some(first), Some(last)) = (self.binned.first(), self.binned.last()) {
            entries.push(Entry::new(
                Swatch::Block(CLASS_BIN),
                format!(
                    "{} = {first}..{last} ({} values, one colour)",
                    map.layer,
                    self.binned.len()
                ),
            ));
        }
        if let (true, Some(p)) = (self.colours.contains_key(&0) && self.no_period, p_max) {
            entries.push(Entry::new(
                Swatch::Block(Rgb::NO_PERIOD),
                format!("no period <= {p} (chaotic or longer)"),
            ));
        }
        if map.values.iter().any(|v| !v.is_finite()) {
            entries.push(Entry::new(Swatch::Block(Rgb::NO_VALUE), "no value"));
        }
        entries
    }
}

/// The class of a categorical value: the nearest whole number.
fn category(v: f64) -> i32 {
    v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

/// A vertical bar of `scale` over `range` on `side`, ticks on its right,
/// the layer name under it.
fn colour_bar(
    side: &Area<'_>,
    st: &frame::Style,
    title_font: Option<plotters::style::TextStyle<'static>>,
    layer: &str,
    range: (f64, f64),
    scale: fn(f64) -> Rgb,
) -> Result<(), PlotError> {
    let mut bar = frame::side_chart(side, st, title_font, range)?;
    let (_, h) = frame::plot_pixels(&bar);
    frame::raster_pixels(&bar, |_, row| Some(scale((row as f64 + 0.5) / h as f64)))?;
    let span = range.1 - range.0;
    let fmt = move |v: &f64| frame::tick_label(*v, span);
    let mut mesh = bar.configure_mesh();
    mesh.y_label_formatter(&fmt)
        .disable_mesh()
        .disable_x_axis()
        .x_desc(layer)
        .label_style(st.tick())
        .axis_desc_style(st.label())
        .y_labels(8)
        .set_all_tick_mark_size(st.px(6.0));
    mesh.draw()?;
    frame::border(&bar, st)?;
    Ok(())
}

/// The sliding (stick) region of the forced system over one period, as a
/// sampled indicator on an (x, t) grid.
#[derive(Debug, Clone, Copy)]
pub struct SlidingRegion<'a> {
    /// The x interval; samples at `nx` evenly spaced points, ends included.
    pub x_range: (f64, f64),
    /// The t interval; samples at `nt` evenly spaced points, ends included.
    pub t_range: (f64, f64),
    /// Number of x samples.
    pub nx: usize,
    /// Number of t samples.
    pub nt: usize,
    /// `inside[j * nx + i]`: whether (x_i, t_j) lies in the stick region
    /// Sigma_s (|F(x, t)| <= mu_s fn(x)); x fastest.
    pub inside: &'a [bool],
    /// Curves drawn over the region (boundaries L1, L2, a trajectory), with
    /// points as (x, t).
    pub overlays: &'a [Curve],
}

/// Draws the sliding region (Fig. 10-11): grey where the mass sticks on
/// reaching x' = v0, pale blue where it crosses, with optional overlay curves;
/// x across, t up.
pub fn sliding_region(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    region: &SlidingRegion<'_>,
) -> Result<(), PlotError> {
    let (nx, nt) = (region.nx, region.nt);
    frame::check_grid("sliding region cells", nx, nt, region.inside.len())?;
    let xr = frame::check_range("sliding region x range", region.x_range)?;
    let tr = frame::check_range("sliding region t range", region.t_range)?;
    let samples = |n: usize, (lo, hi): (f64, f64)| -> Vec<f64> {
        if n == 1 {
            return vec![lo];
        }
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let (xs, ts) = (samples(nx, xr), samples(nt, tr));
    let view = MapView {
        title,
        names: ("x", "t"),
        cells: Cells {
            xs: &xs,
            ys: &ts,
            xr,
            yr: tr,
        },
    };
    let mut entries = vec![
        Entry::new(Swatch::Block(Rgb::STICK_REGION), "stick region"),
        Entry::new(Swatch::Block(CROSSING), "crossing"),
    ];
    entries.extend(super::lines::curve_entries(region.overlays));
    render(path, opts, |root, st| {
        // The legend beside the map: over it, it would hide the region.
        let main = frame::with_side_legend(root, st, &entries)?;
        let mut chart = view.draw(&main, st, |k| {
            Some(if region.inside[k] {
                Rgb::STICK_REGION
            } else {
                CROSSING
            })
        })?;
        draw_curves(&mut chart, st, region.overlays)?;
        frame::border(&chart, st)?;
        frame::side_legend(root, &chart, st, &entries)
    })
}

/// The pale blue of the crossing part of the (x, t) plane: not white, so
/// its legend swatch and the plot area's extent show.
const CROSSING: Rgb = Rgb(226, 236, 248);

/// The grid of a map: the samples of its columns and rows (`k = j * nx +
/// i` for column i, row j) and the axis ranges they are drawn over.
struct Cells<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    xr: (f64, f64),
    yr: (f64, f64),
}

impl<'a> Cells<'a> {
    /// The grid of `xs` by `ys` cells holding `got` values, each sample
    /// owning the pixels nearest to it; `what` names the values, `xs` and
    /// `ys` in errors.
    fn checked(
        what: [&'static str; 3],
        xs: &'a [f64],
        ys: &'a [f64],
        got: usize,
    ) -> Result<Self, PlotError> {
        frame::check_grid(what[0], xs.len(), ys.len(), got)?;
        Ok(Cells {
            xs,
            ys,
            xr: frame::cell_range(what[1], xs)?,
            yr: frame::cell_range(what[2], ys)?,
        })
    }
}

/// A map as drawn: its title, axis names (x, y) and grid.
struct MapView<'a> {
    title: &'a str,
    names: (&'a str, &'a str),
    cells: Cells<'a>,
}

impl MapView<'_> {
    /// The chart on `area`, each plot pixel coloured `colour(k)` of the cell
    /// nearest to it (`None` leaves it white), then the axes.
    fn draw<'c, 'b>(
        &self,
        area: &'c Area<'b>,
        st: &frame::Style,
        colour: impl Fn(usize) -> Option<Rgb>,
    ) -> Result<frame::Chart2d<'c, 'b>, PlotError> {
        let c = &self.cells;
        let mut chart = frame::chart(area, st, self.title, c.xr, c.yr)?;
        let (cx, cy) = pixel_cells(&chart, c.xs, c.ys);
        let nx = c.xs.len();
        frame::raster_pixels(&chart, |col, row| colour(cy[row] * nx + cx[col]))?;
        frame::axes(&mut chart, st, self.names.0, self.names.1, false)?;
        Ok(chart)
    }

    /// Draws the map to `path` with the legend `entries` beside it, level
    /// with the plot area's top.
    fn render_with_legend(
        &self,
        path: &Path,
        opts: &PlotOptions,
        entries: &[Entry],
        colour: impl Fn(usize) -> Option<Rgb>,
    ) -> Result<(), PlotError> {
        render(path, opts, |root, st| {
            let main = frame::with_side_legend(root, st, entries)?;
            let chart = self.draw(&main, st, colour)?;
            frame::border(&chart, st)?;
            frame::side_legend(root, &chart, st, entries)
        })
    }
}

/// For each plot column and row, the nearest grid column and row.
fn pixel_cells(chart: &frame::Chart2d<'_, '_>, xs: &[f64], ys: &[f64]) -> (Vec<usize>, Vec<usize>) {
    let (px, py) = frame::pixel_centres(chart);
    (
        px.iter().map(|&x| frame::nearest(xs, x)).collect(),
        py.iter().map(|&y| frame::nearest(ys, y)).collect(),
    )
}
