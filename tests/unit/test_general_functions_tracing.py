"""Tracing Python functions into a general model's expressions (issue 12): what it reads.

Each function below is traced (sympy symbols in, an expression out, printed as the model's
text and parsed back), then the model's generated Python code (the Python twin's right-hand
side) is evaluated at a few states and compared with the plain function called on numbers:
two independent evaluations of the same law. They may round the same operations in another
order (sympy sorts the terms of sums and products), and nothing else: a few ulp of the
largest term (|terms| < 6 here, ulp 8.9e-16), so 1e-15 relative and 1e-14 absolute.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import pytest

from vibroimpact.engine.usercode import compile_model
from vibroimpact.models import functions as vf
from vibroimpact.models.general import GeneralModel

STATES = ("x", "v")
PARAMS = {"a": 0.7, "b": -1.3, "e": 2.5}
Y = namedtuple("Y", STATES)
P = namedtuple("P", list(PARAMS))
YD = namedtuple("YD", ["T"])


def f_trig(t, y, yd, p):
    return (
        vf.sin(y.x) + vf.cos(p.a * t) - vf.tan(y.v / 3),
        vf.asin(y.x / 4) + vf.acos(y.v / 5) + vf.atan(y.x) + vf.atan2(y.v, p.e),
    )


def f_hyperbolic_and_powers(t, y, yd, p):
    return (
        vf.sinh(y.x) * vf.cosh(y.v) + vf.tanh(p.b * y.x) + y.x**3 - y.v**-2,
        vf.exp(-p.a * t) * vf.log(p.e) + vf.sqrt(abs(y.x)) + y.v ** (1 / 3) + (y.x + 1) ** 0.5,
    )


def f_kinks(t, y, yd, p):
    return (
        vf.abs(y.v) + vf.minimum(y.x, p.a) + max(y.v, p.b, 0.0),
        vf.where(y.x > p.a, y.v, vf.where(y.x <= -p.a, -y.v, 0.25 * y.v)) + min(y.x, y.v),
    )


def f_math_and_numpy(t, y, yd, p):
    return (
        math.cos(y.x) * np.exp(y.v) + math.pi * p.e + math.e + np.sin(np.pi * t),
        np.tanh(y.v) + math.fabs(y.x) + np.absolute(y.v) + np.arctan2(y.x, 2.0),
    )


def f_delayed_and_numbers(t, y, yd, p):
    return {
        "v": 1e-300 * y.x + 0.1 * yd.T.v - 123456789012 * yd[0].x / 1e12 + 1 / 3,
        "x": y.v - 2 * (y.x - yd.T.x) + p.e * t,
    }


FUNCTIONS = [f_trig, f_hyperbolic_and_powers, f_kinks, f_math_and_numpy, f_delayed_and_numbers]
POINTS = [(0.3, 0.9, 1.7, 0.4, -0.2), (-0.8, 1.6, 3.1, -0.1, 0.5), (0.6, 0.2, 0.05, 0.6, 0.6)]


@pytest.mark.parametrize("fn", FUNCTIONS, ids=lambda f: f.__name__)
def test_a_traced_function_computes_what_the_function_computes(fn):
    model = GeneralModel.from_functions(
        fn, states=list(STATES), parameters=PARAMS, delays={"T": 0.5}, initial=(0.3, 0.9)
    )
    code = compile_model(model)
    p = np.array([PARAMS[k] for k in model.parameters()])
    for x, v, t, xd, vd in POINTS:
        want = fn(t, Y(x, v), YD(Y(xd, vd)), P(**PARAMS))
        if isinstance(want, dict):
            want = [want[s] for s in STATES]
        slots = {(0, 0): xd, (1, 0): vd}
        yd = np.array([slots[k] for k in code.delayed] or [0.0])
        out = np.zeros(2)
        code.py_rhs(t, np.array([x, v]), yd, p, 0, out)
        np.testing.assert_allclose(out, want, rtol=1e-15, atol=1e-14)


def test_the_parameter_e_is_not_eulers_number():
    """A parameter named e is the parameter (the parser's rule); math.e is Euler's number."""
    model = GeneralModel.from_functions(
        lambda t, y, yd, p: (p.e, math.e), states=list(STATES), parameters=PARAMS
    )
    assert model.definition()["model"]["rhs"] == {"x": "e", "v": "exp(1)"}


def f_sign(t, y, yd, p):
    return (y.v, -y.x - 0.2 * vf.sign(y.x))


def test_a_traced_sign_compiles():
    test_a_traced_function_computes_what_the_function_computes(f_sign)


@pytest.mark.parametrize("fn", [f_sign, f_kinks], ids=lambda f: f.__name__)
def test_the_compiled_route_computes_what_the_function_computes(fn):
    """method="numba": this module's functions (sign, where, minimum, ...) compile under numba
    and give what they give in Python (the Python twin calls the plain function)."""
    import vibroimpact as vi

    model = GeneralModel.from_functions(
        fn, states=list(STATES), parameters=PARAMS, delays={"T": 0.5}, initial=(0.3, 0.9),
        method="numba",
    )  # fmt: skip
    a = vi.simulate(model, 2.0, engine="compiled")
    b = vi.simulate(model, 2.0, engine="python")
    assert a.info["engine"] == "compiled"
    ts = np.linspace(0.0, 2.0, 21)
    np.testing.assert_allclose(a.state(ts), b.state(ts), rtol=0, atol=1e-13)
