#!/usr/bin/env python3
"""Stability mutation check: the CPU stability tests must fail for every
mutant of the Floquet and bifurcation code (src/stability, the reference
integrator's saltation).

Unlike the kernel scripts (scripts/mutants.py, scripts/classify_mutants.py:
a kernel swapped at run time), these mutants are Rust source: each one is
one exact edit (matching exactly once, so a mutant cannot silently become a
no-op when the code changes) written into the file, the tests below rebuilt
and run against it, fastest first, the first failing test killing it; the
file is restored whatever happens. The unmutated source must pass them all.

    scripts/stability_mutants.py            # every mutant, prints the table
    scripts/stability_mutants.py NAME...    # only these

Exit 0 when the baseline passes and every mutant is killed, 1 otherwise.
"""

import os
import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

ROOT = mutant_runner.ROOT

# (test binary, filter): fastest first.
TESTS = [
    ("stability", "multipliers_equal_a_finite_difference_jacobian"),
    ("stability", "a_stick_phase_gives_a_zero_multiplier"),
    ("stability", "the_damped_linear_oscillator"),
    ("stability", "bifurcations_along_the_branch_from_the_paper_start"),
]

# name: (file, what it breaks, exact text, replacement)
MUTANTS = {
    "eigen-order": (
        "src/stability/mod.rs",
        "sort the multipliers larger modulus first",
        "    if pair[0].modulus() > pair[1].modulus() {",
        "    if pair[0].modulus() < pair[1].modulus() {",
    ),
    "stuck-tangent": (
        "src/stability/mod.rs",
        "keep the x' tangent start on the stick surface",
        "    let second = if s.mode == Mode::Stick {\n        [0.0, 0.0]",
        "    let second = if s.mode == Mode::Stick {\n        [0.0, 1.0]",
    ),
    "newton-sign": (
        "src/stability/mod.rs",
        "step Newton the wrong way in x",
        "    let dx = -(d * r.0 - b * r.1) / det;",
        "    let dx = (d * r.0 - b * r.1) / det;",
    ),
    "crossing-saltation": (
        "src/integrate/mod.rs",
        "drop the reference's saltation of a crossing",
        "            Transition::Crossed { to, .. } => d[1] *= accel(to) / accel(from),",
        "            Transition::Crossed { .. } => {}",
    ),
    "pd-sign": (
        "src/stability/bifurcations/branch.rs",
        "name a multiplier through +1 a period doubling",
        "                } else if m.re < 0.0 {",
        "                } else if m.re > 0.0 {",
    ),
}


def run_tests():
    """The first test that fails (or None), and the seconds taken: the
    shared runner's loop, with no kernel to swap (the source is rebuilt)."""
    return mutant_runner.run_tests(TESTS, invalid="error[E")


def main(argv):
    names = argv or list(MUTANTS)
    unknown = [n for n in names if n not in MUTANTS]
    if unknown:
        print(f"unknown mutants {unknown}; allowed: {', '.join(MUTANTS)}", file=sys.stderr)
        return 2
    failed, secs = run_tests()
    if failed:
        print(f"baseline (unmutated source): FAILS {failed}")
        print("stability mutation check: FAILED")
        return 1
    print(f"baseline (unmutated source): passes ({secs:.0f} s)")
    print(f"{'mutant':20} {'what it breaks':50} result")
    survivors = 0
    for name in names:
        path, what, text, replacement = MUTANTS[name]
        full = os.path.join(ROOT, path)
        source = open(full).read()
        if source.count(text) != 1:
            print(f"{name:20} {what:50} STALE: the edit matches {source.count(text)} times")
            survivors += 1
            continue
        try:
            with open(full, "w") as f:
                f.write(source.replace(text, replacement))
            killer, secs = run_tests()
        finally:
            with open(full, "w") as f:
                f.write(source)
        if killer is None or killer.startswith("INVALID"):
            survivors += 1
            print(f"{name:20} {what:50} SURVIVED {killer or ''}")
        else:
            print(f"{name:20} {what:50} killed by {killer} ({secs:.0f} s)")
    ok = survivors == 0
    print(f"stability mutation check: {'every mutant killed' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
