"""The package's surface: docstrings on every function (signature first,
then shapes and defaults, and "See also"), and the examples short and
runnable (drawn only where matplotlib is installed; tests never need it)."""

import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest

import sdsweep

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CALLS = ["equilibria", "energies", "orbit", "sliding_region", "bifurcation", "regime", "basin",
         "bifurcations", "atlas", "devices", "engine", "linspace"]


@pytest.mark.parametrize("name", CALLS)
def test_every_call_has_a_docstring_opening_with_its_signature(name):
    doc = inspect.getdoc(getattr(sdsweep, name))
    assert doc and doc.startswith(f"{name}("), f"{name}: {doc!r:.80}"
    assert "->" in doc.splitlines()[0] or "->" in doc.split("\n\n")[0]
    if name not in ("linspace",):
        assert "See also" in doc, name


def test_result_classes_document_their_arrays():
    for cls in [sdsweep.BifurcationResult, sdsweep.BasinResult, sdsweep.RegimeResult,
                sdsweep.Orbit, sdsweep.SlidingRegion, sdsweep.BifurcationPoints, sdsweep.AtlasResult]:
        assert cls.__doc__ and len(cls.__doc__) > 80, cls


@pytest.mark.parametrize("example", ["fig12.py", "basin.py"])
def test_examples_are_under_30_lines_and_run(example, tmp_path):
    path = EXAMPLES / example
    lines = path.read_text().splitlines()
    assert len(lines) < 30, f"{example}: {len(lines)} lines"
    compile(path.read_text(), str(path), "exec")
    pytest.importorskip("matplotlib")
    args = ["60"] if example == "fig12.py" else ["0.3", "12"]
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(path), *args], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / example.replace(".py", ".png")).stat().st_size > 1000
