"""The history before a general run's start: expressions in t, or a previous run (issue 12)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import vibroimpact as vi
from general_models import BALL, FLIGHT, MODE_SWITCH, model
from vibroimpact.engine.codes import EventKind
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.errors import ParameterError
from vibroimpact.models.general import GeneralModel

RTOL, ATOL = 1e-11, 1e-13


def test_a_run_continued_from_its_trajectory_is_the_single_run():
    """[0, 30] then [30, 60] with history = the first run: the run [0, 60] to 1e-9 s.

    The continuation reads the delayed states from the first run's own interpolants (both
    one-sided limits at its jumps) and schedules the breakpoints its jumps cause after 30;
    it restarts the step size at 30, so its steps differ from the single run's, by errors of
    the tolerance: 1e-9 s is 100 rtol (measured 1e-13). A continuation that lost the history
    (constant before 30) or its breakpoints is off by 1e-4 s and more. It starts in the mode
    the first run ended in.
    """
    m = model(MODE_SWITCH)
    single = vi.simulate(m, 60.0, rtol=RTOL, atol=ATOL)
    first = vi.simulate(m, 30.0, rtol=RTOL, atol=ATOL)
    second = vi.simulate(m, 60.0, t_start=30.0, history=first, rtol=RTOL, atol=ATOL)
    later = [e for e in single.events if e.t > 30.0]
    assert len(second.events) == len(later) > 5
    for a, b in zip(second.events, later, strict=True):
        assert (a.name, a.mode_before, a.mode_after) == (b.name, b.mode_before, b.mode_after)
        assert a.t == pytest.approx(b.t, abs=100 * RTOL)
    assert second.events[0].mode_before == first.info["mode"]
    # before its start the continuation is the first run
    ts = np.linspace(1.0, 29.9, 40)
    np.testing.assert_array_equal(second.state(ts), first.state(ts))


def test_a_history_in_t_against_the_oracle():
    """history = {x = 0.2 sin t, v = 0.2 cos t} before t = 0: the oracle's events to 2e-8 s.

    The engine tabulates the expressions as degree-7 interpolants (to 1e-13 relative, checked
    when they are built); the oracle evaluates them directly. Tolerance as for the mode-
    switching comparison (tests/analytic/test_general_engine.py): 2000 rtol. A history taken
    as constant (the start state) shifts the first events by 1e-3 s and more.
    """
    d = copy.deepcopy(MODE_SWITCH)
    d["initial"]["history"] = {"x": "0.2*sin(t)", "v": "0.2*cos(t)"}
    m = GeneralModel.from_dict(d)
    traj = vi.simulate(m, 40.0, rtol=RTOL, atol=ATOL)
    ref = reference_simulate_general(m, 40.0, rtol=RTOL, atol=ATOL)
    assert len(traj.events) == len(ref.events) > 5
    for e, r in zip(traj.events, ref.events, strict=True):
        assert e.name == r[1] and e.t == pytest.approx(r[0], abs=2000 * RTOL)
    t = -1.3
    np.testing.assert_allclose(
        traj.state(t), [0.2 * math.sin(t), 0.2 * math.cos(t)], rtol=1e-12, atol=1e-14
    )


@pytest.mark.parametrize(
    "kwargs, parameter",
    [
        ({"y0": [1.0, 2.0, 3.0]}, "y0"),
        ({"y0": {"z": 1.0}}, "y0"),
        ({"y0": [float("nan"), 0.0]}, "y0"),
        ({"engine": "fast"}, "engine"),
        ({"x0": [0.0]}, "x0"),
        ({"loop": "off"}, "loop"),
        ({"kicks": [vi.Kick(1.0, 0, 0.0, 1.0)]}, "kicks"),
        ({"history": [0.0, 0.0]}, "history"),
        ({"t_start": 5.0}, "t_end"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, parameter):
    with pytest.raises(ParameterError) as err:
        vi.simulate(model(FLIGHT), 1.0, **kwargs)
    assert err.value.name == parameter


def test_bad_restitution_and_a_foreign_history_are_refused():
    with pytest.raises(ParameterError, match="restitution"):
        vi.simulate(model(BALL, R=1.5), 1.0)
    other = vi.simulate(model(BALL), 0.5)
    with pytest.raises(ParameterError) as err:
        vi.simulate(model(MODE_SWITCH), 2.0, t_start=0.5, history=other)
    assert err.value.name == "history"
    with pytest.raises(ParameterError) as err:
        vi.simulate(model(BALL, R=0.3), 2.0, t_start=1.0, history=other)
    assert err.value.name == "t_start"


def test_the_engine_records_each_user_event_once():
    fired = vi.simulate(model(FLIGHT), 1.0).events
    assert [e.kind for e in fired] == [EventKind.USER]
