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
//   const LYAPUNOV: bool;        carry a tangent vector (largest Lyapunov
//                                exponent, Floquet passes); samples get a
//                                fourth real, the tangent's growth over the
//                                period, and the lane records the modes of
//                                its sampled window (SU_SEQ_*)
//   const REAL_MAX: Real;        largest finite Real
//   const REAL_IS_F64: bool;     Real is f64 (longer Taylor series)
//   fn any_lane(b: bool) -> bool whether b holds on any active lane of the
//                                subgroup (subgroupAny), or on this lane
//                                where the device has no subgroups
//   fn lanes_max(v: u32) -> u32  the largest v over the subgroup's active
//                                lanes (subgroupMax), or v
//   fn lanes_first(id: u32) -> bool whether this is the subgroup's first
//                                active lane, `id` its lane index (true
//                                without subgroups)
//   const TEST_CUT_AT: u32;      0; a test hook otherwise: every pass of
//                                `advance` ends, without its clean exit,
//                                once its subgroup made that many loop
//                                passes, as a driver's loop limit would
//   const STREAM_DENSITY: bool;  write_sample counts each sample into the
//                                density grid instead of storing it (a
//                                streamed density run's variant)
//   const FORCING_TABLE: bool;   step_forcing reads the host's (cos, sin)
//                                table at `desc[u.forcing_table]` (GPUs);
//                                false: it computes them (CPU adapters)
//
// No transcendental function is called anywhere (lavapipe's f64
// cos/sin/exp are wrong): the forcing at step j is cos(2 pi j / N), read
// from a table the host computed in f64, or by an exact octant reduction
// and a Taylor series (step_forcing), and a Taylor rotation gives it at
// sub-step offsets.

// The constants the host shares with this kernel are not written here: the
// header defines each from its one definition in Rust
// (gpu::layout::SHADER_CONSTANTS and REAL_CONSTANTS, where each is
// documented): the mode flags MODE_SLIP_PLUS (x' > v0), MODE_SLIP_MINUS
// (x' < v0) and MODE_STICK (x' = v0, held by static friction) of
// model::Mode; the status flags STATUS_OK, STATUS_LOST_CONTACT (fn(x) <= 0)
// and STATUS_DIVERGED (a NaN, or beyond DIVERGENCE_BOUND) of
// integrate::Status; DIVERGENCE_BOUND and MAX_EVENTS_PER_STEP of
// integrate; WORST_STEP_ITERATIONS, the loop passes one aligned step may
// take; the descriptor's indices DESC_*; AXIS_NONE; the lane word's NO_BIN
// and LANE_MODE_SHIFT; BIN_BLOCK; the density modes DENSITY_*; the lane
// state's reals SR_* and words SU_*, STATE_REALS and STATE_WORDS;
// SEQ_KEPT and SEQ_PER_WORD; FIXED_UNITS_PER_STEP; MAX_ITERATIONS,
// MAX_HALVINGS (of a slip event's lower bracket end) and TANGENT_START (both
// components of a Lyapunov lane's first tangent) of integrate.

const TAU: Real = 6.283185307179586476925286766559;
const PI: Real = 3.1415926535897932384626433832795;
const SQRT_HALF: Real = 0.70710678118654752440084436210485;

// mirror of gpu::pipeline::Uniforms (all u32; 96 bytes)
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
    sample_reals: u32,              // 4: (x, y, mode, growth) records
    iterations_per_dispatch: u32,
    // bin_samples: the density grid's columns and rows, where its x range
    // (lo, hi) sits in `desc`; this chunk's first lane in `lane_word`
    density_nx: u32,
    density_ny: u32,
    density_desc: u32,
    lane_word0: u32,
    // DENSITY_STORE, DENSITY_STREAM or DENSITY_FAILED
    density_mode: u32,
    // FORCING_TABLE: index in `desc` of the forcing table, (cos, sin) of
    // pi i / N for i = 0 ..= 2 N, interleaved (AXIS_NONE without it)
    forcing_table: u32,
    // index in `desc` of the per-lane tangent starts (dx, dy) of a Floquet
    // pass, one pair per lane of the sweep like `starts` (AXIS_NONE:
    // TANGENT_START)
    tangents: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> u: Uniforms;
// base params [0, 8), start x0 y0 [8, 10), user period [10], axis values
// (then per-lane starts, per-lane tangent starts, the density x range, the
// forcing table)
@group(0) @binding(1) var<storage, read> desc: array<Real>;
// per lane of the run: its start mode and density column (NO_BIN & ...)
@group(0) @binding(2) var<storage, read> lane_word: array<u32>;
@group(0) @binding(3) var<storage, read_write> state_real: array<Real>;
@group(0) @binding(4) var<storage, read_write> state_word: array<u32>;
// one record per sample, lane-major: (x, y, mode, tangent growth), the
// mode as a Real (0, 1, 2), the growth 1 without LYAPUNOV. One vector
// store per sample (lavapipe stores lane by lane, and pays for a store's
// lane loop in every iteration of the loop it sits in, sampling or not:
// write_sample runs outside the fast loop).
@group(0) @binding(5) var<storage, read_write> sample_real: array<vec4<Real>>;
// bin_samples: sample counts per (column, row) bin, row-major, then the
// counts of stuck samples in the same layout
@group(0) @binding(6) var<storage, read_write> density: array<atomic<u32>>;
// [0]: the most aligned steps any unfinished lane still has to take after
// this dispatch (atomicMax; the host clears it before a batch's last one);
// [1]: nonzero once any lane of the chunk was cut (the host clears it when
// the chunk starts; bin_samples then counts nothing, as the chunk runs
// again).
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
    // tangent vector (dx, dy), LYAPUNOV only
    dx: Real,
    dy: Real,
    // the modes of the sampled window (SU_SEQ_*), LYAPUNOV only
    seq_len: u32,
    seq: vec2<u32>,
    // spring_stretch(p, x), carried from one evaluation to the next: every
    // RK4 stage set starts where the last one's state was checked (the
    // switch rules, the domain check and the next stage set share it)
    stretch: Real,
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

// The step in progress (mirror of the locals of
// integrate::Stepper::step_with_tangent): its times, the time already
// taken inside it (`offset`), the events located in it, the forcing at
// `offset` (the last event's, for a partial sub-step) and `offset` before
// the last event (the start of the tangent's sub-step).
struct Step {
    times: StepTimes,
    offset: Real,
    events: u32,
    q_start: Real,
    e_offset: Real,
}

fn no_times() -> StepTimes {
    return StepTimes(false, false, 0.0, 0.0, 0u);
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

// The model's forces take the spring stretch at x (`s`, spring_stretch(p,
// x)) as given: the kernel carries it from the state it was taken at, so
// that a step computes each stretch once.

// mirror of model::normal_force
fn normal_force_s(p: Params, s: Real) -> Real {
    return p.g1 - p.alpha * s;
}

// mirror of model::static_force
fn static_force_s(p: Params, x: Real, s: Real, q: Real) -> Real {
    return q - p.c * p.v0 - x * s;
}

// mirror of model::slip_acceleration
fn slip_acceleration(p: Params, x: Real, y: Real, q: Real, sign: Real) -> Real {
    return slip_acceleration_s(p, x, y, spring_stretch(p, x), q, sign);
}

// mirror of model::break_away_margin: |F| - mu_s fn, positive where a
// stuck mass breaks away
fn break_away_margin_s(p: Params, x: Real, s: Real, q: Real) -> Real {
    return abs(static_force_s(p, x, s, q)) - p.mu_s * normal_force_s(p, s);
}

// mirror of model::mode_on_switching_surface
fn mode_on_switching_surface(p: Params, x: Real, s: Real, q: Real) -> u32 {
    let force = static_force_s(p, x, s, q);
    if abs(force) <= p.mu_s * normal_force_s(p, s) {
        return MODE_STICK;
    }
    return select(MODE_SLIP_MINUS, MODE_SLIP_PLUS, force > 0.0);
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
// to the rounding of Real: the last terms kept are a^16/16! and a^17/17!
// in f64, a^8/8! and a^9/9! in f32 (the first left out is below 3e-11).
fn taylor_cos(a: Real) -> Real {
    let a2 = a * a;
    if !REAL_IS_F64 {
        return 1.0 + a2 * (-1.0 / 2.0 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40320.0))));
    }
    return 1.0 + a2 * (-1.0 / 2.0 + a2 * (1.0 / 24.0 + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40320.0
        + a2 * (-1.0 / 3628800.0 + a2 * (1.0 / 479001600.0 + a2 * (-1.0 / 87178291200.0
        + a2 * (1.0 / 20922789888000.0))))))));
}

fn taylor_sin(a: Real) -> Real {
    let a2 = a * a;
    if !REAL_IS_F64 {
        return a * (1.0 + a2 * (-1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362880.0)))));
    }
    return a * (1.0 + a2 * (-1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362880.0
        + a2 * (-1.0 / 39916800.0 + a2 * (1.0 / 6227020800.0 + a2 * (-1.0 / 1307674368000.0
        + a2 * (1.0 / 355687428096000.0)))))))));
}

// The forcing grid of one period: N aligned steps, w dt = 2 pi / N for
// every lane, so the unit forcing at step j is cos(2 pi j / N) whatever w.
struct Grid {
    n: u32,
    table: u32,             // FORCING_TABLE: where the table starts in desc
    eighths: Real,          // 8 / N
    octant: Real,           // 2 pi / (8 N): the angle of one unit of 8 j
    half: vec2<Real>,       // (cos, sin) of a half step, pi / N
    full: vec2<Real>,       // (cos, sin) of a step, 2 pi / N
}

fn grid_new(n: u32) -> Grid {
    let nr = Real(n);
    let half = PI / nr;
    let full = 2.0 * half;
    return Grid(n, u.forcing_table, 8.0 / nr, 0.25 * half,
        vec2<Real>(taylor_cos(half), taylor_sin(half)),
        vec2<Real>(taylor_cos(full), taylor_sin(full)));
}

// Step j's forcing vector: (cos, sin) of 2 pi j / N, and the cos at the
// next half step and step (mirror of integrate::Forcing::aligned, unit
// amplitude). On GPUs (FORCING_TABLE) four loads from the host's table;
// on CPU adapters, where a storage load indexed by lane is a loop over the
// SIMD lanes, computed (forcing_by_octants).
fn step_forcing(g: Grid, j: u32) -> vec4<Real> {
    if FORCING_TABLE {
        return forcing_from_table(g, j);
    }
    return forcing_by_octants(g, j);
}

// step_forcing from the table: entry i, (cos, sin) of pi i / N, at
// desc[g.table + 2 i]; step j is entry 2 j, its half step 2 j + 1, the
// next step 2 j + 2 (j < N, so at most entry 2 N).
fn forcing_from_table(g: Grid, j: u32) -> vec4<Real> {
    let i = g.table + 4u * j;
    return vec4<Real>(desc[i], desc[i + 1u], desc[i + 2u], desc[i + 4u]);
}

// step_forcing computed: the angle is reduced to the nearest eighth of a
// turn q (exactly, in integers: 8 j - q N), its rest |a| <= pi / 8 goes
// through the Taylor series, and the eighth is put back by a rotation.
// Within a few ulps of the host's cos and sin.
fn forcing_by_octants(g: Grid, j: u32) -> vec4<Real> {
    let q = u32(round(Real(j) * g.eighths));
    let a = Real(i32(8u * j) - i32(q * g.n)) * g.octant;
    var c = taylor_cos(a);
    var s = taylor_sin(a);
    if (q & 1u) != 0u {
        // + pi / 4
        let c1 = SQRT_HALF * (c - s);
        s = SQRT_HALF * (c + s);
        c = c1;
    }
    // + (q / 2) pi / 2
    let quarter = (q >> 1u) & 3u;
    if quarter == 1u {
        let c1 = -s;
        s = c;
        c = c1;
    } else if quarter == 2u {
        c = -c;
        s = -s;
    } else if quarter == 3u {
        let c1 = s;
        s = -c;
        c = c1;
    }
    return vec4<Real>(c, s, c * g.half.x - s * g.half.y, c * g.full.x - s * g.full.y);
}

// The aligned forcing f cos(w (j + i/2) dt), i = 0, 1, 2, from step j's
// forcing vector.
fn forcing_aligned3(p: Params, tj: vec4<Real>) -> vec3<Real> {
    return select(p.f * tj.xzw, vec3<Real>(p.f), p.w == 0.0);
}

// forcing_at from step j's forcing vector.
fn forcing_at_cs(p: Params, tj: vec4<Real>, theta: Real) -> Real {
    let a = p.w * theta;
    return select(p.f * (tj.x * taylor_cos(a) - tj.y * taylor_sin(a)), p.f, p.w == 0.0);
}

// slip_acceleration with the spring stretch at x given.
fn slip_acceleration_s(p: Params, x: Real, y: Real, s: Real, q: Real, sign: Real) -> Real {
    return q - p.c * y - x * s - sign * p.mu_k * normal_force_s(p, s);
}

// mirror of integrate::rk4_slip, with the first stage's stretch `s1` and
// h / 6 (`h6`, a division saved per whole step) given, returning (x, y, stretch at the last stage). With `stuck` the
// last stage is taken at `x_stick` instead (x, y are then meaningless):
// the one stretch a stuck lane's break-away margin needs.
fn rk4_stages(p: Params, sign: Real, x: Real, y: Real, s1: Real, h: Real, h6: Real, q: vec3<Real>,
    stuck: bool, x_stick: Real) -> vec3<Real> {
    let a1 = slip_acceleration_s(p, x, y, s1, q.x, sign);
    let x2 = x + 0.5 * h * y;
    let y2 = y + 0.5 * h * a1;
    let a2 = slip_acceleration_s(p, x2, y2, spring_stretch(p, x2), q.y, sign);
    let x3 = x + 0.5 * h * y2;
    let y3 = y + 0.5 * h * a2;
    let a3 = slip_acceleration_s(p, x3, y3, spring_stretch(p, x3), q.y, sign);
    let x4 = select(x + h * y3, x_stick, stuck);
    let y4 = y + h * a3;
    let s4 = spring_stretch(p, x4);
    let a4 = slip_acceleration_s(p, x4, y4, s4, q.z, sign);
    return vec3<Real>(
        x + h6 * (y + 2.0 * y2 + 2.0 * y3 + y4),
        y + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        s4,
    );
}

// mirror of model::restoring_slope
fn restoring_slope(p: Params, x: Real) -> Real {
    let r2 = x * x + p.alpha * p.alpha;
    return 1.0 - p.alpha * p.alpha / (r2 * sqrt(r2));
}

// mirror of model::normal_force_slope
fn normal_force_slope(p: Params, x: Real) -> Real {
    let r2 = x * x + p.alpha * p.alpha;
    return -p.alpha * x / (r2 * sqrt(r2));
}

// mirror of model::slip_acceleration_slope
fn slip_acceleration_slope(p: Params, x: Real, sign: Real) -> Real {
    return -restoring_slope(p, x) - sign * p.mu_k * normal_force_slope(p, x);
}

// mirror of integrate::rk4_tangent: the variational RK4 over rk4_slip's
// stage states.
fn rk4_tangent(p: Params, sign: Real, x: Real, y: Real, d: vec2<Real>, h: Real, q: vec3<Real>) -> vec2<Real> {
    let a1 = slip_acceleration(p, x, y, q.x, sign);
    let x2 = x + 0.5 * h * y;
    let y2 = y + 0.5 * h * a1;
    let a2 = slip_acceleration(p, x2, y2, q.y, sign);
    let x3 = x + 0.5 * h * y2;
    let y3 = y + 0.5 * h * a2;
    let x4 = x + h * y3;
    let k1x = d.y;
    let k1y = slip_acceleration_slope(p, x, sign) * d.x - p.c * d.y;
    let k2x = d.y + 0.5 * h * k1y;
    let k2y = slip_acceleration_slope(p, x2, sign) * (d.x + 0.5 * h * k1x) - p.c * (d.y + 0.5 * h * k1y);
    let k3x = d.y + 0.5 * h * k2y;
    let k3y = slip_acceleration_slope(p, x3, sign) * (d.x + 0.5 * h * k2x) - p.c * (d.y + 0.5 * h * k2y);
    let k4x = d.y + h * k3y;
    let k4y = slip_acceleration_slope(p, x4, sign) * (d.x + h * k3x) - p.c * (d.y + h * k3y);
    return vec2<Real>(
        d.x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        d.y + h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y),
    );
}

// d/dt f cos(w t) = -f w sin(w t) at offset `theta` inside step j, from
// its forcing vector (mirror of integrate::Forcing::rate):
// sin(w (t_j + theta)) = S_j cos(w theta) + C_j sin(w theta).
fn forcing_rate(p: Params, tj: vec4<Real>, theta: Real) -> Real {
    if p.w == 0.0 {
        return 0.0;
    }
    let a = p.w * theta;
    return -p.f * p.w * (tj.y * taylor_cos(a) + tj.x * taylor_sin(a));
}

// mirror of integrate::Stepper::saltation: the tangent across a switch
// from mode `from_mode` to `to_mode` at x (on the switching surface), offset `theta`
// inside the step whose forcing vector is `tj`.
fn saltation(p: Params, d: vec2<Real>, x: Real, tj: vec4<Real>, theta: Real, from_mode: u32, to_mode: u32) -> vec2<Real> {
    let q = forcing_at_cs(p, tj, theta);
    var out = d;
    if from_mode == MODE_STICK {
        // Transition::BrokeAway
        let sign = slip_sign(to_mode);
        let g_x = sign * (-restoring_slope(p, x)) - p.mu_s * normal_force_slope(p, x);
        let g_t = sign * forcing_rate(p, tj, theta);
        let dg_dt = g_x * p.v0 + g_t;
        if dg_dt != 0.0 {
            out.y += slip_acceleration(p, x, p.v0, q, sign) * g_x / dg_dt * d.x;
        }
    } else if to_mode == MODE_STICK {
        // Transition::Stuck
        out.y = 0.0;
    } else if to_mode != from_mode {
        // Transition::Crossed
        out.y *= slip_acceleration(p, x, p.v0, q, slip_sign(to_mode)) / slip_acceleration(p, x, p.v0, q, slip_sign(from_mode));
    }
    return out;
}

fn reached(v: Real, goal: Real) -> bool {
    return (v <= 0.0) == (goal <= 0.0);
}

// The kernel's two loops. llvmpipe runs every branch of an `if` for all
// lanes of a SIMD group (masked), so an iteration costs the sum of all its
// branches, and only a loop's exit is a real jump. Hence:
// - the fast loop: whole steps from a step boundary with no event inside
//   (one RK4 stage set, the event test, the new position's stretch), the
//   common case, in batches between subgroup votes;
// - the event loop, entered only while some lane of the subgroup is inside
//   a step: each of its iterations makes one evaluation per lane (an RK4
//   sub-step, or a break-away margin) and each lane advances its own event
//   machine, so that lanes need not wait for one another's searches; lanes
//   on a step boundary take whole steps in it too. Its iteration takes one
//   RK4 stage set whose last stage doubles as a stuck lane's margin, one
//   spring stretch at the new position (shared by the switch rules, the
//   domain check and the next stage set), two Taylor forcings, and event
//   bookkeeping by selects.
// Phases of the per-lane event machine:
//   SUBSTEP: the rest of the current step from `offset` in the lane's mode
//            (integrate::Stepper::stick_substep / slip_substep, first part)
//   LOW:     break-away margin at the sub-step start (the bracket's lower end)
//   HALVE:   moving the lower end off the surface (the 60 halvings)
//   ROOT:    integrate::events::find_root, one function value per iteration
const PHASE_SUBSTEP: u32 = 0u;
const PHASE_LOW: u32 = 1u;
const PHASE_HALVE: u32 = 2u;
const PHASE_ROOT: u32 = 3u;

// The sub-step under an event search (mirror of the search in
// integrate::Stepper::slip_substep and stick_substep, and of the bracket of
// integrate::events::find_root): the search's phase, the sub-step's start
// (x0, y0), its spring stretch s0, length h and forcing q (start, middle,
// end); the bracket [lo, hi] of the event's offset with the event
// function's values there and the goal side, the Illinois bookkeeping, the
// position and forcing at the upper end, and the halvings of the lower end.
struct Search {
    phase: u32,
    x0: Real,
    y0: Real,
    s0: Real,
    h: Real,
    q: vec3<Real>,
    lo: Real,
    hi: Real,
    f_lo: Real,
    f_hi: Real,
    goal: Real,
    tol: Real,
    side: i32,
    evals: u32,
    x_hi: Real,
    q_hi: Real,
    trial: Real,
    halvings: u32,
}

// The event a search found: at offset `theta` into its sub-step, the
// position `x` there (slip) and the forcing `q` there.
struct Event {
    found: bool,
    theta: Real,
    x: Real,
    q: Real,
}

// The offset the lane evaluates next: the rest of the step `h` between
// searches; the sub-step's start (the lower end's margin); half the last
// trial (the halvings); the Illinois point of the bracket, bisection where
// it falls outside (mirror of integrate::events::find_root).
fn search_offset(m: Search, h: Real) -> Real {
    if m.phase == PHASE_LOW {
        return 0.0;
    } else if m.phase == PHASE_HALVE {
        return 0.5 * m.trial;
    } else if m.phase == PHASE_ROOT {
        let theta = (m.lo * m.f_hi - m.hi * m.f_lo) / (m.f_hi - m.f_lo);
        return select(0.5 * (m.lo + m.hi), theta, theta > m.lo && theta < m.hi);
    }
    return h;
}

// A search begins: the sub-step of length h from the lane's state has an
// event (`e`, its evaluation at h; `fb` the rotated forcing there). Mirror
// of integrate::Stepper::slip_substep / stick_substep up to find_root: the
// bracket [0, h], its upper end at h (slip: the aligned end point; stick:
// the rotation at it, as stick_substep's final forcing.at); a stuck lane
// first takes the margin at the start, a slipping one starts on or off the
// surface (g(0) = sign (y0 - v0)).
fn search_begin(p: Params, stuck: bool, sign: Real, s: Lane, h: Real, q: vec3<Real>, e: Eval,
    fb: Real) -> Search {
    var m = Search(PHASE_ROOT, s.x, s.y, s.stretch, h, q, 0.0, h, 0.0, e.value, e.value,
        2.0 * REAL_EPS * max(abs(h), REAL_MIN_POSITIVE), 0, 0u, e.x, select(q.z, fb, stuck), 0.0, 0u);
    if stuck {
        m.phase = PHASE_LOW;
    } else {
        m.f_lo = sign * (s.y - p.v0);
        if m.f_lo <= 0.0 {
            m.phase = PHASE_HALVE;
            m.trial = h;
        }
    }
    return m;
}

// One evaluation `e` at offset theta taken into the search (mirror of one
// iteration of integrate::events::find_root, and of the margin and the
// halvings before it): returns the event once found.
fn search_update(m: ptr<function, Search>, e: Eval, theta: Real, fb: Real) -> Event {
    let value = e.value;
    if (*m).phase == PHASE_LOW {
        (*m).f_lo = min(value, 0.0);
        (*m).phase = PHASE_ROOT;
    } else if (*m).phase == PHASE_HALVE {
        (*m).trial = theta;
        (*m).halvings += 1u;
        if value > 0.0 {
            (*m).lo = theta;
            (*m).f_lo = value;
            (*m).phase = PHASE_ROOT;
        } else if (*m).halvings >= MAX_HALVINGS {
            // It never left the surface: the switch is at the start.
            return Event(true, 0.0, (*m).x0, (*m).q.x);
        }
    } else {
        // PHASE_ROOT: one step of the Illinois regula falsi.
        (*m).evals += 1u;
        if value == 0.0 {
            return Event(true, theta, e.x, fb);
        } else if reached(value, (*m).goal) {
            (*m).hi = theta;
            (*m).f_hi = value;
            (*m).x_hi = e.x;
            (*m).q_hi = fb;
            if (*m).side == -1 {
                (*m).f_lo *= 0.5;
            }
            (*m).side = -1;
        } else {
            (*m).lo = theta;
            (*m).f_lo = value;
            if (*m).side == 1 {
                (*m).f_hi *= 0.5;
            }
            (*m).side = 1;
        }
    }
    return Event(false, 0.0, 0.0, 0.0);
}

// The mode after an event at x (stretch s_cur there, forcing q): a stuck
// lane breaks away to the side of the static force; a slipping one on the
// surface sticks or crosses (mirror of model::mode_on_switching_surface).
fn mode_after_event(p: Params, stuck: bool, x: Real, s_cur: Real, q: Real) -> u32 {
    if stuck {
        return select(MODE_SLIP_MINUS, MODE_SLIP_PLUS, static_force_s(p, x, s_cur, q) > 0.0);
    }
    return mode_on_switching_surface(p, x, s_cur, q);
}

// Appends `mode` to the lane's mode sequence (mirror of
// integrate::ModeSequence::push): the first SEQ_KEPT modes are kept, 2 bits
// each, and the count saturates.
fn seq_push(s: ptr<function, Lane>, mode: u32) {
    let i = (*s).seq_len;
    let bits = mode << (2u * (i % SEQ_PER_WORD));
    if i < SEQ_PER_WORD {
        (*s).seq.x |= bits;
    } else if i < SEQ_KEPT {
        (*s).seq.y |= bits;
    }
    (*s).seq_len = select(i + 1u, i, i == 0xffffffffu);
}

// The switch into `new_mode` with its stick-segment bookkeeping (mirror of
// integrate's Transition::BrokeAway and Transition::Stuck handling in
// LaneRun::advance), a stick entry counted, and in the sampled window
// (`sampling`: the step began there) the new mode recorded, unless the
// switch is a graze (the mode stays; mirror of LaneRun::advance's
// on_event).
fn switch_mode(s: ptr<function, Lane>, cur: ptr<function, Step>, stuck: bool, new_mode: u32,
    sampling: bool) {
    if stuck {
        // Transition::BrokeAway
        if (*s).stuck {
            (*s).last_stuck = (*s).stuck_at;
            (*s).last_broke = (*s).x;
            (*s).has_last = true;
            (*s).stuck = false;
        }
    } else if new_mode == MODE_STICK {
        // Transition::Stuck
        (*s).stuck_at = (*s).x;
        (*s).stuck = true;
    }
    if LYAPUNOV && sampling && new_mode != (*s).mode {
        seq_push(s, new_mode);
    }
    (*s).mode = new_mode;
    if new_mode == MODE_STICK {
        (*cur).times.stick_entries += 1u;
    }
}

// One evaluation of a lane's sub-step: from (x0, y0), spring stretch s0,
// over h (h6 = h / 6) with the forcing q at its start, middle and end, in
// the lane's mode. Slipping: the RK4 stage set; stuck: the exact stick
// motion, the stage set's last stage taken at the stick position for the
// stretch there. `value` is the event function at the end: sign (y - v0)
// slipping, the break-away margin |F| - mu_s fn stuck. This and
// take_substep are the one definition of a step's arithmetic: the fast
// loop's whole steps and the event loop's sub-steps both call them.
struct Eval {
    x: Real,
    y: Real,
    value: Real,
}

fn eval_substep(p: Params, stuck: bool, sign: Real, x0: Real, y0: Real, s0: Real, h: Real, h6: Real,
    q: vec3<Real>) -> Eval {
    let x_stick = x0 + p.v0 * h;
    let xy = rk4_stages(p, sign, x0, y0, s0, h, h6, q, stuck, x_stick);
    var value = sign * (xy.y - p.v0);
    if stuck {
        value = break_away_margin_s(p, x_stick, xy.z, q.z);
    }
    return Eval(select(xy.x, x_stick, stuck), select(xy.y, y0, stuck), value);
}

// Whether the evaluated sub-step ends in its mode: still above (below) the
// belt speed slipping, still held stuck.
fn ends_without_event(stuck: bool, value: Real) -> bool {
    return select(value > 0.0, value <= 0.0, stuck);
}

// The sub-step `e` evaluated, taken: the tangent carried over it (slip), the
// lane moved to its end, its time counted in the lane's mode.
fn take_substep(s: ptr<function, Lane>, cur: ptr<function, Step>, p: Params, e: Eval, stuck: bool,
    sign: Real, h: Real, q: vec3<Real>, whole: bool) {
    if LYAPUNOV && !stuck {
        let d = rk4_tangent(p, sign, (*s).x, (*s).y, vec2<Real>((*s).dx, (*s).dy), h, q);
        (*s).dx = d.x;
        (*s).dy = d.y;
    }
    (*s).x = e.x;
    (*s).y = e.y;
    add_time(cur, (*s).mode, h, whole);
}

// Time h in `mode` counted into the step (mirror of the `match s.mode` of
// Stepper::step_with_tangent): a whole step as a flag, a part of one as
// time.
fn add_time(cur: ptr<function, Step>, mode: u32, h: Real, whole: bool) {
    if mode == MODE_STICK {
        if whole { (*cur).times.stick_whole = true; } else { (*cur).times.stick += h; }
    } else if mode == MODE_SLIP_PLUS {
        if whole { (*cur).times.above_whole = true; } else { (*cur).times.above += h; }
    }
}

// The uniforms the loops read, read once (a uniform read inside a loop is
// a gather lane by lane on CPU adapters).
struct Run {
    steps_per_period: u32,
    transient: u32,
    samples: u32,
    end_period: u32,
    steps_per_dispatch: u32,
    iterations: u32,
}

fn advance_step_index(s: ptr<function, Lane>, run: Run) {
    (*s).step += 1u;
    if (*s).step == run.steps_per_period {
        (*s).step = 0u;
        (*s).period += 1u;
    }
}

// The lane's statistics over the sampled window (mirror of
// integrate::LaneStats, with f32-exact whole-step counts), its samples
// written, and the steps taken in this dispatch.
struct Acc {
    stick_frac: Real,
    above_frac: Real,
    // f32 lanes: the folded times in fixed point (SU_STICK_Q, SU_ABOVE_Q)
    stick_q: vec2<u32>,
    above_q: vec2<u32>,
    // fixed-point units per unit of time, 2^20 / dt
    fixed_scale: Real,
    stick_period: Real,
    above_period: Real,
    stick_steps: u32,
    above_steps: u32,
    sampled_steps: u32,
    episodes: u32,
    n_samples: u32,
    steps: u32,
    // a period ended: its sample (the lane's state and `growth`) is to be
    // written (write_sample), outside the fast loop
    due: bool,
    growth: Real,
    // the due sample's index j in the sampled window (period transient + 1 + j)
    sample_index: u32,
}

// mirror of integrate::Stepper::domain_check, on a new state (its
// `stretch` taken there).
fn domain_status(p: Params, s: Lane) -> u32 {
    if !(abs(s.x) <= DIVERGENCE_BOUND && abs(s.y) <= DIVERGENCE_BOUND) {
        return STATUS_DIVERGED;
    } else if normal_force_s(p, s.stretch) <= 0.0 {
        return STATUS_LOST_CONTACT;
    }
    return STATUS_OK;
}

// A completed step (mirror of integrate::LaneRun::advance): the step index
// moves on and the step's times are counted in the sampled window (a
// period end, step index 0, is then taken by period_end). Returns false
// when the new state left the domain (`status`, now the lane's).
fn end_step(s: ptr<function, Lane>, a: ptr<function, Acc>, times: StepTimes, status: u32,
    run: Run) -> bool {
    let sampling_step = (*s).period >= run.transient;
    advance_step_index(s, run);
    if status != STATUS_OK {
        (*s).status = status;
        return false;
    }
    (*a).steps += 1u;
    if sampling_step {
        (*a).stick_period += times.stick;
        (*a).above_period += times.above;
        (*a).stick_steps += select(0u, 1u, times.stick_whole);
        (*a).above_steps += select(0u, 1u, times.above_whole);
        (*a).sampled_steps += 1u;
        (*a).episodes += times.stick_entries;
    }
    return true;
}

// A 64-bit count (low, high words) plus v time units of `scale` per unit of
// time, rounded: integer sums lose nothing and no compiler reorders them.
fn fixed_add(q: vec2<u32>, v: Real, scale: Real) -> vec2<u32> {
    let lo = q.x + u32(round(v * scale));
    return vec2<u32>(lo, q.y + select(0u, 1u, lo < q.x));
}

// A period end (mirror of integrate::LaneRun::advance): the period's
// partial times are folded into the totals, the tangent renormalised, and
// a sample is due in the sampled window.
fn period_end(s: ptr<function, Lane>, a: ptr<function, Acc>, run: Run) {
    if REAL_IS_F64 {
        (*a).stick_frac += (*a).stick_period;
        (*a).above_frac += (*a).above_period;
    } else {
        (*a).stick_q = fixed_add((*a).stick_q, (*a).stick_period, (*a).fixed_scale);
        (*a).above_q = fixed_add((*a).above_q, (*a).above_period, (*a).fixed_scale);
    }
    (*a).stick_period = 0.0;
    (*a).above_period = 0.0;
    if LYAPUNOV && (*s).period == run.transient {
        // The sampled window starts: its sequence with the mode here.
        seq_push(s, (*s).mode);
    }
    // Renormalise the tangent once a period (mirror of
    // integrate::LaneRun::advance); its growth is stored with the
    // sample, the host takes the logarithm (no ln on the device).
    var growth: Real = 1.0;
    if LYAPUNOV {
        let norm = sqrt((*s).dx * (*s).dx + (*s).dy * (*s).dy);
        if norm > 0.0 && norm <= REAL_MAX {
            (*s).dx /= norm;
            (*s).dy /= norm;
            growth = norm;
        }
    }
    (*a).growth = growth;
    (*a).due = (*s).period > run.transient && (*a).n_samples < run.samples;
    (*a).sample_index = (*s).period - run.transient - 1u;
}

// Whether a lane on a step boundary, `steps` steps into this dispatch and
// `it` loop passes into it (its subgroup's passes, see `advance`), stops
// here: its schedule ended, its steps per dispatch are taken, or the passes
// left do not cover the worst step.
fn out_of_budget(s: Lane, steps: u32, it: u32, run: Run) -> bool {
    return s.period >= run.end_period || steps >= run.steps_per_dispatch
        || it + WORST_STEP_ITERATIONS > run.iterations;
}

// Writes the due sample: the lane's state, unchanged since its period ended,
// with its mode and index j in one real, mode + 4 j (exact: the host
// limits j below 2^22 in f32), which the host checks against the record's
// place.
// (A store is a loop over the SIMD lanes on CPU adapters, paid by every
// iteration of the loop it sits in, so the fast loop leaves it to here.)
// A streamed density run stores no sample: it counts it into the grid now.
fn write_sample(a: ptr<function, Acc>, s: Lane, local: u32, run: Run) {
    if STREAM_DENSITY {
        bin_sample(lane_column(local), s.x, s.mode);
    } else {
        let tag = Real(s.mode) + 4.0 * Real((*a).sample_index);
        sample_real[local * run.samples + (*a).n_samples] = vec4<Real>(s.x, s.y, tag, (*a).growth);
    }
    (*a).n_samples += 1u;
    (*a).due = false;
}

// Counts one sample (x, and whether it was taken stuck) into the density
// grid's bin of column `column` (mirror of sweep::density::DensityGrid::add).
fn bin_sample(column: u32, x: Real, mode: u32) {
    if column == NO_BIN {
        return;
    }
    let nx = u.density_nx;
    let ny = u.density_ny;
    let lo = desc[u.density_desc];
    let hi = desc[u.density_desc + 1u];
    let span = select(Real(1.0), hi - lo, hi > lo);
    let f = (x - lo) / span;
    if f >= 0.0 && f <= 1.0 {
        let cell = min(u32(f * Real(ny)), ny - 1u) * nx + column;
        atomicAdd(&density[cell], 1u);
        if mode == MODE_STICK {
            atomicAdd(&density[nx * ny + cell], 1u);
        }
    }
}

// The density column of chunk lane `local` (NO_BIN: none).
fn lane_column(local: u32) -> u32 {
    return lane_word[u.lane_word0 + local] & NO_BIN;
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
    // The start's mode comes from the host, decided in f64 as the
    // reference decides it (integrate::LaneState::start): an f32 comparison
    // of y0 with v0 could see equal values that differ.
    let w = local * STATE_WORDS;
    let mode = lane_word[u.lane_word0 + local] >> LANE_MODE_SHIFT;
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
    // A Floquet pass's lane starts its tangent where the host says, the
    // others at TANGENT_START (mirror of integrate's LaneRun::new).
    var d = vec2<Real>(TANGENT_START, TANGENT_START);
    if LYAPUNOV && u.tangents != AXIS_NONE {
        let at = u.tangents + 2u * (u.lane_offset + local);
        d = vec2<Real>(desc[at], desc[at + 1u]);
    }
    state_real[r + SR_DX] = d.x;
    state_real[r + SR_DY] = d.y;
    state_word[w + SU_MODE] = mode;
    state_word[w + SU_STATUS] = STATUS_OK;
    for (var i = SU_PERIOD; i < STATE_WORDS; i++) {
        state_word[w + i] = 0u;
    }
    if LYAPUNOV && u.transient == 0u {
        // No transient: the sampled window starts here, with the start mode.
        state_word[w + SU_SEQ_LEN] = 1u;
        state_word[w + SU_SEQ0] = mode;
    }
}

// A lane's state from its state reals (from r) and words (from w); its
// `stretch` is left to the caller, who knows the parameters.
fn load_lane(r: u32, w: u32) -> Lane {
    var s = Lane(state_real[r + SR_X], state_real[r + SR_Y], state_word[w + SU_MODE],
        state_word[w + SU_STATUS], state_word[w + SU_PERIOD], state_word[w + SU_STEP],
        state_real[r + SR_STUCK_AT], state_word[w + SU_STUCK] != 0u,
        state_real[r + SR_LAST_STUCK], state_real[r + SR_LAST_BROKE], state_word[w + SU_HAS_LAST] != 0u,
        state_real[r + SR_DX], state_real[r + SR_DY], 0u, vec2<u32>(0u), 0.0);
    if LYAPUNOV {
        s.seq_len = state_word[w + SU_SEQ_LEN];
        s.seq = vec2<u32>(state_word[w + SU_SEQ0], state_word[w + SU_SEQ1]);
    }
    return s;
}

// A lane's statistics so far, with nothing yet taken in this dispatch.
fn load_acc(r: u32, w: u32, dt: Real) -> Acc {
    return Acc(state_real[r + SR_STICK_FRAC], state_real[r + SR_ABOVE_FRAC],
        vec2<u32>(state_word[w + SU_STICK_Q], state_word[w + SU_STICK_Q + 1u]),
        vec2<u32>(state_word[w + SU_ABOVE_Q], state_word[w + SU_ABOVE_Q + 1u]),
        FIXED_UNITS_PER_STEP / dt,
        state_real[r + SR_STICK_PERIOD], state_real[r + SR_ABOVE_PERIOD],
        state_word[w + SU_STICK_STEPS], state_word[w + SU_ABOVE_STEPS],
        state_word[w + SU_SAMPLED_STEPS], state_word[w + SU_EPISODES],
        state_word[w + SU_SAMPLES], 0u, false, 1.0, 0u);
}

// Stores a lane's state (the inverse of load_lane).
fn store_lane(r: u32, w: u32, s: Lane) {
    state_real[r + SR_X] = s.x;
    state_real[r + SR_Y] = s.y;
    state_real[r + SR_STUCK_AT] = s.stuck_at;
    state_real[r + SR_LAST_STUCK] = s.last_stuck;
    state_real[r + SR_LAST_BROKE] = s.last_broke;
    state_real[r + SR_DX] = s.dx;
    state_real[r + SR_DY] = s.dy;
    state_word[w + SU_STUCK] = select(0u, 1u, s.stuck);
    state_word[w + SU_HAS_LAST] = select(0u, 1u, s.has_last);
    state_word[w + SU_MODE] = s.mode;
    state_word[w + SU_STATUS] = s.status;
    state_word[w + SU_PERIOD] = s.period;
    state_word[w + SU_STEP] = s.step;
    if LYAPUNOV {
        state_word[w + SU_SEQ_LEN] = s.seq_len;
        state_word[w + SU_SEQ0] = s.seq.x;
        state_word[w + SU_SEQ1] = s.seq.y;
    }
}

// Stores a lane's statistics (the inverse of load_acc): the partial times,
// folded and of the current period, the f32 lanes' fixed-point folded
// times, the counts.
fn store_acc(r: u32, w: u32, acc: Acc) {
    state_real[r + SR_STICK_FRAC] = acc.stick_frac;
    state_real[r + SR_ABOVE_FRAC] = acc.above_frac;
    state_real[r + SR_STICK_PERIOD] = acc.stick_period;
    state_real[r + SR_ABOVE_PERIOD] = acc.above_period;
    state_word[w + SU_STICK_Q] = acc.stick_q.x;
    state_word[w + SU_STICK_Q + 1u] = acc.stick_q.y;
    state_word[w + SU_ABOVE_Q] = acc.above_q.x;
    state_word[w + SU_ABOVE_Q + 1u] = acc.above_q.y;
    state_word[w + SU_STICK_STEPS] = acc.stick_steps;
    state_word[w + SU_ABOVE_STEPS] = acc.above_steps;
    state_word[w + SU_SAMPLED_STEPS] = acc.sampled_steps;
    state_word[w + SU_EPISODES] = acc.episodes;
    state_word[w + SU_SAMPLES] = acc.n_samples;
}

// mirror of integrate::Stepper: what every step of a lane holds fixed, its
// parameters, its step dt (and dt / 6, a division saved per whole step)
// and the forcing grid of its period.
struct Stepper {
    p: Params,
    dt: Real,
    dt6: Real,
    grid: Grid,
}

// The loop passes of this invocation's subgroup so far (`it`, over every
// loop of `advance` and of the loops it calls) and how its pass ends:
// `done`, the lane stopped on a step boundary (or left the domain), its
// clean exit; `cut`, the TEST_CUT_AT hook ended the pass as a driver's
// loop limit would.
// lavapipe keeps one loop limiter per shader function and SIMD group,
// decremented per back-edge of every loop, and ends all loops of an
// invocation after 65535 back-edges in all, silently. It inlines every
// helper into its entry point first, so fast_loop's and event_loop's loops
// count with advance's own (on lavapipe, a helper's loop of 40002 passes
// after one of 40002 in its caller stops short; two of 20002 both run to
// the end); a driver that kept a limiter per helper would count fewer
// back-edges than `it` does, never more. So the outer and event loops
// count a pass at their top, the fast loop a whole batch's worth at its
// top, the same for every lane; lanes enter each loop together and leave
// it together (the votes) or for good (`done`), so every lane still in a
// loop holds the number of back-edges its SIMD group took, which a driver
// may bound.
struct Passes {
    it: u32,
    done: bool,
    cut: bool,
}

// The smooth benchmark kernel's step (EVENTS false; no CPU twin): slip
// with the friction sign of the current side (rk4_slip), no event
// location, no stick.
fn smooth_step(s: ptr<function, Lane>, cur: ptr<function, Step>, st: Stepper, qa: vec3<Real>) {
    let above = (*s).y >= st.p.v0;
    let sign = select(Real(-1.0), Real(1.0), above);
    (*cur).times.above_whole = above;
    if LYAPUNOV {
        let d = rk4_tangent(st.p, sign, (*s).x, (*s).y, vec2<Real>((*s).dx, (*s).dy), st.dt, qa);
        (*s).dx = d.x;
        (*s).dy = d.y;
    }
    let xy = rk4_stages(st.p, sign, (*s).x, (*s).y, (*s).stretch, st.dt, st.dt6, qa, false, 0.0);
    (*s).x = xy.x;
    (*s).y = xy.y;
    (*s).mode = select(MODE_SLIP_MINUS, MODE_SLIP_PLUS, xy.y >= st.p.v0);
}

// A whole step from a step boundary, taken when it has no event inside
// (mirror of integrate::Stepper::step whose first sub-step ends in its
// mode: the `None` arm, offset 0): the event loop's evaluation of the
// step, by the same functions. Returns true, the lane untouched, when the
// step has an event. The smooth kernel's step is smooth_step.
fn whole_step(s: ptr<function, Lane>, cur: ptr<function, Step>, st: Stepper, qa: vec3<Real>) -> bool {
    var event = false;
    if !EVENTS {
        smooth_step(s, cur, st, qa);
    } else {
        let stuck = (*s).mode == MODE_STICK;
        let sign = slip_sign((*s).mode);
        let e = eval_substep(st.p, stuck, sign, (*s).x, (*s).y, (*s).stretch, st.dt, st.dt6, qa);
        event = !ends_without_event(stuck, e.value);
        if !event {
            take_substep(s, cur, st.p, e, stuck, sign, st.dt, qa, true);
        }
    }
    return event;
}

// A period end taken (mirror of LaneRun::advance at step 0): the period's
// times folded (period_end) and its sample written, when one is due.
fn close_period(s: ptr<function, Lane>, acc: ptr<function, Acc>, local: u32, run: Run) {
    period_end(s, acc, run);
    if (*acc).due {
        write_sample(acc, *s, local, run);
    }
}

// Whole steps per lane between two subgroup votes of the fast loop: on
// lavapipe a vote and a pass of a loop cost about as much as a step, so
// they are shared by 16 steps; a blocked lane waits 7.5 of them on average,
// three times a period (2 events and a sample), 4.5% of 500 steps.
const FAST_BATCH: u32 = 16u;

// The fast loop: whole steps from a step boundary, no event inside, in
// batches of FAST_BATCH (mirror of Stepper::run's steps, each followed by
// LaneRun::advance's bookkeeping). A lane whose step has an event leaves
// it untaken, and one whose period ended has a sample due: either blocks
// the lane, and after the batch every lane of the subgroup leaves together
// (a subgroup vote per batch, not per step) for the sample store and the
// event loop. Returns whether the lane's period ended.
fn fast_loop(s: ptr<function, Lane>, acc: ptr<function, Acc>, n: ptr<function, Passes>, st: Stepper,
    run: Run) -> bool {
    var blocked = false;
    var period_ended = false;
    // Step j's forcing vector, and the next step's, computed while this
    // step's RK4 runs (it depends on j only): off the critical path.
    var tj = step_forcing(st.grid, (*s).step);
    loop {
        if TEST_CUT_AT != 0u && (*n).it >= TEST_CUT_AT {
            (*n).cut = true;
            break;
        }
        // A batch costs its subgroup at most FAST_BATCH + 2 passes (its
        // steps, the pass that ends the batch, this loop's pass), counted
        // for every lane alike, so that the counts stay the subgroup's;
        // a lane starts one only while the passes left cover it and the
        // worst step after it.
        if (*s).period >= run.end_period
            || (*n).it + FAST_BATCH + 2u + WORST_STEP_ITERATIONS > run.iterations {
            (*n).done = true;
            break;
        }
        (*n).it += FAST_BATCH + 2u;
        for (var k = 0u; k < FAST_BATCH; k++) {
            if blocked || (*n).done {
                break;
            }
            if (*acc).steps >= run.steps_per_dispatch {
                (*n).done = true;
                break;
            }
            let next = (*s).step + 1u;
            let tj_next = step_forcing(st.grid, select(next, 0u, next == run.steps_per_period));
            var cur = Step(no_times(), 0.0, 0u, 0.0, 0.0);
            if whole_step(s, &cur, st, forcing_aligned3(st.p, tj)) {
                blocked = true;
            } else {
                (*s).stretch = spring_stretch(st.p, (*s).x);
                tj = tj_next;
                if !end_step(s, acc, cur.times, domain_status(st.p, *s), run) {
                    (*n).done = true;
                    break;
                }
                period_ended = (*s).step == 0u;
                blocked = period_ended;
            }
        }
        if (*n).done || (*n).cut || any_lane(blocked) {
            break;
        }
    }
    return period_ended;
}

// One evaluation of the event loop: the stretch of the step it covers, its
// forcing, and what the lane's mode gives there (`e`).
struct Trial {
    h: Real,            // the rest of the step, dt - offset
    whole: bool,        // the rest is the whole step (offset 0)
    theta: Real,        // the length evaluated, from the sub-step's start
    q: vec3<Real>,      // the forcing at its start, middle and end
    fb: Real,           // the Taylor forcing at its end
    e: Eval,
}

// The lane's next evaluation (mirror of the evaluations of
// integrate::Stepper::slip_substep, rk4_slip over the rest of the step
// and its `substep(theta)` at find_root's points, and of stick_substep's
// x_end and `margin(theta)`): the rest of the step from `offset`
// (PHASE_SUBSTEP), or a point of the search inside the sub-step under
// search, at the offset search_offset gives. The forcing at its middle and
// end: step j's forcing vector (tj) on aligned points, the Taylor rotation
// elsewhere.
fn substep_trial(s: Lane, cur: Step, m: Search, st: Stepper, tj: vec4<Real>, stuck: bool,
    sign: Real) -> Trial {
    let qa = forcing_aligned3(st.p, tj);
    let h = st.dt - cur.offset;
    let whole = cur.offset == 0.0;
    let theta = search_offset(m, h);
    let fa = forcing_at_cs(st.p, tj, cur.offset + 0.5 * theta);
    let fb = forcing_at_cs(st.p, tj, cur.offset + theta);
    var q = vec3<Real>(m.q.x, fa, fb);
    var x0 = m.x0;
    var y0 = m.y0;
    var s0 = m.s0;
    if m.phase == PHASE_SUBSTEP {
        q = vec3<Real>(select(cur.q_start, qa.x, whole), select(fa, qa.y, whole), qa.z);
        x0 = s.x;
        y0 = s.y;
        s0 = s.stretch;
    }
    let e = eval_substep(st.p, stuck, sign, x0, y0, s0, theta, theta / 6.0, q);
    return Trial(h, whole, theta, q, fb, e);
}

// Whether the search's bracket is closed (mirror of the loop bounds of
// integrate::events::find_root: MAX_ITERATIONS evaluations, or the bracket
// within its tolerance); the event is then at its upper end.
fn search_converged(m: Search) -> bool {
    return m.phase == PHASE_ROOT && (m.evals >= MAX_ITERATIONS || m.hi - m.lo <= m.tol);
}

// The event at ev.theta into the sub-step under search, taken (mirror of
// the `Some((theta, transition))` arm of Stepper::step_with_tangent, with
// the placing of slip_substep, on the surface with y = v0 exactly, and of
// stick_substep, where it breaks away): its time counted in the lane's
// mode, the step's offset moved on, the search closed. The mode it
// switches to is set by switch_at_event, with the new position's stretch.
// Returns whether the event ends the step.
fn take_event(s: ptr<function, Lane>, cur: ptr<function, Step>, m: ptr<function, Search>, st: Stepper,
    ev: Event, stuck: bool) -> bool {
    let mode = (*s).mode;
    if stuck {
        (*s).x = (*m).x0 + st.p.v0 * ev.theta;
    } else {
        (*s).x = ev.x;
        (*s).y = st.p.v0;
    }
    add_time(cur, mode, ev.theta, false);
    (*cur).q_start = ev.q;
    (*cur).e_offset = (*cur).offset;
    (*cur).offset += ev.theta;
    (*cur).events += 1u;
    (*m).phase = PHASE_SUBSTEP;
    return !(st.dt - (*cur).offset > 0.0);
}

// The switch at a taken event (mirror of the mode rule, of the tangent's
// part of Stepper::step_with_tangent, rk4_tangent over the sub-step up to
// the event and then Stepper::saltation, and of the Transition
// bookkeeping); `m` is the closed search, whose sub-step ends at the event.
fn switch_at_event(s: ptr<function, Lane>, cur: ptr<function, Step>, m: Search, st: Stepper, ev: Event,
    stuck: bool, sign: Real, tj: vec4<Real>, sampling: bool) {
    let new_mode = mode_after_event(st.p, stuck, (*s).x, (*s).stretch, ev.q);
    if LYAPUNOV {
        var d = vec2<Real>((*s).dx, (*s).dy);
        if !stuck && ev.theta > 0.0 {
            var qs = m.q;
            if ev.theta != m.h {
                qs = vec3<Real>(m.q.x, forcing_at_cs(st.p, tj, (*cur).e_offset + 0.5 * ev.theta), ev.q);
            }
            d = rk4_tangent(st.p, sign, m.x0, m.y0, d, ev.theta, qs);
        }
        d = saltation(st.p, d, (*s).x, tj, (*cur).offset, (*s).mode, new_mode);
        (*s).dx = d.x;
        (*s).dy = d.y;
    }
    switch_mode(s, cur, stuck, new_mode, sampling);
}

// The end of a pass that took an event or completed the step (mirror of
// the domain checks of Stepper::step_with_tangent and of LaneRun::advance
// after a step): an event that left the domain leaves the step unfinished;
// a completed step is counted (end_step, and at a period end its sample),
// and the next one begins. Returns false when the lane stops here (it left
// the domain).
fn end_pass(s: ptr<function, Lane>, acc: ptr<function, Acc>, cur: ptr<function, Step>, p: Params,
    event: bool, step_done: bool, run: Run, local: u32) -> bool {
    var ok = true;
    if event || step_done {
        let status = domain_status(p, *s);
        if event && status != STATUS_OK {
            // An event left the domain: the step stays unfinished.
            (*s).status = status;
            ok = false;
        } else if step_done {
            ok = end_step(s, acc, (*cur).times, status, run);
            if ok && (*s).step == 0u {
                close_period(s, acc, local, run);
            }
            (*cur).times = no_times();
            (*cur).offset = 0.0;
            (*cur).events = 0u;
        }
    }
    return ok;
}

// One pass of the event loop for one lane (mirror of one pass of the loop
// of Stepper::step_with_tangent): an evaluation (substep_trial) taken into
// the lane's machine. A sub-step with no event completes the step; one
// with an event begins a search (slip_substep / stick_substep up to
// find_root, search_begin); a search point moves the search on (find_root,
// search_update); an event found switches the mode. Returns false when
// the lane stops here (it left the domain).
fn step_pass(s: ptr<function, Lane>, acc: ptr<function, Acc>, cur: ptr<function, Step>,
    m: ptr<function, Search>, st: Stepper, run: Run, local: u32) -> bool {
    let tj = step_forcing(st.grid, (*s).step);
    let stuck = (*s).mode == MODE_STICK;
    let sign = slip_sign((*s).mode);
    let tr = substep_trial(*s, *cur, *m, st, tj, stuck, sign);
    var step_done = false;
    var ev = Event(false, 0.0, 0.0, 0.0);
    if (*m).phase != PHASE_SUBSTEP {
        ev = search_update(m, tr.e, tr.theta, tr.fb);
    } else if (*cur).events < MAX_EVENTS_PER_STEP && !ends_without_event(stuck, tr.e.value) {
        *m = search_begin(st.p, stuck, sign, *s, tr.h, tr.q, tr.e, tr.fb);
    } else {
        // No event: the sub-step completes the step.
        take_substep(s, cur, st.p, tr.e, stuck, sign, tr.h, tr.q, tr.whole);
        step_done = true;
    }
    if !ev.found && search_converged(*m) {
        ev = Event(true, (*m).hi, (*m).x_hi, (*m).q_hi);
    }
    if ev.found {
        step_done = take_event(s, cur, m, st, ev, stuck);
    }
    // The stretch at the new position: the switch rules, the domain check
    // and the next evaluation's first stage share it.
    (*s).stretch = spring_stretch(st.p, (*s).x);
    if ev.found {
        switch_at_event(s, cur, *m, st, ev, stuck, sign, tj, (*s).period >= run.transient);
    }
    return end_pass(s, acc, cur, st.p, ev.found, step_done, run, local);
}

// Whether the lane is on a step boundary, between searches.
fn on_boundary(cur: Step, m: Search) -> bool {
    return m.phase == PHASE_SUBSTEP && cur.events == 0u;
}

// The event loop: one evaluation of the lane's machine per iteration
// (step_pass), while any lane of the subgroup is inside a step (mirror of
// the loop of Stepper::step_with_tangent, a sub-step or a root evaluation
// per pass); the others take whole steps here too, so no lane waits.
fn event_loop(s: ptr<function, Lane>, acc: ptr<function, Acc>, cur: ptr<function, Step>,
    m: ptr<function, Search>, n: ptr<function, Passes>, st: Stepper, run: Run, local: u32) {
    loop {
        (*n).it += 1u;
        if TEST_CUT_AT != 0u && (*n).it >= TEST_CUT_AT {
            (*n).cut = true;
            break;
        }
        if on_boundary(*cur, *m) {
            // On a step boundary: stop here when done or out of budget.
            if out_of_budget(*s, (*acc).steps, (*n).it, run) {
                (*n).done = true;
                break;
            }
        }
        if !step_pass(s, acc, cur, m, st, run, local) {
            (*n).done = true;
            break;
        }
        if !any_lane(!on_boundary(*cur, *m)) {
            break;
        }
    }
}

// Runs the lanes on with the sampling rules of integrate::Stepper::run:
// at most `steps_per_dispatch` aligned steps per lane, and at most
// `iterations_per_dispatch` evaluations per lane over both loops (lavapipe
// ends loops silently after 65535 back-edges per SIMD group; every loop
// here takes at most that many passes, each costing every active lane at
// least one of its iterations). A lane starts a step only while the
// iterations left cover the worst step, so that it always stops on a step
// boundary, where its state is complete.
@compute @workgroup_size(WORKGROUP_SIZE)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = lane_index(gid);
    if local >= u.lane_count {
        return;
    }
    let r = local * STATE_REALS;
    let w = local * STATE_WORDS;
    var s = load_lane(r, w);
    let end_period = u.transient + u.samples;
    let run = Run(u.steps_per_period, u.transient, u.samples, end_period, u.steps_per_dispatch,
        u.iterations_per_dispatch);
    let grid = grid_new(u.steps_per_period);
    if s.status != STATUS_OK || s.period >= end_period {
        return;
    }
    var p: Params;
    var start: vec2<Real>;
    lane_setup(u.lane_offset + local, &p, &start);
    let dt = lane_dt(p);
    let st = Stepper(p, dt, dt / 6.0, grid);
    var acc = load_acc(r, w, dt);
    s.stretch = spring_stretch(p, s.x);
    // The current step (kept across the event loop's passes) and the
    // lane's event search (its phase: PHASE_SUBSTEP between searches).
    var cur = Step(no_times(), 0.0, 0u, 0.0, 0.0);
    var m = Search(PHASE_SUBSTEP, 0.0, 0.0, 0.0, 0.0, vec3<Real>(0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        0, 0u, 0.0, 0.0, 0.0, 0u);
    var n = Passes(0u, false, false);
    loop {
        n.it += 1u;
        if fast_loop(&s, &acc, &n, st, run) {
            close_period(&s, &acc, local, run);
        }
        if n.done || n.cut {
            break;
        }
        if !EVENTS {
            // The smooth kernel has no event, so no lane is ever inside a step.
            continue;
        }
        event_loop(&s, &acc, &cur, &m, &n, st, run, local);
        if n.done || n.cut {
            break;
        }
    }
    if !n.done {
        // No clean exit: the host recomputes the chunk.
        state_word[w + SU_CUT] = 1u;
        atomicOr(&progress[1], 1u);
    }
    store_lane(r, w, s);
    store_acc(r, w, acc);
    var left = 0u;
    if s.status == STATUS_OK && s.period < end_period {
        // Steps still to take, saturated at u32::MAX.
        let periods_left = end_period - s.period;
        left = 0xffffffffu;
        if periods_left <= 0xffffffffu / u.steps_per_period {
            left = periods_left * u.steps_per_period - s.step;
        }
    }
    // The most steps a lane has left, reduced over the subgroup first: one
    // atomic per subgroup, not per lane, meets the shared word.
    let most = lanes_max(left);
    if most != 0u && lanes_first(local) {
        atomicMax(&progress[0], most);
    }
}

// Counts the samples of every lane that ended `ok` into the density grid
// (mirror of sweep::density::DensityGrid::add_lane, with its bin rule), so
// that a density-only sweep reads back no sample; in DENSITY_FAILED runs,
// those of every lane that did not.
@compute @workgroup_size(WORKGROUP_SIZE)
fn bin_samples(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = lane_index(gid);
    if local >= u.lane_count {
        return;
    }
    if atomicLoad(&progress[1]) != 0u {
        // A lane of this chunk was cut: the chunk runs again and is counted then.
        return;
    }
    let column = lane_column(local);
    let w = local * STATE_WORDS;
    let ok = state_word[w + SU_STATUS] == STATUS_OK;
    if column == NO_BIN || ok == (u.density_mode == DENSITY_FAILED) {
        return;
    }
    // This invocation's block of samples (gid.z): a loop of at most
    // BIN_BLOCK passes, far below a driver's loop limit.
    let n = min(min(state_word[w + SU_SAMPLES], u.samples), (gid.z + 1u) * BIN_BLOCK);
    for (var k = gid.z * BIN_BLOCK; k < n; k++) {
        let sample = sample_real[local * u.samples + k];
        bin_sample(column, sample.x, u32(sample.z) & 3u);
    }
}
