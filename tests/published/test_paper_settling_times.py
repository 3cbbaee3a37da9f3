"""The paper's settling times (section 3.2, fig. 3; section 4, fig. 8) from the default start.

The paper gives no start state; we use the project's default (at rest at x = 0 at t = 0, the
history equal to that rest state). The paper's times are read off plots and printed with 0.1 to
0.5 s resolution, so a reproduced value must lie within 0.5 s. Where a value does not reproduce,
the test pins our number, checked against the reference integrator with its own settling scan.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.reference import reference_simulate

PLOT_READING = 0.5  # [s] resolution of the paper's printed times read from its figures


def reference_settling(model, t_end, mu, n=60001):
    """Independent check: scan |x(t) - x(t-T)| of the reference run on a fine uniform grid."""
    ref = reference_simulate(model.system(), t_end, rtol=1e-11, atol=1e-14)
    t = np.linspace(model.T, t_end, n)
    e = np.abs(ref.evaluate(t)[0] - ref.evaluate(t - model.T)[0])
    out = []
    for i in range(e.shape[1]):
        above = np.nonzero(e[:, i] >= mu)[0]
        out.append(t[above[-1]] if above.size else 0.0)
    return np.array(out), (t[1] - t[0])


def published(key):
    return vi.PUBLISHED[key]["value"]


@pytest.mark.parametrize(
    ("q", "key"),
    [(0.0, "1dof.settling_time.no_loop"), (-0.01, "1dof.settling_time.loop")],
)
def test_1dof_settling_time_reproduces(q, key):
    model = vi.preset("paper-1dof", q=q)
    ts = vi.settling_time(vi.simulate(model, 150.0)).per_dof[0]
    assert ts == pytest.approx(published(key), abs=PLOT_READING)
    ref, dt = reference_settling(model, 150.0, model.mu)
    assert ts == pytest.approx(ref[0], abs=2 * dt)


def test_1dof_loop_settles_sooner():
    no = vi.settling_time(vi.simulate(vi.preset("paper-1dof"), 150.0)).per_dof[0]
    yes = vi.settling_time(vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0)).per_dof[0]
    assert yes < no - 3.0  # the paper: 38 s against 42.5 s


@pytest.mark.parametrize(
    ("q", "keys"),
    [
        (0.0, ("2dof.settling_time.no_loop.m1", "2dof.settling_time.no_loop.m2")),
        (-0.05, (None, "2dof.settling_time.loop.m2")),
    ],
)
def test_2dof_settling_times(q, keys):
    model = vi.preset("paper-2dof", q=q)
    ts = vi.settling_time(vi.simulate(model, 200.0)).per_dof
    ref, dt = reference_settling(model, 200.0, model.mu)
    for i, key in enumerate(keys):
        assert ts[i] == pytest.approx(ref[i], abs=2 * dt)
        if key is not None:
            assert ts[i] == pytest.approx(published(key), abs=PLOT_READING)


def test_2dof_mass1_with_loop_does_not_reproduce_the_paper():
    """The paper reports 68.5 s for mass 1 with q = -0.05; from the default start we get 62.7 s
    (both our engine and the reference agree). The other three 2-DOF times reproduce to 0.2 s
    from the same start, so the start is not the cause; the paper's value may come from a
    different reading of its fig. 8b. Pinned here so a change is noticed, see docs/paper.md."""
    model = vi.preset("paper-2dof", q=-0.05)
    ts = vi.settling_time(vi.simulate(model, 200.0)).per_dof[0]
    ref, dt = reference_settling(model, 200.0, model.mu)
    assert ts == pytest.approx(ref[0], abs=2 * dt)
    assert ts == pytest.approx(62.67, abs=0.05)
    assert abs(ts - published("2dof.settling_time.loop.m1")) > 5.0
