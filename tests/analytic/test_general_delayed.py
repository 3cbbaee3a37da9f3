"""The delayed spectrum of a general model's orbit (vibroimpact.analysis.general).

Against the built-in delayed_spectrum of the same system: the paper's 1-DOF model with its
loop, written as a general model (examples/paper_1dof.toml); and for a nonlinear model with
delays P and 2P against the contraction of the oracle's delay simulation. The built-in builds the
linearisation by hand (constant A_c and B_d from the gains, the two-case impulse from
G_v (v^- - v^+)); the general one differentiates the model's expressions with sympy and
evaluates the jump impulses from the field at the mixed delayed states.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel, load_general_model

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_general_orbits import DUFFING, ROOT, paper_general  # noqa: E402

LOOPS = [{"q": -0.01}, {"p": 0.004, "q": -0.01}, {"q": 0.02}, {"p": -0.01, "q": 0.0}]


@pytest.mark.parametrize("overrides", LOOPS)
def test_paper_1dof_delayed_spectrum_matches_builtin(overrides):
    """Both pieces' multipliers and the iterated rate against analysis.delayed_spectrum.

    Same discretisation (N = 24 Chebyshev points per flight), same start vector of the
    iteration, orbits equal to ~1e-12: the matrices agree to ~1e-13, so the dominant
    multipliers to 1e-11 (measured ~3e-14) and the rate, the same weighted average of 3000
    log-norms of the same iteration, to 1e-10 (measured ~1e-15); the error estimates too.
    """
    builtin = vi.preset("paper-1dof", **overrides)
    ref = an.delayed_spectrum(an.find_periodic_orbit(builtin))
    orbit = an.find_general_orbit(paper_general(builtin), period="T")
    spec = an.general_delayed_spectrum(orbit)
    for case in ("A", "B"):
        np.testing.assert_allclose(spec.multipliers[case], ref.multipliers[case], atol=1e-11)
        assert spec.radius[case] == pytest.approx(ref.radius[case], abs=1e-11)
    assert spec.rate == pytest.approx(ref.rate, abs=1e-10)
    assert spec.rate_error == pytest.approx(ref.rate_error, rel=1e-3)
    assert spec.stable == ref.stable


def delayed_duffing(Q: float, k: int, e: float = 0.0) -> GeneralModel:
    """The Duffing impact oscillator with delayed loops Q (v - v(t - k P)) on the velocity's
    equation and e (v - v(t - k P)) on the position's."""
    model = {
        **DUFFING["model"],
        "parameters": {**DUFFING["model"]["parameters"], "Q": Q, "e": e},
        "delays": {"T": f"2*pi*{k}/w"},
        "rhs": {
            "x": "v + e*(v - v(t - T))",
            "v": "-c*v - k*x - b*x**3 + A*cos(w*t) + Q*(v - v(t - T))",
        },
    }
    return GeneralModel.from_dict({"model": model, "initial": DUFFING["initial"]})


@pytest.mark.parametrize(
    ("Q", "k", "e"), [(-0.05, 1, 0.0), (0.05, 1, 0.0), (-0.15, 2, 0.0), (0.0, 1, 0.05)]
)
def test_duffing_delayed_rate_matches_the_simulated_contraction(Q, k, e):
    """The rate of the piecewise-linear delayed map against the oracle's DDE simulation.

    The oracle (method of steps, both limits of the delayed jumps kept) starts on the orbit
    with a constant history (a perturbation of ~0.05) and runs 24 periods; the contraction per
    period over the last 6 (deviations ~1e-6 .. 1e-8, linear regime) is compared with the
    rate. The simulated rate still drifts by ~0.5% per 6 periods as the subdominant modes
    decay (measured differences 0.3-0.7%): 2% is asserted. That separates the rate from the
    frozen-delay multipliers (|mu| = 0.616, 11-25% away) and, for Q = -0.05, the delay 2P and
    the position loop e, from each linear piece alone (5-14% away). The position loop's
    impulse at the impact is along the surface's normal (dx), so it moves the impact time:
    the implicit dt_now of the general treatment, which the built-in never needs. (Longer
    runs hit an IndexError in the oracle's delayed lookup once the impacts fall within 1e-12
    of the breakpoints t_j + T.)
    """
    model = delayed_duffing(Q, k, e)
    orbit = an.find_general_orbit(model)
    assert orbit.delay_multiples == (k,)
    spec = an.general_delayed_spectrum(orbit)
    y0, P = orbit.state(0.0), orbit.period
    d = model.definition()
    d["initial"] = {"state": {"x": float(y0[0]), "v": float(y0[1])}}
    run = reference_simulate_general(GeneralModel.from_dict(d), 24 * P, rtol=1e-11, atol=1e-13)
    dev = [np.linalg.norm(run.state(n * P, side="left") - y0) for n in (18, 24)]
    measured = (dev[1] / dev[0]) ** (1 / 6)
    assert measured == pytest.approx(spec.rate, rel=0.02)
    assert spec.stable


@pytest.mark.parametrize("p", [0.0, 0.02])
def test_paper_2dof_delayed_spectrum_matches_builtin(p):
    """The 2-DOF system's delayed spectrum (the loop on mass 2) against the built-in.

    The pieces' multipliers agree to ~7e-14 (asserted 1e-11). The states are ordered
    differently (x1, v1, x2, v2 against x1, x2, v1, v2), so the iterations start from
    different vectors: the rates, each an estimate with its rate_error (~2e-5 here), agree
    within the sum of the two errors (measured ~1e-6).
    """
    builtin = vi.preset("paper-2dof", q=-0.05, p=p)
    ref = an.delayed_spectrum(an.find_periodic_orbit(builtin))
    model = load_general_model(ROOT / "examples" / "paper_2dof.toml").replace(q=-0.05, p=p)
    spec = an.general_delayed_spectrum(an.find_general_orbit(model, period="T"))
    for case in ("A", "B"):
        np.testing.assert_allclose(spec.multipliers[case], ref.multipliers[case], atol=1e-11)
    assert abs(spec.rate - ref.rate) < spec.rate_error + ref.rate_error


@pytest.mark.parametrize("Q", [-0.05, 0.05])
def test_smooth_orbit_delayed_radius_matches_the_simulated_contraction(Q):
    """An orbit without events (A = 0.1: the Duffing oscillator stays off its stop).

    One flight of one period, no saltation: the collocated linear delay equation with a
    time-dependent A(t) (the cubic term). Both pieces are the same matrix; its spectral radius
    against the oracle's contraction over periods 12-24 (measured differences 0.1-0.3%; the
    frozen-delay multipliers, 0.770, are 2-6% away): 1% is asserted. Without a delayed
    jump the map is linear: the rate is the spectral radius.
    """
    model = delayed_duffing(Q, 1).replace(A=0.1)
    orbit = an.find_general_orbit(model)
    assert orbit.events == ()
    spec = an.general_delayed_spectrum(orbit)
    assert spec.radius["A"] == pytest.approx(spec.radius["B"], rel=1e-12)
    y0, P = orbit.state(0.0), orbit.period
    d = model.definition()
    d["initial"] = {"state": {"x": float(y0[0]), "v": float(y0[1])}}
    run = reference_simulate_general(GeneralModel.from_dict(d), 24 * P, rtol=1e-11, atol=1e-13)
    dev = [np.linalg.norm(run.state(n * P, side="left") - y0) for n in (12, 24)]
    measured = (dev[1] / dev[0]) ** (1 / 12)
    assert measured == pytest.approx(spec.radius["A"], rel=0.01)
    assert spec.rate == spec.radius["A"]
