"""The call path of ``vi.simulate`` around the compiled kernel: what it builds quickly is what
the slower, general code builds.

* ``trajectory.new_frozen`` (the Trajectory and ImpactTable of a compiled run, built without
  the frozen dataclass's ``__init__``) gives the object the constructor gives, and hands any
  other set of fields to the constructor;
* ``SolverOptions`` keeps a value of the exact type inside its range as it is and sends every
  other one through ``check_real`` / ``check_int`` (the same value, or the same error naming the
  field, its value and the valid range);
* the kernel's call holds SIGINT back (a Ctrl-C during a run is a KeyboardInterrupt after it,
  never a handler run inside numba's boxing of the result), and SIGTERM's default action too
  until a call of the dispatcher has returned (the first may compile).
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import threading

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.options import SolverOptions
from vibroimpact.errors import ParameterError, check_int, check_real
from vibroimpact.signals import handlers_deferred, signals_deferred
from vibroimpact.trajectory import ImpactTable, Trajectory, new_frozen


def _run():
    return vi.simulate(vi.preset("paper-2dof", q=-0.05), 20.0, rtol=1e-8, atol=1e-11)


def test_a_compiled_runs_trajectory_is_the_one_its_constructor_builds():
    """Its ``__dict__``: every field, in the fields' order, the same objects as
    ``Trajectory(**fields)`` sets (and so for its ImpactTable)."""
    tr = _run()
    assert tr.info["engine"] == "compiled"
    for obj, cls in ((tr, Trajectory), (tr.impacts, ImpactTable)):
        names = [f.name for f in dataclasses.fields(cls)]
        built = cls(**{n: getattr(obj, n) for n in names})
        assert list(vars(obj)) == names == list(vars(built))
        assert all(vars(obj)[n] is vars(built)[n] for n in names)
        assert type(obj) is cls


def test_new_frozen_hands_other_fields_to_the_constructor():
    """A field missing takes its default (or raises, as the constructor does), one more or a
    misspelt one raises the constructor's TypeError, another order is the constructor's object
    (fields in order): never an object short of a field."""
    tr = _run()
    values = {f.name: getattr(tr, f.name) for f in dataclasses.fields(Trajectory)}
    short = dict(values)
    del short["info"]  # has a default
    assert new_frozen(Trajectory, short).info == {}
    del short["message"]  # has none
    with pytest.raises(TypeError):
        new_frozen(Trajectory, short)
    with pytest.raises(TypeError):
        new_frozen(Trajectory, dict(values, extra=1))
    reordered = dict(reversed(list(values.items())))
    assert list(vars(new_frozen(Trajectory, reordered))) == list(values)


#: per field of SolverOptions: the check the fast path stands in for
CHECKS = {
    "rtol": lambda v: check_real("rtol", v, ge=1e-14, lt=1.0),
    "atol": lambda v: check_real("atol", v, gt=0.0),
    "max_step": lambda v: check_real("max_step", v, gt=0.0),
    "first_step": lambda v: check_real("first_step", v, gt=0.0),
    "max_steps": lambda v: check_int("max_steps", v, ge=1),
    "breakpoint_depth": lambda v: check_int("breakpoint_depth", v, ge=0),
    "event_samples": lambda v: check_int("event_samples", v, ge=2),
    "chatter_velocity": lambda v: check_real("chatter_velocity", v, ge=0.0),
    "grazing_velocity": lambda v: check_real("grazing_velocity", v, ge=0.0),
}
REALS = [
    1e-14, np.nextafter(1e-14, 0.0), 0.5, np.nextafter(1.0, 0.0), 1.0, 0.0, -0.0, -1e-300,
    5e-324, 1e300, math.inf, -math.inf, math.nan, 2, True, np.float64(0.1), np.float32(0.25),
    np.int64(3), "0.1", None,
]  # fmt: skip
INTS = [0, 1, 2, 3, -1, 2_000_000, 2.0, 2.5, True, np.int64(5), np.int32(0), "3", None, math.nan]


def _bits(v):
    return (type(v), np.float64(v).tobytes() if type(v) is float else v)


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_options_keep_what_the_checks_return_and_raise_what_they_raise(name):
    """Each value of the grid, given to one field: the field holds exactly what the check
    returns (type and bits: -0.0 stays -0.0, 2 becomes 2.0, numpy scalars Python numbers), or
    the constructor raises the check's ParameterError (the same message); None where the field
    takes None."""
    values = REALS if name not in ("max_steps", "breakpoint_depth", "event_samples") else INTS
    for v in values:
        if v is None and name in ("max_step", "first_step"):
            assert getattr(SolverOptions(**{name: v}), name) is None
            continue
        try:
            want = CHECKS[name](v)
        except ParameterError as exc:
            with pytest.raises(ParameterError) as got:
                SolverOptions(**{name: v})
            assert str(got.value) == str(exc), (name, v)
            continue
        assert _bits(getattr(SolverOptions(**{name: v}), name)) == _bits(want), (name, v)


@pytest.mark.parametrize("name", ["accumulation", "adaptive_breakpoints"])
def test_options_flags_take_bools_only(name):
    """True, False and numpy's bools (as bools); adaptive_breakpoints None; anything else the
    error naming the field."""
    for v in (True, False, np.bool_(True), np.bool_(False)):
        got = getattr(SolverOptions(**{name: v}), name)
        assert type(got) is bool and got == bool(v)
    if name == "adaptive_breakpoints":
        assert SolverOptions(adaptive_breakpoints=None).adaptive_breakpoints is None
    for v in (1, 0, 1.0, "yes", None if name == "accumulation" else "no"):
        with pytest.raises(ParameterError, match=name):
            SolverOptions(**{name: v})


def test_a_ctrl_c_during_a_compiled_run_is_a_keyboard_interrupt_after_it():
    """SIGINT sent while the kernel runs: the run completes and KeyboardInterrupt follows. Not
    held, the handler runs in the first Python call numba makes boxing the result, and the
    call fails with a SystemError ('returned a result with an exception set')."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    model = vi.preset("paper-2dof", q=-0.05)
    vi.simulate(model, 1.0, engine="compiled")  # loaded (and compiled) before the timer runs
    timer = threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT))
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            vi.simulate(model, 3e4, engine="compiled")  # ~0.3 s (more under load)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


def test_handlers_deferred_leaves_the_default_action_and_ignore_alone():
    """SIGTERM at its default action and an ignored SIGINT stay as they are inside the block;
    a Python handler is held (the signal delivered to it after the block), as by
    signals_deferred, which holds the default action too."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    seen = []
    old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
    old_term = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        with handlers_deferred():
            assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
            assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        with signals_deferred():
            assert signal.getsignal(signal.SIGTERM) != signal.SIG_DFL
        signal.signal(signal.SIGINT, lambda s, f: seen.append(s))
        with handlers_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            assert seen == []
        assert seen == [signal.SIGINT]
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)


def test_the_first_call_of_a_dispatcher_holds_sigterm_back(monkeypatch):
    """The first call of ``_kernels.run`` (it may compile) runs with SIGTERM's default action
    held back; the next ones with it left alone (no Python code can run on it)."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    from vibroimpact.engine import _kernels, compiled

    model = vi.preset("paper-1dof", q=-0.01)
    vi.simulate(model, 1.0, engine="compiled")
    original = _kernels.run
    during = []

    def spy(*args):
        during.append(signal.getsignal(signal.SIGTERM))
        return original(*args)

    old_term = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        monkeypatch.setattr(_kernels, "run", spy)  # a new dispatcher: not yet returned from
        first = vi.simulate(model, 1.0, engine="compiled")
        second = vi.simulate(model, 1.0, engine="compiled")
    finally:
        signal.signal(signal.SIGTERM, old_term)
        monkeypatch.undo()
        compiled._kernels()
    assert during[0] != signal.SIG_DFL and during[1] == signal.SIG_DFL
    assert first.t0.tobytes() == second.t0.tobytes()


def test_the_last_models_system_is_not_served_after_a_field_changed_in_place():
    """``system_of`` serves the model of the last call its system again while every field
    holds the objects it held then; one set anew on the same object (object.__setattr__ on the
    frozen model: the same object, another value) gets the system of its new values, and the
    run of a model built with them (a stale system would give the first run)."""
    from vibroimpact import simulation

    model = vi.preset("paper-1dof", q=-0.01)
    first = vi.simulate(model, 20.0)
    assert simulation.system_of(model) is simulation.system_of(model)
    object.__setattr__(model, "q", -0.02)
    changed = vi.simulate(model, 20.0)
    want = vi.simulate(vi.preset("paper-1dof", q=-0.02), 20.0)
    assert changed.t0.tobytes() == want.t0.tobytes()
    assert changed.t0.tobytes() != first.t0.tobytes()
    assert simulation.system_of(model).delay == want.system.delay
    object.__setattr__(model, "q", -0.01)  # the first value again, a new float object
    assert vi.simulate(model, 20.0).t0.tobytes() == first.t0.tobytes()


def test_a_new_options_object_gets_the_last_tuple_only_for_the_same_values_and_types():
    """``_control`` serves a new options object with the last one's values the last tuple;
    the same values of other types (a field set to 1000.0 where the last had 1000: equal as
    numbers) or a float zero of the other sign get the tuple of their own key."""
    from vibroimpact import simulation
    from vibroimpact.engine import compiled

    model = vi.preset("paper-1dof", q=-0.01)
    system = simulation.system_of(model)
    tables = compiled._system_tables(system)
    base = SolverOptions(rtol=1e-8, atol=1e-11, max_steps=1000)
    kept = compiled._control(system, tables, base, True)
    assert compiled._control(system, tables, dataclasses.replace(base), True) is kept
    other = dataclasses.replace(base)
    object.__setattr__(other, "max_steps", 1000.0)
    assert compiled._control(system, tables, other, True) is not kept
    zero = SolverOptions(rtol=1e-8, atol=1e-11, chatter_velocity=0.0)
    z = compiled._control(system, tables, zero, True)
    minus = dataclasses.replace(zero, chatter_velocity=-0.0)
    assert compiled._control(system, tables, minus, True) is not z
