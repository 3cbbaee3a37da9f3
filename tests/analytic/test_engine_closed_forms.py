"""The engine against closed forms: free flight, the bouncing ball, chatter, the first delay.

Provenance: exact solutions of linear ODEs (matrix exponential, scipy.linalg.expm) and the
geometric series of a mass bouncing on a stop under a constant force.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import tolerances as tol
import vibroimpact as vi


def linear_exact(M, C, K, f, omega, y0, t, G_extra=None, const=None):
    """Exact solution of M x'' + C x' + K x = f cos(omega t) + const, by the matrix exponential.

    The particular solution is the harmonic steady state plus the static response to ``const``;
    the homogeneous part is expm(A t) applied to the initial mismatch.
    """
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    Z = K - omega**2 * M + 1j * omega * C  # complex amplitude: Z X = f
    X = np.linalg.solve(Z, f.astype(complex))
    xs = np.zeros(n) if const is None else np.linalg.solve(K, const)

    def particular(tt):
        e = np.exp(1j * omega * tt)
        return np.concatenate([np.real(X * e) + xs, np.real(1j * omega * X * e)])

    y0 = np.asarray(y0, float)
    return np.array([particular(tt) + expm(A * tt) @ (y0 - particular(0.0)) for tt in t])


def test_free_flight_1dof_matches_exact_linear_solution():
    """Free flight 1-DOF matches exact linear solution."""
    # the stop is out of reach, so the run is a forced damped linear oscillator
    model = vi.preset("paper-1dof", s=1.0)
    rtol = 1e-11
    tr = vi.simulate(model, 40.0, x0=[0.01], v0=[-0.02], loop="off", rtol=rtol, atol=1e-14)
    sysm = model.system()
    t = np.linspace(0, 40, 97)
    exact = linear_exact(sysm.M, sysm.C, sysm.K, sysm.f_cos, sysm.omega, [0.01, -0.02], t)
    assert len(tr.impacts) == 0
    # global error of a DOP853 run at rtol 1e-11 over ~18 periods of an O(0.06) response:
    # 1e-11 absolute leaves a margin of 10x over what such runs show (~1e-12)
    np.testing.assert_allclose(tr.state(t), exact, rtol=0, atol=tol.FREE_FLIGHT_1DOF * rtol)


def test_free_flight_2dof_matches_exact_linear_solution():
    """Free flight 2-DOF matches exact linear solution."""
    model = vi.preset("paper-2dof", s=10.0)
    rtol = 1e-11
    tr = vi.simulate(model, 60.0, x0=[0.05, -0.02], v0=[0.0, 0.1], loop="off", rtol=rtol)
    sysm = model.system()
    t = np.linspace(0, 60, 61)
    y0 = [0.05, -0.02, 0.0, 0.1]
    exact = linear_exact(sysm.M, sysm.C, sysm.K, sysm.f_cos, sysm.omega, y0, t)
    np.testing.assert_allclose(tr.state(t), exact, rtol=0, atol=tol.FREE_FLIGHT_2DOF * rtol)


def bouncing_system(a=1.0, R=0.5, s=0.0):
    """A unit mass pushed towards a stop at s by a constant force a (omega tiny: cos = 1)."""
    return vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[0.0]],
        f_cos=[a],
        f_sin=[0.0],
        omega=1e-12,
        stops=(vi.Stop(0, s, 1, R),),
    )


def test_bouncing_ball_geometric_series():
    """Bouncing ball geometric series."""
    a, R, d = 2.0, 0.5, 0.1
    tr = vi.simulate(bouncing_system(a, R), 0.9465, x0=[-d], rtol=1e-12, atol=1e-14)
    t1 = math.sqrt(2 * d / a)
    v1 = a * t1
    expected_t = [t1]
    expected_v = [v1]
    for _ in range(8):
        expected_t.append(expected_t[-1] + 2 * R * expected_v[-1] / a)
        expected_v.append(R * expected_v[-1])
    # free flight under a constant force is a quadratic: DOP853 is exact up to rounding, so the
    # impact times carry only the location error of the refinement (< 1e-12)
    np.testing.assert_allclose(tr.impacts.t[:9], expected_t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.impacts.v_minus[:9], expected_v, rtol=1e-12)
    np.testing.assert_allclose(tr.impacts.v_plus, -R * tr.impacts.v_minus, rtol=1e-15)


def test_chatter_accumulates_at_the_geometric_limit_and_the_mass_rests():
    """Chatter accumulates at the geometric limit and the mass rests."""
    a, R, d = 1.0, 0.5, 0.05
    tr = vi.simulate(bouncing_system(a, R), 3.0, x0=[-d], rtol=1e-12, atol=1e-15)
    t1 = math.sqrt(2 * d / a)
    t_inf = t1 + 2 * R * (a * t1) / (a * (1 - R))
    rest = [e for e in tr.events if e.kind == "chatter"]
    assert len(rest) == 1
    # the sequence is cut where the next bounce would rise below atol + rtol |s| = 1e-15 and
    # the event dated at the geometric limit from the last flight (engine/chatter.py): only the
    # rounding of the impact times is left (observed 4e-13). Without the jump
    # (accumulation=False) it is cut at v_minus < chatter_velocity = 1e-9, which leaves
    # 2 R 1e-9 / (a (1 - R)) ~ 2e-9 of flight unresolved (test_hard_cases.py compares the two)
    assert abs(rest[0].t - t_inf) < 1e-11
    x_after = tr.x(np.linspace(t_inf + 1e-6, 3.0, 50))
    np.testing.assert_allclose(x_after, 0.0, atol=1e-15)


def test_plastic_impact_sticks_while_pressed():
    """Plastic impact sticks while pressed."""
    tr = vi.simulate(bouncing_system(1.0, R=0.0), 2.0, x0=[-0.02], rtol=1e-12)
    assert len(tr.impacts) == 1
    assert tr.impacts.v_plus[0] == 0.0
    assert [e.kind for e in tr.events] == ["contact"]
    np.testing.assert_allclose(tr.x(np.linspace(tr.impacts.t[0], 2.0, 20)), 0.0, atol=1e-15)


def test_first_delay_interval_is_an_ode_with_the_constant_history():
    """First delay interval is an ode with the constant history."""
    # for 0 <= t < T the delayed state is the constant initial history (x_h, v_h), so
    # M x'' + C x' + K x = f cos + Gx (x - x_h) + Gv (v - v_h) is a linear ODE with a constant
    # extra force: exact by the matrix exponential
    model = vi.preset("paper-1dof", s=1.0, p=0.3, q=-0.05)
    sysm = model.system()
    xh, vh = 0.004, -0.01
    rtol = 1e-12
    tr = vi.simulate(model, model.T, x0=[xh], v0=[vh], rtol=rtol, atol=1e-15)
    t = np.linspace(0, model.T, 25)
    exact = linear_exact(
        sysm.M,
        sysm.C - sysm.G_v,
        sysm.K - sysm.G_x,
        sysm.f_cos,
        sysm.omega,
        [xh, vh],
        t,
        const=-(sysm.G_x @ [xh] + sysm.G_v @ [vh]),
    )
    np.testing.assert_allclose(tr.state(t), exact, rtol=0, atol=tol.FIRST_DELAY * rtol)


@pytest.mark.parametrize("side", ["left", "right"])
def test_state_at_an_impact_has_both_limits(side):
    """State at an impact has both limits."""
    model = vi.preset("paper-1dof")
    tr = vi.simulate(model, 10.0)
    ti = tr.impacts.t[2]
    v = tr.v(ti, side=side)[0]
    expected = tr.impacts.v_minus[2] if side == "left" else tr.impacts.v_plus[2]
    assert v == pytest.approx(expected, rel=1e-12)
    assert tr.x(ti, side=side)[0] == pytest.approx(model.s, abs=1e-15)
