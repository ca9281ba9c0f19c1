"""What a sweep finds: bifurcation points located and named, and the
attractor atlas (every attractor per value, matched across values)."""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _sdsweep
from ._common import ArrayLike, _array, _call, _csv_columns, _param_name, _takes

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


@_takes("start", "schedule", "engine")
def bifurcations(
    vary: str,
    values: ArrayLike,
    *,
    continuation: Optional[str] = None,
    runs: Optional[int] = None,
    rel_tol: float = 1e-7,
    o,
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
    out = _sdsweep.bifurcations(
        (vary, v), o.binding(), continuation, runs, float(rel_tol),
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


@_takes("schedule", "engine", "chunks")
def atlas(
    vary: str,
    values: ArrayLike,
    *,
    x: Union[ArrayLike, Tuple[float, float]] = None,
    y: Union[ArrayLike, Tuple[float, float]] = None,
    starts: Optional[int] = None,
    seed: int = 1,
    match_tol: float = _sdsweep.DEFAULT_MATCH_TOLERANCE,
    match_distance: float = _sdsweep.DEFAULT_MATCH_DISTANCE,
    direction: str = "up",
    o,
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
    if starts is not None:
        random = (int(starts), tuple(map(float, x)), tuple(map(float, y)), int(seed))
        gx = gy = None
    else:
        random = None
        gx = None if x is None else _array(x)
        gy = None if y is None else _array(y)
    out = _call(
        _sdsweep.atlas, o.progress, f"atlas {vary}",
        (vary, v), o.binding(), gx, gy, random, float(match_tol), float(match_distance), direction,
    )
    return AtlasResult(_param_name(vary), out)
