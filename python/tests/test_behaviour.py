"""What the package must show besides the CLI's numbers: the paper's
periods, the CLI's error messages as Python exceptions, the GIL released
while lanes run, progress and Ctrl-C, and a million-lane density scan in
bounded memory."""

import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import sdsweep

# The paper's periodic Fig. 12 cases (tests/common/mod.rs FIG12_PERIODIC),
# on the schedule the Rust tests use (500 steps, 400 transient, 200 samples).
FIG12_PERIODIC = [(0.06, 1), (0.35, 2), (0.372, 4), (1.3, 1)]


def test_fig12_periodic_cases_give_the_papers_periods(backend):
    fs = [f for f, _ in FIG12_PERIODIC]
    r = sdsweep.bifurcation("f", fs, transient=400, samples=200, backend=backend, multipliers=True)
    assert r.summary["period"].tolist() == [float(p) for _, p in FIG12_PERIODIC]
    assert (r.summary["status"] == 0).all()
    # Periodic orbits are stable: every multiplier inside the unit circle.
    assert (r.summary["mult_max"] < 1).all()


def test_fig12_chaotic_cases_have_no_period(backend):
    r = sdsweep.bifurcation("f", [0.42, 0.7], transient=300, samples=100, backend=backend)
    assert r.summary["period"].tolist() == [0.0, 0.0]


def test_params_defaults_are_the_librarys():
    from sdsweep import _sdsweep

    assert sdsweep.Params().astuple() == _sdsweep.default_params()
    assert sdsweep.Params.fig12(0.35) == sdsweep.Params(f=0.35)
    assert sdsweep.Params.fig12(0.35).astuple() == _sdsweep.fig12_params(0.35)
    a = sdsweep.bifurcation("f", [0.35], params=sdsweep.Params.fig12(0.0), transient=20, samples=8, backend="cpu")
    b = sdsweep.bifurcation("f", [0.35], transient=20, samples=8, backend="cpu")
    assert np.array_equal(a.sample_rows, b.sample_rows)


@pytest.mark.parametrize(
    "py, args",
    [
        (dict(mu_k=0.2), ["--mu-k", "0.2"]),
        (dict(p_max=80), ["--p-max", "80"]),
        (dict(vary="q"), ["--vary", "q", "0:1:3"]),
        (dict(steps_per_period=3), ["--steps-per-period", "3"]),
        (dict(values=[0.1, float("nan")]), ["--values", "0.1,NaN"]),
    ],
)
def test_bad_arguments_raise_value_error_with_the_clis_message(cli, tmp_path, py, args):
    cli_args = list(args)
    if "--vary" not in cli_args and "--values" not in cli_args:
        cli_args = ["--vary", "f", "0:1:3", *cli_args]
    elif "--values" in cli_args:
        cli_args = ["--vary", "f", *cli_args]
    p = cli("bifurcation", *cli_args, "--summary", tmp_path / "s.csv", check=False)
    assert p.returncode == 2, p.stderr
    message = p.stderr.strip().splitlines()[-1].removeprefix("sdsweep: ")
    kw = dict(vary="f", values=[0.0, 0.5, 1.0], backend="cpu")
    kw.update(py)
    with pytest.raises(ValueError) as e:
        sdsweep.bifurcation(**kw)
    assert str(e.value) == message
    assert not (tmp_path / "s.csv").exists()


def test_a_basin_start_off_the_belt_is_the_clis_value_error(cli):
    p = cli("basin", "--x", "0:1:3", "--y", "0:1:3", "--g1", "0.1", "--alpha", "2", check=False)
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        sdsweep.basin([0, 0.5, 1], [0, 0.5, 1], g1=0.1, alpha=2, backend="cpu")
    assert str(e.value) == p.stderr.strip().removeprefix("sdsweep: ")


def test_a_missing_adapter_is_the_clis_runtime_error(cli, tmp_path):
    p = cli(
        "bifurcation", "--vary", "f", "0:1:3", "--backend", "gpu", "--adapter", "nosuch",
        "--summary", tmp_path / "s.csv", check=False,
    )
    assert p.returncode == 1
    with pytest.raises(RuntimeError) as e:
        sdsweep.bifurcation("f", [0.0, 0.5, 1.0], backend="gpu", adapter="nosuch")
    assert str(e.value) == p.stderr.strip().removeprefix("sdsweep: ")
    with pytest.raises(ValueError, match="--backend tpu: allowed: auto, gpu, cpu"):
        sdsweep.bifurcation("f", [0.1], backend="tpu")


def _long_sweep(backend, **kw):
    return sdsweep.bifurcation(
        "f", np.linspace(0.3, 0.5, 400), transient=200, samples=50, backend=backend,
        keep_samples=False, chunk_lanes=40, **kw,
    )


def test_the_gil_is_released_while_lanes_run(backend):
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        time.sleep(0.05)
        before = counter[0]
        t0 = time.perf_counter()
        _long_sweep(backend)
        during = counter[0] - before
        elapsed = time.perf_counter() - t0
    finally:
        stop.set()
        t.join()
    print(f"{backend}: the other thread counted {during} in the sweep's {elapsed:.2f} s", file=sys.stderr)
    assert elapsed > 0.2, "the sweep was too short to tell"
    # Holding the GIL, the sweep would let the counter advance only at
    # the interpreter's switch interval; released, it runs freely.
    assert during > 100_000 * elapsed


def test_progress_is_called_with_lanes_and_its_exception_stops_the_sweep():
    seen = []
    _long_sweep("cpu", progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (400, 400)
    assert all(t == 400 for _, t in seen) and seen == sorted(seen)

    class Stop(Exception):
        pass

    calls = []

    def stop(done, total):
        calls.append(done)
        if done >= 80:
            raise Stop("enough")

    t0 = time.perf_counter()
    with pytest.raises(Stop):
        _long_sweep("cpu", progress=stop)
    assert time.perf_counter() - t0 < 30
    assert calls[-1] < 400


def test_ctrl_c_stops_a_sweep_cleanly():
    import _thread

    timer = threading.Timer(0.5, _thread.interrupt_main)
    done = []
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        _long_sweep("cpu", progress=lambda d, t: done.append(d))
    stopped = time.perf_counter() - t0
    timer.cancel()
    # It stopped at a chunk boundary, long before the 400 lanes.
    assert not done or done[-1] < 400
    print(f"stopped {stopped:.2f} s after the start (interrupt at 0.5 s)", file=sys.stderr)
    # The engine is still usable afterwards.
    r = sdsweep.bifurcation("f", [0.35], transient=20, samples=8, backend="cpu")
    assert r.summary["status"][0] == 0


def test_tqdm_bar_when_asked():
    pytest.importorskip("tqdm")
    r = sdsweep.bifurcation("f", [0.3, 0.35], transient=20, samples=8, backend="cpu", progress=True)
    assert r.summary["period"].shape == (2,)


RSS_SCRIPT = textwrap.dedent(
    """
    import resource, sys, numpy as np, sdsweep
    lanes = int(sys.argv[1])
    values = sdsweep.linspace(0.0, 1.4, lanes)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    r = sdsweep.bifurcation("f", values, transient=1, samples=2, steps_per_period=16,
                            backend=sys.argv[2], keep_samples=False, summary=False,
                            density=(400, 300))
    grid = r.density()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(int(grid.sum()), base // 1024, peak // 1024)
    """
)


def test_a_million_lane_density_sweep_returns_its_grid_without_holding_samples(tmp_path):
    script = tmp_path / "rss.py"
    script.write_text(RSS_SCRIPT)
    lanes = 1 << 20
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, str(script), str(lanes), "cpu"], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr
    counted, base_mb, peak_mb = map(int, p.stdout.split())
    print(
        f"1M-lane density sweep: {counted} samples counted, peak RSS {peak_mb} MB "
        f"({base_mb} MB before the sweep), {time.perf_counter() - t0:.1f} s",
        file=sys.stderr,
    )
    assert counted > 0
    # Measured on the CPU path (2026-12-18): 220 MB density-only, 306 MB
    # when the same sweep keeps its samples (2 samples x 6 float64 columns
    # per lane, 96 MiB of rows). What remains is the chunk loop's lane
    # results (3 chunks of 2^20 lanes, two held at once), as the CLI's.
    assert peak_mb < 280, f"peak RSS {peak_mb} MB"


def test_adapter_all_says_what_the_cli_says_of_its_drop_to_f32(cli, tmp_path):
    devices = sdsweep.devices()
    if not ({d["f64"] for d in devices} >= {True, False}):
        pytest.skip("not a mix of f64 and f32-only adapters")
    p = cli(
        "bifurcation", "--vary", "f", "0:1:2", "--adapter", "all", "--transient", "2",
        "--samples", "2", "--summary", tmp_path / "s.csv",
    )
    said = [
        line.removeprefix("sdsweep: ") for line in p.stderr.splitlines()
        if "--adapter all runs every adapter in f32" in line
    ]
    info = sdsweep.engine(adapter="all")
    assert len(said) == 1 and info["notes"] == said, (p.stderr, info)
    assert info["precision"] == "f32"
    # A single adapter's choice needs no note.
    assert sdsweep.engine(backend="cpu")["notes"] == []
