"""The loop supervisor (the paper's section 2: on at a disturbance, off once periodic again)."""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi


@pytest.fixture(scope="module")
def kicked():
    """The paper's 1-DOF model under the supervised loop, kicked at t = 100 s, over 200 s."""
    model = vi.preset("paper-1dof", q=-0.01)
    tr = vi.simulate(model, 200.0, loop="supervised", kicks=[vi.Kick(t=100.0, dv=0.005)])
    return model, tr


def test_loop_switches_on_at_start_and_at_the_kick_and_off_in_between(kicked):
    """Loop switches on at start and at the kick and off in between."""
    model, tr = kicked
    li = tr.loop_intervals
    assert li.shape == (2, 2)
    assert li[0, 0] < 0.1  # the start from rest is a disturbance: |x - x(t-T)| > 10 mu at once
    assert 100.0 <= li[1, 0] < 100.1  # on right after the kick
    assert li[0, 1] < 100.0 < li[1, 1] < 200.0


def test_loop_goes_off_only_after_a_full_delay_below_mu(kicked):
    """Loop goes off only after a full delay below mu."""
    model, tr = kicked
    for off in tr.loop_intervals[:, 1]:
        t = np.linspace(off - model.T, off, 400)
        # the window opens at the crossing of mu itself: allow rounding at that one point
        assert np.all(np.abs(tr.delay_difference(t)) <= model.mu * (1 + 1e-9))
        # and it was not yet periodic just before that window
        t_before = np.linspace(off - 2 * model.T, off - model.T, 400)
        assert np.any(np.abs(tr.delay_difference(t_before)) >= model.mu * 0.999)


def test_supervised_run_equals_always_on_run_until_the_loop_goes_off(kicked):
    """Supervised run equals always on run until the loop goes off."""
    model, _ = kicked
    sup = vi.Supervisor(on_threshold=10 * model.mu, off_threshold=model.mu, start_on=True)
    tr = vi.simulate(model, 30.0, loop=sup)
    assert tr.loop_intervals.shape == (1, 2)
    on = vi.simulate(model, 30.0)
    t = np.linspace(0.5, 30.0, 200)
    # same equations while the loop is on: the runs differ only by step placement (~1e-10)
    np.testing.assert_allclose(tr.x(t), on.x(t), atol=1e-9)


def test_kick_changes_velocity_by_dv():
    """Kick changes velocity by dv."""
    model = vi.preset("paper-1dof")
    tr = vi.simulate(model, 20.0, loop="off", kicks=[vi.Kick(t=10.3, dv=0.01)])
    jump = tr.v(10.3, side="right")[0] - tr.v(10.3, side="left")[0]
    assert jump == pytest.approx(0.01, abs=1e-14)
    assert [e.kind for e in tr.events] == ["kick"]
