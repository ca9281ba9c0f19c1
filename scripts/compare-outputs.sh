#!/usr/bin/env bash
# Runs one fixed set of sdsweep commands with two binaries and compares every
# file they write, byte for byte (manifests aside: they hold wall times).
# Every flag is given explicitly, so that a change of defaults does not
# count as a change of output.
#
#   scripts/compare-outputs.sh OLD_BINARY NEW_BINARY [WORKDIR]
#
# Exit 0 when every output is the same, 1 otherwise (the differing files
# are listed). The set: the README's main command (smaller), a basin map, a
# regime map, a continuation sweep, `figures` (CSV and PNG), a killed and
# resumed run, and a merged shard set; CPU backend, so any machine runs it.
set -euo pipefail
old=$(realpath "$1")
new=$(realpath "$2")
work=${3:-$(mktemp -d)}
mkdir -p "$work"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
chmod 700 "$XDG_RUNTIME_DIR"

common=(--backend cpu --precision f64 --steps-per-period 100 --quiet)
run_set() {
  local bin=$1 d=$2
  rm -rf "$d"
  mkdir -p "$d"
  cd "$d"
  "$bin" bifurcation --vary f --from 0 --to 1.4 --lanes 140 --transient 50 --samples 20 \
    --p-max 10 "${common[@]}" --out samples.csv --summary summary.csv --png bifurcation.png
  "$bin" basin --x=-1:1:24 --y=-0.6:0.6:16 --transient 40 --samples 16 --p-max 8 \
    "${common[@]}" --out basin.csv --labels labels.csv --png basin.png > basin.txt
  "$bin" regime --vary f 0.2:0.6:12 --vary w 0.9:1.2:8 --transient 40 --samples 16 --p-max 8 \
    "${common[@]}" --out regime.csv --png regime.png
  "$bin" bifurcation --vary f --from 0.3 --to 0.45 --lanes 40 --transient 40 --samples 16 \
    --p-max 8 --continuation both --runs 4 "${common[@]}" --summary continuation.csv
  "$bin" figures --out figures --backend cpu --quiet > figures.txt
  # A run stopped after its first chunk, then resumed.
  SDSWEEP_ABORT_AFTER_CHUNK=0 "$bin" bifurcation --vary f --from 0 --to 1.4 --lanes 60 \
    --transient 30 --samples 10 --p-max 5 "${common[@]}" --chunk-lanes 20 --run-dir run \
    --out resumed.csv --summary resumed-summary.csv 2> /dev/null || true
  "$bin" bifurcation --vary f --from 0 --to 1.4 --lanes 60 --transient 30 --samples 10 \
    --p-max 5 "${common[@]}" --chunk-lanes 20 --run-dir run --resume \
    --out resumed.csv --summary resumed-summary.csv 2> /dev/null
  for i in 0 1 2; do
    "$bin" bifurcation --vary f --from 0 --to 1.4 --lanes 60 --transient 30 --samples 10 \
      --p-max 5 "${common[@]}" --shard $i/3 --out shard$i.csv --summary shard$i-summary.csv
  done
  "$bin" merge --out merged.csv shard0.csv shard1.csv shard2.csv
  "$bin" merge --out merged-summary.csv shard0-summary.csv shard1-summary.csv shard2-summary.csv
  rm -rf run
  cd - > /dev/null
}

run_set "$old" "$work/old" 2> "$work/old.log"
run_set "$new" "$work/new" 2> "$work/new.log"
status=0
files=0
while IFS= read -r f; do
  files=$((files + 1))
  if ! cmp -s "$work/old/$f" "$work/new/$f"; then
    echo "differs: $f"
    status=1
  fi
done < <(cd "$work/old" && find . -type f ! -name '*.manifest.json' ! -name 'index.md' | sort)
# Files only one side wrote.
diff <(cd "$work/old" && find . -type f ! -name '*.manifest.json' | sort) \
     <(cd "$work/new" && find . -type f ! -name '*.manifest.json' | sort) || status=1
echo "compared $files files: $([ $status = 0 ] && echo 'all the same' || echo 'DIFFERENCES')"
exit $status
