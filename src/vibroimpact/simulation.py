"""`simulate`: the one entry point of the engine."""

from __future__ import annotations

import dataclasses
import marshal
import operator
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .engine.codes import NeedsPythonEngine
from .engine.integrator import integrate
from .engine.longrun import KeepEvents, resolve_keep
from .engine.options import Kick, SolverOptions, Supervisor, check_run_arguments
from .errors import ParameterError, check_real, check_state_vector
from .trajectory import DecimatedTrajectory, Trajectory

if TYPE_CHECKING:
    from .analysis.orbits import PeriodicOrbit
    from .models import LinearSystem, Model
    from .models.general import GeneralModel

__all__ = ["simulate", "system_of"]


#: the latest time a run may reach, in periods of the excitation: at |t| = 1e8 periods the
#: shortest step (1e-14 |t|) is 1e-6 period and t itself is resolved to 2e-8 period
MAX_PERIODS = 1e8


def simulate(
    model: Model | LinearSystem | GeneralModel,
    t_end: float,
    *,
    x0: Sequence[float] | float | None = None,
    v0: Sequence[float] | float | None = None,
    y0: Sequence[float] | dict[str, float] | None = None,
    history: Sequence[float] | PeriodicOrbit | Trajectory | None = None,
    t_start: float = 0.0,
    rtol: float | None = None,
    atol: float | None = None,
    options: SolverOptions | None = None,
    loop: str | Supervisor = "on",
    kicks: Sequence[Kick] = (),
    engine: str = "auto",
    keep: str | KeepEvents = "all",
) -> Trajectory | DecimatedTrajectory:
    """Integrate a vibro-impact model with delayed feedback from ``t_start`` to ``t_end``.

    Parameters
    ----------
    model : Model, LinearSystem or GeneralModel
        A :class:`~vibroimpact.models.Model` (OneDOF, TwoDOF, ...), a bare
        :class:`LinearSystem`, or a user's own
        :class:`~vibroimpact.models.general.GeneralModel` (run by
        :func:`vibroimpact.engine.general.simulate_general`: it takes ``y0``, ``history``,
        ``t_start``, ``options``, ``rtol``, ``atol`` and ``engine``; ``x0``, ``v0``, ``loop``
        and ``kicks`` are for the built-in models).
    t_end : float
        End of the run, > t_start. Both times lie within +-1e8 excitation periods
        (``MAX_PERIODS``): further out t is too coarse for the steps.
    x0, v0 : array_like, shape (n_dof,), optional
        Start state at ``t_start`` (default: at rest at x = 0).
    y0 : array_like, shape (n_states,), or mapping of state name to value, optional
        A general model's start state (default: its ``[initial] state``).
    history : array_like, shape (2 n_dof,), or PeriodicOrbit, optional
        The constant state (x, x') for t < t_start (default: the start state), or a periodic
        orbit: the run then starts on the orbit's past, and x0, v0 default to the orbit's state
        at t_start (give them to start near it). For a general model: None (its ``[initial]
        history``), a Trajectory of an earlier run of the same model, or one of its periodic
        orbits (``GeneralOrbit``, ``DDEOrbit``: the run starts on it, its past the orbit's).
    rtol, atol : float, optional
        Shortcuts for ``options.rtol``/``options.atol`` (defaults 1e-10, 1e-12).
    options : SolverOptions, optional
    loop : {'on', 'off', 'supervised'} or Supervisor
        'on': the delay loop acts throughout; 'off': never; 'supervised' or a
        :class:`Supervisor`: it switches on at a disturbance and off once the motion is periodic
        again (default thresholds: on at 10 mu, off below mu held for one delay, with the
        model's ``mu``).
    kicks : sequence of Kick
        Disturbances injected during the run.
    engine : {'auto', 'compiled', 'python'}
        'python': the pure-Python engine (the reference twin); 'compiled': its numba twin, same
        algorithm and bitwise the same result where it applies (no friction elements, no
        supervisor, at most 3 stops rested on at once), an error elsewhere; 'auto' (default):
        compiled where it applies, else Python. ``traj.info['engine']`` says which ran.
    keep : {'all', 'events'} or KeepEvents
        'all' (default): the full dense record, a :class:`Trajectory`. 'events' or a
        :class:`~vibroimpact.engine.longrun.KeepEvents`: a long run in bounded memory, run in
        segments that restart exactly from each other, keeping the impacts, events, a trace
        every ``sample_dt``, the settling time and the dense record of the last delay: a
        :class:`~vibroimpact.trajectory.DecimatedTrajectory` (the same impacts, to the bit).
        Not for friction elements, a supervised loop or a general model.

    Returns
    -------
    Trajectory or DecimatedTrajectory

    Examples
    --------
    >>> import vibroimpact as vi
    >>> traj = vi.simulate(vi.preset("paper-1dof"), t_end=10.0)
    >>> traj.status.ok, len(traj.impacts) > 0
    (True, True)
    """
    kept = resolve_keep(keep)
    if isinstance(model, _general_model_class()):
        if kept is not None:
            raise ParameterError("keep", keep, "a general model's run keeps 'all' only")
        return _simulate_general(
            model, t_end, x0, v0, y0, history, t_start, rtol, atol, options, loop, kicks, engine
        )
    if y0 is not None:
        raise ParameterError("y0", y0, "is for general models; give x0 and v0")
    if not callable(getattr(model, "system", None)):
        raise ParameterError(
            "model", model, "must be a model (OneDOF, TwoDOF, ...) or a LinearSystem"
        )
    system = system_of(model)
    n = system.n_dof
    t_max = MAX_PERIODS * system.period
    # check_real's result without its message built for a float in range (the common case)
    if not (type(t_start) is float and -t_max <= t_start <= t_max):
        t_start = check_real("t_start", t_start, ge=-t_max, le=t_max)
    if not (type(t_end) is float and t_start < t_end <= t_max):
        t_end = check_real("t_end", t_end, gt=t_start, le=t_max)
    opts = options if options is not None else _DEFAULT_OPTIONS
    if not isinstance(opts, SolverOptions):
        raise ParameterError("options", opts, "must be a SolverOptions")
    changes: dict[str, Any] = {}
    if rtol is not None:
        changes["rtol"] = rtol
    if atol is not None:
        changes["atol"] = atol
    if changes:
        opts = dataclasses.replace(opts, **changes)
    initial = None
    if history is not None and hasattr(history, "period") and hasattr(history, "y_plus"):
        from .engine.history import OrbitHistory

        y_orbit = history.state(t_start)[0]  # type: ignore[union-attr]
        x0 = y_orbit[:n] if x0 is None else x0
        v0 = y_orbit[n:] if v0 is None else v0
        initial = OrbitHistory(history, t_start, opts.breakpoint_depth, system.delay)
        history = y_orbit
    x = check_state_vector("x0", x0, n)
    v = check_state_vector("v0", v0, n)
    system.check_state(x, tol=1e-12 if initial is not None else 0.0)
    if history is None:
        y_hist = np.concatenate([x, v])
    else:
        y_hist = check_state_vector("history", history, 2 * n)
    loop_mode, supervisor, kicks = check_run_arguments(
        loop,
        engine,
        kicks,
        n_dof=n,
        t_start=t_start,
        t_end=t_end,
        mu=float(getattr(model, "mu", 1e-6)) if isinstance(loop, str) else 1e-6,
    )
    traj: Trajectory | DecimatedTrajectory
    # a bare LinearSystem is its own system(): the Trajectory then records no model
    recorded: Any = model if model is not system else None
    if kept is None and engine != "python":
        run = _compiled_runs()
        if engine == "compiled":
            try:
                return run[0](
                    system, t_end, x, v, y_hist, t_start, opts, loop_mode, kicks, supervisor,
                    initial, recorded,
                )  # fmt: skip
            except NeedsPythonEngine as exc:
                raise ParameterError(
                    "engine", engine, f"the compiled engine cannot run this case: {exc.reason}"
                ) from exc
        return run[1](
            system, t_end, x, v, y_hist, t_start, opts, loop_mode, kicks, supervisor, initial,
            recorded,
        )  # fmt: skip
    kw: dict[str, Any] = dict(
        x0=x,
        v0=v,
        y_hist=y_hist,
        t_start=t_start,
        options=opts,
        loop_mode=loop_mode,
        supervisor=supervisor,
        kicks=kicks,
    )
    if kept is not None:
        traj = _simulate_kept(model, system, t_end, initial, kept, engine, kw)
        traj = dataclasses.replace(traj, model=recorded)
    else:
        traj = integrate(system, t_end, initial=initial, **kw)
        traj = dataclasses.replace(traj, info=dict(traj.info, engine="python"), model=recorded)
    return traj


def _compiled_runs() -> tuple[Any, Any]:
    """The compiled engine's entry points for checked arguments.

    ``engine.compiled.run_checked`` and ``run_checked_auto``, imported on the first call.
    """
    global _RUNS
    if _RUNS is None:
        from .engine import compiled

        _RUNS = (compiled.run_checked, compiled.run_checked_auto)
    return _RUNS


_RUNS: tuple[Any, Any] | None = None


def _general_model_class() -> type:
    """:class:`~vibroimpact.models.general.GeneralModel`, imported on the first call (sympy)."""
    global _GENERAL
    if _GENERAL is None:
        from .models.general import GeneralModel

        _GENERAL = GeneralModel
    return _GENERAL


_GENERAL: type | None = None

#: the options of a run given none (frozen: one object serves every run, and the engines' tables
#: kept per options object are found again)
_DEFAULT_OPTIONS = SolverOptions()

#: the built-in models whose ``system()`` is a function of their fields alone
_PURE_MODELS: tuple[type, ...] = ()

#: model key (:func:`_exact_key`) -> its LinearSystem, the most recent :data:`_SYSTEMS_KEPT`
_SYSTEMS: dict[tuple, Any] = {}
_SYSTEMS_KEPT = 32

#: the getter of the fields of each dataclass type keyed by :func:`_exact_key`
_FIELDS: dict[type, Any] = {}
#: the types of field values :func:`_exact_key` takes (exactly these: no subclasses)
_ATOMS = frozenset((int, float, bool, str, type(None)))


def _exact_key(obj: Any) -> tuple | None:
    """A key equal for two models exactly when their fields are the same values, bit for bit.

    ``obj`` is a dataclass whose fields are ints, floats, bools, strings or None (exactly these
    types, not subclasses such as numpy's scalars); None (no key) for anything else. The values
    are serialised by :mod:`marshal` (version 2: no back-references), which writes each with
    its type (1, 1.0 and True differ) and a float as its 8 bytes (0.0 and -0.0 differ, where
    ``==`` would take them for one value).
    """
    cls = type(obj)
    get = _FIELDS.get(cls)
    if get is None:
        names = [f.name for f in dataclasses.fields(obj)]
        # the values as a tuple (attrgetter of one name returns the value itself)
        get = operator.attrgetter(*names) if len(names) > 1 else lambda o: (getattr(o, names[0]),)
        _FIELDS[cls] = get
    values = get(obj)
    if not _ATOMS.issuperset(map(type, values)):
        return None
    return cls, marshal.dumps(values, 2)


def system_of(model: Any) -> Any:
    """``model.system()``, built once per model value for the built-in models.

    Two models with the same fields (the same object, a copy, the same preset built twice)
    share one :class:`LinearSystem`, and with it the engines' tables kept in its memo; a model
    with one field changed gets its own. Other models (a user's, a bare LinearSystem) are asked
    every time.
    """
    global _PURE_MODELS
    if not _PURE_MODELS:
        from .models import OneDOF, TwoDOF

        _PURE_MODELS = (OneDOF, TwoDOF)
    if type(model) not in _PURE_MODELS:
        return model.system()
    last = _LAST_MODEL
    if last is not None and last[0]() is model:
        # the model of the last call again: its system if every field still holds the very
        # object it held then (an immutable int, float, bool, str or None: the same value, bit
        # for bit); a field set anew since (object.__setattr__ on the frozen model) is looked
        # up by its value below
        values = _FIELDS[type(model)](model)
        if all(map(operator.is_, values, last[1])):
            return last[2]
    key = _exact_key(model)
    if key is None:
        return model.system()
    system = _SYSTEMS.get(key)
    if system is None:
        system = model.system()
        if len(_SYSTEMS) >= _SYSTEMS_KEPT:
            _SYSTEMS.pop(next(iter(_SYSTEMS)), None)  # the oldest
        _SYSTEMS[key] = system
    _remember(model, system)
    return system


def _remember(model: Any, system: Any) -> None:
    """Keep ``model`` (weakly), the objects its fields hold and its system for the next call."""
    global _LAST_MODEL
    try:
        ref = weakref.ref(model)
    except TypeError:  # pragma: no cover - the built-in models are dataclasses with a __dict__
        return
    _LAST_MODEL = (ref, _FIELDS[type(model)](model), system)


#: the model of the last :func:`system_of` call (weakly), its fields' objects and its system
_LAST_MODEL: tuple[weakref.ref, tuple, Any] | None = None


def _simulate_kept(
    model: Any,
    system: Any,
    t_end: float,
    initial: Any,
    kept: KeepEvents,
    engine: str,
    kw: dict[str, Any],
) -> DecimatedTrajectory:
    """The ``keep='events'`` branch of :func:`simulate`: a segmented run of the chosen engine."""
    from .engine.longrun import check_segmentable, integrate_kept

    check_segmentable(system, kw["loop_mode"], kw["supervisor"])
    if engine == "python":
        run: Any = integrate
    elif engine == "compiled":
        from .engine.compiled import integrate_compiled

        def run(*args: Any, **kwargs: Any) -> Trajectory:
            try:
                return integrate_compiled(*args, **kwargs)
            except NeedsPythonEngine as exc:
                raise ParameterError(
                    "engine", engine, f"the compiled engine cannot run this case: {exc.reason}"
                ) from exc
    else:
        from .engine.compiled import integrate_auto as run
    mu = getattr(model, "mu", None) if model is not system else None
    traj = integrate_kept(run, system, t_end, initial=initial, keep=kept, mu=mu, **kw)
    if engine == "python":
        traj = dataclasses.replace(traj, info=dict(traj.info, engine="python"))
    tail = dataclasses.replace(traj.tail, model=model if model is not system else None)
    return dataclasses.replace(traj, tail=tail)


def _simulate_general(
    model: Any,
    t_end: float,
    x0: Any,
    v0: Any,
    y0: Any,
    history: Any,
    t_start: float,
    rtol: float | None,
    atol: float | None,
    options: SolverOptions | None,
    loop: Any,
    kicks: Sequence[Kick],
    engine: str,
) -> Trajectory:
    """The general-model branch of :func:`simulate` (the built-in-only arguments refused)."""
    from .engine.general import simulate_general

    for name, value in (("x0", x0), ("v0", v0), ("loop", None if loop == "on" else loop)):
        if value is not None:
            raise ParameterError(
                name, value, "is for the built-in models; a general model takes y0 (and no loop)"
            )
    if len(kicks):
        raise ParameterError("kicks", kicks, "are for the built-in models (use an event instead)")
    orbit = hasattr(history, "period") and hasattr(history, "y_plus")
    if history is not None and not isinstance(history, Trajectory) and not orbit:
        raise ParameterError(
            "history",
            type(history).__name__,
            "must be None, a Trajectory of an earlier run of this model or one of its periodic "
            "orbits (GeneralOrbit, DDEOrbit)",
        )
    return simulate_general(
        model,
        t_end,
        t_start=t_start,
        y0=y0,
        history=history,
        options=options,
        rtol=rtol,
        atol=atol,
        engine=engine,
    )
