"""A general model compiles once per machine: a second process loads everything from the caches.

The model's functions go to the user's cache directory (``VIBROIMPACT_CACHE_DIR`` here, a
temporary one), never next to the package's sources; the engine's kernels are numba's on-disk
cache (compiled once for all models).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import vibroimpact

SCRIPT = """
import json, sys, time
t = time.perf_counter()
import vibroimpact as vi
from vibroimpact.engine import general
from vibroimpact.models.general import GeneralModel
m = GeneralModel.from_dict({
    "model": {"type": "general", "states": ["x", "v"],
              "parameters": {"k": 3.0, "c": 0.1, "s": 0.5, "R": 0.7},
              "delays": {"tau": "0.8"},
              "rhs": {"x": "v", "v": "-k*x - c*v + 0.2*x(t - tau) + cos(1.7*t)"},
              "events": [{"name": "hit", "surface": "x - s", "direction": 1,
                          "jump": {"v": "-R*v"},
                          "impact": {"position": "x", "velocity": "v", "stop": "s"}}]},
    "initial": {"state": {"x": 0.0, "v": 0.0}}})
traj = vi.simulate(m, 20.0, engine="compiled")
code = general._user_code(m)
k = general.compiled_kernels()
print(json.dumps({
    "engine": traj.info["engine"], "impacts": len(traj.impacts),
    "model_file": code.module.__file__,
    "model_hits": sum(f.cache_hits for f in (code.rhs, code.surfaces, code.jump)),
    "kernel_hits": sum(k.run.stats.cache_hits.values()),
    "kernel_misses": sum(k.run.stats.cache_misses.values()),
    "seconds": time.perf_counter() - t}))
"""


def _run(env: dict, cwd: Path) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, cwd=cwd, capture_output=True, text=True,
        timeout=900,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_reuses_the_model_and_kernel_caches(tmp_path):
    """Slow: the first process compiles the general kernels into an empty cache (40-110 s)."""
    env = dict(os.environ, VIBROIMPACT_CACHE_DIR=str(tmp_path / "cache"))
    first = _run(env, tmp_path)
    second = _run(env, tmp_path)
    assert first["engine"] == second["engine"] == "compiled"
    assert first["impacts"] == second["impacts"] > 0
    assert Path(first["model_file"]).is_relative_to(tmp_path / "cache")
    assert first["model_hits"] == 0  # a new model: compiled in the first process
    assert second["model_hits"] == 3  # rhs, surfaces, jump loaded, none compiled
    assert second["kernel_hits"] == 1 and second["kernel_misses"] == 0


@pytest.mark.slow
def test_a_read_only_package_is_not_written(tmp_path):
    """The package copied and made read-only: a run compiles into the cache directories only.

    As root the permissions do not stop writes, so the test checks that no file appears in the
    package; numba's own cache goes to NUMBA_CACHE_DIR (for an ordinary user a read-only
    package makes numba fall back to its user-wide cache directory by itself).
    """
    pkg = tmp_path / "site"
    shutil.copytree(
        Path(vibroimpact.__file__).parent,
        pkg / "vibroimpact",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    for p in pkg.rglob("*"):
        p.chmod(0o555 if p.is_dir() else 0o444)
    before = sorted(str(p) for p in pkg.rglob("*"))
    env = dict(
        os.environ,
        PYTHONPATH=str(pkg),
        PYTHONDONTWRITEBYTECODE="1",
        VIBROIMPACT_CACHE_DIR=str(tmp_path / "cache"),
        NUMBA_CACHE_DIR=str(tmp_path / "numba"),
    )
    try:
        first = _run(env, tmp_path)
        second = _run(env, tmp_path)
    finally:
        for p in pkg.rglob("*"):
            p.chmod(0o755 if p.is_dir() else 0o644)
    assert Path(first["model_file"]).is_relative_to(tmp_path / "cache")
    assert sorted(str(p) for p in pkg.rglob("*")) == before
    assert second["model_hits"] == 3 and second["kernel_hits"] == 1
