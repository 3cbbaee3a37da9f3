"""Properties every run has, over wide parameter ranges of the paper's models (hypothesis).

Drawn: the frequency ratio 0.3-3, the restitution R in [0, 1] (plastic to elastic), the stop
from well inside the linear response amplitude X to beyond it (s = u X, u in [-0.6, 1.3]:
negative u puts the stop below the static equilibrium, where the mass rests on it, leaves it
and chatters back), start states below the stop or on it, loop gains p, q, the delay k, Coulomb
friction f between the masses of the 2-DOF model, and the engine. Runs are short and bounded by
``max_steps``.

Checked on every run (``engine_invariants.check_run``): a documented end within max_steps, no
missed impact, impacts that approach the stop and never add energy, events in order inside the
run, and regimes that cover the run with resting and sticking held exactly. A run must reach
t_end: an early end (``MAX_STEPS``, ``STEP_UNDERFLOW``, ``STALLED``) fails the example unless it
covered ``tolerances.MIN_COVERED`` of the span, and such ends are counted and bounded over the
examples (``tolerances.MAX_EARLY_FRACTION``: none in the gate's 25 examples), so a run that
stalls early cannot pass every check on its short span.

Each test runs with the gate's profile and, marked ``slow``, with the wide one (conftest.py).
"""

from __future__ import annotations

import math

from engine_invariants import Tally, amplitude, check_run
from hypothesis import assume, given
from hypothesis import strategies as st

import vibroimpact as vi

MAX_STEPS = 6000


def test_1dof_runs_have_the_properties(hypothesis_profile):
    """Random 1-DOF runs (either engine) have the invariants and reach t_end."""
    tally = Tally("1-DOF runs")

    @hypothesis_profile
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
    def example(ratio, R, u, start, p, q, k, engine):
        base = vi.preset("paper-1dof", omega_ratio=ratio)
        X = amplitude(base.system(), 0)
        s = u * X
        model = base.replace(R=R, s=s, p=p, q=q, k=k)
        t_end = 5 * 2 * math.pi / model.omega
        x0 = min(0.0, s) - start * X  # on or below the stop
        opts = vi.SolverOptions(rtol=1e-9, atol=1e-12, max_steps=MAX_STEPS)
        tr = vi.simulate(model, t_end, x0=[x0], options=opts, engine=engine)
        check_run(tr, t_end, MAX_STEPS)
        tally.run(tr)

    example()
    tally.check(hypothesis_profile.max_examples)


def test_2dof_runs_have_the_properties(hypothesis_profile):
    """Random 2-DOF runs, friction included, have the invariants and reach t_end."""
    tally = Tally("2-DOF runs")

    @hypothesis_profile
    @given(
        ratio=st.floats(0.3, 3.0),
        R=st.floats(0.0, 1.0),
        u=st.floats(-0.6, 1.3),
        start=st.floats(0.0, 0.5),
        f=st.one_of(st.just(0.0), st.floats(0.0, 0.05)),
        p=st.floats(-0.05, 0.05),
        q=st.floats(-0.08, 0.02),
    )
    def example(ratio, R, u, start, f, p, q):
        # (nearly) elastic impacts from (nearly) touching the stop: no chatter accumulates at
        # R ~ 1, so the true motion has impacts at a rate that max_steps legitimately cuts
        # short (found by the wide profile: R = 1, s = 0, start = 1e-7)
        assume(not (R >= 0.999 and start < 1e-3))
        base = vi.preset("paper-2dof", omega=0.8 * ratio)
        X = amplitude(base.system(), 1)
        s = u * X
        model = base.replace(R=R, s=s, f=f, p=p, q=q)
        t_end = min(3 * 2 * math.pi / model.omega, 40.0)
        x0 = min(0.0, s) - start * X
        opts = vi.SolverOptions(rtol=1e-9, atol=1e-12, max_steps=MAX_STEPS)
        tr = vi.simulate(model, t_end, x0=[x0, x0], options=opts)
        check_run(tr, t_end, MAX_STEPS)
        tally.run(tr)

    example()
    tally.check(hypothesis_profile.max_examples)


def test_mass_under_a_harmonic_force_rests_and_leaves_consistently(hypothesis_profile):
    """A mass pressed by a cos(w t) rests and is released only where the force pulls."""
    # the hard case in its purest form: a free mass pressed on the stop by a cos(w t) bounces,
    # chatters or sticks (R = 0), rests, is released when the force reverses, and comes back
    tally = Tally("a mass under a harmonic force")

    @hypothesis_profile
    @given(
        R=st.floats(0.0, 0.95),
        a=st.floats(0.1, 10.0),
        d=st.floats(1e-4, 0.1),
        w=st.floats(0.05, 2.0),
    )
    def example(R, a, d, w):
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
        check_run(tr, t_end, MAX_STEPS)
        tally.run(tr)
        # a release happens only where the force pulls away (cos <= 0, to the location
        # tolerance)
        for e in tr.events:
            if e.kind == "release":
                assert math.cos(w * e.t) <= 1e-6

    example()
    tally.check(hypothesis_profile.max_examples)
