"""Sweep workers run numpy's BLAS on one thread, however many the parent process uses.

The parallelism of a sweep is over its points: two worker processes with a BLAS pool of two
threads each would ask for four cores on a two-core machine. The parent here is set to two
BLAS threads first (threadpoolctl), so a worker that inherited the parent's pool (fork) and
did not pin it would report two: the test cannot pass vacuously on a machine whose default
is one thread.
"""

from __future__ import annotations

import multiprocessing

import pytest

from vibroimpact.sweep import backends as sweep_backends
from vibroimpact.sweep import point as sweep_point

threadpoolctl = pytest.importorskip("threadpoolctl")


def _blas_threads():
    return {p["num_threads"] for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"}


def test_workers_pin_blas_to_one_thread_under_a_two_thread_parent(monkeypatch):
    """Each point reports its worker's BLAS pools from inside remote_point (after the pool's
    initializer and the per-point pinning): one thread, while the parent keeps two."""
    if multiprocessing.get_start_method() != "fork":
        pytest.skip("the replaced compute_point reaches the workers only by fork")

    def report(index, model, s, options):
        return {"index": index, "threads": _blas_threads()}

    monkeypatch.setattr(sweep_point, "compute_point", report)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        parent = _blas_threads()
        got = list(sweep_backends.run_processes([(i, None, None, None) for i in range(4)], 2, str))
        assert _blas_threads() == parent  # the parent's own pool is left alone
    assert parent == {2}
    assert sorted(r["index"] for r in got) == [0, 1, 2, 3]
    assert all(r["threads"] == {1} for r in got)


def _report_blas_threads():
    """In a pool worker: the BLAS thread counts after the pool's initializer ran."""
    return _blas_threads()


def test_spawned_pool_workers_pin_blas_to_one_thread(monkeypatch):
    """A worker started with 'spawn' inherits nothing from the parent: its BLAS starts with
    OPENBLAS_NUM_THREADS = 2 (set here, so the test cannot pass vacuously) and the pool's
    initializer (backends._init_worker, as run_processes gives it) must bring it to one."""
    import concurrent.futures

    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(
        1, mp_context=ctx, initializer=sweep_backends._init_worker
    ) as ex:
        got = ex.submit(_report_blas_threads).result(timeout=120)
    assert got == {1}


_PIN_IN_A_MAIN_PROCESS = """
import os, sys
from threadpoolctl import threadpool_info, threadpool_limits
from vibroimpact.sweep import backends
threadpool_limits(limits=2, user_api="blas")
backends._pin_threads(origin=int(sys.argv[1]) if sys.argv[1] != "self" else os.getpid())
print(sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"}))
"""


@pytest.mark.parametrize(("origin", "expected"), [("other", "[1]"), ("self", "[2]")])
def test_a_dask_worker_in_another_main_process_pins_blas(origin, expected):
    """A Dask worker started without a nanny is a main process of its own (no parent process
    for multiprocessing): remote_point pins its BLAS when the point came from another process
    (the submitter's pid, as run_dask sends it), and leaves it alone in the submitter's own
    process (a worker thread of a LocalCluster(processes=False)). Checked in a fresh
    interpreter whose BLAS is set to two threads first."""
    import os
    import subprocess
    import sys

    arg = str(os.getpid()) if origin == "other" else "self"
    out = subprocess.run(
        [sys.executable, "-c", _PIN_IN_A_MAIN_PROCESS, arg],
        capture_output=True, text=True, check=True, timeout=300,
    )  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == expected


@pytest.mark.slow  # a cluster of one worker process: ~10 s to start
def test_dask_worker_processes_pin_blas_to_one_thread():
    """The workers of a LocalCluster (processes, under nannies) run a sweep's points with one
    BLAS thread: set to two on the worker first (from its event-loop thread, which threadpoolctl
    then lets alone set OpenBLAS's pool: a pin from a task thread would do nothing), one after
    the sweep ran there."""
    distributed = pytest.importorskip("distributed")
    import vibroimpact as vi
    from vibroimpact.sweep import SweepSettings

    def two_threads():
        threadpoolctl.threadpool_limits(limits=2, user_api="blas")
        return _blas_threads()

    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster, set_as_default=False) as client,
    ):
        assert list(client.run(two_threads).values()) == [{2}]
        vi.sweep(
            vi.preset("paper-1dof"), "omega_ratio", [0.99, 1.2], scheduler=client,
            settings=SweepSettings(transient_periods=40, keep=8), progress=False,
        )  # fmt: skip
        got = list(client.run(_blas_threads).values())
    assert got == [{1}]
