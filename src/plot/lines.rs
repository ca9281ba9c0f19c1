//! Line plots: phase portraits with stick segments (Fig. 3-7, 13-20 a),
//! Hamiltonian levels over the potential V(x) (Fig. 4b-6b) and equilibrium
//! branches with saddles dashed and centres solid (Fig. 2b, 2c).

use std::path::Path;

use super::frame::{self, Chart2d, Entry, Style, Swatch};
use super::{LINE_PALETTE, PlotError, PlotOptions, Rgb, render};

/// Width of ordinary curves and of stick segments, pixels at 100 dpi.
const LINE_W: f64 = 2.0;
const STICK_W: f64 = 6.0;

/// A curve in a plane, optionally with a per-point stick flag.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curve {
    /// The points in order; a non-finite point breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Per point, whether the mass sticks there (x' = v0); empty for none.
    /// A segment whose two ends both stick is drawn thick green.
    pub stuck: Vec<bool>,
    /// Line colour; `None` takes the next colour of a green-free palette.
    pub colour: Option<Rgb>,
    /// Legend text; `None` leaves the curve out of the legend.
    pub label: Option<String>,
}

impl Curve {
    /// A curve with no stick flags, default colour and no label.
    pub fn new(points: Vec<(f64, f64)>) -> Self {
        Curve {
            points,
            ..Curve::default()
        }
    }

    /// The same curve with stick flags.
    pub fn with_stuck(mut self, stuck: Vec<bool>) -> Self {
        self.stuck = stuck;
        self
    }

    /// The same curve in `colour`.
    pub fn with_colour(mut self, colour: Rgb) -> Self {
        self.colour = Some(colour);
        self
    }

    /// The same curve named `label` in the legend.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
}

/// A labelled point: an equilibrium, a fold point, a start P0.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Horizontal coordinate.
    pub x: f64,
    /// Vertical coordinate.
    pub y: f64,
    /// Text drawn beside the dot, if any.
    pub label: Option<String>,
    /// Dot colour.
    pub colour: Rgb,
    /// Legend text for this kind of mark (marks with the same text share
    /// one entry, with the first one's colour); `None` for no entry.
    pub legend: Option<String>,
}

/// One energy level of Fig. 4b-6b: a named segment such as E_b, E_s, E_k.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyLevel {
    /// Legend text, e.g. "E_s".
    pub label: String,
    /// The level's (x, H) points (usually a horizontal segment).
    pub points: Vec<(f64, f64)>,
    /// Colour; `None` takes the next palette colour (never V(x)'s blue).
    /// The paper draws the stick level E_k in [`Rgb::STICK_GREEN`].
    pub colour: Option<Rgb>,
}

/// One branch of equilibria over a parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// (parameter, x) points in order.
    pub points: Vec<(f64, f64)>,
    /// Saddles are drawn dashed, centres solid.
    pub saddle: bool,
}

/// The grey of the switching line x' = v0.
const BELT_GREY: Rgb = Rgb(110, 110, 110);

/// Draws a phase portrait x against x': each curve in its colour, its
/// stick segments thick green, the marks as labelled dots, and with
/// `belt_speed` the switching line x' = v0 dashed.
///
/// Axes span all finite points, marks and v0 with 5% room.
pub fn phase_portrait(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    curves: &[Curve],
    marks: &[Mark],
    belt_speed: Option<f64>,
) -> Result<(), PlotError> {
    check_curves(curves)?;
    let belt = belt_speed.filter(|v| v.is_finite());
    let mut entries = curve_entries(curves);
    entries.extend(mark_entries(marks));
    if let Some(v0) = belt {
        entries.push(Entry::new(
            Swatch::Line {
                colour: BELT_GREY,
                width: 1.5,
                dashed: true,
            },
            format!("x' = v0 = {v0}"),
        ));
    }
    let plot = LinePlot {
        title,
        names: ("x", "x'"),
        lines: curves.iter().map(|c| c.points.as_slice()).collect(),
        marks,
        entries,
    };
    let r = plot.ranges("phase portrait", (0.05, 0.05), belt_speed)?;
    plot.draw(path, opts, r, |chart, st| {
        if let Some(v0) = belt {
            frame::path(
                chart,
                &[(r.x.0, v0), (r.x.1, v0)],
                BELT_GREY,
                st.px(1.5),
                Some(frame::dash_pattern(st)),
            )?;
        }
        draw_curves(chart, st, curves)
    })
}

/// Draws the potential V(x) (`v[i]` at `x[i]`) in blue with the energy
/// levels over it, as in Fig. 4b-6b.
pub fn energy_curves(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    x: &[f64],
    v: &[f64],
    levels: &[EnergyLevel],
) -> Result<(), PlotError> {
    if x.len() != v.len() {
        return Err(PlotError::LengthMismatch {
            what: "potential V(x) values",
            expected: x.len(),
            got: v.len(),
        });
    }
    let potential: Vec<(f64, f64)> = x.iter().copied().zip(v.iter().copied()).collect();
    // Level colours skip V(x)'s blue.
    let palette: Vec<Rgb> = LINE_PALETTE
        .iter()
        .copied()
        .filter(|c| *c != Rgb::BLUE)
        .collect();
    let colour = |i: usize, l: &EnergyLevel| l.colour.unwrap_or(palette[i % palette.len()]);
    let widths = level_widths(levels);
    let mut entries = vec![Entry::new(Swatch::solid(Rgb::BLUE, LINE_W), "V(x)")];
    entries.extend(
        levels
            .iter()
            .enumerate()
            .map(|(i, l)| Entry::new(Swatch::solid(colour(i, l), widths[i]), l.label.clone())),
    );
    let plot = LinePlot {
        title,
        names: ("x", "H(x, x'), V(x)"),
        lines: std::iter::once(potential.as_slice())
            .chain(levels.iter().map(|l| l.points.as_slice()))
            .collect(),
        marks: &[],
        entries,
    };
    let ranges = plot.ranges("energy curves", (0.03, 0.06), None)?;
    plot.draw(path, opts, ranges, |chart, st| {
        frame::path(chart, &potential, Rgb::BLUE, st.px(LINE_W), None)?;
        // Widest first, so levels a pixel or two apart show as stripes;
        // stick levels last, over them.
        let stick = |i: usize| levels[i].colour == Some(Rgb::STICK_GREEN);
        let mut order: Vec<usize> = (0..levels.len()).collect();
        order.sort_by(|&a, &b| (stick(a).cmp(&stick(b))).then(widths[b].total_cmp(&widths[a])));
        for i in order {
            let l = &levels[i];
            frame::path(chart, &l.points, colour(i, l), st.px(widths[i]), None)?;
        }
        Ok(())
    })
}

/// Line widths (pixels at 100 dpi) of energy levels: the plain levels
/// from widest (the first) to [`LINE_W`] (the last), 2.5 pixels apart, so
/// that levels closer than a line width stay told apart as stripes; the
/// stick levels (green) at the stick width, drawn over them.
fn level_widths(levels: &[EnergyLevel]) -> Vec<f64> {
    let plain = levels
        .iter()
        .filter(|l| l.colour != Some(Rgb::STICK_GREEN))
        .count();
    let mut rank = 0;
    levels
        .iter()
        .map(|l| {
            if l.colour == Some(Rgb::STICK_GREEN) {
                return STICK_W;
            }
            rank += 1;
            LINE_W + 2.5 * (plain - rank) as f64
        })
        .collect()
}

/// Draws equilibrium branches x against `param_name` (Fig. 2b, 2c): saddles
/// dashed, centres solid, marks (e.g. the centre-saddle point) as dots.
pub fn equilibrium_curves(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param_name: &str,
    branches: &[Branch],
    marks: &[Mark],
) -> Result<(), PlotError> {
    let mut entries = Vec::new();
    for (saddle, name) in [(false, "centre"), (true, "saddle")] {
        if branches.iter().any(|b| b.saddle == saddle) {
            entries.push(Entry::new(
                Swatch::Line {
                    colour: Rgb::BLACK,
                    width: LINE_W,
                    dashed: saddle,
                },
                name,
            ));
        }
    }
    entries.extend(
        marks
            .iter()
            .filter_map(|m| Some(Entry::new(Swatch::Dot(m.colour), m.label.clone()?))),
    );
    let plot = LinePlot {
        title,
        names: (param_name, "x"),
        lines: branches.iter().map(|b| b.points.as_slice()).collect(),
        marks,
        entries,
    };
    let ranges = plot.ranges("equilibrium curves", (0.03, 0.06), None)?;
    plot.draw(path, opts, ranges, |chart, st| {
        for b in branches {
            let dashes = b.saddle.then(|| frame::dash_pattern(st));
            frame::path(chart, &b.points, Rgb::BLACK, st.px(LINE_W), dashes)?;
        }
        Ok(())
    })
}

/// The axis ranges of a plot.
#[derive(Debug, Clone, Copy)]
struct Ranges {
    x: (f64, f64),
    y: (f64, f64),
}

/// What every line plot shares around its own lines: a frame with light
/// grid lines, the marks as labelled dots, a border, and the legend in the
/// corner that covers the fewest points.
struct LinePlot<'a> {
    title: &'a str,
    /// Axis names, x then y.
    names: (&'a str, &'a str),
    /// The points of each line (non-finite ones break it).
    lines: Vec<&'a [(f64, f64)]>,
    marks: &'a [Mark],
    entries: Vec<Entry>,
}

impl LinePlot<'_> {
    /// Every point plotted: the lines', then the marks'.
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.lines
            .iter()
            .flat_map(|l| l.iter().copied())
            .chain(self.marks.iter().map(|m| (m.x, m.y)))
    }

    /// The axis ranges spanning every finite point (and `extra_y`, on the y
    /// axis), widened by `pad` (x, y) of their spans.
    fn ranges(
        &self,
        what: &'static str,
        pad: (f64, f64),
        extra_y: Option<f64>,
    ) -> Result<Ranges, PlotError> {
        Ok(Ranges {
            x: frame::data_range(what, self.points().map(|p| p.0), pad.0)?,
            y: frame::data_range(what, self.points().map(|p| p.1).chain(extra_y), pad.1)?,
        })
    }

    /// Draws the plot over `ranges` to `path`: the frame, `lines` drawing
    /// the lines, then the marks, the border and the legend.
    fn draw(
        &self,
        path: &Path,
        opts: &PlotOptions,
        r: Ranges,
        lines: impl FnOnce(&mut Chart2d<'_, '_>, &Style) -> Result<(), PlotError>,
    ) -> Result<(), PlotError> {
        render(path, opts, |root, st| {
            let mut shown = self.lines.clone();
            let marks: Vec<(f64, f64)> = self.marks.iter().map(|m| (m.x, m.y)).collect();
            shown.extend(marks.iter().map(std::slice::from_ref));
            let corner =
                frame::legend_fits_inside(root, st, self.title, (r.x, r.y), &self.entries, &shown)?;
            // Where every corner holds data, the legend goes beside the plot.
            let main = if corner.is_some() {
                root.clone()
            } else {
                frame::with_side_legend(root, st, &self.entries)?
            };
            let mut chart = frame::chart(&main, st, self.title, r.x, r.y)?;
            frame::axes(&mut chart, st, self.names.0, self.names.1, true)?;
            lines(&mut chart, st)?;
            frame::marks(&mut chart, st, self.marks)?;
            frame::border(&chart, st)?;
            match corner {
                Some(at) => frame::legend(root, st, &self.entries, at),
                None => frame::side_legend(root, &chart, st, &self.entries),
            }
        })
    }
}

fn check_curves(curves: &[Curve]) -> Result<(), PlotError> {
    for c in curves {
        if !c.stuck.is_empty() && c.stuck.len() != c.points.len() {
            return Err(PlotError::LengthMismatch {
                what: "curve stick flags",
                expected: c.points.len(),
                got: c.stuck.len(),
            });
        }
    }
    Ok(())
}

fn curve_colour(i: usize, c: &Curve) -> Rgb {
    c.colour.unwrap_or(LINE_PALETTE[i % LINE_PALETTE.len()])
}

/// Legend rows for the marks' legend texts, one per distinct text.
fn mark_entries(marks: &[Mark]) -> Vec<Entry> {
    let mut seen: Vec<&str> = Vec::new();
    let mut entries = Vec::new();
    for m in marks {
        if let Some(text) = m.legend.as_deref().filter(|t| !seen.contains(t)) {
            seen.push(text);
            entries.push(Entry::new(Swatch::Dot(m.colour), text));
        }
    }
    entries
}

/// Whether `c` is drawn as dots alone: every run between its non-finite
/// breaks is a single point (a Poincaré section), so no line shows.
fn dots_only(c: &Curve) -> bool {
    c.points
        .split(|p| !(p.0.is_finite() && p.1.is_finite()))
        .all(|run| run.len() <= 1)
}

/// Legend rows for the labelled curves (a dot for a curve of lone points,
/// else a line), plus one for stick segments if any.
pub(crate) fn curve_entries(curves: &[Curve]) -> Vec<Entry> {
    let mut entries: Vec<Entry> = curves
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let label = c.label.clone()?;
            let colour = curve_colour(i, c);
            let swatch = if dots_only(c) {
                Swatch::Dot(colour)
            } else {
                Swatch::solid(colour, LINE_W)
            };
            Some(Entry::new(swatch, label))
        })
        .collect();
    if curves.iter().any(|c| c.stuck.iter().any(|s| *s)) {
        entries.push(Entry::new(
            Swatch::solid(Rgb::STICK_GREEN, STICK_W),
            "stick (x' = v0)",
        ));
    }
    entries
}

/// Draws the curves, then their stick segments thick green over them.
pub(crate) fn draw_curves(
    chart: &mut Chart2d<'_, '_>,
    st: &Style,
    curves: &[Curve],
) -> Result<(), PlotError> {
    check_curves(curves)?;
    for (i, c) in curves.iter().enumerate() {
        frame::path(chart, &c.points, curve_colour(i, c), st.px(LINE_W), None)?;
    }
    for c in curves.iter().filter(|c| !c.stuck.is_empty()) {
        for run in stick_runs(&c.stuck) {
            frame::path(
                chart,
                &c.points[run],
                Rgb::STICK_GREEN,
                st.px(STICK_W),
                None,
            )?;
        }
    }
    Ok(())
}

/// The index ranges of maximal runs of at least two consecutive stuck
/// points.
fn stick_runs(stuck: &[bool]) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, &s) in stuck.iter().chain(std::iter::once(&false)).enumerate() {
        match (s, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                if i - a >= 2 {
                    runs.push(a..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stick_runs_need_two_points() {
        let s = [true, false, true, true, true, false, true, true];
        assert_eq!(stick_runs(&s), vec![2..5, 6..8]);
    }
}
