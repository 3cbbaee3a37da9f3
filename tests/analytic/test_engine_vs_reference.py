"""The fast engine against the slow reference twin (scipy solve_ivp, restarted at each impact,
delayed terms from stored dense outputs): an independent implementation of the same model."""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.reference import reference_simulate

CASES = [
    ("paper-1dof", {}, 60.0),
    ("paper-1dof", {"q": -0.01}, 60.0),
    ("paper-1dof", {"q": -0.05, "p": 0.3}, 60.0),
    ("paper-1dof", {"omega_ratio": 0.8, "q": -0.02, "R": 0.8}, 60.0),
    ("paper-2dof", {}, 120.0),
    ("paper-2dof", {"q": -0.05}, 120.0),
]


@pytest.mark.parametrize(("name", "overrides", "t_end"), CASES)
def test_impacts_and_states_agree_with_reference(name, overrides, t_end):
    model = vi.preset(name, **overrides)
    tr = vi.simulate(model, t_end, rtol=1e-11, atol=1e-14)
    ref = reference_simulate(model.system(), t_end, rtol=1e-11, atol=1e-14)
    assert len(tr.impacts) == ref.n_impacts
    # both integrate to rtol 1e-11; over tens of impacts the local errors add up to ~1e-10 in
    # the impact times (the reference's own spread against rtol 1e-12 is 2e-10): 1e-9 leaves a
    # margin of five while a wrong side of a jump in the history gives errors of 1e-4 or more
    np.testing.assert_allclose(tr.impacts.t, ref.impact_times, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.impacts.v_minus, ref.v_minus, rtol=1e-7, atol=1e-10)
    t = np.linspace(0.0, t_end, 301)
    x_ref, v_ref = ref.evaluate(t)
    np.testing.assert_allclose(tr.x(t), x_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.v(t), v_ref, rtol=0, atol=1e-8)
