"""The steps' starts that the sweep's extremes count: exactly those with ``t0 >= t_from``.

:func:`vibroimpact.sweep._kernels.extremes` counts the rows of ``y0`` whose step starts at or
after ``t_from`` (``amplitude_and_speed``'s ``traj.y0[traj.t0 >= t_from]``), found by a
bisection of the ascending ``t0`` instead of a test of every step. With no sample times, its
extremes are those of these rows alone: numpy's over the boolean mask, to the bit, at windows
starting exactly on a step's start, between two starts, before the first and after the last,
with the row at the window's start, or the one just before it, made the largest and the
smallest value (a selection one row too short or too long gives another answer).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS
from vibroimpact.sweep import _kernels as k


def _want(t0, y0, xcols, vcols, t_from):
    """numpy's extremes of the rows ``t0 >= t_from`` (-inf / inf / -inf for none)."""
    y = y0[t0 >= t_from]
    x = y[:, xcols]
    return (
        np.max(x, axis=0, initial=-np.inf),
        np.min(x, axis=0, initial=np.inf),
        float(np.max(np.abs(y[:, vcols]), initial=-np.inf)),
    )


@pytest.mark.parametrize("preset", ["paper-1dof", "paper-2dof"])
def test_the_counted_starts_are_those_at_or_after_the_window(preset):
    """Every window start kind, each with the boundary rows made extreme in turn: the same
    maxima, minima and largest |v| as numpy's over ``t0 >= t_from`` (exact equality)."""
    model = vi.preset(preset)
    traj = vi.simulate(model, 20 * model.system().period, options=DEFAULT_OPTIONS)
    t0, h, F = traj.t0, traj.h, traj.F
    n = traj.n_dof
    xcols, vcols = np.arange(n), np.arange(n, 2 * n)
    none = np.zeros(0)
    rng = np.random.default_rng(3)
    js = [0, 1, t0.size // 2, t0.size - 1, *rng.integers(1, t0.size - 1, 6)]
    checked = 0
    for j in js:
        mid = 0.5 * (t0[j] + t0[min(j + 1, t0.size - 1)])
        for t_from in (t0[j], mid, t0[0] - 1.0, t0[-1] + 1.0):
            for row in (j, j - 1):
                for sign in (1.0, -1.0):
                    y0 = np.array(traj.y0)
                    if 0 <= row:
                        y0[row, :] = sign * 1e3  # the largest (or smallest) of every column
                    got = k.extremes(t0, h, y0, F, xcols, vcols, none, float(t_from))
                    want = _want(t0, y0, xcols, vcols, t_from)
                    assert got[3]
                    assert np.array_equal(got[0], want[0]), (j, t_from, row)
                    assert np.array_equal(got[1], want[1]), (j, t_from, row)
                    assert got[2] == want[2], (j, t_from, row)
                    checked += 1
    assert checked > 100
