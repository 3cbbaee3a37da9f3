"""A forked sweep pool inherits the compiled kernels: its workers do not load them again.

A process that has computed no sweep point has not loaded the engine's kernel (numba loads a
cached kernel on its first call in a process). Forked from such a parent, each worker of each
sweep used to load it anew (~0.7 s of CPU per worker, as long as a hundred points). The check
runs in a fresh interpreter, so that no earlier test has loaded the kernels in the parent: each
point reports whether the engine's ``run`` kernel was loaded in its process before it started.
"""

from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys

import pytest

SCRIPT = """
import json, os
import vibroimpact as vi
from vibroimpact.engine import _kernels
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
from vibroimpact.sweep import backends, point

real = point.compute_point

def report(index, model, s, options):
    loaded = len(_kernels.run.overloads) > 0
    out = real(index, model, s, options)
    return {**out, "loaded_before": loaded, "pid": os.getpid()}

point.compute_point = report
model = vi.preset("paper-1dof")
settings = SweepSettings(transient_periods=8, periods_kept=4, keep=4)
out = []
for sweep in range(2):
    tasks = [(i, model.replace(omega_ratio=0.9 + 0.05 * i), settings, DEFAULT_OPTIONS)
             for i in range(6)]
    got = list(backends.run_processes(tasks, 2, str))
    out.append([(r["index"], r["loaded_before"], r["pid"] == os.getpid()) for r in got])
print(json.dumps(out))
"""


@pytest.mark.skipif(
    multiprocessing.get_start_method() != "fork", reason="only forked workers inherit kernels"
)
def test_forked_workers_inherit_the_kernels_instead_of_loading_them():
    """Two pooled runs from a fresh process: every point a worker computes finds the kernel
    loaded (inherited from the parent, which computed the first point of the first pool
    itself); the second pool's points are all the workers'.

    Fails on the code before: the parent loaded nothing, so each worker's first point
    found the kernel unloaded, in both pools.
    """
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    first, second = json.loads(proc.stdout.strip().splitlines()[-1])
    for got in (first, second):
        assert sorted(i for i, _, _ in got) == list(range(6))
    workers = [(i, loaded) for got in (first, second) for i, loaded, here in got if not here]
    assert workers and all(loaded for _, loaded in workers)
    assert [i for i, _, here in first if here] == [0]  # the parent's point, computed first
    assert not [i for i, _, here in second if here]  # loaded now: the pool does it all
