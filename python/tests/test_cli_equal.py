"""Every call's arrays equal the CLI's outputs for the same arguments, bit
for bit in f64: .npy files compared as their float64 bit patterns, CSV
cells through float() (round-trip precision), JSON through json.loads."""

import csv
import json

import numpy as np
import pytest

import sdsweep


def bits(a):
    """float64 bit patterns (NaN compared as the one NaN the library writes)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_bits_equal(got, want, what):
    got, want = np.asarray(got, dtype=np.float64), np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, f"{what}: shape {got.shape} vs the CLI's {want.shape}"
    diff = np.flatnonzero(bits(got) != bits(want))
    assert diff.size == 0, (
        f"{what}: {diff.size} values differ, first at flat index {diff[0]}: "
        f"{got.flat[diff[0]]!r} vs the CLI's {want.flat[diff[0]]!r}"
    )


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def cell(v):
    """A CSV cell as the .npy writer would hold it: a number, or NaN when empty."""
    if v == "":
        return float("nan")
    return float(v)


SWEEP = ["--transient", 40, "--samples", 24, "--quiet"]


@pytest.mark.parametrize("extra", [[], ["--lyapunov"], ["--multipliers"]])
def test_bifurcation_arrays_are_the_clis_npy_files(cli, tmp_path, backend, extra):
    cli(
        "bifurcation", "--vary", "f", "0.3:0.4:9", *SWEEP, "--backend", backend, *extra,
        "--out", tmp_path / "s.npy", "--summary", tmp_path / "u.npy",
        "--density", "16x12", "--density-out", tmp_path / "d.npy",
    )
    r = sdsweep.bifurcation(
        "f", sdsweep.linspace(0.3, 0.4, 9), transient=40, samples=24, backend=backend,
        lyapunov="--lyapunov" in extra, multipliers="--multipliers" in extra, density=(16, 12),
    )
    assert_bits_equal(r.sample_rows, np.load(tmp_path / "s.npy"), "samples")
    assert_bits_equal(r.summary_rows, np.load(tmp_path / "u.npy"), "summary")
    assert_bits_equal(r.density(), np.load(tmp_path / "d.npy"), "density")
    assert r.engine["backend"] == backend
    assert r.samples.shape == (9, 24, 3)
    assert_bits_equal(r.samples[:, :, 0].reshape(-1), r.sample_rows[:, 3], "samples cube x")
    # The grid binned here from the samples is the engine's.
    assert_bits_equal(r.density((16, 12), (-5, 5)), r.density(), "density from samples")


@pytest.mark.parametrize("only", ["summary", "density"])
def test_summary_only_and_density_only_sweeps_are_the_clis(cli, tmp_path, backend, only):
    # Without samples the engine takes its other paths: summaries classified
    # on the device, samples binned on the device and never read back.
    out = ["--summary", tmp_path / "u.npy"] if only == "summary" else [
        "--density", "20x16", "--density-out", tmp_path / "d.npy"]
    cli("bifurcation", "--vary", "f", "0.05:1.3:40", *SWEEP, "--backend", backend, *out)
    r = sdsweep.bifurcation(
        "f", sdsweep.linspace(0.05, 1.3, 40), transient=40, samples=24, backend=backend,
        keep_samples=False, summary=only == "summary", density=(20, 16) if only == "density" else None,
    )
    assert r.sample_rows is None
    if only == "summary":
        assert_bits_equal(r.summary_rows, np.load(tmp_path / "u.npy"), "summary")
    else:
        assert r.summary_rows is None
        assert_bits_equal(r.density(), np.load(tmp_path / "d.npy"), "density")
        with pytest.raises(ValueError, match="kept no samples"):
            r.samples


def test_bifurcation_with_numpy_values_is_the_clis_values_list(cli, tmp_path):
    values = np.linspace(0.3, 0.4, 7)
    cli(
        "bifurcation", "--vary", "mu-k", "--values", ",".join(repr(float(v) / 8) for v in values),
        *SWEEP, "--backend", "cpu", "--f", "0.2", "--out", tmp_path / "s.npy", "--summary", tmp_path / "u.csv",
    )
    r = sdsweep.bifurcation("mu_k", values / 8, transient=40, samples=24, backend="cpu", f=0.2)
    assert_bits_equal(r.sample_rows, np.load(tmp_path / "s.npy"), "samples")
    rows = read_csv(tmp_path / "u.csv")
    assert r.summary_columns[:2] == ["mu_k", "lane"]
    for name in ["mu_k", "lane", "period", "stick_fraction", "above_fraction", "stick_episodes"]:
        assert_bits_equal(r.summary[name], [cell(row[name]) for row in rows], name)
    assert [sdsweep.STATUSES[int(s)] for s in r.summary["status"]] == [row["status"] for row in rows]


@pytest.mark.parametrize("direction", ["up", "both"])
def test_continuation_is_the_clis(cli, tmp_path, direction):
    cli(
        "bifurcation", "--vary", "f", "0.36:0.38:6", *SWEEP, "--backend", "cpu",
        "--continuation", direction, "--runs", 2, "--lyapunov",
        "--out", tmp_path / "s.npy", "--summary", tmp_path / "u.npy",
    )
    r = sdsweep.bifurcation(
        "f", sdsweep.linspace(0.36, 0.38, 6)[::-1], transient=40, samples=24, backend="cpu",
        continuation=direction, runs=2, lyapunov=True,
    )
    assert_bits_equal(r.sample_rows, np.load(tmp_path / "s.npy"), "samples")
    assert_bits_equal(r.summary_rows, np.load(tmp_path / "u.npy"), "summary")
    want = (6, 24, 3) if direction == "up" else (2, 6, 24, 3)
    assert r.samples.shape == want


def test_regime_is_the_clis_csv(cli, tmp_path, backend):
    cli(
        "regime", "--vary", "f", "0.3:0.4:4", "--vary", "c", "0.04:0.05:3", *SWEEP,
        "--backend", backend, "--out", tmp_path / "r.csv",
    )
    r = sdsweep.regime(
        "f", sdsweep.linspace(0.3, 0.4, 4), "c", sdsweep.linspace(0.04, 0.05, 3),
        transient=40, samples=24, backend=backend,
    )
    rows = read_csv(tmp_path / "r.csv")
    assert list(rows[0].keys()) == r.summary_columns
    for name in r.summary_columns:
        if name == "status":
            assert [sdsweep.STATUSES[int(s)] for s in r.summary[name]] == [row[name] for row in rows]
        else:
            assert_bits_equal(r.summary[name], [cell(row[name]) for row in rows], name)
    assert r.period.shape == (3, 4)


def test_basin_is_the_clis_csv_labels_and_metrics(cli, tmp_path, backend):
    p = cli(
        "basin", "--x", "-1:1:7", "--y", "-0.6:0.6:5", "--f", "0.3", *SWEEP, "--backend", backend,
        "--out", tmp_path / "b.csv", "--labels", tmp_path / "l.csv", "--metrics", tmp_path / "m.csv",
        "--format", "json",
    )
    b = sdsweep.basin(
        sdsweep.linspace(-1, 1, 7), sdsweep.linspace(-0.6, 0.6, 5), f=0.3,
        transient=40, samples=24, backend=backend,
    )
    rows = read_csv(tmp_path / "b.csv")
    assert b.labels.shape == (5, 7)
    assert_bits_equal(b.labels.reshape(-1), [cell(r["label"]) for r in rows], "label")
    assert_bits_equal(b.period.reshape(-1), [cell(r["period"]) for r in rows], "period")
    assert_bits_equal(b.stick_fraction.reshape(-1), [cell(r["stick_fraction"]) for r in rows], "stick_fraction")
    assert [sdsweep.STATUSES[int(s)] for s in b.status.reshape(-1)] == [r["status"] for r in rows]
    assert_bits_equal(np.repeat(b.y, 7), [cell(r["y0"]) for r in rows], "y0")
    assert_bits_equal(np.tile(b.x, 5), [cell(r["x0"]) for r in rows], "x0")
    # The label table printed as JSON, and the metrics row.
    assert b.attractors == json.loads(p.stdout)
    (m,) = read_csv(tmp_path / "m.csv")
    assert list(m.keys()) == list(b.metrics.keys())
    assert_bits_equal(list(b.metrics.values()), [cell(v) for v in m.values()], "metrics")


def test_orbit_is_the_clis_csv(cli, tmp_path):
    cli("orbit", "--periods", 3, "--transient", 2, "--f", "0.35", "--out", tmp_path / "o.csv")
    o = sdsweep.orbit(periods=3, transient=2, f=0.35)
    rows = read_csv(tmp_path / "o.csv")
    for name in ["t", "x", "y"]:
        assert_bits_equal(getattr(o, name), [float(r[name]) for r in rows], name)
    assert [sdsweep.MODES[m] for m in o.mode] == [r["mode"] for r in rows]
    assert o.status == "ok"


def test_equilibria_and_energies_are_the_clis_json(cli):
    for args, kw in [([], {}), (["--mu-k", "0.08", "--alpha", "0.45"], dict(mu_k=0.08, alpha=0.45))]:
        want = json.loads(cli("equilibria", "--format", "json", *args).stdout)
        got = sdsweep.equilibria(**kw)
        assert list(got.keys()) == list(want[0].keys())
        for k in got:
            if got[k].dtype == object:
                assert list(got[k]) == [w[k] for w in want]
            else:
                assert_bits_equal(got[k], [np.nan if w[k] is None else w[k] for w in want], k)
    want = json.loads(cli("energies", "--format", "json", "--v0", "0.25").stdout)
    assert sdsweep.energies(v0=0.25) == want


def test_sliding_region_is_the_clis_json(cli):
    args = ["--nx", 80, "--nt", 60, "--f", "0.3", "--transitions-to", "0.5"]
    want = json.loads(cli("sliding-region", "--format", "json", *args).stdout)
    got = sdsweep.sliding_region(nx=80, nt=60, f=0.3, transitions_to=0.5)
    assert got.report == want
    assert got.mask.shape == (60, 80) and got.mask.dtype == bool


def test_devices_are_the_clis(cli):
    p = cli("devices", "--format", "json")
    want = json.loads(p.stdout) if p.stdout.strip() else []
    assert sdsweep.devices() == want


def test_bifurcations_are_the_clis_points_csv(cli, tmp_path, backend):
    cli(
        "bifurcations", "--vary", "f", "0.34:0.376:5", "--transient", 100, "--samples", 40,
        "--backend", backend, "--quiet", "--out", tmp_path / "p.csv",
    )
    b = sdsweep.bifurcations(
        "f", sdsweep.linspace(0.34, 0.376, 5), transient=100, samples=40, backend=backend
    )
    assert b.csv == (tmp_path / "p.csv").read_text()
    want = read_csv(tmp_path / "p.csv")
    assert len(b) == len(want) > 0
    assert_bits_equal(b.points["f"], [float(r["f"]) for r in want], "f")
    assert list(b.points["kind"]) == [r["kind"] for r in want]
    assert "period_doubling" in list(b.points["kind"])


@pytest.mark.parametrize("random", [False, True])
def test_atlas_is_the_clis_csv_metrics_and_points(cli, tmp_path, backend, random):
    starts = ["--starts", 6, "--x", "-0.5:0.5", "--y", "-0.3:0.3", "--seed", 3] if random else [
        "--vary", "x0", "-0.5:0.5:3", "--vary", "y0", "-0.3:0.3:3"]
    cli(
        "atlas", "--vary", "f", "0.36:0.38:3", *starts, "--transient", 60, "--samples", 24,
        "--backend", backend, "--quiet", "--out", tmp_path / "a.csv",
        "--metrics", tmp_path / "m.csv", "--points", tmp_path / "p.npy",
    )
    kw = dict(starts=6, x=(-0.5, 0.5), y=(-0.3, 0.3), seed=3) if random else dict(
        x=sdsweep.linspace(-0.5, 0.5, 3), y=sdsweep.linspace(-0.3, 0.3, 3))
    a = sdsweep.atlas(
        "f", sdsweep.linspace(0.36, 0.38, 3), transient=60, samples=24, backend=backend, **kw
    )
    assert a.csv == (tmp_path / "a.csv").read_text()
    assert a.metrics_csv == (tmp_path / "m.csv").read_text()
    assert_bits_equal(a.points, np.load(tmp_path / "p.npy"), "points")
    assert set(a.fractions()) >= {0}
