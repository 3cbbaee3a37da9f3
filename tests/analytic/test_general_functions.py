"""General models written as Python functions (issue 12), against strings, built-ins and the oracle.

:meth:`GeneralModel.from_functions` traces a function with sympy into the model's expressions
(``method="trace"``) or compiles it with numba as it is (``method="numba"``). Each test here
compares such a model with an independent result: the same model written as strings (another
input path: the text parser), the built-in paper model (another engine path: the system's
matrices), the solve_ivp oracle (another integrator), or a hand-made count.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import vibroimpact as vi
from general_models import MODE_SWITCH, model
from vibroimpact.engine.codes import EventKind
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.functions import cos, where
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: the issue's target for the paper's models written as general models (as in
#: test_general_engine.py::test_paper_models_as_general_models_give_the_built_in_impacts)
PAPER_IMPACT_TIME = 1e-10


def _same_expressions(a: GeneralModel, b: GeneralModel) -> bool:
    """Whether two models' right-hand sides, surfaces and jumps are the same sympy expressions,
    up to the names of the delayed-state symbols (named by their order of appearance in the
    text), matched by (state, delay)."""

    def canonical(e):
        subs = {d.symbol: sp.Symbol(f"{d.state}@{sp.srepr(d.delay)}", real=True) for d in e.delayed}
        return e.expr.xreplace(subs)

    def parts(m):
        out = [canonical(e) for e in m.rhs]
        out += [(md.name, i, canonical(e)) for md in m.modes for i, e in md.rhs]
        out += [canonical(ev.surface) for ev in m.events]
        out += [(i, canonical(e)) for ev in m.events for i, e in ev.jump]
        return out

    return parts(a) == parts(b)


def paper_rhs(t, y, yd, p):
    """Eq. (1) of the paper, mass-normalised, as in examples/paper_1dof.toml."""
    return {
        "x": y.v,
        "v": -p.c * y.v
        - p.a2 * y.x
        + p.P0 * cos(p.w * t)
        + p.S * (y.x - yd.T.x)
        + p.Q * (y.v - yd.T.v),
    }


def _paper_from_functions() -> GeneralModel:
    strings = load_general_model(EXAMPLES / "paper_1dof.toml")
    return GeneralModel.from_functions(
        paper_rhs,
        states=["x", "v"],
        parameters=strings.parameters(),
        delays={"T": "2*pi/w"},
        events=[
            {
                "name": "impact",
                "surface": lambda t, y, p: y.x - p.s,
                "direction": 1,
                "jump": lambda t, y, p: {"v": -p.R * y.v},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            }
        ],
        initial={"x": 0.0, "v": 0.0},
    )


def test_the_paper_model_as_a_function_is_the_string_model_and_the_built_in_one():
    """The linear impact oscillator as a Python function against examples/paper_1dof.toml
    and against the built-in model vi.preset("paper-1dof", q=-0.01), 150 s compiled.

    The traced expressions are the string model's (the same sympy trees up to the names of
    the delayed slots, which set sympy's order of the terms of a sum). For this model the
    generated code then adds the terms in the same order too, so the impacts are bitwise the
    same (in general they agree to rounding: see test_user_functions_docs.py). Against the
    built-in model: 1e-10 s and 1e-10 m/s, the tolerance (and the reasoning) of the string
    model's own test.
    """
    func = _paper_from_functions()
    strings = load_general_model(EXAMPLES / "paper_1dof.toml")
    assert _same_expressions(func, strings)
    a = vi.simulate(func, 150.0, engine="compiled")
    b = vi.simulate(strings, 150.0, engine="compiled")
    built_in = vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0, engine="compiled")
    assert a.info["engine"] == "compiled" and a.status.ok
    assert len(a.impacts) == len(b.impacts) == len(built_in.impacts) > 10
    np.testing.assert_array_equal(a.impacts.t, b.impacts.t)
    np.testing.assert_array_equal(a.impacts.v_minus, b.impacts.v_minus)
    np.testing.assert_allclose(a.impacts.t, built_in.impacts.t, rtol=0, atol=PAPER_IMPACT_TIME)
    np.testing.assert_allclose(
        a.impacts.v_minus, built_in.impacts.v_minus, rtol=0, atol=PAPER_IMPACT_TIME
    )


def test_a_traced_model_changes_parameters_and_round_trips_through_its_definition():
    """replace() gives the string model's replace(); the definition (text) rebuilds the model."""
    func = _paper_from_functions()
    strings = load_general_model(EXAMPLES / "paper_1dof.toml")
    assert _same_expressions(func.replace(R=0.5, w=2.5), strings.replace(R=0.5, w=2.5))
    assert func.replace(R=0.5).parameters()["R"] == 0.5
    again = GeneralModel.from_dict(func.definition(), source=func.source)
    assert again == func


def duffing_rhs(t, y, yd, p):
    """The Duffing impact oscillator of examples/duffing_impact_delay.toml, with math.cos and
    a power: math's functions are swapped for sympy's while tracing."""
    x, v = y
    return (
        v,
        -p.c * v - p.k * x - p.b * x**3 + p.F * math.cos(p.w * t) + p.u * yd.tau.x + p.q * yd.tau.v,
    )


def _duffing_from_functions() -> GeneralModel:
    strings = load_general_model(EXAMPLES / "duffing_impact_delay.toml")
    return GeneralModel.from_functions(
        duffing_rhs,
        states=["x", "v"],
        parameters=strings.parameters(),
        delays={"tau": lambda p: p.td},
        events=[
            {
                "name": "impact",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            }
        ],
        initial={"x": 0.0, "v": 0.3},
        history=lambda t, p: (0.0, 0.0),
    )


def test_a_duffing_function_model_with_delayed_feedback_against_the_oracle():
    """The traced Duffing model through vi.simulate (rtol 1e-12, atol 1e-14) against the
    solve_ivp oracle (its defaults, rtol 1e-11), 60 s.

    The tolerances are those of the string example's test
    (test_examples.py::test_the_examples_through_simulate_give_the_oracles_events: 1e-9 s on
    the event times, 1e-8 on the states at them, with a factor 100 over what was measured); a
    wrong delayed slot, a lost x**3 or the history taken as the start state moves the impacts
    by 1e-4 s and more. The delayed terms are in the text as the parser's x(t - tau).
    """
    m = _duffing_from_functions()
    text = m.definition()["model"]["rhs"]["v"]
    assert "x(t - tau)" in text and "v(t - tau)" in text and "x**3" in text
    assert _same_expressions(m, load_general_model(EXAMPLES / "duffing_impact_delay.toml"))
    ref = reference_simulate_general(m, 60.0)
    traj = vi.simulate(m, 60.0, rtol=1e-12, atol=1e-14)
    user = [ev for ev in traj.events if ev.kind == EventKind.USER]
    assert len(user) == len(ref.events) > 5
    got = np.array([ev.t for ev in user])
    want = np.array([e[0] for e in ref.events])
    assert np.max(np.abs(got - want)) < 1e-9
    for ev, e in zip(user, ref.events, strict=True):
        assert np.max(np.abs(np.array(ev.y_after) - e[5])) < 1e-8


def test_a_mode_switching_function_model_with_numpy_and_where_is_the_string_model():
    """MODE_SWITCH (a delayed term x(t - d), two modes, a non-reversing jump v -> e v) written
    with numpy's cos and a mode right-hand side through where(): the events are bitwise those
    of the string model in which the mode 'high' is written out, and that model's events agree
    with the oracle's (the test of the string model gives the tolerance, 2000 rtol)."""
    defn = MODE_SWITCH["model"]
    strings = model(MODE_SWITCH)

    def rhs(t, y, yd, p):
        return [y.v, -p.k * y.x - p.c * y.v + p.a * yd.d.x + p.F * np.cos(p.w * t)]

    def high(t, y, yd, p):
        # the same law, with a dead-band term that is zero on this run (|x| < 5)
        dead = where(abs(y.x) > 5.0, -(y.x - 5.0), 0.0)
        return {"v": -p.k * y.x - p.c * y.v + p.a * yd[0].x + p.F * np.cos(p.w * t) + dead}

    func = GeneralModel.from_functions(
        rhs,
        states=defn["states"],
        parameters=defn["parameters"],
        delays=defn["delays"],
        modes=defn["modes"],
        mode_rhs={"high": high},
        events=[
            {**defn["events"][0], "jump": lambda t, y, p: (y.x, p.e * y.v)},
            defn["events"][1],
        ],
        initial={"x": 0.0, "v": 0.0},
    )
    assert "where(" in func.definition()["model"]["rhs"]["high"]["v"]
    written_out = dict(MODE_SWITCH, model={**defn, "rhs": func.definition()["model"]["rhs"]})
    a = vi.simulate(func, 60.0, rtol=1e-11, atol=1e-13, engine="compiled")
    b = vi.simulate(model(written_out), 60.0, rtol=1e-11, atol=1e-13, engine="compiled")
    ua = [(e.t, e.name, tuple(e.y_after)) for e in a.events if e.kind == EventKind.USER]
    ub = [(e.t, e.name, tuple(e.y_after)) for e in b.events if e.kind == EventKind.USER]
    assert ua == ub and len(ua) > 20
    ref = reference_simulate_general(strings, 60.0, rtol=1e-11, atol=1e-13)
    assert [n for _, n, _ in ua] == [e[1] for e in ref.events]
    assert np.max(np.abs(np.array([t for t, _, _ in ua]) - [e[0] for e in ref.events])) < 2e-8


# --- method="numba": functions that cannot be traced, compiled as they are ---------------------
SOFT = {"c": 0.05, "k": 1.0, "kc": 24.0, "s": 0.2, "F": 0.3, "w": 1.4, "u": -0.1}


def soft_stop_if(t, y, yd, p):
    """A soft stop beyond x = s with a delayed feedback, the contact force behind a Python if:
    sympy cannot trace it (the comparison of a symbol has no truth value)."""
    x, v = y
    force = -p.c * v - p.k * x + p.F * math.cos(p.w * t) + p.u * yd.tau.x
    if x > p.s:
        force -= p.kc * (x - p.s)
    return (v, force)


def soft_stop_where(t, y, yd, p):
    """The same law written with where(): traceable."""
    contact = where(y.x > p.s, p.kc * (y.x - p.s), 0.0)
    return (y.v, -p.c * y.v - p.k * y.x + p.F * cos(p.w * t) + p.u * yd.tau.x - contact)


_SOFT_EVENTS = [{"name": "touch", "surface": "x - s", "direction": 1}]


def _soft(fn, method):
    return GeneralModel.from_functions(
        fn, states=["x", "v"], parameters=SOFT, delays={"tau": 0.7}, events=_SOFT_EVENTS,
        method=method,
    )  # fmt: skip


def test_an_untraceable_function_is_refused_by_the_trace_and_runs_compiled_by_numba():
    """The soft stop with a Python if: method="trace" refuses it, method="numba" runs it.

    Against the oracle (solve_ivp DOP853 on the same Python function, rtol 1e-12, atol 1e-14)
    and against the where() version traced into expressions (another input path, run by the
    same compiled engine), 40 s, rtol 1e-12: the contact force is a kink of the right-hand
    side that neither integrator locates, which costs accuracy at each crossing: the oracle's
    own event times move by 8e-9 s between rtol 1e-11 and 1e-12, so the oracle at 1e-12 is
    itself no closer than that: the compiled run agrees with it to 1.4e-9 s (measured, with the
    step after a clipped step taken at the controller's proposal; 5e-11 s with the earlier
    policy, 1.9e-9 and 2.5e-9 s with it at rtol 1e-13 and 1e-14: a coincidence of one
    setting), within that spread; 2e-8 s is the spread's bound (8e-9) with a factor 2.5. The where()
    version steps elsewhere (other arithmetic, other step sizes), so it meets the kinks at
    other points of its steps: it agrees with the oracle to 1.5e-9 s (measured), within the
    oracle's own spread; 2e-8 s is that spread's bound (8e-9) with a factor 2.5. The contact
    force left out or applied on the wrong side moves the events by 1e-2 s. The Python twin
    calls the plain function: it agrees with the compiled run to 1e-12 s (measured: bitwise).
    """
    with pytest.raises(vi.ParameterError, match="cannot be traced.*method='numba'"):
        _soft(soft_stop_if, "trace")
    m = _soft(soft_stop_if, "numba")
    rtol, atol = 1e-12, 1e-14
    ref = reference_simulate_general(m, 40.0, rtol=rtol, atol=atol)
    a = vi.simulate(m, 40.0, rtol=rtol, atol=atol, engine="compiled")
    b = vi.simulate(m, 40.0, rtol=rtol, atol=atol, engine="python")
    c = vi.simulate(_soft(soft_stop_where, "trace"), 40.0, rtol=rtol, atol=atol)
    assert a.info["engine"] == "compiled" and b.info["engine"] == "python"

    def times(traj):
        return np.array([e.t for e in traj.events if e.kind == EventKind.USER])

    want = np.array([e[0] for e in ref.events])
    assert len(want) > 5 and len(times(a)) == len(times(b)) == len(times(c)) == len(want)
    assert np.max(np.abs(times(a) - want)) < 2e-8
    assert np.max(np.abs(times(c) - want)) < 2e-8
    assert np.max(np.abs(times(a) - times(b))) < 1e-12
    ts = np.linspace(0.0, 40.0, 81)
    np.testing.assert_allclose(a.state(ts), c.state(ts), rtol=0, atol=1e-8)


def paper_rhs_tuple(t, y, yd, p):
    """paper_rhs returning a tuple (numba compiles it in ~1 s, the dict return in ~8 s)."""
    x, v = y
    loop = p.S * (x - yd.T.x) + p.Q * (v - yd.T.v)
    return (v, -p.c * v - p.a2 * x + p.P0 * cos(p.w * t) + loop)


def _compiled_paper(rhs=paper_rhs_tuple) -> tuple[GeneralModel, GeneralModel]:
    strings = load_general_model(EXAMPLES / "paper_1dof.toml")
    m = GeneralModel.from_functions(
        rhs,
        states=["x", "v"],
        parameters=strings.parameters(),
        delays={"T": "2*pi/w"},
        events=strings.definition()["model"]["events"],
        method="numba",
    )
    return m, strings


def test_a_compiled_paper_model_gives_the_string_models_impacts():
    """The paper model's function compiled by numba against the string model, impacts over
    150 s: 1e-10 s and m/s (the compiled function rounds as numba does, the string model as
    its printed expression: the rounding is carried by a contracting orbit, as in the
    built-in comparison; measured 6.5e-13 s)."""
    m, strings = _compiled_paper()
    a = vi.simulate(m, 150.0, engine="compiled")
    b = vi.simulate(strings, 150.0, engine="compiled")
    assert a.info["engine"] == "compiled"
    assert len(a.impacts) == len(b.impacts) > 10
    np.testing.assert_allclose(a.impacts.t, b.impacts.t, rtol=0, atol=PAPER_IMPACT_TIME)
    np.testing.assert_allclose(a.impacts.v_minus, b.impacts.v_minus, rtol=0, atol=1e-10)
    changed = m.replace(R=0.5)
    assert changed.parameters()["R"] == 0.5 and changed.functions.rhs is paper_rhs_tuple


@pytest.mark.slow
def test_a_compiled_paper_model_gives_the_string_models_orbit_multipliers_and_spectrum():
    """The compiled paper model (its function returning a dict by state name) against the
    string model. The period-1 orbit found by shooting and its Floquet multipliers: the analysis
    differentiates the compiled function by central differences (step 6e-6 relative:
    truncation ~4e-11, rounding ~4e-11 relative), so the multipliers agree to 1e-8 with the
    string model's, which are symbolic. The delayed spectrum's rate (it needs the derivatives
    by the delayed states too, by the same differences, N = 16): measured 8e-14 from the
    string model's, 1e-9 allowed. (~20 s: numba compiles the dict, and the differences call
    the Python function.)"""
    import vibroimpact.analysis as an

    m, strings = _compiled_paper(paper_rhs)
    orbit = an.find_general_orbit(m, period="T")
    want = an.find_general_orbit(strings, period="T")
    assert orbit.t[0] == pytest.approx(want.t[0], abs=1e-10)
    np.testing.assert_allclose(
        np.sort_complex(orbit.multipliers), np.sort_complex(want.multipliers), atol=1e-8
    )
    rate = an.general_delayed_spectrum(orbit, N=16, estimate_error=False).rate
    assert rate == pytest.approx(
        an.general_delayed_spectrum(want, N=16, estimate_error=False).rate, abs=1e-9
    )


def test_a_compiled_model_cannot_be_saved_and_says_so(tmp_path):
    """No file can rebuild a compiled function: definition() and vi.save raise, naming it."""
    m = _soft(soft_stop_if, "numba")
    with pytest.raises(vi.ParameterError, match="'soft_stop_if'.*no file can store"):
        m.definition()
    traj = vi.simulate(m, 2.0)
    with pytest.raises(vi.ParameterError, match="no file can store"):
        vi.save(traj, tmp_path / "run.nc")
