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
pub(super) fn attractor_key(c: &CoarseLane) -> (Status, u32, Option<Vec<Mode>>) {
    (
        c.summary.status,
        c.period(),
        c.floquet
            .as_ref()
            .map(|f| cyclic_sequence(&f.sequence.modes)),
    )
}
