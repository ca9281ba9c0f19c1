#!/usr/bin/env bash
# The library-first house's duplication bound: the tool library's
# `duplicates` over the whole tree, its pairs outside tests/ and benches/
# counted, at most 3 that are not boilerplate (identical runs, or runs alike
# but for names and values that the tool does not mark as thin declaration
# shapes such as struct field lists). Prints every counted pair. Where the
# tool is not installed (it comes with the workplace's tool library, not with
# this repository) it says so and passes.
set -euo pipefail
cd "$(dirname "$0")/.."
max=${1:-3}
if ! command -v duplicates >/dev/null 2>&1; then
  echo "duplicates-check: skipped, no 'duplicates' command on this machine"
  exit 0
fi
report=$(duplicates --most 200 --seconds 300)
echo "$report" | head -1
if echo "$report" | grep -q '^incomplete:'; then
  echo "$report" | grep '^incomplete:'
  echo "duplicates-check: the tool did not read the whole tree" >&2
  exit 1
fi
outside=$(echo "$report" | grep -E '^D[0-9]+ ' | grep -v 'tests/\|benches/' || true)
counted=$(echo "$outside" | grep -v 'boilerplate' | grep -E '^D' || true)
n_out=$(echo "$outside" | grep -cE '^D' || true)
n=$(echo "$counted" | grep -cE '^D' || true)
echo "duplicates-check: $n_out pairs outside tests/ and benches/, $n not boilerplate (allowed: $max)"
[ -n "$counted" ] && echo "$counted"
if [ "$n" -gt "$max" ]; then
  echo "duplicates-check: $n pairs that are not boilerplate outside tests/ and benches/; allowed: at most $max" >&2
  exit 1
fi
