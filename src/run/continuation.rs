//! Continuation walks ([`Continuation`]) written as a sweep's rows: each
//! value's sample and summary rows, with the walk's direction, in lane
//! order (the parameter's order), although the walk's parallel runs reach
//! the values interleaved. A walk runs value by value, so it has no chunks
//! to keep: it runs without a run directory or shards.

use super::{LaneSink, RowDestination, RowSink, RunError};
use crate::engine::Selected;
use crate::integrate::LaneResult;
use crate::sweep::maps::Continuation;

/// Lanes of a continuation written (and, with multipliers, refined) in one
/// batch once they are next in lane order.
const FLUSH_LANES: usize = 4096;

/// The lanes of a walk held until every lane before them is in: the walk's
/// runs advance side by side (run k over its own stretch of values, a down
/// walk from its top), so a lane waits for the runs below it. Memory holds
/// the lanes not yet written: with R runs, up to (R - 1) / R of an up
/// walk's lanes, and all of a down walk's ([`write_continuation`] checks
/// the host has the memory for them before it starts). The
/// binary and the Python package both write walks through
/// [`write_continuation`], so their rows agree row for row.
pub struct InLaneOrder {
    held: Vec<Option<LaneResult>>,
    next: usize,
}

impl InLaneOrder {
    /// Nothing held yet, for a walk over `lanes` values.
    pub fn new(lanes: usize) -> Self {
        InLaneOrder {
            held: vec![None; lanes],
            next: 0,
        }
    }

    /// Holds lane `i`; moves every lane now next in order into `ready`.
    pub fn put(&mut self, i: usize, r: &LaneResult, ready: &mut Vec<(usize, LaneResult)>) {
        if let Some(slot) = self.held.get_mut(i) {
            *slot = Some(r.clone());
        }
        while let Some(r) = self.held.get_mut(self.next).and_then(Option::take) {
            ready.push((self.next, r));
            self.next += 1;
        }
    }
}

/// Walks `c` on `sel` into `w` (files or memory): every value's rows (and its samples into
/// `w.density`, if any) in lane order, written every few thousand lanes;
/// `advance(1)` after each value.
pub fn write_continuation<D: RowDestination>(
    c: &Continuation,
    sel: &Selected,
    w: &mut RowSink<D>,
    advance: &mut dyn FnMut(u64),
) -> Result<(), RunError> {
    // With multipliers, a batch of lanes is refined together (one Floquet
    // round for the batch, not per value).
    let refine = match w.rows.multipliers() {
        Some(tol) => Some((
            tol,
            crate::stability::refine_precision(sel.engine.as_ref(), sel.precision, &c.schedule)?,
        )),
        None => None,
    };
    // Lanes wait for the runs below them, so a walk may hold all of its
    // lanes at once (a down walk does): refused before it starts where
    // the host has not the memory for them.
    crate::sweep::limits::check_host_bytes_held(
        &format!("a continuation over {} values", c.values.len()),
        c.values.len() as u64,
        crate::sweep::limits::result_bytes(c.schedule.samples),
        "lanes",
        "held until the lanes before them are in",
    )
    .map_err(|e| RunError::Refused(Box::new(e)))?;
    let mut order = InLaneOrder::new(c.values.len());
    let mut ready: Vec<(usize, LaneResult)> = Vec::new();
    c.run(sel.engine.as_ref(), sel.precision, |i, r| {
        if let Some(d) = w.density.as_mut() {
            d.add_lane(c.values[i], r);
        }
        order.put(i, r, &mut ready);
        advance(1);
        if ready.len() >= FLUSH_LANES {
            write_ready(c, sel, w, refine, &mut ready)?;
            w.flush()?;
        }
        Ok::<(), RunError>(())
    })?;
    write_ready(c, sel, w, refine, &mut ready)?;
    debug_assert_eq!(order.next, c.values.len(), "every lane of the walk came in");
    w.flush()
}

/// Writes the ready lanes of a walk (with their orbits' Floquet data when
/// asked), in lane order, and empties `ready`.
fn write_ready<D: RowDestination>(
    c: &Continuation,
    sel: &Selected,
    w: &mut RowSink<D>,
    refine: Option<(crate::classify::PeriodTolerance, crate::sweep::Precision)>,
    ready: &mut Vec<(usize, LaneResult)>,
) -> Result<(), RunError> {
    let Some((tol, precision)) = refine else {
        for (i, r) in ready.drain(..) {
            w.rows.lane(&[c.values[i]], i, &r, Some(c.direction), None);
        }
        return Ok(());
    };
    // At most FLUSH_LANES orbits per Floquet round, however many lanes a
    // finished run released at once.
    for batch in ready.chunks(FLUSH_LANES) {
        let lanes: Vec<(crate::model::Params, &LaneResult)> = batch
            .iter()
            .map(|(i, r)| (c.base.with(c.param, c.values[*i]), r))
            .collect();
        let floquet = super::lanes_floquet(sel, &c.schedule, &lanes, &tol, precision)?;
        for ((i, r), f) in batch.iter().zip(&floquet) {
            w.rows
                .lane(&[c.values[*i]], *i, r, Some(c.direction), f.as_ref());
        }
    }
    ready.clear();
    Ok(())
}
