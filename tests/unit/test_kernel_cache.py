"""Where numba caches the compiled kernels, and whether a caller can tell they are cached.

The kernels are compiled once into the user's cache directory (``VIBROIMPACT_CACHE_DIR``, else
``platformdirs.user_cache_dir``, under ``numba/``), so that a read-only installation compiles
once and every later process loads them; ``NUMBA_CACHE_DIR`` wins when set.
``vibroimpact.engine.compiled.kernels_cached()`` says whether the next compiled run has to
compile. Each check runs in a fresh subprocess, on a read-only copy of the package, with the
cache directories in a temporary directory (HOME too, so numba's own user-wide fallback would
land there and be seen).
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import vibroimpact

pytest.importorskip("numba")

PACKAGE = Path(vibroimpact.__file__).parent

PROBE = """
import json, sys
from vibroimpact.engine import compiled
before = compiled.kernels_cached()
out = {"before": before}
if sys.argv[1] == "run":
    import vibroimpact as vi
    traj = vi.simulate(vi.preset("paper-1dof", q=-0.01), 1.0, engine="compiled")
    from vibroimpact.engine import _kernels as k
    out.update(
        engine=traj.info["engine"],
        after=compiled.kernels_cached(),
        hits=sum(k.run._cache_hits.values()),
        misses=sum(k.run._cache_misses.values()),
    )
from vibroimpact.engine import _kernels as k
out["cache_path"] = k.run._cache.cache_path
print(json.dumps(out))
"""


def _read_only_copy(dst: Path) -> Path:
    """A copy of the package (no caches) under ``dst``, every file and directory read-only."""
    root = dst / "site"
    shutil.copytree(PACKAGE, root / "vibroimpact", ignore=shutil.ignore_patterns("__pycache__"))
    for path in sorted(root.rglob("*"), reverse=True) + [root]:
        mode = path.stat().st_mode
        path.chmod(mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return root


def _probe(site: Path, tmp: Path, what: str, **env: str) -> dict:
    full = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    full.update(PYTHONPATH=str(site), HOME=str(tmp / "home"), **env)
    full.pop("XDG_CACHE_HOME", None)
    res = subprocess.run(
        [sys.executable, "-c", PROBE, what],
        env=full,
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tmp,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


def _restore_writable(root: Path) -> None:
    for path in [root, *root.rglob("*")]:
        path.chmod(path.stat().st_mode | stat.S_IWUSR)


@pytest.mark.slow
def test_a_read_only_install_compiles_once_into_the_user_cache(tmp_path):
    """First process: not cached, compiles into VIBROIMPACT_CACHE_DIR/numba, then cached.

    Second process: cached before its first run, and its run kernel is a cache hit (numba's
    own hit/miss counters: no compilation). Nothing is written into the package or into
    numba's user-wide cache under HOME. A third process with NUMBA_CACHE_DIR set looks there
    (empty: not cached). Fails when the kernels cache next to their sources or in numba's
    user-wide directory (the cache directory stays empty).
    """
    site = _read_only_copy(tmp_path)
    cache = tmp_path / "vi-cache"
    try:
        first = _probe(site, tmp_path, "run", VIBROIMPACT_CACHE_DIR=str(cache))
        assert first["engine"] == "compiled"
        assert first["before"] is False and first["after"] is True
        assert first["misses"] == 1 and first["hits"] == 0
        assert Path(first["cache_path"]).is_relative_to(cache / "numba")
        assert list((cache / "numba").rglob("*.nbi")), "no numba index in the user cache"
        assert not list((tmp_path / "home").rglob("*.nbi")), "numba's user-wide cache was used"
        assert not list(site.rglob("*.nbi")), "a cache was written into the package"

        second = _probe(site, tmp_path, "run", VIBROIMPACT_CACHE_DIR=str(cache))
        assert second["before"] is True
        assert second["hits"] == 1 and second["misses"] == 0

        other = tmp_path / "numba-dir"
        third = _probe(
            site, tmp_path, "check", VIBROIMPACT_CACHE_DIR=str(cache), NUMBA_CACHE_DIR=str(other)
        )
        assert third["before"] is False
        assert Path(third["cache_path"]).is_relative_to(other)
    finally:
        _restore_writable(site)


def test_numba_cache_directory_follows_the_settings(monkeypatch, tmp_path):
    """NUMBA_CACHE_DIR wins; else VIBROIMPACT_CACHE_DIR/numba; else the platform's user cache."""
    from vibroimpact.engine import compiled

    monkeypatch.setenv("VIBROIMPACT_CACHE_DIR", str(tmp_path / "vi"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert compiled.numba_cache_directory() == tmp_path / "vi" / "numba"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    assert compiled.numba_cache_directory() == tmp_path / "nb"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.delenv("VIBROIMPACT_CACHE_DIR")
    import platformdirs

    expected = Path(platformdirs.user_cache_dir("vibroimpact", appauthor=False)) / "numba"
    assert compiled.numba_cache_directory() == expected


def test_the_kernel_sees_one_signature_with_or_without_an_orbit_history():
    """numba compiles ``run`` once per argument types: a run started on a periodic orbit (its
    tabulated, read-only past) passes the same types as a run from the constant history, so
    the kernels are compiled (and cached) once. Compares numba.typeof of every argument;
    fails when a read-only array reaches the kernel."""
    numba = pytest.importorskip("numba")
    import numpy as np

    import vibroimpact as vi
    from vibroimpact.analysis.orbits import find_periodic_orbit
    from vibroimpact.engine import compiled
    from vibroimpact.engine.history import OrbitHistory
    from vibroimpact.engine.options import SolverOptions

    model = vi.preset("paper-1dof", q=-0.01)
    system, opt = model.system(), SolverOptions()
    orbit = find_periodic_orbit(model)
    initial = OrbitHistory(orbit, 0.0, opt.breakpoint_depth, system.delay)
    y = orbit.state(0.0)[0]
    n = system.n_dof
    plain = compiled._kernel_arguments(system, 10.0, y[:n], y[n:], y, 0.0, opt, "on", (), None)
    on_orbit = compiled._kernel_arguments(
        system, 10.0, y[:n], y[n:], y, 0.0, opt, "on", (vi.Kick(t=1.0, dv=0.01),), initial
    )
    assert [numba.typeof(a) for a in plain] == [numba.typeof(a) for a in on_orbit]
    assert np.asarray(on_orbit[-3]).shape[0] > 0  # the orbit's past did reach the arguments
