//! Attractor labels from the lanes' own final orbits (the core of basin
//! maps, as Attractors.jl's `basins_fractions`): lanes whose sampled orbits
//! coincide get the same label.
//!
//! - A periodic lane (period p > 0) is its last p samples, rotated to start
//!   at the lexicographically smallest point; two lanes match when they have
//!   the same p and their rotated points agree within the tolerance.
//! - An autonomous lane (f = 0: the sampling period is the user's, not the
//!   orbit's, so samples do not repeat) is labelled by orbit invariants: a
//!   stick-slip orbit by its stick segment [x where it sticks, x where it
//!   breaks away] (Gamma_s, Gamma'_s), a lane that never sticks as a
//!   pure-slip level set of its well (it keeps its energy level).
//! - A forced lane with no period up to p_max is chaotic (or longer): it is
//!   labelled by its class (stick-slip or pure slip) and well.
//! - A forced lane with no period that is still closing in on a periodic
//!   orbit ([`still_settling`]) and lies on no periodic attractor found did
//!   not settle: label -2, its own class, not an attractor.
//! - Lanes that lost contact or diverged get label -1.

use super::LaneSummary;
use crate::integrate::{Sample, Status};
use serde::{Deserialize, Serialize};

/// Which well an attractor lives in, from its mean x against the saddle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WellSide {
    /// Mean x left of the saddle x0.
    Left,
    /// Mean x right of the saddle x0.
    Right,
    /// The orbit's samples lie on both sides of the saddle.
    Both,
    /// No saddle (one equilibrium): one well.
    Single,
}

/// What kind of attractor a label is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractorKind {
    /// A periodic orbit of the stroboscopic map.
    Periodic,
    /// A stick-slip orbit of the autonomous system, known by its stick segment.
    StickSlipOrbit,
    /// Autonomous lanes that never stick: a family of pure-slip level sets.
    PureSlipLevelSets,
    /// No period up to p_max (chaotic, quasi-periodic or longer).
    Aperiodic,
}

/// One lane, as the labeller sees it.
#[derive(Clone, Debug)]
pub struct LaneObservation<'a> {
    /// The lane's summary (period, fractions, status).
    pub summary: LaneSummary,
    /// Its last samples (at least `period` of them when periodic).
    pub samples: &'a [Sample],
    /// Its last completed stick segment.
    pub last_stick: Option<(f64, f64)>,
    /// Whether the lane's system is autonomous (f = 0).
    pub autonomous: bool,
    /// The saddle x0 of the lane's parameters, when there is one.
    pub saddle_x: Option<f64>,
}

/// One attractor found among the lanes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attractor {
    /// Its label (0, 1, ...).
    pub label: i32,
    /// Kind of attractor.
    pub kind: AttractorKind,
    /// Period of the stroboscopic samples (0 when not periodic).
    pub period: u32,
    /// Stick fraction of its first lane.
    pub stick_fraction: f64,
    /// Above-belt fraction of its first lane.
    pub above_fraction: f64,
    /// Which well.
    pub well: WellSide,
    /// Stick segment (x in, x out) of stick-slip orbits.
    pub stick_segment: Option<(f64, f64)>,
    /// Representative points (x, x'): the periodic orbit's samples, or the
    /// first lane's last samples.
    pub points: Vec<(f64, f64)>,
    /// Lanes with this label.
    pub lanes: usize,
}

/// Labels for every lane and the attractors they name.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Labelling {
    /// One label per lane, -1 for lanes that left the model's domain.
    pub labels: Vec<i32>,
    /// The attractors, indexed by label.
    pub attractors: Vec<Attractor>,
    /// Lanes with label -1.
    pub lost: usize,
    /// Lanes with label -2 (still settling at the end of their window).
    #[serde(default)]
    pub unsettled: usize,
}

/// The label of lanes that lost contact or diverged.
pub const LOST: i32 = -1;

/// The label of lanes that had not settled by the end of their window.
pub const UNSETTLED: i32 = -2;

impl Labelling {
    /// Share of the lanes in each label's basin, label order, then the lost share.
    pub fn fractions(&self) -> (Vec<f64>, f64) {
        let n = self.labels.len().max(1) as f64;
        (
            self.attractors.iter().map(|a| a.lanes as f64 / n).collect(),
            self.lost as f64 / n,
        )
    }

    /// Share of the lanes that had not settled (label -2).
    pub fn unsettled_fraction(&self) -> f64 {
        self.unsettled as f64 / self.labels.len().max(1) as f64
    }

    /// The label table: one row per attractor, in label order, then a
    /// label -1 row for the lanes that left the model's domain (if any).
    pub fn table(&self) -> Vec<AttractorRow> {
        let (fractions, lost) = self.fractions();
        let mut rows: Vec<AttractorRow> = self
            .attractors
            .iter()
            .zip(fractions)
            .map(|(a, fraction)| AttractorRow {
                label: a.label,
                name: a.describe(),
                kind: a.kind,
                period: a.period,
                stick_fraction: a.stick_fraction,
                above_fraction: a.above_fraction,
                well: a.well,
                stick_in: a.stick_segment.map(|s| s.0),
                stick_out: a.stick_segment.map(|s| s.1),
                cells: a.lanes,
                fraction,
                points: a
                    .points
                    .iter()
                    .map(|(x, y)| format!("{x:?} {y:?}"))
                    .collect::<Vec<_>>()
                    .join(";"),
            })
            .collect();
        let classes = [
            (
                UNSETTLED,
                CLASS_UNSETTLED,
                self.unsettled,
                self.unsettled_fraction(),
            ),
            (LOST, CLASS_LOST, self.lost, lost),
        ];
        for (label, name, cells, fraction) in classes {
            if cells > 0 {
                rows.push(AttractorRow {
                    label,
                    name: name.into(),
                    kind: AttractorKind::Aperiodic,
                    period: 0,
                    stick_fraction: f64::NAN,
                    above_fraction: f64::NAN,
                    well: WellSide::Single,
                    stick_in: None,
                    stick_out: None,
                    cells,
                    fraction,
                    points: String::new(),
                });
            }
        }
        rows
    }
}

/// What the label -2 rows say.
pub const CLASS_UNSETTLED: &str = "did not settle (still closing in on an orbit)";

/// What the label -1 rows say.
pub const CLASS_LOST: &str = "lost contact or diverged";

/// One row of a label table ([`Labelling::table`]): an attractor, its
/// basin's cells and share (the basin fractions).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AttractorRow {
    /// The label (-1: the lanes that left the model's domain; -2: the
    /// lanes that had not settled).
    pub label: i32,
    /// What it is, in words ([`Attractor::describe`]).
    pub name: String,
    /// Its kind.
    pub kind: AttractorKind,
    /// Its period (0 when not periodic).
    pub period: u32,
    /// Stick fraction of its first lane.
    pub stick_fraction: f64,
    /// Above-belt fraction of its first lane.
    pub above_fraction: f64,
    /// Which well.
    pub well: WellSide,
    /// x where a stick-slip orbit sticks.
    pub stick_in: Option<f64>,
    /// x where it breaks away.
    pub stick_out: Option<f64>,
    /// Cells in its basin.
    pub cells: usize,
    /// Their share of the grid.
    pub fraction: f64,
    /// Its representative points, `x y;x y;...` in round-trip precision.
    pub points: String,
}

/// How close two orbits must be to be one attractor, relative to the orbit
/// size (at least 1). Well above lane-to-lane convergence scatter, well below
/// the distance between distinct attractors of this system.
pub const DEFAULT_MATCH_TOLERANCE: f64 = 1e-3;

/// The orbit signature a lane is matched by.
#[derive(Clone, Debug, PartialEq)]
struct Signature {
    kind: AttractorKind,
    period: u32,
    sticks: bool,
    well: WellSide,
    points: Vec<(f64, f64)>,
    stick_segment: Option<(f64, f64)>,
}

fn well_of(samples: &[Sample], saddle_x: Option<f64>) -> WellSide {
    let Some(x0) = saddle_x else {
        return WellSide::Single;
    };
    let left = samples.iter().any(|s| s.x < x0);
    let right = samples.iter().any(|s| s.x > x0);
    match (left, right) {
        (true, true) => WellSide::Both,
        (true, false) => WellSide::Left,
        _ => WellSide::Right,
    }
}

fn signature(o: &LaneObservation) -> Signature {
    let s = &o.summary;
    let well = well_of(o.samples, o.saddle_x);
    let sticks = s.stick_fraction > 0.0;
    let base = Signature {
        kind: AttractorKind::Aperiodic,
        period: s.period,
        sticks,
        well,
        points: Vec::new(),
        stick_segment: None,
    };
    if o.autonomous {
        return match (sticks, o.last_stick) {
            (true, Some(seg)) => Signature {
                kind: AttractorKind::StickSlipOrbit,
                period: 0,
                stick_segment: Some(seg),
                ..base
            },
            _ => Signature {
                kind: AttractorKind::PureSlipLevelSets,
                period: 0,
                ..base
            },
        };
    }
    if s.period == 0 {
        return base;
    }
    let p = s.period as usize;
    let tail = &o.samples[o.samples.len().saturating_sub(p)..];
    let mut points: Vec<(f64, f64)> = tail.iter().map(|s| (s.x, s.y)).collect();
    let start = (0..points.len())
        .min_by(|&a, &b| {
            points[a]
                .partial_cmp(&points[b])
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(0);
    points.rotate_left(start);
    Signature {
        kind: AttractorKind::Periodic,
        points,
        ..base
    }
}

fn same(a: &Signature, b: &Signature, tol: f64) -> bool {
    if a.kind != b.kind || a.period != b.period || a.sticks != b.sticks {
        return false;
    }
    let scale = a
        .points
        .iter()
        .fold(1.0f64, |m, p| m.max(p.0.abs()).max(p.1.abs()));
    let eps = tol * scale;
    let close = |u: (f64, f64), v: (f64, f64)| (u.0 - v.0).abs() <= eps && (u.1 - v.1).abs() <= eps;
    match a.kind {
        AttractorKind::Periodic => a.points.iter().zip(&b.points).all(|(u, v)| close(*u, *v)),
        AttractorKind::StickSlipOrbit => match (a.stick_segment, b.stick_segment) {
            (Some(u), Some(v)) => close(u, v),
            _ => false,
        },
        AttractorKind::PureSlipLevelSets | AttractorKind::Aperiodic => a.well == b.well,
    }
}

/// Labels lanes one at a time, so that sweeps larger than memory can be
/// labelled chunk by chunk; `finish` gives the [`Labelling`].
///
/// Forced lanes with no period yet (still converging, or chaotic) are held
/// back with their last points; at the end each joins the periodic
/// attractor its points all lie on, or else an aperiodic label of its class
/// and well. A periodic label whose points all lie on a periodic attractor
/// of a dividing period (a slowly converging lane read as period 8 on a
/// period-4 orbit) joins it too.
#[derive(Debug, Default)]
pub struct Labeller {
    tol: f64,
    signatures: Vec<Signature>,
    out: Labelling,
    /// Forced lanes without a period, labelled at the end.
    pending: Vec<Pending>,
}

/// A forced lane without a period, kept until every periodic attractor is known.
#[derive(Debug)]
struct Pending {
    lane: usize,
    /// Its last points, newest first.
    points: Vec<(f64, f64)>,
    summary: LaneSummary,
    well: WellSide,
    /// Whether it was still closing in on a periodic orbit ([`still_settling`]).
    settling: bool,
}

/// Points kept per pending lane.
const PENDING_POINTS: usize = 16;

impl Labeller {
    /// A labeller matching orbits within `tol` (relative to the orbit size,
    /// at least 1).
    pub fn new(tol: f64) -> Self {
        Labeller {
            tol,
            ..Default::default()
        }
    }

    /// Takes the next lane (lane order).
    pub fn push(&mut self, o: &LaneObservation) {
        let lane = self.out.labels.len();
        if o.summary.status != Status::Ok {
            self.out.labels.push(-1);
            self.out.lost += 1;
            return;
        }
        let sig = signature(o);
        if sig.kind == AttractorKind::Aperiodic {
            let points = o
                .samples
                .iter()
                .rev()
                .take(PENDING_POINTS)
                .map(|s| (s.x, s.y))
                .collect();
            self.pending.push(Pending {
                lane,
                points,
                summary: o.summary,
                well: sig.well,
                settling: !o.autonomous && still_settling(o.samples, super::DEFAULT_P_MAX),
            });
            self.out.labels.push(-1);
            return;
        }
        let label = self.find_or_add(sig, o.summary, || {
            o.samples
                .iter()
                .rev()
                .take(PENDING_POINTS)
                .rev()
                .map(|s| (s.x, s.y))
                .collect()
        });
        self.out.attractors[label].lanes += 1;
        self.out.labels.push(label as i32);
    }

    fn find_or_add(
        &mut self,
        sig: Signature,
        summary: LaneSummary,
        points: impl FnOnce() -> Vec<(f64, f64)>,
    ) -> usize {
        if let Some(i) = self.signatures.iter().position(|s| same(s, &sig, self.tol)) {
            return i;
        }
        let points = if sig.points.is_empty() {
            points()
        } else {
            sig.points.clone()
        };
        self.out.attractors.push(Attractor {
            label: self.signatures.len() as i32,
            kind: sig.kind,
            period: sig.period,
            stick_fraction: summary.stick_fraction,
            above_fraction: summary.above_fraction,
            well: sig.well,
            stick_segment: sig.stick_segment,
            points,
            lanes: 0,
        });
        self.signatures.push(sig);
        self.signatures.len() - 1
    }

    /// Whether every point lies within the tolerance of one of `on`'s.
    fn lies_on(&self, points: &[(f64, f64)], on: &[(f64, f64)]) -> bool {
        let scale = on
            .iter()
            .fold(1.0f64, |m, p| m.max(p.0.abs()).max(p.1.abs()));
        let eps = self.tol * scale;
        points.iter().all(|u| {
            on.iter()
                .any(|v| (u.0 - v.0).abs() <= eps && (u.1 - v.1).abs() <= eps)
        })
    }

    /// The labels and attractors.
    pub fn finish(mut self) -> Labelling {
        // Periodic labels lying on a periodic attractor of a dividing period.
        let n = self.signatures.len();
        let mut target: Vec<usize> = (0..n).collect();
        for (a, t) in target.iter_mut().enumerate() {
            let sa = &self.signatures[a];
            if sa.kind != AttractorKind::Periodic {
                continue;
            }
            if let Some(b) = (0..n).find(|&b| {
                let sb = &self.signatures[b];
                b != a
                    && sb.kind == AttractorKind::Periodic
                    && sb.period < sa.period
                    && sa.period.is_multiple_of(sb.period)
                    && self.lies_on(&sa.points, &sb.points)
            }) {
                *t = b;
            }
        }
        // Pending lanes: onto a periodic attractor, else aperiodic by class and well.
        let pending = std::mem::take(&mut self.pending);
        for Pending {
            lane,
            points,
            summary,
            well,
            settling,
        } in pending
        {
            let on = (0..n).find(|&b| {
                self.signatures[b].kind == AttractorKind::Periodic
                    && target[b] == b
                    && self.lies_on(&points, &self.signatures[b].points)
            });
            let label = match on {
                Some(b) => b,
                None if settling => {
                    self.out.labels[lane] = UNSETTLED;
                    self.out.unsettled += 1;
                    continue;
                }
                None => {
                    let sig = Signature {
                        kind: AttractorKind::Aperiodic,
                        period: 0,
                        sticks: summary.stick_fraction > 0.0,
                        well,
                        points: Vec::new(),
                        stick_segment: None,
                    };
                    let mut pts = points.clone();
                    pts.reverse();
                    let l = self.find_or_add(sig, summary, || pts);
                    if l >= target.len() {
                        target.push(l);
                    }
                    l
                }
            };
            self.out.attractors[label].lanes += 1;
            self.out.labels[lane] = label as i32;
        }
        // Merge and renumber densely in order of first appearance.
        let mut out = self.out;
        let mut new_index = vec![usize::MAX; out.attractors.len()];
        let mut kept = Vec::new();
        for (i, a) in out.attractors.iter().enumerate() {
            if target[i] == i {
                new_index[i] = kept.len();
                kept.push(a.clone());
            }
        }
        for i in 0..out.attractors.len() {
            if target[i] != i {
                let t = new_index[target[i]];
                kept[t].lanes += out.attractors[i].lanes;
                new_index[i] = t;
            }
        }
        for (i, a) in kept.iter_mut().enumerate() {
            a.label = i as i32;
        }
        for l in out.labels.iter_mut() {
            if *l >= 0 {
                *l = new_index[*l as usize] as i32;
            }
        }
        out.attractors = kept;
        out
    }
}

/// Whether a lane without a period is still closing in on a periodic
/// orbit: for some q <= `q_max` (and below half its samples), the largest
/// q-step distance |z(k + q) - z(k)| (max norm) over the second half of its
/// samples is at most half what it was over the first half, and at most
/// 5% of the samples' extent. A chaotic lane's q-step distances stay of the
/// attractor's size in both halves.
pub fn still_settling(samples: &[Sample], q_max: u32) -> bool {
    let n = samples.len();
    let half = n / 2;
    if half < 4 {
        return false;
    }
    let (lo, hi) = samples.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), s| {
            (
                [lo[0].min(s.x), lo[1].min(s.y)],
                [hi[0].max(s.x), hi[1].max(s.y)],
            )
        },
    );
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let gap = |range: &[Sample], q: usize| {
        range
            .iter()
            .zip(&range[q..])
            .map(|(a, b)| (a.x - b.x).abs().max((a.y - b.y).abs()))
            .fold(0.0f64, f64::max)
    };
    let (first, second) = samples.split_at(half);
    (1..=(q_max as usize).min(half - 1)).any(|q| {
        let late = gap(second, q);
        late <= 0.5 * gap(first, q) && late <= 0.05 * extent
    })
}

/// Labels lanes by the attractor their orbit reached (see the module docs).
/// `tol` is relative to the orbit size (at least 1).
pub fn label_attractors<'a>(
    lanes: impl IntoIterator<Item = LaneObservation<'a>>,
    tol: f64,
) -> Labelling {
    let mut l = Labeller::new(tol);
    for o in lanes {
        l.push(&o);
    }
    l.finish()
}

impl Attractor {
    /// A one-line name for legends: `P2 stick-slip, right well`.
    pub fn describe(&self) -> String {
        let class = if self.stick_fraction > 0.0 {
            "stick-slip"
        } else {
            "pure slip"
        };
        let well = match self.well {
            WellSide::Left => "left well",
            WellSide::Right => "right well",
            WellSide::Both => "both wells",
            WellSide::Single => "single well",
        };
        match self.kind {
            AttractorKind::Periodic => format!("P{} {class}, {well}", self.period),
            AttractorKind::StickSlipOrbit => {
                let (a, b) = self.stick_segment.unwrap_or((f64::NAN, f64::NAN));
                format!("stick-slip orbit, stick on [{a:.4}, {b:.4}], {well}")
            }
            AttractorKind::PureSlipLevelSets => format!("pure-slip level sets, {well}"),
            AttractorKind::Aperiodic => format!("aperiodic {class}, {well}"),
        }
    }
}
