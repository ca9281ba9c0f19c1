//! The CPU reference integrator (README, "The numerical method"): f64, fixed-step RK4 inside
//! each mode, switching and break-away events located inside the step, exact
//! stick, steps aligned so that every Poincaré instant kT is a step boundary,
//! time kept as (period index, step index, offset in the step).
//!
//! The lane arithmetic is generic over the lane float [`Real`]: f64 is the
//! reference, f32 runs the same algorithm in f32 (what f32 GPU lanes do),
//! with the parameters, the forcing table and the start rounded to f32 once
//! per lane. What comes in (parameters, start) and goes out
//! ([`LaneResult`]) is f64 either way. The types default to f64, so
//! `Stepper::new(&p, &sched)` is the reference.
//!
//! The GPU kernel (`shaders/lane.wgsl`) runs the same algorithm; its
//! functions carry the names used here.

mod events;
mod lanes;
mod orbit;

pub use crate::model::Real;
pub use events::{MAX_ITERATIONS, RootBracket, find_root};
pub use lanes::{INTERLEAVE, run_lane, run_lanes, run_lanes_in, run_tangent_lanes_in};
pub use orbit::dense_orbit;

use crate::model::{self, Mode, Params};
use serde::{Deserialize, Serialize};

/// Largest |x| or |x'| a lane may reach before it is reported `diverged`.
pub const DIVERGENCE_BOUND: f64 = 1.0e6;

/// At most this many mode switches are located inside one step; past it the
/// rest of the step is taken in the current mode (a chattering guard, reached
/// only when mu_s == mu_k makes break-away and return coincide).
pub const MAX_EVENTS_PER_STEP: u32 = 8;

/// How a lane ended, per lane: numbers are only reported for `Ok` lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum Status {
    /// Integrated to the end inside the model's domain.
    Ok = 0,
    /// fn(x) <= 0: the mass left the belt, the model no longer holds.
    LostContact = 1,
    /// A NaN or a state beyond [`DIVERGENCE_BOUND`].
    Diverged = 2,
}

impl Status {
    /// The name written in CSV.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::LostContact => "lost_contact",
            Status::Diverged => "diverged",
        }
    }

    /// Decodes the lane-state flag of the GPU kernel.
    pub fn from_u32(v: u32) -> Option<Status> {
        match v {
            0 => Some(Status::Ok),
            1 => Some(Status::LostContact),
            2 => Some(Status::Diverged),
            _ => None,
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// When a lane samples and for how long it runs.
///
/// Build it with named fields, so that no two counts can be swapped; the
/// rest comes from [`Schedule::default`]:
///
/// ```
/// use sdsweep::integrate::Schedule;
///
/// let s = Schedule {
///     steps_per_period: 250,
///     transient: 300,
///     samples: 64,
///     ..Schedule::default()
/// };
/// assert_eq!(s, Schedule::new(250, 300, 64));
/// assert_eq!(s.total_periods(), 364);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    /// The stroboscopic period the user gave (--period); used only when
    /// w = 0, where the forcing defines none. With w > 0, T = 2 pi / w.
    pub user_period: Option<f64>,
    /// RK4 steps per period; dt = T / steps_per_period.
    pub steps_per_period: u32,
    /// Periods integrated before sampling starts.
    pub transient: u32,
    /// Periods sampled; one Poincaré sample at the end of each.
    pub samples: u32,
}

/// A schedule that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// w = 0 and no --period.
    #[error("--w = 0 defines no sampling period: give --period T (T > 0, finite)")]
    NoPeriod,
    /// A bad --period.
    #[error("--period = {0} is out of range; allowed: a finite T > 0")]
    BadPeriod(f64),
    /// Too few steps per period to resolve an orbit or locate events.
    #[error("--steps-per-period = {0} is out of range; allowed: 16 ..= 1000000")]
    BadSteps(u32),
}

/// Smallest steps per period accepted: the forcing's sub-step rotation
/// (a Taylor series on the GPU) is exact to f64 for angles up to 2 pi / 16.
pub const MIN_STEPS_PER_PERIOD: u32 = 16;

impl Default for Schedule {
    /// The `bifurcation` subcommand's defaults: 500 steps per period (the
    /// CLI's default in every subcommand), 200 periods of transient, 100
    /// samples, sampling at the forcing period (no `--period`).
    fn default() -> Self {
        Schedule {
            user_period: None,
            steps_per_period: 500,
            transient: 200,
            samples: 100,
        }
    }
}

impl Schedule {
    /// A schedule sampling at the forcing period, from positional counts.
    /// The struct literal with `..Schedule::default()` (see [`Schedule`])
    /// names each count instead.
    pub fn new(steps_per_period: u32, transient: u32, samples: u32) -> Self {
        Schedule {
            user_period: None,
            steps_per_period,
            transient,
            samples,
        }
    }

    /// The sampling period T of a lane with parameters `p`.
    pub fn period(&self, p: &Params) -> f64 {
        match p.forcing_period() {
            Some(t) => t,
            None => self.user_period.unwrap_or(f64::NAN),
        }
    }

    /// The fixed step dt = T / steps_per_period of a lane with parameters `p`.
    pub fn dt(&self, p: &Params) -> f64 {
        self.period(p) / f64::from(self.steps_per_period)
    }

    /// Checks that lanes with parameters `p` can run on this schedule.
    pub fn validate(&self, p: &Params) -> Result<(), ScheduleError> {
        if !(MIN_STEPS_PER_PERIOD..=1_000_000).contains(&self.steps_per_period) {
            return Err(ScheduleError::BadSteps(self.steps_per_period));
        }
        if let Some(t) = self.user_period
            && !(t.is_finite() && t > 0.0)
        {
            return Err(ScheduleError::BadPeriod(t));
        }
        if p.w == 0.0 && self.user_period.is_none() {
            return Err(ScheduleError::NoPeriod);
        }
        Ok(())
    }

    /// Total periods integrated.
    pub fn total_periods(&self) -> u64 {
        u64::from(self.transient) + u64::from(self.samples)
    }

    /// Aligned steps a lane takes when it runs to the end.
    pub fn total_steps(&self) -> u64 {
        self.total_periods() * u64::from(self.steps_per_period)
    }
}

/// The state of one lane between steps, in the lane float `R`. Time is
/// (period, step, offset 0): between steps a lane always sits on an aligned
/// step boundary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaneState<R: Real = f64> {
    /// Position x.
    pub x: R,
    /// Velocity x'; equals v0 (in `R`) bit for bit while `mode` is `Stick`.
    pub y: R,
    /// Which vector field the lane follows.
    pub mode: Mode,
    /// Period index k: the lane is at t = k T + step dt.
    pub period: u64,
    /// Step index inside the period, in [0, steps_per_period).
    pub step: u32,
    /// Whether the lane is still inside the model's domain.
    pub status: Status,
}

impl LaneState {
    /// A lane at rest in time (t = 0) at (x0, y0), its mode read from the
    /// relative velocity; on the switching surface the stick rule decides.
    pub fn start(p: &Params, x0: f64, y0: f64) -> Self {
        let mode = if y0 == p.v0 {
            model::mode_on_switching_surface(p, x0, model::forcing(p, 0.0))
        } else {
            Mode::of_velocity(y0, p.v0)
        };
        LaneState {
            x: x0,
            y: y0,
            mode,
            period: 0,
            step: 0,
            status: Status::Ok,
        }
    }
}

impl<R: Real> LaneState<R> {
    /// The same state in the lane float `S` (x and y rounded once).
    pub fn cast<S: Real>(&self) -> LaneState<S> {
        LaneState {
            x: S::from_f64(self.x.to_f64()),
            y: S::from_f64(self.y.to_f64()),
            mode: self.mode,
            period: self.period,
            step: self.step,
            status: self.status,
        }
    }
}

/// What changed a lane's mode inside a step (diffsol-style explicit reasons).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Transition {
    /// Reached x' = v0 from a slip mode with |F| <= mu_s fn: the mass sticks.
    Stuck {
        /// The slip mode the lane was in.
        from: Mode,
    },
    /// Reached x' = v0 with |F| > mu_s fn: crossed into the other slip mode.
    Crossed {
        /// The slip mode the lane was in.
        from: Mode,
        /// The opposite slip mode it is in now.
        to: Mode,
    },
    /// |F| grew to mu_s fn while stuck: the mass breaks away.
    BrokeAway {
        /// The slip mode the lane breaks away into (the sign of F).
        to: Mode,
    },
    /// Grazed x' = v0 and went back into the same slip mode.
    Grazed {
        /// The slip mode the lane was in and stays in.
        mode: Mode,
    },
}

impl Transition {
    /// The mode after the transition.
    pub fn new_mode(self) -> Mode {
        match self {
            Transition::Stuck { .. } => Mode::Stick,
            Transition::Crossed { to, .. } | Transition::BrokeAway { to } => to,
            Transition::Grazed { mode } => mode,
        }
    }
}

/// Time spent in each mode during one step, in the lane float.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimes<R: Real = f64> {
    /// Time stuck.
    pub stick: R,
    /// Time in slip+ (x' > v0).
    pub above: R,
    /// Entries into stick.
    pub stick_entries: u32,
}

/// The forcing f cos(w t) at the aligned half steps of one period, read from
/// a table (the GPU kernel takes the same table), and by `cos` off the grid,
/// in the lane float.
#[derive(Clone, Debug)]
pub struct Forcing<R: Real = f64> {
    f: R,
    w: R,
    /// f cos(w i dt / 2), i = 0 ..= 2 steps_per_period, computed in f64 and
    /// rounded to `R`.
    half_steps: Vec<R>,
}

impl<R: Real> Forcing<R> {
    /// The table for one period of `sched`.
    pub fn new(p: &Params, sched: &Schedule) -> Self {
        let dt = sched.dt(p);
        let n = 2 * sched.steps_per_period as usize;
        let half_steps = (0..=n)
            .map(|i| R::from_f64(model::forcing(p, i as f64 * 0.5 * dt)))
            .collect();
        Forcing {
            f: R::from_f64(p.f),
            w: R::from_f64(p.w),
            half_steps,
        }
    }

    /// f cos(w t) at phase `t` in [0, T].
    #[inline]
    pub fn at(&self, t: R) -> R {
        self.f * (self.w * t).cos()
    }

    /// d/dt f cos(w t) = -f w sin(w t) at phase `t`.
    #[inline]
    pub fn rate(&self, t: R) -> R {
        -self.f * self.w * (self.w * t).sin()
    }

    /// f cos(w (j + i/2) dt) for i = 0, 1, 2.
    #[inline]
    fn aligned(&self, step: u32, i: usize) -> R {
        self.half_steps[2 * step as usize + i]
    }
}

/// One RK4 step of size h in slip mode with friction sign `sign`, from phase
/// t, with the forcing at t, t + h/2, t + h given (`q`).
#[inline]
fn rk4_slip<R: Real>(p: &Params<R>, sign: R, x: R, y: R, h: R, q: [R; 3]) -> (R, R) {
    let (half, two, six) = (R::from_f64(0.5), R::from_f64(2.0), R::from_f64(6.0));
    let a1 = model::slip_acceleration(p, x, y, q[0], sign);
    let x2 = x + half * h * y;
    let y2 = y + half * h * a1;
    let a2 = model::slip_acceleration(p, x2, y2, q[1], sign);
    let x3 = x + half * h * y2;
    let y3 = y + half * h * a2;
    let a3 = model::slip_acceleration(p, x3, y3, q[1], sign);
    let x4 = x + h * y3;
    let y4 = y + h * a3;
    let a4 = model::slip_acceleration(p, x4, y4, q[2], sign);
    (
        x + h / six * (y + two * y2 + two * y3 + y4),
        y + h / six * (a1 + two * a2 + two * a3 + a4),
    )
}

/// The tangent (dx, dy) carried through [`rk4_slip`]'s step: the same RK4
/// on the variational equations d' = J d, J = [[0, 1], [a_x, -c]], with the
/// stage states recomputed exactly as `rk4_slip` computes them.
#[inline]
fn rk4_tangent<R: Real>(p: &Params<R>, sign: R, x: R, y: R, d: [R; 2], h: R, q: [R; 3]) -> [R; 2] {
    let (half, two, six) = (R::from_f64(0.5), R::from_f64(2.0), R::from_f64(6.0));
    let jac = |x: R, dx: R, dy: R| model::slip_acceleration_slope(p, x, sign) * dx - p.c * dy;
    let a1 = model::slip_acceleration(p, x, y, q[0], sign);
    let (x2, y2) = (x + half * h * y, y + half * h * a1);
    let a2 = model::slip_acceleration(p, x2, y2, q[1], sign);
    let x3 = x + half * h * y2;
    let y3 = y + half * h * a2;
    let x4 = x + h * y3;
    let [dx, dy] = d;
    let (k1x, k1y) = (dy, jac(x, dx, dy));
    let (k2x, k2y) = (
        dy + half * h * k1y,
        jac(x2, dx + half * h * k1x, dy + half * h * k1y),
    );
    let (k3x, k3y) = (
        dy + half * h * k2y,
        jac(x3, dx + half * h * k2x, dy + half * h * k2y),
    );
    let (k4x, k4y) = (dy + h * k3y, jac(x4, dx + h * k3x, dy + h * k3y));
    [
        dx + h / six * (k1x + two * k2x + two * k3x + k4x),
        dy + h / six * (k1y + two * k2y + two * k3y + k4y),
    ]
}

/// The event-driven stepper of one parameter set: takes aligned steps of
/// dt = T / steps_per_period, splitting them at mode switches, computing in
/// the lane float `R` (f64: the reference).
#[derive(Clone, Debug)]
pub struct Stepper<R: Real = f64> {
    /// The parameters as given.
    params: Params,
    /// The parameters in the lane float.
    p: Params<R>,
    sched: Schedule,
    period: f64,
    dt: R,
    forcing: Forcing<R>,
}

/// One point of a dense trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// Absolute time k T + phase.
    pub t: f64,
    /// Position.
    pub x: f64,
    /// Velocity.
    pub y: f64,
    /// Mode from this point on.
    pub mode: Mode,
}

impl Stepper {
    /// The reference stepper (f64 lanes) for `p` on `sched`.
    pub fn new(p: &Params, sched: &Schedule) -> Self {
        Stepper::with_lane_float(p, sched)
    }
}

impl<R: Real> Stepper<R> {
    /// A stepper for `p` on `sched` whose lanes compute in `R`: the
    /// parameters, dt and the forcing table are rounded to `R` once here.
    pub fn with_lane_float(p: &Params, sched: &Schedule) -> Self {
        Stepper {
            params: *p,
            p: p.cast(),
            sched: *sched,
            period: sched.period(p),
            dt: R::from_f64(sched.dt(p)),
            forcing: Forcing::new(p, sched),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The schedule.
    pub fn schedule(&self) -> &Schedule {
        &self.sched
    }

    /// Takes one aligned step from `s` (which must be `Ok`), locating every
    /// mode switch inside it. Calls `on_event(offset, state, transition)` at
    /// each switch (offset from the step start). Returns the time spent in
    /// each mode; the state ends on the next step boundary.
    #[inline(always)]
    pub fn step(
        &self,
        s: &mut LaneState<R>,
        on_event: impl FnMut(R, &LaneState<R>, Transition),
    ) -> StepTimes<R> {
        self.step_with_tangent(s, None, on_event)
    }

    /// [`Stepper::step`], also carrying a tangent vector (dx, dy) through
    /// the step: the variational equations by the same RK4 inside a mode,
    /// and the saltation matrix of each event (sticking kills dy, crossing
    /// scales dy by a_new / a_old, break-away turns dx into dy), so that the
    /// largest Lyapunov exponent includes the stick and slip phases.
    #[inline(always)]
    pub fn step_with_tangent(
        &self,
        s: &mut LaneState<R>,
        mut tangent: Option<&mut [R; 2]>,
        mut on_event: impl FnMut(R, &LaneState<R>, Transition),
    ) -> StepTimes<R> {
        let half = R::from_f64(0.5);
        let dt = self.dt;
        let t0 = R::from_f64(f64::from(s.step)) * dt;
        let mut times = StepTimes::default();
        let mut offset = R::ZERO; // time already taken inside this step
        let mut events = 0;
        loop {
            let h = dt - offset;
            if h <= R::ZERO {
                break;
            }
            let whole = offset == R::ZERO;
            // Forcing at the start, middle and end of the remaining step.
            let q = if whole {
                [
                    self.forcing.aligned(s.step, 0),
                    self.forcing.aligned(s.step, 1),
                    self.forcing.aligned(s.step, 2),
                ]
            } else {
                [
                    self.forcing.at(t0 + offset),
                    self.forcing.at(t0 + offset + half * h),
                    self.forcing.aligned(s.step, 2),
                ]
            };
            let detect = events < MAX_EVENTS_PER_STEP;
            let (x_start, y_start, mode) = (s.x, s.y, s.mode);
            let event = match s.mode {
                Mode::Stick => self.stick_substep(s, t0 + offset, h, q[2], detect),
                slip => self.slip_substep(s, slip, t0 + offset, h, q, detect),
            };
            if let Some(d) = tangent.as_deref_mut() {
                let t = t0 + offset;
                let len = event.map_or(h, |(theta, _)| theta);
                if mode != Mode::Stick && len > R::ZERO {
                    let qs = if len == h {
                        q
                    } else {
                        [
                            q[0],
                            self.forcing.at(t + half * len),
                            self.forcing.at(t + len),
                        ]
                    };
                    let sign = mode.slip_sign();
                    *d = rk4_tangent(&self.p, sign, x_start, y_start, *d, len, qs);
                }
                if let Some((_, transition)) = event {
                    self.saltation(d, s.x, t + len, mode, transition);
                }
            }
            match event {
                None => {
                    match s.mode {
                        Mode::Stick => times.stick += h,
                        Mode::SlipPlus => times.above += h,
                        Mode::SlipMinus => {}
                    }
                    break;
                }
                Some((theta, transition)) => {
                    match s.mode {
                        Mode::Stick => times.stick += theta,
                        Mode::SlipPlus => times.above += theta,
                        Mode::SlipMinus => {}
                    }
                    s.mode = transition.new_mode();
                    if s.mode == Mode::Stick {
                        times.stick_entries += 1;
                    }
                    offset += theta;
                    events += 1;
                    on_event(offset, s, transition);
                }
            }
            if let Some(status) = self.domain_check(s) {
                s.status = status;
                return times;
            }
        }
        s.step += 1;
        if s.step == self.sched.steps_per_period {
            s.step = 0;
            s.period += 1;
        }
        if let Some(status) = self.domain_check(s) {
            s.status = status;
        }
        times
    }

    /// Applies the saltation matrix of `transition` (from `from`, at
    /// position x on the switching surface, phase t) to the tangent `d`.
    fn saltation(&self, d: &mut [R; 2], x: R, t: R, from: Mode, transition: Transition) {
        let p = &self.p;
        let q = self.forcing.at(t);
        let accel = |m: Mode| model::slip_acceleration(p, x, p.v0, q, m.slip_sign());
        match transition {
            // S = I + (f_stick - f_slip) n^T / (n . f_slip), n = (0, 1).
            Transition::Stuck { .. } => d[1] = R::ZERO,
            // S = diag(1, a_new / a_old).
            Transition::Crossed { to, .. } => d[1] *= accel(to) / accel(from),
            // g = |F| - mu_s fn crosses zero in time along the stuck motion:
            // S = I + (f_slip - f_stick) grad g^T / (dg/dt), dg/dt = g_x v0 + g_t.
            Transition::BrokeAway { to } => {
                let sign: R = to.slip_sign();
                let (g_x, g_t) = (
                    sign * (-model::restoring_slope(p, x))
                        - p.mu_s * model::normal_force_slope(p, x),
                    sign * self.forcing.rate(t),
                );
                let dg_dt = g_x * p.v0 + g_t;
                if dg_dt != R::ZERO {
                    d[1] += accel(to) * g_x / dg_dt * d[0];
                }
            }
            Transition::Grazed { .. } => {}
        }
    }

    /// The status a lane at `s` must take, if it left the domain.
    #[inline(always)]
    fn domain_check(&self, s: &LaneState<R>) -> Option<Status> {
        let bound = R::from_f64(DIVERGENCE_BOUND);
        if !(s.x.abs() <= bound && s.y.abs() <= bound) {
            Some(Status::Diverged)
        } else if model::normal_force(&self.p, s.x) <= R::ZERO {
            Some(Status::LostContact)
        } else {
            None
        }
    }

    /// Stuck for up to h from phase t: x moves with the belt; y is not touched
    /// (it stays v0 to the bit). Returns the break-away time if |F| reaches
    /// mu_s fn inside.
    #[inline(always)]
    fn stick_substep(
        &self,
        s: &mut LaneState<R>,
        t: R,
        h: R,
        q_end: R,
        detect: bool,
    ) -> Option<(R, Transition)> {
        let p = &self.p;
        let x_start = s.x;
        let x_end = x_start + p.v0 * h;
        if !detect || model::break_away_margin(p, x_end, q_end) <= R::ZERO {
            s.x = x_end;
            return None;
        }
        let margin = |theta: R| {
            let q = if theta == h {
                q_end
            } else {
                self.forcing.at(t + theta)
            };
            model::break_away_margin(p, x_start + p.v0 * theta, q)
        };
        let theta = find_root(
            margin,
            RootBracket {
                lo: R::ZERO,
                hi: h,
                f_lo: margin(R::ZERO).min(R::ZERO),
                f_hi: margin(h),
            },
        );
        s.x = x_start + p.v0 * theta;
        let q = self.forcing.at(t + theta);
        let to = if model::static_force(p, s.x, q) > R::ZERO {
            Mode::SlipPlus
        } else {
            Mode::SlipMinus
        };
        Some((theta, Transition::BrokeAway { to }))
    }

    /// Slipping for up to h from phase t. Returns the time x' reaches v0, if
    /// it does inside, with the state put on the switching surface (y = v0
    /// exactly) and the transition the stick rule gives there.
    #[inline(always)]
    fn slip_substep(
        &self,
        s: &mut LaneState<R>,
        mode: Mode,
        t: R,
        h: R,
        q: [R; 3],
        detect: bool,
    ) -> Option<(R, Transition)> {
        let p = &self.p;
        let half = R::from_f64(0.5);
        let sign = mode.slip_sign();
        let (x_end, y_end) = rk4_slip(p, sign, s.x, s.y, h, q);
        // Relative velocity, signed so that it is > 0 on this mode's side.
        let side = |y: R| sign * (y - p.v0);
        if !detect || side(y_end) > R::ZERO {
            s.x = x_end;
            s.y = y_end;
            return None;
        }
        let (x0, y0) = (s.x, s.y);
        let substep = |theta: R| {
            if theta == h {
                (x_end, y_end)
            } else {
                let qm = self.forcing.at(t + half * theta);
                let qe = self.forcing.at(t + theta);
                rk4_slip(p, sign, x0, y0, theta, [q[0], qm, qe])
            }
        };
        let g = |theta: R| side(substep(theta).1);
        // Right after a break-away or a graze the lane starts on the surface
        // (g(0) = 0): move the lower end into the open side first.
        let mut lo = R::ZERO;
        let mut g_lo = g(R::ZERO);
        if g_lo <= R::ZERO {
            let mut trial = h;
            for _ in 0..MAX_HALVINGS {
                trial *= half;
                let gt = g(trial);
                if gt > R::ZERO {
                    lo = trial;
                    g_lo = gt;
                    break;
                }
            }
        }
        let theta = if g_lo > R::ZERO {
            find_root(
                g,
                RootBracket {
                    lo,
                    hi: h,
                    f_lo: g_lo,
                    f_hi: side(y_end),
                },
            )
        } else {
            // It never left the surface: the switch is at the start.
            R::ZERO
        };
        let (x_e, _) = if theta == R::ZERO {
            (x0, y0)
        } else {
            substep(theta)
        };
        s.x = x_e;
        s.y = p.v0;
        let q_e = if theta == h {
            q[2]
        } else {
            self.forcing.at(t + theta)
        };
        let transition = match model::mode_on_switching_surface(p, x_e, q_e) {
            Mode::Stick => Transition::Stuck { from: mode },
            to if to != mode => Transition::Crossed { from: mode, to },
            _ => Transition::Grazed { mode },
        };
        Some((theta, transition))
    }
}

/// A Poincaré sample: the state at t = k T.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Period index k.
    pub k: u64,
    /// x(kT).
    pub x: f64,
    /// x'(kT).
    pub y: f64,
    /// Mode at kT.
    pub mode: Mode,
}

/// Time shares and stick episodes over the sampled periods.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaneStats {
    /// Time stuck in the sampled window.
    pub stick_time: f64,
    /// Time with x' > v0 in the sampled window.
    pub above_time: f64,
    /// Length of the sampled window actually integrated.
    pub sampled_time: f64,
    /// Entries into stick in the sampled window.
    pub stick_episodes: u64,
}

impl LaneStats {
    /// Time stuck over time sampled.
    pub fn stick_fraction(&self) -> f64 {
        ratio(self.stick_time, self.sampled_time)
    }

    /// Time above the belt speed over time sampled.
    pub fn above_fraction(&self) -> f64 {
        ratio(self.above_time, self.sampled_time)
    }

    fn add<R: Real>(&mut self, t: &StepTimes<R>, dt: f64) {
        self.stick_time += t.stick.to_f64();
        self.above_time += t.above.to_f64();
        self.sampled_time += dt;
        self.stick_episodes += u64::from(t.stick_entries);
    }
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { 0.0 }
}

/// Everything one lane produced.
#[derive(Clone, Debug, PartialEq)]
pub struct LaneResult {
    /// Poincaré samples, one per sampled period (fewer if the lane stopped).
    pub samples: Vec<Sample>,
    /// Time shares over the sampled window.
    pub stats: LaneStats,
    /// The state where the lane stopped.
    pub final_state: LaneState,
    /// The dense trajectory, when asked for.
    pub trajectory: Option<Vec<TrajectoryPoint>>,
    /// The largest Lyapunov exponent over the sampled window, when asked for.
    pub lyapunov: Option<f64>,
    /// The last completed stick segment: x where the mass stuck and x where
    /// it broke away (labels stick-slip attractors whose period is not T).
    pub last_stick: Option<(f64, f64)>,
    /// The tangent at the end, in a Floquet pass (lanes given their own
    /// tangent start).
    pub tangent: Option<Tangent>,
    /// The modes the lane went through in its sampled window, in a Floquet
    /// pass.
    pub sequence: Option<ModeSequence>,
}

/// A lane's tangent at the end of its run: the tangent's direction (unit
/// length unless it vanished) and the logarithm of its growth over the
/// sampled window, so that the tangent itself is
/// `exp(log_growth) * direction` without overflow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    /// The final tangent, renormalised at each period end.
    pub direction: [f64; 2],
    /// The sum of the logarithms of the norms taken out.
    pub log_growth: f64,
}

impl Tangent {
    /// The tangent without renormalisation.
    pub fn vector(&self) -> [f64; 2] {
        let g = self.log_growth.exp();
        [g * self.direction[0], g * self.direction[1]]
    }
}

/// The most modes a [`ModeSequence`] keeps (the GPU packs them 2 bits each
/// into two words).
pub const MAX_SEQUENCE: usize = 32;

/// The modes a lane went through, in order: the mode at the start of its
/// sampled window, then each new mode (a graze keeps the mode and adds
/// none). At most [`MAX_SEQUENCE`] are kept; `len` counts them all.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModeSequence {
    /// The first modes, at most [`MAX_SEQUENCE`].
    pub modes: Vec<Mode>,
    /// How many modes the lane went through.
    pub len: u32,
}

impl ModeSequence {
    /// Appends a mode.
    pub fn push(&mut self, m: Mode) {
        if self.modes.len() < MAX_SEQUENCE {
            self.modes.push(m);
        }
        self.len = self.len.saturating_add(1);
    }

    /// The sequence as one number, exact in f64 for up to 26 modes: the
    /// digits (mode code + 1) in base 4, the first mode the lowest digit;
    /// NaN for a longer or incomplete one. (A .npy column's value.)
    pub fn code(&self) -> f64 {
        if !self.complete() || self.modes.len() > 26 {
            return f64::NAN;
        }
        self.modes
            .iter()
            .rev()
            .fold(0.0, |acc, m| acc * 4.0 + f64::from(m.as_u32() + 1))
    }

    /// Whether every mode the lane went through is kept.
    pub fn complete(&self) -> bool {
        self.modes.len() == self.len as usize
    }
}

impl std::fmt::Display for ModeSequence {
    /// The modes joined by commas (`slip-,stick,slip-`), `...` after the
    /// last kept one when more were not kept.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, m) in self.modes.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            f.write_str(m.name())?;
        }
        if !self.complete() {
            f.write_str(",...")?;
        }
        Ok(())
    }
}

/// What a lane run keeps besides samples and statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaneOptions {
    /// Keep the dense trajectory.
    pub trajectory: bool,
    /// Carry a tangent vector and report the largest Lyapunov exponent.
    pub lyapunov: bool,
    /// Record the modes of the sampled window, and the final tangent.
    pub sequence: bool,
}

/// Halvings of the lower end of a slip event's bracket, moved off the
/// surface before the root search (the kernel's `MAX_HALVINGS`).
pub const MAX_HALVINGS: u32 = 60;

/// The tangent vector every Lyapunov lane starts with.
pub const TANGENT_START: [f64; 2] = [
    std::f64::consts::FRAC_1_SQRT_2,
    std::f64::consts::FRAC_1_SQRT_2,
];

/// Largest Lyapunov exponent from the tangent's growth at each sampled
/// period end (`growth[k]` = |d| before renormalising), over `time`.
impl LaneResult {
    /// How the lane ended.
    pub fn status(&self) -> Status {
        self.final_state.status
    }
}
