//! Sizes a run may have, checked before anything is allocated: what the
//! engines can address (the GPU indexes lanes with u32) and what the host
//! can hold of the per-lane arrays a sweep keeps for its whole length
//! (axis values, basin labels and summaries, plot layers, one chunk's
//! results). Each check names the limit and the largest request allowed.

use crate::classify::LaneSummary;
use crate::integrate::{LaneResult, Sample};

/// Most lanes one sweep may have: the GPU kernel's lane index (and its
/// lane offset and count uniforms) are u32, so lane u32::MAX - 1 is the last
/// one it can address.
pub const MAX_LANES: u64 = u32::MAX as u64;

/// Most periods a lane may run (transient + samples): the GPU kernel counts
/// periods in u32 and needs one value past the end.
pub const MAX_PERIODS: u64 = u32::MAX as u64 - 1;

/// Host bytes per lane of a 1-D sweep's axis, held for the whole sweep: the
/// value itself, and the GPU descriptor's copies of it (built as f64, then
/// as the lane float's bytes, then the device buffer, which a software
/// adapter keeps in host memory).
pub const AXIS_VALUE_BYTES: u64 = 32;

/// Host bytes per lane a basin map keeps until its labels are final, in
/// the worst case (every lane forced and unconverged, so the labeller keeps
/// its last 16 points): the label, the summary, and the pending points.
pub const BASIN_BYTES_PER_LANE: u64 =
    4 + size_of::<LaneSummary>() as u64 + 16 * 16 + 24 + size_of::<LaneSummary>() as u64 + 16;

/// Host bytes per lane of a regime map's PNG layers (period, stick
/// fraction, Lyapunov exponent as f64).
pub const REGIME_PLOT_BYTES_PER_LANE: u64 = 24;

/// Host bytes one finished lane holds while its chunk is written: the
/// result, its samples, and their rendered rows (about 80 bytes each).
pub fn result_bytes(samples: u32) -> u64 {
    size_of::<LaneResult>() as u64 + u64::from(samples) * (size_of::<Sample>() as u64 + 80)
}

/// Host memory one chunk's results may take unless asked otherwise
/// (`--max-memory`), MiB: thousands of lanes at the default 100 samples,
/// enough to keep an engine busy, few enough that progress moves.
pub const DEFAULT_CHUNK_MEMORY_MIB: u64 = 64;

/// Most lanes of a chunk sized from memory: past it a chunk only makes
/// progress reports coarser.
pub const MAX_CHUNK_LANES: u64 = 1 << 20;

/// Lanes per chunk whose results fit `mib` MiB of host memory, each lane
/// counted at [`result_bytes`] (its result, its samples and their rendered
/// rows: what the chunk loop holds while a chunk is written); at least one,
/// at most [`MAX_CHUNK_LANES`]. It does not count the engine's own buffers
/// (the GPU engine cuts its dispatches to fit the device by itself).
pub fn chunk_lanes_in(mib: u64, samples: u32) -> usize {
    (mib.saturating_mul(1 << 20) / result_bytes(samples)).clamp(1, MAX_CHUNK_LANES) as usize
}

/// Checks that one lane's results ([`max_samples_per_lane`]), then a chunk
/// of `chunk` of a sweep's `lanes` lanes, fit the host memory budget.
pub fn check_chunk(chunk: usize, lanes: usize, samples: u32) -> Result<(), SizeError> {
    let most = max_samples_per_lane();
    if u64::from(samples) > most {
        return Err(SizeError::Samples {
            samples,
            need: result_bytes(samples),
            have: host_memory_budget(),
            most,
        });
    }
    let held = chunk.min(lanes).max(1) as u64;
    check_host_bytes_held(
        &format!("a chunk of {held} lanes with --samples {samples}"),
        held,
        result_bytes(samples),
        "lanes",
        "held at once",
    )
}

/// Most sampled periods one lane may keep in host memory: its samples and
/// their rows must fit the budget on their own.
pub fn max_samples_per_lane() -> u64 {
    host_memory_budget().saturating_sub(size_of::<LaneResult>() as u64)
        / (size_of::<Sample>() as u64 + 80)
}

/// A request larger than an engine can address or the host can hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SizeError {
    /// More lanes than a sweep may have.
    #[error(
        "{what}: more than the {MAX_LANES} lanes a sweep may have (the GPU indexes lanes with u32); \
         allowed: 1..={MAX_LANES} lanes"
    )]
    Lanes {
        /// The flags that asked, with their values.
        what: String,
    },
    /// More periods than a lane may run.
    #[error(
        "{what}: {periods} periods per lane, more than the {MAX_PERIODS} the GPU's u32 period \
         counter holds; allowed: transient + samples <= {MAX_PERIODS}"
    )]
    Periods {
        /// The flags that asked.
        what: String,
        /// Transient + samples.
        periods: u64,
    },
    /// More samples than one lane's results can hold in host memory.
    #[error(
        "--samples {samples}: one lane's samples need about {} of host memory, more than the {} available; \
         allowed: --samples <= {most} here",
        human_bytes(*need),
        human_bytes(*have)
    )]
    Samples {
        /// Samples per lane asked for.
        samples: u32,
        /// Bytes of one lane's results.
        need: u64,
        /// The budget, bytes.
        have: u64,
        /// The most samples the budget holds.
        most: u64,
    },
    /// More host memory than is available.
    #[error(
        "{what}: {count} {unit} need about {} of host memory ({per} bytes each, {held}), \
         more than the {} available; allowed: at most {max} {unit} here",
        human_bytes(*need),
        human_bytes(*have)
    )]
    Memory {
        /// The flags that asked.
        what: String,
        /// How many items.
        count: u64,
        /// What an item is (`lanes`, `cells`).
        unit: &'static str,
        /// How long they are held (`held for the whole run`).
        held: &'static str,
        /// Bytes per item.
        per: u64,
        /// The total, bytes.
        need: u64,
        /// The budget, bytes.
        have: u64,
        /// The most items the budget holds.
        max: u64,
    },
}

/// The product of the axis lengths, if it is a lane count a sweep may have.
pub fn check_lanes(what: &str, dims: &[u64]) -> Result<u64, SizeError> {
    dims.iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .filter(|&n| n <= MAX_LANES)
        .ok_or_else(|| SizeError::Lanes {
            what: what.to_string(),
        })
}

/// Checks transient + samples against [`MAX_PERIODS`].
pub fn check_periods(what: &str, transient: u32, samples: u32) -> Result<(), SizeError> {
    let periods = u64::from(transient) + u64::from(samples);
    if periods > MAX_PERIODS {
        return Err(SizeError::Periods {
            what: what.to_string(),
            periods,
        });
    }
    Ok(())
}

/// Checks that `count` items of `per` bytes, held for the whole run, fit the
/// host memory budget ([`host_memory_budget`]).
pub fn check_host_bytes(
    what: &str,
    count: u64,
    per: u64,
    unit: &'static str,
) -> Result<(), SizeError> {
    check_host_bytes_held(what, count, per, unit, "held for the whole run")
}

/// [`check_host_bytes`] for items held `held` (`held at once`).
pub fn check_host_bytes_held(
    what: &str,
    count: u64,
    per: u64,
    unit: &'static str,
    held: &'static str,
) -> Result<(), SizeError> {
    let have = host_memory_budget();
    let need = count.saturating_mul(per.max(1));
    if need <= have {
        return Ok(());
    }
    Err(SizeError::Memory {
        what: what.to_string(),
        count,
        unit,
        held,
        per,
        need,
        have,
        max: have / per.max(1),
    })
}

/// The host memory a run may plan to hold: `SDSWEEP_HOST_MEMORY_MIB` when
/// set (a cluster job's share, or a test's), else what the kernel reports
/// available (`MemAvailable`, capped by a cgroup's `memory.max`), else 8 GiB.
pub fn host_memory_budget() -> u64 {
    if let Some(mib) = std::env::var("SDSWEEP_HOST_MEMORY_MIB")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
    {
        return mib.saturating_mul(1 << 20);
    }
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemAvailable:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map(|kib| kib.saturating_mul(1024));
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok());
    match (available, cgroup) {
        (Some(a), Some(c)) => a.min(c),
        (Some(a), None) => a,
        (None, Some(c)) => c,
        (None, None) => 8 << 30,
    }
}

/// `1.5 GiB` style.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_counts_past_u32_or_overflowing_are_refused() {
        assert_eq!(check_lanes("x", &[1000, 1000]), Ok(1_000_000));
        assert_eq!(check_lanes("x", &[MAX_LANES]), Ok(MAX_LANES));
        assert!(check_lanes("x", &[MAX_LANES + 1]).is_err());
        assert!(check_lanes("x", &[u64::MAX, 2]).is_err());
        assert!(check_lanes("x", &[1_000_000, 1_000_000]).is_err());
    }

    #[test]
    fn chunks_sized_from_memory_hold_their_results_in_the_budget() {
        for samples in [1, 100, 10_000] {
            let n = chunk_lanes_in(64, samples) as u64;
            assert!(n * result_bytes(samples) <= 64 << 20, "{samples}");
            assert!((n + 1) * result_bytes(samples) > 64 << 20 || n == MAX_CHUNK_LANES);
        }
        assert_eq!(chunk_lanes_in(1, 100_000_000), 1, "at least one lane");
        assert_eq!(chunk_lanes_in(u64::MAX, 1), MAX_CHUNK_LANES as usize);
    }

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(3 << 30), "3.0 GiB");
    }
}
