"""A sweep point's window of impacts by one kernel (``sweep._kernels.window_impacts``).

``sweep.point._window`` selects the kept window's impacts, their grazing-at-low-speed test and
the extremes of their incoming velocities in one call instead of numpy's expressions
(``np.nonzero(t >= t_window)``, ``x[sel]``, ``np.any((v > 0) & (v < velocity))``,
``np.min(v)``, ``np.max(v, initial=0.0)``). The claim is numpy's values, to the bit (``repr``
of the Python floats, which tells -0.0 from 0.0), wherever the kernel says its extremes are
exact, on tables built to hold what numpy decides differently (NaN, signed zeros,
infinities, unsorted times, empty windows); and the whole summary of runs, with the kernel
and with numpy's expressions, equal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings, point
from vibroimpact.sweep import _kernels as k


def _numpy_window(t, v, dof, stop, t_window, velocity):
    sel = np.nonzero(t >= t_window)[0]
    vm = v[sel]
    near = bool(np.any((vm > 0.0) & (vm < velocity)))
    low = float(np.min(vm)) if vm.size else math.nan
    return sel, t[sel], vm, dof[sel], stop[sel], near, low, float(np.max(vm, initial=0.0))


def test_window_impacts_is_numpy_on_random_tables():
    """4000 random tables of up to 40 impacts (times unsorted in a quarter of them; velocities
    with NaN, 0.0, -0.0, +-inf and values around the grazing velocity): the selection, the
    arrays and the test equal numpy's; the extremes equal numpy's where the kernel says exact
    (no NaN, no zero: most tables), and it says so on every table without them."""
    rng = np.random.default_rng(21)
    velocity = 1e-6
    specials = np.array([np.nan, 0.0, -0.0, np.inf, -np.inf, velocity, 5e-7, -5e-7])
    exact_seen = 0
    for _ in range(4000):
        n = int(rng.integers(0, 41))
        t = np.sort(rng.uniform(0.0, 10.0, n)) if rng.random() < 0.75 else rng.uniform(0, 10, n)
        v = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 1)
        if n and rng.random() < 0.5:
            pick = rng.random(n) < 0.2
            v[pick] = rng.choice(specials, size=int(pick.sum()))
        dof = rng.integers(0, 3, n)
        stop = rng.integers(0, 2, n)
        t_window = float(rng.uniform(-1.0, 11.0))
        want = _numpy_window(t, v, dof, stop, t_window, velocity)
        sel, ts, vs, ds, ss, near, low, high, exact = k.window_impacts(
            t, v, dof, stop, t_window, velocity
        )
        assert np.array_equal(sel, want[0])
        for got, ref in ((ts, want[1]), (vs, want[2]), (ds, want[3]), (ss, want[4])):
            assert np.array_equal(got.view(np.int64), np.asarray(ref).view(np.int64))
        assert near == want[5]
        window = v[sel]
        clean = not np.any(np.isnan(window) | (window == 0.0))
        assert exact == clean
        if exact:
            exact_seen += 1
            low = low if window.size else math.nan
            assert repr(low) == repr(want[6]) and repr(high) == repr(want[7])
    assert exact_seen > 2000


SWEEPS = [
    ("paper-1dof", "omega_ratio", np.linspace(0.5, 1.5, 9), None),
    ("paper-1dof", "s", np.linspace(-0.002, 0.0005, 6), [-0.002]),
    ("paper-2dof", "omega", np.linspace(0.64, 0.96, 3), None),
]


@pytest.mark.parametrize("preset,param,values,x0", SWEEPS)
def test_summary_with_the_kernel_is_the_summary_with_numpy(preset, param, values, x0, monkeypatch):
    """Runs of every kind (period-n, chatter, contact, 2-DOF): each point's summary with the
    window kernel and with numpy's expressions in its place (the window selected by numpy,
    the grazing test and the extremes left to the closeness) has the same ``repr``."""
    settings = SweepSettings(transient_periods=40, periods_kept=16, keep=16, x0=x0)
    model = vi.preset(preset)
    for v in values:
        m = model.replace(**{param: float(v)})
        system = m.system()
        t_end = (settings.transient_periods + settings.window) * system.period
        traj = vi.simulate(m, t_end, x0=x0, options=DEFAULT_OPTIONS)
        fast = point.summarise({"index": 0}, traj, m, settings, system)
        with monkeypatch.context() as mp:
            mp.setattr(point, "_window", _numpy_only)
            slow = point.summarise({"index": 0}, traj, m, settings, system)
        assert repr(fast) == repr(slow), v


def _numpy_only(traj, t_window):
    """The window as the summary selected it before the kernel: numpy's expressions."""
    imp = traj.impacts
    sel = np.nonzero(imp.t >= t_window)[0]
    return (
        sel,
        imp.t[sel],
        imp.v_minus[sel],
        imp.dof[sel].astype(np.int64, copy=False),
        imp.stop[sel].astype(np.int64, copy=False),
        None,
        None,
    )
