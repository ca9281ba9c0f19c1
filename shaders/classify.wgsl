// sdsweep classify kernel: each finished lane's period found on the device
// (mirror of classify::period), and one compact summary record per lane,
// so that a summary-only run reads back a record per lane instead of its
// samples. One invocation per lane, written once over `Real`.
//
// The host prepends two generated headers (src/gpu/pipeline.rs
// `shader_header`, the same as the lane kernel's: `Real`, REAL_MAX,
// REAL_MIN_POSITIVE, REAL_EPS, WORKGROUP_SIZE, ..., and the lane-state
// layout of gpu::layout, SU_*, STATE_*, STATUS_OK among it; and
// src/gpu/classify.rs `classify_header`: the record's size and flag bits,
// and `copy_record` / `omitted_nonzero`, the record's state fields written
// out one line each from the host's list of them).
//
// Exactness. The host classifies in f64; this kernel compares in `Real`
// (f32 on most GPUs). The scale (largest |x|, |x'|, at least 1) is exact in
// any precision (abs and max of stored values). A pair of samples counts as
// the same only when its distance is below eps_lo = rel_lo * scale, and as
// different only when above eps_hi = rel_hi * scale, where the host sets
// rel_lo/rel_hi = relative * (1 -/+ margin) with a margin many hundred
// times the rounding of these few operations (see classify.rs,
// `MARGIN_F32`/`MARGIN_F64`). A pair in between is undecided: a period whose
// scan meets one and no certain difference is left to the host
// (FLAG_BORDERLINE), which reads that lane's samples and classifies it
// itself. So every period this kernel reports is the one the host's f64
// comparisons give. Every step is one operation (no sum to reassociate).
//
// lavapipe counts the back-edges of all loops of an invocation (one SIMD
// vector) together and ends them silently after 65535: the work is one
// flat loop, one sample or one pair per pass, at most `c.iterations`
// passes per dispatch; a lane's place (phase, p, i, scale) is kept in
// `work_*` between dispatches, and the host dispatches as often as the
// worst lane needs. A loop that ends without its clean exit, or passes
// that run out, leave the lane to the host (FLAG_UNFINISHED).

struct Classify {
    // Lanes in this chunk.
    lane_count: u32,
    // Invocations per row of the 2-D dispatch.
    row_lanes: u32,
    // Schedule::samples: the per-lane sample stride.
    samples: u32,
    // PeriodTolerance::p_max.
    p_max: u32,
    // Most loop passes per lane per dispatch.
    iterations: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    // PeriodTolerance::relative * (1 - margin), * (1 + margin).
    rel_lo: Real,
    rel_hi: Real,
}

@group(0) @binding(0) var<uniform> c: Classify;
@group(0) @binding(1) var<storage, read> state_word: array<u32>;
@group(0) @binding(2) var<storage, read> state_real: array<Real>;
@group(0) @binding(3) var<storage, read> sample_real: array<vec4<Real>>;
@group(0) @binding(4) var<storage, read_write> record_word: array<u32>;
@group(0) @binding(5) var<storage, read_write> record_real: array<Real>;
// A lane's place between dispatches: (phase, flags, p, i); zeroed by the
// host before the first dispatch (PHASE_START).
@group(0) @binding(6) var<storage, read_write> work_word: array<vec4<u32>>;
// The lane's scale, once its samples are scanned.
@group(0) @binding(7) var<storage, read_write> work_real: array<Real>;

const PHASE_START: u32 = 0u;
// Samples scanned one a pass: tag checked, scale taken.
const PHASE_SCAN: u32 = 1u;
// Pairs (i, i + p) compared one a pass.
const PHASE_COMPARE: u32 = 2u;
const PHASE_DONE: u32 = 3u;
// Work flag (never in a record): the current p met an undecided pair.
const WORK_UNDECIDED: u32 = 0x8000u;

struct Work {
    phase: u32,
    // FLAG_* bits, WORK_UNDECIDED
    flags: u32,
    p: u32,
    i: u32,
    // the period found (valid once done without FLAG_BORDERLINE)
    period: u32,
    scale: Real,
}

// What a pass needs of its lane.
struct LaneView {
    // index of its first sample
    base: u32,
    // samples it wrote, at most the stride
    n: u32,
    ok: bool,
}

// Whether a pair of samples p apart repeats: decided `same` (1), decided
// different (2) or undecided (0), against [eps_lo, eps_hi].
fn compare(a: vec4<Real>, b: vec4<Real>, eps_lo: Real, eps_hi: Real) -> u32 {
    let d = max(abs(a.x - b.x), abs(a.y - b.y));
    if d > eps_hi {
        return 2u;
    }
    if d < eps_lo {
        return 1u;
    }
    return 0u;
}

// The next p to try, or done with period 0 when none is left (p_max, or
// fewer than 2p samples: mirror of the take_while in classify::period).
fn next_p(k: ptr<function, Work>, n: u32) {
    (*k).p += 1u;
    (*k).i = 0u;
    (*k).flags &= ~WORK_UNDECIDED;
    if (*k).p > c.p_max || 2u * (*k).p > n {
        (*k).period = 0u;
        (*k).phase = PHASE_DONE;
    }
}

// One sample of the scan: its tag is mode + 4 j (mode 0..2, j its index,
// as decode_samples demands), it is finite, and it widens the scale
// (mirror of the fold in classify::period). After the last one: a lane
// that did not end ok is done (period 0, as LaneSummary::new), one whose
// eps the precision cannot resolve is left to the host, the others start
// comparing at p = 0 + 1.
fn scan_step(k: ptr<function, Work>, v: LaneView) {
    if (*k).i < v.n {
        let s = sample_real[v.base + (*k).i];
        // exact: 4 j is exact below 2^24 (f32 lanes hold j < 2^22), and
        // s.z - 4 j is exact where it lands on 0, 1 or 2 (Sterbenz)
        let m = s.z - 4.0 * Real((*k).i);
        if !(m == 0.0 || m == 1.0 || m == 2.0) {
            (*k).flags |= FLAG_BAD_TAG;
        }
        if v.ok && !(abs(s.x) <= REAL_MAX && abs(s.y) <= REAL_MAX) {
            (*k).flags |= FLAG_BORDERLINE;
        }
        (*k).scale = max((*k).scale, max(abs(s.x), abs(s.y)));
        (*k).i += 1u;
        return;
    }
    (*k).period = 0u;
    if !v.ok || ((*k).flags & (FLAG_BAD_TAG | FLAG_BORDERLINE)) != 0u {
        (*k).phase = PHASE_DONE;
        return;
    }
    let eps_lo = c.rel_lo * (*k).scale;
    let eps_hi = c.rel_hi * (*k).scale;
    // Below this the device may flush differences to zero; near the top
    // eps_hi may not be finite: the precision cannot decide.
    if !(eps_lo >= REAL_MIN_POSITIVE / REAL_EPS && eps_hi <= REAL_MAX * REAL_EPS) {
        (*k).flags |= FLAG_BORDERLINE;
        (*k).phase = PHASE_DONE;
        return;
    }
    (*k).phase = PHASE_COMPARE;
    (*k).p = 0u;
    next_p(k, v.n);
}

// One pair (i, i + p): a decided difference ends p, a p whose every pair
// repeats is the period when none was undecided, and is left to the host
// (FLAG_BORDERLINE) when one was.
fn compare_step(k: ptr<function, Work>, v: LaneView) {
    let eps_lo = c.rel_lo * (*k).scale;
    let eps_hi = c.rel_hi * (*k).scale;
    let a = sample_real[v.base + (*k).i];
    let b = sample_real[v.base + (*k).i + (*k).p];
    let same = compare(a, b, eps_lo, eps_hi);
    if same == 2u {
        next_p(k, v.n);
        return;
    }
    if same == 0u {
        (*k).flags |= WORK_UNDECIDED;
    }
    (*k).i += 1u;
    if (*k).i + (*k).p >= v.n {
        if ((*k).flags & WORK_UNDECIDED) != 0u {
            (*k).flags |= FLAG_BORDERLINE;
        } else {
            (*k).period = (*k).p;
        }
        (*k).phase = PHASE_DONE;
    }
}

fn load_work(local: u32) -> Work {
    let w = work_word[local];
    return Work(w.x, w.y, w.z, w.w, 0u, work_real[local]);
}

// The finished lane's record: its flag word (status, mode, cut mark,
// FLAG_* bits, period) and the state fields the host needs
// (copy_record, generated from classify.rs).
fn write_record(local: u32, k: Work) {
    let w = local * STATE_WORDS;
    var flags = k.flags & ~WORK_UNDECIDED;
    if state_word[w + SU_CUT] != 0u {
        flags |= FLAG_CUT;
    }
    if omitted_nonzero(w) {
        flags |= FLAG_STATE_NONZERO;
    }
    var period = k.period;
    if (flags & FLAG_BORDERLINE) != 0u || period > PERIOD_MAX {
        // the host finds it (a period beyond the record's 16 bits too)
        flags |= FLAG_BORDERLINE;
        period = 0u;
    }
    let status = min(state_word[w + SU_STATUS], 15u);
    let mode = min(state_word[w + SU_MODE], 15u);
    record_word[local * RECORD_WORDS] = status | (mode << 4u) | flags | (period << 16u);
    copy_record(local, w, local * STATE_REALS);
}

// Invocation gid's lane, if it has one whose classification is not done;
// NO_LANE otherwise.
const NO_LANE: u32 = 0xffffffffu;
fn pending_lane(gid: vec3<u32>) -> u32 {
    let local = gid.x + gid.y * c.row_lanes;
    if local >= c.lane_count || load_work(local).phase == PHASE_DONE {
        return NO_LANE;
    }
    return local;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn classify_lanes(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = pending_lane(gid);
    if local == NO_LANE {
        return;
    }
    var k = load_work(local);
    let w = local * STATE_WORDS;
    let v = LaneView(local * c.samples, min(state_word[w + SU_SAMPLES], c.samples),
        state_word[w + SU_STATUS] == STATUS_OK);
    if k.phase == PHASE_START {
        k = Work(PHASE_SCAN, 0u, 0u, 0u, 0u, 1.0);
    }
    var passes = 0u;
    var clean = false;
    loop {
        if k.phase == PHASE_DONE || passes >= c.iterations {
            clean = true;
            break;
        }
        if k.phase == PHASE_SCAN {
            scan_step(&k, v);
        } else {
            compare_step(&k, v);
        }
        passes += 1u;
    }
    if !clean {
        // the loop ended without its clean exit (a driver's loop limit):
        // the lane's place is not trusted, the host classifies it
        k.flags |= FLAG_UNFINISHED;
        k.phase = PHASE_DONE;
    }
    work_word[local] = vec4<u32>(k.phase, k.flags, k.p, k.i);
    work_real[local] = k.scale;
    if k.phase == PHASE_DONE {
        write_record(local, k);
    }
}

// Lanes still unfinished after the host's last dispatch: their record says
// so, and the host classifies them.
@compute @workgroup_size(WORKGROUP_SIZE)
fn classify_unfinished(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = pending_lane(gid);
    if local == NO_LANE {
        return;
    }
    var k = load_work(local);
    k.flags |= FLAG_UNFINISHED;
    k.phase = PHASE_DONE;
    work_word[local] = vec4<u32>(k.phase, k.flags, k.p, k.i);
    write_record(local, k);
}
