"""sdsweep from Python: sweeps of the self-excited SD oscillator with
Coulomb friction (stick-slip), numpy arrays in and out, on the same engines
as the ``sdsweep`` command line (GPU lanes through wgpu, a software adapter
such as lavapipe, or the native CPU path with the f64 reference).

Every call mirrors a subcommand and returns arrays, not files; the numbers
are the CLI's for the same arguments (its ``.npy`` outputs value for value,
its CSV's round-trip floats):

>>> import numpy as np, sdsweep
>>> r = sdsweep.bifurcation("f", sdsweep.linspace(0, 1.4, 1400))
>>> r.samples.shape              # lanes x samples x (x, y, mode)
(1400, 100, 3)
>>> r.summary["period"][:3]

Model parameters are keyword arguments (``alpha``, ``g1``, ``mu_s``,
``mu_k``, ``v0``, ``c``, ``f``, ``w``) defaulting to the paper's Fig. 12
case (:meth:`Params.fig12`, f = 0), or a :class:`Params` as ``params=``.
Engines: ``backend`` ("auto", "gpu", "cpu"), ``precision`` ("auto",
"f32", "f64"), ``adapter`` (a name filter, or "all"), chosen as the CLI
chooses them (:func:`engine`, :func:`devices`). Sweeps release the GIL,
take a ``progress`` callback (or ``progress=True`` for a tqdm bar), and stop
at the next chunk on Ctrl-C (``KeyboardInterrupt``). Bad input raises
``ValueError`` with the CLI's one-line message, a failure while running
``RuntimeError``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _sdsweep

__all__ = [
    "Params",
    "linspace",
    "devices",
    "engine",
    "equilibria",
    "energies",
    "orbit",
    "sliding_region",
    "bifurcation",
    "regime",
    "basin",
    "bifurcations",
    "atlas",
    "BifurcationResult",
    "BifurcationPoints",
    "AtlasResult",
    "RegimeResult",
    "BasinResult",
    "Orbit",
    "SlidingRegion",
    "MODES",
    "STATUSES",
]

__version__ = _sdsweep.VERSION

#: Mode codes of the ``mode`` columns: 0 slip+, 1 slip-, 2 stick.
MODES = ("slip+", "slip-", "stick")
#: Status codes of the ``status`` columns: 0 ok, 1 lost_contact, 2 diverged.
STATUSES = ("ok", "lost_contact", "diverged")
#: Direction codes of a continuation's ``direction`` column.
DIRECTIONS = ("up", "down")

_STEPS_PER_PERIOD, _TRANSIENT, _SAMPLES = _sdsweep.default_schedule()

ArrayLike = Union[np.ndarray, Sequence[float]]
Progress = Union[None, bool, Callable[[int, int], Any]]


@dataclasses.dataclass(frozen=True)
class Params:
    """Params(alpha=0.4, g1=2.0, mu_s=0.1, mu_k=0.05, v0=0.2, c=0.048, f=0.0, w=1.08)

    The parameters of eq. 34. The defaults are the library's
    ``Params::default()``: the paper's Fig. 12 case with the forcing off.

    See also: :meth:`Params.fig12`, :meth:`Params.replace`.
    """

    alpha: float = 0.4
    g1: float = 2.0
    mu_s: float = 0.1
    mu_k: float = 0.05
    v0: float = 0.2
    c: float = 0.048
    f: float = 0.0
    w: float = 1.08

    @classmethod
    def fig12(cls, f: float) -> "Params":
        """Params.fig12(f) -> Params: the paper's Fig. 12 case at forcing
        amplitude ``f`` (the library's ``Params::fig12``)."""
        return cls(*_sdsweep.fig12_params(float(f)))

    def replace(self, **changes: float) -> "Params":
        """A copy with ``changes`` (``p.replace(f=0.35)``)."""
        return dataclasses.replace(self, **changes)

    def astuple(self) -> Tuple[float, ...]:
        """(alpha, g1, mu_s, mu_k, v0, c, f, w) as floats."""
        return tuple(float(v) for v in dataclasses.astuple(self))


_FIELDS = [f.name for f in dataclasses.fields(Params)]


def _params(params: Optional[Params], model: Dict[str, Optional[float]]) -> Tuple[float, ...]:
    """The tuple the bindings take: ``params`` (default ``Params()``) with
    the model keywords that were given."""
    base = params if params is not None else Params()
    if not isinstance(base, Params):
        raise TypeError(f"params must be an sdsweep.Params, not {type(base).__name__}")
    given = {k: float(v) for k, v in model.items() if v is not None}
    return base.replace(**given).astuple()


def _array(values: ArrayLike) -> np.ndarray:
    a = np.ascontiguousarray(values, dtype=np.float64)
    if a.ndim != 1:
        a = a.reshape(-1)
    return a


def linspace(a: float, b: float, n: int) -> np.ndarray:
    """linspace(a, b, n) -> ndarray (n,)

    ``n`` evenly spaced values from ``a`` to ``b`` inclusive, exactly as the
    CLI's ``A:B:N`` makes them (value i is a + (b - a) i / (n - 1), the last
    exactly b). ``np.linspace`` can differ in the last bit; give this to
    match ``--vary f A:B:N`` bit for bit.
    """
    return _sdsweep.linspace(float(a), float(b), int(n))


def devices() -> List[Dict[str, Any]]:
    """devices() -> list of dict

    The GPU adapters, best first, as ``sdsweep devices`` lists them: each
    a dict with ``name``, ``backend``, ``device_type``, ``f64``. Empty
    without an adapter (sweeps then run on the native CPU path).

    See also: :func:`engine`.
    """
    return json.loads(_sdsweep.devices())


def engine(backend: str = "auto", precision: str = "auto", adapter: Optional[str] = None) -> Dict[str, Any]:
    """engine(backend="auto", precision="auto", adapter=None) -> dict

    The engine a sweep with these choices runs on (made once per process
    and reused): ``backend`` ("gpu"/"cpu"), ``adapter`` (what runs the
    lanes), ``precision``, ``precision_reason`` (the rule that chose it),
    ``fell_back`` (why "auto" runs on the CPU, or None).

    See also: :func:`devices`.
    """
    return dict(_sdsweep.engine_info(backend, precision, adapter))


def _columns(rows: List[Dict[str, Any]]) -> Dict[str, np.ndarray]:
    """Rows of dicts as a dict of columns (floats as float64, None NaN)."""
    if not rows:
        return {}
    out = {}
    for key in rows[0]:
        col = [r[key] for r in rows]
        if all(isinstance(v, (int, float)) or v is None for v in col) and not all(
            isinstance(v, bool) for v in col
        ):
            out[key] = np.array([np.nan if v is None else v for v in col], dtype=np.float64)
        else:
            out[key] = np.array(col, dtype=object)
    return out


def equilibria(
    *,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
) -> Dict[str, np.ndarray]:
    """equilibria(*, params=None, alpha=0.4, g1=2.0, mu_s=0.1, mu_k=0.05) -> dict of arrays (n,)

    The equilibria of eq. 8 (``sdsweep equilibria``): ``x`` (root of the
    quartic eq. 9), ``x_closed_form`` (eq. 10's nearest root, NaN if none),
    ``kind`` ("saddle"/"centre", object array), ``eigenvalue_1_re``,
    ``eigenvalue_1_im``, ``eigenvalue_2_re``, ``eigenvalue_2_im``; one entry
    per equilibrium, in the CLI's row order.

    See also: :func:`energies`.
    """
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k))
    base = Params()
    # Only the static parameters count (the rest at their defaults, as the CLI).
    p = p[:4] + base.astuple()[4:]
    return _columns(json.loads(_sdsweep.equilibria(p)))


def energies(
    *,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
) -> Dict[str, Any]:
    """energies(*, params=None, alpha=0.4, g1=2.0, mu_s=0.1, mu_k=0.05, v0=0.2) -> dict

    The energies of the unforced, undamped system (c = f = 0;
    ``sdsweep energies``): h0, E_b, E'_b, E_s, E'_s, x_r1, x_r2, x_l1,
    x_l2, v0*, v0** under the CLI's JSON keys (None where one does not
    exist).

    See also: :func:`equilibria`, :func:`orbit`.
    """
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0))
    base = Params()
    p = p[:5] + (0.0, 0.0, base.w)
    return json.loads(_sdsweep.energies(p))


@dataclasses.dataclass
class Orbit:
    """One dense trajectory (:func:`orbit`): ``t``, ``x``, ``y`` (n,)
    float64 and ``mode`` (n,) uint8 (0 slip+, 1 slip-, 2 stick), every step
    and every mode switch; ``status`` how it ended ("ok", "lost_contact",
    "diverged")."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    mode: np.ndarray
    status: str

    @property
    def stuck(self) -> np.ndarray:
        """(n,) bool: the points where the mass sticks to the belt."""
        return self.mode == 2


def orbit(
    *,
    periods: int = 20,
    transient: int = 0,
    x0: float = 0.12,
    y0: float = 0.01,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> Orbit:
    """orbit(*, periods=20, transient=0, x0=0.12, y0=0.01, steps_per_period=500, period=None, **model) -> Orbit

    One trajectory from (x0, y0) on the f64 reference, every step and mode
    switch of the ``periods`` after ``transient`` (``sdsweep orbit --out``:
    its t, x, y, mode columns). ``period`` is the sampling period T when
    w = 0.

    See also: :func:`bifurcation` (Poincaré samples of many lanes).
    """
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    t, x, y, mode, status = _sdsweep.orbit(
        p, float(x0), float(y0), int(periods), int(transient), int(steps_per_period), period
    )
    return Orbit(t, x, y, mode, status)


@dataclasses.dataclass
class SlidingRegion:
    """The stick region over one forcing period (:func:`sliding_region`):
    ``report`` (the CLI's JSON: parts, crossing ovals, x extent, and
    ``transitions`` when asked), ``mask`` (nt, nx) bool (t slowest),
    ``x`` (nx,) and ``t`` (nt,) the grid."""

    report: Dict[str, Any]
    mask: np.ndarray
    x: np.ndarray
    t: np.ndarray


def sliding_region(
    *,
    nx: int = 1200,
    nt: int = 720,
    x_range: Tuple[float, float] = (-3.0, 3.0),
    transitions_to: Optional[float] = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> SlidingRegion:
    """sliding_region(*, nx=1200, nt=720, x_range=(-3, 3), transitions_to=None, **model) -> SlidingRegion

    The stick region of the forced system over one period
    (``sdsweep sliding-region --format json``), with the f where its shape
    changes up to ``transitions_to`` when given.

    See also: :func:`orbit`.
    """
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    lo, hi = (float(v) for v in x_range)
    text, mask = _sdsweep.sliding_region(p, int(nx), int(nt), (lo, hi), transitions_to)
    ww = p[7]
    period = 2 * np.pi / ww if ww else np.nan
    dx = (hi - lo) / (max(int(nx), 2) - 1)
    x = lo + dx * np.arange(int(nx))
    t = period * np.arange(int(nt)) / int(nt)
    return SlidingRegion(json.loads(text), mask.reshape(int(nt), int(nx)), x, t)


def _progress(progress: Progress, desc: str):
    """The callback the bindings call with (done, total) lanes, and what to
    close at the end: ``progress`` itself, or a tqdm bar for True."""
    if progress is None or progress is False:
        return None, None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - depends on the environment
            import warnings

            warnings.warn("progress=True draws a tqdm bar, and tqdm is not installed: no bar", stacklevel=4)
            return None, None
        bar = tqdm(total=0, desc=desc, unit="lane")

        def update(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
                bar.refresh()
            bar.update(done - bar.n)

        return update, bar
    if not callable(progress):
        raise ValueError("progress: allowed: None, True (a tqdm bar) or a callable(done, total)")
    return progress, None


def _call(fn, progress: Progress, desc: str, *args):
    cb, bar = _progress(progress, desc)
    try:
        return fn(*args, cb)
    finally:
        if bar is not None:
            bar.close()


def _table(matrix: Optional[np.ndarray], names: Optional[List[str]]) -> Dict[str, np.ndarray]:
    """A (rows, columns) matrix as a dict of column views."""
    if matrix is None:
        return {}
    return {name: matrix[:, i] for i, name in enumerate(names)}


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


def bifurcation(
    vary: str = "f",
    values: ArrayLike = None,
    *,
    transient: int = _TRANSIENT,
    samples: int = _SAMPLES,
    backend: str = "auto",
    precision: str = "auto",
    adapter: Optional[str] = None,
    multipliers: bool = False,
    lyapunov: bool = False,
    continuation: Optional[str] = None,
    runs: Optional[int] = None,
    keep_samples: bool = True,
    summary: bool = True,
    density: Optional[Tuple[int, int]] = None,
    x_range: Tuple[float, float] = (-5.0, 5.0),
    x0: float = 0.12,
    y0: float = 0.01,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    p_max: Optional[int] = None,
    chunk_lanes: Optional[int] = None,
    max_memory: Optional[int] = None,
    progress: Progress = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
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
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    dens = None if density is None else (int(density[0]), int(density[1]))
    out = _call(
        _sdsweep.bifurcation,
        progress,
        f"bifurcation {vary}",
        vary,
        v,
        p,
        float(x0),
        float(y0),
        int(transient),
        int(samples),
        int(steps_per_period),
        period,
        p_max,
        backend,
        precision,
        adapter,
        bool(multipliers),
        bool(lyapunov),
        continuation,
        runs,
        bool(keep_samples),
        bool(summary),
        dens,
        (float(x_range[0]), float(x_range[1])),
        chunk_lanes,
        max_memory,
    )
    values_sorted = np.sort(v) if continuation is not None else v
    name = _param_name(vary)
    return BifurcationResult(name, values_sorted, int(samples), out)


def _param_name(vary: str) -> str:
    key = vary.replace("-", "").replace("_", "").lower()
    for n in _FIELDS:
        if n.replace("_", "") == key:
            return n
    return vary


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


def regime(
    vary1: str,
    values1: ArrayLike,
    vary2: str,
    values2: ArrayLike,
    *,
    transient: int = _TRANSIENT,
    samples: int = _SAMPLES,
    backend: str = "auto",
    precision: str = "auto",
    adapter: Optional[str] = None,
    multipliers: bool = False,
    lyapunov: bool = False,
    x0: float = 0.12,
    y0: float = 0.01,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    p_max: Optional[int] = None,
    chunk_lanes: Optional[int] = None,
    max_memory: Optional[int] = None,
    progress: Progress = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> RegimeResult:
    """regime(vary1, values1, vary2, values2, *, transient=200, samples=100, backend="auto",
    precision="auto", adapter=None, multipliers=False, lyapunov=False, ..., **model) -> RegimeResult

    A two-parameter map of period, stick fraction (and Lyapunov exponent,
    multipliers) per cell (``sdsweep regime --vary P1 ... --vary P2 ...
    --out regime.csv``); one lane per (value1, value2), value1 fastest.

    See also: :func:`bifurcation`, :meth:`RegimeResult.grid`.
    """
    v1, v2 = _array(values1), _array(values2)
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    out = _call(
        _sdsweep.regime,
        progress,
        f"regime {vary1} x {vary2}",
        vary1,
        v1,
        vary2,
        v2,
        p,
        float(x0),
        float(y0),
        int(transient),
        int(samples),
        int(steps_per_period),
        period,
        p_max,
        backend,
        precision,
        adapter,
        bool(multipliers),
        bool(lyapunov),
        chunk_lanes,
        max_memory,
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


def basin(
    x: ArrayLike,
    y: ArrayLike,
    *,
    transient: int = _TRANSIENT,
    samples: int = _SAMPLES,
    match_tol: float = _sdsweep.DEFAULT_MATCH_TOLERANCE,
    backend: str = "auto",
    precision: str = "auto",
    adapter: Optional[str] = None,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    p_max: Optional[int] = None,
    chunk_lanes: Optional[int] = None,
    max_memory: Optional[int] = None,
    progress: Progress = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> BasinResult:
    """basin(x, y, *, transient=200, samples=100, match_tol=DEFAULT, backend="auto", precision="auto",
    adapter=None, ..., **model) -> BasinResult

    Basins of attraction (``sdsweep basin --vary x0 ... --vary y0 ...``):
    one lane per start (x0 in ``x``, x'0 in ``y``; x fastest), each
    labelled by the attractor it reaches.

    See also: :func:`bifurcation`, :class:`BasinResult`.
    """
    xs, ys = _array(x), _array(y)
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    out = _call(
        _sdsweep.basin,
        progress,
        "basin",
        xs,
        ys,
        p,
        int(transient),
        int(samples),
        int(steps_per_period),
        period,
        p_max,
        float(match_tol),
        backend,
        precision,
        adapter,
        chunk_lanes,
        max_memory,
    )
    return BasinResult(out)


def _csv_columns(text: str) -> Dict[str, np.ndarray]:
    """A CSV table (the library's own text) as a dict of columns: float64
    where every cell is a number or empty (NaN), else the cells as str."""
    reader = csv.reader(io.StringIO(text))
    header = next(reader)
    rows = list(reader)
    out = {}
    for i, name in enumerate(header):
        cells = [r[i] for r in rows]
        try:
            out[name] = np.array([float(c) if c != "" else np.nan for c in cells], dtype=np.float64)
        except ValueError:
            out[name] = np.array(cells, dtype=object)
    return out


class BifurcationPoints:
    """Bifurcation points along a sweep (:func:`bifurcations`).

    ``points`` : dict of arrays (n,), the CLI's ``--out points.csv`` columns
    (``<param>``, ``kind``, ``mechanism``, ``period_before``,
    ``period_after``, ``mult_before``, ``mult_after``, ``sequence_before``,
    ``sequence_after``, ``bracket``); ``csv`` the table's text itself;
    ``coarse`` (rows, 3): the coarse sweep's samples as (value, x, mode),
    for drawing the diagram behind the points; ``refined_in`` the float
    orbits were refined in.
    """

    def __init__(self, param: str, out: Dict[str, Any]):
        self.param = param
        self.csv = out["points_csv"]
        self.points = _csv_columns(self.csv)
        self.coarse = out["coarse"]
        self.refined_in = out["refined_in"]
        self.engine = out["engine"]

    def __len__(self) -> int:
        return len(self.points.get(self.param, ()))

    def __repr__(self) -> str:
        kinds = ", ".join(f"{k} at {v:.6g}" for k, v in zip(self.points.get("kind", []), self.points.get(self.param, [])))
        return f"<BifurcationPoints {self.param}: {kinds}>"


def bifurcations(
    vary: str,
    values: ArrayLike,
    *,
    transient: int = _TRANSIENT,
    samples: int = _SAMPLES,
    continuation: Optional[str] = None,
    runs: Optional[int] = None,
    rel_tol: float = 1e-7,
    backend: str = "auto",
    precision: str = "auto",
    adapter: Optional[str] = None,
    x0: float = 0.12,
    y0: float = 0.01,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    p_max: Optional[int] = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> BifurcationPoints:
    """bifurcations(vary, values, *, transient=200, samples=100, continuation=None, runs=None,
    rel_tol=1e-7, backend="auto", precision="auto", adapter=None, ..., **model) -> BifurcationPoints

    Bifurcation points along a one-parameter sweep (``sdsweep bifurcations
    --vary P ... --out points.csv``): a coarse sweep over ``values`` (sorted,
    at least two), then every change between neighbours bisected to
    ``rel_tol`` of the value and named (period_doubling, saddle_node,
    stick_onset, crossing_onset, chaos_onset, ...) with its mechanism.
    ``continuation`` ("up"/"down"): the coarse sweep as a walk.

    See also: :func:`bifurcation`, :func:`atlas`.
    """
    v = _array(values)
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    out = _sdsweep.bifurcations(
        vary, v, p, float(x0), float(y0), int(transient), int(samples), int(steps_per_period),
        period, p_max, backend, precision, adapter, continuation, runs, float(rel_tol),
    )
    return BifurcationPoints(_param_name(vary), out)


class AtlasResult:
    """The attractor atlas (:func:`atlas`).

    ``attractors`` : dict of arrays, the CLI's ``--out atlas.csv`` columns
    (one row per attractor per value, then each value's unsettled and lost
    shares: ``<param>``, ``attractor`` (its id, matched across values),
    ``label``, ``kind``, ``period``, ``fraction``, ``fraction_stderr``,
    ``lanes``, ``stick_fraction``, ``sequence``, ``mult_max``, ...,
    ``points``); ``metrics`` the ``--metrics`` columns per value;
    ``points`` (rows, 6) the ``--points points.npy`` rows (value,
    attractor, label, k, x, y); ``csv``/``metrics_csv`` the texts.
    """

    def __init__(self, param: str, out: Dict[str, Any]):
        self.param = param
        self.csv = out["atlas_csv"]
        self.metrics_csv = out["metrics_csv"]
        self.attractors = _csv_columns(self.csv)
        self.metrics = _csv_columns(self.metrics_csv)
        self.points = out["points"]
        self.engine = out["engine"]

    def fractions(self) -> Dict[int, Tuple[np.ndarray, np.ndarray]]:
        """attractor id -> (values, basin fractions) along the sweep (ids -2
        and -1: the unsettled and lost shares)."""
        a = self.attractors
        ids = np.array([int(float(i)) for i in a["attractor"]])
        return {i: (a[self.param][ids == i], a["fraction"][ids == i]) for i in np.unique(ids)}


def atlas(
    vary: str,
    values: ArrayLike,
    *,
    x: Union[ArrayLike, Tuple[float, float]] = None,
    y: Union[ArrayLike, Tuple[float, float]] = None,
    starts: Optional[int] = None,
    seed: int = 1,
    transient: int = _TRANSIENT,
    samples: int = _SAMPLES,
    match_tol: float = _sdsweep.DEFAULT_MATCH_TOLERANCE,
    match_distance: float = _sdsweep.DEFAULT_MATCH_DISTANCE,
    direction: str = "up",
    backend: str = "auto",
    precision: str = "auto",
    adapter: Optional[str] = None,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    p_max: Optional[int] = None,
    chunk_lanes: Optional[int] = None,
    max_memory: Optional[int] = None,
    progress: Progress = None,
    params: Optional[Params] = None,
    alpha: Optional[float] = None,
    g1: Optional[float] = None,
    mu_s: Optional[float] = None,
    mu_k: Optional[float] = None,
    v0: Optional[float] = None,
    c: Optional[float] = None,
    f: Optional[float] = None,
    w: Optional[float] = None,
) -> AtlasResult:
    """atlas(vary, values, *, x, y, starts=None, seed=1, transient=200, samples=100,
    match_tol=DEFAULT, match_distance=0.3, direction="up", backend="auto", ..., **model) -> AtlasResult

    Every attractor a set of starts reaches at each value of ``vary``
    (``sdsweep atlas``), ids matched across values, with basin fractions
    and their errors. Starts: a grid (``x``, ``y`` arrays: x0 and x'0), or
    ``starts=K`` points drawn in the box ``x=(A, B)`` by ``y=(A, B)`` from
    ``seed`` (``--starts K --x A:B --y A:B --seed S``).

    See also: :func:`basin`, :func:`bifurcations`.
    """
    v = _array(values)
    p = _params(params, dict(alpha=alpha, g1=g1, mu_s=mu_s, mu_k=mu_k, v0=v0, c=c, f=f, w=w))
    if starts is not None:
        random = (int(starts), tuple(map(float, x)), tuple(map(float, y)), int(seed))
        gx = gy = None
    else:
        random = None
        gx = None if x is None else _array(x)
        gy = None if y is None else _array(y)
    out = _call(
        _sdsweep.atlas, progress, f"atlas {vary}",
        vary, v, p, gx, gy, random, int(transient), int(samples), int(steps_per_period), period,
        p_max, float(match_tol), float(match_distance), direction, backend, precision, adapter,
        chunk_lanes, max_memory,
    )
    return AtlasResult(_param_name(vary), out)
