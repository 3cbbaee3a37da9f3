"""The numba-compiled twin of the engine's hot path, behind the same API as :func:`integrate`.

The kernels (:mod:`vibroimpact.engine._kernels`) run the Python engine's algorithm
(:mod:`vibroimpact.engine.integrator`, the reference twin and test oracle) with the same
operations in the same order (:mod:`.arith`), so a run is identical to the bit: same steps,
counters, impacts and events (``tests/unit/test_compiled_engine.py``,
``tests/property/test_compiled_fuzz.py``). One shortcut skips work without changing a bit: the
impact search skips the eigenvalues on steps where bounds on the gap polynomial's Bernstein
coefficients already show it positive or monotone (``_kernels._search_route``). The first
call compiles the kernels (about 35 s on a 2-core machine); numba caches them in the user's
cache directory (:func:`numba_cache_directory`), and later processes load them in about 0.4 s.
:func:`kernels_cached` tells whether the next run compiles.

What is compiled: :class:`LinearSystem` with any number of DOFs and stops, up to
``MAX_FRICTION`` (4) friction elements, ``loop_mode`` 'on', 'off' or 'supervised' with or
without a :class:`~.options.Supervisor`, kicks, a constant or tabulated
(:class:`~.history.OrbitHistory`) initial history, the contact modes (masses resting on stops
after a chatter sequence, a plastic impact or a touchdown, released where the contact force
changes sign or by a kick) and the stick modes of the friction elements (sticking where the
relative velocity reaches zero and the friction can hold, slipping where the force exceeds f
or an impact or kick moves the pair), with the Python engine's matrices
(:func:`.dynamics.contact_tables`, ``Dynamics.constraints``). Everything else
falls back to the Python engine:

* statically (before the run): more than ``MAX_FRICTION`` friction elements (or more than
  62 stops and elements, or more than 4096 contact and stick modes), numba not installed;
* during the run: masses resting on more than ``codes.MAX_CONTACTS`` (3) stops at once (fewer
  with over 29 stops), on two stops of one DOF, or on a stop past the 62nd; and the
  rare numerical failures on which the Python engine raises (``codes.REASONS``).

:func:`integrate_compiled` raises :class:`~.codes.NeedsPythonEngine` in those cases;
:func:`integrate_auto` catches it and runs the Python engine from the start instead, recording
``info['engine']`` ('compiled' or 'python') and ``info['fallback']`` (the reason).
"""

from __future__ import annotations

import dataclasses
import functools
import marshal
import math
import operator
import os
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..models import LinearSystem
from ..signals import handlers_deferred, signals_deferred
from ..trajectory import Event, ImpactTable, Status, Trajectory, new_frozen
from . import codes
from . import tableau as tb
from .codes import REASONS, RECORDED_EVENTS, STEP_EVENTS, NeedsPythonEngine
from .dynamics import MAX_MODES, Dynamics, Mode, contact_tables, pack_model
from .history import POWER_MATRIX
from .integrator import (
    BRACKET_TRIES,
    MAX_REJECTED_IN_A_ROW,
    breakpoint_tables,
    integrate,
    largest_step,
    limit_status,
    start_windows,
)
from .options import Kick, SolverOptions, Supervisor, check_run_arguments

__all__ = [
    "integrate_compiled",
    "integrate_auto",
    "compiled_unsupported_reason",
    "NeedsPythonEngine",
    "cache_directory",
    "numba_cache_directory",
    "kernels_cached",
]


def cache_directory() -> Path:
    """Return where vibroimpact keeps what it compiles (``VIBROIMPACT_CACHE_DIR`` wins when set).

    The default is the user's cache directory (``platformdirs.user_cache_dir``), so that a
    read-only installation still compiles once: the generated code of general models
    (:mod:`.usercode`) and numba's cache of the kernels (:func:`numba_cache_directory`).
    """
    env = os.environ.get("VIBROIMPACT_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("vibroimpact", appauthor=False))


def numba_cache_directory() -> Path:
    """Return where numba caches the compiled kernels.

    ``NUMBA_CACHE_DIR`` when set (numba's own setting wins), else ``cache_directory() /
    "numba"``; numba adds a subdirectory per source directory. Where neither is writable,
    numba's own choice applies (next to the sources, else its user-wide cache).
    """
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return Path(env)
    return cache_directory() / "numba"


def kernels_cached(general: bool = False) -> bool:
    """Whether the compiled engine's kernels are in numba's on-disk cache.

    False means the next compiled run compiles them first (tens of seconds, once per machine and
    installation: a caller may print a notice). Imports numba (about 0.4 s), compiles nothing.
    ``general``: ask about the general models' kernels (:mod:`._general_kernels`) instead.
    """
    try:
        k = _kernels()
        if not general:
            return bool(k.kernels_cached())
        from . import _general_kernels as g
    except (NeedsPythonEngine, ImportError):
        return False
    return bool(k.kernels_cached(g.run))


#: the kernels' module once imported, the ``run`` that precompile.install last saw and the
#: last ``run`` a call returned from (:func:`run_checked`)
_LOADED: dict[str, Any] = {}


def _kernels():
    k = _LOADED.get("module")
    if k is None:
        try:
            from . import _kernels as k
        except ImportError as exc:  # numba missing or broken
            raise NeedsPythonEngine(f"numba is not available ({exc})") from exc
        _LOADED["module"] = k
    if k.run is not _LOADED.get("run"):  # a new dispatcher (or the first call)
        __import__("vibroimpact.engine.precompile", fromlist=["install"]).install(k)
        _LOADED["run"] = k.run
    return k


#: the most friction elements the compiled engine takes (each doubles the modes tabulated)
MAX_FRICTION = 4


def compiled_unsupported_reason(
    system: Any, loop_mode: str, supervisor: Supervisor | None = None
) -> str | None:
    """Why the compiled engine cannot run this case, or None if it can (before the run)."""
    nf = len(system.friction)
    if nf > MAX_FRICTION:
        return f"more than {MAX_FRICTION} friction elements ({nf})"
    if nf and len(system.stops) + nf > 62:
        return "more than 62 stops and friction elements (a mode is a bit mask)"
    if loop_mode not in ("on", "off", "supervised"):
        return f"loop_mode {loop_mode!r}"
    return None


def integrate_compiled(
    system: Any,
    t_end: float,
    *,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float = 0.0,
    options: SolverOptions,
    loop_mode: str = "on",
    kicks: tuple[Kick, ...] = (),
    supervisor: Supervisor | None = None,
    initial: Any = None,
    model: Any = None,
    _shortcut: bool = True,
) -> Trajectory:
    """:func:`~vibroimpact.engine.integrator.integrate` run by the compiled kernels.

    Same arguments and the same :class:`Trajectory` (with ``info['engine'] = 'compiled'``);
    ``model``: what the Trajectory records as its model (``traj.model``; None by default).
    Raises :class:`NeedsPythonEngine` for what only the Python engine handles (module
    docstring). ``_shortcut=False`` makes the impact search call np.roots on every step, as the
    Python engine does, instead of only where the outcome is not known without it (the paper
    runs need it on no step; ``tests/unit/test_impact_search.py`` checks that both give the
    same run and the same crossings).

    The first call compiles the kernels (cached on disk by numba: later processes load them).
    """
    check_run_arguments(loop_mode, kicks=kicks, n_dof=system.n_dof)
    return run_checked(
        system,
        t_end,
        x0,
        v0,
        y_hist,
        float(t_start),
        options,
        loop_mode,
        tuple(kicks),
        supervisor,
        initial,
        model,
        bool(_shortcut),
    )


def run_checked(
    system: Any,
    t_end: float,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float,
    options: SolverOptions,
    loop_mode: str,
    kicks: tuple[Kick, ...],
    supervisor: Supervisor | None,
    initial: Any,
    model: Any,
    shortcut: bool = True,
) -> Trajectory:
    """:func:`integrate_compiled` on arguments already checked.

    ``kicks`` a tuple of Kick, ``loop_mode`` valid, ``t_start`` a float: what ``simulate``
    calls after its own checks.
    """
    why = compiled_unsupported_reason(system, loop_mode, supervisor)
    if why is not None:
        raise NeedsPythonEngine(why)
    k = _kernels()
    tables = _system_tables(system)
    args = _arguments(
        system, tables, t_end, x0, v0, y_hist, t_start, options, loop_mode, kicks, initial,
        supervisor, shortcut,
    )  # fmt: skip
    run = k.run
    # see vibroimpact.signals: no Python handler inside numba's compiler or its boxing of the
    # result; until a call of this dispatcher has returned (it may compile, in worker
    # processes the first time: precompile) SIGTERM's default action is held back too
    deferred = handlers_deferred if _LOADED.get("returned") is run else signals_deferred
    try:
        with deferred():
            out = run(*args)
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        raise NeedsPythonEngine(f"the kernel failed ({exc})") from exc
    _LOADED["returned"] = run
    _note_steps(tables, t_start, out)
    return _trajectory(
        out, system, t_start, args[3], options, loop_mode, initial, args[-2], model, tables
    )


def _kernel_arguments(
    system: Any,
    t_end: float,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float,
    opt: SolverOptions,
    loop_mode: str,
    kicks: tuple[Kick, ...],
    initial: Any,
    supervisor: Supervisor | None = None,
) -> tuple:
    """The arguments of ``_kernels.run`` (all but ``shortcut``, which follows the 15th).

    What depends on the system only is built once per system (:func:`_system_tables`), the
    control tuple once per options object (:func:`_control`); the kernels only read these
    arrays (``tests/unit/test_call_cache.py`` checks that they are unchanged after runs). The
    last, ``cap_steps``, is :func:`_expected_steps`.
    """
    args = _arguments(
        system, _system_tables(system), t_end, x0, v0, y_hist, t_start, opt, loop_mode,
        tuple(kicks), initial, supervisor, True,
    )  # fmt: skip
    return args[:15] + args[16:]


def _arguments(
    system: Any,
    tables: _Tables,
    t_end: float,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float,
    opt: SolverOptions,
    loop_mode: str,
    kicks: tuple[Kick, ...],
    initial: Any,
    supervisor: Supervisor | None,
    shortcut: bool,
) -> tuple:
    """The arguments of ``_kernels.run``, ``shortcut`` the 16th (:func:`_kernel_arguments`)."""
    delayed = tables.has_loop and loop_mode != "off"
    if kicks:
        ks = sorted(kicks, key=lambda kk: kk.t)
        kick_arrays: tuple = (
            np.array([kk.t for kk in ks], dtype=float),
            np.array([kk.dof for kk in ks], dtype=np.int64),
            np.array([kk.dx for kk in ks], dtype=float),
            np.array([kk.dv for kk in ks], dtype=float),
        )
    else:
        kick_arrays = _NO_KICKS
    ctrl = _control(system, tables, opt, delayed)
    th = _TH.get(opt.event_samples)
    if th is None:
        th = _TH[opt.event_samples] = np.linspace(0.0, 1.0, opt.event_samples + 1)
    y_start = np.concatenate((x0, v0)).astype(float, copy=False)
    hist0 = np.array(y_hist, dtype=float)
    if initial is None:
        pre = _no_history(2 * system.n_dof)
        pre_breaks = _START_EXACT  # the constant history: no jump, no pending windows
    else:
        if not all(hasattr(initial, a) for a in ("t0", "h", "y0", "F")):
            raise NeedsPythonEngine("an initial history that is not tabulated")
        # fresh writable C arrays: a read-only one (the tabulated orbit's) is another numba
        # type, and would compile the kernels a second time
        pre = tuple(
            np.array(a, dtype=float, order="C")
            for a in (initial.t0, initial.h, initial.y0, initial.F)
        )
        # the start's jump and the windows pending from the initial history, as in
        # _Integrator.start
        dy0, windows = start_windows(
            initial, t_start, float(system.delay), opt.breakpoint_depth, delayed
        )
        if windows or dy0 != np.inf:
            pre_breaks = np.array([dy0] + [x for w in windows for x in w], dtype=float)
        else:
            pre_breaks = _START_EXACT
    sup = supervisor
    loop0 = loop_mode == "on" or (sup is not None and sup.start_on)
    if sup is None:
        sup_arr = _NO_SUPERVISOR[loop0]
    else:
        sup_arr = np.array(
            [1.0, float(loop0), sup.on_threshold, sup.off_threshold, sup.hold], dtype=float
        )
    return (
        t_start,
        float(t_end),
        y_start,
        hist0,
        tables.mdl[delayed],
        *tables.stops,
        *kick_arrays,
        _TAB,
        ctrl,
        shortcut,
        *tables.modes,
        th,
        *pre,
        pre_breaks,
        sup_arr,
        _expected_steps(tables, t_end - t_start, ctrl[4]),
    )


def _expected_steps(tables: _Tables, span: float, max_steps: int) -> int:
    """How many steps the run that is being set up is likely to take (0: no estimate).

    The kernel allocates its history store for them (``_kernels._start_history``) and returns
    the store without a copy when it is at least three quarters full. A store that is outgrown
    doubles, copying all it holds each time: the 2-DOF paper run at rtol 1e-8 (537 steps) was
    stored into 256, then 512, then 1024 rows and copied out again, some 0.35 MB moved in a run
    of ~0.7 ms. The estimate is the steps per unit of time of the last run of the same system
    with the same control values but ``first_step`` and ``max_steps`` (a case run again, a
    long run's next segment, shooting's next iterate), times ``span``, plus 5 % and 16 steps,
    at most ``max_steps`` and :data:`_EXPECTED_STEPS_MAX`; a run that takes more grows its
    store as before. Another system (a sweep's next point) has no estimate: one from another
    system's run could be far off (a chattering point takes ten times the steps of its
    neighbour), and a store sized from it would hold memory the run does not use.
    """
    rate = tables.rates.get(tables.rate_key)
    if rate is None or not span > 0.0:
        return 0
    return int(min(rate * span * 1.05 + 16.0, max_steps, _EXPECTED_STEPS_MAX))


#: the largest store allocated from an estimate (beyond it, doubling costs a small share)
_EXPECTED_STEPS_MAX = 1 << 20


def _note_steps(tables: _Tables, t_start: float, out: tuple) -> None:
    """Keep a successful run's steps per unit of time for :func:`_expected_steps`.

    Only in the tables kept with their system (a LinearSystem's: ``tables.kept``).
    """
    span = float(out[2]) - t_start
    if not tables.kept or out[0] != codes.ST_SUCCESS or not span > 0.0:
        return
    rates = tables.rates
    if tables.rate_key not in rates and len(rates) >= _CTRLS_KEPT:
        rates.pop(next(iter(rates)))  # the oldest
    rates[tables.rate_key] = int(out[4]) / span


# Arrays the kernels only read, shared by every call and never handed to a caller; each keeps
# the writability it had when built per call (another numba type would compile the kernels a
# second time: tests/unit/test_kernel_cache.py).
_EMPTY = np.empty(0)
#: ``pre_breaks`` of a start without pending windows (the start's breakpoints exact)
_START_EXACT = np.array([np.inf])
_NO_KICKS = (_EMPTY, np.empty(0, dtype=np.int64), _EMPTY, _EMPTY)
#: the supervisor argument without a supervisor, by whether the loop is on at the start
_NO_SUPERVISOR = {
    on: np.array([0.0, float(on), 0.0, 0.0, 0.0], dtype=float) for on in (False, True)
}
#: the event sample points np.linspace(0, 1, event_samples + 1), by event_samples
_TH: dict[int, np.ndarray] = {}
_TAB = (
    tb.A,
    tb.B,
    tb.C,
    tb.E3,
    tb.E5,
    tb.D,
    np.asarray(tb.STAGE_SIDE, dtype=np.int64),  # read-only, as the kernels were compiled for
    POWER_MATRIX,
)
_NO_HISTORY: dict[int, tuple] = {}


def _no_history(dim: int) -> tuple:
    """The ``pre_*`` arguments of a run from the constant history: empty arrays."""
    pre = _NO_HISTORY.get(dim)
    if pre is None:
        pre = _NO_HISTORY[dim] = (
            _EMPTY,
            _EMPTY,
            np.empty((0, dim)),
            np.empty((0, tb.DENSE_POWER, dim)),
        )
    return pre


@dataclasses.dataclass
class _Tables:
    """The kernel arguments that depend on the system only (see :func:`_system_tables`).

    ``mdl[delayed]``: the model tuple (MD, omega, T, delayed); ``stops``: the stops' dof,
    position, side and R; ``modes``: :func:`_mode_tables` (masks, CT, CI); ``ctrl``: the
    options object, ``delayed``, the control tuple of the last run, its options' values and
    their types (:func:`_control`); ``ctrls``: the recent
    control tuples by their options' values (:func:`_control`); ``rates``: the steps per unit
    of time of the recent runs, by their control values, the last one's ``rate_key``
    (:func:`_expected_steps`); ``kept``: whether they are kept with their system (in
    :data:`_TABLES`: only these keep rates).
    """

    dyn: Dynamics
    has_loop: bool
    mdl: tuple[tuple, tuple]
    stops: tuple[np.ndarray, ...]
    modes: tuple[np.ndarray, np.ndarray, np.ndarray]
    ctrl: tuple | None = None
    ctrls: dict[bytes, tuple[tuple, bytes]] = dataclasses.field(default_factory=dict)
    rate_key: bytes = b""
    rates: dict[bytes, float] = dataclasses.field(default_factory=dict)
    kept: bool = False


#: id(system) -> (a weak reference to the system, its _Tables), for every LinearSystem alive
#: that has run (the entry goes with the system)
_TABLES: dict[int, tuple[weakref.ref, _Tables]] = {}


def _forget(key: int, ref: weakref.ref) -> None:
    """Drop the tables of a system that is gone (the weak reference's callback)."""
    entry = _TABLES.get(key)
    if entry is not None and entry[0] is ref:
        del _TABLES[key]


def _system_tables(system: Any) -> _Tables:
    """The kernel's tables of ``system``, built on its first run and kept while it lives.

    A :class:`LinearSystem` is immutable (frozen, its arrays read-only), so its tables stay
    valid; another object (a copy with one parameter changed) has its own. Any other kind of
    system gets them anew on every run.
    """
    key = id(system)
    entry = _TABLES.get(key)
    if entry is not None and entry[0]() is system:
        return entry[1]
    dyn = Dynamics(system)
    MD = _packed_model(dyn)
    omega, T = float(system.omega), float(system.delay)
    stops = system.stops
    tables = _Tables(
        dyn=dyn,
        has_loop=bool(system.has_loop),
        mdl=((MD, omega, T, False), (MD, omega, T, True)),
        stops=(
            np.array([st.dof for st in stops], dtype=np.int64),
            np.array([st.position for st in stops], dtype=float),
            np.array([st.side for st in stops], dtype=float),
            np.array([st.R for st in stops], dtype=float),
        ),
        modes=_mode_tables(system, dyn),
    )
    if type(system) is LinearSystem:
        _TABLES[key] = (weakref.ref(system, functools.partial(_forget, key)), tables)
        tables.kept = True
    return tables


def _control(system: Any, tables: _Tables, opt: SolverOptions, delayed: bool) -> tuple:
    """The kernel's ``ctrl`` tuple, kept with the system's tables.

    The last one is kept on the options object itself (frozen: its values cannot change) and
    ``delayed``; the most recent :data:`_CTRLS_KEPT` by the values they are made of (a run
    given ``rtol=`` or a new SolverOptions builds a new options object each time, and
    ``breakpoint_tables`` took ~30 us of a call's ~70 us outside the kernel), compared bit for
    bit (:func:`_ctrl_key`). ``tables.ctrl`` holds the last options object, ``delayed``, its
    tuple, and its values and their types (None for the values where equality would not tell
    them apart bit for bit).
    """
    last = tables.ctrl
    values = None
    if last is not None and last[1] is delayed:
        if last[0] is opt:
            return last[2]
        # another options object with the last one's values (a run given a new SolverOptions
        # each time): equal as a tuple, with the same types, and no zero among the last ones'
        # floats (0.0 == -0.0 is the one case of equal floats of other bits; NaN is unequal)
        values = _OPTION_VALUES(opt)
        if last[3] is not None and values == last[3] and tuple(map(type, values)) == last[4]:
            tables.ctrl = (opt, delayed, last[2], last[3], last[4])
            return last[2]
    key = _ctrl_key(opt, delayed)
    entry = tables.ctrls.get(key)
    if entry is None:
        ctrl = _build_control(system, tables, opt, delayed)
        # the step rate's key: the control values but first_step and max_steps (a long run's
        # segments set both anew; they do not change the steps' sizes) and the tables built
        # from the others
        entry = (ctrl, marshal.dumps(ctrl[:3] + ctrl[5:15], 2))
        if len(tables.ctrls) >= _CTRLS_KEPT:
            tables.ctrls.pop(next(iter(tables.ctrls)))  # the oldest
        tables.ctrls[key] = entry
    ctrl, tables.rate_key = entry
    if values is None:
        values = _OPTION_VALUES(opt)
    types = tuple(map(type, values))
    exact = _PLAIN_TYPES.issuperset(types) and not any(
        type(v) is float and v == 0.0 for v in values
    )
    tables.ctrl = (opt, delayed, ctrl, values if exact else None, types)
    return ctrl


#: control tuples kept per system's tables, by their options' values (:func:`_control`)
_CTRLS_KEPT = 16


def _ctrl_key(opt: SolverOptions, delayed: bool) -> bytes:
    """The options' values and ``delayed``, as bytes equal exactly when they are the same.

    Every field of the options, not only those :func:`_build_control` reads (one list fewer to
    keep in step: a field read later is in the key already; a field it does not read only
    splits the cache), each as a plain Python value (:func:`_plain_value`), serialised by
    :mod:`marshal`, which writes each with its type and a float as its 8 bytes (0.0 and -0.0
    differ, where ``==`` would take them for one value).
    """
    values = _OPTION_VALUES(opt) + (bool(delayed),)
    if _PLAIN_TYPES.issuperset(map(type, values)):
        return marshal.dumps(values, 2)
    return marshal.dumps(tuple(_plain_value(v) for v in values), 2)  # numpy scalars converted


#: the fields of SolverOptions, in order (:func:`_ctrl_key`)
_OPTION_FIELDS = tuple(f.name for f in dataclasses.fields(SolverOptions))
#: the values of those fields of an options object, as a tuple
_OPTION_VALUES = operator.attrgetter(*_OPTION_FIELDS)
#: the types :func:`_plain_value` returns as they are
_PLAIN_TYPES = frozenset((type(None), bool, int, float, str))


def _plain_value(v: Any) -> Any:
    """``v`` as a value marshal writes: None, bool, int, float or str (numpy scalars converted)."""
    if v is None or type(v) in (bool, int, float, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    return float(v)


def _build_control(system: Any, tables: _Tables, opt: SolverOptions, delayed: bool) -> tuple:
    """The control tuple of :func:`_control`, built from the options' values."""
    MD = tables.mdl[delayed][0]
    ctrl = (
        float(opt.rtol),
        float(opt.atol),
        float(opt.max_step) if opt.max_step is not None else math.inf,
        float(opt.first_step) if opt.first_step is not None else -1.0,
        int(opt.max_steps),
        int(opt.breakpoint_depth),
        float(opt.chatter_velocity),
        tb.SAFETY,
        tb.MIN_FACTOR,
        tb.MAX_FACTOR,
        tb.ERR_EXP,
        int(tb.ORDER),
        bool(opt.accumulation),
        int(MAX_REJECTED_IN_A_ROW),
        int(BRACKET_TRIES),
        breakpoint_tables(MD, largest_step(system, opt, delayed), opt),
    )
    return ctrl


def _packed_model(dyn: Dynamics) -> np.ndarray:
    """:func:`.dynamics.pack_model` with the friction elements' columns [M^-1 W^T | W^T | f].

    ``f`` in row 0 (the other rows repeat it); see the friction section of ``_kernels``.
    """
    MD = pack_model(dyn)
    nf = len(dyn.fric)
    if not nf:
        return MD
    fr = np.repeat(dyn.f[None, :], dyn.n, axis=0)
    return np.ascontiguousarray(np.hstack([MD, dyn.MW.T, dyn.W.T, fr]), dtype=float)


def _mode_tables(system: Any, dyn: Dynamics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`.dynamics.contact_tables`, with every set of stuck friction elements added.

    A friction element e is bit ``len(stops) + e`` of a mode's mask; its constraint row follows
    the contacts' (as in :meth:`.Dynamics.constraints`, whose matrices these are). ``CI`` gets
    two columns: the mode's stuck elements (a bit each) and its number of constraint rows.
    """
    masks, CT, CI = contact_tables(system, dyn)
    nf = len(system.friction)
    if not nf:
        return masks, CT, np.hstack([CI, np.zeros_like(CI[:, :1]), CI[:, :1]])
    if len(masks) << nf > MAX_MODES:
        raise NeedsPythonEngine(f"more than {MAX_MODES} contact and stick modes")
    ns, n = len(system.stops), system.n_dof
    cmc = CT.shape[1]
    cm = cmc + nf
    modes = []
    for slot in range(len(masks)):
        contact = [int(j) for j in CI[slot, 1 : 1 + CI[slot, 0]]]
        for bits in range(1 << nf):
            stuck = [e for e in range(nf) if bits >> e & 1]
            if not contact and not stuck:
                modes.append((0, contact, stuck, None))
                continue
            try:
                con = dyn.constraints(Mode(frozenset(contact), frozenset(stuck), ()))
            except np.linalg.LinAlgError:  # S singular: the Python engine raises there
                continue
            modes.append((int(masks[slot]) | (bits << ns), contact, stuck, con))
    modes.sort(key=lambda m: m[0])
    masks = np.array([m[0] for m in modes], dtype=np.int64)
    CT = np.zeros((len(modes), cm, 2 * n + cm))
    CI = np.zeros((len(modes), 3 + 2 * cm), dtype=np.int64)
    for slot, (_, contact, stuck, con) in enumerate(modes):
        if con is None:
            continue
        G, MGt, Sinv, fixed = con
        nc, nr = len(contact), len(contact) + len(stuck)
        CI[slot, 0] = nc
        CI[slot, 1 : 1 + nc] = contact
        CI[slot, 1 + cm : 1 + cm + nc] = fixed
        CI[slot, 1 + 2 * cm] = sum(1 << e for e in stuck)
        CI[slot, 2 + 2 * cm] = nr
        CT[slot, :nr, :n] = G
        CT[slot, :nr, n : 2 * n] = MGt.T
        CT[slot, :nr, 2 * n : 2 * n + nr] = -Sinv
    return masks, CT, CI


def _trajectory(
    out: tuple,
    system: Any,
    t_start: float,
    hist0: np.ndarray,
    opt: SolverOptions,
    loop_mode: str,
    initial: Any,
    sup: np.ndarray,
    model: Any = None,
    tables: _Tables | None = None,
) -> Trajectory:
    """The Trajectory of the kernel's result (or the error the Python engine would raise).

    ``sup``: the kernel's supervisor argument (its second entry: the loop is on at the start);
    ``tables``: the system's (:func:`_system_tables`, looked up when not given).
    """
    (status, reason, t, y, nh, t0, hs, Y0, FF, imp, ev, n_rejected, n_fev, n_stalled, last) = out
    if status == codes.ST_SUCCESS:
        t = float(t)
        st, message = Status.SUCCESS, "reached t_end"
    else:
        t = float(t)
        st, message = _ended(status, reason, t, y, nh, n_stalled, last, system, opt)
    if len(ev):
        events = tuple(
            Event(float(e[0]), RECORDED_EVENTS[int(e[1])], _detail(int(e[1]), int(e[2])))
            for e in ev
        )
        # _Integrator.loop_intervals: from the start if the loop is on then, and between the
        # supervisor's switches (each one an event)
        li_rows = [[t_start, math.nan]] if sup[1] != 0.0 else []
        for e in events:
            if e.kind is codes.EventKind.LOOP_ON:
                li_rows.append([e.t, math.nan])
            elif e.kind is codes.EventKind.LOOP_OFF:
                li_rows[-1][1] = e.t
        if li_rows and math.isnan(li_rows[-1][1]):
            li_rows[-1][1] = t
        li = np.array(li_rows, dtype=float).reshape(-1, 2)
    else:  # the same intervals without events: the whole run if the loop is on at the start
        events = ()
        li = np.array([[t_start, t]]) if sup[1] != 0.0 else np.empty((0, 2))
    for a in (t0, hs, Y0, FF, li):
        a.setflags(write=False)
    if tables is None:
        tables = _system_tables(system)
    return new_frozen(
        Trajectory,
        {
            "system": system,
            "model": model,
            "t_start": t_start,
            "t_end": t,
            "t0": t0,
            "h": hs,
            "y0": Y0,
            "F": FF,
            "y_hist": hist0,
            "impacts": _impact_table(imp, tables.stops[0]),
            "loop_intervals": li,
            "events": events,
            "status": st,
            "message": message,
            "options": opt,
            "loop_mode": loop_mode,
            "history": initial,
            "info": {"n_rejected": int(n_rejected), "n_fev": int(n_fev), "engine": "compiled"},
        },
    )


def _ended(
    status: int,
    reason: int,
    t: float,
    y: np.ndarray,
    nh: int,
    n_stalled: int,
    last: int,
    system: Any,
    opt: SolverOptions,
) -> tuple[Status, str]:
    """The status and message of a run that did not reach t_end, or the error to raise."""
    if status == codes.ST_KICK_VIOLATION:
        system.check_state(y[: system.n_dof], tol=1e-12)  # raises the Python engine's error
        raise SimulationError("a kick violated a stop")  # pragma: no cover - check_state raised
    if status == codes.ST_NEEDS_PYTHON:
        raise NeedsPythonEngine(REASONS.get(int(reason), f"reason {reason}"), t, int(nh))
    limited = limit_status(status, t, opt.max_steps)
    if limited is not None:
        return limited
    if status == codes.ST_STALLED:
        return (
            Status.STALLED,
            f"stalled at t = {t:.17g}: {int(n_stalled)} events without time advancing "
            f"(last: {STEP_EVENTS[int(last)]})",
        )
    return Status.SUCCESS, "reached t_end"


def _impact_table(imp: np.ndarray, stop_dof: np.ndarray) -> ImpactTable:
    """The kernel's impact rows (t, stop, v_minus, v_plus) as an ImpactTable.

    The same arrays as ``ImpactTable.from_rows`` of the rows (t, dof, stop, v_minus, v_plus)
    the Python engine records: the same values and dtypes (float, and int for dof and stop),
    read-only.
    """
    rows = imp.T.copy()  # one copy: each column a contiguous row, read-only through its views
    rows.setflags(write=False)
    t, stop_f, v_minus, v_plus = rows
    stop = stop_f.astype(int)
    dof = stop_dof.take(stop).astype(int, copy=False)
    stop.setflags(write=False)
    dof.setflags(write=False)
    return new_frozen(
        ImpactTable, {"t": t, "dof": dof, "stop": stop, "v_minus": v_minus, "v_plus": v_plus}
    )


def _detail(code: int, idx: int) -> str:
    """The detail of a recorded event, as the Python engine writes it."""
    if code == codes.EV_KICK:
        return f"dof {idx}"
    if code in (codes.EV_STICK, codes.EV_SLIP):
        return f"friction {idx}"
    if code == codes.EV_REVERSE:
        return f"friction {idx} reverses"
    if code in (codes.EV_LOOP_ON, codes.EV_LOOP_OFF):
        return ""
    return f"stop {idx}"


def integrate_auto(
    system: Any,
    t_end: float,
    *,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float = 0.0,
    options: SolverOptions,
    loop_mode: str = "on",
    supervisor: Supervisor | None = None,
    kicks: tuple[Kick, ...] = (),
    initial: Any = None,
    model: Any = None,
) -> Trajectory:
    """The compiled engine where it applies, else the Python engine.

    Same arguments as :func:`~vibroimpact.engine.integrator.integrate`, and ``model``: what the
    Trajectory records as its model (``traj.model``; None by default).

    A fallback reruns the whole case in Python; ``info['engine']`` says which engine produced
    the result and ``info['fallback']`` why the compiled one was not used.
    """
    kw = dict(
        x0=x0,
        v0=v0,
        y_hist=y_hist,
        t_start=t_start,
        options=options,
        loop_mode=loop_mode,
        kicks=kicks,
        initial=initial,
    )
    try:
        return integrate_compiled(system, t_end, supervisor=supervisor, model=model, **kw)
    except NeedsPythonEngine as exc:
        reason = exc.reason
    traj = integrate(system, t_end, supervisor=supervisor, **kw)
    info = dict(traj.info, engine="python", fallback=reason)
    return dataclasses.replace(traj, info=info, model=model)


def run_checked_auto(
    system: Any,
    t_end: float,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float,
    options: SolverOptions,
    loop_mode: str,
    kicks: tuple[Kick, ...],
    supervisor: Supervisor | None,
    initial: Any,
    model: Any,
) -> Trajectory:
    """:func:`integrate_auto` on arguments already checked (as :func:`run_checked`)."""
    try:
        return run_checked(
            system, t_end, x0, v0, y_hist, t_start, options, loop_mode, kicks, supervisor,
            initial, model,
        )  # fmt: skip
    except NeedsPythonEngine as exc:
        reason = exc.reason
    traj = integrate(
        system, t_end, x0=x0, v0=v0, y_hist=y_hist, t_start=t_start, options=options,
        loop_mode=loop_mode, kicks=kicks, initial=initial, supervisor=supervisor,
    )  # fmt: skip
    info = dict(traj.info, engine="python", fallback=reason)
    return dataclasses.replace(traj, info=info, model=model)
