//! Bifurcation diagrams of several sample sets told apart by colour and
//! marker, such as a continuation walked up and down: where the two walks
//! agree both markers show (a ring round a dot), where they differ the
//! hysteresis shows as two colours.

use std::path::Path;

use plotters::prelude::*;

use super::density::BifPoint;
use super::frame::{self, Entry, Swatch};
use super::{PlotError, PlotOptions, Rgb, render};

/// How a series' samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesMarker {
    /// A ring (radius 3.5 pixels at 100 dpi), so a dot drawn over it shows.
    Ring,
    /// A filled dot (radius 1.8 pixels at 100 dpi).
    Dot,
}

/// One set of samples of a [`bifurcation_series`] diagram.
#[derive(Debug, Clone)]
pub struct BifSeries<'a> {
    /// Legend text, e.g. "walked up".
    pub label: String,
    /// Marker colour.
    pub colour: Rgb,
    /// Marker shape.
    pub marker: SeriesMarker,
    /// The samples; stuck ones are drawn as the others (the walks' CSVs
    /// carry the mode).
    pub points: &'a [BifPoint],
}

/// Draws x against `param_name` with each series' samples as markers in
/// its colour, in order (later series over earlier ones), the legend
/// beside the plot area so it never covers a sample.
///
/// Output: a `opts.width` x `opts.height` PNG at `path`. `param_range`
/// defaults to the span of the finite parameter values of all series; the
/// x axis spans their finite x values with 3% room.
pub fn bifurcation_series(
    path: &Path,
    opts: &PlotOptions,
    title: &str,
    param_name: &str,
    series: &[BifSeries<'_>],
    param_range: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let all = || series.iter().flat_map(|s| s.points.iter());
    let param_range = match param_range {
        Some(r) => frame::check_range("series parameter range", r)?,
        None => frame::data_range(
            "series samples",
            all().filter(|p| p.x.is_finite()).map(|p| p.param),
            0.0,
        )?,
    };
    let inside =
        |p: &&BifPoint| p.x.is_finite() && p.param >= param_range.0 && p.param <= param_range.1;
    let x_range = frame::data_range("series samples", all().filter(inside).map(|p| p.x), 0.03)?;
    let entries: Vec<Entry> = series
        .iter()
        .map(|s| {
            let swatch = match s.marker {
                SeriesMarker::Ring => Swatch::Ring(s.colour),
                SeriesMarker::Dot => Swatch::Dot(s.colour),
            };
            Entry::new(swatch, s.label.clone())
        })
        .collect();
    render(path, opts, |root, st| {
        let main = frame::with_side_legend(root, st, &entries)?;
        let mut chart = frame::chart(&main, st, title, param_range, x_range)?;
        frame::axes(&mut chart, st, param_name, "x(kT)", true)?;
        for s in series {
            let c = s.colour.to_plotters();
            let shown = s.points.iter().filter(inside).map(|p| (p.param, p.x));
            match s.marker {
                SeriesMarker::Ring => {
                    let style = c.stroke_width(st.px(1.5));
                    chart.draw_series(shown.map(|p| Circle::new(p, st.px(3.5), style)))?;
                }
                SeriesMarker::Dot => {
                    let style = c.filled();
                    chart.draw_series(shown.map(|p| Circle::new(p, st.px(1.8), style)))?;
                }
            }
        }
        frame::border(&chart, st)?;
        frame::side_legend(root, &chart, st, &entries)
    })
}
