"""Coulomb friction: the dry-friction oscillator in closed form, and the 2-DOF friction law.

Stick-slip of the paper's 2-DOF system (eq. 18 with f > 0) is held to the friction law in both
phases: while the element sticks, zero relative velocity and a carried force within f; while it
slips, the equations of motion with the force -f sgn(v_1 - v_2) on mass 1 and its opposite on
mass 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tolerances as tol
import vibroimpact as vi


def test_coulomb_oscillator_closed_form():
    """The Coulomb oscillator: turning points, stick time and final position in closed form."""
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
    """Stick phases of the paper's 2-DOF model: zero relative velocity, force within f."""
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
    checked = 0
    for a, b in intervals:
        if b - a < 1e-6:
            continue
        checked += 1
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
    # both stick intervals of this run (t = 1.1-2.1 and 4.6-4.7) are long enough to check
    assert checked >= 2


def stick_intervals(tr):
    """The (start, end) of every stick phase: from a 'stick' event to the next 'slip' event."""
    out, t_stick = [], None
    for e in tr.events:
        if e.kind == "stick":
            t_stick = e.t
        elif e.kind == "slip" and t_stick is not None and "reverses" not in e.detail:
            out.append((t_stick, e.t))
            t_stick = None
    return out


def model_acceleration(sysm, tr, t, y, sgn):
    """M^-1 times the model's force at times t, states y, with the friction force -f sgn w.

    The force is eq. (18)-(19): f_cos cos + f_sin sin - C v - K x + G_x (x - x(t - T))
    + G_v (v - v(t - T)) (the loop is on throughout these runs), and Coulomb friction of
    magnitude f in the element's direction w, against the sign ``sgn`` of the relative velocity.
    """
    n = sysm.n_dof
    x, v = y[:, :n], y[:, n:]
    yd = tr.state(t - tr.T)
    force = np.outer(np.cos(sysm.omega * t), sysm.f_cos) + np.outer(
        np.sin(sysm.omega * t), sysm.f_sin
    )
    force = force - v @ sysm.C.T - x @ sysm.K.T
    force = force + (x - yd[:, :n]) @ sysm.G_x.T + (v - yd[:, n:]) @ sysm.G_v.T
    (el,) = sysm.friction
    force = force - el.f * sgn[:, None] * el.direction(n)[None, :]
    return np.linalg.solve(sysm.M, force.T).T


@pytest.mark.parametrize(
    "gains",
    [{}, {"q": -0.05, "p1": 0.01}],
    ids=["no loop", "loop on both masses"],
)
def test_two_dof_slip_phase_follows_the_equations_of_motion(gains):
    """Every step of every slip phase obeys M v' = F(t, x, v, delayed) - f sgn(v_rel) w.

    Per step [t_i, t_i + h] inside a 'free' regime (no stick, no contact), the change of
    velocity of the dense output (right limit at the start, left limit at the end, so impacts
    at step ends are excluded) must equal the 8-point Gauss integral of the model's
    acceleration along the dense output, with the friction force f sgn of the relative velocity
    at each node (one sign per step: a reversal ends a step). Tolerance: the residual divided by
    (h rtol A), A the largest acceleration of the run, below ``tol.SLIP_EQUATION`` (or
    ``tol.SLIP_EQUATION_AT_KINK`` for a step whose delayed window holds a stick or slip
    transition, a kink of the delayed velocity); an absent or reversed friction force leaves
    2 f h / m, 1e9 h rtol A. f = 0.1 gives ~30 stick and ~30
    slip phases in 120 s, with impacts; at least 20 of each must be checked.
    """
    rtol, atol = 1e-10, 1e-13
    model = vi.preset("paper-2dof", f=0.1, **gains)
    sysm = model.system()
    tr = vi.simulate(model, 120.0, rtol=rtol, atol=atol)
    assert tr.status.ok
    n = sysm.n_dof
    (el,) = sysm.friction
    w = el.direction(n)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    end = tr.t0 + tr.h
    transitions = np.array([e.t for e in tr.events if e.kind in ("stick", "slip")])
    residuals, accels, lengths, kinks = [], [], [], []
    slip_phases = 0
    for a, b, label in tr.regimes():
        if label != "free" or b - a < 1e-6:
            continue
        steps = np.nonzero((tr.t0 >= a) & (end <= b))[0]
        assert steps.size, (a, b)
        slip_phases += 1
        for i in steps:
            t0, h = tr.t0[i], tr.h[i]
            tq = t0 + 0.5 * h * (nodes + 1.0)
            y = tr.state(tq)
            sgn = np.sign(y[:, n:] @ w)
            assert np.all(sgn == sgn[0]) and sgn[0] != 0.0, (t0, h)
            acc = model_acceleration(sysm, tr, tq, y, sgn)
            dv = tr.v(t0 + h, side="left") - tr.v(t0, side="right")
            residuals.append(np.abs(dv - 0.5 * h * (weights @ acc)).max())
            accels.append(np.abs(acc).max())
            lengths.append(h)
            kinks.append(np.any((transitions > t0 - tr.T) & (transitions < t0 + h - tr.T)))
    assert slip_phases >= 20
    stick_checked = 0
    for a, b in stick_intervals(tr):
        if b - a < 1e-6:
            continue
        stick_checked += 1
        v = tr.v(np.linspace(a, b, 9)[1:-1])
        np.testing.assert_allclose(v @ w, 0.0, atol=tol.STICK_VELOCITY)
    assert stick_checked >= 20
    scaled = np.array(residuals) / (np.array(lengths) * rtol * max(accels))
    kinks = np.array(kinks)
    assert np.count_nonzero(~kinks) > 200
    assert scaled[~kinks].max() < tol.SLIP_EQUATION, scaled[~kinks].max()
    assert scaled.max() < tol.SLIP_EQUATION_AT_KINK, scaled.max()
