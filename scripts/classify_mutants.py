#!/usr/bin/env python3
"""Classify-kernel mutation check: the device-summary tests must fail for
every mutant of shaders/classify.wgsl.

As scripts/mutants.py does for the lane kernel, through the same runner
(scripts/mutant_runner.py): each mutant is one exact edit (matching
exactly once), compiled at run time through SDSWEEP_CLASSIFY_FILE (no
rebuild); the tests below run against it, fastest first, and the first
failing test kills the mutant. The unmutated kernel, through the same
path, must pass them all.

Mutants that only send more lanes to the host (a looser "different", a
flag raised too often) change no summary by design: the tests kill them
through the host-classified flags they compare and the borderline counts
they assert.

    scripts/classify_mutants.py            # every mutant, prints the table
    scripts/classify_mutants.py NAME...    # only these

Exit 0 when the baseline passes and every mutant is killed, 1 otherwise.
Needs a GPU adapter (lavapipe in CI).
"""

import os
import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

ROOT = mutant_runner.ROOT
KERNEL = os.path.join(ROOT, "shaders", "classify.wgsl")

# The test binaries, built once outside the timed rows.
BUILD = [
    "cargo", "test", "--release", "--no-run", "-q",
    "--test", "gpu_classify", "--test", "engine_stats",
]

# (test binary, filter): fastest first.
TESTS = [
    ("gpu_classify", "p_max_edges_and_too_few_samples"),
    ("gpu_classify", "a_tolerance_on_a_lanes_own_repeat_distance"),
    ("gpu_classify", "a_velocity_that_does_not_repeat"),
    ("gpu_classify", "a_lane_that_leaves_the_domain"),
    ("gpu_classify", "fig12_cases_classify_on_the_device"),
    ("gpu_classify", "lanes_whose_classify_dispatches_run_out"),
    ("gpu_classify", "chunks_dispatch_caps_and_cut_passes"),
    ("engine_stats", "a_summary_only_run_reads_back_a_record_per_lane"),
    ("gpu_classify", "the_4000_lane_f_sweep"),
]

# name: (what it breaks, exact text, replacement)
MUTANTS = {
    "same-margin": (
        "call a pair the same up to 10 eps",
        "    if d < eps_lo {",
        "    if d < 10.0 * eps_lo {",
    ),
    "diff-margin": (
        "call a pair different above eps / 10",
        "    if d > eps_hi {",
        "    if d > 0.1 * eps_hi {",
    ),
    "no-margin": (
        "decide every pair on the device (no undecided band)",
        "    if d < eps_lo {",
        "    if d <= eps_hi {",
    ),
    "x-only": (
        "compare x alone",
        "    let d = max(abs(a.x - b.x), abs(a.y - b.y));",
        "    let d = abs(a.x - b.x);",
    ),
    "two-p": (
        "search p with fewer than 2p samples",
        "    if (*k).p > c.p_max || 2u * (*k).p > n {",
        "    if (*k).p > c.p_max || (*k).p >= n {",
    ),
    "first-pair": (
        "skip each p's first pair",
        "    (*k).p += 1u;\n    (*k).i = 0u;",
        "    (*k).p += 1u;\n    (*k).i = 1u;",
    ),
    "scale-zero": (
        "start the scale at 0, not 1",
        "        k = Work(PHASE_SCAN, 0u, 0u, 0u, 0u, 1.0);",
        "        k = Work(PHASE_SCAN, 0u, 0u, 0u, 0u, 0.0);",
    ),
    "resume-scale": (
        "lose the scale between dispatches",
        "    work_real[local] = k.scale;",
        "",
    ),
    "cut-mark": (
        "drop the lane kernel's cut mark from the record",
        "        flags |= FLAG_CUT;",
        "",
    ),
    "unfinished": (
        "leave lanes whose dispatches ran out without a record",
        "    k.flags |= FLAG_UNFINISHED;\n    k.phase = PHASE_DONE;\n    work_word[local]",
        "    return;\n    work_word[local]",
    ),
    "bad-tag": (
        "take stick samples' tags as bad",
        "        if !(m == 0.0 || m == 1.0 || m == 2.0) {",
        "        if !(m == 0.0 || m == 1.0) {",
    ),
}


def main():
    return mutant_runner.check(
        KERNEL, "SDSWEEP_CLASSIFY_FILE", TESTS, MUTANTS, BUILD, "classify mutation check",
        sys.argv[1:],
    )


if __name__ == "__main__":
    sys.exit(main())
