"""Friction elements in the compiled engine against its reference twin, the Python engine.

The twins run the same arithmetic (see ``test_compiled_engine.py``), friction included: the
Coulomb forces of the slipping elements, the constraint force of a stuck one, its projection
onto the stuck mode (w has entries 0 and +-1, so its dot products are exact in any order), the
stick and slip event functions. So the runs must agree to the bit: the same steps,
interpolants, impacts, events and counters. Before issue 15 every run with a friction element
went to the Python engine (``integrate_compiled`` raised ``NeedsPythonEngine``), so each test
here failed there.

What still goes to the Python engine (too many elements, untabulated contact modes) is said in
the run's info and in the CLI's JSON.
"""

from __future__ import annotations

import dataclasses
import json
from collections import Counter

import numpy as np
import pytest
from test_compiled_engine import _arguments, _both

import vibroimpact as vi
from same_run import assert_same_run
from vibroimpact.cli import main as cli_main
from vibroimpact.engine.compiled import MAX_FRICTION, integrate_auto, integrate_compiled
from vibroimpact.engine.integrator import integrate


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
    assert_same_run(ref, fast)


def test_stuck_masses_slip_at_a_kick_and_at_impacts_identically():
    """A kick on one mass of a stuck pair sets it slipping (slip_jumped), as does an impact."""
    system = vi.preset("paper-2dof", f=0.2, q=-0.05).system()
    kicks = (vi.Kick(t=2.0, dof=0, dv=0.05), vi.Kick(t=30.0, dof=1, dv=-0.02, dx=-0.01))
    ref, fast = _both(system, 60.0, kicks=kicks)
    assert [e.kind.value for e in ref.events if e.t == 2.0][:2] == ["kick", "slip"]
    assert_same_run(ref, fast)


def test_two_friction_elements_against_the_ground_are_identical():
    """Two elements (each mass against the ground) moving from the start: both slip, stick,
    reverse; the run is bitwise the Python engine's where it stays compiled."""
    base = vi.preset("paper-2dof", q=-0.05).system()
    fr = (vi.Friction(a=0, b=None, f=0.02), vi.Friction(a=1, b=None, f=0.01))
    system = dataclasses.replace(base, friction=fr)
    ref, fast = _both(system, 40.0, v0=[0.2, -0.1])
    assert {"slip"} <= set(_kinds(ref))
    assert_same_run(ref, fast)


# --- a stick beside another constraint ----------------------------------------------------------
def test_a_stick_beside_another_constraint_runs_compiled_and_bitwise():
    """R = 0: the mass rests on the stop after each impact, and the pair sticks while it rests.

    The velocity is projected onto all the constraints of the stuck mode (the rest on the stop
    and the stuck element) by fixed-order sums in both twins (a BLAS product in the Python twin
    did not match the kernels' sums in the last bit, so this case fell back before): the run is
    compiled, it has contacts and sticks, and it is the Python run to the bit.
    """
    model = vi.preset("paper-2dof", R=0.0, f=0.3)
    system = model.system()
    args = _arguments(system)
    fast = integrate_compiled(system, 100.0, **args)
    ref = integrate(system, 100.0, **args)
    kinds = _kinds(ref)
    assert kinds["contact"] > 0 and kinds["stick"] > 0
    assert_same_run(ref, fast)
    assert vi.simulate(model, 100.0).info["engine"] == "compiled"


def test_the_cli_says_which_engine_ran_and_why(capsys, monkeypatch):
    """``simulate --json``: 'compiled' for friction runs (also R = 0, sticking while resting on
    the stop), and 'python' with the reason for a run that falls back (a reason injected where
    the compiled engine states what it cannot run, since no preset falls back any more)."""
    from vibroimpact.engine import compiled

    def argv(*sets):
        out = ["simulate", "--preset", "paper-2dof", "--t-end", "100", "--json"]
        for s in sets:
            out += ["--set", s]
        return out

    for sets in (["f=0.1"], ["f=0.3", "R=0"]):
        assert cli_main(argv(*sets)) == 0
        got = json.loads(capsys.readouterr().out)
        assert got["engine"] == {"name": "compiled", "reason": None}
    monkeypatch.setattr(compiled, "compiled_unsupported_reason", lambda *a: "a test reason")
    assert cli_main(argv("f=0.1")) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["engine"] == {"name": "python", "reason": "a test reason"}


def test_too_many_friction_elements_fall_back_before_the_run():
    """More elements than the compiled engine tabulates: refused before the run, with why."""
    base = vi.preset("paper-2dof").system()
    fr = tuple(vi.Friction(a=0, b=None, f=0.01) for _ in range(MAX_FRICTION + 1))
    system = dataclasses.replace(base, friction=fr)
    auto = integrate_auto(system, 1.0, **_arguments(system, v0=[0.1, 0.0]))
    assert auto.info["engine"] == "python"
    assert auto.info["fallback"] == f"more than {MAX_FRICTION} friction elements (5)"
    np.testing.assert_array_equal(auto.t0[:1], [0.0])
