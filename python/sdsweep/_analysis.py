"""The calls on one oscillator: the engines there are, the equilibria
and energies of the unforced system, one orbit, the stick region."""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from . import _sdsweep
from ._common import _STEPS_PER_PERIOD, Params, _columns, _takes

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
    ``fell_back`` (why "auto" runs on the CPU, or None), ``notes`` (what
    the CLI says of the choice on stderr, a sentence each: ``adapter="all"``
    running f32 because one adapter lacks f64; usually empty).

    See also: :func:`devices`.
    """
    return dict(_sdsweep.engine_info(backend, precision, adapter))


@_takes(model=("alpha", "g1", "mu_s", "mu_k"))
def equilibria(*, o) -> Dict[str, np.ndarray]:
    """equilibria(*, params=None, alpha=0.4, g1=2.0, mu_s=0.1, mu_k=0.05) -> dict of arrays (n,)

    The equilibria of eq. 8 (``sdsweep equilibria``): ``x`` (root of the
    quartic eq. 9), ``x_closed_form`` (eq. 10's nearest root, NaN if none),
    ``kind`` ("saddle"/"centre", object array), ``eigenvalue_1_re``,
    ``eigenvalue_1_im``, ``eigenvalue_2_re``, ``eigenvalue_2_im``; one entry
    per equilibrium, in the CLI's row order.

    See also: :func:`energies`.
    """
    # Only the static parameters count (the rest at their defaults, as the CLI).
    p = o.params[:4] + Params().astuple()[4:]
    return _columns(json.loads(_sdsweep.equilibria(p)))


@_takes(model=("alpha", "g1", "mu_s", "mu_k", "v0"))
def energies(*, o) -> Dict[str, Any]:
    """energies(*, params=None, alpha=0.4, g1=2.0, mu_s=0.1, mu_k=0.05, v0=0.2) -> dict

    The energies of the unforced, undamped system (c = f = 0;
    ``sdsweep energies``): h0, E_b, E'_b, E_s, E'_s, x_r1, x_r2, x_l1,
    x_l2, v0*, v0** under the CLI's JSON keys (None where one does not
    exist).

    See also: :func:`equilibria`, :func:`orbit`.
    """
    p = o.params[:5] + (0.0, 0.0, Params().w)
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


@_takes("start")
def orbit(
    *,
    periods: int = 20,
    transient: int = 0,
    steps_per_period: int = _STEPS_PER_PERIOD,
    period: Optional[float] = None,
    o,
) -> Orbit:
    """orbit(*, periods=20, transient=0, x0=0.12, y0=0.01, steps_per_period=500, period=None, **model) -> Orbit

    One trajectory from (x0, y0) on the f64 reference, every step and mode
    switch of the ``periods`` after ``transient`` (``sdsweep orbit --out``:
    its t, x, y, mode columns). ``period`` is the sampling period T when
    w = 0.

    See also: :func:`bifurcation` (Poincaré samples of many lanes).
    """
    t, x, y, mode, status = _sdsweep.orbit(
        o.params, float(o.x0), float(o.y0), int(periods), int(transient), int(steps_per_period), period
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


@_takes()
def sliding_region(
    *,
    nx: int = 1200,
    nt: int = 720,
    x_range: Tuple[float, float] = (-3.0, 3.0),
    transitions_to: Optional[float] = None,
    o,
) -> SlidingRegion:
    """sliding_region(*, nx=1200, nt=720, x_range=(-3, 3), transitions_to=None, **model) -> SlidingRegion

    The stick region of the forced system over one period
    (``sdsweep sliding-region --format json``), with the f where its shape
    changes up to ``transitions_to`` when given.

    See also: :func:`orbit`.
    """
    p = o.params
    lo, hi = (float(v) for v in x_range)
    text, mask = _sdsweep.sliding_region(p, int(nx), int(nt), (lo, hi), transitions_to)
    ww = p[7]
    period = 2 * np.pi / ww if ww else np.nan
    dx = (hi - lo) / (max(int(nx), 2) - 1)
    x = lo + dx * np.arange(int(nx))
    t = period * np.arange(int(nt)) / int(nt)
    return SlidingRegion(json.loads(text), mask.reshape(int(nt), int(nx)), x, t)
