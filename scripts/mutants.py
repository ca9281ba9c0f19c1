#!/usr/bin/env python3
"""Kernel mutation check: the GPU test suite must fail for every mutant.

Each mutant is one exact edit of shaders/lane.wgsl (the edit must match
exactly once, so a mutant cannot silently become a no-op when the kernel
changes). The mutated kernel is compiled at run time through
SDSWEEP_KERNEL_FILE (no rebuild); the tests below run against it, fastest
first, and the first failing test kills the mutant. The unmutated kernel,
through the same path, must pass them all.

    scripts/mutants.py            # every mutant, prints the table
    scripts/mutants.py NAME...    # only these

Exit 0 when the baseline passes and every mutant is killed, 1 otherwise.
Needs the test binaries built (`cargo test --release --no-run`) and a GPU
adapter (lavapipe in CI).
"""

import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KERNEL = os.path.join(ROOT, "shaders", "lane.wgsl")

# (test binary, filter): fastest first.
TESTS = [
    ("gpu", "fig12_periodic_cases_match_the_cpu_reference"),
    ("gpu", "f32_time_shares_keep_their_increments"),
    ("gpu_maps", "gpu_lyapunov_exponents_match_the_cpu_on_the_fig12_cases"),
    ("density", "gpu_density_grid_is_the_cpu_reference_grid"),
    ("invariance", "a_cut_kernel_pass_is_recomputed_or_an_error"),
    ("invariance", "gpu_hard_sweep_is_independent"),
]

# name: (what it breaks, exact text, replacement)
MUTANTS = {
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
    "f32-fold": (
        "fold f32 partial times in f32 (no fixed point)",
        "    if REAL_IS_F64 {\n        (*a).stick_frac += (*a).stick_period;",
        "    if true {\n        (*a).stick_frac += (*a).stick_period;",
    ),
}


def run_tests(kernel_path):
    """Runs TESTS against the kernel at kernel_path; returns the first test
    that failed (or None), and the seconds taken. A kernel that does not
    compile is reported as such: it kills nothing."""
    env = dict(os.environ, SDSWEEP_KERNEL_FILE=kernel_path, SDSWEEP_REQUIRE_GPU="1")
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
    # The test binaries are built once, outside the timed rows.
    subprocess.run(["cargo", "test", "--release", "--no-run", "-q"], cwd=ROOT, check=True)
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
    print("mutation check:", "every mutant killed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
