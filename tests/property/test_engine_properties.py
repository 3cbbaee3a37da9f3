"""Properties every run has, over wide parameter ranges of the paper's models (hypothesis).

Drawn: the frequency ratio 0.3-3, the restitution R in [0, 1] (plastic to elastic), the stop
from well inside the linear response amplitude X to beyond it (s = u X, u in [-0.6, 1.3]:
negative u puts the stop below the static equilibrium, where the mass rests on it, leaves it
and chatters back), start states below the stop or on it, loop gains p, q, the delay k, Coulomb
friction f between the masses of the 2-DOF model, and the engine. Runs are short and bounded by
``max_steps``.

Checked on every run:

* it ends with a documented status (``SUCCESS`` at t_end, else ``MAX_STEPS``,
  ``STEP_UNDERFLOW`` or ``STALLED`` with a message), within max_steps;
* no missed impact: the stopped DOF never passes its stop by more than 1e-10 at 4001 dense
  samples (the interpolant's error at the tolerances used is far below that);
* impacts approach the stop (v_minus > 0) and never add energy: |v_plus| <= R v_minus, and
  the kinetic energy of the impacting DOF from the trajectory's left and right limits does not
  grow;
* events and impacts are in time order, inside the run;
* ``regimes()`` covers the run; while a mass rests ('contact') its DOF sits exactly at the stop
  with zero velocity (and, for the 1-DOF model, the net force presses it there: no release is
  missed), and while the friction element sticks its relative velocity is zero.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import vibroimpact as vi

PROPS = settings(
    max_examples=100,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
MAX_STEPS = 6000
EARLY = (vi.Status.MAX_STEPS, vi.Status.STEP_UNDERFLOW, vi.Status.STALLED)


def amplitude(system, dof: int) -> float:
    """Linear response amplitude of ``dof`` without the stop (and without the loop)."""
    w = system.omega
    H = system.K - w**2 * system.M + 1j * w * system.C
    return float(abs(np.linalg.solve(H, system.f_cos - 1j * system.f_sin)[dof]))


def assert_pressed(tr: vi.Trajectory, a: float, b: float) -> None:
    """While a 1-DOF mass rests on its stop, the net force (the loop's delayed terms included)
    presses it there at 39 interior samples: no release was missed. Tolerance: 1e-9 of the force
    scale (the release is located to ~1e-12 s; rounding is ~1e-16 of the scale)."""
    sysm = tr.system
    stop = sysm.stops[0]
    ti = np.linspace(a, b, 41)[1:-1]
    s = stop.position
    force = sysm.f_cos[0] * np.cos(sysm.omega * ti) + sysm.f_sin[0] * np.sin(sysm.omega * ti)
    force = force - sysm.K[0, 0] * s
    on = tr.loop_on(ti)
    if np.any(on):
        yd = tr.state(ti - tr.T)
        loop = sysm.G_x[0, 0] * (s - yd[:, 0]) + sysm.G_v[0, 0] * (0.0 - yd[:, 1])
        force = force + np.where(on, loop, 0.0)
    scale = float(np.hypot(sysm.f_cos[0], sysm.f_sin[0]) + abs(sysm.K[0, 0] * s))
    assert np.all(stop.side * force >= -1e-9 * scale), (a, b, float(np.min(stop.side * force)))


def check_run(tr: vi.Trajectory, t_end: float) -> None:
    sysm = tr.system
    n = sysm.n_dof
    event(f"status {tr.status.value}, engine {tr.info.get('engine')}")
    event("regimes: " + ", ".join(sorted({r[2] for r in tr.regimes()})))
    # a documented end, in bounded time
    if tr.status is vi.Status.SUCCESS:
        assert tr.t_end == t_end
    else:
        assert tr.status in EARLY and tr.message
        assert tr.t_end <= t_end
    assert tr.n_steps <= MAX_STEPS
    # no missed impact
    t = np.linspace(tr.t_start, tr.t_end, 4001)
    x = tr.x(t)
    for stop in sysm.stops:
        assert np.all(stop.side * (stop.position - x[:, stop.dof]) >= -1e-10)
    # impacts never add energy
    imp = tr.impacts
    if len(imp):
        R = np.array([sysm.stops[j].R for j in imp.stop])
        assert np.all(imp.v_minus > 0.0)
        assert np.all(np.abs(imp.v_plus) <= R * imp.v_minus * (1 + 1e-12))
        assert np.all(np.diff(imp.t) >= 0.0)
        assert imp.t[0] >= tr.t_start and imp.t[-1] <= tr.t_end
        v_left = tr.v(imp.t, side="left")[np.arange(len(imp)), imp.dof]
        v_right = tr.v(imp.t, side="right")[np.arange(len(imp)), imp.dof]
        m = sysm.M[imp.dof, imp.dof]
        assert np.all(0.5 * m * v_right**2 <= 0.5 * m * v_left**2 * (1 + 1e-9) + 1e-24)
    # events in order, inside the run
    te = np.array([float(e.t) for e in tr.events])
    assert np.all(np.diff(te) >= 0.0)
    assert np.all((te >= tr.t_start) & (te <= tr.t_end))
    # regimes cover the run; resting and sticking hold exactly
    reg = tr.regimes()
    assert reg[0][0] == tr.t_start and reg[-1][1] == tr.t_end
    for (_, b0, l0), (a1, _, l1) in zip(reg, reg[1:], strict=False):
        assert b0 == a1 and l0 != l1
    for a, b, label in reg:
        assert label in ("free", "contact", "stick")
        if b - a < 1e-9 or label == "free":
            continue
        ti = np.linspace(a, b, 7)[1:-1]
        y = tr.state(ti)
        if label == "contact":
            on = [
                j
                for j, stop in enumerate(sysm.stops)
                if np.all(y[:, stop.dof] == stop.position) and np.all(y[:, n + stop.dof] == 0.0)
            ]
            assert on, (a, b)
            if n == 1 and len(sysm.stops) == 1:
                assert_pressed(tr, a, b)
        else:
            for el in sysm.friction:
                w = el.direction(n)
                assert np.all(np.abs(y[:, n:] @ w) <= 1e-12)


@PROPS
@given(
    ratio=st.floats(0.3, 3.0),
    R=st.floats(0.0, 1.0),
    u=st.floats(-0.6, 1.3),
    start=st.floats(0.0, 0.5),
    p=st.floats(-0.5, 0.5),
    q=st.floats(-0.05, 0.05),
    k=st.integers(1, 2),
    engine=st.sampled_from(["auto", "python"]),
)
def test_1dof_runs_have_the_properties(ratio, R, u, start, p, q, k, engine):
    base = vi.preset("paper-1dof", omega_ratio=ratio)
    X = amplitude(base.system(), 0)
    s = u * X
    model = base.replace(R=R, s=s, p=p, q=q, k=k)
    t_end = 5 * 2 * math.pi / model.w
    x0 = min(0.0, s) - start * X  # on or below the stop
    opts = vi.SolverOptions(rtol=1e-9, atol=1e-12, max_steps=MAX_STEPS)
    tr = vi.simulate(model, t_end, x0=[x0], options=opts, engine=engine)
    check_run(tr, t_end)


@PROPS
@given(
    ratio=st.floats(0.3, 3.0),
    R=st.floats(0.0, 1.0),
    u=st.floats(-0.6, 1.3),
    start=st.floats(0.0, 0.5),
    f=st.one_of(st.just(0.0), st.floats(0.0, 0.05)),
    p=st.floats(-0.05, 0.05),
    q=st.floats(-0.08, 0.02),
)
def test_2dof_runs_have_the_properties(ratio, R, u, start, f, p, q):
    base = vi.preset("paper-2dof", omega=0.8 * ratio)
    X = amplitude(base.system(), 1)
    s = u * X
    model = base.replace(R=R, s=s, f=f, p=p, q=q)
    t_end = min(3 * 2 * math.pi / model.omega, 40.0)
    x0 = min(0.0, s) - start * X
    opts = vi.SolverOptions(rtol=1e-9, atol=1e-12, max_steps=MAX_STEPS)
    tr = vi.simulate(model, t_end, x0=[x0, x0], options=opts)
    check_run(tr, t_end)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    R=st.floats(0.0, 0.95),
    a=st.floats(0.1, 10.0),
    d=st.floats(1e-4, 0.1),
    w=st.floats(0.05, 2.0),
)
def test_mass_under_a_harmonic_force_rests_and_leaves_consistently(R, a, d, w):
    # the hard case in its purest form: a free mass pressed on the stop by a cos(w t) bounces,
    # chatters or sticks (R = 0), rests, is released when the force reverses, and comes back
    sysm = vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[0.0]],
        f_cos=[a],
        f_sin=[0.0],
        omega=w,
        stops=(vi.Stop(0, 0.0, 1, R),),
    )
    t_end = 2.5 * 2 * math.pi / w
    opts = vi.SolverOptions(max_steps=MAX_STEPS)
    tr = vi.simulate(sysm, t_end, x0=[-d], options=opts)
    check_run(tr, t_end)
    # a release happens only where the force pulls away (cos <= 0, to the location tolerance)
    for e in tr.events:
        if e.kind == "release":
            assert math.cos(w * e.t) <= 1e-6
