"""The fast engine against the slow reference twin, an independent implementation of the model.

The reference is scipy's solve_ivp, restarted at each impact, with the delayed terms from
stored dense outputs (``vibroimpact.engine.reference``). Besides the paper's presets: loops on
both masses of the 2-DOF model (``p1``, ``q1``), a two-sided gap, a second stop on the other
mass, an n-DOF chain with stops on either side, and kicks on both 2-DOF masses and in the
chain. The reference has no kicks: a kicked run is compared
with reference pieces restarted at each kick from the kicked state, which is exact with the loop
off (an ODE: the state at the kick is all that carries over; the forcing's phase is shifted to
the piece's start). Tolerances are in units of the rtol asked of both (``tests/tolerances.py``);
each case also shows that what it adds (a loop gain, a kick) moves the reference by far more
than those tolerances, so an engine that ignored it would fail.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tolerances as tol
import vibroimpact as vi
from vibroimpact.engine.reference import reference_simulate

RTOL, ATOL = tol.REFERENCE_RTOL, tol.REFERENCE_ATOL

CASES = [
    ("paper-1dof", {}, 60.0),
    ("paper-1dof", {"q": -0.01}, 60.0),
    ("paper-1dof", {"q": -0.05, "p": 0.3}, 60.0),
    ("paper-1dof", {"omega_ratio": 0.8, "q": -0.02, "R": 0.8}, 60.0),
    ("paper-2dof", {}, 120.0),
    ("paper-2dof", {"q": -0.05}, 120.0),
]


@pytest.mark.parametrize(("name", "overrides", "t_end"), CASES)
def test_impacts_and_states_agree_with_reference(name, overrides, t_end):
    """The paper's presets: impacts and dense states agree with the reference."""
    model = vi.preset(name, **overrides)
    tr = vi.simulate(model, t_end, rtol=RTOL, atol=ATOL)
    ref = reference_simulate(model.system(), t_end, rtol=RTOL, atol=ATOL)
    assert len(tr.impacts) == ref.n_impacts
    # both integrate to rtol 1e-11; over tens of impacts the local errors add up to ~1e-10 in
    # the impact times (the reference's own spread against rtol 1e-12 is 2e-10): 1e-9 leaves a
    # margin of five while a wrong side of a jump in the history gives errors of 1e-4 or more
    np.testing.assert_allclose(tr.impacts.t, ref.impact_times, rtol=0, atol=tol.IMPACT_TIME * RTOL)
    np.testing.assert_allclose(
        tr.impacts.v_minus,
        ref.v_minus,
        rtol=tol.IMPACT_VELOCITY_REL * RTOL,
        atol=tol.IMPACT_VELOCITY_ABS * RTOL,
    )
    t = np.linspace(0.0, t_end, 301)
    x_ref, v_ref = ref.evaluate(t)
    np.testing.assert_allclose(tr.x(t), x_ref, rtol=0, atol=tol.STATE_X * RTOL)
    np.testing.assert_allclose(tr.v(t), v_ref, rtol=0, atol=tol.STATE_V * RTOL)


# --- loops on both masses, two-sided stops, n-DOF chains ----------------------------------------


def chain3():
    """A 3-DOF chain, stops on two DOFs (one from above, one from below), a loop on every DOF."""
    M = np.diag([1.0, 0.5, 0.8])
    K = np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.5]])
    return vi.LinearSystem(
        M=M,
        C=0.02 * K + 0.01 * M,
        K=K,
        f_cos=[0.1, 0.0, 0.0],
        f_sin=[0.0, 0.05, 0.0],
        omega=1.1,
        stops=(
            vi.Stop(dof=2, position=0.15, side=1, R=0.7),
            vi.Stop(dof=1, position=-0.1, side=-1, R=0.6),
        ),
        G_x=np.diag([0.01, 0.0, 0.02]),
        G_v=-0.03 * np.eye(3),
        delay=2 * np.pi / 1.1,
    )


def two_sided_gap():
    """The paper's 1-DOF model between two stops (different R on each side)."""
    base = vi.preset("paper-1dof", q=-0.01).system()
    stops = (
        vi.Stop(dof=0, position=0.0005, side=1, R=0.65),
        vi.Stop(dof=0, position=-0.0004, side=-1, R=0.8),
    )
    return dataclasses.replace(base, stops=stops)


def second_stop_on_mass_1():
    """The paper's 2-DOF model with the loop and a second stop below mass 1."""
    base = vi.preset("paper-2dof", q=-0.05).system()
    return dataclasses.replace(
        base, stops=base.stops + (vi.Stop(dof=0, position=-0.2, side=-1, R=0.7),)
    )


def without_loop_on_mass_1(system):
    """The same system with the loop gains on mass 1 (p1, q1) set to zero."""
    G_x, G_v = system.G_x.copy(), system.G_v.copy()
    G_x[0, 0] = G_v[0, 0] = 0.0
    return dataclasses.replace(system, G_x=G_x, G_v=G_v)


GENERAL = {
    "2-DOF loop on both masses": (
        vi.preset("paper-2dof", q=-0.05, p1=0.02, q1=-0.03).system(),
        120.0,
    ),
    "two-sided gap": (two_sided_gap(), 60.0),
    "2-DOF second stop on mass 1": (second_stop_on_mass_1(), 80.0),
    "3-DOF chain": (chain3(), 60.0),
}


def assert_agree(tr, ref, t_end, t_start=0.0):
    """Impacts (count, stops, times, v_minus) and 301 dense states agree, in units of RTOL."""
    assert tr.status.ok
    assert len(tr.impacts) == ref.n_impacts
    np.testing.assert_array_equal(tr.impacts.stop, ref.impact_stop)
    np.testing.assert_allclose(tr.impacts.t, ref.impact_times, rtol=0, atol=tol.IMPACT_TIME * RTOL)
    np.testing.assert_allclose(
        tr.impacts.v_minus,
        ref.v_minus,
        rtol=tol.IMPACT_VELOCITY_REL * RTOL,
        atol=tol.IMPACT_VELOCITY_ABS * RTOL,
    )
    t = np.linspace(t_start, t_end, 301)
    x_ref, v_ref = ref.evaluate(t)
    np.testing.assert_allclose(tr.x(t), x_ref, rtol=0, atol=tol.STATE_X * RTOL)
    np.testing.assert_allclose(tr.v(t), v_ref, rtol=0, atol=tol.STATE_V * RTOL)


@pytest.mark.parametrize("case", list(GENERAL))
def test_general_systems_agree_with_reference(case):
    """Loops on both masses, two-sided stops, a second stop, a 3-DOF chain: as the reference.

    Tolerances as for the presets (observed: impact times within 1.4 rtol, states within
    1.1 rtol). Every stop of the system is hit.
    """
    system, t_end = GENERAL[case]
    tr = vi.simulate(system, t_end, rtol=RTOL, atol=ATOL)
    ref = reference_simulate(system, t_end, rtol=RTOL, atol=ATOL)
    assert set(ref.impact_stop.tolist()) == set(range(len(system.stops)))
    assert_agree(tr, ref, t_end)


def test_the_loop_on_mass_1_is_visible_against_the_reference():
    """p1 and q1 change the reference's run by far more than the comparison's tolerances.

    So the agreement of ``test_general_systems_agree_with_reference`` with the loop on both
    masses fails for an engine that ignored the gains on mass 1.
    """
    system, t_end = GENERAL["2-DOF loop on both masses"]
    ref = reference_simulate(system, t_end, rtol=RTOL, atol=ATOL)
    off = reference_simulate(without_loop_on_mass_1(system), t_end, rtol=RTOL, atol=ATOL)
    n = min(ref.n_impacts, off.n_impacts)
    assert n > 5
    shift = np.max(np.abs(ref.impact_times[:n] - off.impact_times[:n]))
    assert shift > tol.VISIBLE * tol.IMPACT_TIME * RTOL
    t = np.linspace(0.0, t_end, 301)
    assert (
        np.max(np.abs(ref.evaluate(t)[0] - off.evaluate(t)[0])) > tol.VISIBLE * tol.STATE_X * RTOL
    )


# --- kicks --------------------------------------------------------------------------------------


def shifted(system, tau):
    """The system with its forcing's time origin moved to tau, and its stops and matrices.

    f_cos cos(w (t + tau)) + f_sin sin(w (t + tau)) = a cos(w t) + b sin(w t) with
    a = f_cos cos(w tau) + f_sin sin(w tau), b = f_sin cos(w tau) - f_cos sin(w tau).
    """
    c, s = math.cos(system.omega * tau), math.sin(system.omega * tau)
    return dataclasses.replace(
        system,
        f_cos=system.f_cos * c + system.f_sin * s,
        f_sin=system.f_sin * c - system.f_cos * s,
    )


class KickedReference:
    """The reference without the loop, restarted at each kick from the kicked state.

    Parameters
    ----------
    system : LinearSystem
        The system (its loop is not used).
    t_end : float
        End of the run.
    kicks : sequence of Kick
        The kicks, in time order.
    """

    def __init__(self, system, t_end, kicks):
        n = system.n_dof
        self.starts, self.pieces = [], []
        x, v, t0 = np.zeros(n), np.zeros(n), 0.0
        for stop_at, kick in [*((k.t, k) for k in kicks), (t_end, None)]:
            piece = reference_simulate(
                shifted(system, t0), stop_at - t0, x0=x, v0=v, rtol=RTOL, atol=ATOL, loop_on=False
            )
            self.starts.append(t0)
            self.pieces.append(piece)
            if kick is not None:
                xe, ve = piece.evaluate([stop_at - t0])
                x, v = xe[0].copy(), ve[0].copy()
                x[kick.dof] += kick.dx
                v[kick.dof] += kick.dv
                t0 = stop_at
        self.impact_times = np.concatenate(
            [p.impact_times + s for s, p in zip(self.starts, self.pieces, strict=True)]
        )
        self.impact_stop = np.concatenate([p.impact_stop for p in self.pieces])
        self.v_minus = np.concatenate([p.v_minus for p in self.pieces])
        self.n_impacts = self.impact_times.size

    def evaluate(self, t):
        """States at the times t (right limits), each from the piece that covers it."""
        t = np.asarray(t, dtype=float)
        k = np.searchsorted(self.starts, t, side="right") - 1
        x = np.empty((t.size, self.pieces[0].n_dof))
        v = np.empty_like(x)
        for i in np.unique(k):
            m = k == i
            x[m], v[m] = self.pieces[i].evaluate(t[m] - self.starts[i])
        return x, v


KICKED = {
    "2-DOF kicks on both masses": (
        vi.preset("paper-2dof", q=-0.05).system(),
        80.0,
        (vi.Kick(t=30.0, dof=1, dv=0.05), vi.Kick(t=31.0, dof=0, dv=-0.05)),
    ),
    "3-DOF chain kicks": (
        chain3(),
        60.0,
        (vi.Kick(t=20.0, dof=2, dv=0.1), vi.Kick(t=33.5, dof=0, dx=-0.02, dv=0.03)),
    ),
}


@pytest.mark.parametrize("case", list(KICKED))
def test_kicks_agree_with_the_restarted_reference(case):
    """Kicked runs (loop off) agree with the reference restarted from each kicked state.

    Tolerances as for the presets. The kicks are visible: the reference with the kicks and the
    engine without them differ in the impacts after the first kick by more than ``tol.VISIBLE``
    times the tolerances, and at each kick the engine's state jumps by the kick, to rounding.
    """
    system, t_end, kicks = KICKED[case]
    tr = vi.simulate(system, t_end, rtol=RTOL, atol=ATOL, loop="off", kicks=kicks)
    ref = KickedReference(system, t_end, kicks)
    assert set(ref.impact_stop.tolist()) == set(range(len(system.stops)))
    assert_agree(tr, ref, t_end)
    for k in kicks:
        jump = tr.state(k.t, side="right") - tr.state(k.t, side="left")
        expected = np.zeros(2 * system.n_dof)
        expected[k.dof] += k.dx
        expected[system.n_dof + k.dof] += k.dv
        np.testing.assert_allclose(jump, expected, rtol=0, atol=1e-15)
    plain = vi.simulate(system, t_end, rtol=RTOL, atol=ATOL, loop="off")
    after = ref.impact_times > kicks[0].t
    later = plain.impacts.t > kicks[0].t
    n = min(np.count_nonzero(after), np.count_nonzero(later))
    assert n > 3
    shift = np.max(np.abs(ref.impact_times[after][:n] - plain.impacts.t[later][:n]))
    assert shift > tol.VISIBLE * tol.IMPACT_TIME * RTOL
