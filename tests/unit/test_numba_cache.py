"""The compile marker of :mod:`vibroimpact.engine.numba_cache` (whether the next run compiles).

The marker is keyed on what numba's own cache depends on; a change of any of them (here: the
numba version, a new cache directory) must make :func:`kernels_cached` say False, and writing
the marker must make it say True. These checks compile nothing (the marker is a file).
"""

from __future__ import annotations

import pytest

pytest.importorskip("numba")


def test_the_marker_follows_the_cache_directory_and_numbas_version(monkeypatch, tmp_path):
    """An empty NUMBA_CACHE_DIR: not cached; marked: cached; another numba version: not.

    Fails if the answer ignores the cache directory (NUMBA_CACHE_DIR must win) or the numba
    version numba keys its cache on, or if marking does not change it.
    """
    import numba

    from vibroimpact.engine import _kernels, numba_cache

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "a"))
    assert numba_cache.kernels_cached() is False
    assert numba_cache.mark_compiled() is True
    assert numba_cache.kernels_cached() is True
    assert numba_cache.kernels_cached(_kernels.run) is True
    assert numba_cache.marker_path().is_relative_to(tmp_path / "a")
    monkeypatch.setattr(numba, "__version__", numba.__version__ + ".other")
    assert numba_cache.kernels_cached() is False
    monkeypatch.undo()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "b"))
    assert numba_cache.kernels_cached() is False


def test_an_unwritable_cache_directory_only_means_not_cached(monkeypatch, tmp_path):
    """A cache directory that is a file: marking fails quietly, and the answer is False."""
    from vibroimpact.engine import numba_cache

    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker))
    assert numba_cache.mark_compiled() is False
    assert numba_cache.kernels_cached() is False


def test_the_general_kernels_have_their_own_marker(monkeypatch, tmp_path):
    """Marking the built-in engine's kernels says nothing about the general engine's."""
    from vibroimpact.engine import _general_kernels, numba_cache

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    numba_cache.mark_compiled()
    assert numba_cache.kernels_cached(_general_kernels.run) is False
    assert numba_cache.marker_path(_general_kernels.run) != numba_cache.marker_path()
