"""The closed-form k-periodic one-impact orbit, eqs. (3)-(6) of the paper (corrected).

Checked against its own boundary conditions (4), against an independent integration of the
free flight (scipy's DOP853), against an independent 4x4 linear solve of the boundary
conditions, and for the printed typos of eqs. (3) and (5) (docs/corrections.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vibroimpact.analysis import (
    OscillatorCoefficients,
    periodic_orbit_closed_form,
    periodic_orbit_from_coefficients,
)
from vibroimpact.errors import NoOrbitError, ParameterError
from vibroimpact.models import OneDOF
from vibroimpact.paper import printed

PAPER = {"omega_ratio": 0.99}  # the paper's section 3.2 case (the OneDOF defaults)

# (model parameters, {branch: admissible}) for k = 1, 2, and other R, s, omega, c.
CASES = [
    (dict(PAPER), {1: True, 2: False}),
    (dict(omega_ratio=0.99, k=2), {1: False, 2: False}),
    (dict(omega_ratio=1.2, s=0.002), {1: True, 2: False}),
    (dict(omega_ratio=0.7, s=0.002, R=0.8), {1: True, 2: False}),
    (dict(omega_ratio=3.0, s=0.0005, k=2), {1: True, 2: True}),
    (dict(omega_ratio=2.4, s=0.002, k=2, R=0.5, c1=0.05), {1: True, 2: True}),
    (dict(omega_ratio=1.5, s=0.0, R=0.9, c1=0.2), {1: True, 2: False}),
]
IDS = [",".join(f"{k}={v}" for k, v in c[0].items()) for c in CASES]


def _integrate(orbit, t_end=None, dense=False):
    """Free flight from (s, v_plus) at the absolute impact time, excitation P0 cos(omega t)."""
    co = orbit.coefficients

    def f(t, y):
        return [y[1], co.P0 * math.cos(co.omega * t) - co.c * y[1] - co.alpha**2 * y[0]]

    t0 = orbit.t_impact
    t1 = t0 + (orbit.period if t_end is None else t_end)
    return solve_ivp(
        f,
        (t0, t1),
        [co.s, orbit.v_plus],
        method="DOP853",
        rtol=1e-12,
        atol=1e-16,
        dense_output=dense,
    )


@pytest.mark.parametrize(("params", "admissible"), CASES, ids=IDS)
def test_boundary_conditions(params, admissible):
    # The closed form is evaluated from O(1) operations on numbers of size <= F1 ~ 0.1, so the
    # conditions (4) hold to rounding; 1e-12 (absolute, in m and m/s) leaves a 10^3 margin.
    m = OneDOF(**params)
    orbits = periodic_orbit_closed_form(m)
    assert [o.branch for o in orbits] == [1, 2]
    for o in orbits:
        assert abs(o.x(0.0) - m.s) < 1e-12
        assert abs(o.x(o.period, left=True) - m.s) < 1e-12
        assert abs(o.v(0.0) - o.v_plus) < 1e-12
        assert abs(o.v(o.period, left=True) - o.v_minus) < 1e-12
        assert o.v_plus == pytest.approx(-m.R * o.v_minus, rel=1e-15)
        assert o.period == pytest.approx(2 * math.pi * m.k / m.omega, rel=1e-15)
        assert o.admissible is admissible[o.branch]


@pytest.mark.parametrize(("params", "admissible"), CASES, ids=IDS)
def test_against_independent_integration(params, admissible):
    # DOP853 at rtol=1e-12 over <= 2 excitation periods: global error ~1e-11 relative to the
    # state (~1e-2), so 1e-8 on x (m) and v (m/s) is a safe bound that a wrong phase, C, D or
    # v_minus (errors >= 1e-6 for any typo) cannot pass.
    m = OneDOF(**params)
    for o in periodic_orbit_closed_form(m):
        sol = _integrate(o, dense=True)
        assert abs(sol.y[0, -1] - m.s) < 1e-8
        assert abs(sol.y[1, -1] - o.v_minus) < 1e-8
        t = np.linspace(0.0, o.period, 101)[1:-1]  # the flight's interior (v jumps at the ends)
        xs, vs = sol.sol(o.t_impact + t)
        np.testing.assert_allclose(o.x(t), xs, rtol=0, atol=1e-8)
        np.testing.assert_allclose(o.v(t), vs, rtol=0, atol=1e-8)


@pytest.mark.parametrize(("params", "admissible"), CASES, ids=IDS)
def test_admissibility_by_brute_force(params, admissible):
    # Independent check of the flag and the gap margin: a 2*10^5-point sampling of the flight.
    # The margin is refined by a bounded minimisation; at a local maximum of x the sampled value
    # is off by at most (x'' / 2) dt^2 ~ 1e-11, hence the 1e-9 tolerance.
    m = OneDOF(**params)
    for o in periodic_orbit_closed_form(m):
        t = np.linspace(0.0, o.period, 200_001)[1:-1]
        gap = m.s - o.x(t)
        inside = np.all(gap > 0.0)
        assert o.admissible == bool(inside and o.v_minus > 0.0)
        interior_min = (gap[1:-1] <= gap[:-2]) & (gap[1:-1] <= gap[2:])
        if o.gap_margin == math.inf:
            assert inside and not np.any(interior_min)
        else:
            cand = gap[1:-1][interior_min]
            if gap[0] <= 0.0:
                cand = np.append(cand, gap[0])
            if gap[-1] <= 0.0:
                cand = np.append(cand, gap[-1])
            assert o.gap_margin == pytest.approx(cand.min(), abs=1e-9)


def test_paper_case_branches():
    # The paper's case: branch 1 (v- > 0) is the physical orbit, branch 2 has v- < 0.
    o1, o2 = periodic_orbit_closed_form(OneDOF(**PAPER))
    assert o1.admissible and o1.v_minus > 0.0 and 0.0 < o1.gap_margin < 1e-3
    assert not o2.admissible and o2.v_minus < 0.0
    # pinned values (docs/corrections.md), to 1e-9 relative: far above rounding, far below any
    # change of formula
    assert o1.v_minus == pytest.approx(0.006765068487, rel=1e-9)
    assert o1.theta == pytest.approx(-0.3441830687, rel=1e-9)
    assert o2.v_minus == pytest.approx(-0.006873290146, rel=1e-9)
    assert o2.theta == pytest.approx(2.791669472, rel=1e-9)


def test_periodic_extension_and_absolute_time():
    o = periodic_orbit_closed_form(OneDOF(**PAPER))[0]
    t = np.linspace(0.1, 0.9, 7) * o.period
    np.testing.assert_allclose(o.x(t + 3 * o.period), o.x(t), rtol=0, atol=1e-15)
    assert o.v(2 * o.period) == pytest.approx(o.v_plus, abs=1e-15)
    assert o.v(2 * o.period, left=True) == pytest.approx(o.v_minus, abs=1e-15)
    # x_abs(t) = x(t - t_impact) solves the ODE with P0 cos(omega t): check the acceleration
    co = o.coefficients
    ts = o.t_impact + t
    xa, va, aa = o.x(ts - o.t_impact), o.v(ts - o.t_impact), o.a(ts - o.t_impact)
    resid = aa + co.c * va + co.alpha**2 * xa - co.P0 * np.cos(co.omega * ts)
    assert np.max(np.abs(resid)) < 1e-15
    # and the second derivative of x by central differences agrees with a() (O(h^2) = 1e-8)
    h = 1e-4
    fd = (o.x(t + h) - 2 * o.x(t) + o.x(t - h)) / h**2
    np.testing.assert_allclose(fd, o.a(t), rtol=0, atol=1e-6)


def _linear_solve(co, k, F1, v):
    """C, D, cos theta, sin theta from the four boundary conditions, by linear algebra."""
    lam = math.sqrt(co.alpha**2 - co.c**2 / 4)
    beta = math.pi * k / co.omega
    ph, E, h, w = 2 * beta * lam, math.exp(-beta * co.c), co.c / 2, co.omega
    A = np.array(
        [
            [1.0, 0.0, F1, 0.0],
            [-h, lam, 0.0, -F1 * w],
            [E * math.cos(ph), E * math.sin(ph), F1, 0.0],
            [
                E * (-h * math.cos(ph) - lam * math.sin(ph)),
                E * (-h * math.sin(ph) + lam * math.cos(ph)),
                0.0,
                -F1 * w,
            ],
        ]
    )
    return np.linalg.solve(A, [co.s, -co.R * v, co.s, v])


@pytest.mark.parametrize(("params", "admissible"), CASES, ids=IDS)
def test_printed_L_M_and_quadratic_are_right(params, admissible):
    # Eq. (6) and the v_minus formula of eq. (5) as printed (with the corrected F1) against
    # the 4x4 solve: sin theta = L v, cos theta = s/F1 - M v. Conditioning of the 4x4 system
    # is ~1e4 here, so 1e-10 relative is a safe tolerance.
    m = OneDOF(**params)
    co = OscillatorCoefficients.from_model(m)
    F1 = periodic_orbit_closed_form(m)[0].F1
    L, M = printed.LM(co, m.k, F1)
    z0, z1 = _linear_solve(co, m.k, F1, 0.0), _linear_solve(co, m.k, F1, 1.0)
    assert z0[3] == pytest.approx(0.0, abs=1e-12) and z0[2] == pytest.approx(m.s / F1, rel=1e-10)
    assert z1[3] - z0[3] == pytest.approx(L, rel=1e-10)
    assert z0[2] - z1[2] == pytest.approx(M, rel=1e-10)
    vp, vm = printed.v_minus(m.s, F1, L, M)
    for o, v in zip(periodic_orbit_closed_form(m), (vp, vm), strict=True):
        assert o.v_minus == pytest.approx(v, rel=1e-10)
        z = _linear_solve(co, m.k, F1, o.v_minus)
        assert z[2] ** 2 + z[3] ** 2 == pytest.approx(1.0, abs=1e-12)
        assert (o.C, o.D) == pytest.approx((z[0], z[1]), rel=1e-9, abs=1e-15)


def test_printed_F1_is_wrong_and_matters():
    # Eq. (3) prints sqrt((alpha^2 - omega^2) + c^2 omega^2): the forced response must satisfy
    # F1 |alpha^2 - omega^2 + i c omega| = P0, which only the corrected F1 does.
    m = OneDOF(**PAPER)
    co = OscillatorCoefficients.from_model(m)
    o = periodic_orbit_closed_form(m)[0]
    z = abs(complex(co.alpha**2 - co.omega**2, co.c * co.omega))
    assert o.F1 * z == pytest.approx(co.P0, rel=1e-14)
    Fp = printed.F1(co)
    assert abs(Fp * z / co.P0 - 1.0) > 0.5  # printed: 0.42 P0
    # The printed F1 fed into the (correct) eqs. (5)-(6) gives a "v_minus" that the true flight
    # does not reproduce: it misses the stop by far more than the integration error (1e-10).
    L, M = printed.LM(co, 1, Fp)
    v = printed.v_minus(co.s, Fp, L, M)[0]
    sin_t, cos_t = L * v, co.s / Fp - M * v
    theta = math.atan2(sin_t, cos_t)
    t0 = (theta + math.atan2(co.c * co.omega, co.alpha**2 - co.omega**2)) / co.omega

    def f(t, y):
        return [y[1], co.P0 * math.cos(co.omega * t) - co.c * y[1] - co.alpha**2 * y[0]]

    sol = solve_ivp(
        f, (t0, t0 + o.period), [co.s, -co.R * v], method="DOP853", rtol=1e-12, atol=1e-16
    )
    miss = math.hypot(sol.y[0, -1] - co.s, (sol.y[1, -1] - v) / co.omega)
    assert miss > 1e-4


def test_sin_2beta_lambda_zero_is_regular():
    # omega = 2 lambda1 / 3 makes sin(2 beta lambda1) = 0: the printed D = C(...)/sin is 0/0,
    # the form used here is finite and the orbit still checks against the integrator (1e-8 as
    # in test_against_independent_integration).
    alpha, c = 2.0, 0.05
    lam = math.sqrt(alpha**2 - c**2 / 4)
    co = OscillatorCoefficients(c=c, alpha=alpha, P0=0.01, omega=2 * lam / 3, R=0.7, s=0.001)
    orbits = periodic_orbit_from_coefficients(co, 1)
    assert abs(math.sin(lam * orbits[0].period)) < 1e-14
    for o in orbits:
        assert math.isfinite(o.D) and abs(o.C) < 1e-15
        sol = _integrate(o)
        assert abs(sol.y[0, -1] - co.s) < 1e-8 and abs(sol.y[1, -1] - o.v_minus) < 1e-8


@pytest.mark.parametrize(
    ("params", "match"),
    [
        (dict(PAPER, y0=0.0), "P0 = 0"),
        (dict(PAPER, c1=6.0), "overdamped"),
        (dict(omega_ratio=1.0, c1=0.0), "exact resonance"),
        (dict(omega_ratio=2.0, c1=0.0, k=2), "Delta"),
        (dict(PAPER, s=1.0), "discriminant"),
    ],
    ids=[
        "no forcing",
        "overdamped",
        "undamped resonance",
        "2beta-periodic free motion",
        "negative discriminant",
    ],
)
def test_no_orbit(params, match):
    with pytest.raises(NoOrbitError, match=match):
        periodic_orbit_closed_form(OneDOF(**params))


def test_loop_with_other_k_is_rejected():
    with pytest.raises(ParameterError):
        periodic_orbit_closed_form(OneDOF(omega_ratio=0.99, q=-0.01), k=2)
    # without a loop any k is an orbit of the model
    assert len(periodic_orbit_closed_form(OneDOF(omega_ratio=0.99), k=2)) == 2


def test_never_nan():
    # A sweep through resonance and over s: every returned number is finite or +inf (the gap
    # margin when the flight has no interior approach); the rest raise NoOrbitError.
    # Count guard: with s = 0 the discriminant L^2 (1 - s^2/F1^2) + M^2 of eq. (5) is L^2 + M^2,
    # positive at every one of the 38 frequencies (c > 0, P0 != 0, underdamped), so at least
    # those 38 cases must produce orbits; a closed form that raises everywhere fails here.
    produced = 0
    for r in np.linspace(0.3, 4.0, 38):
        for s in (-0.02, 0.0, 0.0005, 0.05):
            try:
                orbits = periodic_orbit_closed_form(OneDOF(omega_ratio=float(r), s=s))
            except NoOrbitError:
                continue
            produced += 1
            for o in orbits:
                vals = [o.v_minus, o.v_plus, o.theta, o.C, o.D, o.F1, o.lambda1, o.impact_phase]
                assert all(math.isfinite(v) for v in vals)
                assert not math.isnan(o.gap_margin)
    assert produced >= 38
