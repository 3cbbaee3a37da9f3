"""Friction elements in the compiled engine against its reference twin, the Python engine.

The twins run the same arithmetic (see ``test_compiled_engine.py``), friction included: the
Coulomb forces of the slipping elements, the constraint force of a stuck one, its projection
onto the stuck mode (w has entries 0 and +-1, so its dot products are exact in any order), the
stick and slip event functions. So the runs must agree to the bit: the same steps,
interpolants, impacts, events and counters. Before issue 15 every run with a friction element
went to the Python engine (``integrate_compiled`` raised ``NeedsPythonEngine``), so each test
here failed there.

What still goes to the Python engine is said in the run's info and in the CLI's JSON: a friction
element that would stick while another constraint holds (a mass resting on a stop, another
element stuck), where the Python engine projects the velocity with numpy's BLAS products.
"""

from __future__ import annotations

import dataclasses
import json
from collections import Counter

import numpy as np
import pytest
from test_compiled_engine import _arguments, _assert_same_run, _both

import vibroimpact as vi
from vibroimpact.cli import main as cli_main
from vibroimpact.engine.codes import R_PROJECTION, REASONS, NeedsPythonEngine
from vibroimpact.engine.compiled import MAX_FRICTION, integrate_auto, integrate_compiled

PROJECTION = REASONS[R_PROJECTION]


def _kinds(traj) -> Counter:
    return Counter(e.kind.value for e in traj.events)


@pytest.mark.parametrize(
    ("params", "t_end", "kw"),
    [
        ({"q": -0.05, "f": 0.05}, 100.0, {}),  # issue 15's case: slips, refused sticks
        ({"q": -0.05, "f": 0.1}, 80.0, {}),  # a stick phase each period, released by its force
        ({"f": 0.2}, 80.0, {}),  # no loop; long sticks
        ({"q": -0.05, "f": 0.01}, 60.0, {"rtol": 1e-8}),
        ({"f": 0.1, "q": -0.05}, 60.0, {"v0": [0.1, -0.2], "x0": [0.05, 0.1]}),  # slip at t0
    ],
)
def test_friction_runs_are_compiled_and_identical(params, t_end, kw):
    """The paper's 2-DOF system with Coulomb friction f between the masses: bitwise equal."""
    system = vi.preset("paper-2dof", **params).system()
    assert system.friction
    ref, fast = _both(system, t_end, **kw)
    assert fast.info["engine"] == "compiled"
    assert len(ref.impacts) > 5
    kinds = _kinds(ref)
    assert kinds["slip"] > 0  # the case moves the friction element
    if params["f"] >= 0.1:
        assert kinds["stick"] > 0  # sticking onset and release both happen
    _assert_same_run(ref, fast)


def test_stuck_masses_slip_at_a_kick_and_at_impacts_identically():
    """A kick on one mass of a stuck pair sets it slipping (slip_jumped), as does an impact."""
    system = vi.preset("paper-2dof", f=0.2, q=-0.05).system()
    kicks = (vi.Kick(t=2.0, dof=0, dv=0.05), vi.Kick(t=30.0, dof=1, dv=-0.02, dx=-0.01))
    ref, fast = _both(system, 60.0, kicks=kicks)
    assert [e.kind.value for e in ref.events if e.t == 2.0][:2] == ["kick", "slip"]
    _assert_same_run(ref, fast)


def test_two_friction_elements_against_the_ground_are_identical():
    """Two elements (each mass against the ground) moving from the start: both slip, stick,
    reverse; the run is bitwise the Python engine's where it stays compiled."""
    base = vi.preset("paper-2dof", q=-0.05).system()
    fr = (vi.Friction(a=0, b=None, f=0.02), vi.Friction(a=1, b=None, f=0.01))
    system = dataclasses.replace(base, friction=fr)
    ref, fast = _both(system, 40.0, v0=[0.2, -0.1])
    assert {"slip"} <= set(_kinds(ref))
    _assert_same_run(ref, fast)


# --- what still falls back says why -------------------------------------------------------------
def test_a_stick_beside_another_constraint_falls_back_and_says_why():
    """R = 0: the mass rests on the stop after each impact, and the pair sticks while it rests.

    The compiled engine hands the run back at that stick (R_PROJECTION); integrate_auto runs the
    Python engine from the start and records the reason in info; simulate(engine='compiled')
    refuses the case with it.
    """
    model = vi.preset("paper-2dof", R=0.0, f=0.3)
    system = model.system()
    args = _arguments(system)
    with pytest.raises(NeedsPythonEngine) as info:
        integrate_compiled(system, 100.0, **args)
    assert info.value.reason == PROJECTION and info.value.t > 0.0
    auto = integrate_auto(system, 100.0, **args)
    assert auto.info["engine"] == "python" and auto.info["fallback"] == PROJECTION
    kinds = _kinds(auto)
    assert kinds["contact"] > 0 and kinds["stick"] > 0
    traj = vi.simulate(model, 100.0)
    assert traj.info["engine"] == "python" and traj.info["fallback"] == PROJECTION
    with pytest.raises(vi.ParameterError, match="would stick while a mass rests"):
        vi.simulate(model, 100.0, engine="compiled")


def test_the_cli_says_which_engine_ran_and_why(capsys):
    """``simulate --json``: 'compiled' for a friction run, 'python' and the reason for one that
    falls back."""
    for sets, name, reason in (
        (["f=0.1"], "compiled", None),
        (["f=0.3", "R=0"], "python", PROJECTION),
    ):
        argv = ["simulate", "--preset", "paper-2dof", "--t-end", "100", "--json"]
        for s in sets:
            argv += ["--set", s]
        assert cli_main(argv) == 0
        got = json.loads(capsys.readouterr().out)
        assert got["engine"] == {"name": name, "reason": reason}


def test_too_many_friction_elements_fall_back_before_the_run():
    """More elements than the compiled engine tabulates: refused before the run, with why."""
    base = vi.preset("paper-2dof").system()
    fr = tuple(vi.Friction(a=0, b=None, f=0.01) for _ in range(MAX_FRICTION + 1))
    system = dataclasses.replace(base, friction=fr)
    auto = integrate_auto(system, 1.0, **_arguments(system, v0=[0.1, 0.0]))
    assert auto.info["engine"] == "python"
    assert auto.info["fallback"] == f"more than {MAX_FRICTION} friction elements (5)"
    np.testing.assert_array_equal(auto.t0[:1], [0.0])
