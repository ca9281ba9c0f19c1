//! The layout the host and the kernel share: lane-state words and reals,
//! the sweep descriptor, flags and limits. They are defined here once: the
//! kernels' generated header declares each under the same name
//! ([`SHADER_CONSTANTS`], [`REAL_CONSTANTS`], [`wgsl_constants`]), and
//! `shaders/lane.wgsl` declares none of them itself.

/// Lane-state reals: x, y.
pub const SR_X: usize = 0;
/// Lane-state real: x'.
pub const SR_Y: usize = 1;
/// Lane-state real: partial-step stick time of the folded periods (f64 lanes).
pub const SR_STICK_FRAC: usize = 2;
/// Lane-state real: partial-step time above the belt speed, folded periods (f64 lanes).
pub const SR_ABOVE_FRAC: usize = 3;
/// Lane-state real: partial-step stick time of the current period.
pub const SR_STICK_PERIOD: usize = 4;
/// Lane-state real: partial-step time above the belt speed, current period.
pub const SR_ABOVE_PERIOD: usize = 5;
/// Lane-state real: x where the current stick began.
pub const SR_STUCK_AT: usize = 6;
/// Lane-state real: start of the last completed stick segment.
pub const SR_LAST_STUCK: usize = 7;
/// Lane-state real: end of the last completed stick segment (x at break-away).
pub const SR_LAST_BROKE: usize = 8;
/// Lane-state real: tangent vector, x component (Lyapunov lanes).
pub const SR_DX: usize = 9;
/// Lane-state real: tangent vector, x' component.
pub const SR_DY: usize = 10;
/// Reals of lane state per lane.
pub const STATE_REALS: usize = 11;

/// Lane-state word: the mode flag (`model::Mode`).
pub const SU_MODE: usize = 0;
/// Lane-state word: the status flag (`integrate::Status`).
pub const SU_STATUS: usize = 1;
/// Lane-state word: period index k.
pub const SU_PERIOD: usize = 2;
/// Lane-state word: step index within the period.
pub const SU_STEP: usize = 3;
/// Lane-state word: whole steps stuck in the sampled window.
pub const SU_STICK_STEPS: usize = 4;
/// Lane-state word: whole steps in slip+ in the sampled window.
pub const SU_ABOVE_STEPS: usize = 5;
/// Lane-state word: steps taken in the sampled window.
pub const SU_SAMPLED_STEPS: usize = 6;
/// Lane-state word: entries into stick in the sampled window.
pub const SU_EPISODES: usize = 7;
/// Lane-state word: samples written.
pub const SU_SAMPLES: usize = 8;
/// Lane-state word: 1 while `SR_STUCK_AT` holds a stick start.
pub const SU_STUCK: usize = 9;
/// Lane-state word: 1 once `SR_LAST_*` hold a segment.
pub const SU_HAS_LAST: usize = 10;
/// Lane-state word: the cut mark (a pass of `advance` ended without its
/// clean exit, at a driver's loop limit or `TEST_CUT_AT`: the lane's state
/// may be inside a step, so the host recomputes the chunk). Sticky: only
/// `init_lanes` clears it.
pub const SU_CUT: usize = 11;
/// Lane-state words: the f32 lanes' folded stick time, a 64-bit count of
/// 2^-20 steps (low, high). f32 sums over 1e5 periods would lose
/// increments, and a compensated sum is undone by compilers that
/// reassociate (lavapipe's does); f64 lanes sum in `SR_STICK_FRAC`.
pub const SU_STICK_Q: usize = 12;
/// Lane-state words: the f32 lanes' folded time above the belt speed, in
/// the same units.
pub const SU_ABOVE_Q: usize = 14;
/// Lane-state word (Lyapunov lanes): how many modes the lane went through
/// in its sampled window (`integrate::ModeSequence::len`, saturating).
pub const SU_SEQ_LEN: usize = 16;
/// Lane-state words (Lyapunov lanes): the first [`SEQ_KEPT`] modes of the
/// sampled window, [`SEQ_PER_WORD`] to a word, 2 bits each from the low
/// bits (`model::Mode` flags); this word the first 16, the next the rest.
pub const SU_SEQ0: usize = 17;
/// Lane-state word (Lyapunov lanes): modes 16 to 31 of the sampled window.
pub const SU_SEQ1: usize = 18;
/// u32 words of lane state per lane.
pub const STATE_WORDS: usize = 19;
/// Modes the kernel keeps of a sampled window (`integrate::MAX_SEQUENCE`).
pub const SEQ_KEPT: usize = crate::integrate::MAX_SEQUENCE;
/// Modes per sequence word, 2 bits each.
pub const SEQ_PER_WORD: usize = 16;

/// Descriptor index of the start's x0 (base parameters at [0, 8)).
pub const DESC_START_X: usize = 8;
/// Descriptor index of the start's x'0.
pub const DESC_START_Y: usize = 9;
/// Descriptor index of the user period (w = 0).
pub const DESC_USER_PERIOD: usize = 10;
/// Descriptor index of the first axis value.
pub const DESC_AXIS_VALUES: usize = 11;
/// Axis code for "no axis".
pub const AXIS_NONE: u32 = u32::MAX;
/// A lane word's density column for a lane outside the density grid's
/// columns (or a run without a grid); also the mask of a lane word's
/// column bits.
pub const NO_BIN: u32 = (1 << LANE_MODE_SHIFT) - 1;
/// Where a lane word keeps the lane's start mode (above its column).
pub const LANE_MODE_SHIFT: u32 = 30;
/// Samples one `bin_samples` invocation counts.
pub const BIN_BLOCK: u32 = 16384;
/// Density mode: samples are stored, and `bin_samples` counts those of the
/// lanes that ended ok.
pub const DENSITY_STORE: u32 = 0;
/// Density mode: each sample is counted as it is taken, none is stored.
pub const DENSITY_STREAM: u32 = 1;
/// Density mode: samples are stored, and `bin_samples` counts those of the
/// lanes that did not end ok (what a streamed grid counted too many).
pub const DENSITY_FAILED: u32 = 2;
/// Loop passes one aligned step may take: a sub-step per event plus one,
/// per event a margin, its halvings and its root evaluations (1137 in
/// all), and 8 passes of the enclosing loops.
pub const WORST_STEP_ITERATIONS: u32 = {
    use crate::integrate::{MAX_EVENTS_PER_STEP as E, MAX_HALVINGS, MAX_ITERATIONS};
    (E + 1) + E * (1 + MAX_HALVINGS + MAX_ITERATIONS) + 8
};
/// Fixed-point units per step of the f32 lanes' folded times.
pub const FIXED_UNITS_PER_STEP: f64 = 1048576.0;

/// Every u32 constant the generated header declares for the kernels, by
/// its kernel name: this module's, the mode and status flags, and the
/// integrator's event limits.
pub const SHADER_CONSTANTS: &[(&str, u64)] = &[
    ("SR_X", SR_X as u64),
    ("SR_Y", SR_Y as u64),
    ("SR_STICK_FRAC", SR_STICK_FRAC as u64),
    ("SR_ABOVE_FRAC", SR_ABOVE_FRAC as u64),
    ("SR_STICK_PERIOD", SR_STICK_PERIOD as u64),
    ("SR_ABOVE_PERIOD", SR_ABOVE_PERIOD as u64),
    ("SR_STUCK_AT", SR_STUCK_AT as u64),
    ("SR_LAST_STUCK", SR_LAST_STUCK as u64),
    ("SR_LAST_BROKE", SR_LAST_BROKE as u64),
    ("SR_DX", SR_DX as u64),
    ("SR_DY", SR_DY as u64),
    ("STATE_REALS", STATE_REALS as u64),
    ("SU_MODE", SU_MODE as u64),
    ("SU_STATUS", SU_STATUS as u64),
    ("SU_PERIOD", SU_PERIOD as u64),
    ("SU_STEP", SU_STEP as u64),
    ("SU_STICK_STEPS", SU_STICK_STEPS as u64),
    ("SU_ABOVE_STEPS", SU_ABOVE_STEPS as u64),
    ("SU_SAMPLED_STEPS", SU_SAMPLED_STEPS as u64),
    ("SU_EPISODES", SU_EPISODES as u64),
    ("SU_SAMPLES", SU_SAMPLES as u64),
    ("SU_STUCK", SU_STUCK as u64),
    ("SU_HAS_LAST", SU_HAS_LAST as u64),
    ("SU_CUT", SU_CUT as u64),
    ("SU_STICK_Q", SU_STICK_Q as u64),
    ("SU_ABOVE_Q", SU_ABOVE_Q as u64),
    ("SU_SEQ_LEN", SU_SEQ_LEN as u64),
    ("SU_SEQ0", SU_SEQ0 as u64),
    ("SU_SEQ1", SU_SEQ1 as u64),
    ("SEQ_KEPT", SEQ_KEPT as u64),
    ("SEQ_PER_WORD", SEQ_PER_WORD as u64),
    ("STATE_WORDS", STATE_WORDS as u64),
    ("DESC_START_X", DESC_START_X as u64),
    ("DESC_START_Y", DESC_START_Y as u64),
    ("DESC_USER_PERIOD", DESC_USER_PERIOD as u64),
    ("AXIS_NONE", AXIS_NONE as u64),
    ("NO_BIN", NO_BIN as u64),
    ("LANE_MODE_SHIFT", LANE_MODE_SHIFT as u64),
    ("BIN_BLOCK", BIN_BLOCK as u64),
    ("DENSITY_STORE", DENSITY_STORE as u64),
    ("DENSITY_STREAM", DENSITY_STREAM as u64),
    ("DENSITY_FAILED", DENSITY_FAILED as u64),
    ("WORST_STEP_ITERATIONS", WORST_STEP_ITERATIONS as u64),
    ("MODE_SLIP_PLUS", crate::model::Mode::SlipPlus as u64),
    ("MODE_SLIP_MINUS", crate::model::Mode::SlipMinus as u64),
    ("MODE_STICK", crate::model::Mode::Stick as u64),
    ("STATUS_OK", crate::integrate::Status::Ok as u64),
    (
        "STATUS_LOST_CONTACT",
        crate::integrate::Status::LostContact as u64,
    ),
    ("STATUS_DIVERGED", crate::integrate::Status::Diverged as u64),
    (
        "MAX_EVENTS_PER_STEP",
        crate::integrate::MAX_EVENTS_PER_STEP as u64,
    ),
    ("MAX_ITERATIONS", crate::integrate::MAX_ITERATIONS as u64),
    ("MAX_HALVINGS", crate::integrate::MAX_HALVINGS as u64),
];

/// Every real constant the kernel shares with the host, by its kernel
/// name; the header declares them in the lanes' `Real`.
pub const REAL_CONSTANTS: &[(&str, f64)] = &[
    ("DIVERGENCE_BOUND", crate::integrate::DIVERGENCE_BOUND),
    ("FIXED_UNITS_PER_STEP", FIXED_UNITS_PER_STEP),
    // Both components are 1/sqrt(2).
    ("TANGENT_START", crate::integrate::TANGENT_START[0]),
];

/// The WGSL declarations of [`SHADER_CONSTANTS`] (as `u32`) and
/// [`REAL_CONSTANTS`] (as `Real`), a line each: the only place the
/// kernels get them from (part of the generated header).
pub fn wgsl_constants() -> String {
    let words = SHADER_CONSTANTS
        .iter()
        .map(|(name, v)| format!("const {name}: u32 = {v}u;\n"));
    let reals = REAL_CONSTANTS
        .iter()
        .map(|(name, v)| format!("const {name}: Real = {v:?};\n"));
    words.chain(reals).collect()
}
