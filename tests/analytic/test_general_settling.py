"""Settling time of a general model's run (issue 12: "settling time" works on it).

The paper's 1-DOF system written as a general model (examples/paper_1dof.toml) runs the same
motion as the built-in model (impacts within 1e-10 s, tests/analytic/test_general_engine.py),
so its settling time by the paper's definition must be the built-in run's: the crossing of mu
is located by Brent's method to 1e-12 s on a difference whose slope is ~mu / (0.1 s), so two
runs whose states agree to ~1e-13 m give times within ~1e-8 s; 1e-6 s leaves a margin.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_settling_time_of_the_paper_model_written_as_a_general_model():
    general = load_general_model(EXAMPLES / "paper_1dof.toml").replace(Q=-0.01)
    built_in = vi.preset("paper-1dof", q=-0.01)
    ref = vi.simulate(built_in, 150.0).settling_time(mu=1e-6)
    got = vi.simulate(general, 150.0).settling_time(mu=1e-6)
    assert got.names == ("x",)
    assert got.per_dof[0] == pytest.approx(ref.per_dof[0], abs=1e-6)
    # the paper's definition at its own mu gives its published ~37.9 s (section 3.2)
    assert ref.per_dof[0] == pytest.approx(37.9, abs=0.05)


def test_a_general_run_without_a_delay_needs_a_period():
    m = GeneralModel.from_dict(
        {
            "model": {
                "type": "general",
                "states": ["x", "v"],
                "parameters": {"mu": 1e-3},
                "rhs": {"x": "v", "v": "-x - 0.5*v"},
            },
            "initial": {"state": {"x": 1.0, "v": 0.0}},
        }
    )
    tr = vi.simulate(m, 40.0)
    with pytest.raises(ValueError, match="delay"):
        tr.settling_time()
    # a damped free oscillation: |x(t) - x(t - P)| decays like exp(-t/4) (zeta = 0.25)
    st = tr.settling_time(period=2 * np.pi)
    assert st.names == ("x", "v") and st.mu == 1e-3
    assert all(s is not None and 10.0 < s < 35.0 for s in st.per_dof)
