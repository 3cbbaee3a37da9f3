"""A Trajectory evaluated at one time (a float) gives the bits of the array evaluation.

``Trajectory.x`` and ``Trajectory.state`` evaluate a scalar float time on Python floats
(``Trajectory._dense_at``) instead of numpy's arrays of one element. The array path
(``dense_columns``, the times given as an array) is the independent second computation: both
must agree to the bit (tolerance zero: the same IEEE operations in the same order) at every
kind of time: the step boundaries (also of steps shorter than the boundary tolerance, where
the side decides the step) and impact times on both sides, times within the boundary
tolerance of them, the start, the constant history before it, a tabulated history (an orbit's
past) before it, and the end; and it must raise as the array path does after the end.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import SolverOptions
from vibroimpact.analysis import find_periodic_orbit


def _times(tr, short_only: bool = False) -> np.ndarray:
    rng = np.random.default_rng(7)
    t0, h = tr.t0, tr.h
    if short_only:  # the steps shorter than the boundary tolerance, where the side decides
        short = np.nonzero(h < 4e-15 * np.maximum(1.0, np.abs(t0)))[0]
        assert short.size, "the run has no step shorter than the tolerance"
        pick = np.unique(np.concatenate([short - 1, short, short + 1]))
        t0, h = t0[pick], h[pick]
    bounds = np.concatenate([t0, t0 + h] + ([] if short_only else [np.asarray(tr.impacts.t)]))
    near = np.concatenate([np.nextafter(bounds, -np.inf), np.nextafter(bounds, np.inf)])
    eps = 4e-15 * np.maximum(1.0, np.abs(bounds))
    within = np.concatenate([bounds - 0.5 * eps, bounds + 0.5 * eps, bounds + 2 * eps])
    spread = rng.uniform(tr.t_start - 2.0, tr.t_end, 400)
    ends = np.array([tr.t_start, tr.t_end, -0.0, 0.0, tr.t_start - 1.0])
    tt = np.concatenate([bounds, near, within] + ([] if short_only else [spread, ends]))
    return tt[tt <= tr.t_end]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def runs():
    m2 = vi.preset("paper-2dof", q=-0.05)
    m1 = vi.preset("paper-1dof", q=-0.01)
    orbit = find_periodic_orbit(m1)
    return [
        vi.simulate(m2, 40.0, rtol=1e-8, atol=1e-11),
        vi.simulate(m1, 30.0, rtol=1e-8, atol=1e-11, t_start=3.0),
        vi.simulate(m1, 20.0, history=orbit, kicks=(vi.Kick(t=7.5, dv=0.01),)),
        # without adaptive breakpoints: steps shorter than the tolerance next to impacts
        vi.simulate(m1, 150.0, options=SolverOptions(adaptive_breakpoints=False)),
    ]


@pytest.mark.parametrize("which", [0, 1, 2, 3])
@pytest.mark.parametrize("side", ["right", "left"])
def test_scalar_evaluation_is_the_array_evaluation(runs, which, side):
    """x(t) and state(t) at a float t: the bits of the same call with t in an array."""
    tr = runs[which]
    for t in _times(tr, short_only=which == 3):
        for scalar in (float(t), np.float64(t)):
            for f in (tr.x, tr.state):
                got = f(scalar, side)
                want = f(np.array([t]), side)[0]
                assert _same(got, want), (f.__name__, side, repr(t))


def test_scalar_after_the_end_raises(runs):
    """A float time after the end raises as the array path does; NaN gives NaN as it does."""
    tr = runs[0]
    with pytest.raises(ValueError, match="after the end"):
        tr.x(tr.t_end + 1.0)
    got = tr.state(float("nan"))
    want = tr.state(np.array([np.nan]))[0]
    assert _same(got, want)
