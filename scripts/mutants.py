#!/usr/bin/env python3
"""Kernel mutation check: the GPU test suite must fail for every mutant.

Each mutant is one exact edit of shaders/lane.wgsl (the edit must match
exactly once, so a mutant cannot silently become a no-op when the kernel
changes). The mutated kernel is compiled at run time through
SDSWEEP_KERNEL_FILE (no rebuild); the tests below run against it, fastest
first, and the first failing test kills the mutant. The unmutated kernel,
through the same path, must pass them all. The runner is
scripts/mutant_runner.py, shared with scripts/classify_mutants.py.

    scripts/mutants.py            # every mutant, prints the table
    scripts/mutants.py NAME...    # only these

Exit 0 when the baseline passes and every mutant is killed, 1 otherwise.
Needs the test binaries built (`cargo test --release --no-run`) and a GPU
adapter (lavapipe in CI).
"""

import os
import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

ROOT = mutant_runner.ROOT
KERNEL = os.path.join(ROOT, "shaders", "lane.wgsl")

# The test binaries, built once outside the timed rows.
BUILD = ["cargo", "test", "--release", "--no-run", "-q"]

# (test binary, filter): fastest first.
TESTS = [
    ("gpu", "fig12_periodic_cases_match_the_cpu_reference"),
    ("gpu", "f32_time_shares_keep_their_increments"),
    ("gpu_floquet", "floquet_pass"),
    ("gpu_floquet", "long_sequences_keep_their_first_32_modes"),
    ("gpu_stability", "multipliers_on_the_gpu_equal_the_cpu_references_on_the_fig12_cases"),
    ("gpu_maps", "gpu_lyapunov_exponents_match_the_cpu_on_the_fig12_cases"),
    ("forcing_table", "fig12_periodic_cases_match_the_cpu_reference_with_the_forcing_table"),
    ("invariance", "lanes_that_leave_the_domain_first_in_their_subgroup"),
    ("density", "gpu_density_grid_is_the_cpu_reference_grid"),
    ("density", "a_streamed_grid_takes_away_the_lanes_that_leave_the_domain"),
    ("density", "gpu_density_grid_is_the_host_binning_of_the_same_lanes"),
    ("invariance", "a_cut_kernel_pass_is_recomputed_or_an_error"),
    ("invariance", "gpu_hard_sweep_is_independent"),
]

# name: (what it breaks, exact text, replacement)
MUTANTS = {
    "crossing-saltation": (
        "drop the saltation of a crossing of x' = v0",
        "        out.y *= slip_acceleration(p, x, p.v0, q, slip_sign(to_mode)) / slip_acceleration(p, x, p.v0, q, slip_sign(from_mode));",
        "",
    ),
    "break-away-saltation": (
        "drop the saltation of a break-away",
        "            out.y += slip_acceleration(p, x, p.v0, q, sign) * g_x / dg_dt * d.x;",
        "",
    ),
    "stick-time": (
        "drop the stick time before a break-away",
        "    add_time(cur, mode, ev.theta, false);",
        "    if !stuck { add_time(cur, mode, ev.theta, false); }",
    ),
    "window": (
        "shift the sampling window one period",
        "    (*a).due = (*s).period > run.transient && (*a).n_samples < run.samples;\n"
        "    (*a).sample_index = (*s).period - run.transient - 1u;",
        "    (*a).due = (*s).period > run.transient + 1u && (*a).n_samples < run.samples;\n"
        "    (*a).sample_index = (*s).period - run.transient - 2u;",
    ),
    "event-forcing": (
        "take the forcing at step points instead of event offsets",
        "    return select(p.f * (tj.x * taylor_cos(a) - tj.y * taylor_sin(a)), p.f, p.w == 0.0);",
        "    return select(p.f * tj.x, p.f, p.w == 0.0);",
    ),
    "saltation": (
        "drop the saltation of entering stick",
        "        // Transition::Stuck\n        out.y = 0.0;",
        "        // Transition::Stuck",
    ),
    "clean-exit": (
        "skip the clean-exit mark",
        "        state_word[w + SU_CUT] = 1u;\n        atomicOr(&progress[1], 1u);",
        "",
    ),
    "step-budget": (
        "off-by-one in the step budget (one period more)",
        "    let end_period = u.transient + u.samples;",
        "    let end_period = u.transient + u.samples + 1u;",
    ),
    "stream-stuck": (
        "count a streamed sample as stuck by the lane's start mode",
        "        bin_sample(lane_column(local), s.x, s.mode);",
        "        bin_sample(lane_column(local), s.x, lane_word[u.lane_word0 + local] >> LANE_MODE_SHIFT);",
    ),
    "failed-bin": (
        "bin the ok lanes in a DENSITY_FAILED pass (the late losses are not taken away)",
        "    if column == NO_BIN || ok == (u.density_mode == DENSITY_FAILED) {",
        "    if column == NO_BIN || !ok {",
    ),
    "lane-mode": (
        "start every lane in slip+ (the lane word's mode ignored)",
        "    let mode = lane_word[u.lane_word0 + local] >> LANE_MODE_SHIFT;",
        "    let mode = MODE_SLIP_PLUS;",
    ),
    "progress-none": (
        "report no steps left (the host must not trust progress for the end)",
        "        atomicMax(&progress[0], most);",
        "",
    ),
    "table-step": (
        "read the forcing table's cos at j + 1/2 where step j + 1's belongs",
        "    return vec4<Real>(desc[i], desc[i + 1u], desc[i + 2u], desc[i + 4u]);",
        "    return vec4<Real>(desc[i], desc[i + 1u], desc[i + 2u], desc[i + 2u]);",
    ),
    "group-count": (
        "count a fast batch as one loop pass, not its subgroup's passes",
        "        (*n).it += FAST_BATCH + 2u;",
        "        (*n).it += 1u;",
    ),
    "bin-cut": (
        "count a cut chunk's samples into the density grid",
        "    if atomicLoad(&progress[1]) != 0u {",
        "    if false {",
    ),
    "tangent-start": (
        "swap a Floquet lane's tangent start (dy, dx for dx, dy)",
        "        d = vec2<Real>(desc[at], desc[at + 1u]);",
        "        d = vec2<Real>(desc[at + 1u], desc[at]);",
    ),
    "seq-pack": (
        "pack a sequence's 17th mode into its first word (over its first mode)",
        "    if i < SEQ_PER_WORD {\n        (*s).seq.x |= bits;",
        "    if i <= SEQ_PER_WORD {\n        (*s).seq.x |= bits;",
    ),
    "f32-fold": (
        "fold f32 partial times in f32 (no fixed point)",
        "    if REAL_IS_F64 {\n        (*a).stick_frac += (*a).stick_period;",
        "    if true {\n        (*a).stick_frac += (*a).stick_period;",
    ),
}


def main():
    return mutant_runner.check(
        KERNEL, "SDSWEEP_KERNEL_FILE", TESTS, MUTANTS, BUILD, "mutation check", sys.argv[1:]
    )


if __name__ == "__main__":
    sys.exit(main())
