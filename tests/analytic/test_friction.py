"""Coulomb friction: the classical dry-friction oscillator in closed form, and stick-slip of the
paper's 2-DOF system (eq. 18 with f > 0) held to its own sticking conditions."""

from __future__ import annotations

import math

import numpy as np

import vibroimpact as vi


def test_coulomb_oscillator_closed_form():
    # m x'' + k x = -f sgn(x'), from rest at x0: each half period pi/w0 the amplitude drops by
    # 2 f / k; the mass sticks for good at the first turning point with k |x| <= f
    m, k, f, x0 = 1.0, 4.0, 0.3, 1.0
    sysm = vi.LinearSystem(
        M=[[m]],
        C=[[0.0]],
        K=[[k]],
        f_cos=[0.0],
        f_sin=[0.0],
        omega=1.0,
        friction=(vi.Friction(0, None, f),),
    )
    tr = vi.simulate(sysm, 14.0, x0=[x0], rtol=1e-12, atol=1e-14)
    w0 = math.sqrt(k / m)
    amp, n = x0, 0
    while k * amp > f:
        amp = amp - 2 * f / k
        n += 1
    x_final = (-1) ** n * amp
    sticks = [e for e in tr.events if e.kind == "stick"]
    assert len(sticks) == 1
    # event location on the interpolant, then one real step: 1e-9 in time at rtol 1e-12
    assert abs(sticks[0].t - n * math.pi / w0) < 1e-9
    np.testing.assert_allclose(tr.x(np.linspace(sticks[0].t, 14.0, 11)), x_final, atol=1e-10)
    np.testing.assert_allclose(tr.v(np.linspace(sticks[0].t, 14.0, 11)), 0.0, atol=1e-12)
    # turning points in between: alternating amplitudes x0 - 2 j f / k
    turns = [e.t for e in tr.events if e.kind == "slip"][1:]
    x_turns = tr.x(np.array(turns))[:, 0]
    expected = [(-1) ** j * (x0 - 2 * j * f / k) for j in range(1, n)]
    np.testing.assert_allclose(x_turns, expected, atol=1e-10)


def test_two_dof_stick_slip_respects_the_friction_law():
    model = vi.preset("paper-2dof", f=0.02)
    tr = vi.simulate(model, 120.0)
    assert tr.status.ok
    kinds = {e.kind for e in tr.events}
    assert "stick" in kinds and "slip" in kinds
    sysm = model.system()
    # rebuild the stick intervals from the events and check them against the law
    t_stick = None
    intervals = []
    for e in tr.events:
        if e.kind == "stick":
            t_stick = e.t
        elif e.kind == "slip" and t_stick is not None and "reverses" not in e.detail:
            intervals.append((t_stick, e.t))
            t_stick = None
    assert intervals
    for a, b in intervals:
        if b - a < 1e-6:
            continue
        t = np.linspace(a, b, 9)[1:-1]
        v = tr.v(t)
        # sticking: the relative velocity stays zero to rounding
        np.testing.assert_allclose(v[:, 0] - v[:, 1], 0.0, atol=1e-12)
        # and the force the contact carries stays within f: from mass 1's equation of motion
        x = tr.x(t)
        dt = 1e-5 * (b - a)
        acc = (tr.v(t + dt)[:, 0] - tr.v(t - dt)[:, 0]) / (2 * dt)
        wt = sysm.omega * t
        free = sysm.f_cos[0] * np.cos(wt) - sysm.C[0] @ v.T - sysm.K[0] @ x.T
        friction_force = sysm.M[0, 0] * acc - free
        # central difference inside the interval: error ~ dt^2 v''' ~ 1e-9, far below f = 0.02
        assert np.all(np.abs(friction_force) <= model.f + 1e-7)
