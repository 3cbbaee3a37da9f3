"""A pooled sweep returns without waiting for its workers' exits, and collects them later.

A worker leaves once it has sent its last result; its exit (the kernel's teardown of its copy
of the parent's memory) takes as long as what the parent does after the last result. The
sweep does not wait for it (``backends.reap_workers``); the next pool's start, or
``backends.join_workers``, collects the workers still exiting.
"""

from __future__ import annotations

import multiprocessing
import time

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import SweepSettings
from vibroimpact.sweep import backends as sweep_backends

SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False)
VALUES = np.linspace(0.95, 1.03, 6)

forked = pytest.mark.skipif(
    multiprocessing.get_start_method() != "fork",
    reason="the slow exit reaches the workers only by fork",
)


@forked
def test_the_sweep_returns_before_its_workers_have_exited(monkeypatch):
    """Workers that linger 1.5 s after their last result (a stand-in for a slow exit): the
    sweep returns with the serial dataset while they are still there, and they are collected
    by join_workers and by the next pool's start (no worker left after it). Fails when the
    sweep joins its workers before it returns (the lingering workers are gone by then)."""
    model = vi.preset("paper-1dof")
    serial = vi.sweep(model, "omega_ratio", VALUES, workers=1, **FAST)
    real = sweep_backends._worker_main

    def lingering(conn):
        real(conn)
        time.sleep(1.5)

    before = {p.pid for p in multiprocessing.active_children()}
    monkeypatch.setattr(sweep_backends, "_worker_main", lingering)
    pooled = vi.sweep(model, "omega_ratio", VALUES, workers=2, **FAST)
    lingered = [p for p in multiprocessing.active_children() if p.pid not in before]
    monkeypatch.setattr(sweep_backends, "_worker_main", real)
    xr.testing.assert_identical(pooled, serial)
    assert len(lingered) == 2
    again = vi.sweep(model, "omega_ratio", VALUES, workers=2, **FAST)  # joins them first
    assert not any(p.is_alive() for p in lingered)
    xr.testing.assert_identical(again, serial)
    sweep_backends.join_workers()
    assert not [p for p in multiprocessing.active_children() if p.pid not in before]
