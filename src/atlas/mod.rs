//! The attractor atlas (global continuation in the sense of Attractors.jl,
//! for a Filippov system): for every value of one parameter, a set of
//! starts (a grid or seeded random points in a box) is run, every attractor
//! the starts reach is labelled ([`crate::classify::labels`]) and described
//! (period, Poincaré points or, when aperiodic, a bounding box and a coarse
//! occupancy signature, stick fraction, switching sequence, Floquet
//! multipliers), and attractors are matched across neighbouring values by
//! an assignment ([`matching`]), so that an id follows a branch.
//!
//! Every (value, start) lane runs in one sweep: the starts vary fastest,
//! the value slowest, so a value's lanes are finished together and labelled
//! as soon as they are (the host holds one value's lanes at a time: memory
//! and time grow linearly in the number of lanes). A value's labels depend
//! only on its lanes, in lane order, and the matching only on the values'
//! descriptions, so the atlas does not depend on how the lanes were cut
//! into chunks or shards.
//!
//! See also: [`metrics`] (basin entropy, uncertainty exponent),
//! [`crate::run::run_atlas`] (the chunk loop), [`crate::sweep::maps`]
//! (one basin map).

pub mod matching;
pub mod metrics;
pub mod pictures;

pub use crate::sweep::atlas::{AtlasSpec, DEFAULT_MATCH_DISTANCE, Starts};
pub use crate::sweep::maps::Direction;

use crate::classify::labels::{Attractor, AttractorKind, Labelling, WellSide};
use crate::model::{Mode, Param};
use crate::stability::Floquet;
use serde::{Deserialize, Serialize};

/// The stability of a periodic attractor: its orbit refined by Newton and
/// its Floquet multipliers ([`crate::stability::floquet`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stability {
    /// The two multipliers (re, im), smaller modulus first.
    pub multipliers: [(f64, f64); 2],
    /// The largest modulus.
    pub mult_max: f64,
    /// Whether Newton converged.
    pub converged: bool,
    /// The orbit's cyclic sequence of phases, `slip-,stick,slip+` (the
    /// rotation that sorts first; `...` when longer than kept).
    pub sequence: String,
}

impl Stability {
    /// The stability an orbit's Floquet data gives.
    pub fn of(f: &Floquet) -> Self {
        let cyclic = crate::stability::bifurcations::cyclic_sequence(&f.sequence.modes);
        let mut sequence: Vec<&str> = cyclic.iter().map(|m| m.name()).collect();
        if !f.sequence.complete() {
            sequence.push("...");
        }
        Stability {
            multipliers: f.multipliers.map(|m| (m.re, m.im)),
            mult_max: f.mult_max(),
            converged: f.converged,
            sequence: sequence.join(","),
        }
    }
}

/// One attractor at one value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtlasAttractor {
    /// Its id along the parameter (matched across values); before
    /// matching, its label.
    pub id: i32,
    /// Its label at this value ([`Labelling`]'s, in order of first
    /// appearance among the value's lanes).
    pub label: i32,
    /// What kind of attractor.
    pub kind: AttractorKind,
    /// Period of the stroboscopic samples (0 when not periodic).
    pub period: u32,
    /// Lanes of this value in its basin.
    pub lanes: usize,
    /// Stick fraction of its first lane.
    pub stick_fraction: f64,
    /// Which well.
    pub well: WellSide,
    /// Its Poincaré points: the periodic orbit (from its lexicographically
    /// smallest point), or an aperiodic attractor's first lane's last
    /// samples.
    pub points: Vec<(f64, f64)>,
    /// Bounding box of its lanes' last points: x min, x max, x' min, x' max.
    pub bbox: [f64; 4],
    /// Which cells of an 8 x 8 grid over the box hold a point (bit
    /// 8 row + column): the coarse occupancy signature.
    pub occupancy: u64,
    /// Multipliers and sequence of a periodic attractor.
    pub stability: Option<Stability>,
    /// Where Newton starts: a point of the first lane's orbit, its mode.
    #[serde(skip)]
    pub seed: Option<((f64, f64), Mode)>,
}

/// One value of the atlas.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtlasValue {
    /// The parameter value.
    pub value: f64,
    /// Lanes run at it.
    pub lanes: usize,
    /// Its attractors, label order.
    pub attractors: Vec<AtlasAttractor>,
    /// Lanes that had not settled.
    pub unsettled: usize,
    /// Lanes that lost contact or diverged.
    pub lost: usize,
    /// Basin metrics of a grid of starts.
    #[serde(skip)]
    pub metrics: Option<ValueMetrics>,
}

/// Basin metrics of one value's start grid; None where a metric does not
/// apply (the grid is too small, no boundary), with the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueMetrics {
    /// Basin and boundary basin entropy.
    pub entropy: Result<metrics::BasinEntropy, String>,
    /// The uncertainty exponent.
    pub uncertainty: Result<metrics::Uncertainty, String>,
}

impl ValueMetrics {
    /// The metrics of a label grid (`nx` by `nx`, x fastest; -1 and -2 are
    /// classes like the attractors).
    pub fn of(labels: &[i32], nx: usize, ny: usize) -> Self {
        ValueMetrics {
            entropy: metrics::basin_entropy(labels, nx, ny, metrics::DEFAULT_BOX_CELLS)
                .map_err(|e| e.to_string()),
            uncertainty: metrics::uncertainty_exponent(labels, nx, ny).map_err(|e| e.to_string()),
        }
    }
}

/// Basin share `lanes / n` and its binomial standard error
/// sqrt(p (1 - p) / n) (exact for random starts; for a grid, the error of
/// the share as an estimate over the box, taking cells as independent).
pub fn share(lanes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 0.0);
    }
    let p = lanes as f64 / n as f64;
    (p, (p * (1.0 - p) / n as f64).sqrt())
}

impl AtlasAttractor {
    /// Basin share and its standard error among `n` lanes.
    pub fn fraction(&self, n: usize) -> (f64, f64) {
        share(self.lanes, n)
    }
}

/// What a value's lanes leave besides their labels: each lane's last
/// sample (point and mode, None for a lane that took none) and the last
/// points of the lanes without a period.
#[derive(Clone, Debug, Default)]
pub struct ValueLanes {
    /// Each lane's last sample.
    pub last: Vec<Option<((f64, f64), Mode)>>,
    /// (lane, last points) of the lanes with no period.
    pub tails: Vec<(usize, Vec<(f64, f64)>)>,
}

/// One value's description from its labelling: each attractor with its
/// box and occupancy (over the points of every lane in its basin: the orbit
/// of a periodic one, the tails of an aperiodic one) and its Newton seed
/// (its first lane's last sample). `grid`: the start grid's shape, for the
/// metrics.
pub fn describe_value(
    value: f64,
    labelling: &Labelling,
    lanes: &ValueLanes,
    grid: Option<(usize, usize)>,
) -> AtlasValue {
    let mut attractors: Vec<AtlasAttractor> = labelling
        .attractors
        .iter()
        .map(|a| describe(a, a.points.iter().copied()))
        .collect();
    // An aperiodic attractor's box spans every lane of its basin.
    let mut spans: Vec<Vec<(f64, f64)>> = vec![Vec::new(); attractors.len()];
    for (lane, tail) in &lanes.tails {
        if let Ok(l) = usize::try_from(labelling.labels[*lane])
            && attractors[l].kind != AttractorKind::Periodic
        {
            spans[l].extend(tail);
        }
    }
    for (a, span) in attractors.iter_mut().zip(&spans) {
        if !span.is_empty() {
            (a.bbox, a.occupancy) = bbox_and_occupancy(span.iter().copied());
        }
    }
    for (lane, label) in labelling.labels.iter().enumerate() {
        if let Ok(l) = usize::try_from(*label)
            && attractors[l].seed.is_none()
        {
            attractors[l].seed = lanes.last[lane];
        }
    }
    AtlasValue {
        value,
        lanes: labelling.labels.len(),
        attractors,
        unsettled: labelling.unsettled,
        lost: labelling.lost,
        metrics: grid.map(|(nx, ny)| ValueMetrics::of(&labelling.labels, nx, ny)),
    }
}

fn describe(a: &Attractor, points: impl Iterator<Item = (f64, f64)> + Clone) -> AtlasAttractor {
    let (bbox, occupancy) = bbox_and_occupancy(points);
    AtlasAttractor {
        id: a.label,
        label: a.label,
        kind: a.kind,
        period: a.period,
        lanes: a.lanes,
        stick_fraction: a.stick_fraction,
        well: a.well,
        points: a.points.clone(),
        bbox,
        occupancy,
        stability: None,
        seed: None,
    }
}

/// The box of `points` and the cells of an 8 x 8 grid over it that hold
/// one (a degenerate side counts as one cell wide).
pub fn bbox_and_occupancy(points: impl Iterator<Item = (f64, f64)> + Clone) -> ([f64; 4], u64) {
    let b = points.clone().fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, (x, y)| [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)],
    );
    let cell = |v: f64, lo: f64, hi: f64| {
        if hi > lo {
            (((v - lo) / (hi - lo) * 8.0) as usize).min(7)
        } else {
            0
        }
    };
    let occupancy = points.fold(0u64, |m, (x, y)| {
        m | 1u64 << (8 * cell(y, b[2], b[3]) + cell(x, b[0], b[1]))
    });
    (b, occupancy)
}

/// The atlas: every value's attractors with ids matched along the
/// parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Atlas {
    /// The parameter varied.
    pub param: Param,
    /// Its values in order, each with its attractors.
    pub values: Vec<AtlasValue>,
}

impl Atlas {
    /// The distinct ids, in order.
    pub fn ids(&self) -> Vec<i32> {
        let mut ids: Vec<i32> = self
            .values
            .iter()
            .flat_map(|v| v.attractors.iter().map(|a| a.id))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occupancy_marks_the_cells_that_hold_points() {
        let (b, occ) = bbox_and_occupancy([(0.0, 0.0), (1.0, 1.0), (0.5, 0.0)].into_iter());
        assert_eq!(b, [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(occ, 1 | 1 << 4 | 1 << 63);
        assert_eq!(share(25, 100), (0.25, (0.25f64 * 0.75 / 100.0).sqrt()));
    }
}
