#!/usr/bin/env python3
"""Stability mutation check: the CPU stability tests must fail for every
mutant of the Floquet and bifurcation code (src/stability, the reference
integrator's saltation).

Unlike the kernel scripts (scripts/mutants.py, scripts/classify_mutants.py:
a kernel swapped at run time), these mutants are Rust source: each one is
one exact edit (matching exactly once, so a mutant cannot silently become a
no-op when the code changes) written into the file, the tests rebuilt and
run against it, fastest first, the first failing test killing it; the file
is restored whatever happens. The mutants and their tests are data,
scripts/mutants/stability.json; scripts/mutant_runner.py
(source_check_file) runs them, and says how to call it.
"""

import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

if __name__ == "__main__":
    sys.exit(mutant_runner.source_check_file("stability", sys.argv[1:]))
