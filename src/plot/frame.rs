//! What every plot shares: text styles scaled by dpi, the 2D chart frame
//! (title, axes, ticks, axis names), axis ranges, raster fills of the plot
//! area, paths, marks and legends.

use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle};

use super::{Area, FONT, PlotError, PlotOptions, Rgb};

/// Sizes of text and lines for one image: base sizes are for 100 dpi.
pub(crate) struct Style {
    scale: f64,
}

impl Style {
    pub(crate) fn new(opts: &PlotOptions) -> Self {
        Style {
            scale: opts.scale(),
        }
    }

    /// A length of `base` pixels at 100 dpi, at this image's dpi (>= 1).
    pub(crate) fn px(&self, base: f64) -> u32 {
        (base * self.scale).round().max(1.0) as u32
    }

    /// Like [`Style::px`], as a coordinate (>= 1).
    pub(crate) fn ipx(&self, base: f64) -> i32 {
        self.px(base) as i32
    }

    /// An offset of `base` pixels at 100 dpi, either sign, at this image's
    /// dpi ([`Style::ipx`] clamps to 1, which turns a leftward offset into
    /// one pixel rightward).
    pub(crate) fn offset(&self, base: f64) -> i32 {
        (base * self.scale).round() as i32
    }

    fn font(&self, base: f64) -> TextStyle<'static> {
        let desc = FontDesc::new(FontFamily::Name(FONT), base * self.scale, FontStyle::Normal);
        TextStyle::from(desc).color(&BLACK)
    }

    /// Axis names.
    pub(crate) fn label(&self) -> TextStyle<'static> {
        self.font(21.0)
    }

    /// Tick labels.
    pub(crate) fn tick(&self) -> TextStyle<'static> {
        self.font(16.0)
    }

    /// Legend entries and mark labels.
    pub(crate) fn legend(&self) -> TextStyle<'static> {
        self.font(16.0)
    }
}

/// The title's font size at 100 dpi.
const TITLE_SIZE: f64 = 26.0;

/// A 2D chart over f64 axes.
pub(crate) type Chart2d<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Room around the plot area, at 100 dpi.
const MARGIN: f64 = 18.0;
const X_LABEL_AREA: f64 = 64.0;
const Y_LABEL_AREA: f64 = 92.0;

/// Builds the frame of a 2D plot on `area`: title (none when empty), room for
/// ticks and axis names on the left and bottom, the plot area over `x` by `y`.
pub(crate) fn chart<'a, 'b>(
    area: &'a Area<'b>,
    st: &Style,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Chart2d<'a, 'b>, PlotError> {
    let mut b = ChartBuilder::on(area);
    b.margin(st.px(MARGIN))
        .x_label_area_size(st.px(X_LABEL_AREA))
        .y_label_area_size(st.px(Y_LABEL_AREA));
    if !title.is_empty() {
        let (text, font) = fitted_title(area, st, title)?;
        b.caption(text, font);
    }
    let (x, y) = (tick_room(x), tick_room(y));
    Ok(b.build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}

/// The range `r` a billionth of its span wider each side: plotters puts a
/// tick at k * step only when it is inside the range, and 7 * 0.2 is a
/// rounding error above 1.4, so an axis over [0, 1.4] would have no 1.4.
fn tick_room(r: (f64, f64)) -> (f64, f64) {
    let d = (r.1 - r.0) * 1e-9;
    (r.0 - d, r.1 + d)
}

/// The title's text style on `area`: the title size, made smaller (down to
/// [`TITLE_MIN`] points at 100 dpi) until the title fits the area's width
/// inside its margins (see [`fitted_title`]).
pub(crate) fn title_style(
    area: &Area<'_>,
    st: &Style,
    title: &str,
) -> Result<TextStyle<'static>, PlotError> {
    Ok(fitted_title(area, st, title)?.1)
}

/// The smallest title size, points at 100 dpi.
const TITLE_MIN: f64 = 12.0;

/// The title as drawn on `area` and its style: at the title size, or
/// smaller until it fits the area's width inside its margins; a title too
/// long even at [`TITLE_MIN`] is cut at the end with "...", so no title is
/// ever cut at the image's edges.
pub(crate) fn fitted_title(
    area: &Area<'_>,
    st: &Style,
    title: &str,
) -> Result<(String, TextStyle<'static>), PlotError> {
    let room = i64::from(area.dim_in_pixel().0) - 2 * i64::from(st.px(MARGIN));
    let fits = |text: &str, font: &TextStyle<'_>| -> Result<bool, PlotError> {
        Ok(i64::from(area.estimate_text_size(text, font)?.0) <= room)
    };
    let mut size = TITLE_SIZE;
    loop {
        let font = st.font(size);
        if fits(title, &font)? {
            return Ok((title.to_string(), font));
        }
        if size <= TITLE_MIN {
            let chars: Vec<char> = title.chars().collect();
            for keep in (1..chars.len()).rev() {
                let cut: String = chars[..keep].iter().collect::<String>() + "...";
                if fits(&cut, &font)? {
                    return Ok((cut, font));
                }
            }
            return Ok(("...".to_string(), font));
        }
        size -= 1.0;
    }
}

/// The pixel ranges (columns, rows) of the plot area that [`chart`] builds
/// on `area` with `title`, found without drawing: the frame built with no
/// title (which draws nothing) lines up horizontally, and the title's band
/// is cut from its top as plotters' `DrawingArea::titled` cuts it.
pub(crate) fn plot_area(
    area: &Area<'_>,
    st: &Style,
    title: &str,
) -> Result<(std::ops::Range<i32>, std::ops::Range<i32>), PlotError> {
    let bare = chart(area, st, "", (0.0, 1.0), (0.0, 1.0))?;
    let (cols, mut rows) = bare.plotting_area().get_pixel_range();
    if !title.is_empty() {
        let (text, font) = fitted_title(area, st, title)?;
        let (_, th) = area.estimate_text_size(&text, &font)?;
        rows.start += 2 * (th / 2).min(5) as i32 + th as i32;
    }
    Ok((cols, rows))
}

/// Builds a frame whose plot area lines up vertically with one made by
/// [`chart`] with a title in `title_font` ([`title_style`] of the main
/// area; `None` for no title) on an area of the same height: used for
/// colour bars beside a map. Tick labels go on the right.
pub(crate) fn side_chart<'a, 'b>(
    area: &'a Area<'b>,
    st: &Style,
    title_font: Option<TextStyle<'static>>,
    y: (f64, f64),
) -> Result<Chart2d<'a, 'b>, PlotError> {
    let mut b = ChartBuilder::on(area);
    b.margin(st.px(MARGIN))
        .margin_left(0)
        .x_label_area_size(st.px(X_LABEL_AREA))
        .set_label_area_size(LabelAreaPosition::Right, st.px(Y_LABEL_AREA));
    if let Some(font) = title_font {
        // Same height as the main title, so both plot areas start level.
        b.caption(" ", font);
    }
    Ok(b.build_cartesian_2d(0.0..1.0, y.0..y.1)?)
}

/// Draws axes, ticks, tick labels and axis names; with `grid`, light grid
/// lines across the plot area (draw them before the data).
pub(crate) fn axes(
    chart: &mut Chart2d<'_, '_>,
    st: &Style,
    x_name: &str,
    y_name: &str,
    grid: bool,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (xspan, yspan) = (xr.end - xr.start, yr.end - yr.start);
    let x_fmt = move |v: &f64| tick_label(*v, xspan);
    let y_fmt = move |v: &f64| tick_label(*v, yspan);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(x_name)
        .y_desc(y_name)
        .label_style(st.tick())
        .axis_desc_style(st.label())
        .x_labels(10)
        .y_labels(8)
        .bold_line_style(RGBColor(222, 222, 222).stroke_width(st.px(1.0)))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(st.px(1.0)))
        .axis_style(BLACK.stroke_width(st.px(1.0)))
        .set_all_tick_mark_size(st.px(6.0));
    if !grid {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    Ok(())
}

/// A black box around the plot area.
pub(crate) fn border(chart: &Chart2d<'_, '_>, st: &Style) -> Result<(), PlotError> {
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        BLACK.stroke_width(st.px(1.0)),
    ))?;
    Ok(())
}

/// Checks a user-given axis range.
pub(crate) fn check_range(what: &'static str, r: (f64, f64)) -> Result<(f64, f64), PlotError> {
    if r.0.is_finite() && r.1.is_finite() && r.0 < r.1 {
        Ok(r)
    } else {
        Err(PlotError::BadRange {
            what,
            lo: r.0,
            hi: r.1,
        })
    }
}

/// The range of the finite `values`, widened by `pad` of its span on each
/// side (a single value gets a span of its own size, or 1 near zero).
pub(crate) fn data_range(
    what: &'static str,
    values: impl IntoIterator<Item = f64>,
    pad: f64,
) -> Result<(f64, f64), PlotError> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return Err(PlotError::NoData { what });
    }
    if lo == hi {
        let half = (lo.abs() * 0.1).max(0.5);
        return Ok((lo - half, hi + half));
    }
    let d = (hi - lo) * pad;
    Ok((lo - d, hi + d))
}

/// The axis range of grid samples `values` (finite, strictly increasing):
/// from half a spacing before the first to half a spacing after the last, so
/// each sample owns the pixels nearest to it.
pub(crate) fn cell_range(what: &'static str, values: &[f64]) -> Result<(f64, f64), PlotError> {
    check_increasing(what, values)?;
    match values {
        [] => Err(PlotError::NoData { what }),
        [v] => data_range(what, [*v], 0.0),
        [first, second, ..] => {
            let n = values.len();
            let last = values[n - 1];
            let before = values[n - 2];
            Ok((first - 0.5 * (second - first), last + 0.5 * (last - before)))
        }
    }
}

fn check_increasing(what: &'static str, values: &[f64]) -> Result<(), PlotError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() || (i > 0 && *v <= values[i - 1]) {
            return Err(PlotError::NotIncreasing { what, index: i });
        }
    }
    Ok(())
}

/// The index of the sample in the increasing `values` nearest to `v`.
pub(crate) fn nearest(values: &[f64], v: f64) -> usize {
    let i = values.partition_point(|s| *s < v);
    if i == 0 {
        0
    } else if i == values.len() {
        values.len() - 1
    } else if v - values[i - 1] <= values[i] - v {
        i - 1
    } else {
        i
    }
}

/// Checks that a grid of `nx` by `ny` cells has `got` values and returns the
/// cell count.
pub(crate) fn check_grid(
    what: &'static str,
    nx: usize,
    ny: usize,
    got: usize,
) -> Result<usize, PlotError> {
    if nx == 0 || ny == 0 {
        return Err(PlotError::EmptyGrid { what, nx, ny });
    }
    let expected = nx
        .checked_mul(ny)
        .ok_or(PlotError::EmptyGrid { what, nx, ny })?;
    if got != expected {
        return Err(PlotError::LengthMismatch {
            what,
            expected,
            got,
        });
    }
    Ok(expected)
}

/// Size of the plot area in pixels.
pub(crate) fn plot_pixels(chart: &Chart2d<'_, '_>) -> (usize, usize) {
    let (w, h) = chart.plotting_area().dim_in_pixel();
    (w as usize, h as usize)
}

/// Colours the plot area pixel by pixel: `colour(col, row)` with row 0 at
/// the bottom; `None` leaves the pixel as it is.
pub(crate) fn raster_pixels(
    chart: &Chart2d<'_, '_>,
    mut colour: impl FnMut(usize, usize) -> Option<Rgb>,
) -> Result<(), PlotError> {
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = plot_pixels(chart);
    for row in 0..h {
        let y = (h - 1 - row) as i32;
        for col in 0..w {
            if let Some(c) = colour(col, row) {
                area.draw_pixel((col as i32, y), &c.to_plotters())?;
            }
        }
    }
    Ok(())
}

/// The data coordinates of the pixel centres of the plot area: one x per
/// column, one y per row (row 0 at the bottom).
pub(crate) fn pixel_centres(chart: &Chart2d<'_, '_>) -> (Vec<f64>, Vec<f64>) {
    let (w, h) = plot_pixels(chart);
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let along = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (i as f64 + 0.5) / n as f64 * (hi - lo))
            .collect()
    };
    (along(w, xr.start, xr.end), along(h, yr.start, yr.end))
}

/// Draws a polyline, broken at non-finite points and at points outside the
/// chart's ranges (plotters does not clip paths to the plot area).
pub(crate) fn path(
    chart: &mut Chart2d<'_, '_>,
    points: &[(f64, f64)],
    colour: Rgb,
    width: u32,
    dashed: Option<(u32, u32)>,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let inside = |p: &(f64, f64)| {
        p.0.is_finite()
            && p.1.is_finite()
            && p.0 >= xr.start
            && p.0 <= xr.end
            && p.1 >= yr.start
            && p.1 <= yr.end
    };
    let style = colour.to_plotters().stroke_width(width);
    for run in points.split(|p| !inside(p)) {
        if run.len() < 2 {
            if let [p] = run {
                chart.draw_series(std::iter::once(Circle::new(
                    *p,
                    width.div_ceil(2),
                    style.filled(),
                )))?;
            }
            continue;
        }
        match dashed {
            Some((dash, gap)) => {
                let run = pixel_steps(chart, run, width);
                chart.draw_series(DashedLineSeries::new(run, dash, gap, style))?;
            }
            None => solid_line(chart, run, colour, width)?,
        }
    }
    Ok(())
}

/// Draws `run` as a solid line `width` pixels wide: one-pixel lines side
/// by side over a round brush, each rasterised pixel by pixel
/// ([`segment_pixels`]). plotters fills a wide line segment by segment as
/// a thin polygon, which leaves a dotted trail where a dense trajectory
/// runs steep or fast, and its one-pixel lines lose pixels where they
/// climb; these have no gaps.
fn solid_line(
    chart: &Chart2d<'_, '_>,
    run: &[(f64, f64)],
    colour: Rgb,
    width: u32,
) -> Result<(), PlotError> {
    let mut px: Vec<(i32, i32)> = Vec::with_capacity(run.len());
    for p in run {
        let q = chart.backend_coord(p);
        if px.last() != Some(&q) {
            px.push(q);
        }
    }
    let screen = chart.plotting_area().strip_coord_spec().use_screen_coord();
    let w = width.max(1) as i32;
    let (lo, hi) = (-(w - 1) / 2, w / 2);
    let r2 = f64::from(w * w) / 4.0 + 0.5;
    let rgb = colour.to_plotters();
    for dx in lo..=hi {
        for dy in lo..=hi {
            // Off the round brush: the square's corners.
            let (cx, cy) = (
                f64::from(dx) - 0.5 * f64::from(lo + hi),
                f64::from(dy) - 0.5 * f64::from(lo + hi),
            );
            if w > 2 && cx * cx + cy * cy > r2 {
                continue;
            }
            if let [only] = px[..] {
                screen.draw_pixel((only.0 + dx, only.1 + dy), &rgb)?;
            }
            for seg in px.windows(2) {
                for (x, y) in segment_pixels(seg[0], seg[1]) {
                    screen.draw_pixel((x + dx, y + dy), &rgb)?;
                }
            }
        }
    }
    Ok(())
}

/// Every pixel of the segment from `a` to `b`, both ends included: one per
/// step along its longer side (a DDA). plotters' one-pixel lines (Wu's
/// algorithm) drop the last pixels of a segment that climbs on screen, so
/// a dense curve drawn through them breaks into dots where it runs
/// upwards; these have no gaps.
fn segment_pixels(a: (i32, i32), b: (i32, i32)) -> impl Iterator<Item = (i32, i32)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let n = dx.abs().max(dy.abs()).max(1);
    (0..=n).map(move |i| {
        let t = f64::from(i) / f64::from(n);
        (
            a.0 + (f64::from(dx) * t).round() as i32,
            a.1 + (f64::from(dy) * t).round() as i32,
        )
    })
}

/// The points of `run` a line of `width` pixels is drawn through: each at
/// least `width` pixels (2 at the least) from the one kept before it, the
/// last always kept: dashes over sub-pixel segments would not show.
fn pixel_steps(chart: &Chart2d<'_, '_>, run: &[(f64, f64)], width: u32) -> Vec<(f64, f64)> {
    let min = f64::from(width.max(2));
    let mut kept: Vec<(f64, f64)> = Vec::with_capacity(run.len());
    let mut last_px: Option<(i32, i32)> = None;
    for (i, p) in run.iter().enumerate() {
        let px = chart.backend_coord(p);
        let far = last_px.is_none_or(|q| f64::from(px.0 - q.0).hypot(f64::from(px.1 - q.1)) >= min);
        if far || i + 1 == run.len() {
            kept.push(*p);
            last_px = Some(px);
        }
    }
    kept
}

/// Draws labelled marks: a filled dot with a black rim, its label beside it.
pub(crate) fn marks(
    chart: &mut Chart2d<'_, '_>,
    st: &Style,
    marks: &[super::Mark],
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let r = st.px(5.0);
    for m in marks {
        // NaN compares false, so this also skips non-finite marks.
        let within = |v: f64, r: &std::ops::Range<f64>| v >= r.start && v <= r.end;
        if !(within(m.x, &xr) && within(m.y, &yr)) {
            continue;
        }
        let c = m.colour.to_plotters();
        chart.draw_series([
            Circle::new((m.x, m.y), r, c.filled()),
            Circle::new((m.x, m.y), r, BLACK.stroke_width(st.px(1.0))),
        ])?;
        if let Some(label) = &m.label {
            let at = chart.backend_coord(&(m.x, m.y));
            let screen = chart.plotting_area().strip_coord_spec().use_screen_coord();
            let font = st.legend();
            let (tw, _) = screen.estimate_text_size(label, &font)?;
            let right_edge = chart.plotting_area().get_pixel_range().0.end;
            let gap = st.ipx(7.0);
            let (x, hpos) = if at.0 + gap + tw as i32 > right_edge {
                (at.0 - gap, HPos::Right)
            } else {
                (at.0 + gap, HPos::Left)
            };
            screen.draw(&Text::new(
                label.clone(),
                (x, at.1 - st.ipx(4.0)),
                font.pos(Pos::new(hpos, VPos::Bottom)),
            ))?;
        }
    }
    Ok(())
}

/// What a legend entry shows before its label.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A line of the given width (pixels at 100 dpi), dashed or solid.
    Line {
        colour: Rgb,
        width: f64,
        dashed: bool,
    },
    /// A filled box with a thin grey rim (for map colours).
    Block(Rgb),
    /// A dot (for marks).
    Dot(Rgb),
    /// A small filled square (for square point markers).
    Square(Rgb),
    /// A ring (for ring point markers).
    Ring(Rgb),
}

impl Swatch {
    /// A solid line of `width` pixels at 100 dpi.
    pub(crate) fn solid(colour: Rgb, width: f64) -> Self {
        Swatch::Line {
            colour,
            width,
            dashed: false,
        }
    }
}

/// One row of a legend.
#[derive(Debug, Clone)]
pub(crate) struct Entry {
    pub swatch: Swatch,
    pub label: String,
}

impl Entry {
    pub(crate) fn new(swatch: Swatch, label: impl Into<String>) -> Self {
        Entry {
            swatch,
            label: label.into(),
        }
    }
}

const SWATCH_W: f64 = 34.0;
const ROW_GAP: f64 = 6.0;
const PAD: f64 = 8.0;

/// The entries that fit in 80% of the image height, the last row saying how
/// many were left out (a regime map can have hundreds of periods).
fn shown(area: &Area<'_>, st: &Style, entries: &[Entry]) -> Vec<Entry> {
    let row = f64::from(st.px(16.0 / 1.24 + ROW_GAP).max(st.px(14.0 + ROW_GAP)));
    let fit = ((0.8 * f64::from(area.dim_in_pixel().1)) / row)
        .floor()
        .max(2.0) as usize;
    if entries.len() <= fit {
        return entries.to_vec();
    }
    let mut out = entries[..fit - 1].to_vec();
    out.push(Entry::new(
        Swatch::Block(Rgb::WHITE),
        format!("... and {} more", entries.len() - (fit - 1)),
    ));
    out
}

/// Width and height in pixels of the legend for `entries`.
pub(crate) fn legend_size(
    area: &Area<'_>,
    st: &Style,
    entries: &[Entry],
) -> Result<(i32, i32), PlotError> {
    if entries.is_empty() {
        return Ok((0, 0));
    }
    let entries = &shown(area, st, entries)[..];
    let font = st.legend();
    let mut w = 0u32;
    let mut h = 0i32;
    for e in entries {
        let (tw, th) = area.estimate_text_size(&e.label, &font)?;
        w = w.max(tw);
        h += (th as i32).max(st.ipx(14.0)) + st.ipx(ROW_GAP);
    }
    let width = w as i32 + st.ipx(SWATCH_W + 3.0 * PAD);
    Ok((width, h - st.ipx(ROW_GAP) + 2 * st.ipx(PAD)))
}

/// Draws the legend for `entries` with its top-left corner at `at` (pixels
/// of `area`), on a white box with a grey rim.
pub(crate) fn legend(
    area: &Area<'_>,
    st: &Style,
    entries: &[Entry],
    at: (i32, i32),
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = legend_size(area, st, entries)?;
    let entries = &shown(area, st, entries)[..];
    let (x0, y0) = at;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.mix(0.9).filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        RGBColor(120, 120, 120).stroke_width(st.px(1.0)),
    ))?;
    let font = st.legend();
    let mut y = y0 + st.ipx(PAD);
    let sw = st.ipx(SWATCH_W);
    let sx = x0 + st.ipx(PAD);
    for e in entries {
        let (_, th) = area.estimate_text_size(&e.label, &font)?;
        let row = (th as i32).max(st.ipx(14.0));
        let cy = y + row / 2;
        match e.swatch {
            Swatch::Line {
                colour,
                width,
                dashed,
            } => {
                let style = colour.to_plotters().stroke_width(st.px(width));
                let pts = [(sx, cy), (sx + sw, cy)];
                if dashed {
                    let (d, g) = dash_pattern(st);
                    area.draw(&DashedPathElement::new(pts, d as i32, g as i32, style))?;
                } else {
                    area.draw(&PathElement::new(pts, style))?;
                }
            }
            Swatch::Block(colour) => {
                let half = row / 2 - 1;
                let rect = [(sx + sw / 4, cy - half), (sx + 3 * sw / 4, cy + half)];
                area.draw(&Rectangle::new(rect, colour.to_plotters().filled()))?;
                area.draw(&Rectangle::new(rect, RGBColor(120, 120, 120)))?;
            }
            Swatch::Dot(colour) => {
                area.draw(&Circle::new(
                    (sx + sw / 2, cy),
                    st.px(5.0),
                    colour.to_plotters().filled(),
                ))?;
            }
            Swatch::Square(colour) => {
                let half = st.ipx(4.0);
                let c = (sx + sw / 2, cy);
                area.draw(&Rectangle::new(
                    [(c.0 - half, c.1 - half), (c.0 + half, c.1 + half)],
                    colour.to_plotters().filled(),
                ))?;
            }
            Swatch::Ring(colour) => {
                area.draw(&Circle::new(
                    (sx + sw / 2, cy),
                    st.px(5.0),
                    colour.to_plotters().stroke_width(st.px(2.0)),
                ))?;
            }
        }
        area.draw(&Text::new(
            e.label.clone(),
            (sx + sw + st.ipx(PAD), cy),
            font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += row + st.ipx(ROW_GAP);
    }
    Ok(())
}

/// Draws the legend inside the corner of the chart's plot area that covers
/// the fewest of `pixels` (pixels of `root`).
pub(crate) fn legend_least_covering(
    root: &Area<'_>,
    chart: &Chart2d<'_, '_>,
    st: &Style,
    entries: &[Entry],
    pixels: impl Iterator<Item = (i32, i32)>,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (corner, _) = least_covered_corner(root, st, entries, (xr, yr), pixels)?;
    legend(root, st, entries, corner)
}

/// The top-left pixel of the legend for `entries` in the corner of the
/// plot area `(cols, rows)` that covers the fewest of `pixels` (upper
/// right on ties, then upper left, lower right, lower left), and how many
/// it covers.
pub(crate) fn least_covered_corner(
    root: &Area<'_>,
    st: &Style,
    entries: &[Entry],
    (xr, yr): (std::ops::Range<i32>, std::ops::Range<i32>),
    pixels: impl Iterator<Item = (i32, i32)>,
) -> Result<((i32, i32), usize), PlotError> {
    let (w, h) = legend_size(root, st, entries)?;
    let inset = st.ipx(10.0);
    let corners = [
        (xr.end - w - inset, yr.start + inset),
        (xr.start + inset, yr.start + inset),
        (xr.end - w - inset, yr.end - h - inset),
        (xr.start + inset, yr.end - h - inset),
    ];
    let mut hits = [0usize; 4];
    let pad = st.ipx(4.0);
    for (px, py) in pixels {
        for (n, (cx, cy)) in hits.iter_mut().zip(corners) {
            if px >= cx - pad && px <= cx + w + pad && py >= cy - pad && py <= cy + h + pad {
                *n += 1;
            }
        }
    }
    let best = (0..4).min_by_key(|&i| hits[i]).unwrap_or(0);
    Ok((corners[best], hits[best]))
}

/// The top-left pixel of a corner of the plot area that [`chart`] would
/// build on `root` with `title` over ranges `x` by `y` where the legend for
/// `entries` covers none of `points` (nor the lines between them), if there
/// is one: when there is not, the plot puts its legend beside the plot area.
pub(crate) fn legend_fits_inside(
    root: &Area<'_>,
    st: &Style,
    title: &str,
    (x, y): ((f64, f64), (f64, f64)),
    entries: &[Entry],
    points: &[&[(f64, f64)]],
) -> Result<Option<(i32, i32)>, PlotError> {
    if entries.is_empty() {
        return Ok(Some((0, 0)));
    }
    let (cols, rows) = plot_area(root, st, title)?;
    let to_px = |p: (f64, f64)| -> (i32, i32) {
        let fx = (p.0 - x.0) / (x.1 - x.0);
        let fy = (p.1 - y.0) / (y.1 - y.0);
        (
            cols.start + (fx * f64::from(cols.end - cols.start - 1)).round() as i32,
            rows.end - 1 - (fy * f64::from(rows.end - rows.start - 1)).round() as i32,
        )
    };
    // Each line as pixels, segments filled in at about 2-pixel steps, so
    // a long straight segment under a corner counts.
    let mut pixels = Vec::new();
    for line in points {
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        for pair in line.windows(2) {
            match (finite(&pair[0]), finite(&pair[1])) {
                (true, true) => {
                    let (a, b) = (to_px(pair[0]), to_px(pair[1]));
                    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / 2).max(1);
                    for k in 0..=n {
                        pixels.push((a.0 + (b.0 - a.0) * k / n, a.1 + (b.1 - a.1) * k / n));
                    }
                }
                (true, false) => pixels.push(to_px(pair[0])),
                _ => {}
            }
        }
        if let Some(p) = line.last().filter(|p| finite(p)) {
            pixels.push(to_px(*p));
        }
    }
    let (corner, hits) = least_covered_corner(root, st, entries, (cols, rows), pixels.into_iter())?;
    Ok((hits == 0).then_some(corner))
}

/// Tick label text for `v` on an axis spanning `span`: enough decimals to
/// tell ticks about a tenth of the span apart, and never "-0".
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span.abs() / 10.0).max(f64::MIN_POSITIVE);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    // Ticks computed as start + k * step miss zero by rounding noise.
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if decimals > 6 || v.abs() >= 1e6 {
        return format!("{v:.3e}");
    }
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Dash length and gap in pixels for dashed lines (saddle branches, v0).
pub(crate) fn dash_pattern(st: &Style) -> (u32, u32) {
    (st.px(12.0), st.px(8.0))
}

/// Linear interpolation between two colours, `t` in [0, 1].
pub(crate) fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let t = t.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
    Rgb(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// The viridis colour map (perceptually uniform, readable in grey), `t` in
/// [0, 1], from nine control points.
pub(crate) fn viridis(t: f64) -> Rgb {
    const STOPS: [Rgb; 9] = Rgb::table([
        0x440154, 0x472c7a, 0x3b518b, 0x2c718e, 0x21908d, 0x27ad81, 0x5cc863, 0xaadc32, 0xfde725,
    ]);
    ramp(&STOPS, t, 0.0)
}

/// A diverging colour map (ColorBrewer RdBu, reversed), `t` in [0, 1]:
/// dark blue at 0, near white at 0.5, dark red at 1; for signed values
/// mapped so that 0.5 is zero.
pub(crate) fn diverging(t: f64) -> Rgb {
    const STOPS: [Rgb; 11] = Rgb::table([
        0x053061, 0x2166ac, 0x4393c3, 0x92c5de, 0xd1e5f0, 0xf7f7f7, 0xfddbc7, 0xf4a582, 0xd6604d,
        0xb2182b, 0x67001f,
    ]);
    ramp(&STOPS, t, 0.5)
}

/// The colour at `t` in [0, 1] (clamped; `nan` where not finite) on the
/// piecewise-linear ramp through `stops`, evenly spaced.
fn ramp(stops: &[Rgb], t: f64, nan: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        nan
    };
    let s = t * (stops.len() - 1) as f64;
    let i = (s.floor() as usize).min(stops.len() - 2);
    lerp(stops[i], stops[i + 1], s - i as f64)
}

/// The part of `root` left of a legend panel for `entries` (the maps and
/// the atlas plots put their legends beside the plot).
pub(crate) fn with_side_legend<'b>(
    root: &Area<'b>,
    st: &Style,
    entries: &[Entry],
) -> Result<Area<'b>, PlotError> {
    let (lw, lh) = legend_size(root, st, entries)?;
    let (w, h) = root.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    if legend_below(root, st, entries)? {
        return Ok(root.split_vertically(h - lh - st.ipx(12.0)).0);
    }
    let main_w = (w - lw - st.ipx(24.0)).max(w / 2);
    Ok(root.split_horizontally(main_w).0)
}

/// Whether the legend for `entries` goes under the plot rather than beside
/// it: when beside it the plot would keep under 60% of the width and the
/// legend is short (at most a quarter of the height).
fn legend_below(root: &Area<'_>, st: &Style, entries: &[Entry]) -> Result<bool, PlotError> {
    let (lw, lh) = legend_size(root, st, entries)?;
    let (w, h) = root.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    Ok(lw + st.ipx(24.0) > w * 2 / 5 && lh <= h / 4 && lw <= w - 2 * st.ipx(MARGIN))
}

/// Draws the legend right of the chart's plot area, level with its top, or
/// under the plot, level with its left, where [`with_side_legend`] left
/// room there.
pub(crate) fn side_legend(
    root: &Area<'_>,
    chart: &Chart2d<'_, '_>,
    st: &Style,
    entries: &[Entry],
) -> Result<(), PlotError> {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    if legend_below(root, st, entries)? {
        let (_, lh) = legend_size(root, st, entries)?;
        let h = root.dim_in_pixel().1 as i32;
        return legend(root, st, entries, (xr.start, h - lh - st.ipx(6.0)));
    }
    legend(root, st, entries, (xr.end + st.ipx(18.0), yr.start))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_area_is_the_plot_area_of_the_chart_with_that_title() {
        super::super::ensure_font().expect("font");
        let opts = PlotOptions {
            width: 640,
            height: 480,
            dpi: 150.0,
        };
        let mut buf = vec![255u8; 640 * 480 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (640, 480)).into_drawing_area();
        let st = Style::new(&opts);
        for title in ["", "A title, with its own band"] {
            let predicted = plot_area(&root, &st, title).expect("layout");
            let built = chart(&root, &st, title, (0.0, 1.0), (-3.0, 3.0)).expect("chart");
            assert_eq!(
                predicted,
                built.plotting_area().get_pixel_range(),
                "{title:?}"
            );
        }
    }

    #[test]
    fn nearest_picks_the_closest_sample() {
        let v = [0.0, 1.0, 3.0];
        assert_eq!(nearest(&v, -5.0), 0);
        assert_eq!(nearest(&v, 0.4), 0);
        assert_eq!(nearest(&v, 0.6), 1);
        assert_eq!(nearest(&v, 2.1), 2);
        assert_eq!(nearest(&v, 9.0), 2);
    }

    #[test]
    fn cell_range_pads_half_a_spacing() {
        assert_eq!(cell_range("v", &[0.0, 1.0, 2.0]).ok(), Some((-0.5, 2.5)));
        assert_eq!(cell_range("v", &[0.0, 1.0]).ok(), Some((-0.5, 1.5)));
        assert!(cell_range("v", &[0.0, 0.0]).is_err());
        assert!(cell_range("v", &[]).is_err());
    }

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick_label(-0.0, 1.0), "0.0");
        assert_eq!(tick_label(-1e-17, 1.0), "0.0");
        assert_eq!(tick_label(0.25, 1.0), "0.2");
        assert_eq!(tick_label(0.35, 0.2), "0.35");
        assert_eq!(tick_label(15.0, 100.0), "15");
        assert_eq!(tick_label(-0.5, 2.0), "-0.5");
    }

    #[test]
    fn viridis_runs_dark_to_light() {
        let luma = |c: Rgb| 0.3 * f64::from(c.0) + 0.59 * f64::from(c.1) + 0.11 * f64::from(c.2);
        assert!(luma(viridis(0.0)) < luma(viridis(0.5)));
        assert!(luma(viridis(0.5)) < luma(viridis(1.0)));
    }
}
