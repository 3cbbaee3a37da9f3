"""The general engine's twins agree to the bit (issue 12: "bitwise where the arithmetic allows").

The compiled twin is ``engine/_general_kernels.py`` compiled by numba with the model's cfuncs;
the Python twin is the same file run as plain Python with the model's plain-Python functions
(docs/design-notes.md, "The general engine's twins"). Both perform the same IEEE operations in
the same order (no FMA contraction, libm for the elementary functions), so every array of the
run must be equal, not close: a difference means a branch or an operation that differs between
numba and Python (an integer power, for instance, which the printer writes out as products
for that reason). That they compute the right thing is the oracle's and the closed forms' business
(tests/analytic/test_general_engine.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from general_models import BALL, DUFFING, FLIGHT, MODE_SWITCH, model
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def assert_same_run(a, b):
    """Every array and record of two runs equal to the bit."""
    assert a.info["engine"] == "compiled" and b.info["engine"] == "python"
    for name in ("t0", "h", "y0", "F", "y_hist"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("t", "dof", "stop", "v_minus", "v_plus"):
        np.testing.assert_array_equal(getattr(a.impacts, name), getattr(b.impacts, name))
    assert a.events == b.events
    assert (a.t_end, a.status, a.message) == (b.t_end, b.status, b.message)
    for key in ("n_fev", "n_rejected", "terminal", "mode"):
        assert a.info[key] == b.info[key], key


def both(m, t_end, **kw):
    return (
        vi.simulate(m, t_end, engine="compiled", **kw),
        vi.simulate(m, t_end, engine="python", **kw),
    )


@pytest.mark.parametrize(
    "name, build, t_end, kw",
    [
        ("paper 1-DOF", lambda: load_general_model(EXAMPLES / "paper_1dof.toml"), 30.0, {}),
        ("paper 2-DOF", lambda: load_general_model(EXAMPLES / "paper_2dof.toml"), 30.0, {}),
        ("mode switch", lambda: model(MODE_SWITCH), 40.0, {}),
        ("ball, chatter", lambda: model(BALL), 3.0, {}),
        (
            "forced ball, release",
            lambda: model(BALL, A=19.62, w=3.0),
            2.0,
            {"y0": [0.0, 0.0], "options": vi.SolverOptions(max_step=0.05)},
        ),
        ("terminal", lambda: model(FLIGHT), 5.0, {}),
    ],
)
def test_compiled_and_python_twins_are_bitwise_equal(name, build, t_end, kw):
    a, b = both(build(), t_end, **kw)
    assert a.n_steps > 0
    assert_same_run(a, b)


def test_twins_agree_bitwise_over_random_parameters():
    """A small seeded fuzz: the mode-switching and the Duffing model at drawn parameters."""
    rng = np.random.default_rng(12)
    for _ in range(4):
        m = model(
            MODE_SWITCH,
            c=float(rng.uniform(0.0, 0.2)),
            a=float(rng.uniform(-0.3, 0.3)),
            F=float(rng.uniform(0.3, 1.0)),
            w=float(rng.uniform(0.5, 2.0)),
            e=float(rng.uniform(0.3, 1.0)),
        )
        assert_same_run(*both(m, 30.0, rtol=float(10 ** rng.uniform(-12, -7))))
    for _ in range(3):
        m = model(
            BALL,
            g=float(rng.uniform(1.0, 20.0)),
            R=float(rng.uniform(0.2, 0.9)),
        )
        assert_same_run(*both(m, 2.0, y0=[float(rng.uniform(0.1, 2.0)), 0.0]))


def test_integer_powers_are_bitwise_too():
    """The Duffing model (x**3, two delays, a stop, a velocity-scaling event): bitwise.

    numba evaluates ``x**3`` by repeated multiplication and CPython by libm's pow, which differ
    in the last bit for a quarter of the arguments; the printer
    (``models.expressions._ScalarPrinter._print_Pow``) therefore writes integer powers out as
    products, which both twins evaluate alike. Printed as a power, this run's event times
    differed by 1.4e-14 s, so the equality below fails if the printer goes back to ``**``.
    """
    assert_same_run(*both(model(DUFFING), 20.0))
