//! Turns a lane's Poincaré samples and time shares into its summary: the
//! period of the sampled orbit, stick and above-belt fractions, stick
//! episodes per period, status.

pub mod labels;

use crate::integrate::{LaneResult, LaneStats, Sample, Status};
use serde::{Deserialize, Serialize};

/// Largest period searched by default.
pub const DEFAULT_P_MAX: u32 = 64;

/// Tolerances for deciding that two samples are the same point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodTolerance {
    /// Relative to the orbit's size (the largest |x|, |x'| among the samples,
    /// at least 1).
    pub relative: f64,
    /// Largest period searched.
    pub p_max: u32,
}

impl PeriodTolerance {
    /// The tolerance that suits a precision: f64 lanes settle to ~1e-12, f32
    /// lanes to ~1e-6; the tolerance sits well above both and well below the
    /// splitting of a period-doubled orbit a sweep can resolve.
    pub fn for_precision(f32_lanes: bool) -> Self {
        PeriodTolerance {
            relative: if f32_lanes { 2e-4 } else { 1e-6 },
            p_max: DEFAULT_P_MAX,
        }
    }
}

impl Default for PeriodTolerance {
    fn default() -> Self {
        Self::for_precision(false)
    }
}

/// The smallest p <= p_max for which every sample repeats p samples later
/// within the tolerance (max norm over x, x'), using all the samples given;
/// 0 when none does (chaotic, quasi-periodic or longer than p_max), or when
/// there are fewer than 2p samples to check p against.
pub fn period(samples: &[Sample], tol: &PeriodTolerance) -> u32 {
    let n = samples.len();
    let scale = samples
        .iter()
        .fold(1.0f64, |m, s| m.max(s.x.abs()).max(s.y.abs()));
    let eps = tol.relative * scale;
    let same = |a: &Sample, b: &Sample| (a.x - b.x).abs() <= eps && (a.y - b.y).abs() <= eps;
    (1..=tol.p_max)
        .take_while(|&p| 2 * p as usize <= n)
        .find(|&p| {
            let p = p as usize;
            (0..n - p).all(|i| same(&samples[i], &samples[i + p]))
        })
        .unwrap_or(0)
}

/// One lane's summary, the row of the summary CSV.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaneSummary {
    /// Period of the sampled orbit, 0 = none found up to p_max.
    pub period: u32,
    /// Time stuck over time sampled.
    pub stick_fraction: f64,
    /// Time with x' > v0 over time sampled.
    pub above_fraction: f64,
    /// Entries into stick per sampled period.
    pub stick_episodes: f64,
    /// How the lane ended.
    pub status: Status,
}

impl LaneSummary {
    /// Summarises a lane from its samples and stats.
    pub fn new(
        samples: &[Sample],
        stats: &LaneStats,
        status: Status,
        sampled_periods: u32,
        tol: &PeriodTolerance,
    ) -> Self {
        let ok = status == Status::Ok;
        let p = if ok { period(samples, tol) } else { 0 };
        Self::with_period(p, stats, status, sampled_periods)
    }

    /// Summarises a lane whose period is already known (`period`, found as
    /// [`period`] finds it; 0 for a lane that did not end ok), from its
    /// stats: what [`LaneSummary::new`] gives, for a classifier that ran
    /// elsewhere (the GPU's classify pass).
    pub fn with_period(
        period: u32,
        stats: &LaneStats,
        status: Status,
        sampled_periods: u32,
    ) -> Self {
        LaneSummary {
            period,
            stick_fraction: stats.stick_fraction(),
            above_fraction: stats.above_fraction(),
            stick_episodes: if sampled_periods > 0 {
                stats.stick_episodes as f64 / f64::from(sampled_periods)
            } else {
                0.0
            },
            status,
        }
    }

    /// Whether the sampled orbit sticks at all.
    pub fn sticks(&self) -> bool {
        self.stick_fraction > 0.0
    }
}

impl LaneResult {
    /// This lane's [`LaneSummary`]: its period found with `tol`, its stick
    /// and above-belt fractions, and its stick episodes per sampled period
    /// over `sampled_periods` (the schedule's `samples`, even when the lane
    /// stopped early).
    ///
    /// It lives here, not in `integrate`, so that the reference integrator
    /// does not depend on the classifier.
    pub fn summary(&self, sampled_periods: u32, tol: &PeriodTolerance) -> LaneSummary {
        LaneSummary::new(
            &self.samples,
            &self.stats,
            self.status(),
            sampled_periods,
            tol,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mode;

    fn samples(xs: &[f64]) -> Vec<Sample> {
        xs.iter()
            .enumerate()
            .map(|(k, &x)| Sample {
                k: k as u64,
                x,
                y: 0.0,
                mode: Mode::SlipMinus,
            })
            .collect()
    }

    #[test]
    fn period_two_is_found_and_not_one() {
        let s = samples(&[0.1, 0.5, 0.1, 0.5, 0.1, 0.5, 0.1, 0.5]);
        assert_eq!(period(&s, &PeriodTolerance::default()), 2);
    }

    #[test]
    fn aperiodic_samples_give_zero() {
        let xs: Vec<f64> = (0..200).map(|i| ((i * i) as f64 * 0.37).sin()).collect();
        assert_eq!(period(&samples(&xs), &PeriodTolerance::default()), 0);
    }

    #[test]
    fn lane_result_summary_is_the_summary_of_its_parts() {
        use crate::integrate::{LaneState, Schedule, run_lane};
        use crate::model::Params;
        let p = Params::fig12(0.35);
        let sched = Schedule::new(250, 200, 32);
        let r = run_lane(&p, &sched, LaneState::start(&p, 0.12, 0.01), false);
        let tol = PeriodTolerance::default();
        let s = r.summary(sched.samples, &tol);
        let parts = LaneSummary::new(&r.samples, &r.stats, r.status(), sched.samples, &tol);
        assert_eq!(s, parts);
        assert_eq!(s.status, Status::Ok);
        assert!(s.stick_episodes.is_finite() && s.period > 0, "{s:?}");
    }

    #[test]
    fn too_few_samples_cannot_prove_a_period() {
        let s = samples(&[0.1, 0.5, 0.1]);
        assert_eq!(period(&s, &PeriodTolerance::default()), 0);
    }
}
