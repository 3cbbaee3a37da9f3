"""The analysis of a general model refuses what it cannot analyse, with one clear line."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from vibroimpact import analysis as an
from vibroimpact.errors import NoOrbitError, ParameterError
from vibroimpact.models.general import GeneralModel, load_general_model

ROOT = Path(__file__).resolve().parents[2]
PAPER_1DOF = ROOT / "examples" / "paper_1dof.toml"


def oscillator(v_rhs: str, **extra) -> GeneralModel:
    model = {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"c": 0.1, "A": 0.3, "w": 1.2, "s": 0.4, "R": 0.8},
        "rhs": {"x": "v", "v": v_rhs},
        "events": [{"name": "impact", "surface": "x - s", "direction": 1, "jump": {"v": "-R*v"}}],
        **extra,
    }
    return GeneralModel.from_dict({"model": model, "initial": {"state": {"x": 0.0, "v": 0.0}}})


def one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_a_delay_that_is_not_a_multiple_of_the_period_is_named():
    model = oscillator("-c*v - x + A*cos(w*t) + 0.01*(v - v(t - D))", delays={"D": "3/w"})
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model)
    text = one_line(exc)
    assert "v(t - 3/w)" in text and "not an integer multiple" in text and "2.5" in text


def test_what_an_autonomous_model_cannot_do_is_named():
    """Its orbits need events (the phase condition is t_1 = 0) and an estimate of the period
    for a simulated guess; no delays (they cannot be multiples of an unknown period); no
    continuation, no stroboscopic orbit."""
    model = oscillator("-c*v - x + A")
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model)
    assert "'period'" in one_line(exc) and "estimate" in one_line(exc)
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model, guess={"y": [0.0, 0.0]})
    assert "Poincare section" in one_line(exc)
    delayed = oscillator("-c*v - x + A + 0.01*(v - v(t - D))", delays={"D": "2.0"})
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(delayed, period=5.0)
    assert "autonomous model with delays" in one_line(exc)


def test_no_harmonic_forcing_asks_for_the_period():
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(oscillator("-c*v - x + A*exp(-t)"))
    assert "give period=" in one_line(exc)


def test_a_bad_period_is_named():
    model = oscillator("-c*v - x + A*cos(w*t)")
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model, period=-1.0)
    assert "'period'" in one_line(exc)
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model, period="2*pi/q")
    assert "unknown name 'q'" in one_line(exc)


def test_an_event_that_is_not_transversal_at_the_orbit():
    """The paper's system without the loop, its stop put at the forced response's amplitude.

    The harmonic response x = X cos(w t - phi) touches the stop with zero velocity: the
    shooting converges onto it and the saltation matrix does not exist.
    """
    m = load_general_model(PAPER_1DOF).replace(Q=0.0)
    p = m.parameters()
    w, a2, c, P0 = p["w"], p["a2"], p["c"], p["P0"]
    X = P0 / abs(complex(a2 - w * w, c * w))
    t_max = math.atan2(c * w, a2 - w * w) / w
    guess = {"t": [t_max], "y_minus": [[X, 0.0]], "events": ["impact"]}
    with pytest.raises(NoOrbitError) as exc:
        an.find_general_orbit(m.replace(s=X), guess=guess)
    assert "event 'impact' is not transversal" in one_line(exc)


def test_continuation_of_an_unknown_parameter():
    orbit = an.find_general_orbit(load_general_model(PAPER_1DOF), period="T")
    with pytest.raises(ParameterError) as exc:
        an.continue_general_orbit(orbit, "omega", 3.0)
    assert "'omega'" in one_line(exc) and "a2" in one_line(exc)
    with pytest.raises(ParameterError):
        an.continue_general_orbit(orbit, "w", orbit.model.parameters()["w"])


def test_a_bad_guess_is_named():
    model = load_general_model(PAPER_1DOF)
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(model, guess={"t": [1.0], "y_minus": [[0.0005, 0.01]],
                                            "events": ["bounce"]})  # fmt: skip
    assert "'guess'" in one_line(exc) and "impact" in one_line(exc)


def test_a_bad_simulator_is_named():
    with pytest.raises(ParameterError) as exc:
        an.find_general_orbit(load_general_model(PAPER_1DOF), simulator="jitcdde")
    assert "'simulator'" in one_line(exc) and "'frozen'" in one_line(exc)


def test_a_run_that_chatters_is_not_taken_as_a_guess():
    """A bouncing ball under gravity comes to rest on the floor: no orbit of isolated events."""
    ball = GeneralModel.from_dict({
        "model": {
            "type": "general", "states": ["x", "v"],
            "parameters": {"g": 9.81, "R": 0.5, "A": 0.1, "w": 1.0},
            "rhs": {"x": "v", "v": "-g + A*cos(w*t)"},
            "events": [{"name": "floor", "surface": "-x", "direction": 1, "jump": {"v": "-R*v"},
                        "impact": {"position": "x", "velocity": "v", "stop": "0"}}],
        },
        "initial": {"state": {"x": 1.0, "v": 0.0}},
    })  # fmt: skip
    with pytest.raises(NoOrbitError) as exc:
        an.find_general_orbit(ball, simulator="engine", transient_periods=5)
    one_line(exc)


def test_continuation_of_an_autonomous_orbit_is_refused():
    model = GeneralModel.from_dict({
        "model": {
            "type": "general", "states": ["x", "v"],
            "parameters": {"mu": 1.0, "s": 1.5, "R": 0.8},
            "rhs": {"x": "v", "v": "mu*(1 - x**2)*v - x"},
            "events": [{"name": "wall", "surface": "x - s", "direction": 1,
                        "jump": {"v": "-R*v"}}],
        },
        "initial": {"state": {"x": 0.5, "v": 0.0}},
    })  # fmt: skip
    orbit = an.find_general_orbit(model, period=5.0)
    with pytest.raises(ParameterError) as exc:
        an.continue_general_orbit(orbit, "mu", 2.0)
    assert "autonomous" in one_line(exc)
