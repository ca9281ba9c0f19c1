//! An oblique view of a trajectory in the extended state space (x, x', t)
//! (Fig. 13b-20b): x across, x' up, t into the page, stick segments green
//! on the switching surface x' = v0.

use std::path::Path;

use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::frame;
use super::{PlotError, PlotOptions, Rgb, render};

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
    let finite = || {
        points
            .iter()
            .filter(|p| p.t.is_finite() && p.x.is_finite() && p.y.is_finite())
    };
    let xr = frame::data_range("state space", finite().map(|p| p.x), 0.04)?;
    let yr = frame::data_range(
        "state space",
        finite()
            .map(|p| p.y)
            .chain(belt_speed.filter(|v| v.is_finite())),
        0.04,
    )?;
    let tr = frame::data_range("state space", finite().map(|p| p.t), 0.0)?;

    render(path, opts, |root, st| {
        let mut b = ChartBuilder::on(root);
        b.margin(st.px(24.0));
        if !title.is_empty() {
            b.caption(title, st.title());
        }
        let mut chart = b.build_cartesian_3d(xr.0..xr.1, yr.0..yr.1, tr.0..tr.1)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.75;
            p.pitch = 0.35;
            p.scale = 0.8;
            p.into_matrix()
        });
        chart
            .configure_axes()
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

        if let Some(v0) = belt_speed.filter(|v| v.is_finite()) {
            let plane = vec![
                (xr.0, v0, tr.0),
                (xr.1, v0, tr.0),
                (xr.1, v0, tr.1),
                (xr.0, v0, tr.1),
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
        }

        let ok = |p: &StatePoint| p.t.is_finite() && p.x.is_finite() && p.y.is_finite();
        let slip = Rgb::BLUE.to_plotters().stroke_width(st.px(1.5));
        for run in points.split(|p| !ok(p)).filter(|r| r.len() >= 2) {
            chart.draw_series(std::iter::once(PathElement::new(
                run.iter().map(|p| (p.x, p.y, p.t)).collect::<Vec<_>>(),
                slip,
            )))?;
        }
        let stick = Rgb::STICK_GREEN.to_plotters().stroke_width(st.px(4.0));
        for pair in points.windows(2) {
            if pair.iter().all(|p| p.stuck && ok(p)) {
                chart.draw_series(std::iter::once(PathElement::new(
                    pair.iter().map(|p| (p.x, p.y, p.t)).collect::<Vec<_>>(),
                    stick,
                )))?;
            }
        }

        // Axis names outside the tick labels of the edges plotters labels
        // with this projection: x along (t = max, x' = min), t along
        // (x = max, x' = min), x' up the edge (x = min, t = max).
        let coords = chart.as_coord_spec();
        let at = |x: f64, y: f64, t: f64, dx: f64, dy: f64| {
            let (px, py) = coords.translate(&(x, y, t));
            (px + st.ipx(dx), py + st.ipx(dy))
        };
        let name_style = st.label().pos(Pos::new(HPos::Center, VPos::Center));
        let xm = 0.5 * (xr.0 + xr.1);
        let ym = 0.5 * (yr.0 + yr.1);
        let tm = 0.5 * (tr.0 + tr.1);
        let names = [
            ("x", at(xm, yr.0, tr.1, -40.0, 50.0)),
            ("t", at(xr.1, yr.0, tm, 50.0, 45.0)),
            ("x'", at(xr.0, ym, tr.1, -85.0, 0.0)),
        ];
        for (name, pos) in names {
            root.draw(&Text::new(name, pos, name_style.clone()))?;
        }
        let stuck_any = points.iter().any(|p| p.stuck);
        let mut entries = vec![frame::Entry::new(
            frame::Swatch::Line {
                colour: Rgb::BLUE,
                width: 1.5,
                dashed: false,
            },
            "slip",
        )];
        if stuck_any {
            entries.push(frame::Entry::new(
                frame::Swatch::Line {
                    colour: Rgb::STICK_GREEN,
                    width: 4.0,
                    dashed: false,
                },
                "stick (x' = v0)",
            ));
        }
        if belt_speed.is_some() {
            entries.push(frame::Entry::new(
                frame::Swatch::Block(frame::lerp(Rgb::WHITE, Rgb::STICK_GREEN, 0.12)),
                "switching surface x' = v0",
            ));
        }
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
        )?;
        Ok(())
    })
}
