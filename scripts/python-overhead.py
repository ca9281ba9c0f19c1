#!/usr/bin/env python3
"""The overhead of a Python call against the binary for the same sweep.

For a small and a large `bifurcation` sweep (summary and samples as .npy),
on each backend asked for, times: the CLI process end to end (`sdsweep
bifurcation ... --out s.npy --summary u.npy`), a fresh Python process
doing the same call (`import sdsweep; sdsweep.bifurcation(...)`: import,
engine start, sweep, arrays), and the call in a warm process (engine made
once and kept, as in a notebook). Median of --repeat runs each; prints a
Markdown table. The numbers are checked equal first.

Usage: python3 scripts/python-overhead.py --bin target/release/sdsweep
       [--backends cpu,gpu] [--repeat 3]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import sdsweep

SWEEPS = {
    # lanes, transient, samples
    "small": (16, 20, 10),
    "large": (2000, 200, 100),
}


def cli_args(lanes, transient, samples, backend, d):
    return ["bifurcation", "--vary", "f", f"0.3:0.5:{lanes}", "--transient", str(transient),
            "--samples", str(samples), "--backend", backend, "--quiet",
            "--out", os.path.join(d, "s.npy"), "--summary", os.path.join(d, "u.npy")]


def py_call(lanes, transient, samples, backend):
    return sdsweep.bifurcation("f", sdsweep.linspace(0.3, 0.5, lanes), transient=transient,
                               samples=samples, backend=backend)


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--backends", default="cpu,gpu")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    rows = []
    for backend in a.backends.split(","):
        for name, (lanes, tr, sa) in SWEEPS.items():
            with tempfile.TemporaryDirectory() as d:
                args = cli_args(lanes, tr, sa, backend, d)
                subprocess.run([a.bin, *args], check=True, capture_output=True)
                r = py_call(lanes, tr, sa, backend)
                assert np.array_equal(r.sample_rows, np.load(os.path.join(d, "s.npy")), equal_nan=True)
                assert np.array_equal(r.summary_rows, np.load(os.path.join(d, "u.npy")), equal_nan=True)
                cli = [timed(lambda: subprocess.run([a.bin, *args], check=True, capture_output=True))
                       for _ in range(a.repeat)]
                code = (f"import sdsweep; sdsweep.bifurcation('f', sdsweep.linspace(0.3, 0.5, {lanes}), "
                        f"transient={tr}, samples={sa}, backend='{backend}')")
                cold = [timed(lambda: subprocess.run([sys.executable, "-c", code], check=True))
                        for _ in range(a.repeat)]
                warm = [timed(lambda: py_call(lanes, tr, sa, backend)) for _ in range(a.repeat)]
            m = [statistics.median(x) for x in (cli, cold, warm)]
            rows.append((backend, name, lanes, tr + sa, *m))
    print("| backend | sweep | lanes | periods | CLI process s | Python process s | Python call (warm) s | fresh process / CLI | warm call / CLI |")
    print("|---|---|---|---|---|---|---|---|---|")
    for b, n, lanes, per, cli, cold, warm in rows:
        print(f"| {b} | {n} | {lanes} | {per} | {cli:.3f} | {cold:.3f} | {warm:.3f} | {cold / cli:.2f} | {warm / cli:.2f} |")


if __name__ == "__main__":
    main()
