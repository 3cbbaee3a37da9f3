"""The compiled engine against the Python engine on random friction and supervised cases.

Like ``test_compiled_fuzz.py`` (hypothesis; the same start on the linear steady state where the
stopped DOF is lowest, the same stop placement s = u X), here for what issue 15 brought into the
kernels:

* the paper's 2-DOF system with Coulomb friction f in [0, 0.4] N between the masses (f = 0.05
  slips with refused sticks, f >= 0.1 sticks every period, f = 0.4 mostly sticks), R in
  [0.2, 1], loop gains as in the paper's range, and a kick on the first mass (a stuck pair set
  slipping, or a slip reversed) at a random time (not on the stopped mass: a kick into the stop
  is an impact at the kick's instant, whose energy check against the left limit, before the
  kick, ``engine_invariants`` does not make);
* the 1-DOF paper system under a random supervisor (on-threshold 1e-6 .. 1e-3, off-threshold a
  fraction of it, hold 0.5 .. 2 delays, starting on or off) with a random kick.

Checked: the two runs are the same to the bit (steps, interpolants, impacts, events, loop
intervals, counters), or the compiled engine hands the run back for a reason in
``codes.REASONS`` (and the Python run then has the invariants of every run), bounded as in the
existing fuzz (``tolerances.MAX_HANDBACK_FRACTION``), so the test cannot become vacuous. A
friction element that sticks while the mass rests on the stop (103 of the wide profile's 200
examples, where the stop lies inside the motion and chatter sequences end in a rest) runs
compiled: a hand-back there is counted apart and fails the test. The gate draws 8 examples
per test (each a Python run of 0.2-1 s); ``-m slow`` the
wide profile.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
from engine_invariants import Tally, check_run
from hypothesis import event, given, settings
from hypothesis import strategies as st
from test_compiled_fuzz import _linear_start

import vibroimpact as vi
from same_run import assert_same_run
from vibroimpact.engine.codes import REASONS, NeedsPythonEngine
from vibroimpact.engine.compiled import integrate_compiled
from vibroimpact.engine.integrator import integrate

DURATION = 20.0
GATE = 8
_REMAINING = set(REASONS.values())


def _profile(profile: settings) -> settings:
    """The gate's profile with GATE examples (the wide profile unchanged)."""
    return settings(profile, max_examples=GATE) if profile.max_examples < 100 else profile


def _check(
    system, t0, x0, v0, t_end, tally, projection, seen, supervisor=None, kicks=(), loop="on"
):
    """One example: the compiled run is the Python run, or handed back for a listed reason.

    ``seen`` counts the kinds of the events of the compared runs (so the test can check that
    the examples moved the friction elements and switched the loop).
    """
    opts = vi.SolverOptions(rtol=1e-10)
    args = dict(
        x0=x0,
        v0=v0,
        y_hist=np.concatenate([x0, v0]),
        t_start=t0,
        options=opts,
        loop_mode=loop,
        kicks=kicks,
    )
    try:
        fast = integrate_compiled(system, t_end, supervisor=supervisor, **args)
    except NeedsPythonEngine as exc:
        assert exc.reason in _REMAINING, exc.reason
        event("handed back: " + exc.reason[:40])
        if "would stick" in exc.reason:  # a stick beside another constraint: compiled now
            projection.append(exc.t)
        else:
            tally.hand_back(exc.reason)
        ref = integrate(system, t_end, supervisor=supervisor, **args)
        check_run(ref, t_end, opts.max_steps)
        tally.run(ref)
        return
    ref = integrate(system, t_end, supervisor=supervisor, **args)
    event("compiled: " + ", ".join(sorted({r[2] for r in ref.regimes()})))
    assert_same_run(ref, fast)
    np.testing.assert_array_equal(fast.loop_intervals, ref.loop_intervals)
    tally.run(fast)
    seen.update({e.kind.value for e in ref.events})


def test_friction_compiled_matches_python(hypothesis_profile):
    """Random 2-DOF friction cases with a kick: the compiled run is the Python run to the bit."""
    tally = Tally("2-DOF friction compiled against Python")
    projection: list = []
    seen: Counter = Counter()
    profile = _profile(hypothesis_profile)

    @profile
    @given(
        f=st.floats(0.0, 0.4),
        R=st.floats(0.2, 1.0),
        ratio=st.floats(0.5, 1.5),
        u=st.floats(-0.5, 0.8),
        q=st.floats(-0.08, 0.01),
        kick_at=st.floats(0.1, 0.9),
        dv=st.floats(-0.05, 0.05),
    )
    def example(f, R, ratio, u, q, kick_at, dv):
        model = vi.preset("paper-2dof", omega=0.8 * ratio, q=q, R=R, f=f)
        X, t0, x0, v0 = _linear_start(model.replace(f=0.0).system(), 1)
        system = model.replace(s=u * X).system()
        kick = vi.Kick(t=t0 + kick_at * DURATION, dof=0, dv=dv)
        _check(system, t0, x0, v0, t0 + DURATION, tally, projection, seen, kicks=(kick,))

    example()
    tally.check(profile.max_examples)
    assert not projection, (tally.runs, projection)
    # compared runs that stuck and slipped (examples with f = 0 have no element)
    assert seen["stick"] >= 1 and seen["slip"] >= 1, seen


def test_supervised_compiled_matches_python(hypothesis_profile):
    """Random supervisors on the 1-DOF paper system: the compiled run is the Python run."""
    tally = Tally("1-DOF supervised compiled against Python")
    projection: list = []
    seen: Counter = Counter()
    profile = _profile(hypothesis_profile)

    @profile
    @given(
        on=st.floats(1e-6, 1e-3),
        off_frac=st.floats(0.01, 1.0),
        hold=st.floats(0.5, 2.0),
        start_on=st.booleans(),
        q=st.floats(-0.05, -0.005),
        u=st.floats(-0.2, 0.8),
        kick_at=st.floats(0.1, 0.9),
        dv=st.floats(-0.01, 0.01),
    )
    def example(on, off_frac, hold, start_on, q, u, kick_at, dv):
        model = vi.preset("paper-1dof", q=q)
        X, t0, x0, v0 = _linear_start(model.system(), 0)
        system = model.replace(s=u * X).system()
        sup = vi.Supervisor(on, on * off_frac, hold=hold, start_on=start_on)
        kick = vi.Kick(t=t0 + kick_at * DURATION, dv=dv)
        t_end = t0 + DURATION
        _check(system, t0, x0, v0, t_end, tally, projection, seen, sup, (kick,), "supervised")

    example()
    tally.check(profile.max_examples)
    assert not projection
    assert seen["loop_on"] >= 2 and seen["loop_off"] >= 1, seen  # compared runs that switched
