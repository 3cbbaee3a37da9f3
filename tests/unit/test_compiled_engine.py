"""The compiled engine against its reference twin, the Python engine (same algorithm).

Both engines run the same arithmetic (every sum in the fixed order of
:mod:`vibroimpact.engine.arith`; the same LAPACK routine for the eigenvalues), so they take the
same steps and agree to the bit. An algorithmic difference (a missed breakpoint, another stage
side, another step-size rule, another summation order) moves the step grid by 1e-9 relative or
more, because the error estimate turns any change in a stage into a change of the next step.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vibroimpact as vi
from same_run import assert_same_run  # tests/unit/same_run.py
from vibroimpact.engine.compiled import (
    NeedsPythonEngine,
    integrate_auto,
    integrate_compiled,
)
from vibroimpact.engine.integrator import integrate


def _arguments(
    system,
    *,
    rtol=1e-10,
    atol=None,
    loop="on",
    kicks=(),
    x0=None,
    v0=None,
    history=None,
    t_start=0.0,
    options=None,
):
    """What simulate() passes to integrate() for these simulate() arguments."""
    n = system.n_dof
    x = np.zeros(n) if x0 is None else np.asarray(x0, float)
    v = np.zeros(n) if v0 is None else np.asarray(v0, float)
    opts = options if options is not None else vi.SolverOptions()
    changes = {"rtol": rtol} if atol is None else {"rtol": rtol, "atol": atol}
    opts = dataclasses.replace(opts, **changes)
    y_hist = np.concatenate([x, v]) if history is None else np.asarray(history, float)
    return dict(
        x0=x, v0=v, y_hist=y_hist, t_start=t_start, options=opts, loop_mode=loop, kicks=tuple(kicks)
    )


def _both(system, t_end, **kw):
    args = _arguments(system, **kw)
    ref = integrate(system, t_end, **args)
    fast = integrate_compiled(system, t_end, **args)
    return ref, fast


PAPER_CASES = [
    ("paper-1dof", {"q": -0.01}, 60.0),
    ("paper-1dof", {}, 60.0),  # no loop: no history lookups, no breakpoints
    ("paper-1dof", {"q": -0.05, "p": 0.3, "R": 0.8}, 60.0),
    ("paper-2dof", {"q": -0.05}, 100.0),
    ("paper-2dof", {}, 100.0),
]


@pytest.mark.parametrize(("name", "overrides", "t_end"), PAPER_CASES)
def test_paper_cases_run_the_same_steps(name, overrides, t_end):
    system = vi.preset(name, **overrides).system()
    ref, fast = _both(system, t_end)
    assert len(ref.impacts) > 5  # the comparison covers impacts and breakpoints
    assert_same_run(ref, fast)
    assert fast.info["engine"] == "compiled"


def test_kicks_are_applied_and_recorded_like_the_python_engine():
    system = vi.preset("paper-1dof", q=-0.01).system()
    kicks = (vi.Kick(t=20.0, dv=0.01), vi.Kick(t=45.3, dx=-0.001, dv=-0.005))
    ref, fast = _both(system, 70.0, kicks=kicks)
    assert [e.kind for e in fast.events] == ["kick", "kick"]
    assert [e.t for e in fast.events] == [20.0, 45.3]
    assert_same_run(ref, fast)
    # the kick is a jump of the state at the step boundary
    assert fast.v(20.0, side="right")[0] - fast.v(20.0, side="left")[0] == pytest.approx(0.01)


def test_kicks_on_both_masses_of_the_2dof_model():
    system = vi.preset("paper-2dof", q=-0.05).system()
    kicks = (vi.Kick(t=30.0, dof=1, dv=0.05), vi.Kick(t=31.0, dof=0, dv=-0.05))
    ref, fast = _both(system, 80.0, kicks=kicks)
    assert_same_run(ref, fast)


def test_loop_off_has_no_loop_interval_and_agrees():
    system = vi.preset("paper-1dof", q=-0.01).system()
    ref, fast = _both(system, 60.0, loop="off")
    assert fast.loop_intervals.shape == (0, 2)
    assert_same_run(ref, fast)
    on = integrate_compiled(system, 60.0, **_arguments(system))
    assert on.loop_intervals.tolist() == [[0.0, 60.0]]
    # the loop acts in the transient (on a T-periodic orbit its force vanishes)
    k = min(len(on.impacts), len(fast.impacts), 10)
    assert np.max(np.abs(on.impacts.t[:k] - fast.impacts.t[:k])) > 1e-6


def test_two_sided_gap():
    base = vi.preset("paper-1dof", q=-0.01).system()
    stops = (
        vi.Stop(dof=0, position=0.0005, side=1, R=0.65),
        vi.Stop(dof=0, position=-0.0004, side=-1, R=0.8),
    )
    system = dataclasses.replace(base, stops=stops)
    ref, fast = _both(system, 60.0)
    assert set(fast.impacts.stop.tolist()) == {0, 1}
    assert_same_run(ref, fast)
    t = np.linspace(0.0, 60.0, 20001)
    x = fast.x(t)[:, 0]
    assert x.max() <= 0.0005 + 1e-12 and x.min() >= -0.0004 - 1e-12


def test_2dof_with_a_second_stop_on_the_other_mass():
    base = vi.preset("paper-2dof", q=-0.05).system()
    system = dataclasses.replace(
        base, stops=base.stops + (vi.Stop(dof=0, position=-0.2, side=-1, R=0.7),)
    )
    ref, fast = _both(system, 80.0)
    assert set(fast.impacts.stop.tolist()) == {0, 1}
    assert_same_run(ref, fast)


def test_three_dof_chain_with_stops_on_either_side():
    # any n_dof: a 3-DOF chain, stops on two DOFs (one from above, one from below), a kick
    M = np.diag([1.0, 0.5, 0.8])
    K = np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.5]])
    system = vi.LinearSystem(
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
    ref, fast = _both(system, 60.0, kicks=(vi.Kick(t=20.0, dof=2, dv=0.1),))
    assert set(fast.impacts.stop.tolist()) == {0, 1}
    assert_same_run(ref, fast)


def test_solver_options_start_time_and_history_are_honoured():
    system = vi.preset("paper-1dof", q=-0.01).system()
    opts = vi.SolverOptions(first_step=1e-3, max_step=0.05, breakpoint_depth=3)
    ref, fast = _both(
        system,
        40.0,
        rtol=1e-8,
        atol=1e-10,
        options=opts,
        t_start=5.0,
        x0=[0.0002],
        v0=[0.01],
        history=[0.0001, -0.002],
    )
    assert fast.h.max() <= 0.05 and fast.h[0] == 1e-3 and fast.t0[0] == 5.0
    assert_same_run(ref, fast)


def test_max_steps_status():
    system = vi.preset("paper-1dof", q=-0.01).system()
    ref, fast = _both(system, 80.0, options=vi.SolverOptions(max_steps=100))
    assert fast.status is vi.Status.MAX_STEPS and fast.n_steps == 100
    assert_same_run(ref, fast)


def test_the_impact_search_shortcut_changes_nothing():
    base = vi.preset("paper-1dof", q=-0.01).system()
    stops = (
        vi.Stop(dof=0, position=0.0005, side=1, R=0.65),
        vi.Stop(dof=0, position=-0.0004, side=-1, R=0.8),
    )
    system = dataclasses.replace(base, stops=stops)
    args = _arguments(system)
    a = integrate_compiled(system, 40.0, **args)
    b = integrate_compiled(system, 40.0, _shortcut=False, **args)
    assert np.array_equal(a.t0, b.t0) and np.array_equal(a.F, b.F)
    assert np.array_equal(a.impacts.t, b.impacts.t)


def test_trajectory_is_frozen_and_usable():
    model = vi.preset("paper-1dof", q=-0.01)
    fast = integrate_compiled(model.system(), 20.0, **_arguments(model.system()))
    for a in (fast.t0, fast.h, fast.y0, fast.F, fast.impacts.t, fast.loop_intervals):
        assert not a.flags.writeable
    assert fast.impacts.dof.dtype.kind == "i" and fast.impacts.stop.dtype.kind == "i"
    t_imp = fast.impacts.t[0]
    assert fast.x(t_imp)[0] == 0.0005  # put exactly on the stop
    assert fast.v(t_imp, side="left")[0] == pytest.approx(fast.impacts.v_minus[0], abs=1e-15)
    assert fast.v(t_imp, side="right")[0] == pytest.approx(fast.impacts.v_plus[0], abs=1e-15)


# --- contact modes: resting on a stop, chatter, release (compiled since the contact mode is) ---
def _mass_under(force, omega=1e-12, s=0.0, R=0.5):
    """A unit mass pushed by force * cos(omega t) (omega tiny: a constant force), stop above s."""
    return vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[0.0]],
        f_cos=[force],
        f_sin=[0.0],
        omega=omega,
        stops=(vi.Stop(0, s, 1, R),),
    )


def _kinds(traj):
    return {e.kind for e in traj.events}


@pytest.mark.parametrize(
    ("loop", "periods"), [pytest.param("on", 30, marks=pytest.mark.slow), ("off", 50)]
)
def test_stop_below_equilibrium_rests_and_releases_every_period(loop, periods):
    # s = -0.001: each period the mass chatters down onto the stop (the accumulation jump),
    # rests while the spring presses it there and is released when the contact force changes
    # sign; it starts on the stop (a zero-length impact at t = 0: 'contact')
    system = vi.preset("paper-1dof", s=-0.001, q=-0.01).system()
    ref, fast = _both(system, periods * system.period, loop=loop, x0=[-0.001])
    assert fast.info["engine"] == "compiled"
    kinds = [e.kind for e in ref.events]
    assert kinds[0] == "contact" and kinds.count("chatter") == kinds.count("release") == periods
    assert_same_run(ref, fast)


def test_chatter_velocity_cut_without_the_jump():
    # accumulation off: sequences end at the first impact slower than chatter_velocity
    system = vi.preset("paper-1dof", s=-0.001, q=-0.01).system()
    opts = vi.SolverOptions(accumulation=False, chatter_velocity=1e-3)
    ref, fast = _both(system, 20 * system.period, x0=[-0.001], options=opts)
    assert "chatter" in _kinds(ref)
    assert_same_run(ref, fast)


def test_every_impact_slower_than_chatter_velocity_ends_a_sequence():
    system = vi.preset("paper-1dof", q=-0.01).system()
    ref, fast = _both(system, 20.0, options=vi.SolverOptions(chatter_velocity=1.0))
    assert {"chatter", "release"} <= _kinds(ref)
    assert_same_run(ref, fast)


@pytest.mark.parametrize("accumulation", [True, False])
def test_mass_pressed_by_a_constant_force_chatters_then_rests(accumulation):
    # thrown away from the stop against a constant force: a geometric chatter sequence, then
    # rest to the end ('chatter' dated at the accumulation point with the jump on)
    system = _mass_under(2.0, R=0.8)
    opts = vi.SolverOptions(accumulation=accumulation)
    ref, fast = _both(system, 3.0, x0=[-0.05], v0=[-0.3], options=opts)
    assert [e.kind for e in ref.events] == ["chatter"] and len(ref.impacts) > 50
    assert_same_run(ref, fast)
    t = np.linspace(ref.events[0].t, 3.0, 20)[1:]
    np.testing.assert_array_equal(fast.x(t)[:, 0], 0.0)


def test_plastic_impact_rests_until_the_force_reverses_like_the_python_engine():
    ref, fast = _both(_mass_under(1.0, omega=1.0, R=0.0), 20.0, x0=[-0.2])
    assert [e.kind for e in ref.events][:2] == ["contact", "release"]
    assert fast.impacts.v_plus[0] == 0.0
    assert_same_run(ref, fast)
    # and in the paper's model, R = 0 at a stop inside the response
    base = vi.preset("paper-1dof", q=-0.01).system()
    system = dataclasses.replace(base, stops=(vi.Stop(dof=0, position=0.0005, side=1, R=0.0),))
    ref, fast = _both(system, 20.0)
    assert {"contact", "release"} <= _kinds(ref)
    assert_same_run(ref, fast)
    auto = integrate_auto(system, 20.0, **_arguments(system))
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info


def test_kicks_on_a_resting_mass():
    # a kick away from the stop releases the resting mass (plastic: it comes back to rest)
    ref, fast = _both(_mass_under(1.0, R=0.0), 4.0, x0=[-0.02], kicks=(vi.Kick(t=2.0, dv=-0.3),))
    assert [e.kind for e in ref.events] == ["contact", "kick", "release", "contact"]
    assert_same_run(ref, fast)
    # kicks into the stop and a displacement away from it on a chattering mass (R = 0.5)
    kicks = (vi.Kick(t=2.0, dv=0.3), vi.Kick(t=3.0, dx=-0.01))
    ref, fast = _both(_mass_under(1.0, R=0.5), 4.0, x0=[-0.02], kicks=kicks)
    assert [e.kind for e in ref.events].count("release") == 2
    assert_same_run(ref, fast)
    # kicks in the paper's model while it rests on the stop below the equilibrium
    system = vi.preset("paper-1dof", s=-0.001, q=-0.01).system()
    kicks = (vi.Kick(t=0.5, dv=-0.002), vi.Kick(t=10.3, dv=0.001), vi.Kick(t=20.0, dx=-0.0001))
    ref, fast = _both(system, 12 * system.period, x0=[-0.001], kicks=kicks)
    assert [e.kind for e in ref.events][:3] == ["contact", "kick", "release"]
    assert_same_run(ref, fast)


@pytest.mark.parametrize("q", [0.0, -0.05])
def test_2dof_mass_2_rests_on_the_stop_while_mass_1_moves(q):
    # the stop below the equilibrium, no friction (f = 0: TwoDOF has a friction element only for
    # f > 0): mass 2 chatters onto the stop, rests and is pulled off by mass 1, several times
    model = vi.preset("paper-2dof", s=-0.2, omega=0.4, q=q)
    system = model.system()
    assert not system.friction
    ref, fast = _both(system, 60.0, x0=[-0.2, -0.2])
    assert [e.kind for e in ref.events].count("release") >= 3 and "chatter" in _kinds(ref)
    assert_same_run(ref, fast)
    # mass 1 moves while mass 2 rests
    a, b = next((a, b) for a, b, label in fast.regimes() if label == "contact" and b - a > 1.0)
    t = np.linspace(a, b, 9)[1:-1]
    np.testing.assert_array_equal(fast.x(t)[:, 1], -0.2)
    assert np.ptp(fast.x(t)[:, 0]) > 1e-3


def test_2dof_with_both_masses_on_stops():
    # contact on two stops at once (two constraint rows), and a plastic stop under mass 1
    base = vi.preset("paper-2dof", s=-0.05, q=-0.05).system()
    both = dataclasses.replace(
        base, stops=base.stops + (vi.Stop(dof=0, position=-0.05, side=1, R=0.5),)
    )
    ref, fast = _both(both, 60.0, x0=[-0.05, -0.05])
    assert [e.kind for e in ref.events][:2] == ["contact", "contact"]
    assert_same_run(ref, fast)
    below = dataclasses.replace(
        base, stops=base.stops + (vi.Stop(dof=0, position=-0.1, side=-1, R=0.0),)
    )
    ref, fast = _both(below, 60.0, x0=[-0.05, -0.05])
    assert set(ref.impacts.stop.tolist()) == {0, 1} and {"contact", "chatter"} <= _kinds(ref)
    assert_same_run(ref, fast)


def test_contact_runs_do_not_depend_on_the_impact_search_shortcut():
    system = vi.preset("paper-2dof", s=-0.2, omega=0.4, q=-0.05).system()
    args = _arguments(system, x0=[-0.2, -0.2])
    a = integrate_compiled(system, 40.0, **args)
    b = integrate_compiled(system, 40.0, _shortcut=False, **args)
    assert_same_run(a, b)


def test_max_steps_in_a_contact_run():
    # max_steps ~80 % of the run's steps (612 with the default adaptive breakpoints, 873 with
    # every breakpoint exact: 700 was set for those), after its chatter and release events
    system = vi.preset("paper-1dof", s=-0.001, q=-0.01).system()
    opts = vi.SolverOptions(max_steps=500)
    ref, fast = _both(system, 20.0, x0=[-0.001], options=opts)
    assert fast.status is vi.Status.MAX_STEPS and {"chatter", "release"} <= _kinds(ref)
    assert_same_run(ref, fast)


def test_simulate_uses_the_compiled_engine_for_contact_runs():
    model = vi.preset("paper-1dof", s=-0.001)
    t_end = 10 * model.system().period
    auto = vi.simulate(model, t_end, x0=[-0.001])
    ref = vi.simulate(model, t_end, x0=[-0.001], engine="python")
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info
    assert vi.simulate(model, t_end, x0=[-0.001], engine="compiled").events == ref.events
    assert auto.events == ref.events and np.array_equal(auto.F, ref.F)


def _pressed_chain(n_dof):
    # free unit masses, each pressed onto a plastic stop of its own by a constant unit force
    return vi.LinearSystem(
        M=np.eye(n_dof),
        C=np.zeros((n_dof, n_dof)),
        K=np.zeros((n_dof, n_dof)),
        f_cos=np.ones(n_dof),
        f_sin=np.zeros(n_dof),
        omega=1e-12,
        stops=tuple(vi.Stop(dof=i, position=0.0, side=1, R=0.0) for i in range(n_dof)),
    )


def test_three_masses_resting_at_once_stay_compiled():
    system = _pressed_chain(4)
    ref, fast = _both(system, 1.0, x0=[-0.1, -0.2, -0.3, -0.8])
    assert [e.kind for e in ref.events] == ["contact"] * 3
    assert_same_run(ref, fast)


# --- fallbacks ----------------------------------------------------------------------------------
def test_more_than_three_contacts_at_once_need_the_python_engine():
    system = _pressed_chain(4)
    args = _arguments(system, x0=[-0.1, -0.2, -0.3, -0.4])
    with pytest.raises(NeedsPythonEngine, match="more than 3 stops") as info:
        integrate_compiled(system, 3.0, **args)
    assert info.value.t == pytest.approx(np.sqrt(0.8), abs=1e-9)  # the fourth rest
    auto = integrate_auto(system, 3.0, **args)
    assert auto.info["engine"] == "python" and "more than 3 stops" in auto.info["fallback"]
    assert [e.kind for e in auto.events] == ["contact"] * 4


def test_friction_and_supervisor_run_compiled():
    # issue 15: both ran in the Python engine before (test_friction_kernel.py and
    # test_supervisor_kernel.py compare them with it to the bit)
    model = vi.preset("paper-2dof", q=-0.05, f=0.01)
    system = model.system()
    assert system.friction
    args = _arguments(system)
    auto = integrate_auto(system, 10.0, **args)
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info
    s1 = vi.preset("paper-1dof", q=-0.01).system()
    sup = vi.Supervisor(on_threshold=1e-5, off_threshold=1e-6)
    args = _arguments(s1, loop="supervised")
    auto = integrate_auto(s1, 10.0, supervisor=sup, **args)
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info


def test_the_compiled_path_is_used_where_it_applies():
    system = vi.preset("paper-2dof", q=-0.05).system()
    auto = integrate_auto(system, 10.0, **_arguments(system))
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info


def test_a_kick_through_the_stop_raises_like_the_python_engine():
    system = vi.preset("paper-1dof", q=-0.01).system()
    args = _arguments(system, kicks=(vi.Kick(t=10.0, dx=0.01),))
    with pytest.raises(vi.ParameterError) as ref:
        integrate(system, 20.0, **args)
    with pytest.raises(vi.ParameterError) as fast:
        integrate_compiled(system, 20.0, **args)
    assert str(fast.value) == str(ref.value)


def test_invalid_arguments_raise_like_integrate():
    system = vi.preset("paper-1dof").system()
    with pytest.raises(vi.ParameterError, match="loop"):
        integrate_compiled(system, 1.0, **_arguments(system, loop="sometimes"))
    with pytest.raises(vi.ParameterError, match="kick.dof"):
        integrate_compiled(system, 1.0, **_arguments(system, kicks=(vi.Kick(t=0.5, dof=1),)))


@pytest.mark.parametrize(
    ("preset", "params", "t_end"),
    [("paper-1dof", {"q": -0.01}, 60.0), ("paper-2dof", {"q": -0.05}, 80.0)],
)
def test_runs_started_on_an_orbit_are_compiled_and_identical(preset, params, t_end):
    # the orbit's tabulated past is prepended to the kernel's history; its jumps schedule the
    # same breakpoints as in the Python engine
    from vibroimpact.analysis.orbits import find_periodic_orbit

    model = vi.preset(preset, **params)
    orbit = find_periodic_orbit(model)
    kicks = (vi.Kick(t=7.5, dv=0.01),)
    ref = vi.simulate(model, t_end, history=orbit, kicks=kicks, engine="python")
    fast = vi.simulate(model, t_end, history=orbit, kicks=kicks, engine="compiled")
    assert fast.info["engine"] == "compiled"
    assert len(ref.impacts) > 5
    assert_same_run(ref, fast)
    # both keep the orbit as the history before the start, and give the same state there
    assert fast.history is not None and ref.history is not None
    before = np.linspace(-orbit.period, -1e-3, 7)
    np.testing.assert_array_equal(fast.state(before), ref.state(before))
