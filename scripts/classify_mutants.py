#!/usr/bin/env python3
"""Classify-kernel mutation check: the device-summary tests must fail for
every mutant of shaders/classify.wgsl.

As scripts/mutants.py does for the lane kernel: each mutant is one exact
edit (matching exactly once), compiled at run time through
SDSWEEP_CLASSIFY_FILE (no rebuild); the tests below run against it,
fastest first, and the first failing test kills the mutant. The unmutated
kernel, through the same path, must pass them all.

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
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KERNEL = os.path.join(ROOT, "shaders", "classify.wgsl")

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


def run_tests(kernel_path):
    """Runs TESTS against the classify kernel at kernel_path; returns the
    first test that failed (or None), and the seconds taken."""
    env = dict(os.environ, SDSWEEP_CLASSIFY_FILE=kernel_path, SDSWEEP_REQUIRE_GPU="1")
    t0 = time.time()
    for binary, name in TESTS:
        r = subprocess.run(
            ["cargo", "test", "--release", "-q", "--test", binary, "--", name],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            if "shader/pipeline" in r.stdout + r.stderr:
                return "INVALID: the mutated kernel does not compile", time.time() - t0
            return f"{binary}::{name}", time.time() - t0
    return None, time.time() - t0


def main():
    names = sys.argv[1:] or list(MUTANTS)
    unknown = [n for n in names if n not in MUTANTS]
    if unknown:
        print(f"unknown mutants {unknown}; allowed: {', '.join(MUTANTS)}", file=sys.stderr)
        return 2
    source = open(KERNEL).read()
    subprocess.run(
        ["cargo", "test", "--release", "--no-run", "-q", "--test", "gpu_classify",
         "--test", "engine_stats"],
        cwd=ROOT,
        check=True,
    )
    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "baseline.wgsl")
        open(base, "w").write(source)
        failed, secs = run_tests(base)
        print(f"baseline (unmutated kernel): {'FAILS ' + failed if failed else 'passes'} ({secs:.0f} s)")
        ok = failed is None
        rows = []
        for name in names:
            what, old, new = MUTANTS[name]
            count = source.count(old)
            if count != 1:
                rows.append((name, what, f"edit matches {count} times (kernel changed?)", 0.0))
                ok = False
                continue
            path = os.path.join(tmp, f"{name}.wgsl")
            open(path, "w").write(source.replace(old, new))
            killer, secs = run_tests(path)
            valid = killer is not None and not killer.startswith("INVALID")
            result = f"killed by {killer}" if valid else (killer or "SURVIVED")
            rows.append((name, what, result, secs))
            ok &= valid
        width = max(len(r[1]) for r in rows)
        print(f"{'mutant':<14} {'what it breaks':<{width}}  result")
        for name, what, result, secs in rows:
            print(f"{name:<14} {what:<{width}}  {result} ({secs:.0f} s)")
    print("classify mutation check:", "every mutant killed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
