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
    /// Whole-number classes (period, status code): one palette colour per
    /// value (see [`label_colour`]), named in a legend.
    Categorical,
    /// A continuous quantity (stick fraction, Lyapunov exponent): viridis
    /// from the smallest to the largest finite value, with a colour bar.
    Continuous,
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
    /// Categorical classes or a continuous quantity.
    pub kind: LayerKind,
}

/// Draws a regime map: categorical layers with a legend, continuous layers
/// with a colour bar; NaN cells grey.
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
    match map.kind {
        LayerKind::Categorical => {
            let colour = |v: f64| label_colour(category(v));
            view.render_with_legend(path, opts, &regime_entries(map), |k| cell(&colour, k))
        }
        LayerKind::Continuous => {
            let vr = frame::data_range("regime values", map.values.iter().copied(), 0.0)
                .unwrap_or((0.0, 1.0));
            let colour = |v: f64| frame::viridis((v - vr.0) / (vr.1 - vr.0));
            render(path, opts, |root, st| {
                let bar_w = st.ipx(180.0);
                let (main, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - bar_w);
                let chart = view.draw(&main, st, |k| cell(&colour, k))?;
                frame::border(&chart, st)?;
                colour_bar(&side, st, title, map.layer, vr)
            })
        }
    }
}

/// The legend of a categorical regime map: one row per class found, then
/// "no value" if any cell has none.
fn regime_entries(map: &RegimeMap<'_>) -> Vec<Entry> {
    let mut classes = BTreeMap::new();
    for v in map.values.iter().filter(|v| v.is_finite()) {
        let k = category(*v);
        classes.entry(k).or_insert(label_colour(k));
    }
    let mut entries: Vec<Entry> = classes
        .iter()
        .map(|(k, c)| Entry::new(Swatch::Block(*c), format!("{} = {k}", map.layer)))
        .collect();
    if map.values.iter().any(|v| !v.is_finite()) {
        entries.push(Entry::new(Swatch::Block(Rgb::NO_VALUE), "no value"));
    }
    entries
}

/// The class of a categorical value: the nearest whole number.
fn category(v: f64) -> i32 {
    v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

/// A vertical viridis bar over `range` on `side`, ticks on its right, the
/// layer name under it.
fn colour_bar(
    side: &Area<'_>,
    st: &frame::Style,
    title: &str,
    layer: &str,
    range: (f64, f64),
) -> Result<(), PlotError> {
    let mut bar = frame::side_chart(side, st, title, range)?;
    let (_, h) = frame::plot_pixels(&bar);
    frame::raster_pixels(&bar, |_, row| {
        Some(frame::viridis((row as f64 + 0.5) / h as f64))
    })?;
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
/// reaching x' = v0, white where it crosses, with optional overlay curves;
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
        Entry::new(Swatch::Block(Rgb::WHITE), "crossing"),
    ];
    entries.extend(super::lines::curve_entries(region.overlays));
    render(path, opts, |root, st| {
        let mut chart = view.draw(root, st, |k| region.inside[k].then_some(Rgb::STICK_REGION))?;
        draw_curves(&mut chart, st, region.overlays)?;
        frame::border(&chart, st)?;
        frame::legend_upper_right(root, &chart, st, &entries)
    })
}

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
