// sdsweep lane kernel: the CPU reference integrator (src/integrate) run per
// lane, one invocation per lane, written once over the scalar alias `Real`.
//
// The host prepends a generated header (src/gpu/pipeline.rs, `shader_source`)
// that defines, once:
//   alias Real = f32;            (or f64)
//   const REAL_EPS: Real;        machine epsilon of Real
//   const REAL_MIN_POSITIVE: Real;
//   const WORKGROUP_SIZE: u32;
//   const EVENTS: bool;          false: the smooth benchmark kernel
//
// No transcendental function is called anywhere (SPEC 6: lavapipe's f64
// cos/sin/exp are wrong): the forcing comes from a host table of
// cos(pi i / N), sin(pi i / N) and a Taylor series for sub-step offsets.

// Mode flags (mirror of model::Mode).
const MODE_SLIP_PLUS: u32 = 0u;
const MODE_SLIP_MINUS: u32 = 1u;
const MODE_STICK: u32 = 2u;

// Status flags (mirror of integrate::Status).
const STATUS_OK: u32 = 0u;
const STATUS_LOST_CONTACT: u32 = 1u;
const STATUS_DIVERGED: u32 = 2u;

// mirror of integrate::DIVERGENCE_BOUND
const DIVERGENCE_BOUND: Real = 1.0e6;
// mirror of integrate::MAX_EVENTS_PER_STEP
const MAX_EVENTS_PER_STEP: u32 = 8u;
// mirror of integrate::events::MAX_ITERATIONS
const MAX_ITERATIONS: u32 = 80u;
const TAU: Real = 6.283185307179586476925286766559;

// A step takes at most WORST_STEP_LOOP_ITERATIONS loop iterations (all
// loops together: up to MAX_EVENTS_PER_STEP + 2 sub-steps, each up to 60
// halvings and two root searches of MAX_ITERATIONS), typically a handful. llvmpipe/lavapipe silently
// cut loops after 65535 back-edges per invocation (counted per SIMD vector,
// so the slowest lane of 8 sets the count): the host bounds the steps per
// dispatch there (gpu::runner::SOFTWARE_STEPS_PER_DISPATCH).
const WORST_STEP_LOOP_ITERATIONS: u32 = 2210u;

// Layout of the descriptor buffer `desc` (mirror of gpu::runner::DESC_*).
const DESC_START_X: u32 = 8u;
const DESC_START_Y: u32 = 9u;
const DESC_USER_PERIOD: u32 = 10u;
// Axis code meaning "no axis".
const AXIS_NONE: u32 = 0xffffffffu;

// Per-lane state words (mirror of gpu::runner::STATE_*).
const SR_X: u32 = 0u;
const SR_Y: u32 = 1u;
const SR_STICK_FRAC: u32 = 2u;      // partial-step stick time, folded periods
const SR_ABOVE_FRAC: u32 = 3u;
const SR_STICK_PERIOD: u32 = 4u;    // partial-step stick time, current period
const SR_ABOVE_PERIOD: u32 = 5u;
const SR_STUCK_AT: u32 = 6u;        // x where the current stick began
const SR_LAST_STUCK: u32 = 7u;      // last completed stick segment: from
const SR_LAST_BROKE: u32 = 8u;      //   ... to (x at break-away)
const STATE_REALS: u32 = 9u;

const SU_MODE: u32 = 0u;
const SU_STATUS: u32 = 1u;
const SU_PERIOD: u32 = 2u;
const SU_STEP: u32 = 3u;
const SU_STICK_STEPS: u32 = 4u;     // whole steps stuck, sampled window
const SU_ABOVE_STEPS: u32 = 5u;     // whole steps in slip+, sampled window
const SU_SAMPLED_STEPS: u32 = 6u;
const SU_EPISODES: u32 = 7u;
const SU_SAMPLES: u32 = 8u;         // samples written
const SU_STUCK: u32 = 9u;           // 1: SR_STUCK_AT holds a stick start
const SU_HAS_LAST: u32 = 10u;       // 1: SR_LAST_* hold a segment
const STATE_WORDS: u32 = 11u;

// mirror of gpu::runner::Uniforms (all u32; 64 bytes)
struct Uniforms {
    lane_offset: u32,
    lane_count: u32,
    row_lanes: u32,
    steps_per_dispatch: u32,
    steps_per_period: u32,
    transient: u32,
    samples: u32,
    n0: u32,
    axis0: u32,
    axis1: u32,
    axis_values0: u32,
    axis_values1: u32,
    has_user_period: u32,
    starts: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> u: Uniforms;
// base params [0, 8), start x0 y0 [8, 10), user period [10], axis values
@group(0) @binding(1) var<storage, read> desc: array<Real>;
// (cos(pi i / N), sin(pi i / N)) interleaved, i = 0 ..= 2N
@group(0) @binding(2) var<storage, read> table: array<Real>;
@group(0) @binding(3) var<storage, read_write> state_real: array<Real>;
@group(0) @binding(4) var<storage, read_write> state_word: array<u32>;
// (x, y) per sample, lane-major
@group(0) @binding(5) var<storage, read_write> sample_real: array<Real>;
@group(0) @binding(6) var<storage, read_write> sample_mode: array<u32>;
// [0]: the most aligned steps any unfinished lane still has to take after
// this dispatch (atomicMax; the host clears it before a batch's last one).
@group(0) @binding(7) var<storage, read_write> progress: array<atomic<u32>, 4>;

// mirror of model::Params
struct Params {
    alpha: Real,
    g1: Real,
    mu_s: Real,
    mu_k: Real,
    v0: Real,
    c: Real,
    f: Real,
    w: Real,
}

// mirror of integrate::LaneState (with the GPU's stat accumulators)
struct Lane {
    x: Real,
    y: Real,
    mode: u32,
    status: u32,
    period: u32,
    step: u32,
    // mirror of integrate's stuck_at / last_stick bookkeeping
    stuck_at: Real,
    stuck: bool,
    last_stuck: Real,
    last_broke: Real,
    has_last: bool,
}

// mirror of integrate::StepTimes: whole-step flags plus partial times, so
// that f32 sums of thousands of steps stay exact (integer step counts).
struct StepTimes {
    stick_whole: bool,
    above_whole: bool,
    stick: Real,
    above: Real,
    stick_entries: u32,
}

fn param_of(p: ptr<function, Params>, code: u32, v: Real) {
    switch code {
        case 0u: { (*p).alpha = v; }
        case 1u: { (*p).g1 = v; }
        case 2u: { (*p).mu_s = v; }
        case 3u: { (*p).mu_k = v; }
        case 4u: { (*p).v0 = v; }
        case 5u: { (*p).c = v; }
        case 6u: { (*p).f = v; }
        case 7u: { (*p).w = v; }
        default: {}
    }
}

// mirror of sweep::SweepSpec::lane: parameters and start of a lane.
fn lane_setup(lane: u32, p: ptr<function, Params>, start: ptr<function, vec2<Real>>) {
    *p = Params(desc[0], desc[1], desc[2], desc[3], desc[4], desc[5], desc[6], desc[7]);
    *start = vec2<Real>(desc[DESC_START_X], desc[DESC_START_Y]);
    let i0 = lane % u.n0;
    let i1 = lane / u.n0;
    if u.axis0 != AXIS_NONE {
        let v = desc[u.axis_values0 + i0];
        if u.axis0 == 8u { (*start).x = v; } else if u.axis0 == 9u { (*start).y = v; } else { param_of(p, u.axis0, v); }
    }
    if u.axis1 != AXIS_NONE {
        let v = desc[u.axis_values1 + i1];
        if u.axis1 == 8u { (*start).x = v; } else if u.axis1 == 9u { (*start).y = v; } else { param_of(p, u.axis1, v); }
    }
    if u.starts != AXIS_NONE {
        *start = vec2<Real>(desc[u.starts + 2u * lane], desc[u.starts + 2u * lane + 1u]);
    }
}

// mirror of integrate::Schedule::dt
fn lane_dt(p: Params) -> Real {
    var period = desc[DESC_USER_PERIOD];
    if p.w > 0.0 {
        period = TAU / p.w;
    }
    return period / Real(u.steps_per_period);
}

// mirror of model::spring_stretch
fn spring_stretch(p: Params, x: Real) -> Real {
    return 1.0 - 1.0 / sqrt(x * x + p.alpha * p.alpha);
}

// mirror of model::normal_force
fn normal_force(p: Params, x: Real) -> Real {
    return p.g1 - p.alpha * spring_stretch(p, x);
}

// mirror of model::static_force
fn static_force(p: Params, x: Real, q: Real) -> Real {
    return q - p.c * p.v0 - x * spring_stretch(p, x);
}

// mirror of model::slip_acceleration
fn slip_acceleration(p: Params, x: Real, y: Real, q: Real, sign: Real) -> Real {
    let s = spring_stretch(p, x);
    return q - p.c * y - x * s - sign * p.mu_k * (p.g1 - p.alpha * s);
}

// mirror of model::break_away_margin
fn break_away_margin(p: Params, x: Real, q: Real) -> Real {
    return abs(static_force(p, x, q)) - p.mu_s * normal_force(p, x);
}

// mirror of model::mode_on_switching_surface
fn mode_on_switching_surface(p: Params, x: Real, q: Real) -> u32 {
    let force = static_force(p, x, q);
    if abs(force) <= p.mu_s * normal_force(p, x) {
        return MODE_STICK;
    } else if force > 0.0 {
        return MODE_SLIP_PLUS;
    }
    return MODE_SLIP_MINUS;
}

// mirror of model::Mode::slip_sign
fn slip_sign(mode: u32) -> Real {
    if mode == MODE_SLIP_PLUS {
        return 1.0;
    } else if mode == MODE_SLIP_MINUS {
        return -1.0;
    }
    return 0.0;
}

// cos and sin of a small angle (|a| <= 2 pi / 16) by Taylor series, exact
// to f64 rounding: the last terms kept are a^16/16! and a^17/17!.
fn taylor_cos(a: Real) -> Real {
    let a2 = a * a;
    return 1.0 + a2 * (-1.0 / 2.0 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40320.0
        + a2 * (-1.0 / 3628800.0 + a2 * (1.0 / 479001600.0 + a2 * (-1.0 / 87178291200.0
        + a2 * (1.0 / 20922789888000.0))))))));
}

fn taylor_sin(a: Real) -> Real {
    let a2 = a * a;
    return a * (1.0 + a2 * (-1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362880.0
        + a2 * (-1.0 / 39916800.0 + a2 * (1.0 / 6227020800.0 + a2 * (-1.0 / 1307674368000.0
        + a2 * (1.0 / 355687428096000.0)))))))));
}

// mirror of integrate::Forcing::aligned: f cos(w (j + i/2) dt).
fn forcing_aligned(p: Params, j: u32, i: u32) -> Real {
    if p.w == 0.0 {
        return p.f;
    }
    return p.f * table[2u * (2u * j + i)];
}

// mirror of integrate::Forcing::at, at offset `theta` inside step j:
// cos(w (t_j + theta)) = C_j cos(w theta) - S_j sin(w theta).
fn forcing_at(p: Params, j: u32, theta: Real) -> Real {
    if p.w == 0.0 {
        return p.f;
    }
    let a = p.w * theta;
    return p.f * (table[4u * j] * taylor_cos(a) - table[4u * j + 1u] * taylor_sin(a));
}

// mirror of integrate::rk4_slip
fn rk4_slip(p: Params, sign: Real, x: Real, y: Real, h: Real, q: vec3<Real>) -> vec2<Real> {
    let a1 = slip_acceleration(p, x, y, q.x, sign);
    let x2 = x + 0.5 * h * y;
    let y2 = y + 0.5 * h * a1;
    let a2 = slip_acceleration(p, x2, y2, q.y, sign);
    let x3 = x + 0.5 * h * y2;
    let y3 = y + 0.5 * h * a2;
    let a3 = slip_acceleration(p, x3, y3, q.y, sign);
    let x4 = x + h * y3;
    let y4 = y + h * a3;
    let a4 = slip_acceleration(p, x4, y4, q.z, sign);
    return vec2<Real>(
        x + h / 6.0 * (y + 2.0 * y2 + 2.0 * y3 + y4),
        y + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
    );
}

// The event function of one sub-step (WGSL has no closures): kind 0 is the
// break-away margin while stuck, kind 1 the signed relative velocity of a
// slip sub-step of length theta.
const EVENT_BREAK_AWAY: u32 = 0u;
const EVENT_SWITCHING: u32 = 1u;

struct Event {
    kind: u32,
    j: u32,
    t: Real,
    h: Real,
    x0: Real,
    y0: Real,
    sign: Real,
    q0: Real,
    q_end: Real,
    x_end: Real,
    y_end: Real,
}

// The slip sub-step of length theta from the sub-step start (the `substep`
// closure of integrate::Stepper::slip_substep).
fn slip_to(p: Params, e: Event, theta: Real) -> vec2<Real> {
    if theta == e.h {
        return vec2<Real>(e.x_end, e.y_end);
    }
    let qm = forcing_at(p, e.j, e.t + 0.5 * theta);
    let qe = forcing_at(p, e.j, e.t + theta);
    return rk4_slip(p, e.sign, e.x0, e.y0, theta, vec3<Real>(e.q0, qm, qe));
}

fn event_value(p: Params, e: Event, theta: Real) -> Real {
    if e.kind == EVENT_BREAK_AWAY {
        var q = e.q_end;
        if theta != e.h {
            q = forcing_at(p, e.j, e.t + theta);
        }
        return break_away_margin(p, e.x0 + p.v0 * theta, q);
    }
    return e.sign * (slip_to(p, e, theta).y - p.v0);
}

fn reached(v: Real, goal: Real) -> bool {
    return (v <= 0.0) == (goal <= 0.0);
}

// mirror of integrate::events::find_root (Illinois regula falsi); the
// termination tolerance scales with Real's epsilon.
fn find_root(p: Params, e: Event, lo_in: Real, hi_in: Real, f_lo_in: Real, f_hi_in: Real) -> Real {
    var lo = lo_in;
    var hi = hi_in;
    var f_lo = f_lo_in;
    var f_hi = f_hi_in;
    let goal = f_hi;
    let tol = 2.0 * REAL_EPS * max(abs(hi), REAL_MIN_POSITIVE);
    var side = 0;
    for (var it = 0u; it < MAX_ITERATIONS; it++) {
        if hi - lo <= tol {
            break;
        }
        var m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(m > lo && m < hi) {
            m = 0.5 * (lo + hi);
        }
        let fm = event_value(p, e, m);
        if fm == 0.0 {
            // m is the event to within the event function's resolution. (The
            // CPU reference breaks here with lo = m and returns the far end
            // hi; in f32 an exact zero near the root is common, and that
            // would put the event up to a whole step late.)
            hi = m;
            break;
        }
        if reached(fm, goal) {
            hi = m;
            f_hi = fm;
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        } else {
            lo = m;
            f_lo = fm;
            if side == 1 {
                f_hi *= 0.5;
            }
            side = 1;
        }
    }
    return hi;
}

// What a sub-step found: no event, or an event at theta into the new mode.
struct SubstepEvent {
    found: bool,
    theta: Real,
    new_mode: u32,
}

// mirror of integrate::Stepper::stick_substep: x moves with the belt, y is
// never written (it stays v0 to the bit).
fn stick_substep(s: ptr<function, Lane>, p: Params, j: u32, t: Real, h: Real, q_end: Real, detect: bool) -> SubstepEvent {
    let x_start = (*s).x;
    let x_end = x_start + p.v0 * h;
    if !detect || break_away_margin(p, x_end, q_end) <= 0.0 {
        (*s).x = x_end;
        return SubstepEvent(false, 0.0, MODE_STICK);
    }
    let e = Event(EVENT_BREAK_AWAY, j, t, h, x_start, p.v0, 0.0, 0.0, q_end, 0.0, 0.0);
    let theta = find_root(p, e, 0.0, h, min(event_value(p, e, 0.0), 0.0), event_value(p, e, h));
    (*s).x = x_start + p.v0 * theta;
    let q = forcing_at(p, j, t + theta);
    var to = MODE_SLIP_MINUS;
    if static_force(p, (*s).x, q) > 0.0 {
        to = MODE_SLIP_PLUS;
    }
    return SubstepEvent(true, theta, to);
}

// mirror of integrate::Stepper::slip_substep
fn slip_substep(s: ptr<function, Lane>, p: Params, mode: u32, j: u32, t: Real, h: Real, q: vec3<Real>, detect: bool) -> SubstepEvent {
    let sign = slip_sign(mode);
    let xy_end = rk4_slip(p, sign, (*s).x, (*s).y, h, q);
    if !detect || sign * (xy_end.y - p.v0) > 0.0 {
        (*s).x = xy_end.x;
        (*s).y = xy_end.y;
        return SubstepEvent(false, 0.0, mode);
    }
    let e = Event(EVENT_SWITCHING, j, t, h, (*s).x, (*s).y, sign, q.x, q.z, xy_end.x, xy_end.y);
    // Right after a break-away or a graze the lane starts on the surface
    // (g(0) = 0): move the lower end into the open side first.
    var lo: Real = 0.0;
    var g_lo = event_value(p, e, 0.0);
    if g_lo <= 0.0 {
        var trial = h;
        for (var i = 0u; i < 60u; i++) {
                trial *= 0.5;
            let gt = event_value(p, e, trial);
            if gt > 0.0 {
                lo = trial;
                g_lo = gt;
                break;
            }
        }
    }
    var theta: Real = 0.0;
    if g_lo > 0.0 {
        theta = find_root(p, e, lo, h, g_lo, sign * (xy_end.y - p.v0));
    }
    var x_e = e.x0;
    if theta != 0.0 {
        x_e = slip_to(p, e, theta).x;
    }
    (*s).x = x_e;
    (*s).y = p.v0;
    var q_e = q.z;
    if theta != h {
        q_e = forcing_at(p, j, t + theta);
    }
    return SubstepEvent(true, theta, mode_on_switching_surface(p, x_e, q_e));
}

// mirror of integrate::Stepper::domain_check (STATUS_OK when inside)
fn domain_check(p: Params, s: Lane) -> u32 {
    if !(abs(s.x) <= DIVERGENCE_BOUND && abs(s.y) <= DIVERGENCE_BOUND) {
        return STATUS_DIVERGED;
    } else if normal_force(p, s.x) <= 0.0 {
        return STATUS_LOST_CONTACT;
    }
    return STATUS_OK;
}

fn add_time(t: ptr<function, StepTimes>, mode: u32, h: Real, whole: bool) {
    if mode == MODE_STICK {
        if whole { (*t).stick_whole = true; } else { (*t).stick += h; }
    } else if mode == MODE_SLIP_PLUS {
        if whole { (*t).above_whole = true; } else { (*t).above += h; }
    }
}

fn advance_step_index(s: ptr<function, Lane>) {
    (*s).step += 1u;
    if (*s).step == u.steps_per_period {
        (*s).step = 0u;
        (*s).period += 1u;
    }
}

// mirror of integrate::Stepper::step (`step` is a WGSL builtin): one aligned step, split at events.
fn lane_step(s: ptr<function, Lane>, p: Params, dt: Real) -> StepTimes {
    var times = StepTimes(false, false, 0.0, 0.0, 0u);
    let j = (*s).step;
    var offset: Real = 0.0;
    var events = 0u;
    loop {
        let h = dt - offset;
        if h <= 0.0 {
            break;
        }
        let whole = offset == 0.0;
        var q: vec3<Real>;
        if whole {
            q = vec3<Real>(forcing_aligned(p, j, 0u), forcing_aligned(p, j, 1u), forcing_aligned(p, j, 2u));
        } else {
            q = vec3<Real>(forcing_at(p, j, offset), forcing_at(p, j, offset + 0.5 * h), forcing_aligned(p, j, 2u));
        }
        let detect = events < MAX_EVENTS_PER_STEP;
        var ev: SubstepEvent;
        if (*s).mode == MODE_STICK {
            ev = stick_substep(s, p, j, offset, h, q.z, detect);
        } else {
            ev = slip_substep(s, p, (*s).mode, j, offset, h, q, detect);
        }
        if !ev.found {
            add_time(&times, (*s).mode, h, whole);
            break;
        }
        add_time(&times, (*s).mode, ev.theta, false);
        if (*s).mode == MODE_STICK {
            // Transition::BrokeAway
            if (*s).stuck {
                (*s).last_stuck = (*s).stuck_at;
                (*s).last_broke = (*s).x;
                (*s).has_last = true;
                (*s).stuck = false;
            }
        } else if ev.new_mode == MODE_STICK {
            // Transition::Stuck
            (*s).stuck_at = (*s).x;
            (*s).stuck = true;
        }
        (*s).mode = ev.new_mode;
        if (*s).mode == MODE_STICK {
            times.stick_entries += 1u;
        }
        offset += ev.theta;
        events += 1u;
        let status = domain_check(p, *s);
        if status != STATUS_OK {
            (*s).status = status;
            return times;
        }
    }
    advance_step_index(s);
    (*s).status = domain_check(p, *s);
    return times;
}

// The smooth benchmark step (EVENTS = false): slip with the friction sign
// of the current side, no event location, no stick.
fn step_smooth(s: ptr<function, Lane>, p: Params, dt: Real) -> StepTimes {
    var times = StepTimes(false, false, 0.0, 0.0, 0u);
    let j = (*s).step;
    var sign: Real = -1.0;
    if (*s).y >= p.v0 {
        sign = 1.0;
        times.above_whole = true;
    }
    let q = vec3<Real>(forcing_aligned(p, j, 0u), forcing_aligned(p, j, 1u), forcing_aligned(p, j, 2u));
    let xy = rk4_slip(p, sign, (*s).x, (*s).y, dt, q);
    (*s).x = xy.x;
    (*s).y = xy.y;
    (*s).mode = select(MODE_SLIP_MINUS, MODE_SLIP_PLUS, xy.y >= p.v0);
    advance_step_index(s);
    (*s).status = domain_check(p, *s);
    return times;
}

fn lane_index(gid: vec3<u32>) -> u32 {
    return gid.x + gid.y * u.row_lanes;
}

// mirror of integrate::LaneState::start, and zeroed statistics.
@compute @workgroup_size(WORKGROUP_SIZE)
fn init_lanes(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = lane_index(gid);
    if local >= u.lane_count {
        return;
    }
    var p: Params;
    var start: vec2<Real>;
    lane_setup(u.lane_offset + local, &p, &start);
    var mode = MODE_SLIP_MINUS;
    if start.y == p.v0 {
        mode = mode_on_switching_surface(p, start.x, forcing_aligned(p, 0u, 0u));
    } else if start.y >= p.v0 {
        mode = MODE_SLIP_PLUS;
    }
    let r = local * STATE_REALS;
    state_real[r + SR_X] = start.x;
    state_real[r + SR_Y] = start.y;
    state_real[r + SR_STICK_FRAC] = 0.0;
    state_real[r + SR_ABOVE_FRAC] = 0.0;
    state_real[r + SR_STICK_PERIOD] = 0.0;
    state_real[r + SR_ABOVE_PERIOD] = 0.0;
    state_real[r + SR_STUCK_AT] = 0.0;
    state_real[r + SR_LAST_STUCK] = 0.0;
    state_real[r + SR_LAST_BROKE] = 0.0;
    let w = local * STATE_WORDS;
    state_word[w + SU_MODE] = mode;
    state_word[w + SU_STATUS] = STATUS_OK;
    for (var i = SU_PERIOD; i < STATE_WORDS; i++) {
        state_word[w + i] = 0u;
    }
}

// Runs up to `steps_per_dispatch` aligned steps of every lane, with the
// sampling rules of integrate::Stepper::run.
@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = lane_index(gid);
    if local >= u.lane_count {
        return;
    }
    let r = local * STATE_REALS;
    let w = local * STATE_WORDS;
    var s = Lane(state_real[r + SR_X], state_real[r + SR_Y], state_word[w + SU_MODE],
        state_word[w + SU_STATUS], state_word[w + SU_PERIOD], state_word[w + SU_STEP],
        state_real[r + SR_STUCK_AT], state_word[w + SU_STUCK] != 0u,
        state_real[r + SR_LAST_STUCK], state_real[r + SR_LAST_BROKE], state_word[w + SU_HAS_LAST] != 0u);
    let end_period = u.transient + u.samples;
    if s.status != STATUS_OK || s.period >= end_period {
        return;
    }
    var p: Params;
    var start: vec2<Real>;
    lane_setup(u.lane_offset + local, &p, &start);
    let dt = lane_dt(p);
    let sample_from = u.transient;
    var stick_frac = state_real[r + SR_STICK_FRAC];
    var above_frac = state_real[r + SR_ABOVE_FRAC];
    var stick_period = state_real[r + SR_STICK_PERIOD];
    var above_period = state_real[r + SR_ABOVE_PERIOD];
    var stick_steps = state_word[w + SU_STICK_STEPS];
    var above_steps = state_word[w + SU_ABOVE_STEPS];
    var sampled_steps = state_word[w + SU_SAMPLED_STEPS];
    var episodes = state_word[w + SU_EPISODES];
    var n_samples = state_word[w + SU_SAMPLES];
    for (var i = 0u; i < u.steps_per_dispatch; i++) {
        if s.status != STATUS_OK || s.period >= end_period {
            break;
        }
        let sampling = s.period >= sample_from;
        var times: StepTimes;
        if EVENTS {
            times = lane_step(&s, p, dt);
        } else {
            times = step_smooth(&s, p, dt);
        }
        if s.status != STATUS_OK {
            break;
        }
        if sampling {
            stick_period += times.stick;
            above_period += times.above;
            stick_steps += select(0u, 1u, times.stick_whole);
            above_steps += select(0u, 1u, times.above_whole);
            sampled_steps += 1u;
            episodes += times.stick_entries;
        }
        if s.step == 0u {
            // Period end: fold the period's partial times into the totals.
            stick_frac += stick_period;
            above_frac += above_period;
            stick_period = 0.0;
            above_period = 0.0;
            if s.period > sample_from && n_samples < u.samples {
                let k = local * u.samples + n_samples;
                sample_real[2u * k] = s.x;
                sample_real[2u * k + 1u] = s.y;
                sample_mode[k] = s.mode;
                n_samples += 1u;
            }
        }
    }
    state_real[r + SR_X] = s.x;
    state_real[r + SR_Y] = s.y;
    state_real[r + SR_STICK_FRAC] = stick_frac;
    state_real[r + SR_ABOVE_FRAC] = above_frac;
    state_real[r + SR_STICK_PERIOD] = stick_period;
    state_real[r + SR_ABOVE_PERIOD] = above_period;
    state_real[r + SR_STUCK_AT] = s.stuck_at;
    state_real[r + SR_LAST_STUCK] = s.last_stuck;
    state_real[r + SR_LAST_BROKE] = s.last_broke;
    state_word[w + SU_STUCK] = select(0u, 1u, s.stuck);
    state_word[w + SU_HAS_LAST] = select(0u, 1u, s.has_last);
    state_word[w + SU_MODE] = s.mode;
    state_word[w + SU_STATUS] = s.status;
    state_word[w + SU_PERIOD] = s.period;
    state_word[w + SU_STEP] = s.step;
    state_word[w + SU_STICK_STEPS] = stick_steps;
    state_word[w + SU_ABOVE_STEPS] = above_steps;
    state_word[w + SU_SAMPLED_STEPS] = sampled_steps;
    state_word[w + SU_EPISODES] = episodes;
    state_word[w + SU_SAMPLES] = n_samples;
    if s.status == STATUS_OK && s.period < end_period {
        // Steps still to take, saturated at u32::MAX.
        let periods_left = end_period - s.period;
        var left = 0xffffffffu;
        if periods_left <= 0xffffffffu / u.steps_per_period {
            left = periods_left * u.steps_per_period - s.step;
        }
        atomicMax(&progress[0], left);
    }
}
