#!/bin/bash
# Runs two sdsweep binaries (OLD NEW) on the same commands, every flag
# explicit, and compares every output, stdout and stderr byte for byte
# (manifests excepted, and index.md's wall times and rates: they are times). Used for the issue 11 restructuring:
#   scripts/compare_binaries.sh /tmp/sdsweep-base target/release/sdsweep
set -u
OLD=$1 NEW=$2
ROOT=$(mktemp -d)
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
fail=0
run() { # name, args... ({D} is the output directory)
  local name=$1; shift
  for who in old new; do
    local bin=$OLD; [ $who = new ] && bin=$NEW
    local d=$ROOT/$who/$name; mkdir -p "$d"
    if [ "$1" = sh ]; then
      bash -c "${2//\{D\}/$d}" "$bin" > "$d/stdout.txt" 2> "$d/stderr.txt" || echo "exit $?" >> "$d/stdout.txt"
    else
      "$bin" "${@//\{D\}/$d}" > "$d/stdout.txt" 2> "$d/stderr.txt" || echo "exit $?" >> "$d/stdout.txt"
    fi
    sed -i "s|$d|{D}|g" "$d/stdout.txt" "$d/stderr.txt"
  done
}
E=(--backend cpu --precision f64 --quiet)
S=(--steps-per-period 200 --alpha 0.4 --g1 2 --mu-s 0.1 --mu-k 0.05 --v0 0.2 --c 0.048 --w 1.08 --x0 0.12 --y0 0.01)
run bif bifurcation --vary f --from 0 --to 1.4 --lanes 120 --transient 40 --samples 16 --p-max 8 "${S[@]}" "${E[@]}" --summary {D}/summary.csv --out {D}/samples.csv --png {D}/bif.png --png-size 400x300 --dpi 96
run bifnpy bifurcation --vary f --from 0 --to 1.4 --lanes 60 --transient 40 --samples 16 --p-max 8 "${S[@]}" "${E[@]}" --summary {D}/summary.npy --out {D}/samples.npy
run cont bifurcation --vary f --values 0.36,0.365,0.37,0.375,0.38 --continuation both --runs 2 --transient 40 --samples 16 --p-max 8 "${S[@]}" "${E[@]}" --summary {D}/summary.csv --out {D}/samples.csv
run basin basin --x -0.4:0.4:12 --y -0.3:0.3:10 --transient 40 --samples 32 --p-max 16 --match-tol 0.001 --f 0 "${E[@]}" --out {D}/basin.csv --labels {D}/labels.csv --png {D}/basin.png --png-size 300x300 --dpi 96
run regime regime --vary f 0:1.4:12 --vary w 0.8:1.3:6 --transient 40 --samples 16 --p-max 8 "${E[@]}" --out {D}/regime.csv
run resume sh "SDSWEEP_FAIL_ENGINE_AT_CHUNK=2 \"\$0\" bifurcation --vary f --from 0 --to 1.4 --lanes 80 --transient 40 --samples 16 --p-max 8 --chunk-lanes 20 --backend cpu --precision f64 --quiet --run-dir {D}/rd --summary {D}/summary.csv; \"\$0\" bifurcation --vary f --from 0 --to 1.4 --lanes 80 --transient 40 --samples 16 --p-max 8 --chunk-lanes 20 --backend cpu --precision f64 --quiet --run-dir {D}/rd --resume --summary {D}/summary.csv"
run merge sh "for i in 0 1 2; do \"\$0\" bifurcation --vary f --from 0 --to 1.4 --lanes 90 --transient 40 --samples 16 --p-max 8 --backend cpu --precision f64 --quiet --shard \$i/3 --summary {D}/s\$i.csv --out {D}/o\$i.npy || exit 1; done; \"\$0\" merge --out {D}/summary.csv {D}/s0.csv {D}/s1.csv {D}/s2.csv && \"\$0\" merge --out {D}/samples.npy {D}/o0.npy {D}/o1.npy {D}/o2.npy"
run figures figures --out {D}/figs --backend cpu --quiet --png-size 640x480 --dpi 96
cd "$ROOT/old" || exit 1
n=0
while IFS= read -r f; do
  case "$f" in *.json) continue;; esac
  n=$((n+1))
  if [[ "$f" == *index.md ]]; then
    # index.md states wall times and rates: compared without them.
    t='s/[0-9.]+(e[0-9]+)? (s wall time|s on |lane-steps\/s)/T \2/g'
    cmp -s <(sed -E "$t" "$ROOT/old/$f") <(sed -E "$t" "$ROOT/new/$f") || { echo "DIFFERS: $f"; fail=1; }
  elif ! cmp -s "$ROOT/old/$f" "$ROOT/new/$f"; then echo "DIFFERS: $f"; fail=1; fi
done < <(find . -type f | sort)
echo "compared $n files under $ROOT; $( [ $fail = 0 ] && echo all identical || echo some differ)"
exit $fail
