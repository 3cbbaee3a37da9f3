"""The local pool of a sweep: no threads, workers that start before the checks end, errors.

The pool's workers read chunks of points from pipes and compute the first checked chunks while
the parent checks the later points; nothing is stored or reported before every point has
passed its check. These tests check what that must not change (the serial results bit for bit,
a bad point's ParameterError with nothing written, no worker left behind) and what it adds
(no thread in the parent, the overlap itself, a failing point named in its error).
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings, load_sweep
from vibroimpact.sweep import backends as sweep_backends
from vibroimpact.sweep import point as sweep_point

SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False)
VALUES = np.linspace(0.95, 1.03, 12)

forked = pytest.mark.skipif(
    multiprocessing.get_start_method() != "fork",
    reason="the replaced compute_point reaches the workers only by fork",
)


@pytest.fixture(scope="module")
def model():
    return vi.preset("paper-1dof")


def pool_children(before):
    return [p for p in multiprocessing.active_children() if p.pid not in before]


def test_a_pooled_sweep_equals_the_serial_one_and_starts_no_thread(model, tmp_path):
    """Two workers give the serial dataset bit for bit (also written and read back), and the
    parent starts no thread while the points run (the progress callback looks).

    Fails on the pool of concurrent.futures: its management and queue feeder threads.
    """
    threads = []

    def look(done, total):  # the threads started since the sweep began
        threads.append({t.ident for t in threading.enumerate()} - before)

    serial = vi.sweep(model, "omega_ratio", VALUES, workers=1, **FAST)
    out = tmp_path / "s.nc"
    before = {t.ident for t in threading.enumerate()}  # other tests may leave threads
    pooled = vi.sweep(
        model, "omega_ratio", VALUES, workers=2, out=out, settings=SETTINGS, progress=look
    )
    xr.testing.assert_identical(pooled, serial)
    xr.testing.assert_identical(load_sweep(out), serial)
    assert len(threads) == VALUES.size + 1  # once at the start, then once per point
    assert all(not new for new in threads)


def test_a_bad_point_found_while_the_workers_run_writes_nothing(model, tmp_path):
    """The last value puts the stop below the start at rest: the sweep raises the check's
    ParameterError (the parameter, its value), after the workers had started on the first
    points, and reports no point, creates no partial store and leaves no worker alive."""
    before = {p.pid for p in multiprocessing.active_children()}
    calls = []
    values = [*np.linspace(0.0004, 0.0006, 40), -0.001]
    out = tmp_path / "s.nc"
    with pytest.raises(vi.ParameterError) as exc:
        vi.sweep(
            model,
            "s",
            values,
            workers=2,
            out=out,
            settings=SETTINGS,
            progress=lambda done, total: calls.append(done),
        )
    assert exc.value.name == "s" and exc.value.value == -0.001
    assert "not admissible" in str(exc.value)
    assert calls == []
    assert not out.exists() and not (tmp_path / "s.nc.partial").exists()
    assert list(tmp_path.iterdir()) == []
    assert not pool_children(before)


@forked
def test_the_workers_compute_while_the_parent_is_still_taking_tasks(model, tmp_path):
    """run_processes with a task iterator that, before its last task, waits (up to 60 s) for
    a file the workers' first point writes: the workers must be computing while the parent
    still takes tasks (with the checks they carry). Fails when the pool starts only after
    taking every task (the wait times out and the test fails)."""
    flag = tmp_path / "computing"
    real = sweep_point.compute_point

    def mark(index, m, s, options):
        flag.touch()
        return real(index, m, s, options)

    tasks = [
        (i, model.replace(omega_ratio=float(v)), SETTINGS, DEFAULT_OPTIONS)
        for i, v in enumerate(VALUES)
    ]
    waited = []

    def source():
        yield from tasks[:-1]
        deadline = time.monotonic() + 60
        while not flag.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        waited.append(flag.exists())
        yield tasks[-1]

    sweep_point.compute_point = mark
    try:
        got = list(sweep_backends.run_processes(source(), 2, str, count=len(tasks)))
    finally:
        sweep_point.compute_point = real
    sweep_backends.join_workers()
    assert waited == [True]
    assert sorted(r["index"] for r in got) == list(range(len(tasks)))


@forked
def test_a_point_that_raises_is_named_with_its_parameters(model, tmp_path, monkeypatch):
    """A point whose computation raises (a bug, not a failed run: those are the 'failed'
    class) ends a pooled sweep with that exception, its note naming the point's index and
    parameter value, the worker's traceback as its cause; the points finished before are in
    the partial store, no final file is written and no worker is left. The serial backend
    names the point the same way. Fails before: no note (and a concurrent.futures traceback)."""
    real = sweep_point.compute_point

    def broken(index, m, s, options):
        if index == 7:
            raise RuntimeError("a bug in a point")
        return real(index, m, s, options)

    monkeypatch.setattr(sweep_point, "compute_point", broken)
    before = {p.pid for p in multiprocessing.active_children()}
    out = tmp_path / "s.nc"
    for workers in (2, 1):
        with pytest.raises(RuntimeError, match="a bug in a point") as exc:
            vi.sweep(model, "omega_ratio", VALUES, workers=workers, out=out, **FAST)
        notes = " ".join(getattr(exc.value, "__notes__", []))
        assert "point 7 of the sweep" in notes
        assert f"omega_ratio = {VALUES[7].item()!r}" in notes
        if workers == 2:
            assert "a bug in a point" in str(exc.value.__cause__)  # the worker's traceback
        assert not out.exists()
        assert not pool_children(before)
    stored = sorted(p.name for p in (tmp_path / "s.nc.partial").glob("p*.json"))
    assert "p0000007.json" not in stored and len(stored) >= 7  # serial: points 0..6


@forked
def test_a_worker_killed_mid_sweep_keeps_the_others_results(model, tmp_path):
    """SIGKILL to one worker while both compute: WorkerLostError (a VibroimpactError) naming
    how to resume, the points received before in the store, no worker left; the resumed sweep
    equals the serial one bit for bit."""
    import signal

    before = {p.pid for p in multiprocessing.active_children()}
    out = tmp_path / "s.nc"
    killed = []

    def kill_one(done, total):
        if done == 3 and not killed:
            victim = pool_children(before)[0]
            os.kill(victim.pid, signal.SIGKILL)
            killed.append(victim.pid)

    many = np.linspace(0.9, 1.1, 40)
    with pytest.raises(sweep_backends.WorkerLostError) as exc:
        vi.sweep(
            model, "omega_ratio", many, workers=2, out=out, settings=SETTINGS, progress=kill_one
        )
    assert "resume" in str(exc.value)
    stored = list((tmp_path / "s.nc.partial").glob("p*.json"))
    assert 3 <= len(stored) < many.size
    assert not pool_children(before)
    resumed = vi.sweep(model, "omega_ratio", many, workers=2, out=out, **FAST)
    xr.testing.assert_identical(resumed, vi.sweep(model, "omega_ratio", many, workers=1, **FAST))
