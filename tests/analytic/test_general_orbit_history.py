"""A periodic orbit as the history of a general run (issue 12: "The history before the start:
constant, or given by expressions in t, or a previous run / orbit").

Started on an orbit with the orbit itself as its past, a run has no transient: its events are
the orbit's event times shifted by whole periods, to the accuracy of the orbit (shooting at
rtol 1e-12, collocation at N = 16: ~1e-11 s) and of the run (rtol 1e-12 over 20 periods:
~1e-10 s); 1e-8 s bounds both. The same run from the model's constant history starts
1e-5 s and more off the orbit (2e-4 s on the paper case; checked, so the test can tell the
two histories apart).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis.general import find_dde_orbit, find_general_orbit
from vibroimpact.models.general import load_general_model

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_general_dde_orbits import loop_duffing  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _event_times(run):
    return np.array([e.t for e in run.events if e.kind == "event"])


def _orbit_times(orbit, t0, t1):
    P = float(orbit.period)
    out = [t + m * P for t in np.asarray(orbit.t) for m in range(-2, int((t1 - t0) / P) + 3)]
    return np.array(sorted(t for t in out if t0 < t < t1))


@pytest.mark.parametrize(
    "build, find",
    [
        (lambda: load_general_model(EXAMPLES / "paper_1dof.toml"), find_general_orbit),
        (lambda: loop_duffing(0.3, Q=-0.05), lambda m: find_dde_orbit(m, N=16)),
    ],
    ids=["paper-1dof shooting orbit", "duffing tau = 0.3 P collocation orbit"],
)
def test_a_run_started_on_its_orbit_stays_on_it(build, find):
    model = build()
    orbit = find(model)
    P = float(orbit.period)
    t0 = float(np.asarray(orbit.t)[0]) + 0.25 * P
    run = vi.simulate(model, t0 + 20 * P, t_start=t0, history=orbit, rtol=1e-12, atol=1e-14)
    got, want = _event_times(run), _orbit_times(orbit, t0, t0 + 20 * P)
    assert run.status.ok and len(got) == len(want) >= 20
    assert np.max(np.abs(got - want)) < 1e-8
    np.testing.assert_allclose(run.state(t0), orbit.state(t0), rtol=0, atol=1e-12)
    # the model's own (constant) history from the same start state is visibly off the orbit
    cold = vi.simulate(model, t0 + 20 * P, t_start=t0, y0=orbit.state(t0), rtol=1e-12)
    cold_t = _event_times(cold)
    assert len(cold_t) != len(want) or np.max(np.abs(cold_t - want)) > 1e-5


def test_an_orbit_of_another_model_is_refused():
    orbit = find_general_orbit(load_general_model(EXAMPLES / "paper_1dof.toml"))
    other = load_general_model(EXAMPLES / "soft_stop.toml").replace(s=0.3)
    with pytest.raises(vi.ParameterError, match="history"):
        vi.simulate(other, 10.0, history=orbit)
