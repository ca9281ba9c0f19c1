#!/usr/bin/env python3
"""Atlas mutation check: the atlas tests must fail for every mutant of the
atlas code (matching, the unsettled class, merge's re-matching, the basin
share's error). The mutants and the tests that must kill them are data,
scripts/mutants/atlas.json; scripts/mutant_runner.py (source_check_file)
runs them, and says how to call it.
"""

import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

if __name__ == "__main__":
    sys.exit(mutant_runner.source_check_file("atlas", sys.argv[1:]))
