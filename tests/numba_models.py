"""Models of compiled Python functions (``from_functions(..., method="numba")``) for tests.

The functions are defined here, at module level, so that a model of them pickles by reference
(a sweep's worker process imports this module to rebuild it).
"""

from __future__ import annotations

import math

from vibroimpact.models.general import GeneralModel

#: the soft stop of tests/analytic/test_general_functions.py
SOFT = {"c": 0.05, "k": 1.0, "kc": 24.0, "s": 0.2, "F": 0.3, "w": 1.4, "u": -0.1}


def soft_stop_if(t, y, yd, p):
    """A soft stop beyond x = s with a delayed feedback, the contact force behind a Python if
    (untraceable: compiled by numba as it is)."""
    x, v = y
    force = -p.c * v - p.k * x + p.F * math.cos(p.w * t) + p.u * yd.tau.x
    if x > p.s:
        force -= p.kc * (x - p.s)
    return (v, force)


def stiff_mode_rhs(t, y, yd, p):
    """The right-hand side of the mode 'stiff': the same with twice the contact stiffness."""
    x, v = y
    force = -p.c * v - p.k * x + p.F * math.cos(p.w * t) + p.u * yd.tau.x
    if x > p.s:
        force -= 2.0 * p.kc * (x - p.s)
    return (v, force)


def soft_stop(**params: float) -> GeneralModel:
    """The soft stop as a model of compiled functions: a traced event surface and jump (given
    as functions too), a delay given as a function, a history function; two modes, the
    second with its own right-hand side, entered at each touch and left below x = s."""
    return GeneralModel.from_functions(
        soft_stop_if,
        states=["x", "v"],
        parameters={**SOFT, **params},
        delays={"tau": lambda p: 0.5 + 0.2 * p.k},
        modes={"free": {}, "stiff": {}},
        mode_rhs={"stiff": stiff_mode_rhs},
        events=[
            {
                "name": "touch",
                "surface": lambda t, y, p: y.x - p.s,
                "direction": 1,
                "modes": ["free"],
                "mode": "stiff",
                "jump": lambda t, y, p: {"v": 0.9 * y.v},
            },
            {
                "name": "leave",
                "surface": "x - s",
                "direction": -1,
                "modes": ["stiff"],
                "mode": "free",
            },
        ],  # fmt: skip
        initial={"x": 0.05, "v": 0.0},
        history=lambda t, p: {"x": 0.05 * math.cos(t), "v": -0.05 * math.sin(t)},
        method="numba",
    )
