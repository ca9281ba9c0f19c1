//! Shards: a sweep's lanes cut into N contiguous ranges, one per machine
//! (`--shard i/N`), deterministic so that `merge` can check them.

use serde::{Deserialize, Serialize};
use std::ops::Range;

/// `i/N`: shard i (0-based) of N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard's index, 0 ..= count - 1.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s}: expected i/N with 0 <= i < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The lanes of this shard among `lanes`: deterministic contiguous ranges.
    pub fn lanes(&self, lanes: usize) -> Range<usize> {
        let (i, n) = (self.index as usize, self.count as usize);
        (i * lanes / n)..((i + 1) * lanes / n)
    }
}
