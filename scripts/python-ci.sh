#!/usr/bin/env bash
# The Python package in CI: copies the checkout (tracked and untracked
# files, nothing git ignores: no build output) into a fresh directory,
# creates a virtual environment there, installs maturin, numpy and pytest
# from the package registries pip is configured with, builds the abi3
# wheel from that copy with `pip wheel ./python` (the README's
# `pip install ./python`, timed, in a fresh cargo target directory unless
# SDSWEEP_PY_TARGET_DIR names one to reuse), installs it, and runs
# python/tests with pytest against the CLI binary (SDSWEEP_BIN, or built
# here with `cargo build --release --bin sdsweep`). SDSWEEP_REQUIRE_GPU=1
# (set by .ci/run) makes the GPU tests fail rather than skip without an
# adapter. Prints the wheel's build time and the test time.
#
# Usage: scripts/python-ci.sh [--bin PATH]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

BIN=${SDSWEEP_BIN:-}
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) BIN=$2; shift ;;
    *) echo "python-ci: unknown argument '$1'; allowed: --bin PATH" >&2; exit 2 ;;
  esac
  shift
done

if [ -z "$BIN" ]; then
  cargo build --release --bin sdsweep
  target_dir=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
  BIN="$target_dir/release/sdsweep"
fi
[ -x "$BIN" ] || { echo "python-ci: no sdsweep binary at $BIN" >&2; exit 2; }
BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")

if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  XDG_RUNTIME_DIR="$(mktemp -d)"
  chmod 700 "$XDG_RUNTIME_DIR"
  export XDG_RUNTIME_DIR
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/src"
git ls-files -z --cached --others --exclude-standard |
  tar --null --no-recursion --ignore-failed-read -T - -cf - | tar -xf - -C "$work/src"

start=$(date +%s.%N)
python3 -m venv "$work/venv" || {
  echo "python-ci: python3 -m venv failed; on Debian/Ubuntu install python3-venv (apt-get install -y python3-venv)" >&2
  exit 1
}
# shellcheck disable=SC1091
. "$work/venv/bin/activate"
python -m pip install -q --upgrade pip
python -m pip install -q maturin numpy pytest
venv_s=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")

export CARGO_TARGET_DIR=${SDSWEEP_PY_TARGET_DIR:-$work/target}
echo "python-ci: building the wheel from a clean copy (cargo target $CARGO_TARGET_DIR)" >&2
start=$(date +%s.%N)
(cd "$work/src" && python -m pip wheel -q --no-deps ./python -w "$work/dist")
wheel_s=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")
wheel=$(ls "$work"/dist/sdsweep-*.whl)
case "$wheel" in
  *-abi3-*) ;;
  *) echo "python-ci: $wheel is not an abi3 wheel" >&2; exit 1 ;;
esac
python -m pip install -q "$wheel"

start=$(date +%s.%N)
(cd "$work/src" && SDSWEEP_BIN="$BIN" python -m pytest -q -c python/pyproject.toml python/tests)
tests_s=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")

echo "python-ci: $(basename "$wheel"): venv and tools ${venv_s} s, wheel build ${wheel_s} s, tests ${tests_s} s"
