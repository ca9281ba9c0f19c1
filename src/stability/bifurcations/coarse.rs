//! The coarse sweep every search starts from.

use super::branch::scale;
use super::*;

/// Every value's lane from the start, or walked as a continuation.
fn coarse_results(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
) -> Result<Vec<LaneResult>, EngineError> {
    let n = problem.values.len();
    let Some(direction) = opts.continuation else {
        let spec = SweepSpec::one_param(
            problem.base,
            problem.start,
            problem.param,
            problem.values.clone(),
            problem.schedule,
        );
        return engine.run(&spec, 0..n, precision);
    };
    let mut out: Vec<Option<LaneResult>> = vec![None; n];
    problem
        .walk(direction, opts.runs)
        .run(engine, precision, |i, r| {
            out[i] = Some(r.clone());
            Ok::<(), EngineError>(())
        })?;
    Ok(out
        .into_iter()
        .map(|r| r.expect("the walk visits every value"))
        .collect())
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
    let results = coarse_results(engine, precision, problem, opts)?;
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
    let mut refined = refine(engine, precision, problem, opts, &seeds)?;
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
    let found = refine(engine, precision, problem, opts, &tried)?;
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
    let mut unsettled: Vec<usize> = tries
        .iter()
        .map(|(k, _)| *k)
        .filter(|&k| refined[k].is_none())
        .collect();
    unsettled.dedup();
    if !unsettled.is_empty() {
        let values = unsettled.iter().map(|&k| problem.values[k]).collect();
        let schedule = Schedule {
            transient: problem.schedule.transient.saturating_mul(3),
            ..problem.schedule
        };
        let spec = SweepSpec {
            starts: Some(
                unsettled
                    .iter()
                    .map(|&k| (results[k].final_state.x, results[k].final_state.y))
                    .collect(),
            ),
            ..SweepSpec::one_param(problem.base, problem.start, problem.param, values, schedule)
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
        let found = refine(engine, precision, problem, opts, &seeds)?;
        for (&k, f) in unsettled.iter().zip(found) {
            refined[k] = f;
        }
    }
    shortest_periods(engine, precision, problem, opts, &mut refined)?;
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

/// Orbits refined as p-orbits that are orbits of a shorter period q (an
/// f32 sweep's period-2 samples just below an f64 period doubling, refined
/// in f64) refined again as q-orbits, so that a lane's period is its
/// refined orbit's.
fn shortest_periods(
    engine: &(dyn LaneEngine + Send + Sync),
    precision: Precision,
    problem: &Problem,
    opts: &Options,
    refined: &mut [Option<Floquet>],
) -> Result<(), EngineError> {
    let again: Vec<(usize, Seed)> = refined
        .iter()
        .enumerate()
        .filter_map(|(k, f)| {
            let f = f.as_ref().filter(|f| f.converged)?;
            let q = f.least_period(opts.tol.relative * scale(f.point));
            (q < f.period).then_some((
                k,
                Seed {
                    params: problem.params_at(problem.values[k]),
                    point: f.point,
                    mode: f.mode,
                    period: q,
                },
            ))
        })
        .collect();
    if again.is_empty() {
        return Ok(());
    }
    let seeds: Vec<Seed> = again.iter().map(|(_, s)| *s).collect();
    let found = refine(engine, precision, problem, opts, &seeds)?;
    for ((k, _), f) in again.iter().zip(found) {
        refined[*k] = f;
    }
    Ok(())
}

impl CoarseLane {
    /// The period of the lane's attractor: its refined orbit's, or its
    /// summary's where none was refined (0: none found).
    pub fn period(&self) -> u32 {
        self.floquet
            .as_ref()
            .map_or(self.summary.period, |f| f.period)
    }
}

/// The attractor's description two neighbours are compared by.
pub(super) fn attractor_key(c: &CoarseLane) -> (Status, u32, Option<Vec<Mode>>) {
    (
        c.summary.status,
        c.period(),
        c.floquet
            .as_ref()
            .map(|f| cyclic_sequence(&f.sequence.modes)),
    )
}
