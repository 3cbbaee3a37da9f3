"""The exact impact map of the uncontrolled oscillator and its Jacobian; the paper's eqs. (15)-(16).

The Jacobian (implicit differentiation of the closed-form flight) is checked against central
differences of the map (root finding on the closed-form flight), its eigenvalues against the
contraction of iterates of the nonlinear map, its determinant against Liouville's formula, and
the roots of the paper's characteristic equation against the eigenvalues.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibroimpact.analysis import (
    OscillatorCoefficients,
    exact_impact_map,
    impact_map_jacobian,
    impact_map_multipliers_closed_form,
    paper_characteristic,
    periodic_orbit_closed_form,
)
from vibroimpact.models import OneDOF
from vibroimpact.paper import printed

PAPER = {"omega_ratio": 0.99}
CASES = [
    dict(PAPER),
    dict(omega_ratio=1.2, s=0.002),
    dict(omega_ratio=0.7, s=0.002, R=0.8),
    dict(omega_ratio=3.0, s=0.0005, k=2),
    dict(omega_ratio=2.4, s=0.002, k=2, R=0.5, c1=0.05),
    dict(omega_ratio=1.5, s=0.0, R=0.9, c1=0.2),
]
IDS = [",".join(f"{k}={v}" for k, v in c.items()) for c in CASES]


def _admissible(params):
    m = OneDOF(**params)
    return m, [o for o in periodic_orbit_closed_form(m) if o.admissible]


def _fd_jacobian(co, phase, v, dph, dv):
    cols = []
    for e in (np.array([dph, 0.0]), np.array([0.0, dv])):
        fp = np.array(exact_impact_map(co, phase + e[0], v + e[1]))
        fm = np.array(exact_impact_map(co, phase - e[0], v - e[1]))
        cols.append((fp - fm) / (2.0 * np.linalg.norm(e)))
    return np.column_stack(cols)


def test_map_fixed_point():
    # The closed-form orbit is a fixed point of the map (phase advances by 2 pi k). Brent's
    # method stops at ~1e-15 relative in the flight time: 1e-12 absolute is ample.
    for params in CASES:
        m, orbits = _admissible(params)
        for o in orbits:
            ph, v = exact_impact_map(o.coefficients, o.impact_phase, o.v_plus)
            assert ph - o.impact_phase == pytest.approx(2 * math.pi * m.k, abs=1e-12)
            assert v == pytest.approx(o.v_plus, abs=1e-14)


@pytest.mark.parametrize("params", CASES, ids=IDS)
def test_jacobian_against_finite_differences(params):
    # Central differences with steps 1e-6 (phase) and 1e-4 |v| (velocity): truncation error
    # ~ step^2 (~1e-8 relative), rounding ~ eps |f| / step (~1e-9); rtol 1e-5 of the largest
    # entry covers both and still catches any missing term (the x''(tau*) term alone is O(1)).
    m, orbits = _admissible(params)
    assert orbits
    for o in orbits:
        co = o.coefficients
        J = impact_map_jacobian(co, o.impact_phase, o.v_plus, tau=o.period)
        Jfd = _fd_jacobian(co, o.impact_phase, o.v_plus, 1e-6, 1e-4 * abs(o.v_plus))
        scale = np.abs(J).max()
        np.testing.assert_allclose(J, Jfd, rtol=0, atol=1e-5 * scale)
        # also away from the fixed point (the general implicit differentiation, tau found by
        # root finding)
        ph1, v1 = o.impact_phase + 0.01, 0.97 * o.v_plus
        J1 = impact_map_jacobian(co, ph1, v1)
        J1fd = _fd_jacobian(co, ph1, v1, 1e-6, 1e-4 * abs(v1))
        np.testing.assert_allclose(J1, J1fd, rtol=0, atol=1e-5 * np.abs(J1).max())


@pytest.mark.parametrize("params", CASES, ids=IDS)
def test_determinant_liouville(params):
    # det J = R^2 exp(-c * period): the flow contracts areas by exp(-c tau) and the transversal
    # section factors v+/v- of both ends cancel with the restitution at the fixed point. An
    # identity, so to rounding (1e-12 relative).
    m, orbits = _admissible(params)
    for o in orbits:
        st = impact_map_multipliers_closed_form(m, o.branch)
        assert np.linalg.det(st.jacobian) == pytest.approx(
            m.R**2 * math.exp(-m.c * o.period), rel=1e-12
        )


@pytest.mark.parametrize("params", CASES, ids=IDS)
def test_multipliers_from_iterates(params):
    # Independent of the Jacobian: iterate the nonlinear exact map from a small perturbation
    # (1e-7 relative) and fit the linear map d_{n+1} = A d_n to the iterates by least squares.
    # Nonlinear terms are O(perturbation) ~ 1e-6 relative, hence rtol 1e-4 on the eigenvalues.
    m, orbits = _admissible(params)
    for o in orbits:
        st = impact_map_multipliers_closed_form(m, o.branch)
        if st.abs_gamma > 1.0:
            n_it, d0 = 6, 1e-9  # unstable: fewer steps so the iterates stay small
        else:
            n_it, d0 = 8, 1e-7
        co = o.coefficients
        ref = np.array([o.impact_phase, o.v_plus])
        scale = np.array([1.0, abs(o.v_plus)])
        ph, v = o.impact_phase + d0, o.v_plus * (1.0 + 0.5 * d0)
        ds = []
        for _ in range(n_it):
            ds.append((np.array([ph, v]) - ref) / scale)
            ph, v = exact_impact_map(co, ph, v)
            ph -= 2 * math.pi * m.k
        X, Y = np.array(ds[:-1]).T, np.array(ds[1:]).T
        A = Y @ np.linalg.pinv(X)
        got = np.sort_complex(np.linalg.eigvals(A))
        want = np.sort_complex(np.array(st.multipliers))
        np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-4 * st.abs_gamma)
        # the growth/contraction per step (geometric mean over the run) of the dominant
        # eigen-coordinate must be max |multiplier| (nonlinear drift ~1e-6 per step: rtol 1e-4;
        # the weak coordinate of a real pair is swamped by the dominant one's quadratic terms)
        w, V = np.linalg.eig(np.diag(1 / scale) @ st.jacobian @ np.diag(scale))
        c = np.linalg.solve(V, np.array(ds).T)
        i = int(np.argmax(np.abs(w)))
        ratio = abs(c[i, -1] / c[i, 0]) ** (1.0 / (n_it - 1))
        assert ratio == pytest.approx(st.abs_gamma, rel=1e-4)


@pytest.mark.parametrize("params", CASES, ids=IDS)
def test_paper_characteristic_equals_exact_map_uncontrolled(params):
    # For S = Q = 0 the roots of b2 g^2 + b1 g + b0 (eq. 16 as printed) are the eigenvalues of
    # the exact map: both are exact, so they agree to rounding (1e-9 relative; b0, b1, b2 are
    # ~1e-3 and computed from sums of terms of that size).
    m = OneDOF(**params)
    for o in periodic_orbit_closed_form(m):
        p = paper_characteristic(m, o.branch)
        e = impact_map_multipliers_closed_form(m, o.branch)
        np.testing.assert_allclose(
            np.sort_complex(np.array(p.gamma)),
            np.sort_complex(np.array(e.multipliers)),
            rtol=1e-9,
            atol=1e-9 * e.abs_gamma,
        )
        # product of the roots: R^2 exp(-4 beta h) (see docs/corrections.md)
        assert p.b0 / p.b2 == pytest.approx(m.R**2 * math.exp(-m.c * o.period), rel=1e-10)


def test_paper_characteristic_equals_exact_map_of_the_linearised_system():
    # With the loop, eq. (15) on orbit (9) is the exact map of the equivalent linear oscillator.
    for q in (-0.01, 0.05):
        m = OneDOF(omega_ratio=0.99, q=q, p=0.02)
        p = paper_characteristic(m, 1)
        e = impact_map_multipliers_closed_form(m, 1, linearised=True)
        np.testing.assert_allclose(
            np.sort_complex(np.array(p.gamma)),
            np.sort_complex(np.array(e.multipliers)),
            rtol=1e-9,
        )


def test_printed_b1_typo_changes_the_roots():
    # Eq. (15) printed as b1 g^2 + b1 g + b0: its roots differ from the exact multipliers.
    m = OneDOF(**PAPER)
    p = paper_characteristic(m, 1)
    e = impact_map_multipliers_closed_form(m, 1)
    wrong = printed.characteristic_roots(p.b2, p.b1, p.b0)
    assert abs(max(abs(z) for z in wrong) - e.abs_gamma) > 0.05


def test_map_rejects_sticking():
    from vibroimpact.errors import SimulationError

    co = OscillatorCoefficients.from_model(OneDOF(**PAPER))
    # leaving the stop upwards (v_plus > 0) is not a flight
    with pytest.raises(SimulationError):
        exact_impact_map(co, 0.0, 0.01)
