"""Engine failures met once, kept from coming back.

1. A breakpoint t_jump + j T closer than the rounding tolerance to the next scheduled time was
   popped as reached while the history still jumped after it: the step straddled the jump and
   was rejected forever (an endless loop; found starting a run on a periodic orbit).
2. A scheduled time closer than t_min was taken as reached, but its clipped length stayed the
   next step proposal: the following step underflowed (STEP_UNDERFLOW once the run had settled
   on the T-periodic orbit, where impacts and breakpoints nearly coincide).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import find_periodic_orbit


@pytest.mark.parametrize("engine", ["compiled", "python"])
@pytest.mark.parametrize("q", [-0.01, -0.05])
def test_long_runs_on_the_settled_orbit_finish(engine, q):
    tr = vi.simulate(vi.preset("paper-1dof", q=q), 300.0, rtol=1e-9, engine=engine)
    assert tr.status is vi.Status.SUCCESS, tr.message
    assert tr.t_end == 300.0


def test_run_started_on_the_orbit_with_a_kick_finishes():
    model = vi.preset("paper-2dof", q=-0.05)
    orb = find_periodic_orbit(model)
    t0 = orb.t[0] + 3 * orb.period
    y = orb.y_plus[0].copy()
    y[3] += 1e-6
    tr = vi.simulate(
        model,
        t0 + 25 * orb.period,
        t_start=t0,
        history=orb,
        x0=y[:2],
        v0=y[2:],
        rtol=1e-13,
        atol=1e-16,
    )
    assert tr.status is vi.Status.SUCCESS, tr.message
    # and it converges back to the orbit
    assert abs(tr.impacts.v_minus[-1] - orb.v_minus[0]) < 1e-10
    assert np.all(np.diff(tr.impacts.t) > 0)
