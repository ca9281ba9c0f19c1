#!/usr/bin/env python3
"""Atlas mutation check: the atlas tests must fail for every mutant of the
atlas code (matching, the unsettled class, merge's re-matching, the basin
share's error). Rust-source mutants, each one exact edit rebuilt and run
against the tests below, fastest first (scripts/mutant_runner.py,
source_check); the unmutated source must pass them all.

    scripts/atlas_mutants.py            # every mutant, prints the table
    scripts/atlas_mutants.py NAME...    # only these

Exit 0 when the baseline passes and every mutant is killed, 1 otherwise.
"""

import sys

sys.dont_write_bytecode = True  # leaves no scripts/__pycache__ in the checkout
import mutant_runner  # noqa: E402

# (test binary, filter): fastest first.
TESTS = [
    ("atlas", "a_lane_still_closing_in"),
    ("atlas", "ids_persist_along_a_branch_and_through_its_period_doubling"),
    ("atlas", "at_0_06_the_atlas_has_the_basin_maps_two_attractors"),
    ("cli_atlas", "shards_merged_and_a_killed_run_resumed"),
]

# name: (file, what it breaks, exact text, replacement)
MUTANTS = {
    "ids-per-value": (
        "src/atlas/matching.rs",
        "give every value's attractors new ids",
        "                    ids[*j] = Some(values[u].attractors[i].id);",
        "                    ids[*j] = None;",
    ),
    "nearest-only": (
        "src/atlas/matching.rs",
        "pair attractors in label order, not by distance",
        "    let row = assignment(&cost);",
        "    let row: Vec<usize> = (0..n).collect();",
    ),
    "never-settling": (
        "src/classify/labels.rs",
        "call every lane without a period settled",
        "        late <= 0.5 * gap(first, q) && late <= 0.05 * extent",
        "        late <= 0.5 * gap(first, q) && late <= 0.0 * extent",
    ),
    "merge-no-rematch": (
        "src/run/atlas.rs",
        "join atlas shards without matching them again",
        "    matching::assign_ids(&mut values, spec.direction, spec.match_distance);\n    let atlas",
        "    let atlas",
    ),
    "stderr": (
        "src/atlas/mod.rs",
        "drop the (1 - p) of the basin share's error",
        "    (p, (p * (1.0 - p) / n as f64).sqrt())",
        "    (p, (p / n as f64).sqrt())",
    ),
}


def main(argv):
    return mutant_runner.source_check(TESTS, MUTANTS, "atlas mutation check", argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
