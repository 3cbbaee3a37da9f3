"""Bad Python functions for GeneralModel.from_functions: one clear error each (issue 12).

Each error is a FunctionModelError, both a ModelDefinitionError and a ParameterError, whose
one-line message names the function and the problem.
"""

from __future__ import annotations

import math

import pytest

import vibroimpact as vi
from vibroimpact.models.expressions import ModelDefinitionError
from vibroimpact.models.functions import FunctionModelError, log
from vibroimpact.models.general import GeneralModel


def _build(rhs, **kw):
    kw.setdefault("states", ["x", "v"])
    kw.setdefault("parameters", {"k": 1.0})
    return GeneralModel.from_functions(rhs, **kw)


def oscillator(t, y, yd, p):
    return (y.v, -p.k * y.x)


def wrong_keys(t, y, yd, p):
    return {"x": y.v, "w": -p.k * y.x}


def too_few(t, y, yd, p):
    return (y.v,)


def unknown_state(t, y, yd, p):
    return (y.v, -p.k * y.z)


def unknown_parameter(t, y, yd, p):
    return (y.v, -p.m * y.x)


def unknown_delay(t, y, yd, p):
    return (y.v, -p.k * yd.T.x)


def not_finite_at_start(t, y, yd, p):
    return (y.v, log(y.x))


def two_arguments(t, y):
    return (y[1], -y[0])


def branches(t, y, yd, p):
    if y.x > 0:
        return (y.v, -p.k * y.x)
    return (y.v, -2 * p.k * y.x)


def returns_a_comparison(t, y, yd, p):
    return (y.v, y.x > 0)


def uses_floor(t, y, yd, p):
    return (y.v, -p.k * math.floor(y.x))


@pytest.mark.parametrize(
    ("rhs", "kw", "words"),
    [
        (wrong_keys, {}, ["'wrong_keys'", "returns the key 'w', which is not a state"]),
        (too_few, {}, ["'too_few'", "returns 1 values; it must return 2"]),
        (unknown_state, {}, ["'unknown_state'", "uses y.z, which is not declared (x, v)"]),
        (unknown_parameter, {}, ["'unknown_parameter'", "uses p.m, which is not declared (k)"]),
        (unknown_delay, {}, ["'unknown_delay'", "uses yd.T, which is not declared (none)"]),
        (
            not_finite_at_start,
            {},
            ["'not_finite_at_start'", "model.rhs.v (at the start state)", "not a finite"],
        ),
        (two_arguments, {}, ["'two_arguments'", "must take the 4 arguments (t, y, yd, p)"]),
        (branches, {}, ["'branches'", "cannot be traced", "where(condition, a, b)", "numba"]),
        (returns_a_comparison, {}, ["'returns_a_comparison'", "not a number or an expression"]),
        (uses_floor, {}, ["'uses_floor'", "cannot be traced"]),
        ("v", {}, ["must be a function rhs(t, y, yd, p)"]),
    ],
    ids=lambda v: v.__name__ if callable(v) else None,
)
def test_a_bad_function_is_one_clear_parameter_error(rhs, kw, words):
    """The error names the function and the problem, on one line."""
    with pytest.raises(FunctionModelError) as info:
        _build(rhs, **kw)
    message = str(info.value)
    assert isinstance(info.value, vi.ParameterError) and isinstance(
        info.value, ModelDefinitionError
    )
    assert "\n" not in message
    for w in words:
        assert w in message, f"{w!r} not in {message!r}"


def test_a_bad_event_function_names_the_event():
    """A surface that uses a state that is not declared, a jump that returns an unknown key."""
    with pytest.raises(FunctionModelError, match=r"surface function .* of event 'hit'.*y\.z"):
        _build(oscillator, events=[{"name": "hit", "surface": lambda t, y, p: y.z}])
    with pytest.raises(FunctionModelError, match=r"jump function .* of event 'hit'.* key 'u'"):
        _build(
            oscillator,
            events=[{"name": "hit", "surface": "x", "jump": lambda t, y, p: {"u": 0.0}}],
        )
    with pytest.raises(FunctionModelError, match="must take the 3 arguments"):
        _build(oscillator, events=[{"name": "hit", "surface": lambda t, y, yd, p: y.x}])


def test_an_unknown_method_is_refused():
    with pytest.raises(FunctionModelError, match="method: must be 'trace' or 'numba'"):
        _build(oscillator, method="jit")


def returns_three(t, y, yd, p):
    return (y.v, -p.k * y.x, 0.0)


def divides_by_zero_at_start(t, y, yd, p):
    if y.x >= 0.0:
        return (y.v, math.inf)
    return (y.v, -p.k * y.x)


def unknown_state_compiled(t, y, yd, p):
    if y.x > 0.0:
        return (y.v, -p.k * y.z)
    return (y.v, -p.k * y.x)


@pytest.mark.parametrize(
    ("rhs", "words"),
    [
        (returns_three, ["'returns_three'", "returns 3 values; it must return 2"]),
        (divides_by_zero_at_start, ["'divides_by_zero_at_start'", "dv/dt is not finite"]),
        (unknown_state_compiled, ["'unknown_state_compiled'", "numba cannot compile", "z"]),
        (two_arguments, ["'two_arguments'", "must take the 4 arguments"]),
    ],
    ids=lambda v: v.__name__ if callable(v) else None,
)
def test_a_bad_compiled_function_is_one_clear_parameter_error(rhs, words):
    """method="numba": the function is compiled and called at the start when the model is
    built, so a wrong return, a non-finite value or code numba cannot compile is reported
    then, naming the function."""
    with pytest.raises(FunctionModelError) as info:
        _build(rhs, method="numba")
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message, f"{w!r} not in {message!r}"
