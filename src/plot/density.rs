//! Bifurcation diagrams as sample densities: samples are binned at the plot
//! area's pixel resolution and each bin is drawn as one pixel, shaded on a
//! log scale (dense = dark), with stuck samples in green over them. Millions
//! of samples cost one pass over the samples plus one over the pixels.
//! [`bifurcation_points`] marks located bifurcation points on the diagram
//! (see [`super::annotate`]).

use std::path::Path;

use super::annotate::{Annotations, BifMarker};
use super::frame::{self, Entry, Swatch};
use super::{PlotError, PlotOptions, Rgb, render};

/// One stroboscopic (Poincaré) sample of a bifurcation scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BifPoint {
    /// The swept parameter's value for the lane.
    pub param: f64,
    /// The displacement x at the sample instant kT.
    pub x: f64,
    /// Whether the lane was sticking (x' = v0) at the sample instant.
    pub stuck: bool,
}

/// A precomputed (parameter bin, x bin) count grid, such as the device's
/// `--density WxH` accumulation.
#[derive(Debug, Clone, Copy)]
pub struct DensityGrid<'a> {
    /// `counts[j * nx + i]`: samples in parameter bin `i` (0 at
    /// `param_range.0`) and x bin `j` (0 at `x_range.0`); parameter fastest.
    pub counts: &'a [u32],
    /// Stuck samples per bin, same layout; drawn green over the density.
    pub stuck_counts: Option<&'a [u32]>,
    /// Number of parameter bins.
    pub nx: usize,
    /// Number of x bins.
    pub ny: usize,
    /// The parameter interval the bins split evenly.
    pub param_range: (f64, f64),
    /// The x interval the bins split evenly.
    pub x_range: (f64, f64),
}

/// Draws a bifurcation diagram of `points`: x against `param_name`, shaded
/// by sample density, stuck samples green.
///
/// Output: a `opts.width` x `opts.height` PNG at `path`. `param_range`
/// defaults to the span of the finite parameter values; the x axis spans
/// the finite x values with 2% room. Non-finite samples and samples outside
/// `param_range` are skipped.
///
/// See also [`bifurcation_density`] for a precomputed grid,
/// [`bifurcation_points`] for located points marked on the diagram.
pub fn bifurcation(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param_name: &str,
    points: &[BifPoint],
    param_range: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    bifurcation_points(path, opts, title, param_name, points, &[], param_range)
}

/// Draws a bifurcation diagram of `points` as [`bifurcation`] does, with
/// each of `markers` (located bifurcation points) as a vertical line in its
/// kind's colour, its label beside the line in a band kept free at the top
/// of the plot area (labels staggered in rows so that none overlaps
/// another), and the kinds present in the legend.
///
/// Output: a `opts.width` x `opts.height` PNG at `path`. Markers outside
/// `param_range` (or not finite) are left out; kinds get colours in order
/// of first appearance in `markers`, from the categorical palette without
/// its green and grey (more than eight kinds repeat them).
pub fn bifurcation_points(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param_name: &str,
    points: &[BifPoint],
    markers: &[BifMarker],
    param_range: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let param_range = match param_range {
        Some(r) => frame::check_range("bifurcation parameter range", r)?,
        None => frame::data_range(
            "bifurcation samples",
            points.iter().filter(|p| p.x.is_finite()).map(|p| p.param),
            0.0,
        )?,
    };
    let in_range =
        |p: &&BifPoint| p.param.is_finite() && p.param >= param_range.0 && p.param <= param_range.1;
    let x_range = frame::data_range(
        "bifurcation samples",
        points.iter().filter(in_range).map(|p| p.x),
        0.02,
    )?;
    draw(
        path,
        opts,
        Labels { title, param_name },
        Source::Points(points),
        (param_range, x_range),
        markers,
    )
}

/// Draws a bifurcation diagram from a precomputed count grid (see
/// [`DensityGrid`] for its layout); the grid is resampled to the plot
/// area's pixels (summing bins when there are more bins than pixels).
///
/// See also [`bifurcation`] for raw samples.
pub fn bifurcation_density(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param_name: &str,
    grid: &DensityGrid<'_>,
) -> Result<(), PlotError> {
    frame::check_grid("density counts", grid.nx, grid.ny, grid.counts.len())?;
    if let Some(stuck) = grid.stuck_counts {
        frame::check_grid("density stuck counts", grid.nx, grid.ny, stuck.len())?;
    }
    let param_range = frame::check_range("density parameter range", grid.param_range)?;
    let x_range = frame::check_range("density x range", grid.x_range)?;
    draw(
        path,
        opts,
        Labels { title, param_name },
        Source::Grid(grid),
        (param_range, x_range),
        &[],
    )
}

enum Source<'a> {
    Points(&'a [BifPoint]),
    Grid(&'a DensityGrid<'a>),
}

/// Per-pixel sample and stuck-sample counts, row 0 at the bottom.
struct Pixels {
    w: usize,
    counts: Vec<u64>,
    stuck: Vec<u64>,
}

/// The texts of a diagram's frame.
struct Labels<'a> {
    title: &'a str,
    param_name: &'a str,
}

fn draw(
    path: &Path,
    opts: &PlotOptions,
    labels: Labels<'_>,
    source: Source<'_>,
    (param_range, x_range): ((f64, f64), (f64, f64)),
    markers: &[BifMarker],
) -> Result<(), PlotError> {
    render(path, opts, |full, st| {
        let bar_w = st.ipx(150.0);
        let (root, side) = full.split_horizontally(full.dim_in_pixel().0 as i32 - bar_w);
        let root = &root;
        let notes = Annotations::layout(root, st, labels.title, param_range, markers)?;
        let x_range = notes.y_range(x_range);
        let mut chart = frame::chart(root, st, labels.title, param_range, x_range)?;
        frame::axes(&mut chart, st, labels.param_name, "x(kT)", true)?;
        // Under the samples: where a line crosses data the data shows.
        notes.lines(&mut chart, st)?;
        let (w, h) = frame::plot_pixels(&chart);
        let px = match source {
            Source::Points(points) => bin_points(points, param_range, x_range, w, h),
            Source::Grid(grid) => resample(grid, w, h),
        };
        let shade = Shade::of(&px.counts);
        let smax = shade_max(&px.stuck);
        frame::raster_pixels(&chart, |col, row| {
            let c = px.counts[row * px.w + col];
            (c > 0).then(|| density_colour(shade.t(c)))
        })?;
        // Stuck samples over the density, each a plus of five pixels so a
        // lone one shows.
        let stuck_at = |col: usize, row: usize| -> u64 {
            let at = |c: usize, r: usize| px.stuck[r * px.w + c];
            let mut s = at(col, row);
            if s == 0 {
                let near = [(0, 1), (2, 1), (1, 0), (1, 2)];
                for (dc, dr) in near {
                    let (c, r) = ((col + dc).wrapping_sub(1), (row + dr).wrapping_sub(1));
                    if c < w && r < h {
                        s = s.max(at(c, r));
                    }
                }
            }
            s
        };
        if smax > 0 {
            let stuck_shade = Shade::of(&px.stuck);
            frame::raster_pixels(&chart, |col, row| {
                let s = stuck_at(col, row);
                (s > 0).then(|| stuck_colour(stuck_shade.t(s)))
            })?;
        }
        frame::border(&chart, st)?;
        notes.labels(root, &chart, st)?;
        let font = (!labels.title.is_empty())
            .then(|| frame::title_style(root, st, labels.title))
            .transpose()?;
        density_bar(&side, st, font, shade.max)?;
        let mut entries = vec![Entry::new(
            Swatch::Block(density_colour(0.6)),
            "samples (log density, bar at right)",
        )];
        if smax > 0 {
            entries.push(Entry::new(
                Swatch::Block(stuck_colour(0.6)),
                "stuck samples (x' = v0)",
            ));
        }
        entries.extend(notes.entries());
        // In the corner that hides the fewest samples and labels.
        let (cols, rows) = chart.plotting_area().get_pixel_range();
        let inked = (0..px.counts.len()).filter(|&k| px.counts[k] > 0).map(|k| {
            (
                cols.start + (k % px.w) as i32,
                rows.end - 1 - (k / px.w) as i32,
            )
        });
        let pixels = inked.chain(notes.box_pixels(&chart, st));
        frame::legend_least_covering(root, &chart, st, &entries, pixels)?;
        Ok(())
    })
}

/// The largest count.
fn shade_max(counts: &[u64]) -> u64 {
    counts.iter().copied().max().unwrap_or(0)
}

/// The log shading of counts: a bin of one sample sits at [`SHADE_FLOOR`]
/// (clearly visible), the densest at 1.
struct Shade {
    max: u64,
}

/// Where a lone sample sits on the colour ramps (0 lightest, 1 darkest).
const SHADE_FLOOR: f64 = 0.4;

impl Shade {
    fn of(counts: &[u64]) -> Self {
        Shade {
            max: shade_max(counts),
        }
    }

    /// `count` (>= 1) on the ramp: the floor plus log(count) / log(max) of
    /// the rest.
    fn t(&self, count: u64) -> f64 {
        shade_t(count as f64, self.max as f64)
    }
}

/// [`Shade::t`] for real counts (the colour bar's rows).
fn shade_t(count: f64, max: f64) -> f64 {
    if max <= 1.0 {
        return 1.0;
    }
    SHADE_FLOOR + (1.0 - SHADE_FLOOR) * (count.max(1.0).ln() / max.ln()).clamp(0.0, 1.0)
}

/// The colour bar of the density: samples per pixel from 1 to `max` on a
/// log axis, ticks at 1, 10, 100, ... (and `max`).
fn density_bar(
    side: &super::Area<'_>,
    st: &frame::Style,
    title_font: Option<plotters::style::TextStyle<'static>>,
    max: u64,
) -> Result<(), PlotError> {
    let top = (max.max(2) as f64).log10();
    let mut bar = frame::side_chart(side, st, title_font, (0.0, top))?;
    let (_, h) = frame::plot_pixels(&bar);
    let max_f = max.max(2) as f64;
    frame::raster_pixels(&bar, |_, row| {
        let c = 10f64.powf(top * (row as f64 + 0.5) / h as f64);
        Some(density_colour(shade_t(c, max_f)))
    })?;
    let fmt = |v: &f64| {
        let c = 10f64.powf(*v);
        if c < 1e5 {
            format!("{}", c.round())
        } else {
            format!("{c:.0e}")
        }
    };
    let decades = top.floor() as usize + 1;
    let mut mesh = bar.configure_mesh();
    mesh.y_label_formatter(&fmt)
        .disable_mesh()
        .disable_x_axis()
        .x_desc("samples/pixel")
        .label_style(st.tick())
        // The bar's caption in the ticks' size, not the axis names': level
        // with the x axis's name, it would read as a second one.
        .axis_desc_style(st.tick())
        .y_labels(decades.max(2))
        .set_all_tick_mark_size(st.px(6.0));
    mesh.draw()?;
    frame::border(&bar, st)?;
    Ok(())
}

/// Grey-blue to near black: `t` from [`Shade`], so a lone sample is
/// mid-grey and the densest bin is darkest.
pub(crate) fn density_colour(t: f64) -> Rgb {
    frame::lerp(Rgb(196, 202, 214), Rgb(0, 0, 24), t)
}

/// Bright to dark green on the same log scale, for stuck samples.
pub(crate) fn stuck_colour(t: f64) -> Rgb {
    frame::lerp(Rgb(40, 230, 40), Rgb(0, 110, 0), t)
}

/// The bin of `v` among `n` equal bins over `[lo, hi]` (the upper edge
/// belongs to the last bin); `None` outside.
fn bin(v: f64, lo: f64, hi: f64, n: usize) -> Option<usize> {
    if !(v >= lo && v <= hi) {
        return None;
    }
    let i = ((v - lo) / (hi - lo) * n as f64) as usize;
    Some(i.min(n - 1))
}

fn bin_points(
    points: &[BifPoint],
    param_range: (f64, f64),
    x_range: (f64, f64),
    w: usize,
    h: usize,
) -> Pixels {
    let mut px = Pixels {
        w,
        counts: vec![0; w * h],
        stuck: vec![0; w * h],
    };
    if w == 0 || h == 0 {
        return px;
    }
    for p in points {
        let (Some(i), Some(j)) = (
            bin(p.param, param_range.0, param_range.1, w),
            bin(p.x, x_range.0, x_range.1, h),
        ) else {
            continue;
        };
        px.counts[j * w + i] += 1;
        if p.stuck {
            px.stuck[j * w + i] += 1;
        }
    }
    px
}

/// For each of `pixels` pixels, the half-open range of the `bins` bins it
/// shows: a partition of the bins when there are more bins than pixels, the
/// one bin under it otherwise.
fn bin_spans(bins: usize, pixels: usize) -> Vec<(usize, usize)> {
    (0..pixels)
        .map(|p| {
            let a = p * bins / pixels;
            let b = ((p + 1) * bins / pixels).max(a + 1).min(bins);
            (a, b)
        })
        .collect()
}

fn resample(grid: &DensityGrid<'_>, w: usize, h: usize) -> Pixels {
    let cols = bin_spans(grid.nx, w);
    let rows = bin_spans(grid.ny, h);
    let sum = |cells: &[u32], (c0, c1): (usize, usize), (r0, r1): (usize, usize)| -> u64 {
        (r0..r1)
            .map(|j| {
                cells[j * grid.nx + c0..j * grid.nx + c1]
                    .iter()
                    .map(|&c| u64::from(c))
                    .sum::<u64>()
            })
            .sum()
    };
    let mut px = Pixels {
        w,
        counts: vec![0; w * h],
        stuck: vec![0; w * h],
    };
    for (row, &rs) in rows.iter().enumerate() {
        for (col, &cs) in cols.iter().enumerate() {
            px.counts[row * w + col] = sum(grid.counts, cs, rs);
            if let Some(stuck) = grid.stuck_counts {
                px.stuck[row * w + col] = sum(stuck, cs, rs);
            }
        }
    }
    px
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bin_spans_partition_when_downsampling() {
        let spans = bin_spans(10, 4);
        assert_eq!(spans, vec![(0, 2), (2, 5), (5, 7), (7, 10)]);
    }

    #[test]
    fn bin_spans_repeat_bins_when_upsampling() {
        let spans = bin_spans(2, 4);
        assert_eq!(spans, vec![(0, 1), (0, 1), (1, 2), (1, 2)]);
    }

    #[test]
    fn bin_keeps_the_upper_edge_and_drops_outside() {
        assert_eq!(bin(1.0, 0.0, 1.0, 4), Some(3));
        assert_eq!(bin(0.0, 0.0, 1.0, 4), Some(0));
        assert_eq!(bin(1.5, 0.0, 1.0, 4), None);
        assert_eq!(bin(f64::NAN, 0.0, 1.0, 4), None);
    }

    #[test]
    fn resample_sums_bins_into_pixels() {
        let counts = [1, 2, 3, 4, 5, 6, 7, 8];
        let grid = DensityGrid {
            counts: &counts,
            stuck_counts: None,
            nx: 4,
            ny: 2,
            param_range: (0.0, 1.0),
            x_range: (0.0, 1.0),
        };
        let px = resample(&grid, 2, 1);
        assert_eq!(px.counts, vec![1 + 2 + 5 + 6, 3 + 4 + 7 + 8]);
    }
}
