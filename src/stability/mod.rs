//! Stability of periodic lanes: the Floquet multipliers of a period-p orbit
//! of the stroboscopic map, across stick-slip switches, and the orbit point
//! refined by Newton on P^p(z) = z.
//!
//! The Jacobian of P^p at z comes from a *Floquet pass*: two lanes start at
//! z with tangent starts e1 and e2 and run p periods, carrying their tangents
//! through the variational equations within each mode and the saltation
//! matrix of every switch (crossing x' = v0, entering stick, breaking away;
//! [`crate::integrate::Stepper::step_with_tangent`]). The two final tangents
//! are the columns of the monodromy matrix M. Both lanes run on the engine
//! the sweep ran on (the GPU or the CPU reference), many orbits at once, so
//! that a Newton iteration of a whole sweep is one engine call per period
//! present.
//!
//! A point on the stick surface (mode `Stick`, x' = v0 to the bit) is held
//! there by the sliding flow: a perturbation of x' sticks again at once, so
//! the second tangent start is 0 there (the Jacobian of the flow at a stuck
//! state is diag(1, 0)) and an orbit with a stick phase has a multiplier 0.

pub mod bifurcations;

use crate::integrate::{LaneResult, LaneState, ModeSequence, Schedule, Status};
use crate::model::{Mode, Param, Params};
use crate::sweep::{EngineError, LaneEngine, Precision, SweepSpec};
use serde::{Deserialize, Serialize};

/// A periodic orbit to refine: a lane's parameters, a point of its orbit
/// at a sampling instant (phase 0; a Poincaré sample) and its period in
/// sampling periods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed {
    /// The lane's parameters.
    pub params: Params,
    /// (x, x') at phase 0.
    pub point: (f64, f64),
    /// The lane's mode there.
    pub mode: Mode,
    /// The period p >= 1 of the orbit in sampling periods.
    pub period: u32,
}

impl Seed {
    /// The seed a lane gives: its last sample, with `period` (as its
    /// summary found it); period 0, no orbit to refine, for a lane that
    /// left the domain or took no sample.
    pub fn of_lane(params: Params, r: &LaneResult, period: u32) -> Seed {
        let last = r.samples.last();
        let usable = r.status() == Status::Ok && last.is_some();
        Seed {
            params,
            point: last.map_or((0.0, 0.0), |l| (l.x, l.y)),
            mode: last.map_or(Mode::SlipMinus, |l| l.mode),
            period: if usable { period } else { 0 },
        }
    }
}

/// How Newton refines an orbit point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NewtonOptions {
    /// Most Floquet passes (each one Newton step, the last one the
    /// multipliers' own).
    pub max_passes: u32,
    /// Converged once |P^p(z) - z| (max norm) is at most this.
    pub tolerance: f64,
    /// A step longer than this (max norm) is cut to it: far from the
    /// orbit the linearisation does not hold.
    pub max_step: f64,
}

impl NewtonOptions {
    /// The options that suit the lane float: f64 lanes reach a residual
    /// of a few 1e-13 on the Fig. 12 orbits, f32 lanes a few 1e-7.
    pub fn for_precision(precision: Precision) -> Self {
        NewtonOptions {
            max_passes: 8,
            tolerance: match precision {
                Precision::F64 => 1e-10,
                Precision::F32 => 2e-5,
            },
            max_step: 0.05,
        }
    }
}

/// A Floquet multiplier, a complex number.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Multiplier {
    /// |m|.
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// The stability of one periodic orbit.
#[derive(Clone, Debug, PartialEq)]
pub struct Floquet {
    /// The orbit point where M was taken: the Newton-refined point, or the
    /// last one tried when Newton did not converge.
    pub point: (f64, f64),
    /// The mode there.
    pub mode: Mode,
    /// The period p in sampling periods.
    pub period: u32,
    /// The Jacobian of P^p at `point`, rows (d x, d x') by columns (x, x').
    pub monodromy: [[f64; 2]; 2],
    /// The eigenvalues of `monodromy`, the smaller modulus first.
    pub multipliers: [Multiplier; 2],
    /// Whether |P^p(point) - point| reached the tolerance.
    pub converged: bool,
    /// |P^p(point) - point|, max norm.
    pub residual: f64,
    /// Floquet passes taken.
    pub passes: u32,
    /// The modes of one period of the orbit (p sampling periods) from
    /// `point`: its stick and slip phases in order.
    pub sequence: ModeSequence,
    /// The orbit's points at the sampling instants: P(z), ..., P^p(z).
    pub orbit: Vec<(f64, f64)>,
}

impl Floquet {
    /// The smallest q dividing p for which P^q(z) is z within `eps`
    /// (max norm): p for an orbit of least period p, less for a p-orbit
    /// that collapsed onto a shorter one.
    pub fn least_period(&self, eps: f64) -> u32 {
        let z = self.point;
        (1..=self.period)
            .filter(|q| self.period.is_multiple_of(*q))
            .find(|&q| {
                self.orbit
                    .get(q as usize - 1)
                    .is_some_and(|o| (o.0 - z.0).abs() <= eps && (o.1 - z.1).abs() <= eps)
            })
            .unwrap_or(self.period)
    }

    /// The dominant multiplier as one number: its real value where it is
    /// real (signed, so a period doubling shows as -1), its modulus where
    /// the pair is complex.
    pub fn dominant(&self) -> f64 {
        let m = self.multipliers[1];
        if m.im == 0.0 { m.re } else { m.modulus() }
    }

    /// The largest multiplier modulus.
    pub fn mult_max(&self) -> f64 {
        self.multipliers[1].modulus()
    }

    /// det M, the product of the multipliers.
    pub fn det(&self) -> f64 {
        let m = &self.monodromy;
        m[0][0] * m[1][1] - m[0][1] * m[1][0]
    }
}

/// The eigenvalues of a real 2x2 matrix, the smaller modulus first.
pub fn eigenvalues(m: &[[f64; 2]; 2]) -> [Multiplier; 2] {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let half = 0.5 * tr;
    // Discriminant from the entries, (a - d)^2 / 4 + b c: no cancellation
    // of tr^2 / 4 against det where the eigenvalues are close.
    let diff = 0.5 * (m[0][0] - m[1][1]);
    let disc = diff * diff + m[0][1] * m[1][0];
    let mut pair = if disc >= 0.0 {
        let r = disc.sqrt();
        // The larger root without cancellation, the other from det.
        let big = if half >= 0.0 { half + r } else { half - r };
        let small = if big != 0.0 { det / big } else { half - r };
        [
            Multiplier { re: small, im: 0.0 },
            Multiplier { re: big, im: 0.0 },
        ]
    } else {
        let r = (-disc).sqrt();
        [
            Multiplier { re: half, im: -r },
            Multiplier { re: half, im: r },
        ]
    };
    if pair[0].modulus() > pair[1].modulus() {
        pair.swap(0, 1);
    }
    pair
}

/// The lane float's value of `v` (f32 lanes start from f32 points).
fn in_lane_float(v: f64, precision: Precision) -> f64 {
    match precision {
        Precision::F64 => v,
        Precision::F32 => v as f32 as f64,
    }
}

/// What one Floquet pass gives at a point.
struct Pass {
    image: (f64, f64),
    orbit: Vec<(f64, f64)>,
    monodromy: [[f64; 2]; 2],
    sequence: ModeSequence,
}

/// A point of the search: where it is, its mode as the start rule decides
/// it, and the tangent starts there.
fn start_of(params: &Params, point: (f64, f64)) -> (LaneState, [[f64; 2]; 2]) {
    let s = LaneState::start(params, point.0, point.1);
    let second = if s.mode == Mode::Stick {
        [0.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    (s, [[1.0, 0.0], second])
}

/// Runs one Floquet pass for each `(params, point)` of one period `p`, on
/// `engine`: two lanes per point, tangent starts e1 and e2 (e2 = 0 on the
/// stick surface), p sampled periods from phase 0.
fn floquet_pass(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    schedule: &Schedule,
    period: u32,
    points: &[(Params, (f64, f64))],
) -> Result<Vec<Option<Pass>>, EngineError> {
    let mut out: Vec<Option<Pass>> = Vec::with_capacity(points.len());
    out.resize_with(points.len(), || None);
    // Lanes of one spec share every parameter but one (the axis), so the
    // points are run in groups of equal other parameters.
    let axis = varying_param(points.iter().map(|(p, _)| p));
    let mut groups: Vec<(Params, Vec<usize>)> = Vec::new();
    for (i, (p, _)) in points.iter().enumerate() {
        let key = p.with(axis, 0.0);
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    let sched = Schedule {
        transient: 0,
        samples: period,
        ..*schedule
    };
    for (base, members) in groups {
        let mut values = Vec::with_capacity(2 * members.len());
        let mut starts = Vec::with_capacity(2 * members.len());
        let mut tangents = Vec::with_capacity(2 * members.len());
        for &i in &members {
            let (p, z) = &points[i];
            let (_, t) = start_of(p, *z);
            for tangent in t {
                values.push(p.get(axis));
                starts.push(*z);
                tangents.push(tangent);
            }
        }
        let spec = SweepSpec {
            starts: Some(starts),
            lyapunov: true,
            tangents: Some(tangents),
            ..SweepSpec::one_param(base, (0.0, 0.0), axis, values, sched)
        };
        let results = engine.run(&spec, 0..spec.lanes(), precision)?;
        for (k, &i) in members.iter().enumerate() {
            out[i] = pass_of(&points[i].0, &results[2 * k], &results[2 * k + 1], period);
        }
    }
    Ok(out)
}

/// The parameter that differs between `params` (f where none does).
fn varying_param<'a>(mut params: impl Iterator<Item = &'a Params>) -> Param {
    let Some(first) = params.next() else {
        return Param::F;
    };
    let mut varies = [false; 8];
    for p in params {
        for (i, q) in Param::ALL.iter().enumerate() {
            varies[i] |= p.get(*q).to_bits() != first.get(*q).to_bits();
        }
    }
    Param::ALL
        .iter()
        .zip(varies)
        .find(|(_, v)| *v)
        .map_or(Param::F, |(q, _)| *q)
}

/// The pass of one point from its two lanes (None when a lane left the
/// domain or did not end p periods later). An image on the stick surface
/// has x' = v0 as the start rule reads it (f64), whatever the lane float.
fn pass_of(params: &Params, a: &LaneResult, b: &LaneResult, period: u32) -> Option<Pass> {
    let ok = |r: &LaneResult| r.status() == Status::Ok && r.samples.len() == period as usize;
    if !(ok(a) && ok(b)) {
        return None;
    }
    let (ta, tb) = (a.tangent?, b.tangent?);
    let (ca, cb) = (ta.vector(), tb.vector());
    let end = a.final_state;
    let y = if end.mode == Mode::Stick {
        params.v0
    } else {
        end.y
    };
    Some(Pass {
        image: (end.x, y),
        orbit: a.samples.iter().map(|s| (s.x, s.y)).collect(),
        monodromy: [[ca[0], cb[0]], [ca[1], cb[1]]],
        sequence: a.sequence.clone().unwrap_or_default(),
    })
}

/// The Newton step from z: dz = -(M - I)^-1 (P^p(z) - z), cut to
/// `max_step`; None where M - I is singular.
fn newton_step(m: &[[f64; 2]; 2], r: (f64, f64), max_step: f64) -> Option<(f64, f64)> {
    let (a, b, c, d) = (m[0][0] - 1.0, m[0][1], m[1][0], m[1][1] - 1.0);
    let det = a * d - b * c;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let dx = -(d * r.0 - b * r.1) / det;
    let dy = -(-c * r.0 + a * r.1) / det;
    let len = dx.abs().max(dy.abs());
    let scale = if len > max_step { max_step / len } else { 1.0 };
    Some((dx * scale, dy * scale))
}

/// The lane float orbits are refined in on `engine` for a sweep in
/// `precision`: f64 where the engine runs it (a one-lane probe, for an f32
/// sweep), else `precision`. An f32 sweep's samples seed Newton; the orbit
/// found and its multipliers are then the f64 map's, those of the exact
/// orbit to the bracket, where f32 refinement would leave f32 rounding in
/// them (on lavapipe 98.4% of a 2000-lane sweep's periodic lanes within
/// 1e-4 of the f64 multipliers, the worst 2.1e-3, and a period doubling
/// moved by 6e-4). The refinement is a few passes of p periods per orbit,
/// a small share of the sweep that found it.
pub fn refine_precision(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    schedule: &Schedule,
) -> Result<Precision, EngineError> {
    if precision == Precision::F64 {
        return Ok(precision);
    }
    let probe = SweepSpec::one_param(
        Params::default(),
        (0.12, 0.01),
        Param::F,
        vec![0.0],
        Schedule {
            transient: 0,
            samples: 1,
            ..*schedule
        },
    );
    match engine.run(&probe, 0..1, Precision::F64) {
        Ok(_) => Ok(Precision::F64),
        Err(EngineError::Precision(..)) => Ok(precision),
        Err(e) => Err(e),
    }
}

/// The Floquet multipliers of every seed's orbit, each point first refined
/// by Newton on P^p(z) = z, on `engine` in `precision` at the steps per
/// period (and user period) of `schedule`. Every iteration is one engine
/// call per period present (per group of equal other parameters), all
/// unconverged seeds of that period together. A seed whose pass leaves the
/// domain gets None.
pub fn floquet(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    schedule: &Schedule,
    seeds: &[Seed],
    opts: &NewtonOptions,
) -> Result<Vec<Option<Floquet>>, EngineError> {
    struct Search {
        point: (f64, f64),
        best: Option<Floquet>,
        done: bool,
    }
    let mut searches: Vec<Search> = seeds
        .iter()
        .map(|s| {
            let mut point = (
                in_lane_float(s.point.0, precision),
                in_lane_float(s.point.1, precision),
            );
            if s.mode == Mode::Stick {
                // On the surface to the bit, in f64 as the start rule reads it.
                point.1 = s.params.v0;
            }
            Search {
                point,
                best: None,
                done: s.period == 0,
            }
        })
        .collect();
    let mut periods: Vec<u32> = seeds.iter().map(|s| s.period).filter(|&p| p > 0).collect();
    periods.sort_unstable();
    periods.dedup();
    for pass in 1..=opts.max_passes.max(1) {
        for &p in &periods {
            let active: Vec<usize> = (0..seeds.len())
                .filter(|&i| seeds[i].period == p && !searches[i].done)
                .collect();
            if active.is_empty() {
                continue;
            }
            let points: Vec<(Params, (f64, f64))> = active
                .iter()
                .map(|&i| (seeds[i].params, searches[i].point))
                .collect();
            let passes = floquet_pass(engine, precision, schedule, p, &points)?;
            for (&i, result) in active.iter().zip(passes) {
                let s = &mut searches[i];
                let Some(res) = result else {
                    s.done = true;
                    continue;
                };
                let z = s.point;
                let r = (res.image.0 - z.0, res.image.1 - z.1);
                let residual = r.0.abs().max(r.1.abs());
                let converged = residual <= opts.tolerance;
                let better = s.best.as_ref().is_none_or(|b| residual < b.residual);
                if better || converged {
                    s.best = Some(Floquet {
                        point: z,
                        mode: start_of(&seeds[i].params, z).0.mode,
                        period: p,
                        monodromy: res.monodromy,
                        multipliers: eigenvalues(&res.monodromy),
                        converged,
                        residual,
                        passes: pass,
                        sequence: res.sequence,
                        orbit: res.orbit,
                    });
                }
                if let Some(b) = s.best.as_mut() {
                    b.passes = pass;
                }
                if converged || pass == opts.max_passes {
                    s.done = true;
                    continue;
                }
                match newton_step(&res.monodromy, r, opts.max_step) {
                    Some((dx, dy)) => {
                        let mut next = (
                            in_lane_float(z.0 + dx, precision),
                            in_lane_float(z.1 + dy, precision),
                        );
                        if start_of(&seeds[i].params, z).0.mode == Mode::Stick && dy == 0.0 {
                            next.1 = seeds[i].params.v0;
                        }
                        if next == z {
                            // The step is below the lane float's resolution.
                            s.done = true;
                        }
                        s.point = next;
                    }
                    None => s.done = true,
                }
            }
        }
        if searches.iter().all(|s| s.done) {
            break;
        }
    }
    Ok(searches.into_iter().map(|s| s.best).collect())
}
