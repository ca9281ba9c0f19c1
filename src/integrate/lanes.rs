//! Lanes run to the end of their schedule: one lane ([`run_lane`]), or
//! many on one thread, interleaved so that one core overlaps their
//! dependent sqrt and divide chains ([`run_lanes`], [`run_lanes_in`] for
//! f32 lanes); a lane's samples, time shares, tangent growth and stick
//! segments are gathered as it steps.

use super::*;

/// Runs one lane from `start` for the whole schedule: `transient` periods,
/// then `samples` sampled periods. With `trajectory` the dense path (every
/// step boundary and every event) is kept too.
pub fn run_lane(p: &Params, sched: &Schedule, start: LaneState, trajectory: bool) -> LaneResult {
    Stepper::new(p, sched).run(
        start,
        LaneOptions {
            trajectory,
            ..LaneOptions::default()
        },
    )
}

/// Lanes stepped in lock-step groups of this size by [`run_lanes`]: the
/// RK4 stages of one lane form a chain of dependent sqrt and divide
/// latencies; interleaving independent lanes lets the core overlap them.
pub const INTERLEAVE: usize = 8;

/// Runs many lanes on this thread, each with its own parameters and start,
/// interleaving them [`INTERLEAVE`] at a time. Same results as [`run_lane`]
/// on each, bit for bit.
pub fn run_lanes(
    lanes: &[(Params, LaneState)],
    sched: &Schedule,
    opts: LaneOptions,
) -> Vec<LaneResult> {
    run_lanes_in::<f64>(lanes, sched, opts)
}

/// [`run_lanes_in`] for a Floquet pass: each lane carries its own tangent
/// start (given with it, not [`TANGENT_START`]) and reports its final
/// tangent ([`LaneResult::tangent`]) and the modes it went through
/// ([`LaneResult::sequence`]).
pub fn run_tangent_lanes_in<R: Real>(
    lanes: &[(Params, LaneState)],
    tangents: &[[f64; 2]],
    sched: &Schedule,
) -> Vec<LaneResult> {
    assert_eq!(lanes.len(), tangents.len(), "one tangent start per lane");
    let opts = LaneOptions {
        lyapunov: true,
        sequence: true,
        ..LaneOptions::default()
    };
    run_lanes_dispatch::<R>(lanes, Some(tangents), sched, opts)
}

/// [`run_lanes`] with the lanes computing in the lane float `R`
/// (`run_lanes_in::<f32>`: f32 lanes on the CPU). Parameters and starts are
/// rounded to `R` once per lane; the results are f64.
pub fn run_lanes_in<R: Real>(
    lanes: &[(Params, LaneState)],
    sched: &Schedule,
    opts: LaneOptions,
) -> Vec<LaneResult> {
    run_lanes_dispatch::<R>(lanes, None, sched, opts)
}

/// The AVX2 build of the lane loop where the CPU has it, else the generic one.
fn run_lanes_dispatch<R: Real>(
    lanes: &[(Params, LaneState)],
    tangents: Option<&[[f64; 2]]>,
    sched: &Schedule,
    opts: LaneOptions,
) -> Vec<LaneResult> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features the clone is compiled for.
            return unsafe { run_lanes_avx2::<R>(lanes, tangents, sched, opts) };
        }
    }
    run_lanes_generic::<R>(lanes, tangents, sched, opts)
}

/// [`run_lanes_generic`] compiled for AVX2 (VEX encoding, better scheduling
/// of the sqrt/divide chains; no FMA contraction, so results are the same
/// bits as the generic build).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_lanes_avx2<R: Real>(
    lanes: &[(Params, LaneState)],
    tangents: Option<&[[f64; 2]]>,
    sched: &Schedule,
    opts: LaneOptions,
) -> Vec<LaneResult> {
    run_lanes_generic::<R>(lanes, tangents, sched, opts)
}

#[inline(always)]
fn run_lanes_generic<R: Real>(
    lanes: &[(Params, LaneState)],
    tangents: Option<&[[f64; 2]]>,
    sched: &Schedule,
    opts: LaneOptions,
) -> Vec<LaneResult> {
    let mut out = Vec::with_capacity(lanes.len());
    for (g, group) in lanes.chunks(INTERLEAVE).enumerate() {
        let steppers: Vec<Stepper<R>> = group
            .iter()
            .map(|(p, _)| Stepper::with_lane_float(p, sched))
            .collect();
        let mut runs: Vec<LaneRun<R>> = steppers
            .iter()
            .zip(group)
            .enumerate()
            .map(|(i, (st, (_, start)))| {
                let tangent = tangents.map(|t| t[g * INTERLEAVE + i]);
                LaneRun::new(st, *start, opts, tangent)
            })
            .collect();
        let mut active = true;
        while active {
            active = false;
            for r in runs.iter_mut() {
                active |= r.advance();
            }
        }
        out.extend(runs.into_iter().map(LaneRun::finish));
    }
    out
}

/// One lane being run: its state and tangent in the lane float; samples,
/// statistics and trajectory in f64.
struct LaneRun<'a, R: Real> {
    stepper: &'a Stepper<R>,
    s: LaneState<R>,
    samples: Vec<Sample>,
    stats: LaneStats,
    trajectory: Option<Vec<TrajectoryPoint>>,
    tangent: Option<[R; 2]>,
    log_growth: f64,
    sequence: Option<ModeSequence>,
    stuck_at: Option<f64>,
    last_stick: Option<(f64, f64)>,
    end_period: u64,
    sample_from: u64,
}

impl<'a, R: Real> LaneRun<'a, R> {
    /// A lane from `start`; with `lyapunov` its tangent starts at
    /// `tangent`, or at [`TANGENT_START`] without one.
    fn new(
        stepper: &'a Stepper<R>,
        start: LaneState,
        opts: LaneOptions,
        tangent: Option<[f64; 2]>,
    ) -> Self {
        let sched = &stepper.sched;
        let sample_from = start.period + u64::from(sched.transient);
        let mut run = LaneRun {
            stepper,
            s: start.cast(),
            samples: Vec::with_capacity(sched.samples as usize),
            stats: LaneStats::default(),
            trajectory: opts.trajectory.then(Vec::new),
            tangent: opts
                .lyapunov
                .then_some(tangent.unwrap_or(TANGENT_START).map(R::from_f64)),
            log_growth: 0.0,
            sequence: opts.sequence.then(|| {
                let mut seq = ModeSequence::default();
                if sched.transient == 0 {
                    seq.push(start.mode);
                }
                seq
            }),
            stuck_at: None,
            last_stick: None,
            end_period: start.period + sched.total_periods(),
            sample_from,
        };
        run.record_point();
        run
    }

    /// Keeps the lane's state on its step boundary as a trajectory point.
    fn record_point(&mut self) {
        if let Some(tr) = self.trajectory.as_mut() {
            tr.push(TrajectoryPoint {
                t: self.stepper.abs_time(&self.s, R::ZERO),
                x: self.s.x.to_f64(),
                y: self.s.y.to_f64(),
                mode: self.s.mode,
            });
        }
    }

    /// Takes one step; false once the lane has finished or stopped.
    #[inline(always)]
    fn advance(&mut self) -> bool {
        if self.s.status != Status::Ok || self.s.period >= self.end_period {
            return false;
        }
        let sampling = self.s.period >= self.sample_from;
        let stepper = self.stepper;
        let (stuck_at, last_stick) = (&mut self.stuck_at, &mut self.last_stick);
        let mut trajectory = self.trajectory.as_mut();
        let mut sequence = self.sequence.as_mut().filter(|_| sampling);
        let times =
            stepper.step_with_tangent(&mut self.s, self.tangent.as_mut(), |offset, st, tr| {
                if let Some(seq) = sequence.as_deref_mut()
                    && !matches!(tr, Transition::Grazed { .. })
                {
                    seq.push(st.mode);
                }
                match tr {
                    Transition::Stuck { .. } => *stuck_at = Some(st.x.to_f64()),
                    Transition::BrokeAway { .. } => {
                        if let Some(a) = stuck_at.take() {
                            *last_stick = Some((a, st.x.to_f64()));
                        }
                    }
                    _ => {}
                }
                if let Some(tr) = trajectory.as_deref_mut() {
                    tr.push(TrajectoryPoint {
                        t: stepper.abs_time(st, offset),
                        x: st.x.to_f64(),
                        y: st.y.to_f64(),
                        mode: st.mode,
                    });
                }
            });
        if self.s.status != Status::Ok {
            return false;
        }
        if sampling {
            self.stats.add(&times, self.stepper.dt.to_f64());
        }
        self.record_point();
        if self.s.step == 0 && self.s.period == self.sample_from {
            // The sampled window starts: its sequence with the mode here.
            if let Some(seq) = self.sequence.as_mut() {
                seq.push(self.s.mode);
            }
        }
        if self.s.step == 0 {
            if let Some(d) = self.tangent.as_mut() {
                // Renormalise once a period; the growth counts when sampled.
                let norm = d[0].hypot(d[1]);
                if norm > R::ZERO && norm.is_finite() {
                    d[0] /= norm;
                    d[1] /= norm;
                    if self.s.period > self.sample_from {
                        self.log_growth += norm.to_f64().ln();
                    }
                }
            }
            if self.s.period > self.sample_from {
                self.samples.push(Sample {
                    k: self.s.period,
                    x: self.s.x.to_f64(),
                    y: self.s.y.to_f64(),
                    mode: self.s.mode,
                });
            }
        }
        true
    }

    fn finish(self) -> LaneResult {
        // No exponent without sampled periods, nor for a lane that left the
        // model's domain.
        let lyapunov = self
            .tangent
            .filter(|_| !self.samples.is_empty() && self.s.status == Status::Ok)
            .map(|_| self.log_growth / (self.samples.len() as f64 * self.stepper.period));
        let tangent = self
            .tangent
            .filter(|_| self.sequence.is_some())
            .map(|d| Tangent {
                direction: d.map(R::to_f64),
                log_growth: self.log_growth,
            });
        LaneResult {
            samples: self.samples,
            stats: self.stats,
            final_state: self.s.cast(),
            trajectory: self.trajectory,
            lyapunov,
            last_stick: self.last_stick,
            tangent,
            sequence: self.sequence,
        }
    }
}

impl<R: Real> Stepper<R> {
    /// Absolute time k T + step dt + offset of a lane at `s`, `offset` into
    /// its step, in f64 (dt as the lane has it). Only the trajectory asks.
    fn abs_time(&self, s: &LaneState<R>, offset: R) -> f64 {
        s.period as f64 * self.period + f64::from(s.step) * self.dt.to_f64() + offset.to_f64()
    }

    /// Runs one lane from `start` (rounded to the lane float) for the whole
    /// schedule with these options.
    pub fn run(&self, start: LaneState, opts: LaneOptions) -> LaneResult {
        let mut run = LaneRun::new(self, start, opts, None);
        while run.advance() {}
        run.finish()
    }
}
