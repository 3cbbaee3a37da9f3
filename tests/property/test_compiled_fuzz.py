"""The compiled engine against the Python engine on random 1-DOF and 2-DOF cases (hypothesis).

Parameters: R in [0.3, 0.95]; forcing frequency omega_ratio in [0.5, 1.5] (1-DOF: omega/alpha;
2-DOF: omega / 0.8, the paper's frequency); the stop at s = u X with u in [-0.01, 0.8], where X
is the linear response amplitude of the stopped DOF without the stop (u near 0: the stop at the
centre of the free oscillation; larger u: shallower impacts); small loop gains p, q; 30 s. The
run starts on the linear steady state where the stopped DOF is lowest (so the first impact is
a real one, not a graze), with that state as the constant history.

Checked: impact times and the final state agree to 1e-10 (both engines integrate to
rtol = 1e-10 with the same algorithm and agree to rounding; 1e-10 is the tolerance scale, so a
real difference such as a missed impact or a wrong stage side, which shifts times by 1e-6 or
more, cannot hide), and the mass never passes the stop by more than 1e-10 at dense samples.
A run the compiled engine hands back must be one where the Python engine, stopped a few steps
later, has an impact at that time slower than options.chatter_velocity or one at which the
chatter sequence may be cut at its accumulation point (vibroimpact.engine.chatter).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

pytest.importorskip("numba")

import vibroimpact as vi  # noqa: E402
from vibroimpact.engine.chatter import accumulation_limit  # noqa: E402
from vibroimpact.engine.compiled import _NeedsPythonEngine, integrate_compiled  # noqa: E402
from vibroimpact.engine.integrator import integrate  # noqa: E402

DURATION = 30.0
FUZZ = settings(max_examples=25, deadline=None, derandomize=True)


def _linear_start(system, dof: int):
    """Amplitude X of the stopped DOF without stops, and (t, x, x') where it is lowest."""
    w = system.omega
    H = system.K - w**2 * system.M + 1j * w * system.C
    Z = np.linalg.solve(H, system.f_cos - 1j * system.f_sin)  # x(t) = Re(Z exp(i w t))
    t0 = ((math.pi - np.angle(Z[dof])) % (2.0 * math.pi)) / w
    e = np.exp(1j * w * t0)
    return float(abs(Z[dof])), float(t0), (Z * e).real, (1j * w * Z * e).real


def _jumps(traj, i: int, opts) -> bool:
    """Whether impact i of ``traj`` is one where a chatter sequence may be cut at its
    accumulation point (:func:`vibroimpact.engine.chatter.accumulation_limit`)."""
    imp = traj.impacts
    if i < 2 or not (imp.stop[i - 2] == imp.stop[i - 1] == imp.stop[i]):
        return False
    st = traj.system.stops[int(imp.stop[i])]
    tol = opts.atol + opts.rtol * abs(st.position)
    t_inf = accumulation_limit(
        imp.t[i - 2], imp.t[i - 1], imp.t[i], imp.v_minus[i - 1], imp.v_minus[i], st.R, tol
    )
    return not math.isnan(t_inf)


def _check(model, dof: int, u: float):
    X, t0, x0, v0 = _linear_start(model.system(), dof)
    system = model.replace(s=u * X).system()
    stop = system.stops[0]
    t_end = t0 + DURATION
    args = dict(
        x0=x0,
        v0=v0,
        y_hist=np.concatenate([x0, v0]),
        t_start=t0,
        options=vi.SolverOptions(rtol=1e-10),
        loop_mode="on",
        kicks=(),
    )
    try:
        fast = integrate_compiled(system, t_end, **args)
    except _NeedsPythonEngine as exc:
        # the same run in Python, stopped just after the hand-back
        opts = dataclasses.replace(args["options"], max_steps=exc.n_steps + 2)
        ref = integrate(system, t_end, **dict(args, options=opts))
        i = np.argmin(np.abs(ref.impacts.t - exc.t))
        assert abs(ref.impacts.t[i] - exc.t) <= 1e-10
        assert ref.impacts.v_minus[i] <= args["options"].chatter_velocity or _jumps(
            ref, i, args["options"]
        )
        event("handed back to the Python engine")
        return
    event("compiled run")
    ref = integrate(system, t_end, **args)
    assert ref.status.ok and fast.status.ok
    assert len(fast.impacts) == len(ref.impacts) > 0
    np.testing.assert_allclose(fast.impacts.t, ref.impacts.t, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.state(t_end), ref.state(t_end), rtol=0, atol=1e-10)
    t = np.linspace(t0, t_end, 6001)
    gap = stop.side * (stop.position - fast.x(t)[:, stop.dof])
    assert gap.min() >= -1e-10


@FUZZ
@given(
    R=st.floats(0.3, 0.95),
    ratio=st.floats(0.5, 1.5),
    u=st.floats(-0.01, 0.8),
    p=st.floats(-0.05, 0.05),
    q=st.floats(-0.05, 0.01),
)
def test_1dof_compiled_matches_python(R, ratio, u, p, q):
    _check(vi.preset("paper-1dof", omega_ratio=ratio, p=p, q=q, R=R), 0, u)


@FUZZ
@given(
    R=st.floats(0.3, 0.95),
    ratio=st.floats(0.5, 1.5),
    u=st.floats(-0.01, 0.8),
    p=st.floats(-0.05, 0.05),
    q=st.floats(-0.08, 0.01),
)
def test_2dof_compiled_matches_python(R, ratio, u, p, q):
    _check(vi.preset("paper-2dof", omega=0.8 * ratio, p=p, q=q, R=R), 1, u)
