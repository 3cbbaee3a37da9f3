"""Sweeps under faults: a killed worker, SIGTERM, a tampered or truncated store, stale temp files.

Each interrupted sweep must end with one clear error (a VibroimpactError), leave no worker
process behind, keep the points finished before in its store, and resume from them to the
dataset of an uninterrupted run (compared bit for bit: points depend only on their settings).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import (
    SweepSettings,
    SweepStoreWarning,
    WorkerLostError,
    load_sweep,
)
from vibroimpact.sweep import backends as sweep_backends
from vibroimpact.sweep import dataset as sweep_dataset
from vibroimpact.sweep import point as sweep_point

posix = pytest.mark.skipif(sys.platform == "win32", reason="needs POSIX signals")

SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False)
VALUES = np.linspace(0.95, 1.03, 6)
MANY = np.linspace(0.9, 1.1, 24)  # enough points that some are pending when a worker dies


@pytest.fixture(scope="module")
def model():
    return vi.preset("paper-1dof")


@pytest.fixture(scope="module")
def reference(model):
    return vi.sweep(model, "omega_ratio", VALUES, workers=1, **FAST)


class Stop(Exception):
    pass


def stop_after(k):
    def callback(done, total):
        if done >= k:
            raise Stop(done)

    return callback


def interrupted(model, out, k):
    """A sweep of VALUES to ``out`` stopped after ``k`` points (they are in the store)."""
    with pytest.raises(Stop):
        vi.sweep(
            model, "omega_ratio", VALUES, workers=1, out=out, **{**FAST, "progress": stop_after(k)}
        )
    return out.with_name(out.name + ".partial")


def count_computations(monkeypatch):
    calls = []
    real = sweep_point.compute_point

    def counted(index, model, s, options):
        calls.append(index)
        return real(index, model, s, options)

    monkeypatch.setattr(sweep_point, "compute_point", counted)
    return calls


def alive(pid):
    """Whether ``pid`` is a live process (a zombie awaiting its reaper counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


# --- a killed worker ------------------------------------------------------------------------
@posix
def test_a_killed_pool_worker_is_one_error_and_the_sweep_resumes(model, tmp_path):
    """SIGKILL to a pool worker (as the OOM killer would): WorkerLostError, then a resume.

    Fails before the fix: BrokenProcessPool (not a VibroimpactError) escaped.
    """
    out = tmp_path / "s.nc"
    before = {p.pid for p in multiprocessing.active_children()}
    killed = []

    def kill_a_worker(done, total):
        if done == 2 and not killed:
            pool = [p for p in multiprocessing.active_children() if p.pid not in before]
            os.kill(pool[0].pid, signal.SIGKILL)
            killed.append(pool[0].pid)

    with pytest.raises(WorkerLostError) as exc:
        vi.sweep(
            model, "omega_ratio", MANY, workers=2, out=out, **{**FAST, "progress": kill_a_worker}
        )
    assert isinstance(exc.value, vi.VibroimpactError)
    assert "resume" in str(exc.value) and str(out) in str(exc.value)
    stored = list((tmp_path / "s.nc.partial").glob("p*.json"))
    assert 2 <= len(stored) < MANY.size
    assert not [p for p in multiprocessing.active_children() if p.pid not in before]
    resumed = vi.sweep(model, "omega_ratio", MANY, workers=2, out=out, **FAST)
    xr.testing.assert_identical(resumed, vi.sweep(model, "omega_ratio", MANY, workers=1, **FAST))


# --- SIGTERM and SIGINT ---------------------------------------------------------------------
SCRIPT = """
import json, multiprocessing, os, sys, time
import numpy as np
import vibroimpact as vi
from vibroimpact.sweep import SweepSettings

def report(done, total):
    if done == 1:
        pids = [p.pid for p in multiprocessing.active_children()]
        with open(sys.argv[1] + ".tmp", "w") as fh:
            json.dump(pids, fh)
        os.replace(sys.argv[1] + ".tmp", sys.argv[1])
    time.sleep(0.05)  # keep the sweep running until the signal comes

vi.sweep(vi.preset("paper-1dof"), "omega_ratio", np.linspace(0.9, 1.1, 2000),
         settings=SweepSettings(transient_periods=52, periods_kept=8, keep=8),
         workers=2, out=sys.argv[2], progress=report)
"""


@posix
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_sweep_leaves_no_worker_behind(tmp_path, sig):
    """SIGTERM / SIGINT to a process running a sweep: it ends, and so do its pool workers.

    Fails before the fix for SIGTERM: the two workers stayed alive, blocked on the task pipe.
    """
    pids_file = tmp_path / "pids.json"
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(pids_file), str(tmp_path / "s.nc")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120
        while not pids_file.exists():
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline
            time.sleep(0.05)
        workers = json.loads(pids_file.read_text())
        assert len(workers) == 2
        proc.send_signal(sig)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -sig or proc.returncode != 0
    if sig == signal.SIGTERM:
        assert proc.returncode == -signal.SIGTERM  # the default action, after the clean-up
    deadline = time.monotonic() + 10
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [pid for pid in workers if alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, "orphaned pool workers"
    assert len(list((tmp_path / "s.nc.partial").glob("p*.json"))) >= 1  # resumable


def test_pool_workers_use_one_blas_thread(monkeypatch):
    """Pool workers pin BLAS / OpenMP to one thread (threadpoolctl), whatever the parent has.

    The points run through run_processes with compute_point replaced (inherited by fork) by
    one that reports the worker's thread pools.
    """
    threadpoolctl = pytest.importorskip("threadpoolctl")
    if multiprocessing.get_start_method() != "fork":
        pytest.skip("the replaced compute_point reaches the workers only by fork")

    def pools(index, model, s, options):
        return {"index": index, "pools": threadpoolctl.threadpool_info()}

    monkeypatch.setattr(sweep_point, "compute_point", pools)
    tasks = [(i, None, None, None) for i in range(4)]
    got = list(sweep_backends.run_processes(tasks, 2, lambda: ""))
    assert sorted(r["index"] for r in got) == [0, 1, 2, 3]
    assert all(r["pools"] for r in got)  # numpy's BLAS is loaded
    assert {p["num_threads"] for r in got for p in r["pools"]} == {1}


# --- the store ------------------------------------------------------------------------------
def test_an_edited_point_fails_its_checksum_and_is_computed_again(
    model, reference, tmp_path, monkeypatch
):
    """A hand-edited stored point (v_minus = 123.0) is recomputed, with a warning.

    Fails before the fix: the edited 123.0 reached the result.
    """
    out = tmp_path / "s.nc"
    store = interrupted(model, out, 2)
    p0 = store / "p0000000.json"
    item = json.loads(p0.read_text())
    item["result"]["v_minus"][0] = 123.0
    p0.write_text(json.dumps(item))
    calls = count_computations(monkeypatch)
    with pytest.warns(SweepStoreWarning, match="p0000000.json"):
        ds = vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    assert sorted(calls) == [0, 2, 3, 4, 5]
    xr.testing.assert_identical(ds, reference)


@pytest.mark.parametrize("damage", ["truncate", "delete"])
def test_a_damaged_manifest_is_rebuilt_from_the_points(
    model, reference, tmp_path, monkeypatch, damage
):
    """A truncated or missing manifest is rebuilt; the intact points are kept.

    Fails before the fix: ParameterError asking to delete the whole store.
    """
    out = tmp_path / "s.nc"
    store = interrupted(model, out, 2)
    manifest = store / "manifest.json"
    if damage == "truncate":
        manifest.write_text(manifest.read_text()[:50])
    else:
        manifest.unlink()
    calls = count_computations(monkeypatch)
    with pytest.warns(SweepStoreWarning, match="manifest"):
        ds = vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    assert sorted(calls) == [2, 3, 4, 5]
    xr.testing.assert_identical(ds, reference)


def test_stale_temp_files_of_the_store_are_removed(model, reference, tmp_path):
    """Temp files of interrupted atomic writes (a writer that is gone) go on the next run.

    Files named as the atomic writer names them, by a process that no longer runs, older than
    this process (as a SIGKILLed earlier run leaves them); others' files stay. Fails before the
    fix: the store's stayed while the store lived, the one beside out even after the sweep.
    """
    out = tmp_path / "s.nc"
    store = interrupted(model, out, 2)
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    dead = int(gone.stdout)
    ours = [
        store / f".p0000002.json.{dead}.0123abcd.tmp.json",
        store / f".manifest.json.{dead}.89abcdef.tmp.json",
        tmp_path / f".s.nc.{dead}.0badc0de.tmp.nc",
    ]
    others = [tmp_path / ".t.nc.tmp.nc", store / "notes.txt"]
    hour_ago = time.time() - 3600
    for path in ours + others:
        path.write_text("left by a kill")
        os.utime(path, (hour_ago, hour_ago))
    with pytest.raises(Stop):
        vi.sweep(
            model, "omega_ratio", VALUES, workers=1, out=out, **{**FAST, "progress": stop_after(3)}
        )
    assert [p for p in ours if p.exists()] == []
    assert all(p.exists() for p in others)
    ds = vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    xr.testing.assert_identical(ds, reference)


def test_load_sweep_reads_what_sweep_wrote(model, reference, tmp_path):
    out = tmp_path / "s.nc"
    vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    xr.testing.assert_identical(load_sweep(out), reference)
    # the previous layout (format 'vibroimpact-sweep' 3) holds the same variables
    old = reference.copy()
    old.attrs.update(format="vibroimpact-sweep", format_version=3)
    sweep_dataset.write_netcdf(old, tmp_path / "old.nc")
    xr.testing.assert_identical(load_sweep(tmp_path / "old.nc"), old)
    traj = tmp_path / "t.nc"
    vi.save(vi.simulate(model, 1.0), traj)
    with pytest.raises(vi.ParameterError) as exc:
        load_sweep(traj)
    assert exc.value.name == "path" and "vibroimpact.trajectory" in str(exc.value)
