"""The compiled engine against the Python engine on random 1-DOF and 2-DOF cases (hypothesis).

Parameters: R in [0, 1] (R = 0: plastic impacts, the mass rests on the stop at once); forcing
frequency omega_ratio in [0.5, 1.5] (1-DOF: omega/alpha; 2-DOF: omega / 0.8, the paper's
frequency); the stop at s = u X with u in [-1, 0.8], where X is the linear response amplitude of
the stopped DOF without the stop (u < 0: the stop inside the response, below the equilibrium,
where the mass chatters onto it, rests and is released every period; u near 0: the stop at the
centre of the free oscillation; larger u: shallower impacts); small loop gains p, q; 30 s. The
run starts on the linear steady state where the stopped DOF is lowest (so the first impact is
a real one, not a graze), with that state as the constant history.

Checked: the two runs are the same to the bit (steps, interpolants, impacts, events, counters:
the twins do the same arithmetic), and the mass never passes the stop by more than
``tolerances.PENETRATION`` at dense samples. A run the compiled engine hands back must do so for
one of the reasons that remain documented (``codes.REASONS``: rare numerical failures on
which the Python engine raises, contact modes it does not tabulate), never for the end of a
chatter sequence or a plastic impact, which it now runs itself; the Python engine then runs the
case and its run must have the invariants of every run (``engine_invariants.check_run``). The
hand-backs are counted: at most ``tolerances.MAX_HANDBACK_FRACTION`` of the examples (none of
the 50 observed; with one stop the untabulated contact modes cannot occur), so most examples
compare the two engines and the test cannot become vacuous unnoticed.
"""

from __future__ import annotations

import math

import numpy as np
from engine_invariants import Tally, check_run
from hypothesis import event, given
from hypothesis import strategies as st

import tolerances as tol
import vibroimpact as vi
from same_run import assert_same_run
from vibroimpact.engine.codes import REASONS, NeedsPythonEngine
from vibroimpact.engine.compiled import integrate_compiled
from vibroimpact.engine.integrator import integrate

DURATION = 30.0
_REMAINING = set(REASONS.values())


def _linear_start(system, dof: int):
    """Amplitude X of the stopped DOF without stops, and (t, x, x') where it is lowest."""
    w = system.omega
    H = system.K - w**2 * system.M + 1j * w * system.C
    Z = np.linalg.solve(H, system.f_cos - 1j * system.f_sin)  # x(t) = Re(Z exp(i w t))
    t0 = ((math.pi - np.angle(Z[dof])) % (2.0 * math.pi)) / w
    e = np.exp(1j * w * t0)
    return float(abs(Z[dof])), float(t0), (Z * e).real, (1j * w * Z * e).real


def _check(model, dof: int, u: float, tally: Tally) -> None:
    X, t0, x0, v0 = _linear_start(model.system(), dof)
    system = model.replace(s=u * X).system()
    stop = system.stops[0]
    t_end = t0 + DURATION
    opts = vi.SolverOptions(rtol=1e-10)
    args = dict(
        x0=x0,
        v0=v0,
        y_hist=np.concatenate([x0, v0]),
        t_start=t0,
        options=opts,
        loop_mode="on",
        kicks=(),
    )
    try:
        fast = integrate_compiled(system, t_end, **args)
    except NeedsPythonEngine as exc:
        assert exc.reason in _REMAINING, exc.reason
        event("handed back to the Python engine")
        tally.hand_back(exc.reason)
        ref = integrate(system, t_end, **args)
        check_run(ref, t_end, opts.max_steps)
        tally.run(ref)
        return
    ref = integrate(system, t_end, **args)
    event("compiled run" + (" with contact" if "contact" in {r[2] for r in ref.regimes()} else ""))
    assert_same_run(ref, fast)
    tally.run(fast)
    t = np.linspace(t0, fast.t_end, 6001)
    gap = stop.side * (stop.position - fast.x(t)[:, stop.dof])
    assert gap.min() >= -tol.PENETRATION


def test_1dof_compiled_matches_python(hypothesis_profile):
    """Random 1-DOF cases: the compiled run is the Python run to the bit."""
    tally = Tally("1-DOF compiled against Python")

    @hypothesis_profile
    @given(
        R=st.floats(0.0, 1.0),
        ratio=st.floats(0.5, 1.5),
        u=st.floats(-1.0, 0.8),
        p=st.floats(-0.05, 0.05),
        q=st.floats(-0.05, 0.01),
    )
    def example(R, ratio, u, p, q):
        _check(vi.preset("paper-1dof", omega_ratio=ratio, p=p, q=q, R=R), 0, u, tally)

    example()
    tally.check(hypothesis_profile.max_examples)


def test_2dof_compiled_matches_python(hypothesis_profile):
    """Random 2-DOF cases: the compiled run is the Python run to the bit."""
    tally = Tally("2-DOF compiled against Python")

    @hypothesis_profile
    @given(
        R=st.floats(0.0, 1.0),
        ratio=st.floats(0.5, 1.5),
        u=st.floats(-1.0, 0.8),
        p=st.floats(-0.05, 0.05),
        q=st.floats(-0.08, 0.01),
    )
    def example(R, ratio, u, p, q):
        _check(vi.preset("paper-2dof", omega=0.8 * ratio, p=p, q=q, R=R), 1, u, tally)

    example()
    tally.check(hypothesis_profile.max_examples)
