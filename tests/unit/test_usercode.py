"""A general model's generated code (issue 12): compiled = Python twin = the formulas; cached.

The compiled callbacks and the plain-Python twin run the same printed source; for + - * /
and the libm functions used here they give the same IEEE results, so they are compared
exactly. Against the hand-written formulas the tolerance is rtol 1e-13 (sympy may reorder
the terms of a sum).
"""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys

import numpy as np
import pytest

from vibroimpact.engine.usercode import compile_model
from vibroimpact.models.general import GeneralModel

DUFFING = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {
            "c": 0.02,
            "a": 8.0,
            "b": 50.0,
            "P0": 0.01,
            "w": 2.8,
            "Q": -0.01,
            "s": 0.0005,
            "R": 0.65,
            "K": 1e4,
            "e": 0.9,
        },
        "delays": {"T": "2*pi/w"},
        "modes": {"free": {}, "contact": {"c": 0.5}},
        "rhs": {
            "x": "v",
            "v": "-c*v - a*x - b*x**3 + P0*cos(w*t) + Q*(v - v(t - T))",
            "contact": {"v": "-c*v - a*x - K*(x - s) + Q*(x - x(t - 0.5))"},
        },
        "events": [
            {
                "name": "impact",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            },
            {"name": "slow", "surface": "v - 0.1*sin(t)", "jump": {"v": "e*v", "x": "x - s"}},
        ],
    },
    "initial": {"state": {"x": 0.0, "v": 0.0}},
}

# the hand-written formulas of DUFFING, mode by mode (yd: v(t - T), x(t - 0.5))
P = DUFFING["model"]["parameters"]


def rhs_free(t, x, v, vT, p):
    return [v, -p["c"] * v - p["a"] * x - p["b"] * x**3 + p["P0"] * math.cos(p["w"] * t)
            + p["Q"] * (v - vT)]  # fmt: skip


def rhs_contact(t, x, v, x05, p):
    c = 0.5  # the contact mode sets c
    return [v, -c * v - p["a"] * x - p["K"] * (x - p["s"]) + p["Q"] * (x - x05)]


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@pytest.fixture(scope="module")
def code(tmp_path_factory):
    model = GeneralModel.from_dict(DUFFING, source="duffing")
    directory = tmp_path_factory.mktemp("cache")
    code = compile_model(model, directory=directory)
    code.module.directory = directory  # for the second-process test
    return model, code


def test_delayed_slots_and_parameter_table(code):
    model, uc = code
    assert [(model.states[i], j) for i, j in uc.delayed] == [("v", 0), ("x", 1)]
    assert uc.delay_values(model) == pytest.approx([2 * math.pi / 2.8, 0.5], rel=1e-15)
    table = uc.parameter_table(model)
    names = list(model.parameters())
    assert table[0, names.index("c")] == 0.02 and table[1, names.index("c")] == 0.5


def test_compiled_rhs_equals_python_twin_and_the_formulas(code):
    model, uc = code
    table = uc.parameter_table(model)
    rng = np.random.default_rng(3)
    for _ in range(100):
        t = rng.uniform(0, 100)
        y = rng.uniform(-0.01, 0.01, 2)
        yd = rng.uniform(-0.01, 0.01, 2)
        for mode, formula, delayed in ((0, rhs_free, yd[0]), (1, rhs_contact, yd[1])):
            p = table[mode].copy()
            out_c, out_py = np.zeros(2), np.zeros(2)
            uc.rhs.ctypes(t, _ptr(y), _ptr(yd), _ptr(p), mode, _ptr(out_c))
            uc.py_rhs(t, y, yd, p, mode, out_py)
            assert np.array_equal(out_c, out_py)
            assert out_c == pytest.approx(formula(t, y[0], y[1], delayed, P), rel=1e-13, abs=1e-18)


def test_surfaces_and_jumps(code):
    model, uc = code
    p = uc.parameter_table(model)[0].copy()
    y = np.array([0.0004, 0.3])
    g, g_py = np.zeros(2), np.zeros(2)
    uc.surfaces.ctypes(2.0, _ptr(y), _ptr(p), 0, _ptr(g))
    uc.py_surfaces(2.0, y, p, 0, g_py)
    assert np.array_equal(g, g_py)
    assert g == pytest.approx([0.0004 - 0.0005, 0.3 - 0.1 * math.sin(2.0)], rel=1e-15)
    for k, want in ((0, [0.0004, -0.65 * 0.3]), (1, [0.0004 - 0.0005, 0.9 * 0.3])):
        out, out_py = np.zeros(2), np.zeros(2)
        uc.jump.ctypes(k, 2.0, _ptr(y), _ptr(p), _ptr(out))
        uc.py_jump(k, 2.0, y, p, out_py)
        assert np.array_equal(out, out_py)
        assert out == pytest.approx(want, rel=1e-15)


def test_parameter_changes_reuse_the_code_and_a_second_process_the_cache(code, tmp_path):
    model, first = code
    # parameters are arguments of the generated functions: same source, same module
    assert compile_model(model.replace(b=1.0)).module is first.module
    script = tmp_path / "second.py"
    script.write_text(
        "import sys\n"
        "from vibroimpact.engine.usercode import compile_model\n"
        "from vibroimpact.models.general import GeneralModel\n"
        f"DUFFING = {DUFFING!r}\n"
        "uc = compile_model(GeneralModel.from_dict(DUFFING), directory=sys.argv[1])\n"
        "print(uc.rhs.cache_hits, sum(f.cache_hits for f in (uc.surfaces, uc.jump)))\n"
    )
    out = subprocess.run(
        [sys.executable, str(script), str(first.module.directory)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    hits_rhs, hits_other = map(int, out.stdout.split())
    assert (hits_rhs, hits_other) == (1, 2), out.stdout  # all three loaded, none compiled
