"""The supervised loop in the compiled engine against its reference twin, the Python engine.

The supervisor (:class:`vibroimpact.Supervisor`, the paper's scheme) switches the delay loop on
when max_i |x_i(t) - x_i(t - T)| rises above its on-threshold (an event located on each step's
interpolant) and off once the error has stayed below the off-threshold for ``hold`` delays (a
scheduled time, updated after every step). Both twins do the same arithmetic, so the runs must
agree to the bit: steps, interpolants, impacts, events (loop_on and loop_off among them), the
loop's intervals and the counters. Before issue 15 a supervised run always went to the Python
engine (``integrate_compiled`` raised ``NeedsPythonEngine``), so each test here failed there.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_compiled_engine import _arguments

import vibroimpact as vi
from same_run import assert_same_run
from vibroimpact.engine.compiled import integrate_auto, integrate_compiled
from vibroimpact.engine.integrator import integrate

PAPER_SUPERVISOR = vi.Supervisor(on_threshold=1e-5, off_threshold=1e-6)  # on at 10 mu, off below mu


def _both(system, t_end, supervisor, loop="supervised", **kw):
    args = _arguments(system, loop=loop, **kw)
    ref = integrate(system, t_end, supervisor=supervisor, **args)
    fast = integrate_compiled(system, t_end, supervisor=supervisor, **args)
    return ref, fast


def _switches(traj) -> list[str]:
    return [e.kind.value for e in traj.events if e.kind.value in ("loop_on", "loop_off")]


def test_the_papers_supervisor_scenario_is_compiled_and_identical():
    """Paper-1dof, q = -0.01: the loop switches on during the transient from rest and off once
    periodic, on again right after the disturbance at t = 100 and off once periodic again."""
    model = vi.preset("paper-1dof", q=-0.01)
    kicks = (vi.Kick(t=100.0, dv=0.005),)
    ref = vi.simulate(model, 200.0, loop="supervised", kicks=kicks, engine="python")
    fast = vi.simulate(model, 200.0, loop="supervised", kicks=kicks, engine="compiled")
    assert fast.info["engine"] == "compiled"
    assert _switches(ref) == ["loop_on", "loop_off", "loop_on", "loop_off"]
    assert 100.0 < ref.loop_intervals[1, 0] < 100.1 and ref.loop_intervals[1, 1] < 200.0
    assert_same_run(ref, fast)


@pytest.mark.parametrize(
    ("preset", "params", "t_end", "sup", "kw"),
    [
        ("paper-1dof", {"q": -0.01}, 120.0, vi.Supervisor(1e-5, 1e-6, hold=2.0), {}),
        ("paper-1dof", {"q": -0.05, "p": 0.3}, 80.0, vi.Supervisor(1e-4, 1e-5, start_on=True), {}),
        (
            "paper-1dof",
            {"q": -0.01},
            120.0,
            PAPER_SUPERVISOR,
            {"kicks": (vi.Kick(t=60.0, dv=0.002), vi.Kick(t=61.0, dv=-0.001))},
        ),
        (
            "paper-2dof",
            {"q": -0.05},
            200.0,
            vi.Supervisor(1e-4, 1e-5),
            {"kicks": (vi.Kick(t=120.0, dof=1, dv=0.01),)},
        ),
        # friction and the supervisor together
        (
            "paper-2dof",
            {"q": -0.05, "f": 0.1},
            160.0,
            vi.Supervisor(1e-4, 1e-5),
            {"kicks": (vi.Kick(t=100.0, dof=0, dv=0.01),)},
        ),
    ],
)
def test_supervised_runs_are_compiled_and_identical(preset, params, t_end, sup, kw):
    """Supervised runs: switched on and off, kicked, started with the loop on, with friction."""
    system = vi.preset(preset, **params).system()
    ref, fast = _both(system, t_end, sup, **kw)
    assert fast.info["engine"] == "compiled"
    assert _switches(ref)  # the supervisor acts (the 2-DOF runs stay on after the kick)
    if preset == "paper-1dof":
        assert "loop_off" in _switches(ref)
    assert_same_run(ref, fast)


def test_a_supervisor_with_the_loop_on_and_the_auto_engine():
    """loop_mode 'on' with a supervisor (it may switch the loop off), through integrate_auto."""
    system = vi.preset("paper-1dof", q=-0.01).system()
    args = _arguments(system, loop="on")
    ref = integrate(system, 100.0, supervisor=PAPER_SUPERVISOR, **args)
    auto = integrate_auto(system, 100.0, supervisor=PAPER_SUPERVISOR, **args)
    assert auto.info["engine"] == "compiled" and "fallback" not in auto.info
    assert _switches(ref)[:1] == ["loop_off"]
    assert_same_run(ref, auto)


def test_a_supervised_run_started_on_an_orbit_is_identical():
    """Started on the periodic orbit (its tabulated past ahead of the run's own steps), kicked:
    the error reads the orbit's table, then the run's steps."""
    from vibroimpact.analysis.orbits import find_periodic_orbit

    model = vi.preset("paper-1dof", q=-0.01)
    orbit = find_periodic_orbit(model)
    kw = dict(history=orbit, loop="supervised", kicks=[vi.Kick(t=20.0, dv=0.003)])
    ref = vi.simulate(model, 80.0, engine="python", **kw)
    fast = vi.simulate(model, 80.0, engine="compiled", **kw)
    assert _switches(ref)[:1] == ["loop_on"] and ref.loop_intervals[0, 0] >= 20.0
    assert_same_run(ref, fast)
    np.testing.assert_array_equal(fast.loop_intervals, ref.loop_intervals)
