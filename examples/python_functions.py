"""The Duffing impact oscillator of duffing_impact_delay.toml, written as Python functions.

    x'' + c x' + k x + b x^3 = F cos(w t) + u x(t - tau) + q x'(t - tau),   x <= s,
    x'(t_i+) = -R x'(t_i-) at every impact x(t_i) = s.

The right-hand side is a function rhs(t, y, yd, p): y.x is the state x, yd.tau.x is x at
t - tau, p.c is the parameter c. vibroimpact traces it with sympy into the expressions the
TOML file writes out, so the model below is the TOML model (its impacts agree to rounding).
A law with a Python `if` on a state cannot be traced: method="numba" compiles it as written
(second part).

Run it:  python examples/python_functions.py
"""

import vibroimpact as vi
from vibroimpact.models.functions import cos
from vibroimpact.models.general import GeneralModel

PARAMETERS = {"c": 0.1, "k": 1.0, "b": 0.5, "F": 0.4, "w": 1.2,
              "u": -0.1, "q": -0.05, "td": 0.4, "s": 0.5, "R": 0.8}  # fmt: skip


def duffing(t, y, yd, p):
    """The derivatives of (x, v), in the order of the states."""
    x, v = y
    delayed = p.u * yd.tau.x + p.q * yd.tau.v
    return (v, -p.c * v - p.k * x - p.b * x**3 + p.F * cos(p.w * t) + delayed)


def stop(t, y, p):
    """The event surface: the mass reaches the stop where x - s crosses zero upwards."""
    return y.x - p.s


def restitution(t, y, p):
    """The jump map: the states that change (Newton's law; x keeps its value)."""
    return {"v": -p.R * y.v}


IMPACT = {
    "name": "impact",
    "surface": stop,
    "direction": 1,
    "jump": restitution,
    "impact": {"position": "x", "velocity": "v", "stop": "s"},  # a rigid stop
}

model = GeneralModel.from_functions(
    duffing,
    states=["x", "v"],
    parameters=PARAMETERS,
    delays={"tau": "td"},  # a named delay: a number, an expression or a function of p
    events=[IMPACT],
    initial={"x": 0.0, "v": 0.3},  # struck at t = 0 ...
    history=lambda t, p: (0.0, 0.0),  # ... after rest
)
print("v' =", model.definition()["model"]["rhs"]["v"])  # the traced equation, as text
traj = vi.simulate(model, 60.0)
print(len(traj.impacts), "impacts, the last at t =", round(traj.impacts.t[-1], 6))


# A controller that ignores small signals: an `if` on the delayed state, compiled by numba.
def duffing_dead_band(t, y, yd, p):
    """The law above, with the feedback set to zero below 0.01."""
    x, v = y
    delayed = p.u * yd.tau.x + p.q * yd.tau.v
    if abs(delayed) < 0.01:
        delayed = 0.0
    return (v, -p.c * v - p.k * x - p.b * x**3 + p.F * cos(p.w * t) + delayed)


compiled = GeneralModel.from_functions(
    duffing_dead_band,
    states=["x", "v"],
    parameters=PARAMETERS,
    delays={"tau": "td"},
    events=[IMPACT],
    initial={"x": 0.0, "v": 0.3},
    history=lambda t, p: (0.0, 0.0),
    method="numba",
)
dead_band = vi.simulate(compiled, 60.0)
print(len(dead_band.impacts), "impacts with the dead band, engine:", dead_band.info["engine"])
