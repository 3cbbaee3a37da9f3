"""A local pool starts no BLAS threads: neither in its workers nor again in the parent.

A fork ends an OpenBLAS (pthreads) thread pool in the forking process, and any call of
``openblas_set_num_threads`` starts it again at once; the new threads spin before they sleep,
beside the workers. So the pool leaves the parent's pools alone (no limit set and restored
around the forks) and each worker sets its inherited, unstarted pools to one thread without
starting them (``backends._pin_forked``). Counted by the threads of each process
(``/proc/self/task``), so Linux with the 'fork' start method only.
"""

from __future__ import annotations

import multiprocessing
import os
import sys

import pytest

from vibroimpact.sweep import backends as sweep_backends
from vibroimpact.sweep import point as sweep_point

threadpoolctl = pytest.importorskip("threadpoolctl")
pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or multiprocessing.get_start_method() != "fork",
    reason="threads counted in /proc/self/task; the replaced compute_point reaches the "
    "workers only by fork",
)


def _threads() -> set[int]:
    return {int(t) for t in os.listdir("/proc/self/task")}


def _report(index, model, s, options):
    return {
        "index": index,
        "threads": len(_threads()),
        "blas": {p["num_threads"] for p in threadpoolctl.threadpool_info()},
    }


def test_a_pool_starts_no_thread_in_the_parent_or_its_workers(monkeypatch):
    """The parent's BLAS pools (two threads each, started here by a limit of two so that the
    test cannot pass vacuously where the default is one) are not started again by the sweep:
    no thread of the parent after the sweep is new. Each worker computes its points with its
    one thread and its BLAS pools at one thread."""
    monkeypatch.setattr(sweep_point, "compute_point", _report)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        before = _threads()
        got = list(sweep_backends.run_processes([(i, None, None, None) for i in range(4)], 2, str))
        sweep_backends.join_workers()
        new = _threads() - before
        assert {p["num_threads"] for p in threadpoolctl.threadpool_info()} == {2}
    assert not new, f"the sweep started {len(new)} thread(s) in the parent"
    assert sorted(r["index"] for r in got) == [0, 1, 2, 3]
    assert all(r["threads"] == 1 for r in got), [r["threads"] for r in got]
    assert all(r["blas"] == {1} for r in got), [r["blas"] for r in got]
