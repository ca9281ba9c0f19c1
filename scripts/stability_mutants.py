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

import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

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


def main(argv):
    return mutant_runner.source_check(TESTS, MUTANTS, "stability mutation check", argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
