"""What every call shares: the model's parameters (:class:`Params`), the
codes of the coded columns, the option groups the calls take (declared
once here, with their defaults, and added to each call's signature by
:func:`_takes`), and the conversions between the bindings' values and
numpy."""

from __future__ import annotations

import csv
import dataclasses
import functools
import inspect
import io
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _sdsweep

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


def _param_name(vary: str) -> str:
    key = vary.replace("-", "").replace("_", "").lower()
    for n in _FIELDS:
        if n.replace("_", "") == key:
            return n
    return vary


#: The option groups, each a list of (keyword, annotation, default): the
#: CLI's flags of the same names, with the CLI's defaults.
_GROUPS: Dict[str, List[Tuple[str, Any, Any]]] = {
    "start": [("x0", float, 0.12), ("y0", float, 0.01)],
    "schedule": [
        ("transient", int, _TRANSIENT),
        ("samples", int, _SAMPLES),
        ("steps_per_period", int, _STEPS_PER_PERIOD),
        ("period", Optional[float], None),
        ("p_max", Optional[int], None),
    ],
    "engine": [("backend", str, "auto"), ("precision", str, "auto"), ("adapter", Optional[str], None)],
    "chunks": [("chunk_lanes", Optional[int], None), ("max_memory", Optional[int], None), ("progress", Progress, None)],
}


class _Options:
    """The shared options of one call, by keyword (``o.transient``), and
    ``o.params``: the parameter tuple the bindings take (``params=`` with
    the model keywords given)."""

    def __init__(self, values: Dict[str, Any], model: Sequence[str]):
        for group in _GROUPS.values():
            self.__dict__.update({name: default for name, _, default in group})
        self.__dict__.update(values)
        self.params = _params(values.get("params"), {m: values.get(m) for m in model})

    def binding(self) -> Dict[str, Any]:
        """The options as the bindings take them (their ``Shared``): params,
        start (x0, y0), schedule (transient, samples, steps_per_period,
        period, p_max), engine (backend, precision, adapter), chunks
        (chunk_lanes, max_memory)."""
        return {
            "params": self.params,
            "start": (float(self.x0), float(self.y0)),
            "schedule": (int(self.transient), int(self.samples), int(self.steps_per_period), self.period, self.p_max),
            "engine": (str(self.backend), str(self.precision), self.adapter),
            "chunks": (self.chunk_lanes, self.max_memory),
        }


def _takes(*groups: str, model: Sequence[str] = tuple(_FIELDS)):
    """Adds the keyword-only options of ``groups``, ``params=`` and the
    model keywords ``model`` (each None: the default) to the decorated
    call's signature; the call receives them as ``o`` (an
    :class:`_Options`). Unknown keywords raise TypeError as for any call."""

    def wrap(fn):
        sig = inspect.signature(fn)
        own = [p for name, p in sig.parameters.items() if name != "o"]
        kw = inspect.Parameter.KEYWORD_ONLY
        extra = [inspect.Parameter(n, kw, default=d, annotation=a) for g in groups for n, a, d in _GROUPS[g]]
        extra.append(inspect.Parameter("params", kw, default=None, annotation=Optional[Params]))
        extra += [inspect.Parameter(m, kw, default=None, annotation=Optional[float]) for m in model]
        full = sig.replace(parameters=own + extra)
        shared = {p.name for p in extra}

        @functools.wraps(fn)
        def call(*args, **kwargs):
            bound = full.bind(*args, **kwargs)
            bound.apply_defaults()
            values = {k: bound.arguments.pop(k) for k in list(bound.arguments) if k in shared}
            return fn(*bound.args, **bound.kwargs, o=_Options(values, model))

        call.__signature__ = full
        return call

    return wrap
