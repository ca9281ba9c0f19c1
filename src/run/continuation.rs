//! Continuation walks ([`Continuation`]) written as a sweep's rows: each
//! value's sample and summary rows, with the walk's direction, as the walk
//! reaches it. A walk runs value by value, so it has no chunks to keep: it
//! runs without a run directory or shards.

use super::{LaneSink, RowDestination, RowSink, RunError};
use crate::engine::Selected;
use crate::integrate::LaneResult;
use crate::sweep::maps::Continuation;

/// Lanes of a continuation whose rows are buffered before they are written:
/// memory stays bounded by one batch of lanes, not the whole walk.
const FLUSH_LANES: usize = 4096;

/// Walks `c` on `sel` into `w` (files or memory): every value's rows (and its samples into
/// `w.density`, if any) as they come, written every few thousand lanes;
/// `advance(1)` after each value.
pub fn write_continuation<D: RowDestination>(
    c: &Continuation,
    sel: &Selected,
    w: &mut RowSink<D>,
    advance: &mut dyn FnMut(u64),
) -> Result<(), RunError> {
    let mut buffered = 0usize;
    // With multipliers, a batch of lanes is held until its orbits are
    // refined together (one Floquet round for the batch, not per value).
    let refine = match w.rows.multipliers() {
        Some(tol) => Some((
            tol,
            crate::stability::refine_precision(sel.engine.as_ref(), sel.precision, &c.schedule)?,
        )),
        None => None,
    };
    let mut held: Vec<(usize, LaneResult)> = Vec::new();
    c.run(sel.engine.as_ref(), sel.precision, |i, r| {
        if let Some(d) = w.density.as_mut() {
            d.add_lane(c.values[i], r);
        }
        match refine {
            Some(_) => held.push((i, r.clone())),
            None => w.rows.lane(&[c.values[i]], i, r, Some(c.direction), None),
        }
        advance(1);
        buffered += 1;
        if buffered >= FLUSH_LANES {
            buffered = 0;
            write_held(c, sel, w, refine, &mut held)?;
            w.flush()?;
        }
        Ok::<(), RunError>(())
    })?;
    write_held(c, sel, w, refine, &mut held)?;
    w.flush()
}

/// Writes the held lanes of a walk with their orbits' Floquet data, in the
/// order the walk reached them, and empties `held`.
fn write_held<D: RowDestination>(
    c: &Continuation,
    sel: &Selected,
    w: &mut RowSink<D>,
    refine: Option<(crate::classify::PeriodTolerance, crate::sweep::Precision)>,
    held: &mut Vec<(usize, LaneResult)>,
) -> Result<(), RunError> {
    let Some((tol, precision)) = refine else {
        return Ok(());
    };
    let lanes: Vec<(crate::model::Params, &LaneResult)> = held
        .iter()
        .map(|(i, r)| (c.base.with(c.param, c.values[*i]), r))
        .collect();
    let floquet = super::lanes_floquet(sel, &c.schedule, &lanes, &tol, precision)?;
    for ((i, r), f) in held.iter().zip(&floquet) {
        w.rows
            .lane(&[c.values[*i]], *i, r, Some(c.direction), f.as_ref());
    }
    held.clear();
    Ok(())
}
