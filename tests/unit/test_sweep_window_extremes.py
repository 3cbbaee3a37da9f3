"""The sweep's amplitude and peak speed with the sample grid made in numba.

``summary.window_extremes`` claims :func:`vibroimpact.sweep.summary.amplitude_and_speed` on
``Trajectory.sample(n, t_from)`` (its times up to the run's end), the grid made in the
kernel by the same float64 operations: the same two numbers, exactly, and both are numpy's
extremes of ``Trajectory.state`` there (the reference the sweep's amplitude is defined by).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, summary


@pytest.mark.parametrize(
    "preset,params,x0,periods",
    [
        ("paper-1dof", dict(omega_ratio=0.7), None, 60),
        ("paper-1dof", dict(s=-0.0015), [-0.002], 60),
        ("paper-1dof", dict(s=-0.002), [-0.002], 40),
        ("paper-2dof", dict(omega=0.8), None, 40),
        ("paper-2dof", dict(omega=1.1), None, 40),
    ],
)
def test_window_extremes_are_those_of_the_sampled_states(preset, params, x0, periods):
    """For windows starting on the grid of periods, mid-period, inside the last step and at
    the run's start, 64 and 7 samples a period: amplitude_and_speed's numbers on
    Trajectory.sample's grid, and numpy's max / min of Trajectory.state there, to the bit."""
    model = vi.preset(preset, **params)
    period = model.system().period
    traj = vi.simulate(model, periods * period, x0=x0, options=DEFAULT_OPTIONS)
    n = traj.n_dof
    xcols, vcols = list(range(n)), list(range(n, 2 * n))
    starts = (traj.t_start, (periods - 8) * period, (periods - 7.3) * period, traj.t0[-1])
    for t_from in starts:
        for per in (64, 7):
            got = summary.window_extremes(traj, per, xcols, vcols, t_from)
            t = traj.sample(per, t_from=t_from)
            t = t[t <= traj.t_end]
            empty = np.zeros(0)
            assert got == summary.amplitude_and_speed(traj, t, xcols, vcols, t_from, empty)
            y = np.vstack([traj.state(t), traj.y0[traj.t0 >= t_from]])
            x = y[:, xcols]
            want = (float(np.max(x.max(axis=0) - x.min(axis=0))), float(np.abs(y[:, vcols]).max()))
            assert got == want
