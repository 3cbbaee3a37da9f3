"""A pool's workers hand back the kernels they loaded; the next pool's workers inherit them.

A forked worker inherits the compiled kernels its parent has loaded. A kernel that only some
points reach (the summaries' gap kernels) was loaded from numba's cache by each worker of each
sweep (~40 ms a worker here) when the parent had never run such a point. The workers now name
what they loaded (``backends._KernelLoads``) and the parent loads it before its next pool forks.

Checked in a fresh process (a test process has usually loaded every kernel already, which
would make the check vacuous), counting numba's own cache loads in every process (numba's
``Cache.load_overload``, patched before the forks: an independent count, not the workers'
report).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys

import pytest

_SCRIPT = r"""
import json, os, sys
import numpy as np
import numba.core.caching as caching
import vibroimpact as vi
from vibroimpact.sweep import SweepSettings

log = sys.argv[1]
original = caching.Cache.load_overload

def counted(self, sig, target_context):
    out = original(self, sig, target_context)
    with open(log, "a") as fh:
        fh.write(f"{os.getpid()} {self._name.split(' ')[1] if ' ' in self._name else self._name}\n")
    return out

caching.Cache.load_overload = counted
model = vi.preset("paper-1dof")
kw = dict(settings=SweepSettings(transient_periods=268, periods_kept=32, keep=32), progress=False)
values = np.linspace(0.5, 1.5, 1000)[::50]
first = vi.sweep(model, "omega_ratio", values, workers=2, **kw)
with open(log, "a") as fh:
    fh.write("-- second sweep\n")
second = vi.sweep(model, "omega_ratio", values, workers=2, **kw)
print(json.dumps({"parent": os.getpid(), "same": bool(first.identical(second))}))
"""


@pytest.mark.slow  # a fresh process loads the kernels: ~7 s idle, 14 s at a load of 5
@pytest.mark.skipif(
    multiprocessing.get_start_method() != "fork", reason="kernels are inherited by fork only"
)
def test_the_second_pools_workers_load_no_kernel_the_first_pools_loaded(tmp_path):
    """The first sweep's workers load kernels (from numba's cache) that the parent's first
    point did not reach; the second sweep's workers load none: the parent loaded them before
    it forked. The two datasets are identical."""
    log = tmp_path / "loads.txt"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    done = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(log)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=True,
    )
    out = json.loads(done.stdout.strip().splitlines()[-1])
    parent = str(out["parent"])
    first, second = log.read_text().split("-- second sweep\n")

    def in_workers(text):
        return [line.split()[1] for line in text.splitlines() if line.split()[0] != parent]

    assert in_workers(first), "no kernel loaded by a worker: the check would be vacuous"
    assert in_workers(second) == []
    assert out["same"]
