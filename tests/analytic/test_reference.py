"""The reference integrator (scipy solve_ivp) against closed forms and an independent DDE method."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibroimpact.engine.reference import reference_simulate
from vibroimpact.errors import ParameterError
from vibroimpact.models import Friction, LinearSystem, OneDOF, Stop

FAR = Stop(dof=0, position=1e3, side=1, R=0.65)  # never reached


def forced(m, c, k, w, F, G, P, x0, v0, t):
    """Exact solution of m x'' + c x' + k x = F cos(w t) + G sin(w t) + P, underdamped.

    Particular part A cos + B sin + P/k, with (k - m w^2) A + c w B = F and
    -c w A + (k - m w^2) B = G; homogeneous part exp(-z t) (C1 cos(wd t) + C2 sin(wd t)),
    z = c / 2m, wd = sqrt(k/m - z^2), fitted to x(0) = x0, x'(0) = v0.
    """
    t = np.asarray(t, dtype=float)
    A, B = np.linalg.solve([[k - m * w**2, c * w], [-c * w, k - m * w**2]], [F, G])
    xs = P / k
    z = c / (2 * m)
    wd = math.sqrt(k / m - z**2)
    C1 = x0 - A - xs
    C2 = (v0 - B * w + z * C1) / wd
    e = np.exp(-z * t)
    cd, sd = np.cos(wd * t), np.sin(wd * t)
    x = e * (C1 * cd + C2 * sd) + A * np.cos(w * t) + B * np.sin(w * t) + xs
    v = (
        e * (-z * (C1 * cd + C2 * sd) + wd * (-C1 * sd + C2 * cd))
        - A * w * np.sin(w * t)
        + B * w * np.cos(w * t)
    )
    return x, v


def one_dof(m, c, k, w, F, G=0.0, stop=FAR, gx=0.0, gv=0.0, T=1.0):
    """A 1-DOF LinearSystem m x'' + c x' + k x = F cos + G sin + loop, with one stop."""
    return LinearSystem(
        M=[[m]], C=[[c]], K=[[k]], f_cos=[F], f_sin=[G], omega=w, stops=(stop,),
        G_x=[[gx]], G_v=[[gv]], delay=T,
    )  # fmt: skip


# --- (1) free flight: forced damped oscillator -------------------------------------------------


def test_free_flight_matches_closed_form():
    """Free flight matches closed form."""
    m, c, k, w, F, G = 2.0, 0.3, 5.0, 1.3, 1.2, -0.4
    x0, v0 = 0.3, -0.7
    sys_ = one_dof(m, c, k, w, F, G)
    r = reference_simulate(sys_, 20.0, x0=[x0], v0=[v0])
    assert r.n_impacts == 0
    t = np.linspace(0.0, 20.0, 2001)
    x, v = r.evaluate(t)
    xe, ve = forced(m, c, k, w, F, G, 0.0, x0, v0, t)
    scale = max(np.abs(xe).max(), np.abs(ve).max())
    assert np.abs(x[:, 0] - xe).max() < 1e-9 * scale
    assert np.abs(v[:, 0] - ve).max() < 1e-9 * scale
    # left and right limits agree where nothing jumps
    xl, vl = r.evaluate(t, side="left")
    assert np.abs(xl - x).max() < 1e-12 * scale and np.abs(vl - v).max() < 1e-12 * scale


# --- (2) the bouncing ball: a geometric series of impacts ---------------------------------------


@pytest.mark.parametrize("side", [1, -1])
def test_bouncing_ball_geometric_series(side):
    """Bouncing ball geometric series."""
    a, d, R, s = 1.0, 0.5, 0.5, 0.2  # acceleration toward the stop, start distance, restitution
    stop = Stop(dof=0, position=s, side=side, R=R)
    # omega tiny: cos(omega t) = 1 to 1e-16 over the run, so the force is the constant side * a
    sys_ = one_dof(1.0, 0.0, 0.0, 1e-9, side * a, stop=stop)
    n = 9
    t1 = math.sqrt(2 * d / a)
    v1 = a * t1
    vk = v1 * R ** np.arange(n)  # v_minus of impact k
    tk = t1 + np.concatenate([[0.0], np.cumsum(2 * R * vk[:-1] / a)])
    t_end = tk[-1] + R * vk[-1] / a  # half the next flight, well before the accumulation point
    r = reference_simulate(sys_, t_end, x0=[s - side * d])
    assert r.n_impacts == n
    np.testing.assert_allclose(r.impact_times, tk, rtol=1e-9, atol=0)
    np.testing.assert_allclose(r.v_minus, vk, rtol=1e-9, atol=0)
    np.testing.assert_allclose(r.v_plus, -R * vk, rtol=1e-9, atol=0)
    assert np.all(r.impact_dof == 0) and np.all(r.impact_stop == 0)
    # left / right limits at the impacts
    xl, vl = r.evaluate(r.impact_times, side="left")
    xr, vr = r.evaluate(r.impact_times, side="right")
    np.testing.assert_allclose(side * vl[:, 0], r.v_minus, rtol=1e-12)
    np.testing.assert_allclose(side * vr[:, 0], r.v_plus, rtol=1e-12)
    assert np.all(xr[:, 0] == s)
    assert np.abs(xl[:, 0] - s).max() < 1e-12
    # free flight between impacts is the exact parabola
    t = np.linspace(tk[2] + 1e-3, tk[3] - 1e-3, 101)
    x, _ = r.evaluate(t)
    xe = s - side * (R * vk[2] * (t - tk[2]) - 0.5 * a * (t - tk[2]) ** 2)
    assert np.abs(x[:, 0] - xe).max() < 1e-12


# --- (3) the delay loop without stop: exact on [0, T), independent RK4 method of steps after ----


def rk4_method_of_steps(m, c, k, w, F, gx, gv, T, x0, v0, N, n_periods):
    """Fixed-step RK4 with h = T/N; delayed midpoints by cubic Hermite interpolation.

    The history for t < 0 is the constant state (x0, v0) with zero derivative.
    """
    h = T / N
    y0 = np.array([x0, v0])

    def f(t, y, yd):
        x, v = y
        acc = (F * math.cos(w * t) - c * v - k * x + gx * (x - yd[0]) + gv * (v - yd[1])) / m
        return np.array([v, acc])

    steps = N * n_periods
    ys = np.empty((steps + 1, 2))
    fs = np.empty((steps + 1, 2))

    def node(i):
        return (ys[i], fs[i]) if i >= 0 else (y0, np.zeros(2))

    def mid(i):  # y at t_i + h/2 for the grid interval [t_i, t_{i+1}]
        if i < 0:  # inside the constant history (its derivative at 0- is 0, not fs[0])
            return y0
        (ya, fa), (yb, fb) = node(i), node(i + 1)
        return 0.5 * (ya + yb) + h / 8.0 * (fa - fb)

    ys[0] = y0
    fs[0] = f(0.0, y0, y0)
    for i in range(steps):
        t = i * h
        yd1, ydm = node(i - N + 1)[0], mid(i - N)
        k1 = fs[i]
        k2 = f(t + h / 2, ys[i] + h / 2 * k1, ydm)
        k3 = f(t + h / 2, ys[i] + h / 2 * k2, ydm)
        k4 = f(t + h, ys[i] + h * k3, yd1)
        ys[i + 1] = ys[i] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        fs[i + 1] = f(t + h, ys[i + 1], node(i + 1 - N)[0])
    return np.arange(steps + 1) * h, ys


def test_delay_loop_exact_first_interval_and_rk4_after():
    """Delay loop exact first interval and RK4 after."""
    m, c, k, w, F = 1.0, 0.1, 4.0, 1.7, 1.0
    gx, gv, T = 0.5, -0.3, 1.3
    x0, v0 = 0.2, -0.1
    sys_ = one_dof(m, c, k, w, F, gx=gx, gv=gv, T=T)
    n_periods = 4
    r = reference_simulate(sys_, n_periods * T, x0=[x0], v0=[v0])
    assert r.n_impacts == 0

    # on [0, T] the delayed state is the constant history: an ODE with a constant extra force
    t = np.linspace(0.0, T, 401)
    x, v = r.evaluate(t, side="left")
    xe, ve = forced(m, c - gv, k - gx, w, F, 0.0, -gx * x0 - gv * v0, x0, v0, t)
    scale = max(np.abs(xe).max(), np.abs(ve).max())
    assert np.abs(x[:, 0] - xe).max() < 1e-9 * scale
    assert np.abs(v[:, 0] - ve).max() < 1e-9 * scale

    # continuity at the breakpoints mT: x, v continuous (the history is continuous at t = 0)
    tb = T * np.arange(1, n_periods)
    xl, vl = r.evaluate(tb, side="left")
    xr, vr = r.evaluate(tb, side="right")
    assert np.abs(xl - xr).max() < 1e-11 and np.abs(vl - vr).max() < 1e-11
    # ... and the loop is felt: the solution leaves the ODE's solution after T
    t_after = np.linspace(T, 2 * T, 50)
    x_ode, _ = forced(m, c - gv, k - gx, w, F, 0.0, -gx * x0 - gv * v0, x0, v0, t_after)
    assert np.abs(r.evaluate(t_after)[0][:, 0] - x_ode).max() > 1e-3

    # the independent method of steps converges to the reference at 4th order
    errs = []
    for N in (100, 200):
        tg, yg = rk4_method_of_steps(m, c, k, w, F, gx, gv, T, x0, v0, N, n_periods)
        xr_, vr_ = r.evaluate(tg)
        errs.append(max(np.abs(xr_[:, 0] - yg[:, 0]).max(), np.abs(vr_[:, 0] - yg[:, 1]).max()))
    assert errs[1] < 2e-9
    assert 12.0 < errs[0] / errs[1] < 20.0  # ~2^4: both solve the same DDE


# --- (4) the paper's 1-DOF case, eq. (1) ---------------------------------------------------------


@pytest.mark.parametrize("q", [0.0, -0.01])
def test_paper_one_dof_case(q):
    """Paper one dof case."""
    model = OneDOF(omega_ratio=0.99, q=q)
    sys_ = model.system()
    r = reference_simulate(sys_, 60.0)
    assert r.n_impacts > 20
    assert np.all(np.diff(r.impact_times) > 0)
    assert np.all(r.v_minus > 0)
    np.testing.assert_allclose(r.v_plus, -model.R * r.v_minus, rtol=1e-15, atol=0)
    t = np.linspace(0.0, 60.0, 60001)
    x, _ = r.evaluate(t)
    assert x.max() <= model.s + 1e-10
    xl, vl = r.evaluate(r.impact_times, side="left")
    xr, vr = r.evaluate(r.impact_times, side="right")
    assert np.abs(xl[:, 0] - model.s).max() < 1e-10
    assert np.all(xr[:, 0] == model.s)
    np.testing.assert_allclose(vl[:, 0], r.v_minus, rtol=1e-12)
    np.testing.assert_allclose(vr[:, 0], r.v_plus, rtol=1e-12)


def test_paper_case_satisfies_the_dde_across_delayed_impacts():
    """Residual of eq. (1) right after t_j + T: the delayed velocity must be the right limit."""
    model = OneDOF(omega_ratio=0.99, q=-0.05)
    sys_ = model.system()
    r = reference_simulate(sys_, 30.0)
    T, m = model.T, model.m
    tj = r.impact_times[r.impact_times + T < 29.0]
    assert tj.size > 5
    dt = np.array([-1e-3, -1e-4, 1e-4, 1e-3, 0.05])
    t = (tj[:, None] + T + dt[None, :]).ravel()
    h = 1e-5
    _, vp = r.evaluate(t + h)
    _, vm = r.evaluate(t - h)
    acc = (vp - vm)[:, 0] / (2 * h)
    x, v = r.evaluate(t)
    xd, vd = r.evaluate(t - T)
    rhs = (
        sys_.f_cos[0] * np.cos(sys_.omega * t)
        - sys_.C[0, 0] * v[:, 0]
        - sys_.K[0, 0] * x[:, 0]
        + sys_.G_x[0, 0] * (x[:, 0] - xd[:, 0])
        + sys_.G_v[0, 0] * (v[:, 0] - vd[:, 0])
    ) / m
    # a wrong-side lookup would leave G_v (v_plus - v_minus) / m ~ 1e-3 here
    jump = np.abs(sys_.G_v[0, 0] * (r.v_plus - r.v_minus)).min() / m
    assert jump > 1e-4
    assert np.abs(acc - rhs).max() < 1e-7


# --- input checks --------------------------------------------------------------------------------


def test_bad_input_raises():
    """Bad input raises."""
    sys_ = OneDOF(omega_ratio=0.99).system()
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ParameterError):
            reference_simulate(sys_, bad)
    with pytest.raises(ParameterError):
        reference_simulate(sys_, 1.0, method="Euler")
    with pytest.raises(ParameterError):
        reference_simulate(sys_, 1.0, x0=[1.0])  # beyond the stop
    with pytest.raises(ParameterError):
        reference_simulate(sys_, 1.0, x0=[0.0, 0.0])
    with pytest.raises(ParameterError):
        reference_simulate(sys_, 1.0).evaluate([2.0])
    fr = LinearSystem(
        M=np.eye(2), C=np.zeros((2, 2)), K=np.eye(2), f_cos=[1.0, 0.0], f_sin=[0.0, 0.0],
        omega=1.0, friction=(Friction(a=0, b=1, f=0.1),),
    )  # fmt: skip
    with pytest.raises(NotImplementedError):
        reference_simulate(fr, 1.0)
