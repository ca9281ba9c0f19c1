//! The atlas's pictures: its basin fractions stacked against the
//! parameter, and the diagram of every attractor's points coloured by id
//! (plain data for [`crate::plot`]).

use super::{Atlas, AtlasValue};
use crate::classify::labels::AttractorKind;
use crate::plot::{self, PlotError};
use std::path::Path;

/// The kind in words, as tables print it.
pub fn kind_word(k: AttractorKind) -> &'static str {
    match k {
        AttractorKind::Periodic => "periodic",
        AttractorKind::StickSlipOrbit => "stick-slip orbit",
        AttractorKind::PureSlipLevelSets => "pure-slip level sets",
        AttractorKind::Aperiodic => "aperiodic",
    }
}

/// Each id's legend name: its kinds and periods in the order the values
/// meet them (`#4 P8 -> P4`: an id persists through a period doubling or
/// halving, so one name per id would mislabel part of its band), at most
/// four, then `...`.
pub fn legend(atlas: &Atlas) -> Vec<(i32, String)> {
    atlas
        .ids()
        .into_iter()
        .map(|id| {
            let mut names: Vec<String> = Vec::new();
            for a in atlas
                .values
                .iter()
                .filter_map(|v| v.attractors.iter().find(|a| a.id == id))
            {
                let name = match a.kind {
                    AttractorKind::Periodic => format!("P{}", a.period),
                    k => kind_word(k).to_string(),
                };
                if names.last() != Some(&name) {
                    names.push(name);
                }
            }
            let shown = names.len().min(4);
            let mut name = format!("#{id}");
            if shown > 0 {
                name = format!("{name} {}", names[..shown].join(" -> "));
            }
            if names.len() > shown {
                name.push_str(" -> ...");
            }
            (id, name)
        })
        .collect()
}

/// The basin fractions against the parameter, stacked: one band per id,
/// then the unsettled and lost shares where there are any.
pub fn fractions(
    path: &Path,
    opts: &plot::PlotOptions,
    title: &str,
    atlas: &Atlas,
) -> Result<(), PlotError> {
    let values: Vec<f64> = atlas.values.iter().map(|v| v.value).collect();
    let mut bands: Vec<plot::FractionBand> = legend(atlas)
        .into_iter()
        .map(|(id, name)| plot::FractionBand {
            id,
            name,
            fractions: atlas
                .values
                .iter()
                .map(|v| {
                    let n: usize = v
                        .attractors
                        .iter()
                        .filter(|a| a.id == id)
                        .map(|a| a.lanes)
                        .sum();
                    super::share(n, v.lanes).0
                })
                .collect(),
        })
        .collect();
    for (id, name, count) in [
        (
            -2,
            "did not settle",
            (|v: &AtlasValue| v.unsettled) as fn(&_) -> usize,
        ),
        (-1, "lost contact or diverged", |v| v.lost),
    ] {
        let fractions: Vec<f64> = atlas
            .values
            .iter()
            .map(|v| super::share(count(v), v.lanes).0)
            .collect();
        if fractions.iter().any(|&f| f > 0.0) {
            bands.push(plot::FractionBand {
                id,
                name: name.into(),
                fractions,
            });
        }
    }
    plot::atlas_fractions(path, opts, title, atlas.param.name(), &values, &bands)
}

/// The bifurcation diagram of every attractor: x of its Poincaré points
/// against the parameter, coloured by id.
pub fn diagram(
    path: &Path,
    opts: &plot::PlotOptions,
    title: &str,
    atlas: &Atlas,
) -> Result<(), PlotError> {
    let points: Vec<plot::AtlasPoint> = atlas
        .values
        .iter()
        .flat_map(|v| {
            v.attractors.iter().flat_map(move |a| {
                a.points.iter().map(move |p| plot::AtlasPoint {
                    value: v.value,
                    x: p.0,
                    id: a.id,
                })
            })
        })
        .collect();
    plot::atlas_diagram(
        path,
        opts,
        title,
        atlas.param.name(),
        &points,
        &legend(atlas),
        None,
    )
}
