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
//! Every such point has mechanism `branch`. Where no branch explains a
//! change of the attractor reached from the start (or the walk's state), it
//! is bisected on that attractor itself: a period gained or lost (up to
//! p_max) is `chaos_end` / `chaos_onset` (mechanism `attractor`); a jump
//! between attractors that both persist across the interval (coexistence:
//! the start crossed a basin boundary) is named by what changes in the
//! attractor reached, with mechanism `basin_switch` (the crossing onset of
//! the paper's f = 0.12 is one: both period-1 orbits exist on both sides).
//! A lane with no period found that Newton, or three more transients, put
//! on a stable orbit is settling slowly (near a bifurcation), no change.
//! An f32 sweep's orbits are refined and followed in f64 where the engine
//! has it ([`super::refine_precision`]).

mod attractor;
mod branch;
mod coarse;

use attractor::{AttractorAt, AttractorBisection, attractor_round, signature};
use branch::{
    BranchAt, BranchBisection, FOLLOW_STEPS, done, follow, follow_stepwise, push_path_flips,
};
use coarse::attractor_key;
pub use coarse::coarse_sweep;

use super::{Floquet, NewtonOptions, Seed, floquet};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, Schedule, Status};
use crate::model::{Mode, Param, Params};
use crate::sweep::maps::{Continuation, Direction};
use crate::sweep::{EngineError, LaneEngine, Precision, SweepSpec};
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
    /// Two letters for a plot's labels (`PD` period_doubling).
    pub fn tag(self) -> &'static str {
        match self {
            Kind::PeriodDoubling => "PD",
            Kind::SaddleNode => "SN",
            Kind::NeimarkSacker => "NS",
            Kind::StickOnset => "SO",
            Kind::StickEnd => "SE",
            Kind::CrossingOnset => "CO",
            Kind::CrossingEnd => "CE",
            Kind::SequenceChange => "SQ",
            Kind::ChaosOnset => "CH",
            Kind::ChaosEnd => "CX",
        }
    }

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

impl BifurcationPoint {
    /// A plot legend's text for its kind: `PD: period_doubling`.
    pub fn legend(&self) -> String {
        format!("{}: {}", self.kind.tag(), self.kind.name())
    }

    /// A plot label beside its line: `PD 0.34226`.
    pub fn label(&self) -> String {
        format!("{} {:.5}", self.kind.tag(), self.value)
    }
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
    /// The lane float orbits are refined and followed in (None: as
    /// [`crate::stability::refine_precision`] chooses, f64 where the
    /// engine has it); the coarse sweep and the chaos bisections run in
    /// the sweep's.
    pub refine: Option<Precision>,
}

impl Options {
    /// The lane float of the Floquet passes of a sweep in `precision`.
    fn refine_in(&self, precision: Precision) -> Precision {
        self.refine.unwrap_or(precision)
    }

    /// The defaults for `precision`: 1e-7 relative brackets.
    pub fn for_precision(precision: Precision) -> Self {
        Options {
            relative: 1e-7,
            newton: NewtonOptions::for_precision(precision),
            tol: PeriodTolerance::for_precision(precision == Precision::F32),
            continuation: None,
            runs: 1,
            refine: None,
        }
    }

    /// `sdsweep bifurcations`' options: brackets of `relative` width, the
    /// coarse sweep classified with `tol`, walked in `continuation` (in
    /// `runs` walks, default one per 50 of the `values` values) or not.
    pub fn for_sweep(
        precision: Precision,
        relative: f64,
        tol: PeriodTolerance,
        continuation: Option<Direction>,
        runs: Option<usize>,
        values: usize,
    ) -> Self {
        Options {
            relative,
            tol,
            continuation,
            runs: runs.unwrap_or_else(|| values.div_ceil(50)),
            ..Options::for_precision(precision)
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
    /// The problem of a one-parameter sweep of `param` (`spec`'s first axis,
    /// its values ascending), from its start with its schedule.
    pub fn of_sweep(spec: &SweepSpec, param: Param) -> Problem {
        Problem {
            base: spec.base,
            start: spec.start,
            param,
            values: spec.axes[0].values.clone(),
            schedule: spec.schedule,
        }
    }

    fn params_at(&self, v: f64) -> Params {
        self.base.with(self.param, v)
    }

    /// The continuation walk of these values in `direction`, cut into `runs`.
    fn walk(&self, direction: Direction, runs: usize) -> Continuation {
        Continuation {
            base: self.base,
            start: self.start,
            param: self.param,
            values: self.values.clone(),
            runs,
            direction,
            schedule: self.schedule,
            lyapunov: false,
        }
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

/// `seeds` refined on `engine` in the options' refinement lane float, at
/// the problem's steps per period.
fn refine(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    seeds: &[Seed],
) -> Result<Vec<Option<Floquet>>, EngineError> {
    floquet(
        engine,
        opts.refine_in(precision),
        &problem.schedule,
        seeds,
        &opts.newton,
    )
}

/// The coarse lanes i whose attractor differs from lane i + 1's, both ok;
/// with continuation only neighbours one walk joins (lanes either side of a
/// run's start are not related by the walk: no change between them).
fn changed_intervals(coarse: &[CoarseLane], problem: &Problem, opts: &Options) -> Vec<usize> {
    let walked: Option<Vec<bool>> = opts.continuation.map(|direction| {
        let mut joined = vec![false; coarse.len()];
        for run in problem.walk(direction, opts.runs).run_order() {
            for w in run.windows(2) {
                joined[w[0].min(w[1])] = true;
            }
        }
        joined
    });
    (0..coarse.len().saturating_sub(1))
        .filter(|&i| walked.as_ref().is_none_or(|j| j[i]))
        .filter(|&i| attractor_key(&coarse[i]) != attractor_key(&coarse[i + 1]))
        .filter(|&i| {
            coarse[i].summary.status == Status::Ok && coarse[i + 1].summary.status == Status::Ok
        })
        .collect()
}

/// Finds and names the bifurcation points of `problem` (see the module
/// documentation), on `engine` in `precision`.
pub fn locate(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
) -> Result<Located, EngineError> {
    let refine = match opts.refine {
        Some(p) => p,
        None => super::refine_precision(engine, precision, &problem.schedule)?,
    };
    let opts = &Options {
        refine: Some(refine),
        newton: if refine == precision {
            opts.newton
        } else {
            NewtonOptions::for_precision(refine)
        },
        ..*opts
    };
    let coarse = coarse_sweep(engine, precision, problem, opts)?;
    let eps = opts.tol.relative;
    let at = |c: &CoarseLane| BranchAt::new(c.value, c.floquet.clone(), eps);
    let changed = changed_intervals(&coarse, problem, opts);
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
    rounds += bisect(
        engine,
        precision,
        problem,
        opts,
        &mut branch,
        &mut attractor,
    )?;
    let mut points: Vec<BifurcationPoint> = branch.iter().map(BranchBisection::point).collect();
    points.extend(attractor.iter().map(AttractorBisection::point));
    Ok(Located {
        coarse,
        points: dedup(points),
        rounds,
    })
}

/// Halves every bracket until each is `relative` of its value: per round
/// one Floquet round for all branch bisections and one engine call for all
/// attractor bisections. Returns the rounds taken.
fn bisect(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    branch: &mut [BranchBisection],
    attractor: &mut [AttractorBisection],
) -> Result<u32, EngineError> {
    let mut rounds = 0;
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
            let mids = attractor_round(engine, precision, problem, opts, attractor, &active_attr)?;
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
    Ok(rounds)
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
