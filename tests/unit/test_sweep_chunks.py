"""The local pool's chunks and its workers' malloc: fewer messages, the same results.

A chunk costs the parent a wake-up and a message each way, so the pool sends chunks as large
as the balance at the end allows (sized by the time the points take, measured as they finish),
and a worker keeps the memory its points free for the next ones. Neither may change a result:
the pooled sweep over enough points to reach every chunk size equals the serial one bit for bit.
"""

from __future__ import annotations

import ctypes
import sys

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import SweepSettings
from vibroimpact.sweep import backends as sweep_backends

SETTINGS = SweepSettings(transient_periods=40, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False)


def _drain(chunks, seconds_per_point):
    """Every chunk of ``chunks``, each observed as finished at ``seconds_per_point`` a point."""
    out = []
    for chunk in chunks:
        out.append(chunk)
        chunks.observe(len(chunk), len(chunk) * seconds_per_point)
    return out


def test_the_chunks_cover_every_task_once_in_order():
    """Concatenated, the chunks are the task list itself, for any count and pool size."""
    for n in (0, 1, 2, 7, 31, 200, 1001):
        for workers in (1, 2, 3, 8):
            for per_point in (0.0, 1e-4, 6e-3, 2.0):
                tasks = list(range(n))
                got = _drain(sweep_backends._Chunks(tasks, workers), per_point)
                assert [t for c in got for t in c] == tasks
                assert all(1 <= len(c) <= sweep_backends.MAX_CHUNK for c in got)


def test_fast_points_go_in_few_chunks_and_the_end_in_single_points():
    """200 points of 5 ms on 2 workers (the benchmark's 1-DOF sweep): at most 24 chunks (44 with
    the pool's former fixed 8-point cap: the messages this saves), the first ones at most
    FIRST_CHUNK (nothing measured yet), the last four single points (the balance at the end)."""
    got = _drain(sweep_backends._Chunks(list(range(200)), 2), 5e-3)
    sizes = [len(c) for c in got]
    assert len(sizes) <= 24, sizes
    assert max(sizes) > sweep_backends.FIRST_CHUNK
    assert sizes[0] <= sweep_backends.FIRST_CHUNK
    assert sizes[-4:] == [1, 1, 1, 1]


def test_slow_points_keep_a_chunk_under_its_time():
    """Once a point is known to take 0.1 s, no chunk holds more than CHUNK_SECONDS of points
    (the progress and the partial store follow the sweep); at 2 s a point, one point a chunk."""
    for per_point, most in ((0.1, int(sweep_backends.CHUNK_SECONDS / 0.1)), (2.0, 1)):
        chunks = sweep_backends._Chunks(list(range(500)), 2)
        first = next(chunks)
        chunks.observe(len(first), len(first) * per_point)
        rest = _drain(chunks, per_point)
        assert max(len(c) for c in rest) == most


def test_a_pooled_sweep_through_every_chunk_size_equals_the_serial_one():
    """80 points on 2 workers reach chunks of 8 (first), larger ones and the single points at
    the end; the dataset equals the serial sweep's bit for bit (xarray's assert_identical)."""
    model = vi.preset("paper-1dof")
    values = np.linspace(0.6, 1.4, 80)
    pooled = vi.sweep(model, "omega_ratio", values, workers=2, **FAST)
    serial = vi.sweep(model, "omega_ratio", values, workers=1, **FAST)
    xr.testing.assert_identical(pooled, serial)


_REFAULTS = r"""
import ctypes, json, resource, sys

SIZE = 24 << 20  # above glibc's default mmap threshold (128 KiB), within the 32 MiB it may adapt to


def refault_after_free():
    # minor faults of writing a fresh 24 MiB malloc block after one of the same size was
    # written and freed: ~6,000 if the memory went back to the kernel, ~0 if the heap kept it
    # (ctypes' malloc, not numpy's, which may ask for huge pages)
    libc = ctypes.CDLL(None)
    libc.malloc.restype = ctypes.c_void_p
    libc.malloc.argtypes = [ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    first = libc.malloc(SIZE)
    ctypes.memset(first, 1, SIZE)
    libc.free(first)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    second = libc.malloc(SIZE)
    ctypes.memset(second, 1, SIZE)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    libc.free(second)
    return faults


if __name__ == "__main__":
    from vibroimpact.sweep import backends, point

    point.compute_point = lambda index, *rest: {"index": index, "faults": refault_after_free()}
    tasks = [(0, None, None, None), (1, None, None, None)]
    workers = [r["faults"] for r in backends.run_processes(tasks, 2, str)]
    print(json.dumps({"workers": workers, "parent": refault_after_free()}))
"""


@pytest.mark.skipif(
    not sys.platform.startswith("linux") or not hasattr(ctypes.CDLL(None), "gnu_get_libc_version"),
    reason="the workers' malloc setting is glibc's",
)
def test_a_worker_keeps_freed_memory_for_its_next_point(tmp_path):
    """In a fresh process (glibc's default malloc state, whatever this one's history), the pool's
    two forked workers each fault a block freed and allocated again in < 600 times for its
    6,144 pages (the heap kept it), while the parent, left alone, faults it in again (> 3,000:
    by default glibc returns a block above its mmap threshold to the kernel and maps a new
    one). The parent's figure shows the test tells the two apart; without the workers' setting
    they fault as the parent does."""
    import json
    import subprocess

    script = tmp_path / "refaults.py"
    script.write_text(_REFAULTS)
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300, check=True
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(got["workers"]) == 2
    assert all(f < 600 for f in got["workers"]), got
    assert got["parent"] > 3000, got
