"""Periodic orbits and Floquet multipliers of general models (vibroimpact.analysis.general).

Two independent references:

* the paper's 1-DOF system written as a general model (examples/paper_1dof.toml) against the
  built-in analysis of the same system (find_periodic_orbit, floquet_multipliers), which uses
  the exact linear flow (matrix exponentials) and hand-written saltation matrices, where the
  general analysis integrates sympy-derived variational equations with DOP853;
* a Duffing impact oscillator against central finite differences of its stroboscopic map
  y(0) -> y(P) simulated by the solve_ivp oracle reference_simulate_general (which shares no
  code with the analysis: its own lambdified equations, brentq event location).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.analysis.general import GeneralShooting
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel, load_general_model

ROOT = Path(__file__).resolve().parents[2]
PAPER_1DOF = ROOT / "examples" / "paper_1dof.toml"

DUFFING = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"c": 0.1, "k": 1.0, "b": 0.5, "A": 0.3, "w": 1.2, "s": 0.4, "R": 0.8},
        "rhs": {"x": "v", "v": "-c*v - k*x - b*x**3 + A*cos(w*t)"},
        "events": [{"name": "impact", "surface": "x - s", "direction": 1, "jump": {"v": "-R*v"}}],
    },
    "initial": {"state": {"x": 0.0, "v": 0.0}},
}


def paper_general(builtin) -> GeneralModel:
    """The TOML model with the coefficients of a built-in OneDOF (m = k2 = 1: S = p, Q = q)."""
    model = load_general_model(PAPER_1DOF)
    return model.replace(
        c=builtin.c, a2=builtin.alpha**2, P0=builtin.P0, w=builtin.omega, S=builtin.S,
        Q=builtin.Q, s=builtin.s, R=builtin.R,
    )  # fmt: skip


def duffing(**params) -> GeneralModel:
    """The Duffing impact oscillator above with some parameters changed."""
    model = {**DUFFING["model"], "parameters": {**DUFFING["model"]["parameters"], **params}}
    return GeneralModel.from_dict({**DUFFING, "model": model})


LOOPS = [{"q": 0.0}, {"q": -0.01}, {"p": 0.004, "q": -0.01}, {"omega_ratio": 0.9, "q": 0.02}]


@pytest.mark.parametrize("overrides", LOOPS)
def test_paper_1dof_orbit_and_multipliers_match_builtin(overrides):
    """Impact time and phase, v_minus, gap margin and multipliers against the built-in analysis.

    The built-in flow is exact (matrix exponentials); the general flow is DOP853 at rtol 1e-12,
    atol 1e-14 over one period, so the orbits agree to ~1e-12 relative: 1e-10 leaves a factor
    100. The multipliers are eigenvalues of a 2x2 product of flights and saltation matrices
    built from the same orbit: 1e-9 absolute. With the loop (p, q != 0) the orbit is the same
    (T = P, the loop vanishes on it) and the frozen-delay multipliers are those of the system
    without the loop: the built-in's.
    """
    builtin = vi.preset("paper-1dof", **overrides)
    ref = an.find_periodic_orbit(builtin)
    orbit = an.find_general_orbit(paper_general(builtin), period="T")
    assert orbit.events == ("impact",)
    assert orbit.delay_multiples == (1, 1)
    assert orbit.period == pytest.approx(ref.period, rel=1e-14)
    assert orbit.t[0] == pytest.approx(ref.t[0], rel=1e-10)
    phase = np.mod(builtin.omega * orbit.t[0], 2 * np.pi)
    assert phase == pytest.approx(ref.impact_phase[0], rel=1e-10)
    np.testing.assert_allclose(orbit.y_minus, ref.y_minus, rtol=1e-10)
    assert orbit.speeds[0] == pytest.approx(ref.v_minus[0], rel=1e-10)
    assert orbit.margin == pytest.approx(ref.margin, rel=1e-8)
    assert orbit.admissible
    mu_ref = np.sort_complex(an.floquet_multipliers(ref))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), mu_ref, atol=1e-9)
    np.testing.assert_allclose(orbit.monodromy, an.monodromy(ref), atol=1e-9)


def test_period_read_from_the_forcing_is_the_delay():
    """Without period=, the period is 2 pi / w read off cos(w*t): the delay T = 2 pi / w."""
    model = load_general_model(PAPER_1DOF)
    orbit = an.find_general_orbit(model)
    assert orbit.period == pytest.approx(model.delay_values()["T"], rel=1e-15)


def test_general_saltation_is_the_builtin_one():
    """Mueller's formula from sympy gradients equals the built-in stop's saltation matrix.

    Same formula, same orbit point: only the fields' evaluation differs (lambdified sympy vs
    A y + b), so they agree to rounding: 1e-12 relative to the largest entry.
    """
    builtin = vi.preset("paper-1dof")
    ref = an.find_periodic_orbit(builtin)
    system = builtin.system()
    S_ref = an.saltation_matrix(system, 0, ref.t[0], ref.y_minus[0], an.LinearFlow(system))
    sh = GeneralShooting(paper_general(builtin), period="T")
    S = sh.flow.saltation(0, 0, 0, ref.t[0], ref.y_minus[0])
    np.testing.assert_allclose(S, S_ref, rtol=0, atol=1e-12 * np.max(np.abs(S_ref)))


def _strobe(model: GeneralModel, y0: np.ndarray, P: float) -> np.ndarray:
    """y(P) of the oracle run started at t = 0 from y0 (no delays: the history is unused)."""
    d = model.definition()
    d["initial"] = {"state": {"x": float(y0[0]), "v": float(y0[1])}}
    run = reference_simulate_general(GeneralModel.from_dict(d), P, rtol=1e-12, atol=1e-14)
    return run.state(P, side="left")


@pytest.mark.parametrize("A", [0.2, 0.4])
def test_duffing_multipliers_match_finite_differences_of_the_simulated_map(A):
    """Floquet multipliers of a Duffing impact oscillator against the oracle's map.

    The stroboscopic map y(0) -> y(P) is conjugate to the event-to-event map, so both have
    the same multipliers. Central differences with h = 1e-5 of a map simulated at rtol 1e-12
    (event times by brentq to 1e-14): truncation ~h^2 ~ 1e-10, the oracle's error ~1e-12 / h
    = 1e-7 at worst, relative to the Jacobian's entries (~1): 1e-7 absolute on the
    multipliers (the difference measured on this machine is ~2e-11). The multipliers are a
    complex pair of modulus ~0.6 whose argument depends on the cubic term and on the
    saltation matrix, so an error in either shows by far more.
    """
    model = duffing(A=A)
    orbit = an.find_general_orbit(model)
    assert orbit.events == ("impact",) and orbit.admissible
    P = orbit.period
    y0 = orbit.state(0.0)
    # the oracle confirms the point is on the orbit (periodic to the tolerances)
    np.testing.assert_allclose(_strobe(model, y0, P), y0, atol=1e-9)
    h = 1e-5
    J = np.empty((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        J[:, i] = (_strobe(model, y0 + e, P) - _strobe(model, y0 - e, P)) / (2 * h)
    mu_fd = np.sort_complex(np.linalg.eigvals(J))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), mu_fd, atol=1e-7)


SOFT_STOP = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {
            "c": 0.1,
            "b": 0.5,
            "A": 0.3,
            "w": 1.2,
            "s": 0.4,
            "kc": 20.0,
            "cc": 0.5,
            "phi": -1.2,
        },  # fmt: skip
        "modes": {"free": {}, "contact": {}},
        "rhs": {
            "x": "v",
            "v": "-c*v - x - b*x**3 + A*cos(w*t + phi)",
            "contact": {"v": "-c*v - x - b*x**3 + A*cos(w*t + phi) - kc*(x - s) - cc*v"},
        },
        "events": [
            {
                "name": "enter",
                "surface": "x - s",
                "direction": 1,
                "modes": ["free"],
                "mode": "contact",
            },
            {
                "name": "leave",
                "surface": "x - s",
                "direction": -1,
                "modes": ["contact"],
                "mode": "free",
            },
        ],  # fmt: skip
    },
    "initial": {"state": {"x": 0.0, "v": 0.0}},
}


def test_soft_stop_with_modes_multipliers_match_finite_differences_of_the_simulated_map():
    """A Duffing oscillator with a damped soft stop: two modes, events in both directions.

    The contact damping makes the field jump by -cc v at the surface, so the saltation
    matrices are not the identity (S = I -+ cc e_v e_x^T at entry and exit): the test checks
    the mode-dependent fields on both sides of each event. Same finite-difference check and
    tolerance as for the rigid stop (measured difference ~5e-12); the forcing phase puts t = 0
    in free flight, where the oracle starts (in the first mode).
    """
    model = GeneralModel.from_dict(SOFT_STOP)
    orbit = an.find_general_orbit(model)
    assert orbit.events == ("enter", "leave") and orbit.modes == ("contact", "free")
    assert orbit.admissible
    P = orbit.period
    y0 = orbit.state(0.0)
    np.testing.assert_allclose(_strobe(model, y0, P), y0, atol=1e-9)
    h = 1e-5
    J = np.empty((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        J[:, i] = (_strobe(model, y0 + e, P) - _strobe(model, y0 - e, P)) / (2 * h)
    mu_fd = np.sort_complex(np.linalg.eigvals(J))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), mu_fd, atol=1e-7)


@pytest.mark.parametrize("p", [0.0, 0.02])
def test_paper_2dof_orbit_and_multipliers_match_builtin(p):
    """examples/paper_2dof.toml (states x1, v1, x2, v2) against the built-in 2-DOF analysis.

    Four states, two complex pairs of multipliers (|mu| = 0.6336, 0.4886). Same tolerances
    and reasons as for the 1-DOF system (measured: 4e-14 on the states, 2e-13 on the
    multipliers). The built-in orders the state (x1, x2, v1, v2).
    """
    builtin = vi.preset("paper-2dof", q=-0.05, p=p)
    ref = an.find_periodic_orbit(builtin)
    model = load_general_model(ROOT / "examples" / "paper_2dof.toml").replace(q=-0.05, p=p)
    orbit = an.find_general_orbit(model, period="T")
    assert orbit.events == ("impact",)
    assert orbit.t[0] == pytest.approx(ref.t[0], rel=1e-10)
    np.testing.assert_allclose(orbit.y_minus[:, [0, 2, 1, 3]], ref.y_minus, rtol=1e-10)
    mu_ref = np.sort_complex(an.floquet_multipliers(ref))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), mu_ref, atol=1e-9)


def vibrating_table(A: float = 0.5, R: float = 0.5) -> GeneralModel:
    """A ball bouncing on a table moving as A sin(w t), w = 2 pi: Newton's law relative to it."""
    return GeneralModel.from_dict({
        "model": {
            "type": "general", "states": ["x", "v"],
            "parameters": {"g": 9.81, "R": R, "A": A, "w": 2 * np.pi},
            "rhs": {"x": "v", "v": "-g"},
            "events": [{"name": "bounce", "surface": "x - A*sin(w*t)", "direction": -1,
                        "jump": {"v": "(1 + R)*A*w*cos(w*t) - R*v"}}],
        },
        "initial": {"state": {"x": 1.0, "v": 0.0}},
    })  # fmt: skip


@pytest.mark.parametrize("branch", [1, -1])
def test_ball_on_a_vibrating_table_against_closed_forms_and_the_oracle(branch):
    """A moving surface (dg/dt != 0) and a jump map that depends on t (dh/dt != 0).

    The period-1 orbit (period T = 1) in closed form: the ball leaves at v+ = g T / 2 and
    lands at v- = -g T / 2 where cos(w t) = g T (1 - R) / (2 (1 + R) A w), two roots. The
    flight x'' = -g preserves area and Mueller's saltation matrix has det S = -R
    (v+ - s') / (v- - s') = R^2 (the matrix determinant lemma and the jump law), so
    det M = R^2 exactly. Shooting solves the same equations to 1e-12: 1e-10 asserted. The
    multipliers (-2.52 and -0.099; 5.07 and 0.049: both orbits unstable) against central
    differences of the oracle's map, as for the Duffing oscillator (1e-7); a saltation matrix
    without the dg/dt or dh/dt terms would be off by O(1).
    """
    model = vibrating_table()
    p = model.parameters()
    g, R, A, w = p["g"], p["R"], p["A"], p["w"]
    T = 2 * np.pi / w
    t_i = (branch * np.arccos(g * T * (1 - R) / (2 * (1 + R) * A * w)) / w) % T
    guess = {"t": [t_i + 0.01], "y_minus": [[A * np.sin(w * t_i), -4.0]], "events": ["bounce"]}
    orbit = an.find_general_orbit(model, period=T, guess=guess)
    assert orbit.t[0] == pytest.approx(t_i, abs=1e-10)
    assert orbit.y_minus[0, 1] == pytest.approx(-g * T / 2, rel=1e-10)
    assert orbit.y_plus[0, 1] == pytest.approx(g * T / 2, rel=1e-10)
    assert np.linalg.det(orbit.monodromy) == pytest.approx(R**2, rel=1e-10)
    y0 = orbit.state(0.0)
    np.testing.assert_allclose(_strobe(model, y0, T), y0, atol=1e-9)
    h = 1e-5
    J = np.empty((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        J[:, i] = (_strobe(model, y0 + e, T) - _strobe(model, y0 - e, T)) / (2 * h)
    mu_fd = np.sort_complex(np.linalg.eigvals(J))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), mu_fd, atol=1e-7)


def van_der_pol_with_walls(two: bool) -> GeneralModel:
    """A van der Pol oscillator (autonomous: a limit cycle) hitting a wall, or two."""
    events = [{"name": "right", "surface": "x - s", "direction": 1, "jump": {"v": "-R*v"}}]
    if two:
        events.append({"name": "left", "surface": "x + s2", "direction": -1, "jump": {"v": "-R*v"}})
    return GeneralModel.from_dict({
        "model": {
            "type": "general", "states": ["x", "v"],
            "parameters": {"mu": 1.0, "s": 1.5, "s2": 1.2, "R": 0.8},
            "rhs": {"x": "v", "v": "mu*(1 - x**2)*v - x"}, "events": events,
        },
        "initial": {"state": {"x": 0.5, "v": 0.0}},
    })  # fmt: skip


@pytest.mark.parametrize("two", [False, True])
def test_autonomous_orbit_period_and_multiplier_against_the_oracle(two):
    """The phase condition t_1 = 0 with the period an unknown (period= is only an estimate).

    The oracle, started just after the orbit's first impact (x = s, v = the orbit's v+),
    returns to it after one period (its event times by brentq to 1e-14; the period found by
    shooting agrees to ~1e-14: 1e-10 asserted) and its impact-to-impact map u -> u' (u the
    velocity just after the impact at x = s) has, by central differences with h = 1e-5, the
    derivative of the orbit's nontrivial multiplier (measured difference ~1e-12; 1e-8
    asserted). The monodromy's other multiplier is the trivial 1 of an autonomous orbit.
    """
    model = van_der_pol_with_walls(two)
    orbit = an.find_general_orbit(model, period=5.0)
    assert orbit.autonomous and orbit.events == (("right", "left") if two else ("right",))
    assert orbit.t[0] == 0.0
    assert np.min(np.abs(orbit.multipliers - 1.0)) < 1e-9
    (mu,) = orbit.nontrivial_multipliers
    m = orbit.n_events

    def next_impact(u):
        d = model.definition()
        d["initial"] = {"state": {"x": model.parameters()["s"], "v": float(u)}}
        run = reference_simulate_general(
            GeneralModel.from_dict(d), 1.5 * orbit.period, rtol=1e-12, atol=1e-14
        )
        t, name, _, _, _, y_after = run.events[m - 1]
        assert name == "right"
        return t, y_after[1]

    u0 = orbit.y_plus[0, 1]
    t1, u1 = next_impact(u0)
    assert t1 == pytest.approx(orbit.period, rel=1e-10)
    assert u1 == pytest.approx(u0, rel=1e-9)
    h = 1e-5
    derivative = (next_impact(u0 + h)[1] - next_impact(u0 - h)[1]) / (2 * h)
    assert mu.real == pytest.approx(derivative, abs=1e-8) and abs(mu.imag) < 1e-12
    assert orbit.stable
