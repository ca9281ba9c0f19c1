//! What an attractor atlas runs ([`crate::atlas`]): one parameter's
//! values and a set of starts run at each, as one sweep.

use super::maps::Direction;
use super::{Axis, AxisValues, SweepSpec};
use crate::integrate::Schedule;
use crate::model::{Param, Params};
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
        let axes = vec![
            AxisValues {
                axis: Axis::X0,
                values: points.iter().map(|p| p.0).collect(),
            },
            AxisValues {
                axis: Axis::Param(self.param),
                values: self.values.clone(),
            },
        ];
        SweepSpec {
            starts: Some(points),
            ..SweepSpec::new(self.params, (0.0, 0.0), axes, self.schedule)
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
}
