//! Attractors matched across neighbouring values: the attractors at one
//! value and the next are paired by a minimum-cost assignment (Hungarian
//! method, Kuhn 1955 / Munkres 1957, O(n^3) in the attractors of two
//! values, never in lanes) over their distances, a pair farther apart than
//! the match distance never being paired; a paired attractor keeps its
//! id, an unpaired one at the next value gets a new id (a branch starts),
//! and an unpaired one at this value ends its branch.
//!
//! The distance of two periodic attractors is the Hausdorff distance of
//! their Poincaré points (max norm in (x, x')), so that a period-doubled
//! orbit, whose points split off its parent's, continues its branch;
//! otherwise it is the largest difference of their bounding boxes' edges.
//! A pair of different kinds (a periodic attractor and an aperiodic one)
//! costs its distance plus the match distance: the two measures are not
//! comparable, and a transient lingering by an orbit has nearly the orbit's
//! box, so without it a periodic branch could swap ids with an aperiodic
//! neighbour that happens to be closer by box than the orbit is by points.
//! Such a pair is still made where neither has a partner of its own kind
//! (a band born of a cascade continues its orbit's branch), since it costs
//! less than leaving both unpaired. The cost is symmetric, so the pairs are the same whichever way the
//! parameter is walked; only the numbering of new ids follows the
//! direction.

use super::{AtlasAttractor, AtlasValue, Direction};
use crate::classify::labels::AttractorKind;

/// The distance between two attractors' descriptions (see the module docs).
pub fn distance(a: &AtlasAttractor, b: &AtlasAttractor) -> f64 {
    if a.kind == AttractorKind::Periodic && b.kind == AttractorKind::Periodic {
        hausdorff(&a.points, &b.points)
    } else {
        (0..4)
            .map(|i| (a.bbox[i] - b.bbox[i]).abs())
            .fold(0.0, f64::max)
    }
}

/// The Hausdorff distance of two point sets under the max norm (infinite
/// when one is empty and the other not).
pub fn hausdorff(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let d = |u: &(f64, f64), v: &(f64, f64)| (u.0 - v.0).abs().max((u.1 - v.1).abs());
    let one_way = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        a.iter()
            .map(|u| b.iter().map(|v| d(u, v)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    };
    if a.is_empty() && b.is_empty() {
        return 0.0;
    }
    one_way(a, b).max(one_way(b, a))
}

/// The minimum-cost assignment of a square cost matrix: `row -> column`.
/// (The Hungarian method with potentials, as in e-maxx.)
pub fn assignment(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    // p[j]: the row matched to column j (1-based, 0 = none).
    let mut p = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut row = vec![0; n];
    for j in 1..=n {
        if p[j] > 0 {
            row[p[j] - 1] = j - 1;
        }
    }
    row
}

/// Pairs `a`'s attractors with `b`'s: for each of `a`'s, the index of its
/// partner in `b`, or None. Pairs at most `max_distance` apart, with the
/// least total cost: a pair's distance, plus `max_distance` when its kinds
/// differ; each unpaired attractor costing `max_distance`.
pub fn pair(a: &[AtlasAttractor], b: &[AtlasAttractor], max_distance: f64) -> Vec<Option<usize>> {
    let (na, nb) = (a.len(), b.len());
    let n = na + nb;
    // Far beyond any real pair's cost: never chosen over leaving both unpaired.
    let never = 4.0 * max_distance.max(f64::MIN_POSITIVE) * n as f64 + 1.0;
    let mut cost = vec![vec![0.0; n]; n];
    for (i, row) in cost.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            *c = match (i < na, j < nb) {
                (true, true) => {
                    let d = distance(&a[i], &b[j]);
                    let change = if a[i].kind == b[j].kind {
                        0.0
                    } else {
                        max_distance
                    };
                    if d <= max_distance { d + change } else { never }
                }
                // a[i] unpaired (its own dummy column only).
                (true, false) => {
                    if j - nb == i {
                        max_distance
                    } else {
                        never
                    }
                }
                // b[j] unpaired.
                (false, true) => {
                    if i - na == j {
                        max_distance
                    } else {
                        never
                    }
                }
                (false, false) => 0.0,
            };
        }
    }
    let row = assignment(&cost);
    (0..na)
        .map(|i| {
            let j = row[i];
            (j < nb && distance(&a[i], &b[j]) <= max_distance).then_some(j)
        })
        .collect()
}

/// Gives every attractor of `values` its id: walking the values in
/// `direction`, the first value's attractors get ids 0, 1, ... in label
/// order; at each next value an attractor paired ([`pair`]) with one of the
/// previous value keeps its id, the others get new ids in label order.
pub fn assign_ids(values: &mut [AtlasValue], direction: Direction, max_distance: f64) {
    let order: Vec<usize> = match direction {
        Direction::Up => (0..values.len()).collect(),
        Direction::Down => (0..values.len()).rev().collect(),
    };
    let mut next = 0;
    let mut previous: Option<usize> = None;
    for &v in &order {
        let mut ids: Vec<Option<i32>> = vec![None; values[v].attractors.len()];
        if let Some(u) = previous {
            let pairs = pair(&values[u].attractors, &values[v].attractors, max_distance);
            for (i, j) in pairs.iter().enumerate() {
                if let Some(j) = j {
                    ids[*j] = Some(values[u].attractors[i].id);
                }
            }
        }
        for (a, id) in values[v].attractors.iter_mut().zip(ids) {
            a.id = id.unwrap_or_else(|| {
                next += 1;
                next - 1
            });
        }
        previous = Some(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::labels::WellSide;

    fn periodic(label: i32, points: &[(f64, f64)]) -> AtlasAttractor {
        let (bbox, occupancy) = super::super::bbox_and_occupancy(points.iter().copied());
        AtlasAttractor {
            id: label,
            label,
            kind: AttractorKind::Periodic,
            period: points.len() as u32,
            lanes: 1,
            stick_fraction: 0.0,
            well: WellSide::Single,
            points: points.to_vec(),
            bbox,
            occupancy,
            stability: None,
            seed: None,
        }
    }

    fn value(v: f64, attractors: Vec<AtlasAttractor>) -> AtlasValue {
        AtlasValue {
            value: v,
            lanes: attractors.len(),
            attractors,
            unsettled: 0,
            lost: 0,
            metrics: None,
        }
    }

    #[test]
    fn the_assignment_is_the_cheapest_not_the_greedy_pick() {
        // Greedy takes (0,0) = 1 first and then must take (1,1) = 10: 11.
        // The assignment takes (0,1) + (1,0) = 2 + 2 = 4.
        let cost = vec![vec![1.0, 2.0], vec![2.0, 10.0]];
        assert_eq!(assignment(&cost), vec![1, 0]);
        let cost = vec![
            vec![4.0, 1.0, 3.0],
            vec![2.0, 0.0, 5.0],
            vec![3.0, 2.0, 2.0],
        ];
        assert_eq!(assignment(&cost), vec![1, 0, 2]);
    }

    #[test]
    fn pairs_follow_positions_and_refuse_far_ones() {
        let a = vec![periodic(0, &[(0.0, 0.0)]), periodic(1, &[(1.0, 0.0)])];
        // b lists them the other way round, and a third one far away.
        let b = vec![
            periodic(0, &[(1.02, 0.0)]),
            periodic(1, &[(0.01, 0.0)]),
            periodic(2, &[(3.0, 0.0)]),
        ];
        assert_eq!(pair(&a, &b, 0.1), vec![Some(1), Some(0)]);
        assert_eq!(pair(&a, &b, 0.015), vec![Some(1), None]);
    }

    #[test]
    fn a_period_doubled_orbit_continues_its_branch() {
        let p1 = periodic(0, &[(0.5, 0.2)]);
        let p2 = periodic(0, &[(0.48, 0.2), (0.52, 0.21)]);
        let elsewhere = periodic(1, &[(-0.5, 0.0)]);
        let mut values = vec![
            value(0.1, vec![p1, elsewhere.clone()]),
            value(0.2, vec![elsewhere, p2]),
        ];
        assign_ids(&mut values, Direction::Up, 0.1);
        assert_eq!(values[0].attractors[0].id, values[1].attractors[1].id);
        assert_eq!(values[0].attractors[1].id, values[1].attractors[0].id);
        assert!((hausdorff(&[(0.5, 0.2)], &[(0.48, 0.2), (0.52, 0.21)]) - 0.02).abs() < 1e-12);
    }

    /// An aperiodic attractor with `bbox` (x_min, x_max, y_min, y_max).
    fn aperiodic(label: i32, bbox: [f64; 4]) -> AtlasAttractor {
        AtlasAttractor {
            kind: AttractorKind::Aperiodic,
            period: 0,
            points: vec![(bbox[0], bbox[2]), (bbox[1], bbox[3])],
            bbox,
            ..periodic(label, &[])
        }
    }

    #[test]
    fn a_periodic_branch_keeps_its_id_beside_an_aperiodic_neighbour() {
        // As in the Fig. 12 atlas from f = 0.374 to 0.375: the P4 orbit's
        // points move a little; a one-lane transient lingering by it has
        // nearly its box, the chaotic set at the next value a box 0.2
        // wider. By distance alone swapping the two beats keeping them
        // (there 0.0041 + 0.2023 against 0.0081 + 0.2013): the P4 would
        // take the aperiodic set's id.
        let p4 = [(-1.0, 0.5), (1.0, -0.3), (-0.5, 0.6), (0.9, -0.2)];
        let a_p4 = periodic(0, &p4);
        let moved: Vec<(f64, f64)> = p4.iter().map(|&(x, y)| (x + 0.02, y)).collect();
        let b_p4 = periodic(0, &moved);
        let box_of = |a: &AtlasAttractor| a.bbox;
        let mut near = box_of(&b_p4);
        near[1] -= 0.005;
        let a_ap = aperiodic(1, near);
        let mut wide = box_of(&a_p4);
        wide[0] -= 0.2;
        wide[3] += 0.2;
        let b_ap = aperiodic(1, wide);
        let cross = distance(&a_p4, &b_ap) + distance(&a_ap, &b_p4);
        let straight = distance(&a_p4, &b_p4) + distance(&a_ap, &b_ap);
        assert!(
            cross < straight,
            "{cross} vs {straight}: the case needs the swap to be nearer"
        );
        assert_eq!(
            pair(&[a_p4, a_ap], &[b_p4, b_ap], 0.3),
            vec![Some(0), Some(1)]
        );
        // With no periodic partner, the orbit continues as the band.
        let band = aperiodic(0, wide);
        assert_eq!(pair(&[periodic(0, &p4)], &[band], 0.3), vec![Some(0)]);
    }

    #[test]
    fn new_ids_start_branches_and_both_directions_pair_alike() {
        let mut up = vec![
            value(0.1, vec![periodic(0, &[(0.0, 0.0)])]),
            value(
                0.2,
                vec![periodic(0, &[(0.0, 0.0)]), periodic(1, &[(2.0, 0.0)])],
            ),
            value(0.3, vec![periodic(0, &[(2.0, 0.01)])]),
        ];
        let mut down = up.clone();
        assign_ids(&mut up, Direction::Up, 0.1);
        assign_ids(&mut down, Direction::Down, 0.1);
        let ids = |vs: &[AtlasValue]| -> Vec<Vec<i32>> {
            vs.iter()
                .map(|v| v.attractors.iter().map(|a| a.id).collect())
                .collect()
        };
        assert_eq!(ids(&up), vec![vec![0], vec![0, 1], vec![1]]);
        assert_eq!(ids(&down), vec![vec![1], vec![1, 0], vec![0]]);
    }
}
