"""The sweeps: a one-parameter sweep (a bifurcation diagram), a
two-parameter regime map and a basin map, each many lanes at once."""

from __future__ import annotations

import json
from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _sdsweep
from ._common import ArrayLike, _array, _call, _param_name, _table, _takes

class BifurcationResult:
    """A one-parameter sweep (:func:`bifurcation`).

    Attributes
    ----------
    param : str
        The swept parameter (its CSV name: ``f``, ``mu_k``).
    values : ndarray (lanes,)
        Its values, lane order (sorted for a continuation).
    sample_rows : ndarray (rows, columns) or None
        The samples as ``sdsweep bifurcation --out samples.npy`` writes
        them: columns ``sample_columns`` (``<param>, lane, k, x, y, mode``
        and ``direction`` for a continuation), rows only for lanes that
        ended ok.
    summary_rows : ndarray (lanes, columns) or None
        As ``--summary summary.npy`` writes it: columns ``summary_columns``.
    summary : dict of ndarray (lanes,)
        The summary's columns by name (``period``, ``stick_fraction``,
        ``above_fraction``, ``stick_episodes``, ``status``, and
        ``lyapunov``, ``mult1_re`` ... ``sequence`` when asked; NaN where a
        lane has no value).
    samples : ndarray (lanes, samples, 3)
        x, y and mode (0 slip+, 1 slip-, 2 stick) of each lane's Poincaré
        samples, NaN for lanes that left the model's domain; for
        ``continuation="both"`` (2, lanes, samples, 3), up then down.
    engine : dict
        What ran the lanes (:func:`engine`).
    not_ok : int
        Lanes that lost contact or diverged.
    """

    def __init__(self, param: str, values: np.ndarray, samples: int, out: Dict[str, Any]):
        self.param = param
        self.values = values
        self.sampled_periods = samples
        self.sample_rows = out.get("samples")
        self.sample_columns = out.get("sample_columns")
        self.summary_rows = out.get("summary")
        self.summary_columns = out.get("summary_columns")
        self.summary = _table(self.summary_rows, self.summary_columns)
        self.engine = out["engine"]
        self.not_ok = out["not_ok"]
        self._grid = out.get("density")
        self._stuck = out.get("density_stuck")
        self.density_param_range = out.get("density_param_range")
        self.density_x_range = out.get("density_x_range")
        self._samples = None

    def __repr__(self) -> str:
        return (
            f"<BifurcationResult {self.param}: {len(self.values)} lanes x {self.sampled_periods} samples"
            f" on {self.engine['adapter']} ({self.engine['precision']})>"
        )

    @property
    def samples(self) -> np.ndarray:
        if self._samples is None:
            self._samples = self._sample_cube()
        return self._samples

    def _sample_cube(self) -> np.ndarray:
        if self.sample_rows is None:
            raise ValueError("this sweep kept no samples; allowed: bifurcation(..., keep_samples=True)")
        rows, cols = self.sample_rows, self.sample_columns
        lanes, s = len(self.values), self.sampled_periods
        lane = rows[:, cols.index("lane")].astype(np.int64)
        k = rows[:, cols.index("k")].astype(np.int64)
        xyz = rows[:, [cols.index("x"), cols.index("y"), cols.index("mode")]]
        if "direction" in cols:
            d = rows[:, cols.index("direction")].astype(np.int64)
            dirs = np.unique(d)
            cube = np.full((len(dirs), lanes, s, 3), np.nan)
            for n, di in enumerate(dirs):
                sel = d == di
                cube[n, lane[sel], k[sel] - k[sel].min() if sel.any() else 0] = xyz[sel]
            return cube[0] if len(dirs) == 1 else cube
        cube = np.full((lanes, s, 3), np.nan)
        if len(rows):
            cube[lane, k - k.min()] = xyz
        return cube

    def density(
        self,
        shape: Optional[Tuple[int, int]] = None,
        x_range: Optional[Tuple[float, float]] = None,
        stuck: bool = False,
    ) -> np.ndarray:
        """density(shape=None, x_range=None, stuck=False) -> ndarray (H, W) uint32

        Sample counts per (x, parameter) bin: row j is the j-th x bin from
        x_range[0] up, column i the i-th parameter bin (the CLI's
        ``--density WxH --density-out grid.npy``, as integers). Without
        arguments, the grid the sweep counted (``density=(W, H)``);
        otherwise binned here from the kept samples with the library's rule
        (f = (v - lo) / (hi - lo), bin = min(floor(f n), n - 1), both ends
        inclusive). ``stuck=True``: only the samples taken while stuck.
        """
        if shape is None and x_range is None and self._grid is not None:
            return self._stuck if stuck else self._grid
        if self.sample_rows is None:
            raise ValueError(
                "this sweep kept no samples to bin; allowed: density() of a sweep run with density=(W, H), "
                "or keep_samples=True"
            )
        w, h = shape if shape is not None else (self._grid.shape[1], self._grid.shape[0]) if self._grid is not None else (1200, 800)
        lo_x, hi_x = x_range if x_range is not None else (self.density_x_range or (-5.0, 5.0))
        cols = self.sample_columns
        p = self.sample_rows[:, cols.index(self.param)]
        x = self.sample_rows[:, cols.index("x")]
        mode = self.sample_rows[:, cols.index("mode")]
        plo, phi = float(np.min(self.values)), float(np.max(self.values))

        def bins(v, lo, hi, n):
            span = hi - lo if hi > lo else 1.0
            f = (v - lo) / span
            ok = (f >= 0.0) & (f <= 1.0)
            b = np.minimum(np.floor(f * n), n - 1)
            return ok, np.where(ok, b, 0).astype(np.int64)

        okp, i = bins(p, plo, phi, w)
        okx, j = bins(x, lo_x, hi_x, h)
        keep = okp & okx
        if stuck:
            keep &= mode == 2
        grid = np.zeros((h, w), dtype=np.uint32)
        np.add.at(grid, (j[keep], i[keep]), 1)
        return grid

    def periods(self) -> np.ndarray:
        """(lanes,) the period of each lane (0: none found, NaN: left the
        model's domain); the summary's ``period`` column."""
        if "period" not in self.summary:
            raise ValueError("this sweep kept no summary; allowed: bifurcation(..., summary=True)")
        return self.summary["period"]


@_takes("start", "schedule", "engine", "chunks")
def bifurcation(
    vary: str = "f",
    values: ArrayLike = None,
    *,
    multipliers: bool = False,
    lyapunov: bool = False,
    continuation: Optional[str] = None,
    runs: Optional[int] = None,
    keep_samples: bool = True,
    summary: bool = True,
    density: Optional[Tuple[int, int]] = None,
    x_range: Tuple[float, float] = (-5.0, 5.0),
    o,
) -> BifurcationResult:
    """bifurcation(vary="f", values, *, transient=200, samples=100, backend="auto", precision="auto",
    adapter=None, multipliers=False, lyapunov=False, continuation=None, runs=None, keep_samples=True,
    summary=True, density=None, x_range=(-5, 5), x0=0.12, y0=0.01, steps_per_period=500, period=None,
    p_max=None, chunk_lanes=None, max_memory=None, progress=None, params=None, **model) -> BifurcationResult

    A one-parameter sweep, one lane per value of ``vary`` (``sdsweep
    bifurcation --vary P --values ...``): each lane runs ``transient``
    periods, then takes ``samples`` Poincaré samples.

    - ``values``: (lanes,) floats (``linspace`` for the CLI's A:B:N).
    - ``keep_samples``/``summary``: keep the sample / summary rows
      (``--out`` / ``--summary``). ``density=(W, H)``: count the samples on a
      W x H grid over the values and ``x_range`` (``--density WxH``); with
      ``keep_samples=False, summary=False`` no sample is held (on a GPU none
      is read back): a million-lane scan in bounded memory.
    - ``multipliers``: Floquet multipliers of each periodic lane's orbit
      (summary columns ``mult1_re`` ... ``sequence``); ``lyapunov``: the
      largest Lyapunov exponent (``lyapunov`` column).
    - ``continuation``: "up", "down" or "both": each value started from the
      previous value's final state, in ``runs`` walks (default one per 50
      values); values are sorted.
    - ``p_max``: largest period searched (default 64, at most samples / 2);
      ``chunk_lanes``/``max_memory`` (MiB): the chunking (``--chunk-lanes``,
      ``--max-memory``).
    - ``progress``: a callable(done, total) called with lanes as chunks
      finish, or True for a tqdm bar.

    Model keywords (``alpha`` ... ``w``) override ``params`` (default
    :class:`Params` ()).

    See also: :func:`regime`, :func:`basin`, :func:`linspace`,
    :meth:`BifurcationResult.density`.
    """
    if values is None:
        raise ValueError("bifurcation needs values; allowed: an array of the swept parameter's values")
    v = _array(values)
    dens = None if density is None else (int(density[0]), int(density[1]))
    out = _call(
        _sdsweep.bifurcation,
        o.progress,
        f"bifurcation {vary}",
        (vary, v),
        o.binding(),
        bool(multipliers),
        bool(lyapunov),
        continuation,
        runs,
        bool(keep_samples),
        bool(summary),
        dens,
        (float(x_range[0]), float(x_range[1])),
    )
    values_sorted = np.sort(v) if continuation is not None else v
    name = _param_name(vary)
    return BifurcationResult(name, values_sorted, int(o.samples), out)


class RegimeResult:
    """A two-parameter map (:func:`regime`).

    ``summary_rows`` (lanes, columns) as ``sdsweep regime --out`` writes it
    (columns ``summary_columns``: ``<p1>, <p2>, lane, period, ...``; lane =
    i1 + n1 i2), ``summary`` its columns by name, ``grid(name)`` one column
    as an (n2, n1) map (rows: the second parameter), ``values1``,
    ``values2`` the axes.
    """

    def __init__(self, p1: str, v1: np.ndarray, p2: str, v2: np.ndarray, out: Dict[str, Any]):
        self.param1, self.values1, self.param2, self.values2 = p1, v1, p2, v2
        self.summary_rows = out["summary"]
        self.summary_columns = out["summary_columns"]
        self.summary = _table(self.summary_rows, self.summary_columns)
        self.engine = out["engine"]
        self.not_ok = out["not_ok"]

    def grid(self, name: str = "period") -> np.ndarray:
        """grid(name="period") -> ndarray (n2, n1): one summary column as a map."""
        return self.summary[name].reshape(len(self.values2), len(self.values1))

    @property
    def period(self) -> np.ndarray:
        """(n2, n1) periods (0: none, NaN: left the domain)."""
        return self.grid("period")

    @property
    def stick_fraction(self) -> np.ndarray:
        """(n2, n1) stick fractions."""
        return self.grid("stick_fraction")


@_takes("start", "schedule", "engine", "chunks")
def regime(
    vary1: str,
    values1: ArrayLike,
    vary2: str,
    values2: ArrayLike,
    *,
    multipliers: bool = False,
    lyapunov: bool = False,
    o,
) -> RegimeResult:
    """regime(vary1, values1, vary2, values2, *, transient=200, samples=100, backend="auto",
    precision="auto", adapter=None, multipliers=False, lyapunov=False, ..., **model) -> RegimeResult

    A two-parameter map of period, stick fraction (and Lyapunov exponent,
    multipliers) per cell (``sdsweep regime --vary P1 ... --vary P2 ...
    --out regime.csv``); one lane per (value1, value2), value1 fastest.

    See also: :func:`bifurcation`, :meth:`RegimeResult.grid`.
    """
    v1, v2 = _array(values1), _array(values2)
    out = _call(
        _sdsweep.regime,
        o.progress,
        f"regime {vary1} x {vary2}",
        (vary1, v1),
        (vary2, v2),
        o.binding(),
        bool(multipliers),
        bool(lyapunov),
    )
    return RegimeResult(_param_name(vary1), v1, _param_name(vary2), v2, out)


class BasinResult:
    """A basin map (:func:`basin`).

    Attributes
    ----------
    x, y : ndarray (nx,), (ny,)
        The start grid: x0 (columns) and x'0 (rows).
    labels : ndarray (ny, nx) int32
        The attractor each start reaches (-1: lost contact or diverged; -2:
        still closing in on an orbit when the window ended).
    period, stick_fraction, status : ndarray (ny, nx)
        Each cell's summary (``sdsweep basin --out basin.csv``'s columns;
        NaN where a cell left the domain; status codes as :data:`STATUSES`).
    attractors : list of dict
        The label table (``--labels labels.csv`` / ``--format json``): label,
        name, kind, period, stick_fraction, above_fraction, well, stick_in,
        stick_out, cells, fraction, points.
    metrics : dict
        The ``--metrics`` row: basin entropy, boundary basin entropy, the
        uncertainty exponent and its error (NaN where it does not apply).
    fractions : dict
        label -> share of the cells.
    """

    def __init__(self, out: Dict[str, Any]):
        self.x = out["x"]
        self.y = out["y"]
        self.labels = out["labels"]
        self.period = out["period"]
        self.stick_fraction = out["stick_fraction"]
        self.status = out["status"]
        self.attractors = json.loads(out["table"])
        self.metrics = dict(zip(out["metric_names"], out["metric_values"].tolist()))
        self.fractions = {a["label"]: a["fraction"] for a in self.attractors}
        self.engine = out["engine"]

    def __repr__(self) -> str:
        ny, nx = self.labels.shape
        return f"<BasinResult {nx} x {ny}: {len(self.attractors)} labels on {self.engine['adapter']}>"


@_takes("schedule", "engine", "chunks")
def basin(
    x: ArrayLike,
    y: ArrayLike,
    *,
    match_tol: float = _sdsweep.DEFAULT_MATCH_TOLERANCE,
    o,
) -> BasinResult:
    """basin(x, y, *, transient=200, samples=100, match_tol=DEFAULT, backend="auto", precision="auto",
    adapter=None, ..., **model) -> BasinResult

    Basins of attraction (``sdsweep basin --vary x0 ... --vary y0 ...``):
    one lane per start (x0 in ``x``, x'0 in ``y``; x fastest), each
    labelled by the attractor it reaches.

    See also: :func:`bifurcation`, :class:`BasinResult`.
    """
    xs, ys = _array(x), _array(y)
    out = _call(
        _sdsweep.basin,
        o.progress,
        "basin",
        xs,
        ys,
        o.binding(),
        float(match_tol),
    )
    return BasinResult(out)
