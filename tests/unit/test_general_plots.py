"""Figures of a general model's run (issue 12: "plots" work on it).

The curves are checked against the run itself: the drawn points are the trajectory's states at
the drawn times, and at every jump the curve holds both one-sided limits one after the other
(the vertical segment of an impact in the phase plane), which a plot sampled on a grid alone
would miss.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import plot
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def paper_run():
    return vi.simulate(load_general_model(EXAMPLES / "paper_1dof.toml"), 30.0)


def test_the_overview_draws_positions_and_the_phase_plane_with_both_limits(paper_run):
    fig = plot.overview(paper_run)
    ax_t, ax_p = fig.axes[:2]
    assert "paper_1dof" in fig.get_suptitle()
    (x_line,) = [ln for ln in ax_t.get_lines() if ln.get_label() == "x"]
    t, x = x_line.get_xdata(), x_line.get_ydata()
    # the drawn points are the run's states (right limits; the left ones sit at jumps)
    free = ~np.isin(t, paper_run.impacts.t)
    np.testing.assert_array_equal(x[free], paper_run.state(t[free])[:, 0])
    xs, vs = ax_p.get_lines()[0].get_xdata(), ax_p.get_lines()[0].get_ydata()
    s = paper_run.stops[0].position
    for ti, vm, vp in zip(
        paper_run.impacts.t, paper_run.impacts.v_minus, paper_run.impacts.v_plus, strict=True
    ):
        # at the impact: (s, v-) then (s, v+), in the stop's direction (side +1 here)
        k = np.nonzero(np.isclose(vs, vm, rtol=0, atol=1e-15) & np.isclose(xs, s, atol=1e-12))[0]
        assert k.size and np.isclose(vs[k[0] + 1], vp, rtol=0, atol=1e-15), ti
    assert any(ln.get_label() == "stop" for ln in ax_p.get_lines())


def test_a_jump_map_without_a_stop_is_drawn_as_both_limits():
    # x'' = -x; each downward zero crossing halves the velocity (no reversal, no stop)
    m = GeneralModel.from_dict(
        {
            "model": {
                "type": "general",
                "states": ["x", "v"],
                "rhs": {"x": "v", "v": "-x"},
                "events": [
                    {"name": "damp", "surface": "x", "direction": -1, "jump": {"v": "0.5*v"}}
                ],
            },
            "initial": {"state": {"x": 1.0, "v": 0.0}},
        }
    )
    tr = vi.simulate(m, 10.0)
    jumps = [e for e in tr.events if e.kind == "event" and e.y_before != e.y_after]
    assert jumps
    t, y = plot.dense_samples(tr)
    for e in jumps[:5]:
        (k,) = np.nonzero(t == e.t)[0][:1]
        # the event records the kernel's state at the event, the trajectory its interpolant's
        # end: equal to round-off (x = 0 there, so absolute)
        np.testing.assert_allclose(y[k], e.y_before, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(y[k + 1], e.y_after, rtol=1e-14, atol=1e-15)
        assert y[k + 1][1] == pytest.approx(0.5 * y[k][1], rel=1e-14)


def test_states_are_chosen_by_name(paper_run):
    lines = plot.time_history(paper_run, states=["v"])
    assert [ln.get_label() for ln in lines][:1] == ["v"]
    with pytest.raises(vi.ParameterError, match="states"):
        plot.time_history(paper_run, states=["y"])
