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
