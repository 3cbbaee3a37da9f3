"""The closest approach's shortcut: a window whose steps are all monotone or concave.

:func:`vibroimpact.sweep._kernels.gap_idle` claims, without numpy's products, that every step
of the window is, in the numbers numpy's products give :func:`~vibroimpact.sweep._kernels.
gap_prepare`, either not a candidate (a monotone gap) or concave (no minimum): then the
closeness of that stop is skipped (the other stops' closest approach, no near-grazing
flight). These tests hold the claim to numpy's own path (``summary._closest_compiled``'s
products and ``gap_prepare``: no step needs roots and every bound is +inf whenever gap_idle is
True) on the sweeps of the benchmark's kinds and on rows built to sit on numpy's decisions'
margins, where a claim made without the rounding errors' allowance is wrong.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.history import POWER_MATRIX
from vibroimpact.sweep import DEFAULT_OPTIONS, summary
from vibroimpact.sweep import _kernels as k

_IDLE = (summary._IDLE_D, summary._IDLE_DMAX, summary._IDLE_C, summary._IDLE_CMAX)


def _claim(t0, h, y0, F, d, t_from, side):
    return k.gap_idle(t0, h, y0, F, d, t_from, side, *_IDLE, summary._IDLE_SMAX)


def _numpy_idle(t0, h, y0, F, d, t_from, side, position):
    """gap_prepare's verdict on numpy's products: no step needs roots, every bound +inf."""
    rows, stacked = k.gap_rows(t0, h, y0, F, d, t_from)
    g, dg = k.gap_from_power(stacked, stacked @ POWER_MATRIX.T, side, position)
    out = k.gap_prepare(
        rows, g, g @ summary._BERNSTEIN_7.T, dg @ summary._BERNSTEIN_6.T, t0, h, t_from,
        1e-12, summary._BERNSTEIN_5, summary._BERNSTEIN_7, math.inf,
    )  # fmt: skip
    need, bound = out[7], out[8]
    return not need.any() and bool(np.all(bound == np.inf))


SWEEPS = [
    ("paper-1dof", "omega_ratio", np.linspace(0.5, 1.5, 11), None, 120),
    ("paper-1dof", "s", np.linspace(-0.002, 0.0005, 6), [-0.002], 80),
    ("paper-1dof", "q", np.linspace(-0.05, 0.05, 4), None, 100),
    ("paper-2dof", "omega", np.linspace(0.64, 0.96, 4), None, 80),
]


@pytest.mark.parametrize("preset,param,values,x0,periods", SWEEPS)
def test_the_claim_holds_on_sweeps(preset, param, values, x0, periods):
    """The kept window, the run from its start and a window from its middle, every stop: a
    True claim is numpy's path's verdict too; along the forcing frequency the claim is made on
    some windows and not on others (impacting points and points with a minimum of the gap)."""
    model = vi.preset(preset)
    made = refused = 0
    for v in values:
        m = model.replace(**{param: float(v)})
        period = m.system().period
        traj = vi.simulate(m, periods * period, x0=x0, options=DEFAULT_OPTIONS)
        for t_from in ((periods - 32) * period, traj.t_start, periods * period / 2):
            for st in traj.stops:
                args = (traj.t0, traj.h, traj.y0, traj.F, st.dof, float(t_from), float(st.side))
                if _claim(*args):
                    made += 1
                    assert _numpy_idle(*args, float(st.position)), (v, t_from)
                else:
                    refused += 1
    if param == "omega_ratio":
        assert made > 0 and refused > 0


def _row(b, side, y0=1e-3):
    """A one-step run whose gap's derivative has the Bernstein coefficients ``b`` (exactly in
    real arithmetic, through ``D``'s inverse; numpy's products round them)."""
    D = summary._IDLE_D[:, 1:]
    s = np.linalg.solve(D, -side * np.asarray(b, dtype=float))
    F = np.zeros((1, 7, 2))
    F[0, :, 0] = s
    return np.zeros(1), np.ones(1), np.array([[y0, 0.0]]), F


def test_the_claim_holds_on_the_margins():
    """Rows whose derivative's Bernstein coefficients are all of one sign, one of them placed
    at numpy's monotonicity margin 1e-9 max|b| times 1 + eps (eps from 1e-3 down to 1e-12,
    either sign), scaled from 1e-12 to 1e3, both sides of the stop: wherever gap_idle claims
    the window, numpy's path agrees. The rows on the margin are where a claim without the
    rounding's allowance would be wrong (it fails with the allowance removed)."""
    rng = np.random.default_rng(11)
    made = checked = 0
    for _ in range(1500):
        scale = 10.0 ** rng.uniform(-12, 3)
        b = rng.uniform(0.5, 2.0, 7) * scale
        j = rng.integers(7)
        eps = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-12, -3)
        b[j] = 1e-9 * np.max(np.abs(b)) * (1.0 + eps)
        if rng.random() < 0.5:
            b = -b
        side = float(rng.choice([-1.0, 1.0]))
        t0, h, y0, F = _row(b, side)
        args = (t0, h, y0, F, 0, 0.0, side)
        if _claim(*args):
            made += 1
            assert _numpy_idle(*args, 0.0), (b, side)
        checked += 1
    assert made > 100 and checked - made > 100
