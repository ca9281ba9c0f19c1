//! An oblique view of a trajectory in the extended state space (x, x', t)
//! (Fig. 13b-20b): x across, x' up, t into the page, stick segments green
//! on the switching surface x' = v0.

use std::path::Path;

use plotters::coord::CoordTranslate;
use plotters::coord::cartesian::Cartesian3d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::frame::{self, Entry, Style, Swatch};
use super::{Area, PlotError, PlotOptions, Rgb, render};

/// One point of a trajectory in (t, x, x').
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatePoint {
    /// Time.
    pub t: f64,
    /// Displacement x.
    pub x: f64,
    /// Velocity x'.
    pub y: f64,
    /// Whether the mass sticks here (x' = v0).
    pub stuck: bool,
}

impl StatePoint {
    fn is_finite(&self) -> bool {
        self.t.is_finite() && self.x.is_finite() && self.y.is_finite()
    }

    /// The point in the chart's coordinates (x, x', t).
    fn coords(&self) -> (f64, f64, f64) {
        (self.x, self.y, self.t)
    }
}

/// A 3D chart over f64 axes (x, x', t).
type Chart3d<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian3d<RangedCoordf64, RangedCoordf64, RangedCoordf64>,
>;

/// The axis ranges of the view.
#[derive(Debug, Clone, Copy)]
struct Ranges {
    x: (f64, f64),
    /// x', the belt speed included.
    y: (f64, f64),
    t: (f64, f64),
}

impl Ranges {
    /// The ranges of the finite points, x and x' with 4% room, t exact.
    fn of(points: &[StatePoint], belt_speed: Option<f64>) -> Result<Self, PlotError> {
        let finite = || points.iter().filter(|p| p.is_finite());
        Ok(Ranges {
            x: frame::data_range("state space", finite().map(|p| p.x), 0.04)?,
            y: frame::data_range("state space", finite().map(|p| p.y).chain(belt_speed), 0.04)?,
            t: frame::data_range("state space", finite().map(|p| p.t), 0.0)?,
        })
    }
}

/// Draws `points` in an oblique projection of (x, x', t): the slip parts in
/// blue, stick segments thick green, and with `belt_speed` the switching
/// surface x' = v0 as a translucent green plane. Axes are labelled x, x'
/// and t; non-finite points break the line.
pub fn state_space(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    points: &[StatePoint],
    belt_speed: Option<f64>,
) -> Result<(), PlotError> {
    let finite_belt = belt_speed.filter(|v| v.is_finite());
    let r = Ranges::of(points, finite_belt)?;
    let entries = legend_entries(points, belt_speed.is_some());
    render(path, opts, |root, st| {
        let mut chart = axes_3d(root, st, title, &r)?;
        if let Some(v0) = finite_belt {
            draw_switching_surface(&mut chart, st, &r, v0)?;
        }
        draw_trajectory(&mut chart, st, points)?;
        draw_axis_names(root, &chart, st, &r)?;
        let (w, _) = frame::legend_size(root, st, &entries)?;
        let top = if title.is_empty() {
            st.ipx(12.0)
        } else {
            st.ipx(48.0)
        };
        frame::legend(
            root,
            st,
            &entries,
            (root.dim_in_pixel().0 as i32 - w - st.ipx(12.0), top),
        )
    })
}

/// The title, the projection and the three axes with their panels and grid.
fn axes_3d<'a, 'b>(
    root: &'a Area<'b>,
    st: &Style,
    title: &str,
    r: &Ranges,
) -> Result<Chart3d<'a, 'b>, PlotError> {
    let mut b = ChartBuilder::on(root);
    b.margin(st.px(24.0));
    if !title.is_empty() {
        b.caption(title, frame::title_style(root, st, title)?);
    }
    let mut chart = b.build_cartesian_3d(r.x.0..r.x.1, r.y.0..r.y.1, r.t.0..r.t.1)?;
    chart.with_projection(|mut p| {
        p.yaw = 0.75;
        p.pitch = 0.35;
        p.scale = 0.8;
        p.into_matrix()
    });
    let spans = (r.x.1 - r.x.0, r.y.1 - r.y.0, r.t.1 - r.t.0);
    let fx = move |v: &f64| frame::tick_label(*v, spans.0);
    let fy = move |v: &f64| frame::tick_label(*v, spans.1);
    let ft = move |v: &f64| frame::tick_label(*v, spans.2);
    chart
        .configure_axes()
        .x_formatter(&fx)
        .y_formatter(&fy)
        .z_formatter(&ft)
        .label_style(st.tick())
        .tick_size(st.px(6.0))
        .x_labels(6)
        .y_labels(6)
        .z_labels(6)
        .max_light_lines(1)
        .axis_panel_style(RGBColor(246, 246, 246).filled())
        .bold_grid_style(RGBColor(210, 210, 210).stroke_width(st.px(1.0)))
        .light_grid_style(RGBColor(232, 232, 232).stroke_width(st.px(1.0)))
        .draw()?;
    Ok(chart)
}

/// The plane x' = `v0` over the x and t ranges: translucent green, rimmed.
fn draw_switching_surface(
    chart: &mut Chart3d<'_, '_>,
    st: &Style,
    r: &Ranges,
    v0: f64,
) -> Result<(), PlotError> {
    let plane = vec![
        (r.x.0, v0, r.t.0),
        (r.x.1, v0, r.t.0),
        (r.x.1, v0, r.t.1),
        (r.x.0, v0, r.t.1),
    ];
    chart.draw_series(std::iter::once(Polygon::new(
        plane.clone(),
        Rgb::STICK_GREEN.to_plotters().mix(0.12).filled(),
    )))?;
    let mut rim = plane;
    rim.push(rim[0]);
    chart.draw_series(std::iter::once(PathElement::new(
        rim,
        Rgb::STICK_GREEN
            .to_plotters()
            .mix(0.5)
            .stroke_width(st.px(1.0)),
    )))?;
    Ok(())
}

/// The trajectory in blue, broken at non-finite points, then each segment
/// whose two ends stick thick green over it.
fn draw_trajectory(
    chart: &mut Chart3d<'_, '_>,
    st: &Style,
    points: &[StatePoint],
) -> Result<(), PlotError> {
    let slip = Rgb::BLUE.to_plotters().stroke_width(st.px(1.5));
    for run in points.split(|p| !p.is_finite()).filter(|r| r.len() >= 2) {
        chart.draw_series(std::iter::once(PathElement::new(
            run.iter().map(StatePoint::coords).collect::<Vec<_>>(),
            slip,
        )))?;
    }
    let stick = Rgb::STICK_GREEN.to_plotters().stroke_width(st.px(4.0));
    for pair in points.windows(2) {
        if stick_segment(pair) {
            chart.draw_series(std::iter::once(PathElement::new(
                pair.iter().map(StatePoint::coords).collect::<Vec<_>>(),
                stick,
            )))?;
        }
    }
    Ok(())
}

/// Axis names outside the tick labels of the edges plotters labels with
/// this projection: x along (t = max, x' = min), t along (x = max,
/// x' = min), x' up the edge (x = min, t = max).
fn draw_axis_names(
    root: &Area<'_>,
    chart: &Chart3d<'_, '_>,
    st: &Style,
    r: &Ranges,
) -> Result<(), PlotError> {
    let coords = chart.as_coord_spec();
    let at = |x: f64, y: f64, t: f64, dx: f64, dy: f64| {
        let (px, py) = coords.translate(&(x, y, t));
        (px + st.offset(dx), py + st.offset(dy))
    };
    let name_style = st.label().pos(Pos::new(HPos::Center, VPos::Center));
    let mid = |(lo, hi): (f64, f64)| 0.5 * (lo + hi);
    let names = [
        ("x", at(mid(r.x), r.y.0, r.t.1, -40.0, 50.0)),
        ("t", at(r.x.1, r.y.0, mid(r.t), 50.0, 45.0)),
        ("x'", at(r.x.0, mid(r.y), r.t.1, -85.0, 0.0)),
    ];
    for (name, pos) in names {
        root.draw(&Text::new(name, pos, name_style.clone()))?;
    }
    Ok(())
}

/// Whether `pair` is a stick segment [`draw_trajectory`] draws green:
/// both ends stuck and finite.
fn stick_segment(pair: &[StatePoint]) -> bool {
    pair.iter().all(|p| p.stuck && p.is_finite())
}

/// Slip, stick (when a stick segment is drawn: a lone stuck point draws
/// none) and the switching surface (when drawn).
fn legend_entries(points: &[StatePoint], belt: bool) -> Vec<Entry> {
    let mut entries = vec![Entry::new(Swatch::solid(Rgb::BLUE, 1.5), "slip")];
    if points.windows(2).any(stick_segment) {
        entries.push(Entry::new(
            Swatch::solid(Rgb::STICK_GREEN, 4.0),
            "stick (x' = v0)",
        ));
    }
    if belt {
        entries.push(Entry::new(
            Swatch::Block(frame::lerp(Rgb::WHITE, Rgb::STICK_GREEN, 0.12)),
            "switching surface x' = v0",
        ));
    }
    entries
}
