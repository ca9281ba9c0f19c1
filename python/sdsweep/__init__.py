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

from . import _sdsweep
from ._analysis import Orbit, SlidingRegion, devices, energies, engine, equilibria, orbit, sliding_region
from ._common import DIRECTIONS, MODES, STATUSES, Params, linspace
from ._located import AtlasResult, BifurcationPoints, atlas, bifurcations
from ._sweeps import BasinResult, BifurcationResult, RegimeResult, basin, bifurcation, regime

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
    "DIRECTIONS",
    "STATUSES",
]

__version__ = _sdsweep.VERSION
