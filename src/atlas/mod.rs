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

use crate::classify::labels::{Attractor, AttractorKind, Labelling, WellSide};
use crate::integrate::Schedule;
use crate::model::{Mode, Param, Params};
use crate::stability::Floquet;
use crate::sweep::{Axis, AxisValues, SweepSpec};
use serde::{Deserialize, Serialize};

/// The starts run at every value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Starts {
    /// A grid of (x0, x'0), x fastest.
    Grid {
        /// x0 values (grid columns).
        x: Vec<f64>,
        /// x'0 values (grid rows).
        y: Vec<f64>,
    },
    /// `count` points drawn uniformly in the box `x` by `y` with SplitMix64
    /// from `seed` (the same points on every machine and version).
    Random {
        /// How many points.
        count: usize,
        /// x0 range.
        x: (f64, f64),
        /// x'0 range.
        y: (f64, f64),
        /// The generator's seed.
        seed: u64,
    },
}

impl Starts {
    /// Starts per value.
    pub fn len(&self) -> usize {
        match self {
            Starts::Grid { x, y } => x.len() * y.len(),
            Starts::Random { count, .. } => *count,
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid's columns and rows, for a grid.
    pub fn grid(&self) -> Option<(usize, usize)> {
        match self {
            Starts::Grid { x, y } => Some((x.len(), y.len())),
            Starts::Random { .. } => None,
        }
    }

    /// The starts, in lane order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        match self {
            Starts::Grid { x, y } => y
                .iter()
                .flat_map(|&y0| x.iter().map(move |&x0| (x0, y0)))
                .collect(),
            Starts::Random { count, x, y, seed } => {
                let mut rng = SplitMix64(*seed);
                (0..*count)
                    .map(|_| {
                        let u = rng.unit();
                        let v = rng.unit();
                        (x.0 + (x.1 - x.0) * u, y.0 + (y.1 - y.0) * v)
                    })
                    .collect()
            }
        }
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a fixed generator, so a seed names
/// the same starts in every version (a crate's generator may change its
/// stream between releases).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1) with 53 random bits.
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// In which order ids are given along the parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// From the smallest value: ids in order of appearance as it grows.
    Up,
    /// From the largest value.
    Down,
}

/// Default largest distance (max norm in (x, x')) between one attractor's
/// descriptions at neighbouring values for them to be one branch. Orbits
/// move with the parameter: a period-2 orbit of the Fig. 12 system just
/// past its period doubling moves by about 0.16 in f = 0.340 .. 0.349, so
/// a coarser step needs a larger distance.
pub const DEFAULT_MATCH_DISTANCE: f64 = 0.3;

/// An atlas to compute.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtlasSpec {
    /// Parameters of every lane, before `param` is set.
    pub params: Params,
    /// The parameter varied.
    pub param: Param,
    /// Its values, in order.
    pub values: Vec<f64>,
    /// The starts run at each value.
    pub starts: Starts,
    /// The sampling schedule.
    pub schedule: Schedule,
    /// Largest period searched.
    pub p_max: u32,
    /// The labeller's orbit-matching tolerance within one value, relative
    /// to the orbit size ([`crate::classify::labels::DEFAULT_MATCH_TOLERANCE`]).
    pub match_tol: f64,
    /// Largest distance between neighbouring values' descriptions of one
    /// attractor ([`DEFAULT_MATCH_DISTANCE`]).
    pub match_distance: f64,
    /// Order of the ids.
    pub direction: Direction,
}

impl AtlasSpec {
    /// The sweep of every (value, start) lane: the starts fastest (an x0
    /// axis over the starts' x0, the starts repeating at every value), the
    /// value slowest.
    pub fn sweep(&self) -> SweepSpec {
        let points = self.starts.points();
        SweepSpec {
            base: self.params,
            start: (0.0, 0.0),
            axes: vec![
                AxisValues {
                    axis: Axis::X0,
                    values: points.iter().map(|p| p.0).collect(),
                },
                AxisValues {
                    axis: Axis::Param(self.param),
                    values: self.values.clone(),
                },
            ],
            starts: Some(points),
            lyapunov: false,
            tangents: None,
            schedule: self.schedule,
        }
    }

    /// The lanes of values `values`.
    pub fn lanes_of(&self, values: std::ops::Range<usize>) -> std::ops::Range<usize> {
        let k = self.starts.len();
        values.start * k..values.end * k
    }

    /// The parameters at value index `i`.
    pub fn params_at(&self, i: usize) -> Params {
        let mut p = self.params;
        p.set(self.param, self.values[i]);
        p
    }
}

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
    fn random_starts_are_a_fixed_stream_in_the_box() {
        let s = Starts::Random {
            count: 1000,
            x: (-2.0, 2.0),
            y: (-1.5, 1.5),
            seed: 7,
        };
        let p = s.points();
        assert_eq!(p, s.points());
        assert!(
            p.iter()
                .all(|&(x, y)| (-2.0..2.0).contains(&x) && (-1.5..1.5).contains(&y))
        );
        let mean = p.iter().map(|q| q.0).sum::<f64>() / 1000.0;
        assert!(mean.abs() < 0.15, "{mean}");
        // SplitMix64's first output from seed 0 (the reference value).
        assert_eq!(SplitMix64(0).next(), 0xe220_a839_7b1d_cdaf);
        let other = Starts::Random {
            count: 1000,
            x: (-2.0, 2.0),
            y: (-1.5, 1.5),
            seed: 8,
        };
        assert_ne!(p[0], other.points()[0]);
    }

    #[test]
    fn the_sweep_runs_every_start_at_every_value_starts_fastest() {
        let spec = AtlasSpec {
            params: Params::fig12(0.3),
            param: Param::F,
            values: vec![0.1, 0.2, 0.3],
            starts: Starts::Grid {
                x: vec![-1.0, 1.0],
                y: vec![0.0, 0.5],
            },
            schedule: Schedule::default(),
            p_max: 64,
            match_tol: 1e-3,
            match_distance: DEFAULT_MATCH_DISTANCE,
            direction: Direction::Up,
        };
        let sweep = spec.sweep();
        assert_eq!(sweep.lanes(), 12);
        sweep.validate().unwrap();
        let (p, x0, y0) = sweep.lane(5);
        assert_eq!((p.f, x0, y0), (0.2, 1.0, 0.0));
        assert_eq!(spec.lanes_of(1..3), 4..12);
        assert_eq!(spec.params_at(2).f, 0.3);
    }

    #[test]
    fn occupancy_marks_the_cells_that_hold_points() {
        let (b, occ) = bbox_and_occupancy([(0.0, 0.0), (1.0, 1.0), (0.5, 0.0)].into_iter());
        assert_eq!(b, [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(occ, 1 | 1 << 4 | 1 << 63);
        assert_eq!(share(25, 100), (0.25, (0.25f64 * 0.75 / 100.0).sqrt()));
    }
}
