//! Branches followed by Newton and the bisections along them.

use super::*;

/// A branch's state at one value: its orbit where one of its period exists.
#[derive(Clone, Debug)]
pub(super) struct BranchAt {
    pub(super) value: f64,
    pub(super) orbit: Option<Floquet>,
    /// Where Newton found an orbit of a shorter period instead.
    pub(super) collapsed: Option<(f64, f64)>,
}

impl BranchAt {
    pub(super) fn new(value: f64, f: Option<Floquet>, eps: f64) -> Self {
        let (orbit, collapsed) = match f {
            Some(f) if f.converged => {
                if f.least_period(eps * scale(f.point)) < f.period {
                    (None, Some(f.point))
                } else {
                    (Some(f), None)
                }
            }
            _ => (None, None),
        };
        BranchAt {
            value,
            orbit,
            collapsed,
        }
    }

    fn cyclic(&self) -> Option<Vec<Mode>> {
        self.orbit
            .as_ref()
            .map(|f| cyclic_sequence(&f.sequence.modes))
    }

    fn stable(&self) -> Option<bool> {
        self.orbit.as_ref().map(|f| f.mult_max() < 1.0)
    }

    fn sticks(&self) -> Option<bool> {
        self.cyclic().map(|c| c.contains(&Mode::Stick))
    }

    fn crossing(&self) -> Option<bool> {
        self.cyclic().map(|c| crosses(&c))
    }
}

/// How close (relative to the orbit's size) the shorter orbit a p-orbit
/// collapses onto lies, one bracket away from a period doubling: the
/// doubled orbit's points split as the square root of the distance to the
/// point, 1e-4 at the 1e-7 brackets; a Newton that jumped to another orbit
/// lands a tenth or more away.
pub(super) const COLLAPSE_DISTANCE: f64 = 1e-2;

pub(super) fn scale(z: (f64, f64)) -> f64 {
    1f64.max(z.0.abs()).max(z.1.abs())
}

/// What a bisection locates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Flip {
    Exists,
    Stable,
    Stick,
    Crossing,
    Sequence,
}

/// A bisection along a branch: `lo` < `hi`, the branch followed from the
/// side it exists on (`from_lo`), `flip` differing between the ends.
pub(super) struct BranchBisection {
    pub(super) period: u32,
    pub(super) lo: BranchAt,
    pub(super) hi: BranchAt,
    pub(super) from_lo: bool,
    pub(super) flip: Flip,
}

impl BranchBisection {
    pub(super) fn anchor(&self) -> &Floquet {
        let a = if self.from_lo { &self.lo } else { &self.hi };
        a.orbit.as_ref().expect("the followed side exists")
    }

    /// Whether `m` is on the followed side's side of the flip.
    fn like_anchor(&self, m: &BranchAt) -> bool {
        let a = if self.from_lo { &self.lo } else { &self.hi };
        if m.orbit.is_none() {
            return false;
        }
        match self.flip {
            Flip::Exists => true,
            Flip::Stable => m.stable() == a.stable(),
            Flip::Stick => m.sticks() == a.sticks(),
            Flip::Crossing => m.crossing() == a.crossing(),
            Flip::Sequence => m.cyclic() == a.cyclic(),
        }
    }

    pub(super) fn update(&mut self, m: BranchAt) {
        let toward_lo = self.like_anchor(&m) != self.from_lo;
        if toward_lo {
            self.hi = m;
        } else {
            self.lo = m;
        }
    }

    pub(super) fn point(&self) -> BifurcationPoint {
        let (lo, hi) = (&self.lo, &self.hi);
        let seq = |b: &BranchAt| {
            b.orbit
                .as_ref()
                .map_or(String::new(), |f| f.sequence.to_string())
        };
        let mult = |b: &BranchAt| b.orbit.as_ref().map(Floquet::dominant);
        let p = self.period;
        let (mut before, mut after) = (
            if lo.orbit.is_some() { p } else { 0 },
            if hi.orbit.is_some() { p } else { 0 },
        );
        let other = if self.from_lo { hi } else { lo };
        // A p-orbit that shrinks onto a p/2-orbit ends next to it; one
        // whose Newton lands far away ended otherwise.
        let near = |z: (f64, f64)| {
            let a = self.anchor().point;
            (a.0 - z.0).abs().max((a.1 - z.1).abs()) <= COLLAPSE_DISTANCE * scale(a)
        };
        let kind = match self.flip {
            _ if other.orbit.is_none() && other.collapsed.is_some_and(near) => {
                // A p-orbit that shrinks onto a p/2-orbit: the doubling of that one.
                if self.from_lo {
                    after = p / 2;
                } else {
                    before = p / 2;
                }
                Kind::PeriodDoubling
            }
            _ if other.orbit.is_none() => Kind::SaddleNode,
            Flip::Exists | Flip::Stable => {
                // The multiplier that crosses: the dominant one on the unstable side.
                let unstable = if lo.stable() == Some(false) { lo } else { hi };
                let f = unstable.orbit.as_ref().expect("both ends exist");
                let m = f.multipliers[1];
                if m.im != 0.0 {
                    Kind::NeimarkSacker
                } else if m.re < 0.0 {
                    if lo.stable() == Some(true) {
                        after = 2 * p;
                    } else {
                        before = 2 * p;
                    }
                    Kind::PeriodDoubling
                } else {
                    Kind::SaddleNode
                }
            }
            Flip::Stick => {
                if hi.sticks() == Some(true) {
                    Kind::StickOnset
                } else {
                    Kind::StickEnd
                }
            }
            Flip::Crossing => {
                if hi.crossing() == Some(true) {
                    Kind::CrossingOnset
                } else {
                    Kind::CrossingEnd
                }
            }
            Flip::Sequence => Kind::SequenceChange,
        };
        BifurcationPoint {
            value: 0.5 * (lo.value + hi.value),
            kind,
            mechanism: Mechanism::Branch,
            period_before: before,
            period_after: after,
            mult_before: mult(lo),
            mult_after: mult(hi),
            sequence_before: seq(lo),
            sequence_after: seq(hi),
            bracket: hi.value - lo.value,
        }
    }
}

pub(super) fn done(lo: f64, hi: f64, relative: f64) -> bool {
    hi - lo <= relative * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE)
}

/// The Newton-refined orbit of each ask's branch (its period, from its
/// point) at the ask's value, in one Floquet round.
pub(super) fn follow(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    asks: &[(&Floquet, f64)],
) -> Result<Vec<BranchAt>, EngineError> {
    let seeds: Vec<Seed> = asks
        .iter()
        .map(|(f, v)| Seed {
            params: problem.params_at(*v),
            point: f.point,
            mode: f.mode,
            period: f.period,
        })
        .collect();
    let out = refine(engine, precision, problem, opts, &seeds)?;
    Ok(out
        .into_iter()
        .zip(asks)
        .map(|(f, (_, v))| BranchAt::new(*v, f, opts.tol.relative))
        .collect())
}

/// Sub-steps a branch is followed in across a coarse interval: Newton from
/// a point one coarse step away can land on another orbit of the same
/// period (a seed on the other side of x' = v0 starts another piece of
/// the map), from one an eighth away it stays on its branch.
pub(super) const FOLLOW_STEPS: usize = 8;

/// Each ask's branch followed from its point to the ask's value in
/// [`FOLLOW_STEPS`] equal steps, each seeded by the last (natural
/// continuation), all asks together: the branch at every step, the ask's
/// own point first, stopping where the branch ends.
pub(super) fn follow_stepwise(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    asks: &[(BranchAt, f64)],
) -> Result<Vec<Vec<BranchAt>>, EngineError> {
    let mut paths: Vec<Vec<BranchAt>> = asks.iter().map(|(b, _)| vec![b.clone()]).collect();
    for step in 1..=FOLLOW_STEPS {
        let live: Vec<usize> = (0..asks.len())
            .filter(|&k| paths[k].last().is_some_and(|b| b.orbit.is_some()))
            .collect();
        if live.is_empty() {
            break;
        }
        let targets: Vec<(&Floquet, f64)> = live
            .iter()
            .map(|&k| {
                let (from, to) = (asks[k].0.value, asks[k].1);
                let v = if step == FOLLOW_STEPS {
                    to
                } else {
                    from + (to - from) * step as f64 / FOLLOW_STEPS as f64
                };
                let last = paths[k].last().and_then(|b| b.orbit.as_ref());
                (last.expect("live paths end on an orbit"), v)
            })
            .collect();
        let next = follow(engine, precision, problem, opts, &targets)?;
        for (&k, b) in live.iter().zip(next) {
            paths[k].push(b);
        }
    }
    Ok(paths)
}

/// The bisections of every property that flips along a followed branch
/// `path` (ascending values; followed from its first point when
/// `from_lo`, else from its last): each starts on the first pair of
/// neighbouring steps, seen from the followed end, where it flips.
pub(super) fn push_path_flips(out: &mut Vec<BranchBisection>, path: &[BranchAt], from_lo: bool) {
    let n = path.len();
    if n < 2 {
        return;
    }
    let pairs: Vec<usize> = if from_lo {
        (0..n - 1).collect()
    } else {
        (0..n - 1).rev().collect()
    };
    let mut seen: Vec<Flip> = Vec::new();
    for j in pairs {
        let (lo, hi) = (&path[j], &path[j + 1]);
        let near = if from_lo { lo } else { hi };
        let Some(period) = near.orbit.as_ref().map(|f| f.period) else {
            break;
        };
        let far = if from_lo { hi } else { lo };
        let mut flips = Vec::new();
        if far.orbit.is_none() {
            flips.push(Flip::Exists);
        } else {
            if lo.stable() != hi.stable() {
                flips.push(Flip::Stable);
            }
            if lo.sticks() != hi.sticks() {
                flips.push(Flip::Stick);
            }
            if lo.crossing() != hi.crossing() {
                flips.push(Flip::Crossing);
            }
            if !flips
                .iter()
                .any(|f| matches!(f, Flip::Stick | Flip::Crossing))
                && lo.cyclic() != hi.cyclic()
            {
                flips.push(Flip::Sequence);
            }
        }
        for flip in flips {
            if seen.contains(&flip) {
                continue;
            }
            seen.push(flip);
            out.push(BranchBisection {
                period,
                lo: lo.clone(),
                hi: hi.clone(),
                from_lo,
                flip,
            });
        }
        if far.orbit.is_none() {
            break;
        }
    }
}
