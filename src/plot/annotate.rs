//! Located points on a bifurcation diagram: each a vertical line in its
//! kind's colour across the plot area, with a short label beside the line
//! in a band kept free at the top of the plot area, the labels staggered in
//! rows so that none overlaps another, and one legend entry per kind.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::frame::{self, Chart2d, Entry, Style, Swatch};
use super::{Area, PALETTE, PlotError, Rgb};

/// A located point to mark on a bifurcation diagram: a parameter value, the
/// kind it belongs to (lines of one kind share a colour and a legend
/// entry) and the label drawn beside its line.
#[derive(Debug, Clone, PartialEq)]
pub struct BifMarker {
    /// The parameter value.
    pub value: f64,
    /// The kind's legend text, e.g. "PD: period_doubling"; markers with the
    /// same text share a colour.
    pub kind: String,
    /// The short label beside the line, e.g. "PD 0.34226".
    pub label: String,
}

/// The colours of the kinds, in order of first appearance: the categorical
/// palette without its green (stuck samples) and grey (sample density).
/// More kinds than colours repeat them.
const KIND_COLOURS: [Rgb; 8] = [
    PALETTE[0], PALETTE[1], PALETTE[2], PALETTE[3], PALETTE[4], PALETTE[5], PALETTE[6], PALETTE[7],
];

/// Width of a marker line, pixels at 100 dpi.
const LINE_W: f64 = 1.5;
/// Room between a line and its label, inside a label's box, between rows
/// and around the band, pixels at 100 dpi.
const GAP: f64 = 4.0;
const BOX_PAD: f64 = 2.0;
const ROW_GAP: f64 = 3.0;
const INSET: f64 = 6.0;
/// How far above the top of its layout box plotters' `ab_glyph` text draws
/// a capital, as a share of the font size: it places the glyphs' top at
/// half the size below the box's top less the cap height, and DejaVu Sans'
/// cap height is 0.729 of its em of 1.164 sizes (0.626 of the size).
const GLYPH_RISE: f64 = 0.626 - 0.5;
/// The label band takes at most this share of the plot area's height; past
/// it, labels share the rows that end first.
const MAX_BAND: f64 = 0.45;

/// One marker, placed.
struct Placed<'a> {
    marker: &'a BifMarker,
    colour: Rgb,
    /// The label box's pixel columns.
    span: (i32, i32),
    row: usize,
}

/// The markers of one diagram laid out: which are drawn, their colours,
/// their label boxes and the height of the band they need.
pub(crate) struct Annotations<'a> {
    placed: Vec<Placed<'a>>,
    kinds: Vec<(&'a str, Rgb)>,
    /// The height of a label row's box, pixels.
    row_h: i32,
    /// Pixels at the top of the plot area kept free for labels.
    band: i32,
    /// Pixel rows of the plot area.
    plot_h: i32,
}

impl<'a> Annotations<'a> {
    /// Lays out `markers` (those with a finite value in `param_range`) for
    /// a diagram on `root` framed as [`frame::chart`] frames it with `title`.
    pub(crate) fn layout(
        root: &Area<'_>,
        st: &Style,
        title: &str,
        param_range: (f64, f64),
        markers: &'a [BifMarker],
    ) -> Result<Self, PlotError> {
        let mut kinds: Vec<(&'a str, Rgb)> = Vec::new();
        let (cols, rows) = frame::plot_area(root, st, title)?;
        let plot_h = rows.end - rows.start;
        if markers.is_empty() {
            return Ok(Annotations {
                placed: Vec::new(),
                kinds,
                row_h: 0,
                band: 0,
                plot_h,
            });
        }
        // Columns as the diagram's frame maps them: the frame without a
        // title lines up with it horizontally.
        let bare = frame::chart(root, st, "", param_range, (0.0, 1.0))?;
        let font = st.legend();
        let (gap, pad) = (st.ipx(GAP), st.ipx(BOX_PAD));
        let mut placed = Vec::new();
        let mut anchors = Vec::new();
        let mut text_h = 0;
        for m in markers {
            if !(m.value >= param_range.0 && m.value <= param_range.1) {
                continue;
            }
            let colour = match kinds.iter().find(|(k, _)| *k == m.kind) {
                Some((_, c)) => *c,
                None => {
                    let c = KIND_COLOURS[kinds.len() % KIND_COLOURS.len()];
                    kinds.push((m.kind.as_str(), c));
                    c
                }
            };
            let (tw, th) = root.estimate_text_size(&m.label, &font)?;
            text_h = text_h.max(th as i32);
            let x = bare.backend_coord(&(m.value, 0.0)).0;
            let w = tw as i32 + 2 * pad;
            // Right of the line, or against the plot's right edge where it
            // ends first: labels near the edge then stack in the order of
            // their values (flipped left of their lines, they would sort by
            // their shifted left edges and mix with the labels before them).
            let left = if x + gap + w <= cols.end {
                x + gap
            } else {
                (cols.end - w).max(cols.start)
            };
            placed.push(Placed {
                marker: m,
                colour,
                span: (left, left + w),
                row: 0,
            });
            anchors.push(x);
        }
        let row_h = text_h + 2 * pad;
        let step = row_h + st.ipx(ROW_GAP);
        let inset = st.ipx(INSET);
        let max_rows = ((MAX_BAND * f64::from(plot_h) - f64::from(2 * inset - st.ipx(ROW_GAP)))
            / f64::from(step))
        .floor()
        .max(1.0) as usize;
        let spans: Vec<(i32, i32)> = placed.iter().map(|p| p.span).collect();
        let rows_of = stagger(&spans, &anchors, gap, max_rows);
        for (p, r) in placed.iter_mut().zip(&rows_of) {
            p.row = *r;
        }
        let n_rows = rows_of.iter().max().map_or(0, |r| r + 1) as i32;
        let band = if n_rows == 0 {
            0
        } else {
            2 * inset + n_rows * step - st.ipx(ROW_GAP)
        };
        Ok(Annotations {
            placed,
            kinds,
            row_h,
            band,
            plot_h,
        })
    }

    /// The vertical range `r` widened at the top so that the label band
    /// lies above the data.
    pub(crate) fn y_range(&self, r: (f64, f64)) -> (f64, f64) {
        if self.band <= 0 || self.band >= self.plot_h {
            return r;
        }
        let share = f64::from(self.band) / f64::from(self.plot_h - self.band);
        (r.0, r.1 + (r.1 - r.0) * share)
    }

    /// Draws the marker lines across the plot area.
    pub(crate) fn lines(&self, chart: &mut Chart2d<'_, '_>, st: &Style) -> Result<(), PlotError> {
        let yr = chart.y_range();
        for p in &self.placed {
            let v = p.marker.value;
            frame::path(
                chart,
                &[(v, yr.start), (v, yr.end)],
                p.colour,
                st.px(LINE_W),
                None,
            )?;
        }
        Ok(())
    }

    /// The top pixel row of a row's label box in the plot area of `chart`.
    fn row_top(&self, chart: &Chart2d<'_, '_>, st: &Style, row: usize) -> i32 {
        let top = chart.plotting_area().get_pixel_range().1.start;
        top + st.ipx(INSET) + row as i32 * (self.row_h + st.ipx(ROW_GAP))
    }

    /// Draws the labels, each on a white box rimmed in its kind's colour.
    pub(crate) fn labels(
        &self,
        root: &Area<'_>,
        chart: &Chart2d<'_, '_>,
        st: &Style,
    ) -> Result<(), PlotError> {
        let font = st.legend();
        // Capitals drawn from the box's top padding down.
        let rise = (GLYPH_RISE * font.font.get_size()).round() as i32;
        for p in &self.placed {
            let y0 = self.row_top(chart, st, p.row);
            let corners = [(p.span.0, y0), (p.span.1, y0 + self.row_h)];
            root.draw(&Rectangle::new(corners, WHITE.mix(0.9).filled()))?;
            root.draw(&Rectangle::new(
                corners,
                p.colour.to_plotters().stroke_width(st.px(1.0)),
            ))?;
            root.draw(&Text::new(
                p.marker.label.clone(),
                (p.span.0 + st.ipx(BOX_PAD), y0 + st.ipx(BOX_PAD) + rise),
                font.clone().pos(Pos::new(HPos::Left, VPos::Top)),
            ))?;
        }
        Ok(())
    }

    /// One legend entry per kind drawn, in order of first appearance.
    pub(crate) fn entries(&self) -> Vec<Entry> {
        self.kinds
            .iter()
            .map(|(k, c)| Entry::new(Swatch::solid(*c, LINE_W), *k))
            .collect()
    }

    /// Pixels of the label boxes (on a 3-pixel lattice), for a legend that
    /// keeps clear of them.
    pub(crate) fn box_pixels(
        &self,
        chart: &Chart2d<'_, '_>,
        st: &Style,
    ) -> impl Iterator<Item = (i32, i32)> {
        let boxes: Vec<(i32, i32, i32)> = self
            .placed
            .iter()
            .map(|p| (p.span.0, p.span.1, self.row_top(chart, st, p.row)))
            .collect();
        let row_h = self.row_h;
        boxes.into_iter().flat_map(move |(x0, x1, y0)| {
            (x0..=x1)
                .step_by(3)
                .flat_map(move |x| (y0..=y0 + row_h).step_by(3).map(move |y| (x, y)))
        })
    }
}

/// The rows of label boxes spanning `spans` (pixel columns): each box, in
/// order of its anchor (`anchors`: the column of the line it labels), goes
/// into the first row whose last box it clears by `gap`, a new row where
/// none does; with `max_rows` rows full, into the row whose last box ends
/// first.
pub(crate) fn stagger(
    spans: &[(i32, i32)],
    anchors: &[i32],
    gap: i32,
    max_rows: usize,
) -> Vec<usize> {
    assert_eq!(anchors.len(), spans.len(), "an anchor per box");
    let mut order: Vec<usize> = (0..spans.len()).collect();
    order.sort_by_key(|&i| (anchors[i], i));
    let mut ends: Vec<i32> = Vec::new();
    let mut rows = vec![0; spans.len()];
    for i in order {
        let (left, right) = spans[i];
        let row = match ends.iter().position(|&e| e + gap <= left) {
            Some(r) => r,
            None if ends.len() < max_rows.max(1) => {
                ends.push(i32::MIN);
                ends.len() - 1
            }
            None => (0..ends.len()).min_by_key(|&r| ends[r]).unwrap_or(0),
        };
        ends[row] = ends[row].max(right);
        rows[i] = row;
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stagger_puts_overlapping_labels_in_new_rows_and_reuses_free_ones() {
        // a and b overlap, c clears a but not b, d clears all.
        let spans = [(0, 50), (30, 80), (55, 100), (200, 250)];
        let left = |s: &[(i32, i32)]| s.iter().map(|s| s.0).collect::<Vec<_>>();
        assert_eq!(stagger(&spans, &left(&spans), 4, 10), vec![0, 1, 0, 0]);
        // Order of the input does not matter, only the anchors.
        let spans = [(200, 250), (30, 80), (0, 50)];
        assert_eq!(stagger(&spans, &left(&spans), 4, 10), vec![0, 1, 0]);
        // Boxes pushed against the plot's edge (one left edge) stack in the
        // order of their lines.
        let spans = [(900, 980), (905, 980), (900, 980)];
        assert_eq!(stagger(&spans, &[950, 930, 940], 4, 10), vec![2, 0, 1]);
    }

    #[test]
    fn stagger_never_overlaps_within_a_row_below_the_cap() {
        let spans: Vec<(i32, i32)> = (0..40).map(|i| (i * 7, i * 7 + 60)).collect();
        let anchors: Vec<i32> = spans.iter().map(|s| s.0).collect();
        let rows = stagger(&spans, &anchors, 4, 100);
        for (i, a) in spans.iter().enumerate() {
            for (j, b) in spans.iter().enumerate().skip(i + 1) {
                if rows[i] == rows[j] {
                    assert!(a.1 + 4 <= b.0 || b.1 + 4 <= a.0, "{i} and {j} in one row");
                }
            }
        }
    }

    #[test]
    fn stagger_shares_the_earliest_ending_row_past_the_cap() {
        let spans = [(0, 100), (10, 20), (15, 200)];
        // Two rows: the third box goes where the row ends first (row 1, at 20).
        assert_eq!(stagger(&spans, &[0, 10, 15], 4, 2), vec![0, 1, 1]);
    }
}
