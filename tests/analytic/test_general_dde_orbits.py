"""Orbits and multipliers of a general model whose delay is not a multiple of the period.

The Duffing impact oscillator of test_general_orbits.py with a delayed velocity loop
Q (v - v(t - tau)), tau = 0.3 P or (sqrt(5) - 1)/2 P (irrational): on the orbit the loop does
not vanish, so the orbit is that of the delay equation (analysis.general.find_dde_orbit, by
piecewise collocation). Checked against the compiled engine's long run, which settles on it
(an independent method: event-driven integration of the DDE with its exact history), its
convergence in the degree per piece, the existing shooting / delayed spectrum for tau = k P,
and the multipliers against the oracle's measured contraction.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.analysis.general import (
    dde_orbit_spectrum,
    find_dde_orbit,
    general_delayed_spectrum,
)
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.errors import NoOrbitError, ParameterError
from vibroimpact.models.general import GeneralModel

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_general_orbits import SOFT_STOP  # noqa: E402

GOLDEN = (5**0.5 - 1) / 2


def loop_duffing(frac: float | int, Q: float = 0.0, e: float = 0.0) -> GeneralModel:
    """Duffing impact oscillator, loops Q (v - v(t - tau)) and e (x - x(t - tau)), tau = frac P."""
    model = {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"c": 0.1, "k": 1.0, "b": 0.5, "A": 0.3, "w": 1.2, "s": 0.4, "R": 0.8,
                       "Q": Q, "e": e},
        "delays": {"T": f"{frac!r}*2*pi/w"},
        "rhs": {"x": "v",
                "v": "-c*v - k*x - b*x**3 + A*cos(w*t) + Q*(v - v(t - T)) + e*(x - x(t - T))"},
        "events": [{"name": "impact", "surface": "x - s", "direction": 1, "jump": {"v": "-R*v"}}],
    }  # fmt: skip
    return GeneralModel.from_dict({"model": model, "initial": {"state": {"x": 0.0, "v": 0.0}}})


def two_delays() -> GeneralModel:
    """The velocity loop at tau = 0.3 P and a position loop 0.03 (x - x(t - 0.55 P))."""
    d = loop_duffing(0.3, Q=-0.05).definition()
    d["model"]["delays"] = {"T": "0.3*2*pi/w", "T2": "0.55*2*pi/w"}
    d["model"]["rhs"]["v"] += " + 0.03*(x - x(t - T2))"
    return GeneralModel.from_dict(d)


def soft_stop() -> GeneralModel:
    """The soft stop of test_general_orbits.py (modes free / contact, events 'enter' and
    'leave', a damping cc v only in contact) with the loop Q (v - v(t - 0.3 P)) in both."""
    d = copy.deepcopy(SOFT_STOP)
    d["model"]["parameters"]["Q"] = -0.05
    d["model"]["delays"] = {"T": "0.3*2*pi/w"}
    d["model"]["rhs"]["v"] += " + Q*(v - v(t - T))"
    d["model"]["rhs"]["contact"]["v"] += " + Q*(v - v(t - T))"
    return GeneralModel.from_dict(d)


CASES = {
    "0.3P": lambda: loop_duffing(0.3, Q=-0.05),
    "goldenP": lambda: loop_duffing(GOLDEN, Q=-0.05),
    "1.3P": lambda: loop_duffing(1.3, Q=-0.05),
    "0.3P+0.55P": two_delays,
    "soft stop": soft_stop,
}


def phase_error(t, ref, P):
    """Distance of two event times modulo the period."""
    u = (t - ref) / P
    return abs(u - round(u)) * P


SLOW = pytest.mark.slow  # the two-delay case: 10 pieces, 12-14 s


def cases(*extra):
    """The CASES keys (two delays marked slow) and ``extra``."""
    keys = [*CASES, *extra]
    return [pytest.param(k, marks=SLOW) if k == "0.3P+0.55P" else k for k in keys]


@pytest.mark.parametrize("case", cases())
def test_collocated_orbit_matches_the_settled_simulation(case):
    """Event time and state before it against 300 periods of vi.simulate (compiled engine).

    The run (rtol 1e-12, atol 1e-14) has settled: the orbit's multipliers are ~0.5-0.6, so
    the transient is ~1e-70 after 300 periods and the run's error is its integration error
    accumulated in the last periods, ~1e-12 at t ~ 1600 (measured 5e-12 in time, 1e-12 in
    state): 1e-9 is asserted. The loop matters: the orbit moves by ~1e-3 from the Q = 0 one
    (checked too), a thousand times what the test resolves. Cases: tau = 0.3 P, the golden
    fraction of P, 1.3 P (a history longer than a period), and two delays (0.3 P on v,
    0.55 P on x: the mesh needs the mixed breakpoints t_j + T + T2; without them the orbit
    is 2e-8 off, measured), and the soft stop (two modes, two events a period, a field that
    jumps at the surface: the mode-dependent pieces).
    """
    model = CASES[case]()
    orbit = find_dde_orbit(model, N=16)
    assert orbit.residual < 1e-10
    P = orbit.period
    run = vi.simulate(model, 300 * P, rtol=1e-12, atol=1e-14)
    last = [e for e in run.events if e.kind == "event"][-2 * orbit.n_events :]
    assert sorted(e.name for e in last) == sorted(2 * orbit.events)
    for ev in last:
        j = orbit.events.index(ev.name)
        assert phase_error(ev.t, orbit.t[j], P) < 1e-9
        np.testing.assert_allclose(ev.y_before, orbit.y_minus[j], atol=1e-9)
        np.testing.assert_allclose(ev.y_after, orbit.y_plus[j], atol=1e-9)
    if case == "soft stop":
        return
    plain = an.find_general_orbit(loop_duffing(1, Q=0.0))
    assert np.abs(plain.y_minus[0] - orbit.y_minus[0]).max() > 1e-4


def test_spectral_convergence_in_the_degree_per_piece():
    """Errors against N = 32 fall geometrically with N (tau = 0.3 P, four pieces).

    Measured (event time, absolute): 6.6e-6 (N = 4), 6.7e-8 (6), 9.4e-11 (8), 8e-12 (10),
    then rounding (~1e-12 at t ~ 1000). Asserted: each step of 2 in N gains a factor 50
    down to N = 8, and N = 10 is below 1e-10, in time and state. An algebraic rate (an
    unresolved kink of y' inside a piece: second order) would gain ~2 per step.
    """
    model = loop_duffing(0.3, Q=-0.05)
    ref = find_dde_orbit(model, N=32)
    errs = []
    for N in (4, 6, 8, 10):
        o = find_dde_orbit(model, N=N)
        errs.append(
            max(phase_error(o.t[0], ref.t[0], o.period), np.abs(o.y_minus - ref.y_minus).max())
        )
    assert errs[0] / errs[1] > 50 and errs[1] / errs[2] > 50
    assert errs[3] < 1e-10


@pytest.mark.parametrize(("k", "Q", "e"), [(1, -0.05, 0.0), (2, 0.0, 0.05), (1, 0.0, -0.05)])
def test_multiple_of_the_period_gives_the_shooting_orbit_and_spectrum(k, Q, e):
    """tau = k P: the collocated orbit equals find_general_orbit's, the multipliers the
    existing general_delayed_spectrum's.

    Shooting integrates the ODE (delays replaced by the state) with DOP853 at rtol 1e-12;
    the collocation (one piece, N = 24) is spectrally accurate: measured agreement ~1e-14,
    asserted 1e-10. With a position loop (x continuous at the impact: no delayed-jump
    impulse) both spectra use 25 nodes per period and agree to ~2e-9: 1e-7 asserted. A
    velocity loop with tau = P has its delayed jump at the current impact:
    refused by the new spectrum (the existing one handles it).
    """
    model = loop_duffing(k, Q=Q, e=e)
    ref = an.find_general_orbit(model)
    orbit = find_dde_orbit(model, N=24)
    assert phase_error(orbit.t[0], ref.t[0], ref.period) < 1e-10
    np.testing.assert_allclose(orbit.y_minus, ref.y_minus, atol=1e-10)
    np.testing.assert_allclose(orbit.y_plus, ref.y_plus, atol=1e-10)
    if Q != 0.0:
        with pytest.raises(ParameterError, match="general_delayed_spectrum"):
            dde_orbit_spectrum(orbit)
        return
    old = general_delayed_spectrum(ref, N=24, estimate_error=False)
    new = dde_orbit_spectrum(orbit)
    for mu in old.multipliers["A"][:4]:  # conjugate pairs come in either order
        assert np.min(np.abs(new.multipliers - mu)) < 1e-7


@pytest.mark.parametrize("case", cases("0.3P,Q=+0.05"))
def test_dominant_multiplier_matches_the_simulated_contraction(case):
    """The spectral radius against the oracle's decay of a perturbation.

    The solve_ivp oracle (method of steps, both limits of the delayed jumps kept) starts at
    the orbit's state with a constant history (a perturbation ~1e-3) and runs 24 periods;
    the log of the distance to the orbit at t = n P, n = 6..24 (1e-4 .. 1e-9), is fitted by
    a line: measured within 0.2% of the radius (0.3P: 0.4949, 0.3P with Q = +0.05: 0.7613,
    golden: 0.5950, 1.3P: 0.5658, two delays: 0.4795, soft stop: 0.5136). Dropping the
    delayed-jump impulse at t_j + tau moves the radius by 2-7% (0.528, 0.720, 0.583 for the
    first three; the soft stop has no impulse, v is continuous there): 0.5% is
    asserted. general_delayed_spectrum on the DDEOrbit gives the same radius as its rate.
    """
    model = loop_duffing(0.3, Q=0.05) if case == "0.3P,Q=+0.05" else CASES[case]()
    orbit = find_dde_orbit(model, N=12)
    spec = general_delayed_spectrum(orbit)
    assert spec.rate == dde_orbit_spectrum(orbit).radius
    assert spec.rate_error < 1e-6
    P = orbit.period
    y0 = orbit.state(0.0)
    d = model.definition()
    d["initial"] = {"state": {"x": float(y0[0]), "v": float(y0[1])}}
    run = reference_simulate_general(GeneralModel.from_dict(d), 24 * P, rtol=1e-12, atol=1e-14)
    ns = np.arange(6, 25)
    dev = [np.linalg.norm(run.state(n * P, side="left") - orbit.state(n * P, "left")) for n in ns]
    measured = float(np.exp(np.polyfit(ns, np.log(dev), 1)[0]))
    assert measured == pytest.approx(spec.rate, rel=0.005)
    assert spec.stable


def test_what_is_refused_is_said():
    """Bad degree, an orbit without events, and the shooting's pointer to find_dde_orbit."""
    model = loop_duffing(0.3, Q=-0.05)
    with pytest.raises(ParameterError, match="'N'"):
        find_dde_orbit(model, N=1)
    with pytest.raises(NoOrbitError, match="no isolated events"):
        find_dde_orbit(model.replace(A=0.1), transient_periods=40)
    with pytest.raises(ParameterError, match="find_dde_orbit"):
        an.find_general_orbit(model)


def test_a_run_given_as_guess_gives_the_same_orbit():
    """guess= a run of 150 periods (the default is 200): the same orbit to rounding (~4e-14)."""
    model = loop_duffing(0.3, Q=-0.05)
    P = 2 * np.pi / 1.2
    run = vi.simulate(model, 150 * P, rtol=1e-11)
    a, b = find_dde_orbit(model, guess=run, N=12), find_dde_orbit(model, N=12)
    assert phase_error(a.t[0], b.t[0], P) < 1e-11
    np.testing.assert_allclose(a.y_minus, b.y_minus, atol=1e-11)
