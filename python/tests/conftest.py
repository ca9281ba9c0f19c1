"""Shared fixtures: the CLI binary the bindings are checked against, and
whether a GPU adapter (the software one in CI) is there."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _find_cli():
    env = os.environ.get("SDSWEEP_BIN")
    if env:
        return Path(env)
    candidates = []
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "sdsweep")
    candidates.append(ROOT / "target" / "release" / "sdsweep")
    for c in candidates:
        if c.is_file():
            return c
    found = shutil.which("sdsweep")
    return Path(found) if found else None


CLI = _find_cli()


@pytest.fixture(scope="session")
def cli():
    """cli(*args, cwd) -> CompletedProcess of the sdsweep binary (text)."""
    if CLI is None or not CLI.is_file():
        pytest.fail(
            "the sdsweep binary is needed to compare against: build it with "
            "`cargo build --release` or set SDSWEEP_BIN"
        )

    def run(*args, cwd=None, check=True):
        p = subprocess.run(
            [str(CLI), *map(str, args)], cwd=cwd, capture_output=True, text=True
        )
        if check and p.returncode != 0:
            raise AssertionError(f"sdsweep {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run


def _has_gpu():
    import sdsweep

    return len(sdsweep.devices()) > 0


@pytest.fixture(scope="session")
def gpu():
    """Skips (loudly) without a GPU adapter, or fails with SDSWEEP_REQUIRE_GPU=1."""
    if _has_gpu():
        return True
    msg = "no GPU adapter found (install mesa-vulkan-drivers for lavapipe)"
    if os.environ.get("SDSWEEP_REQUIRE_GPU") == "1":
        pytest.fail(msg + " and SDSWEEP_REQUIRE_GPU=1")
    print(f"SKIPPED: {msg}", file=sys.stderr)
    pytest.skip(msg)


BACKENDS = ["cpu", "gpu"]


@pytest.fixture(params=BACKENDS)
def backend(request):
    """Each test that takes it runs on the CPU path and on the GPU adapter."""
    if request.param == "gpu":
        request.getfixturevalue("gpu")
    return request.param
