"""The general-model oracle (issue 12) against closed forms and the built-in engine.

Tolerances: the oracle runs DOP853 at rtol 1e-11, atol 1e-13 with events refined to 1e-14 s;
event times then carry errors ~1e-10 relative over tens of events (error growth through the
impacts), so 1e-8 s is a safe bound that still catches any wrong jump, direction or delay
(each of those moves event times by >= 1e-4 s in these cases).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _model(rhs, events=(), parameters=None, initial=None, delays=None, history=None, modes=None):
    m = {"type": "general", "states": ["x", "v"], "parameters": parameters or {}, "rhs": rhs}
    if delays:
        m["delays"] = delays
    if modes:
        m["modes"] = modes
    m["events"] = list(events)
    init = {"state": initial or {"x": 0.0, "v": 0.0}}
    if history:
        init["history"] = history
    return GeneralModel.from_dict({"model": m, "initial": init})


def test_paper_1dof_as_a_general_model_gives_the_built_in_impacts():
    """examples/paper_1dof.toml vs the built-in compiled engine (rtol 1e-12), 60 s: 1e-8 s."""
    general = load_general_model(EXAMPLES / "paper_1dof.toml")
    ref = reference_simulate_general(general, 60.0)
    built_in = vi.simulate(vi.preset("paper-1dof", q=-0.01), 60.0, rtol=1e-12, atol=1e-14)
    t = np.array([e[0] for e in ref.events])
    assert len(t) == len(built_in.impacts.t) > 20
    assert np.max(np.abs(t - built_in.impacts.t)) < 1e-8
    v_plus = np.array([e[5][1] for e in ref.events])
    assert np.max(np.abs(v_plus - built_in.impacts.v_plus)) < 1e-8


def test_bouncing_ball_event_times_form_the_geometric_series():
    """x' = v, v' = -g; x crossing 0 downwards, v -> -e v.

    Closed form: t_n = t_1 + 2 v_1 e (1 - e^(n-1)) / (g (1 - e)).
    """
    g, e, h = 9.81, 0.7, 1.0
    m = _model(
        {"x": "v", "v": "-g"},
        [{"name": "floor", "surface": "x", "direction": -1, "jump": {"v": "-e*v"}}],
        parameters={"g": g, "e": e},
        initial={"x": h, "v": 0.0},
    )
    ref = reference_simulate_general(m, 3.0)
    t1, v1 = math.sqrt(2 * h / g), math.sqrt(2 * g * h)
    want = [t1 + 2 * v1 * e * (1 - e**k) / (g * (1 - e)) for k in range(len(ref.events))]
    assert len(ref.events) >= 6
    assert np.max(np.abs(np.array([ev[0] for ev in ref.events]) - want)) < 1e-9
    assert all(ev[5][1] == pytest.approx(-e * ev[4][1], rel=1e-15) for ev in ref.events)


def test_an_elastic_duffing_impact_oscillator_keeps_its_energy_through_impacts():
    """Undamped, unforced Duffing with a stop and R = 1: E = v^2/2 + a x^2/2 + b x^4/4 is kept."""
    a, b, s = 4.0, 20.0, 0.3
    m = _model(
        {"x": "v", "v": "-a*x - b*x**3"},
        [
            {
                "name": "impact",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            }
        ],
        parameters={"a": a, "b": b, "s": s},
        initial={"x": 0.0, "v": 1.5},
    )
    ref = reference_simulate_general(m, 20.0)
    energy = lambda y: 0.5 * y[1] ** 2 + 0.5 * a * y[0] ** 2 + 0.25 * b * y[0] ** 4  # noqa: E731
    e0 = energy(np.array([0.0, 1.5]))
    assert len(ref.events) > 5
    for _, _, _, _, before, after in ref.events:
        assert energy(before) == pytest.approx(e0, rel=1e-9)
        assert energy(after) == pytest.approx(e0, rel=1e-9)
        assert before[0] == pytest.approx(s, abs=1e-12)


def test_a_delay_history_and_a_terminal_event_against_the_method_of_steps_by_hand():
    """x' = -x(t - 1), history x = 1: x = 1 - t on [0, 1], 1 - t + (t-1)^2/2 on [1, 2].

    The terminal event x = 0 downwards then fires at t = 1 exactly; without it, the state at
    t = 1.5 and t = 2 follows the closed form (to 1e-10).
    """
    rhs = {"x": "-x(t - tau)", "v": "0"}
    m = _model(rhs, parameters={"tau": 1.0}, initial={"x": 1.0}, history={"x": "1", "v": "0"})
    ref = reference_simulate_general(m, 2.0)
    for t in (0.5, 1.5, 2.0):
        want = 1 - t + (max(t - 1, 0.0) ** 2) / 2
        assert ref.state(t, side="left")[0] == pytest.approx(want, abs=1e-10)
    stop = _model(
        rhs,
        [{"name": "zero", "surface": "x", "direction": -1, "terminal": True}],
        parameters={"tau": 1.0},
        initial={"x": 1.0},
    )
    r = reference_simulate_general(stop, 2.0)
    assert r.terminal == "zero" and r.t_end == pytest.approx(1.0, abs=1e-12)


def test_a_mode_switch_with_a_non_reversing_jump_and_a_delayed_term():
    """Two modes. 'up': x' = v, v' = -1 + 0.5 x(t - 0.3); it switches to 'down' when v falls
    through 0 (jump v -> 0.5 v: a scaling, no reversal). 'down': v' = -1 (no delayed term);
    it switches back when x crosses 0 downwards (v -> -0.8 v). Checked: the mode sequence,
    each jump as written, and the fall in 'down' from the apex (x_a, v = 0) lasting
    sqrt(2 x_a) (free fall, closed form)."""
    apex = {"name": "apex", "surface": "v", "direction": -1, "modes": ["up"]}
    apex.update(jump={"v": "0.5*v"}, mode="down")
    floor = {"name": "floor", "surface": "x", "direction": -1, "modes": ["down"]}
    floor.update(jump={"v": "-0.8*v"}, mode="up")
    m = _model(
        {"x": "v", "v": "-1 + 0.5*x(t - 0.3)", "down": {"v": "-1"}},
        [apex, floor],
        modes={"up": {}, "down": {}},
        initial={"x": 0.0, "v": 1.0},
    )
    ref = reference_simulate_general(m, 6.0)
    names = [e[1] for e in ref.events]
    assert len(names) >= 6 and names[:6] == ["apex", "floor"] * 3
    for _, name, before_mode, after_mode, before, after in ref.events:
        if name == "apex":
            assert (before_mode, after_mode) == ("up", "down")
            assert before[1] == pytest.approx(0.0, abs=1e-10) and after[1] == 0.5 * before[1]
        else:
            assert (before_mode, after_mode) == ("down", "up") and after[1] == -0.8 * before[1]
    for first, second in zip(ref.events[0::2], ref.events[1::2], strict=False):
        assert second[0] - first[0] == pytest.approx(math.sqrt(2 * first[4][0]), abs=1e-9)


def test_paper_2dof_as_a_general_model_gives_the_built_in_impacts():
    """examples/paper_2dof.toml vs the built-in compiled engine (rtol 1e-12), 100 s: 1e-8 s."""
    general = load_general_model(EXAMPLES / "paper_2dof.toml")
    ref = reference_simulate_general(general, 100.0)
    built_in = vi.simulate(vi.preset("paper-2dof", q=-0.05), 100.0, rtol=1e-12, atol=1e-14)
    t = np.array([e[0] for e in ref.events])
    assert len(t) == len(built_in.impacts.t) > 5
    assert np.max(np.abs(t - built_in.impacts.t)) < 1e-8
    v_plus = np.array([e[5][3] for e in ref.events])
    assert np.max(np.abs(v_plus - built_in.impacts.v_plus)) < 1e-8


def test_the_oracle_passes_impacts_within_round_off_of_a_breakpoint():
    """100 periods of the paper's orbit (T = P): impacts fall within 1e-11 s of t_j + T.

    The piece between such a breakpoint and the impact is shorter than the delayed lookup's
    round-off window; the oracle raised IndexError at t ~ 92 s here before it read the piece
    after the past jump. Against the built-in engine at rtol 1e-10 as in the test above (the
    default tolerances of both: 1e-8 s over 100 impacts).
    """
    general = load_general_model(EXAMPLES / "paper_1dof.toml")
    T = general.delay_values()["T"]
    ref = reference_simulate_general(general, 100 * T, rtol=1e-10, atol=1e-12)
    built_in = vi.simulate(vi.preset("paper-1dof", q=-0.01), 100 * T, rtol=1e-12, atol=1e-14)
    t = np.array([e[0] for e in ref.events])
    assert ref.t_end == 100 * T and len(t) == len(built_in.impacts.t) > 90
    assert np.max(np.abs(t - built_in.impacts.t)) < 1e-8
