//! Bifurcation points along a one-parameter sweep, located and named
//! (SPEC section 9).
//!
//! A coarse sweep (the usual engine; from the start, or as a continuation
//! walk) gives each value its attractor, and each periodic one its Floquet
//! multipliers at the Newton-refined orbit. Between neighbouring values
//! whose attractors differ, the orbit of each side is followed by Newton
//! into the interval (its *branch*, stable or not), and every property
//! that differs along a branch between the interval's ends is located by
//! bisection in the parameter: all bisections advance together, one
//! Floquet round (a few engine calls) per halving, until the bracket is
//! `relative` of the value. What flips names the point:
//!
//! - the dominant multiplier leaves (or enters) the unit circle: through -1
//!   `period_doubling`, through +1 `saddle_node`, a complex pair
//!   `neimark_sacker`; a branch that ends (Newton finds no orbit of its
//!   period) is a fold, `saddle_node`, and a p-orbit that shrinks onto a
//!   p/2-orbit is the other side of a `period_doubling`;
//! - the orbit's stick phase appears or vanishes: `stick_onset`,
//!   `stick_end` (sliding bifurcations);
//! - it starts or stops crossing x' = v0 (a slip+ phase next to a slip-
//!   one): `crossing_onset`, `crossing_end`;
//! - another change of its cyclic sequence of phases: `sequence_change`.
//!
//! Where the attractor reached from the start gains or loses a period (up to
//! p_max) the change is located by bisection on that attractor itself:
//! `chaos_onset`, `chaos_end`. Where it jumps between attractors that both
//! persist across the interval (coexistence; the start changed basin) it is
//! `attractor_switch`, which is not a bifurcation of either. A lane whose
//! period was not found because it converges slowly (near a bifurcation)
//! but whose samples lie on a stable orbit of a neighbour's branch is no
//! change at all.

use super::{Floquet, NewtonOptions, Seed, floquet};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, Schedule, Status};
use crate::model::{Mode, Param, Params};
use crate::sweep::maps::{Continuation, Direction};
use crate::sweep::{Axis, AxisValues, EngineError, LaneEngine, Precision, SweepSpec};
use serde::{Deserialize, Serialize};

/// What changes at a located point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// A real multiplier through -1.
    PeriodDoubling,
    /// A real multiplier through +1, or a branch that ends (a fold).
    SaddleNode,
    /// A complex pair of multipliers through the unit circle.
    NeimarkSacker,
    /// A stick phase appears (increasing parameter).
    StickOnset,
    /// The stick phase vanishes.
    StickEnd,
    /// The orbit starts crossing x' = v0.
    CrossingOnset,
    /// The orbit stops crossing x' = v0.
    CrossingEnd,
    /// Another change of the per-period sequence of stick and slip phases.
    SequenceChange,
    /// The attractor from the start loses its period (up to p_max).
    ChaosOnset,
    /// The attractor from the start finds a period.
    ChaosEnd,
}

/// How the change comes about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mechanism {
    /// The followed orbit itself changes: a bifurcation of its branch.
    Branch,
    /// The attractor reached from the start jumps to a coexisting one
    /// while both orbits persist across the bracket: the start crossed a
    /// basin boundary; the kind says what changes in the attractor reached.
    BasinSwitch,
    /// The attractor from the start gains or loses a period (up to p_max),
    /// located on that attractor itself.
    Attractor,
}

impl Mechanism {
    /// The name written in the points CSV.
    pub fn name(self) -> &'static str {
        match self {
            Mechanism::Branch => "branch",
            Mechanism::BasinSwitch => "basin_switch",
            Mechanism::Attractor => "attractor",
        }
    }
}

impl Kind {
    /// The name written in the points CSV.
    pub fn name(self) -> &'static str {
        match self {
            Kind::PeriodDoubling => "period_doubling",
            Kind::SaddleNode => "saddle_node",
            Kind::NeimarkSacker => "neimark_sacker",
            Kind::StickOnset => "stick_onset",
            Kind::StickEnd => "stick_end",
            Kind::CrossingOnset => "crossing_onset",
            Kind::CrossingEnd => "crossing_end",
            Kind::SequenceChange => "sequence_change",
            Kind::ChaosOnset => "chaos_onset",
            Kind::ChaosEnd => "chaos_end",
        }
    }
}

/// A located point.
#[derive(Clone, Debug, PartialEq)]
pub struct BifurcationPoint {
    /// The parameter value: the middle of the final bracket.
    pub value: f64,
    /// What changes there.
    pub kind: Kind,
    /// How.
    pub mechanism: Mechanism,
    /// The period below the point (of the branch, or of the attractor from
    /// the start for the chaos kinds and switches; 0: none found).
    pub period_before: u32,
    /// The period above it.
    pub period_after: u32,
    /// The branch's dominant multiplier at the bracket's lower end (real
    /// and signed where it is real, the modulus of a complex pair), where
    /// a branch exists there.
    pub mult_before: Option<f64>,
    /// The same at the upper end.
    pub mult_after: Option<f64>,
    /// The branch's (or attractor's) sequence of phases below the point.
    pub sequence_before: String,
    /// And above it.
    pub sequence_after: String,
    /// The final bracket's width.
    pub bracket: f64,
}

/// How the points are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The bracket at which a bisection stops, relative to the value.
    pub relative: f64,
    /// Newton's options for every orbit.
    pub newton: NewtonOptions,
    /// The period tolerance of the coarse sweep and of the chaos bisections.
    pub tol: PeriodTolerance,
    /// Walk the values as a continuation (each value from the previous
    /// value's final state) instead of starting every value at the start.
    pub continuation: Option<Direction>,
    /// The continuation's runs: the values are cut into this many walks
    /// (each from the start), as [`Continuation::runs`].
    pub runs: usize,
}

impl Options {
    /// The defaults for `precision`: 1e-7 relative brackets.
    pub fn for_precision(precision: Precision) -> Self {
        Options {
            relative: 1e-7,
            newton: NewtonOptions::for_precision(precision),
            tol: PeriodTolerance::for_precision(precision == Precision::F32),
            continuation: None,
            runs: 1,
        }
    }
}

/// One value of the coarse sweep: its lane's result, summary and, where it
/// is periodic, its orbit's stability.
#[derive(Clone, Debug)]
pub struct CoarseLane {
    /// The parameter value.
    pub value: f64,
    /// The lane as the engine ran it.
    pub result: LaneResult,
    /// Its summary.
    pub summary: LaneSummary,
    /// Its Newton-refined orbit and multipliers (periodic lanes).
    pub floquet: Option<Floquet>,
}

/// What [`locate`] found.
#[derive(Clone, Debug)]
pub struct Located {
    /// The coarse sweep, in ascending parameter order.
    pub coarse: Vec<CoarseLane>,
    /// The points, in ascending order of value.
    pub points: Vec<BifurcationPoint>,
    /// Bisection rounds taken (each one Floquet round or one lane run).
    pub rounds: u32,
}

/// A sweep of `param` over `values` (ascending) from `start`, with the
/// coarse sweep's `schedule`.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Parameters besides the swept one.
    pub base: Params,
    /// The start of every lane (of the walk's first value, with continuation).
    pub start: (f64, f64),
    /// The swept parameter.
    pub param: Param,
    /// Its values, ascending.
    pub values: Vec<f64>,
    /// Transient and sampled periods of every lane, steps per period.
    pub schedule: Schedule,
}

impl Problem {
    fn params_at(&self, v: f64) -> Params {
        self.base.with(self.param, v)
    }
}

/// The cyclic form of a sequence of phases: the last phase dropped where it
/// continues the first (the orbit closes inside it), then the rotation that
/// sorts first, so that the same orbit from another of its points compares
/// equal.
pub fn cyclic_sequence(modes: &[Mode]) -> Vec<Mode> {
    let mut m: Vec<Mode> = modes.to_vec();
    if m.len() > 1 && m.first() == m.last() {
        m.pop();
    }
    let n = m.len();
    (0..n)
        .map(|r| {
            let mut rot = m[r..].to_vec();
            rot.extend_from_slice(&m[..r]);
            rot
        })
        .min_by_key(|rot| rot.iter().map(|x| x.as_u32()).collect::<Vec<_>>())
        .unwrap_or_default()
}

/// Whether a cyclic sequence has a slip phase next to the other slip phase:
/// the orbit crosses x' = v0 without sticking.
pub fn crosses(cyclic: &[Mode]) -> bool {
    let n = cyclic.len();
    n > 1
        && (0..n).any(|i| {
            let (a, b) = (cyclic[i], cyclic[(i + 1) % n]);
            a != Mode::Stick && b != Mode::Stick && a != b
        })
}

/// A branch's state at one value: its orbit where one of its period exists.
#[derive(Clone, Debug)]
struct BranchAt {
    value: f64,
    orbit: Option<Floquet>,
    /// Where Newton found an orbit of a shorter period instead.
    collapsed: Option<(f64, f64)>,
}

impl BranchAt {
    fn new(value: f64, f: Option<Floquet>, eps: f64) -> Self {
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
const COLLAPSE_DISTANCE: f64 = 1e-2;

fn scale(z: (f64, f64)) -> f64 {
    1f64.max(z.0.abs()).max(z.1.abs())
}

/// What a bisection locates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Flip {
    Exists,
    Stable,
    Stick,
    Crossing,
    Sequence,
}

/// A bisection along a branch: `lo` < `hi`, the branch followed from the
/// side it exists on (`from_lo`), `flip` differing between the ends.
struct BranchBisection {
    period: u32,
    lo: BranchAt,
    hi: BranchAt,
    from_lo: bool,
    flip: Flip,
}

impl BranchBisection {
    fn anchor(&self) -> &Floquet {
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

    fn update(&mut self, m: BranchAt) {
        let toward_lo = self.like_anchor(&m) != self.from_lo;
        if toward_lo {
            self.hi = m;
        } else {
            self.lo = m;
        }
    }

    fn point(&self) -> BifurcationPoint {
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

/// The attractor from a start at one value, as a lane run sees it.
#[derive(Clone, Debug)]
struct AttractorAt {
    value: f64,
    summary: LaneSummary,
}

/// What an attractor bisection compares: whether a period was found, the
/// period, whether the attractor sticks, whether it rises above the belt.
fn signature(s: &LaneSummary, chaos: bool) -> (bool, u32, bool, bool) {
    if chaos {
        (s.period > 0, 0, false, false)
    } else {
        (
            s.period > 0,
            s.period,
            s.stick_fraction > 0.0,
            s.above_fraction > 0.0,
        )
    }
}

/// A bisection on the attractor reached from `start`: a chaos kind, or a
/// basin switch between coexisting attractors.
struct AttractorBisection {
    start: (f64, f64),
    lo: AttractorAt,
    hi: AttractorAt,
    chaos: bool,
    /// The two sides' orbits (basin switches): what the kind is read from.
    orbits: (Option<Floquet>, Option<Floquet>),
}

impl AttractorBisection {
    fn point(&self) -> BifurcationPoint {
        let (lo, hi) = (&self.lo.summary, &self.hi.summary);
        let cyc = |f: &Option<Floquet>| f.as_ref().map(|f| cyclic_sequence(&f.sequence.modes));
        let (a, b) = (cyc(&self.orbits.0), cyc(&self.orbits.1));
        let sticks = |c: &Option<Vec<Mode>>| c.as_ref().map(|c| c.contains(&Mode::Stick));
        let crossing = |c: &Option<Vec<Mode>>| c.as_ref().map(|c| crosses(c));
        let (kind, mechanism) = if self.chaos {
            let kind = if lo.period > 0 {
                Kind::ChaosOnset
            } else {
                Kind::ChaosEnd
            };
            (kind, Mechanism::Attractor)
        } else {
            let kind = if sticks(&a) != sticks(&b) {
                if sticks(&b) == Some(true) {
                    Kind::StickOnset
                } else {
                    Kind::StickEnd
                }
            } else if crossing(&a) != crossing(&b) {
                if crossing(&b) == Some(true) {
                    Kind::CrossingOnset
                } else {
                    Kind::CrossingEnd
                }
            } else {
                Kind::SequenceChange
            };
            (kind, Mechanism::BasinSwitch)
        };
        let seq =
            |f: &Option<Floquet>| f.as_ref().map_or(String::new(), |f| f.sequence.to_string());
        BifurcationPoint {
            value: 0.5 * (self.lo.value + self.hi.value),
            kind,
            mechanism,
            period_before: lo.period,
            period_after: hi.period,
            mult_before: self.orbits.0.as_ref().map(Floquet::dominant),
            mult_after: self.orbits.1.as_ref().map(Floquet::dominant),
            sequence_before: seq(&self.orbits.0),
            sequence_after: seq(&self.orbits.1),
            bracket: self.hi.value - self.lo.value,
        }
    }
}

fn done(lo: f64, hi: f64, relative: f64) -> bool {
    hi - lo <= relative * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE)
}

/// The Newton-refined orbit of each ask's branch (its period, from its
/// point) at the ask's value, in one Floquet round.
fn follow(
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
    let out = floquet(engine, precision, &problem.schedule, &seeds, &opts.newton)?;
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
const FOLLOW_STEPS: usize = 8;

/// Each ask's branch followed from its point to the ask's value in
/// [`FOLLOW_STEPS`] equal steps, each seeded by the last (natural
/// continuation), all asks together: the branch at every step, the ask's
/// own point first, stopping where the branch ends.
fn follow_stepwise(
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

/// The coarse sweep: every value's lane from the start (or walked as a
/// continuation), its summary and, where periodic, its Floquet data.
pub fn coarse_sweep(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
) -> Result<Vec<CoarseLane>, EngineError> {
    let n = problem.values.len();
    let results: Vec<LaneResult> = match opts.continuation {
        None => {
            let spec = SweepSpec::one_param(
                problem.base,
                problem.start,
                problem.param,
                problem.values.clone(),
                problem.schedule,
            );
            engine.run(&spec, 0..n, precision)?
        }
        Some(direction) => {
            let walk = Continuation {
                base: problem.base,
                start: problem.start,
                param: problem.param,
                values: problem.values.clone(),
                runs: opts.runs,
                direction,
                schedule: problem.schedule,
                lyapunov: false,
            };
            let mut out: Vec<Option<LaneResult>> = vec![None; n];
            walk.run(engine, precision, |i, r| {
                out[i] = Some(r.clone());
                Ok::<(), EngineError>(())
            })?;
            out.into_iter()
                .map(|r| r.expect("the walk visits every value"))
                .collect()
        }
    };
    let samples = problem.schedule.samples;
    let summaries: Vec<LaneSummary> = results
        .iter()
        .map(|r| crate::sweep::host_summary(r, samples, &opts.tol))
        .collect();
    let seed_of = |k: usize, period: u32| {
        Seed::of_lane(problem.params_at(problem.values[k]), &results[k], period)
    };
    let ok = |k: usize| summaries[k].status == Status::Ok && !results[k].samples.is_empty();
    let seeds: Vec<Seed> = (0..n).map(|k| seed_of(k, summaries[k].period)).collect();
    let mut refined = floquet(engine, precision, &problem.schedule, &seeds, &opts.newton)?;
    // A lane with no period found next to one of period p may be settling
    // slowly onto a p-orbit (a multiplier near the unit circle, close to a
    // bifurcation): Newton from its own last sample tells.
    let mut tries: Vec<(usize, Seed)> = Vec::new();
    for k in (0..n).filter(|&k| ok(k) && summaries[k].period == 0) {
        let mut ps: Vec<u32> = [k.wrapping_sub(1), k + 1]
            .iter()
            .filter(|&&j| j < n)
            .map(|&j| summaries[j].period)
            .filter(|&p| p > 0)
            .collect();
        ps.dedup();
        tries.extend(ps.into_iter().map(|p| (k, seed_of(k, p))));
    }
    let tried: Vec<Seed> = tries.iter().map(|(_, s)| *s).collect();
    let found = floquet(engine, precision, &problem.schedule, &tried, &opts.newton)?;
    for ((k, _), f) in tries.iter().zip(found) {
        let settles = f.as_ref().is_some_and(|f| {
            f.converged
                && f.mult_max() < 1.0
                && f.least_period(opts.tol.relative * scale(f.point)) == f.period
        });
        if settles && refined[*k].is_none() {
            refined[*k] = f;
        }
    }
    // One not settled that way may still be on a long transient (the ghost
    // of a fold): run on from where it stopped, three transients more.
    let unsettled: Vec<usize> = tries
        .iter()
        .map(|(k, _)| *k)
        .filter(|&k| refined[k].is_none())
        .fold(Vec::new(), |mut v, k| {
            if v.last() != Some(&k) {
                v.push(k);
            }
            v
        });
    if !unsettled.is_empty() {
        let spec = SweepSpec {
            base: problem.base,
            start: problem.start,
            axes: vec![AxisValues {
                axis: Axis::Param(problem.param),
                values: unsettled.iter().map(|&k| problem.values[k]).collect(),
            }],
            starts: Some(
                unsettled
                    .iter()
                    .map(|&k| (results[k].final_state.x, results[k].final_state.y))
                    .collect(),
            ),
            lyapunov: false,
            tangents: None,
            schedule: Schedule {
                transient: problem.schedule.transient.saturating_mul(3),
                ..problem.schedule
            },
        };
        let longer = engine.run(&spec, 0..spec.lanes(), precision)?;
        let seeds: Vec<Seed> = longer
            .iter()
            .zip(&unsettled)
            .map(|(r, &k)| {
                let s = crate::sweep::host_summary(r, samples, &opts.tol);
                Seed::of_lane(problem.params_at(problem.values[k]), r, s.period)
            })
            .collect();
        let found = floquet(engine, precision, &problem.schedule, &seeds, &opts.newton)?;
        for (&k, f) in unsettled.iter().zip(found) {
            refined[k] = f;
        }
    }
    Ok(results
        .into_iter()
        .zip(summaries)
        .zip(refined)
        .zip(&problem.values)
        .map(|(((result, summary), floquet), &value)| CoarseLane {
            value,
            result,
            summary,
            floquet: floquet.filter(|f| f.converged),
        })
        .collect())
}

impl CoarseLane {
    /// The period of the lane's attractor: its summary's, or that of the
    /// stable orbit it is settling onto where none was found.
    pub fn period(&self) -> u32 {
        match (&self.floquet, self.summary.period) {
            (Some(f), 0) => f.period,
            (_, p) => p,
        }
    }
}

/// The attractor's description two neighbours are compared by.
fn attractor_key(c: &CoarseLane) -> (Status, u32, Option<Vec<Mode>>) {
    (
        c.summary.status,
        c.period(),
        c.floquet
            .as_ref()
            .map(|f| cyclic_sequence(&f.sequence.modes)),
    )
}

/// Finds and names the bifurcation points of `problem` (see the module
/// documentation), on `engine` in `precision`.
pub fn locate(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
) -> Result<Located, EngineError> {
    let coarse = coarse_sweep(engine, precision, problem, opts)?;
    let eps = opts.tol.relative;
    let at = |c: &CoarseLane| BranchAt::new(c.value, c.floquet.clone(), eps);
    // Neighbours a continuation walk joins (lanes either side of a run's
    // start are not related by the walk: no change between them).
    let walked: Option<Vec<bool>> = opts.continuation.map(|direction| {
        let walk = Continuation {
            base: problem.base,
            start: problem.start,
            param: problem.param,
            values: problem.values.clone(),
            runs: opts.runs,
            direction,
            schedule: problem.schedule,
            lyapunov: false,
        };
        let mut joined = vec![false; coarse.len()];
        for run in walk.run_order() {
            for w in run.windows(2) {
                joined[w[0].min(w[1])] = true;
            }
        }
        joined
    });
    let changed: Vec<usize> = (0..coarse.len().saturating_sub(1))
        .filter(|&i| walked.as_ref().is_none_or(|j| j[i]))
        .filter(|&i| attractor_key(&coarse[i]) != attractor_key(&coarse[i + 1]))
        .filter(|&i| {
            coarse[i].summary.status == Status::Ok && coarse[i + 1].summary.status == Status::Ok
        })
        .collect();
    // Each side's branch followed across its interval to the other end.
    let mut asks: Vec<(BranchAt, f64)> = Vec::new();
    let mut ask_of: Vec<(Option<usize>, Option<usize>)> = Vec::new();
    for &i in &changed {
        let (l, r) = (&coarse[i], &coarse[i + 1]);
        let mut entry = (None, None);
        if l.floquet.is_some() {
            entry.0 = Some(asks.len());
            asks.push((at(l), r.value));
        }
        if r.floquet.is_some() {
            entry.1 = Some(asks.len());
            asks.push((at(r), l.value));
        }
        ask_of.push(entry);
    }
    let paths = follow_stepwise(engine, precision, problem, opts, &asks)?;
    let mut rounds = 1 + FOLLOW_STEPS as u32;
    let mut branch: Vec<BranchBisection> = Vec::new();
    let mut attractor: Vec<AttractorBisection> = Vec::new();
    for (&i, &(li, ri)) in changed.iter().zip(&ask_of) {
        let (l, r) = (&coarse[i], &coarse[i + 1]);
        let before = branch.len();
        if let Some(k) = li {
            push_path_flips(&mut branch, &paths[k], true);
        }
        if let Some(k) = ri {
            let mut path = paths[k].clone();
            path.reverse();
            push_path_flips(&mut branch, &path, false);
        }
        // A change the branches explain is located on them; the
        // attractor from the start is bisected only for what they do not.
        if branch.len() > before {
            continue;
        }
        let chaos = (l.period() > 0) != (r.period() > 0);
        let start = match opts.continuation {
            None => problem.start,
            Some(Direction::Up) => (l.result.final_state.x, l.result.final_state.y),
            Some(Direction::Down) => (r.result.final_state.x, r.result.final_state.y),
        };
        let side = |c: &CoarseLane| AttractorAt {
            value: c.value,
            summary: LaneSummary {
                period: c.period(),
                ..c.summary
            },
        };
        attractor.push(AttractorBisection {
            start,
            lo: side(l),
            hi: side(r),
            chaos,
            orbits: (l.floquet.clone(), r.floquet.clone()),
        });
    }
    loop {
        let active: Vec<usize> = (0..branch.len())
            .filter(|&k| !done(branch[k].lo.value, branch[k].hi.value, opts.relative))
            .collect();
        let active_attr: Vec<usize> = (0..attractor.len())
            .filter(|&k| !done(attractor[k].lo.value, attractor[k].hi.value, opts.relative))
            .collect();
        if active.is_empty() && active_attr.is_empty() {
            break;
        }
        rounds += 1;
        if !active.is_empty() {
            let asks: Vec<(&Floquet, f64)> = active
                .iter()
                .map(|&k| {
                    let b = &branch[k];
                    (b.anchor(), 0.5 * (b.lo.value + b.hi.value))
                })
                .collect();
            let mids = follow(engine, precision, problem, opts, &asks)?;
            for (&k, m) in active.iter().zip(mids) {
                branch[k].update(m);
            }
        }
        if !active_attr.is_empty() {
            let mids = attractor_round(engine, precision, problem, opts, &attractor, &active_attr)?;
            for (&k, m) in active_attr.iter().zip(mids) {
                let b = &mut attractor[k];
                if signature(&m.summary, b.chaos) == signature(&b.lo.summary, b.chaos) {
                    b.lo = m;
                } else {
                    b.hi = m;
                }
            }
        }
    }
    let mut points: Vec<BifurcationPoint> = branch.iter().map(BranchBisection::point).collect();
    points.extend(attractor.iter().map(AttractorBisection::point));
    Ok(Located {
        coarse,
        points: dedup(points),
        rounds,
    })
}

/// The points in ascending order, the same point seen from both sides'
/// branches kept once (the one that has both multipliers).
fn dedup(mut points: Vec<BifurcationPoint>) -> Vec<BifurcationPoint> {
    points.sort_by(|a, b| a.value.total_cmp(&b.value));
    let mut out: Vec<BifurcationPoint> = Vec::with_capacity(points.len());
    for p in points {
        let same = out.last().is_some_and(|q: &BifurcationPoint| {
            q.kind == p.kind && (p.value - q.value).abs() <= 4.0 * q.bracket.max(p.bracket)
        });
        if same {
            let info =
                |q: &BifurcationPoint| q.mult_before.is_some() as u8 + q.mult_after.is_some() as u8;
            let q = out.last_mut().expect("same implies a last point");
            if info(&p) > info(q) {
                *q = p;
            }
        } else {
            out.push(p);
        }
    }
    out
}

/// The bisections of every property that flips along a followed branch
/// `path` (ascending values; followed from its first point when
/// `from_lo`, else from its last): each starts on the first pair of
/// neighbouring steps, seen from the followed end, where it flips.
fn push_path_flips(out: &mut Vec<BranchBisection>, path: &[BranchAt], from_lo: bool) {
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

/// One round of the attractor bisections `active`: the lane at each
/// bracket's middle, from its start, in one engine call.
fn attractor_round(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    all: &[AttractorBisection],
    active: &[usize],
) -> Result<Vec<AttractorAt>, EngineError> {
    let values: Vec<f64> = active
        .iter()
        .map(|&k| 0.5 * (all[k].lo.value + all[k].hi.value))
        .collect();
    let spec = SweepSpec {
        base: problem.base,
        start: problem.start,
        axes: vec![AxisValues {
            axis: Axis::Param(problem.param),
            values: values.clone(),
        }],
        starts: Some(active.iter().map(|&k| all[k].start).collect()),
        lyapunov: false,
        tangents: None,
        schedule: problem.schedule,
    };
    let results = engine.run(&spec, 0..spec.lanes(), precision)?;
    Ok(results
        .iter()
        .zip(values)
        .map(|(r, value)| AttractorAt {
            value,
            summary: crate::sweep::host_summary(r, problem.schedule.samples, &opts.tol),
        })
        .collect())
}

/// The points as CSV: `<param>,kind,mechanism,period_before,period_after,
/// mult_before,mult_after,sequence_before,sequence_after,bracket`, numbers
/// in round-trip precision, empty cells where a side has no orbit.
pub fn points_csv(param: &str, points: &[BifurcationPoint]) -> String {
    use crate::output::push_f64;
    let mut out = format!(
        "{param},kind,mechanism,period_before,period_after,mult_before,mult_after,\
         sequence_before,sequence_after,bracket\n"
    );
    let opt = |line: &mut String, v: Option<f64>| {
        if let Some(v) = v {
            push_f64(line, v);
        }
    };
    for p in points {
        push_f64(&mut out, p.value);
        out.push_str(&format!(
            ",{},{},{},{},",
            p.kind.name(),
            p.mechanism.name(),
            p.period_before,
            p.period_after
        ));
        opt(&mut out, p.mult_before);
        out.push(',');
        opt(&mut out, p.mult_after);
        // Sequences hold commas: quoted.
        out.push_str(&format!(
            ",\"{}\",\"{}\",",
            p.sequence_before, p.sequence_after
        ));
        push_f64(&mut out, p.bracket);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cyclic_sequence_is_the_same_from_any_of_its_phases() {
        use Mode::*;
        let a = cyclic_sequence(&[SlipMinus, Stick, SlipMinus]);
        let b = cyclic_sequence(&[Stick, SlipMinus, Stick]);
        assert_eq!(a, b);
        assert_eq!(a, vec![SlipMinus, Stick]);
        assert!(!crosses(&a));
        let c = cyclic_sequence(&[SlipPlus, SlipMinus, SlipPlus]);
        assert!(crosses(&c));
        assert!(!crosses(&cyclic_sequence(&[SlipMinus])));
    }
}
