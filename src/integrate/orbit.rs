//! A long dense orbit with bounded memory: the reference integrator run in
//! segments of whole periods, each continued from the last one's final
//! state (the state carries the time, so the points are those of one run),
//! every trajectory point handed on as it is made.

use super::{LaneState, Schedule, Status, TrajectoryPoint, run_lane};
use crate::model::Params;

/// Periods of an orbit integrated at a time: about 64k trajectory points a
/// segment, so memory stays bounded however long the orbit.
fn segment_periods(steps_per_period: u32) -> u64 {
    u64::from((65_536 / steps_per_period.max(1)).max(1))
}

/// Integrates `sched`'s periods (transient and samples: the whole orbit)
/// from `state`, densely, calling `each` with every trajectory point of
/// time t >= `t_from` in time order; stops early where the lane leaves the
/// model's domain. Returns the final state.
pub fn dense_orbit<E>(
    p: &Params,
    sched: &Schedule,
    mut state: LaneState,
    t_from: f64,
    mut each: impl FnMut(&TrajectoryPoint) -> Result<(), E>,
) -> Result<LaneState, E> {
    let total = sched.total_periods();
    let segment = segment_periods(sched.steps_per_period);
    let mut done = 0u64;
    while done < total && state.status == Status::Ok {
        let n = segment.min(total - done);
        let seg = Schedule {
            transient: 0,
            samples: n as u32,
            ..*sched
        };
        let r = run_lane(p, &seg, state, true);
        // Each segment starts with the point the previous one ended on.
        let skip = usize::from(done > 0);
        for pt in r
            .trajectory
            .iter()
            .flatten()
            .skip(skip)
            .filter(|pt| pt.t >= t_from)
        {
            each(pt)?;
        }
        state = r.final_state;
        done += n;
    }
    Ok(state)
}
