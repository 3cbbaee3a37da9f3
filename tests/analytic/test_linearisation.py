"""Equivalent linearisation of the delayed loop, eq. (8), against the exact DDE root."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from vibroimpact.analysis import (
    dde_root_near_resonance,
    equivalent_linearisation,
    periodic_orbit_closed_form,
    periodic_orbit_linearised,
)
from vibroimpact.errors import ParameterError
from vibroimpact.models import OneDOF


def test_no_loop_is_the_plain_oscillator():
    m = OneDOF(omega_ratio=0.99)
    lin = equivalent_linearisation(m)
    assert lin.h_e == pytest.approx(m.c / 2, rel=1e-15)
    assert lin.alpha_e == pytest.approx(m.alpha, rel=1e-15)
    # without delay terms the DDE root is the ODE root -c/2 + i lambda1 (Newton to 1e-14)
    z = dde_root_near_resonance(m)
    assert z == pytest.approx(complex(-m.c / 2, math.sqrt(m.alpha**2 - m.c**2 / 4)), rel=1e-13)
    o_lin = periodic_orbit_linearised(m)
    o = periodic_orbit_closed_form(m)
    for a, b in zip(o_lin, o, strict=True):
        assert (a.v_minus, a.theta, a.C, a.D) == pytest.approx((b.v_minus, b.theta, b.C, b.D))


def test_dde_root_solves_the_characteristic_equation():
    m = OneDOF(omega_ratio=0.9, p=0.05, q=-0.03)
    z = dde_root_near_resonance(m)
    f = z**2 + m.c * z + m.alpha**2 - (m.S + m.Q * z) * (1 - cmath.exp(-z * m.T))
    assert abs(f) < 1e-12 * m.alpha**2


@pytest.mark.parametrize("ratio", [0.9, 0.99])
def test_h_e_alpha_e_are_first_order_in_the_gains(ratio):
    # Scale c, S, Q together by eps: eq. (8) is the first-order expansion of the root near
    # i alpha, so |root - (-h_e + i alpha_e)| = O(eps^2). We check the error is below 5 eps^2
    # (the measured constant is ~3.2 for ratio 0.9) and that it drops by 4 +- 10% when eps halves:
    # a wrong sign or factor in eq. (8) gives an O(eps) error and a ratio of 2.
    errs = []
    for eps in (4e-3, 2e-3, 1e-3):
        m = OneDOF(omega_ratio=ratio, c1=2 * eps, p=3 * eps, q=-2 * eps)
        lin = equivalent_linearisation(m)
        z = dde_root_near_resonance(m)
        err = abs(z - complex(-lin.h_e, lin.alpha_e))
        assert err < 5 * eps**2
        # the loop's first-order contribution is much larger than the error (test not vacuous)
        assert abs(complex(-lin.h_e + m.c / 2, lin.alpha_e - m.alpha)) > 5 * err
        errs.append(err)
    for a, b in zip(errs, errs[1:], strict=False):
        assert 3.6 < a / b < 4.4


def test_paper_case_sign_of_the_loop_effect():
    # In the paper's case (q = -0.01, omega/alpha = 0.99) the first-order loop term
    # Q (1 - cos alpha T) / 2 ~ 1e-5 is smaller than the neglected cross term ~ c Q T: eq. (8)
    # says the loop adds damping, the exact root says it removes some. Pinned to 1e-6 relative
    # (far above Newton's 1e-14, far below the 1% difference). See docs/corrections.md.
    m = OneDOF(omega_ratio=0.99, q=-0.01)
    lin = equivalent_linearisation(m)
    exact = equivalent_linearisation(m, method="dde")
    assert lin.h_e == pytest.approx(0.0100100666, rel=1e-6)
    assert exact.h_e == pytest.approx(0.0098966508, rel=1e-6)
    assert lin.h_e > m.c / 2 > exact.h_e
    assert exact.lam == pytest.approx(dde_root_near_resonance(m).imag, rel=1e-14)


@pytest.mark.parametrize(
    "params",
    [
        dict(omega_ratio=0.99, q=-0.01),
        dict(omega_ratio=0.9, p=0.05, q=-0.03),
        dict(omega_ratio=1.3, p=-0.2, q=0.02),
        dict(omega_ratio=0.7, p=0.3, q=0.05, k=2),
    ],
)
def test_eq8_coefficients_by_harmonic_balance(params):
    # An independent derivation of eq. (8): on x = a cos(alpha t), sample the delay force
    # f(t) = S [x(t) - x(t - T)] + Q [x'(t) - x'(t - T)] over one period 2 pi / alpha and take its
    # first Fourier coefficients (trapezoid rule on a periodic grid: exact for a trigonometric
    # polynomial of degree 1, error ~1e-16). Balancing f = A x + B x' gives
    # x'' + (c - B) x' + (alpha^2 - A) x = 0: h_e = (c - B) / 2 exactly, and to first order in the
    # gains alpha_e = alpha - A / (2 alpha). The project's eq. (8) must agree to rounding
    # (rel 1e-12, 1e4 ulps of the O(1) terms); a wrong sign or a swapped sin/cos fails by O(gain).
    m = OneDOF(**params)
    alpha, c, S, Q, T = m.alpha, m.c, m.S, m.Q, m.T
    a = 0.37
    n = 64
    t = np.arange(n) * (2 * math.pi / alpha) / n
    x, xd = a * np.cos(alpha * t), a * np.cos(alpha * (t - T))
    v, vd = -a * alpha * np.sin(alpha * t), -a * alpha * np.sin(alpha * (t - T))
    f = S * (x - xd) + Q * (v - vd)
    a1 = 2 * np.mean(f * np.cos(alpha * t))
    b1 = 2 * np.mean(f * np.sin(alpha * t))
    A, B = a1 / a, -b1 / (a * alpha)
    # the sampled force is exactly A x + B x' (first harmonic only): no higher harmonics left
    np.testing.assert_allclose(f, A * x + B * v, atol=1e-13 * max(1.0, np.max(np.abs(f))))
    lin = equivalent_linearisation(m)
    assert lin.h_e == pytest.approx((c - B) / 2, rel=1e-12)
    assert lin.alpha_e == pytest.approx(alpha - A / (2 * alpha), rel=1e-12)
    # the loop matters in these cases (the check is not the loop-free identity)
    assert abs(B) + abs(A) > 1e-4


def test_bad_method():
    with pytest.raises(ParameterError):
        equivalent_linearisation(OneDOF(omega_ratio=0.99), method="exact")
