"""What ``vi.simulate`` keeps between calls never serves a run another run's tables.

``simulate`` keeps the built-in models' systems by their exact field values
(``simulation.system_of``), the compiled kernel's tables per LinearSystem and its control tuple
per options object and by its values (``engine.compiled._system_tables``, ``_control``), and
shares a few constant arrays between calls. Each test compares a run served from those caches
with the same run of the Python engine (the compiled engine's twin, bitwise the same run:
``tests/unit/test_compiled_engine.py``) on a fresh ``model.system()`` object, which reads none
of those caches, to the bit, and checks that the case it guards does change the run, so a stale
entry (a key that ignores a field, an options object not told apart, a table the kernel wrote
into) makes it fail.
"""

from __future__ import annotations

import copy as copying
import dataclasses
import pickle

import numpy as np
import pytest

import vibroimpact as vi
from general_models import MODE_SWITCH
from general_models import model as general_model
from vibroimpact import simulation
from vibroimpact.engine import compiled, general
from vibroimpact.engine.integrator import integrate
from vibroimpact.engine.options import SolverOptions

pytest.importorskip("numba")

T_END = 30.0  # several impacts of the paper's 1-DOF case (about one per period 2.2 s)


def _fresh(model, t_end, options=None, **kw):
    """The Python engine's run of ``model`` from a new system object (no cache reaches it)."""
    system = model.system()
    n = system.n_dof
    x = np.zeros(n)
    opts = options if options is not None else SolverOptions()
    return integrate(system, t_end, x0=x, v0=x, y_hist=np.zeros(2 * n), options=opts, **kw)


def _same(a, b) -> bool:
    """The same steps, impacts, events and end, to the bit (and the same dtypes)."""
    arrays = [(a.t0, b.t0), (a.h, b.h), (a.y0, b.y0), (a.F, b.F)]
    ia, ib = a.impacts, b.impacts
    arrays += [(getattr(ia, c), getattr(ib, c)) for c in ("t", "dof", "stop", "v_minus", "v_plus")]
    return (
        all(
            x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
            for x, y in arrays
        )
        and a.events == b.events
        and a.t_end == b.t_end
        and a.info["n_fev"] == b.info["n_fev"]
    )


def test_two_models_differing_in_one_parameter_get_their_own_runs():
    """A model run after another that differs from it in one gain only (q) runs its own
    system: the same as from a fresh system, and not the first model's run."""
    a = vi.preset("paper-1dof", q=-0.01)
    b = a.replace(q=-0.02)
    run_a = vi.simulate(a, T_END)
    run_b = vi.simulate(b, T_END)
    assert _same(run_a, _fresh(a, T_END))
    assert _same(run_b, _fresh(b, T_END))
    assert not _same(run_a, run_b)  # the gain does change the run


def test_a_model_and_its_copies_share_one_system_and_one_run():
    """An equal copy (``dataclasses.replace`` without changes, the preset built again) gets
    the same run; a copy with one field changed (the stop's position) another one."""
    a = vi.preset("paper-1dof", q=-0.01)
    run = vi.simulate(a, T_END)
    for copy in (dataclasses.replace(a), vi.preset("paper-1dof", q=-0.01)):
        again = vi.simulate(copy, T_END)
        assert _same(again, run)
        assert again.model is copy
    moved = dataclasses.replace(a, s=a.s * 1.5)
    run_moved = vi.simulate(moved, T_END)
    assert _same(run_moved, _fresh(moved, T_END))
    assert not _same(run_moved, run)


def test_the_model_key_tells_apart_what_equality_does_not():
    """0.0 and -0.0 (equal as floats) and 1, 1.0, True (equal as numbers) are other values
    for the system a model builds; the key of the model cache keeps them apart, and takes
    numpy scalars for no key at all."""
    a = vi.preset("paper-1dof", q=0.0)
    b = dataclasses.replace(a, q=-0.0)
    assert a == b  # dataclass equality cannot tell them apart
    assert simulation._exact_key(a) != simulation._exact_key(b)

    @dataclasses.dataclass(frozen=True)
    class Box:
        v: object

    keys = {simulation._exact_key(Box(v)) for v in (1, 1.0, True)}
    assert len(keys) == 3
    assert simulation._exact_key(Box(np.float64(1.0))) is None


def test_another_options_object_is_not_served_the_last_ones_tables():
    """The control tuple is kept per options object: a changed copy (another rtol, another
    breakpoint depth) on the same model runs with its own values."""
    model = vi.preset("paper-1dof", q=-0.01)
    o1 = SolverOptions(rtol=1e-8, atol=1e-11)
    runs = {}
    for opts in (
        o1,
        dataclasses.replace(o1, rtol=1e-10),
        dataclasses.replace(o1, breakpoint_depth=3),
    ):
        runs[opts] = vi.simulate(model, T_END, options=opts)
        assert _same(runs[opts], _fresh(model, T_END, options=opts))
    first, *others = runs.values()
    assert all(not _same(first, r) for r in others)
    assert _same(vi.simulate(model, T_END, options=o1), first)  # back to the first: its run


def test_options_equal_in_value_share_a_control_tuple_and_others_do_not():
    """The control tuple is also kept by the options' values (a new SolverOptions per run, or
    ``rtol=``, would rebuild it every time): a new object with the same values gets the kept
    tuple; each field the tuple reads, changed alone (by one ulp for a float, to -0.0 where
    ``==`` would not tell it from 0.0), gets its own, and runs as the Python engine does."""
    model = vi.preset("paper-1dof", q=-0.01)
    system = simulation.system_of(model)
    tables = compiled._system_tables(system)
    base = SolverOptions(rtol=1e-8, atol=1e-11, chatter_velocity=0.0)
    kept = compiled._control(system, tables, base, True)
    again = compiled._control(system, tables, SolverOptions(**dataclasses.asdict(base)), True)
    assert again is kept
    changes = [
        dict(rtol=np.nextafter(1e-8, 1.0)),
        dict(atol=np.nextafter(1e-11, 1.0)),
        dict(max_step=0.5),
        dict(first_step=1e-4),
        dict(max_steps=1000),
        dict(breakpoint_depth=3),
        dict(chatter_velocity=-0.0),
        dict(accumulation=False),
        dict(adaptive_breakpoints=False),
    ]
    for change in changes:
        other = dataclasses.replace(base, **change)
        got = compiled._control(system, tables, other, True)
        assert got is not kept, change
        assert compiled._control(system, tables, base, True) is kept
    assert compiled._control(system, tables, base, False) is not kept  # the loop off
    for change in (dict(rtol=np.nextafter(1e-8, 1.0)), dict(adaptive_breakpoints=False)):
        opts = dataclasses.replace(base, **change)
        assert _same(vi.simulate(model, T_END, options=opts), _fresh(model, T_END, options=opts))


def test_the_loop_switched_off_is_not_served_the_loops_tables():
    """``loop='off'`` after ``'on'`` on the same system: the model tuple without the delay."""
    model = vi.preset("paper-1dof", q=-0.01)
    on = vi.simulate(model, T_END)
    off = vi.simulate(model, T_END, loop="off")
    assert _same(off, _fresh(model, T_END, loop_mode="off"))
    assert not _same(on, off)


def test_a_changed_system_and_a_pickled_one_run_as_built_from_nothing():
    """A bare LinearSystem keeps its tables; ``dataclasses.replace`` of it (another delay) and
    a pickled copy are other objects, and run as fresh systems do."""
    model = vi.preset("paper-1dof", q=-0.01)
    system = model.system()
    run = vi.simulate(system, T_END)
    assert run.model is None
    longer = dataclasses.replace(system, delay=system.delay * 1.1)
    run_longer = vi.simulate(longer, T_END)
    assert not _same(run, run_longer)
    x = np.zeros(1)
    expected = integrate(
        dataclasses.replace(system, delay=system.delay * 1.1), T_END, x0=x, v0=x,
        y_hist=np.zeros(2), options=SolverOptions(),
    )  # fmt: skip
    assert _same(run_longer, expected)
    assert _same(vi.simulate(pickle.loads(pickle.dumps(system)), T_END), run)


def _snapshot(tables) -> list[bytes]:
    arrays = [tables.mdl[0][0], *tables.stops, *tables.modes]
    if tables.ctrl is not None:
        arrays.append(tables.ctrl[2][-1])
    return [a.tobytes() for a in arrays]


def _shared() -> list[bytes]:
    arrays = [*compiled._NO_KICKS, *compiled._NO_SUPERVISOR.values(), *compiled._TH.values()]
    arrays += [a for a in compiled._TAB]
    for pre in compiled._NO_HISTORY.values():
        arrays += list(pre)
    return [a.tobytes() + str((a.dtype, a.shape)).encode() for a in arrays]


def test_the_kernel_leaves_the_tables_it_is_handed_as_they_were_built():
    """The tables kept per system and the constant arrays shared by every call are read, never
    written, by the kernel: after runs through impacts, chatter, rest on the stop and release,
    a kick, the supervised loop and friction (stick and slip), each equals a copy built anew."""
    one = vi.preset("paper-1dof", q=-0.01)
    below = vi.preset("paper-1dof", q=-0.01, s=-0.001)  # chatters onto the stop every period
    two = vi.preset("paper-2dof", q=-0.05, f=0.05)
    for model in (one, two):  # the shared arrays of both sizes exist
        vi.simulate(model, 1.0)
    before = _shared()
    vi.simulate(one, 60.0, loop="supervised", kicks=(vi.Kick(t=20.0, dv=0.05),))
    rested = vi.simulate(below, 10 * below.system().period, x0=-0.001)
    assert {"chatter", "release"} <= {e.kind for e in rested.events}
    rubbed = vi.simulate(two, 40.0, engine="compiled")
    assert {"stick", "slip"} <= {e.kind for e in rubbed.events}
    for model in (one, below, two):
        kept = compiled._system_tables(simulation.system_of(model))
        fresh_system = model.system()  # a new object: its tables are built anew
        built = compiled._system_tables(fresh_system)
        compiled._control(fresh_system, built, kept.ctrl[0], kept.ctrl[1])
        assert _snapshot(kept) == _snapshot(built)
    assert _shared() == before


def _general(amplitude: float):
    from vibroimpact.models.general import GeneralModel

    return GeneralModel.from_dict(
        {
            "model": {
                "type": "general",
                "states": ["x", "v"],
                "parameters": {"k": 1.0, "c": 0.1, "g": -0.2, "A": amplitude},
                "delays": {"tau": "0.7"},
                "rhs": {"x": "v", "v": "-k*x - c*v + g*x(t - tau)"},
            },
            "initial": {"state": {"x": 0.0, "v": 0.0}, "history": {"x": "A*cos(t)", "v": "0"}},
        }
    )


def test_a_general_models_history_is_its_own_and_each_run_gets_a_copy():
    """The tabulated [initial] history kept per model and start time: a model with another
    history amplitude, and the same model started later, each get the tabulation made anew
    (``general._tabulated_history``, bitwise), and runs that differ; a run's history arrays
    are its own (writing into one leaves the next run unchanged)."""
    from vibroimpact.engine import general

    a, b = _general(0.1), _general(0.2)
    span = 0.7
    runs = {}
    for model, t0 in ((a, 0.0), (b, 0.0), (a, 1.0)):
        run = vi.simulate(model, t0 + 5.0, t_start=t0)
        fresh = general._tabulated_history(model, t0, span)
        for name in ("t0", "h", "y0", "F", "y_hist"):
            assert getattr(run.history, name).tobytes() == getattr(fresh, name).tobytes()
        runs[(model.parameters()["A"], t0)] = run
    assert not _same_general(runs[(0.1, 0.0)], runs[(0.2, 0.0)])
    first = runs[(0.1, 0.0)]
    first.history.y0[...] = 99.0  # written into by the caller
    again = vi.simulate(a, 5.0)
    assert _same_general(again, first)
    assert again.history.y0.tobytes() == general._tabulated_history(a, 0.0, span).y0.tobytes()


def _same_general(a, b) -> bool:
    return all(
        x.shape == y.shape and x.tobytes() == y.tobytes()
        for x, y in ((a.t0, b.t0), (a.h, b.h), (a.y0, b.y0), (a.F, b.F))
    )


def test_general_models_share_code_by_structure_and_never_anothers_equations():
    """The general models' code is kept per structure (``general._user_code``).

    A sweep's models differ in parameter values only and share one generated module; a model
    whose equations differ must get its own. Checked to the bit against runs whose code was
    generated from nothing (the cache emptied first): the replaced model (another value of F)
    and a model with one more term in its right-hand side (another structure, same parameter
    names and values). A key blind to the equations serves the second the first's code and
    fails; a key holding the values never shares (checked by identity of the code object).
    """
    other = copying.deepcopy(MODE_SWITCH)
    other["model"]["rhs"]["v"] += " - 0.3*c*x**3"
    base, swept = general_model(MODE_SWITCH), general_model(MODE_SWITCH, F=0.7)
    changed = general_model(other)

    def runs():
        return [vi.simulate(m, 20.0, engine="compiled") for m in (base, swept, changed)]

    general._CODE_BY_STRUCTURE.clear()
    general._user_code_of.cache_clear()
    general._LAST = (None, None)
    cached = runs()
    assert general._user_code(base) is general._user_code(swept)
    assert general._user_code(changed) is not general._user_code(base)
    for m, run in zip((base, swept, changed), cached, strict=True):
        general._CODE_BY_STRUCTURE.clear()
        general._LAST = (None, None)
        fresh = vi.simulate(m, 20.0, engine="compiled")
        assert _same_general(run, fresh)
    assert not _same_general(cached[0], cached[2])


def _store_rows(traj) -> float:
    """Rows of the kernel's history store behind ``traj.F`` (its buffer's bytes per row)."""
    base = traj.F.base
    held = memoryview(base).nbytes if base is not None else traj.F.nbytes
    return held / (traj.F.nbytes / traj.F.shape[0])


@pytest.mark.parametrize("factor", [None, 1.0, 0.1, 10.0])
def test_a_run_whose_store_is_sized_from_the_last_run_is_the_same_run(factor):
    """The store sized from the system's last run: the same run, and no store twice too large.

    ``_expected_steps`` sizes the kernel's history store from the steps per unit of time of the
    system's last run with the same control values; the kernel returns the store without a
    copy when it is at least three quarters full, else a trimmed copy. ``factor`` scales the
    kept rate (None: no rate kept): a right one (1), one far too small (0.1: the store doubles
    many times during the run) and one far too large (10: the store is copied out trimmed).
    Each must give the Python engine's run on a fresh system to the bit, and the arrays handed
    out must hold at most 4/3 of the rows they show (a store returned whole when a tenth full
    would hold ten times the record's memory for the Trajectory's life).
    """
    model = vi.preset("paper-2dof", q=-0.05)
    opts = SolverOptions(rtol=1e-8, atol=1e-11)
    vi.simulate(model, 20.0, options=opts)  # a rate kept for these control values
    tables = compiled._system_tables(simulation.system_of(model))
    assert tables.rates.get(tables.rate_key, 0.0) > 0.0
    if factor is None:
        tables.rates.clear()
    else:
        tables.rates[tables.rate_key] *= factor
    run = vi.simulate(model, 200.0, options=opts)
    assert _same(run, _fresh(model, 200.0, opts))
    assert run.n_steps > 256  # past the store's smallest size: the estimate decided its size
    assert _store_rows(run) <= 4.0 / 3.0 * run.n_steps + 1.0
