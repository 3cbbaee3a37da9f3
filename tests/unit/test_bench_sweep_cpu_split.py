"""benchmarks/bench_sweep.py's split of a pooled sweep's CPU: the points' own CPU in the workers.

The benchmark reads each chunk's points and CPU seconds from the result messages the local
pool's workers send (``backends._worker_main``: ``("ok", results, seconds, loaded)``), by
wrapping the parent's reads (``worker_chunks``). These tests hold it to that format: every
point of the sweep is noted once, each chunk's seconds are its worker's CPU (positive, and
together within the workers' CPU), and the sweep's results are those of a sweep without the
wrapper. A change of the message format (the seconds moved, the results renamed) fails here
instead of printing a wrong split. And its short blocks of the machine's part end: every
forked process is told to stop and joined (a process that inherits another's pipe would keep
it from seeing its end, and the benchmark would hang).
"""

from __future__ import annotations

import importlib.util
import multiprocessing
import resource
import signal
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import SweepSettings
from vibroimpact.sweep import backends as sweep_backends

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_sweep.py"
SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
VALUES = np.linspace(0.95, 1.03, 10)


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_sweep_under_test", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _children_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


@pytest.mark.skipif(
    multiprocessing.get_start_method() != "fork", reason="the local pool forks its workers here"
)
def test_every_point_is_noted_once_with_its_workers_cpu(bench):
    model = vi.preset("paper-1dof")
    kw = dict(settings=SETTINGS, progress=False, workers=2)
    plain = vi.sweep(model, "omega_ratio", VALUES, **kw)
    sweep_backends.join_workers()
    chunks: list = []
    original = sweep_backends._recv
    before = _children_cpu()
    with bench.worker_chunks(chunks):
        noted = vi.sweep(model, "omega_ratio", VALUES, **kw)
    sweep_backends.join_workers()
    spent = _children_cpu() - before
    xr.testing.assert_identical(noted, plain)
    indices = sorted(i for idx, _ in chunks for i in idx)
    # the parent may compute a first point itself (kernels not loaded here yet): not a chunk
    assert indices in (list(range(VALUES.size)), list(range(1, VALUES.size)))
    seconds = [sec for _, sec in chunks]
    assert all(isinstance(sec, float) and sec > 0 for sec in seconds)
    assert sum(seconds) <= spent
    assert sweep_backends._recv is original  # the parent's reads restored


def test_quiet_rounds_keep_the_rounds_without_other_processes(bench):
    runs, cpu, kernel = [0.7, 0.9, 0.8, 0.95], [0.7, 0.88, 0.8, 0.9], [0.8, 0.92, 0.9, 0.96]
    foreign = {"serial": [0.02, 0.01, 0.5, 0.03], "sweep": [0.9, 0.02, 0.01, 0.05]}
    quiet = bench.quiet_rounds(runs, cpu, kernel, foreign)
    assert quiet["rounds"] == [1, 3]
    assert quiet["efficiency"] == pytest.approx(0.925)
    assert quiet["cpu_ratio"] == pytest.approx(0.89)
    assert quiet["kernel_ratio"] == pytest.approx(0.94)
    busy = {"serial": [0.5] * 4, "sweep": [0.5] * 4}
    assert bench.quiet_rounds(runs, cpu, kernel, busy) == {"rounds": []}


@pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="the hang is caught by SIGALRM")
def test_the_short_blocks_end_and_give_ratios(bench):
    model = vi.preset("paper-1dof")
    models = [model.replace(omega_ratio=float(v)) for v in VALUES]

    def hung(signum, frame):
        raise TimeoutError("machine_blocks did not return: a child kept waiting for orders")

    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(120)
    try:
        got = bench.machine_blocks(models, SETTINGS, 2, points=5, pairs=2)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert got["points"] == 5 and got["pairs"] == 2
    assert 0 < got["cpu"] < 10 and 0 < got["wall"] < 10
    assert len(got["cpu_quartiles"]) == 2
