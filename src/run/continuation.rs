//! Continuation walks ([`Continuation`]) written as a sweep's rows: each
//! value's sample and summary rows, with the walk's direction, as the walk
//! reaches it. A walk runs value by value, so it has no chunks to keep: it
//! runs without a run directory or shards.

use super::{RunError, SweepWriter};
use crate::engine::Selected;
use crate::sweep::maps::Continuation;

/// Lanes of a continuation whose rows are buffered before they are written:
/// memory stays bounded by one batch of lanes, not the whole walk.
const FLUSH_LANES: usize = 4096;

/// Walks `c` on `sel` into `w`: every value's rows (and its samples into
/// `w.density`, if any) as they come, written every few thousand lanes;
/// `advance(1)` after each value.
pub fn write_continuation(
    c: &Continuation,
    sel: &Selected,
    w: &mut SweepWriter,
    advance: &mut dyn FnMut(u64),
) -> Result<(), RunError> {
    let mut buffered = 0usize;
    c.run(sel.engine.as_ref(), sel.precision, |i, r| {
        if let Some(d) = w.density.as_mut() {
            d.add_lane(c.values[i], r);
        }
        w.lane(&[c.values[i]], i, r, Some(c.direction), None);
        advance(1);
        buffered += 1;
        if buffered >= FLUSH_LANES {
            buffered = 0;
            w.flush()?;
        }
        Ok::<(), RunError>(())
    })?;
    w.flush()
}
