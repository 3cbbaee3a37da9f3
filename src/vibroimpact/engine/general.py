"""The driver of the general-model engine: a user's model in, a :class:`Trajectory` out.

:func:`simulate_general` (what :func:`vibroimpact.simulate` calls for a
:class:`~vibroimpact.models.general.GeneralModel`) compiles the model's functions
(:func:`.usercode.compile_model`, cached on disk), packs its parameters per mode, its delays
and slots, its events and its declared rigid stops into arrays, runs the kernel
(:mod:`._general_kernels`, compiled once for all models) and builds the Trajectory.

Engines: 'compiled' runs the numba kernel with the model's cfuncs; 'python' runs the same
kernel source as plain Python with the model's plain-Python functions (the twins agree to the
bit by construction: docs/design-notes.md); 'auto' is 'compiled' unless numba cannot compile
(then 'python', with ``info['engine_reason']``).

Step caps: a general model has no excitation period, so the step is at most a quarter of the
shortest delay (the built-in engine's cap is a quarter of the excitation period, which is the
delay of the paper's loop), and ``options.max_step``; while a state rests on a declared stop,
an eighth of that (the built-in engine's period / 32). Without delays only ``max_step`` caps
the step: give it when a release or an event may hide inside a long step.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import importlib.util
import json
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ..errors import ParameterError, SimulationError, check_real
from ..events import Event
from ..models.general import GeneralModel
from ..signals import signals_deferred
from ..trajectory import ImpactTable, Status, Trajectory
from . import codes
from . import tableau as tb
from .history import POWER_MATRIX, dense_eval
from .integrator import BRACKET_TRIES, MAX_REJECTED_IN_A_ROW, limit_status
from .options import SolverOptions

__all__ = ["simulate_general", "GeneralHistory", "python_kernels", "compiled_kernels"]

ENGINES = ("auto", "compiled", "python")

#: steps of the tabulated history per shortest delay to start with (doubled until the
#: interpolation error is below HISTORY_TOL relative, at most HISTORY_MAX_STEPS)
HISTORY_STEPS = 64
HISTORY_TOL = 1e-13
HISTORY_MAX_STEPS = 1 << 14


def _user_code(model: GeneralModel) -> Any:
    """Return compile_model(model), remembered per model structure (printing costs ~2-10 ms).

    The generated code depends on the equations, not on the parameter values (they are
    arguments of the compiled functions), so the models of a sweep, which differ in their
    values only, share one entry: the key is the model's definition without the values.
    A model without a definition (built from compiled functions) is remembered by itself.
    """
    key = _structure_key(model)
    if key is None:
        return _user_code_of(model)
    code = _CODE_BY_STRUCTURE.get(key)
    if code is None:
        from .usercode import compile_model

        code = compile_model(model)
        if len(_CODE_BY_STRUCTURE) >= 64:
            _CODE_BY_STRUCTURE.pop(next(iter(_CODE_BY_STRUCTURE)))
        _CODE_BY_STRUCTURE[key] = code
    return code


#: the user code of the last 64 model structures (:func:`_structure_key`)
_CODE_BY_STRUCTURE: dict[str, Any] = {}


def _structure_key(model: GeneralModel) -> str | None:
    """The model's definition with its parameters' names but not their values (JSON)."""
    raw = getattr(model, "raw", None)
    if model.functions is not None or not raw or "model" not in raw:
        return None
    names = list(model.parameters())
    skeleton = {**raw, "model": {**raw["model"], "parameters": names}}
    try:
        return json.dumps(skeleton, sort_keys=True)
    except (TypeError, ValueError):  # not JSON-able: remembered per model
        return None


@functools.lru_cache(maxsize=64)
def _user_code_of(model: GeneralModel) -> Any:
    """compile_model(model) remembered per model (models without a definition)."""
    from .usercode import compile_model

    return compile_model(model)


@functools.cache
def compiled_kernels() -> Any:
    """The compiled twin: :mod:`._general_kernels` as imported (numba, cached on disk)."""
    from . import _general_kernels

    return _general_kernels


def _first_compile(k: Any) -> Any:
    """The context of a call of ``k.run``: :func:`.precompile.first_compile` before its first.

    The general kernel's first compile (from an empty cache) with Python's collector relaxed
    and no machine code for the helpers only compiled code calls (docs/engine.md, "The first
    compile"); a no-op once ``run`` has a compiled or loaded version in this process.
    """
    if k.run.overloads:
        return contextlib.nullcontext()
    from . import _kernels, precompile

    return precompile.first_compile(k, _kernels)


@functools.cache
def python_kernels() -> Any:
    """The Python twin: the same source loaded again with ``PYTHON_TWIN = True``."""
    path = Path(__file__).with_name("_general_kernels.py")
    spec = importlib.util.spec_from_file_location(f"{__package__}._general_kernels_py", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.PYTHON_TWIN = True  # type: ignore[attr-defined]
    spec.loader.exec_module(module)
    return module


@dataclasses.dataclass(frozen=True)
class GeneralHistory:
    """The state before a general run's start, as dense-output steps (both-sided at jumps).

    Attributes
    ----------
    t0, h : ndarray, shape (N,)
        The steps (sorted, ending at or after the run's start).
    y0 : ndarray, shape (N, n_states)
    F : ndarray, shape (N, 7, n_states)
        The interpolants, in :func:`~.history.dense_eval`'s form.
    y_hist : ndarray, shape (n_states,)
        The state before the first step.
    jumps : tuple of float
        Times of jumps in it (for the breakpoints t_j + m tau after the start).
    """

    t0: np.ndarray
    h: np.ndarray
    y0: np.ndarray
    F: np.ndarray
    y_hist: np.ndarray
    jumps: tuple[float, ...] = ()

    def evaluate(self, t: float, side: int) -> np.ndarray:
        """The state at ``t`` (``side`` +1: the right limit at a step boundary, -1 the left)."""
        eps = 4e-15 * max(1.0, abs(t))
        if side >= 0:
            k = int(np.searchsorted(self.t0, t + eps, side="right")) - 1
        else:
            k = int(np.searchsorted(self.t0, t - eps, side="left")) - 1
        if k < 0:
            return self.y_hist.copy()
        th = min((t - self.t0[k]) / self.h[k], 1.0)
        return dense_eval(th, self.y0[k], self.F[k])


_NODES = 0.5 * (1.0 - np.cos(np.pi * np.arange(tb.DENSE_POWER + 1) / tb.DENSE_POWER))


def _tabulate(fun, a: float, b: float, m: int, dim: int):
    """Tabulate fun (vectorised, (k,) -> (k, dim)) on [a, b] as m interpolants of degree 7.

    The m steps' solves are one batched call of each ``np.linalg.solve``: LAPACK's gesv on
    each step's right-hand sides, as one call per step would make it (the same bits).
    """
    bounds = a + (b - a) * np.arange(m + 1) / m
    bounds[-1] = b
    t0, h = bounds[:-1], np.diff(bounds)
    V = np.vander(_NODES[1:], tb.DENSE_POWER + 1, increasing=True)[:, 1:]
    P1 = POWER_MATRIX[1:, 1:]
    tt = t0[:, None] + h[:, None] * _NODES[None, :]  # (m, 8)
    Y = fun(tt.ravel()).reshape(m, _NODES.size, dim)
    y0 = Y[:, 0, :].copy()
    coef = np.linalg.solve(np.broadcast_to(V, (m, *V.shape)), Y[:, 1:] - Y[:, :1])
    F = np.linalg.solve(np.broadcast_to(P1, (m, *P1.shape)), coef)
    return t0, h, y0, F


#: (id(model), t_start, span) -> (the model, the tabulation of its [initial] history), the
#: latest _HISTORIES_KEPT; by the model's identity (hashing a model walks its expressions: tens
#: of microseconds) and the times' bits (-0.0 is not 0.0); the entry keeps its model alive
_HISTORIES: dict[tuple, tuple[GeneralModel, GeneralHistory]] = {}
_HISTORIES_KEPT = 64


def _expression_history(model: GeneralModel, t_start: float, span: float) -> GeneralHistory:
    """The model's [initial] history expressions tabulated on [t_start - span, t_start].

    Tabulated once per model and times (sympy's lambdify and the fit cost about a
    millisecond); every run gets its own copy of the arrays, as it would of a new tabulation.
    """
    key = (id(model), float(t_start).hex(), float(span).hex())
    entry = _HISTORIES.get(key)
    if entry is not None and entry[0] is model:
        hist = entry[1]
    else:
        hist = _tabulated_history(model, t_start, span)
        if len(_HISTORIES) >= _HISTORIES_KEPT:
            _HISTORIES.pop(next(iter(_HISTORIES)), None)  # the oldest
        _HISTORIES[key] = (model, hist)
    return GeneralHistory(hist.t0.copy(), hist.h.copy(), hist.y0.copy(), hist.F.copy(),
                          hist.y_hist.copy())  # fmt: skip


def _tabulated_history(model: GeneralModel, t_start: float, span: float) -> GeneralHistory:
    """:func:`_expression_history` computed: lambdify the expressions, fit to HISTORY_TOL."""
    t = sp.Symbol("t", real=True)
    subs = {sp.Symbol(k, real=True): v for k, v in model.parameters().items()}
    exprs = [sp.sympify(e.expr).xreplace(subs) for e in model.history or ()]
    fns = [sp.lambdify(t, e, modules="numpy") for e in exprs]

    def fun(tt: np.ndarray) -> np.ndarray:
        return np.stack([np.broadcast_to(np.asarray(f(tt), dtype=float), tt.shape) for f in fns], 1)

    a = t_start - span
    m = max(1, HISTORY_STEPS)
    while True:
        t0, h, y0, F = _tabulate(fun, a, t_start, m, model.n_states)
        mid = t0 + 0.37 * h
        exact = fun(mid)
        approx = dense_eval(np.full(mid.size, 0.37), y0, F)
        scale = 1.0 + np.max(np.abs(exact))
        if np.max(np.abs(exact - approx)) <= HISTORY_TOL * scale or m >= HISTORY_MAX_STEPS:
            break
        m *= 2
    if not np.all(np.isfinite(y0)) or not np.all(np.isfinite(F)):
        raise ParameterError("history", "initial.history", "must be finite before the start")
    return GeneralHistory(t0, h, y0, F, fun(np.array([a]))[0])


def _trajectory_history(prev: Trajectory, model: GeneralModel, t_start: float) -> GeneralHistory:
    """A previous run of the same model as the history: its steps (and its own history)."""

    def shape(m: GeneralModel) -> tuple:
        return m.states, m.mode_names, tuple(ev.name for ev in m.events)

    if not isinstance(prev.model, GeneralModel) or shape(prev.model) != shape(model):
        raise ParameterError(
            "history",
            type(prev.model).__name__,
            "must be a Trajectory of a run of this model (same states, modes and events)",
        )
    if not prev.t_start <= t_start <= prev.t_end * (1 + 1e-15) + 1e-300:
        raise ParameterError(
            "t_start", t_start, f"must lie in the history run's [{prev.t_start}, {prev.t_end}]"
        )
    parts = []
    before = prev.history
    if isinstance(before, GeneralHistory):
        keep = before.t0 < prev.t_start
        parts.append((before.t0[keep], before.h[keep], before.y0[keep], before.F[keep]))
        y_hist = before.y_hist
    else:
        y_hist = np.asarray(prev.y_hist, dtype=float)
    keep = prev.t0 < t_start
    parts.append((prev.t0[keep], prev.h[keep], prev.y0[keep], prev.F[keep]))
    t0, h, y0, F = (np.concatenate([p[i] for p in parts]) for i in range(4))
    jumps = [float(prev.t_start), *map(float, prev.impacts.t)]
    jumps += [float(e.t) for e in prev.events if e.kind == codes.EventKind.USER]
    if isinstance(before, GeneralHistory):
        jumps += list(before.jumps)
    return GeneralHistory(t0, h, y0, F, y_hist, tuple(sorted(set(jumps))))


def _orbit_history(
    orbit: Any, model: GeneralModel, t_start: float, span: float, depth_span: float
) -> tuple[GeneralHistory, np.ndarray, int]:
    """A periodic orbit (``GeneralOrbit``, ``DDEOrbit``) as the history before ``t_start``.

    Its states on [t_start - span, t_start] tabulated piece by piece between its events
    (each piece to :data:`HISTORY_TOL`, both limits kept at the events), its event times back
    to ``t_start - depth_span`` as the jumps whose breakpoints fall after the start, and the
    state and mode it has at ``t_start``.
    """
    om = orbit.model
    if not isinstance(om, GeneralModel) or (om.states, om.mode_names) != (
        model.states,
        model.mode_names,
    ):
        raise ParameterError(
            "history", type(orbit).__name__, "must be an orbit of this model (same states, modes)"
        )
    P = float(orbit.period)
    tj = np.asarray(orbit.t, dtype=float)
    a = t_start - span
    lo_m = int(np.floor((t_start - depth_span - P - tj.max(initial=0.0)) / P)) if tj.size else 0
    hi_m = int(np.ceil((t_start - tj.min(initial=0.0)) / P)) + 1 if tj.size else 0
    eps = 4e-15 * max(1.0, abs(t_start))
    jumps = sorted(
        float(t + m * P)
        for t in tj
        for m in range(lo_m, hi_m + 1)
        if t_start - depth_span - eps <= t + m * P < t_start - eps
    )
    bounds = [a, *(t for t in jumps if t > a + eps), t_start]
    parts = []
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        if hi - lo <= eps:
            continue

        def fun(tt: np.ndarray, hi: float = hi) -> np.ndarray:
            # a node at the piece's end reads the limit before the orbit's jump there
            return np.array(
                [orbit.state(float(x), side="left" if x >= hi else "right") for x in tt]
            )

        m = 1
        while True:
            t0, h, y0, F = _tabulate(fun, lo, hi, m, model.n_states)
            mid = t0 + 0.37 * h
            exact = fun(mid)
            approx = dense_eval(np.full(mid.size, 0.37), y0, F)
            if np.max(np.abs(exact - approx)) <= HISTORY_TOL * (1.0 + np.max(np.abs(exact))):
                break
            if m >= HISTORY_MAX_STEPS:
                break
            m *= 2
        parts.append((t0, h, y0, F))
    t0, h, y0, F = (np.concatenate([p[i] for p in parts]) for i in range(4))
    hist = GeneralHistory(t0, h, y0, F, np.asarray(orbit.state(a, side="left")), tuple(jumps))
    y_start = np.asarray(orbit.state(t_start, side="right"), dtype=float)
    # the mode in force just after t_start: the one after the last event at or before it
    modes = tuple(getattr(orbit, "modes", ()))
    mode = model.mode_names[0]
    if tj.size and len(modes) == tj.size:
        mode = modes[int(np.argmin((t_start + eps - tj) % P))]
    elif getattr(orbit, "start", None) is not None:  # an orbit without events
        m0 = orbit.start[2]
        mode = m0 if isinstance(m0, str) else model.mode_names[int(m0)]
    return hist, y_start, model.mode_names.index(mode)


def _start_state(model: GeneralModel, y0: Any, default: np.ndarray) -> np.ndarray:
    if y0 is None:
        return default.astype(float)
    if isinstance(y0, Mapping):
        out = default.astype(float).copy()
        for name, value in y0.items():
            if name not in model.states:
                raise ParameterError(
                    "y0", name, "names a state of the model: one of " + ", ".join(model.states)
                )
            out[model.states.index(name)] = check_real(f"y0[{name!r}]", value)
        return out
    arr = np.asarray(y0, dtype=float).reshape(-1) if np.ndim(y0) <= 1 else None
    if arr is None or arr.size != model.n_states:
        raise ParameterError(
            "y0", y0, f"must be {model.n_states} numbers (states {', '.join(model.states)})"
        )
    if not np.all(np.isfinite(arr)):
        raise ParameterError("y0", y0, "must be finite")
    return arr


def _value(expr: Any, values: Mapping[str, float], field: str) -> float:
    subs = {sp.Symbol(k, real=True): v for k, v in values.items()}
    v = float(sp.sympify(expr).xreplace(subs))
    if not math.isfinite(v):
        raise ParameterError(field, v, "must be finite")
    return v


@functools.lru_cache(maxsize=64)
def _model_arrays(model: GeneralModel, code: Any) -> tuple:
    """The kernel's P, delays, evt and imp arguments (remembered per model; never written)."""
    P = np.ascontiguousarray(code.parameter_table(model), dtype=float)
    if P.shape[1] == 0:
        P = np.zeros((P.shape[0], 1))
    tau = np.asarray(code.delay_values(model), dtype=float)
    if np.any(~(tau > 0.0)):
        raise ParameterError("delays", tuple(tau), "must all be > 0")
    slot_state = np.array([i for i, _ in code.delayed], dtype=np.int64)
    slot_delay = np.array([d for _, d in code.delayed], dtype=np.int64)
    names = model.mode_names
    n_ev = len(model.events)
    ev_dir = np.array([ev.direction for ev in model.events], dtype=np.int64)
    active = np.zeros((len(names), n_ev), dtype=np.bool_)
    for k, ev in enumerate(model.events):
        for m, name in enumerate(names):
            active[m, k] = not ev.modes or name in ev.modes
    declared = [k for k, ev in enumerate(model.events) if ev.impact is not None]
    ev_impact = np.full(n_ev, -1, dtype=np.int64)
    for j, k in enumerate(declared):
        ev_impact[k] = j
    ev_mode = np.array(
        [-1 if ev.mode is None else names.index(ev.mode) for ev in model.events], dtype=np.int64
    )
    ev_jump = np.array([bool(ev.jump) for ev in model.events], dtype=np.bool_)
    ev_term = np.array([ev.terminal for ev in model.events], dtype=np.bool_)
    evt = (ev_dir, active, ev_impact, ev_mode, ev_jump, ev_term)
    base = model.parameters()
    n_imp = len(declared)
    s = np.zeros((len(names), n_imp))
    R = np.zeros((len(names), n_imp))
    for m, md in enumerate(model.modes):
        values = {**base, **dict(md.parameters)}
        for j, k in enumerate(declared):
            spec = model.events[k].impact
            assert spec is not None
            s[m, j] = _value(spec.stop.expr, values, f"model.events.{model.events[k].name}.stop")
            R[m, j] = _value(spec.restitution.expr, values, "R")
            if not 0.0 <= R[m, j] <= 1.0:
                raise ParameterError(
                    f"restitution of event {model.events[k].name!r} in mode {md.name!r}",
                    R[m, j],
                    "must be in [0, 1]",
                )
    imp = (
        np.array([model.events[k].impact.position for k in declared], dtype=np.int64),  # type: ignore[union-attr]
        s,
        np.array([model.events[k].impact.side for k in declared], dtype=float),  # type: ignore[union-attr]
        np.array(declared, dtype=np.int64),
        np.ascontiguousarray(POWER_MATRIX),
        np.array([model.events[k].impact.velocity for k in declared], dtype=np.int64),  # type: ignore[union-attr]
        R,
    )
    return P, (tau, slot_state, slot_delay), evt, imp


#: the last model run, its functions and its arrays (the same object run again skips hashing it
#: for the caches of _user_code and _model_arrays)
_LAST: tuple = (None, None)


def _prepared(model: GeneralModel) -> tuple[Any, tuple]:
    """``_user_code(model)`` and ``_model_arrays(model, code)``, the last model's kept."""
    global _LAST
    last = _LAST
    if last[0] is model:
        return last[1]
    code = _user_code(model)
    prepared = (code, _model_arrays(model, code))
    _LAST = (model, prepared)
    return prepared


def _options(options: Any, rtol: Any, atol: Any) -> SolverOptions:
    opts = options if options is not None else SolverOptions()
    if not isinstance(opts, SolverOptions):
        raise ParameterError("options", opts, "must be a SolverOptions")
    if opts.adaptive_breakpoints is True:
        # the windows are bounded by the built-in models' coupling norms (breakpoint_tables);
        # a general model's right-hand side has no such bound, so every breakpoint is exact
        # (None, the default, means exactly that here)
        raise ParameterError(
            "options.adaptive_breakpoints",
            True,
            "is not supported by the general-model engine (it schedules every breakpoint "
            "t_j + m tau exactly): use SolverOptions(adaptive_breakpoints=None or False)",
        )
    changes = {k: v for k, v in (("rtol", rtol), ("atol", atol)) if v is not None}
    return dataclasses.replace(opts, **changes) if changes else opts


# What every run passes the kernel unchanged (it only reads them): the tableau, and the event
# sample points np.linspace(0, 1, event_samples + 1) by event_samples
_TAB = (
    tb.A,
    tb.B,
    tb.C,
    tb.E3,
    tb.E5,
    tb.D,
    np.asarray(tb.STAGE_SIDE, dtype=np.int64),
    np.ascontiguousarray(POWER_MATRIX),
)
_TH: dict[int, np.ndarray] = {}
#: the last (options, delays, ctrl) of _ctrl: the same options object and model run again
_LAST_CTRL: tuple = (None, None, None)


def _ctrl(opts: SolverOptions, tau: np.ndarray) -> np.ndarray:
    """The kernel's control array; the last one is kept.

    Keyed on the frozen options object and the model's delays array (which _model_arrays keeps
    and never writes).
    """
    global _LAST_CTRL
    last = _LAST_CTRL
    if last[0] is opts and last[1] is tau:
        return last[2]
    ctrl = _control_array(opts, tau)
    _LAST_CTRL = (opts, tau, ctrl)
    return ctrl


def _control_array(opts: SolverOptions, tau: np.ndarray) -> np.ndarray:
    h_max = float(opts.max_step) if opts.max_step is not None else math.inf
    if tau.size:
        h_max = min(h_max, float(np.min(tau)) / 4.0)
    return np.array(
        [
            opts.rtol,
            opts.atol,
            h_max,
            float(opts.first_step) if opts.first_step is not None else -1.0,
            opts.max_steps,
            opts.breakpoint_depth,
            opts.chatter_velocity,
            tb.SAFETY,
            tb.MIN_FACTOR,
            tb.MAX_FACTOR,
            tb.ERR_EXP,
            tb.ORDER,
            1.0 if opts.accumulation else 0.0,
            MAX_REJECTED_IN_A_ROW,
            BRACKET_TRIES,
            h_max,
            h_max / 8.0,
        ],
        dtype=float,
    )


def simulate_general(
    model: GeneralModel,
    t_end: float,
    *,
    t_start: float = 0.0,
    y0: Sequence[float] | Mapping[str, float] | None = None,
    history: Any = None,
    options: SolverOptions | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    engine: str = "auto",
) -> Trajectory:
    """Integrate a general model from ``t_start`` to ``t_end`` (see :func:`vibroimpact.simulate`).

    Parameters
    ----------
    model : GeneralModel
    t_end : float
        > t_start.
    t_start : float
    y0 : array_like (n_states,) or mapping of state name to value, optional
        The start state (default: the model's ``[initial] state``, or the history run's state
        at t_start; a mapping changes only the states it names).
    history : Trajectory, GeneralOrbit or DDEOrbit, optional
        An earlier run of the same model, or one of its periodic orbits: the state before
        ``t_start`` (default: the model's ``[initial] history``, constant or expressions in t).
        On an orbit, ``y0`` and the starting mode default to the orbit's at ``t_start``.
    options : SolverOptions, optional
    rtol, atol : float, optional
        Shortcuts for ``options.rtol``, ``options.atol``.
    engine : {'auto', 'compiled', 'python'}

    Returns
    -------
    Trajectory
        With ``system`` None, ``states`` the state names, ``events`` the user events (kind
        'event') and the declared stops' mode events, ``impacts`` the declared stops' impacts,
        ``info['terminal']`` the terminal event that ended the run (or None),
        ``info['engine']``, ``info['mode']`` the mode at the end.
    """
    if not isinstance(model, GeneralModel):
        raise ParameterError("model", model, "must be a GeneralModel")
    if engine not in ENGINES:
        raise ParameterError("engine", engine, "must be one of " + ", ".join(ENGINES))
    t_start = check_real("t_start", t_start)
    t_end = check_real("t_end", t_end, gt=t_start)
    opts = _options(options, rtol, atol)
    code, (P, delays, evt, imp) = _prepared(model)
    tau = delays[0]
    span = float(np.max(tau)) if tau.size else 0.0
    mode0 = 0
    n = model.n_states
    if history is not None and not isinstance(history, Trajectory) and hasattr(history, "period"):
        hist, default, mode0 = _orbit_history(
            history, model, t_start, span, span * opts.breakpoint_depth
        )
    elif history is not None:
        if not isinstance(history, Trajectory):
            raise ParameterError(
                "history", history, "must be a Trajectory or a periodic orbit of this model"
            )
        hist = _trajectory_history(history, model, t_start)
        default = history.state(t_start, side="left" if t_start < history.t_end else "right")
        mode0 = model.mode_names.index(history.info.get("mode", model.mode_names[0]))
    elif model.history is not None and span > 0.0:
        hist = _expression_history(model, t_start, span)
        default = np.array(model.initial_state, dtype=float)
    else:
        hist = None
        default = np.array(model.initial_state, dtype=float)
    y_start = _start_state(model, y0, default)
    if hist is None:
        pre = (np.empty(0), np.empty(0), np.empty((0, n)), np.empty((0, tb.DENSE_POWER, n)))
        y_hist = y_start.copy()
        pre_breaks = np.empty(0)
    else:
        # the kernel needs the steps the delays reach back to only
        window = hist.t0 + hist.h >= t_start - span * (1 + 1e-9) - 1e-12
        pre = tuple(np.array(a[window], dtype=float) for a in (hist.t0, hist.h, hist.y0, hist.F))
        y_hist = np.asarray(hist.y_hist, dtype=float)
        # next_stop_points' tolerance at t_start (over the smallest |t_start - tau_d|): a
        # breakpoint dropped here is one every first-stage lookup finds on its boundary
        r = min([abs(t_start), *(abs(t_start - float(d)) for d in tau)])
        eps = 2e-15 * max(1.0, r)
        pre_breaks = np.array(
            [
                tj + j * d
                for tj in hist.jumps
                for d in tau
                for j in range(1, opts.breakpoint_depth + 1)
                if tj + j * d > t_start + eps
            ],
            dtype=float,
        )
    ctrl = _ctrl(opts, tau)
    th = _TH.get(opts.event_samples)
    if th is None:
        th = _TH[opts.event_samples] = np.linspace(0.0, 1.0, opts.event_samples + 1)
    # fresh, writable, C-contiguous arrays: numba's types include layout and writability, and
    # another type would compile another specialisation of the kernel
    args = (float(t_start), float(t_end), np.array(y_start), np.array(y_hist), np.int64(mode0))
    rest = (P, delays, evt, imp, _TAB, ctrl, th, *pre, pre_breaks)
    used, reason = engine, None
    out = None
    if engine in ("auto", "compiled"):
        try:
            k = compiled_kernels()
            callbacks = (code.rhs, code.surfaces, code.jump)
            with signals_deferred(), warnings.catch_warnings(), _first_compile(k):
                # numba calls first-class function types experimental; the kernels' tests
                # pin what they do
                warnings.filterwarnings("ignore", message="First-class function type")
                out = k.run(*args, callbacks, *rest)
            used = "compiled"
        except ImportError as exc:  # numba missing or broken
            if engine == "compiled":
                raise ParameterError("engine", engine, f"numba is not available ({exc})") from exc
            reason = f"numba is not available ({exc})"
    if out is None:
        k = python_kernels()
        callbacks = (code.py_rhs, code.py_surfaces, code.py_jump)
        try:
            with np.errstate(all="ignore"):
                out = k.run(*args, callbacks, *rest)
        except (ValueError, OverflowError, ZeroDivisionError) as exc:
            # Python's math raises where numba's returns nan or inf (sqrt(-1), exp(1000))
            raise SimulationError(
                f"the model's functions failed in the Python engine ({exc}); the compiled "
                "engine would carry a non-finite value and end the run as diverged"
            ) from exc
        used = "python"
    return _trajectory(out, model, float(t_start), y_hist, hist, opts, used, reason)


def _status(status: int, reason: int, t: float, opts: SolverOptions) -> tuple[Status, str]:
    if status == codes.ST_NEEDS_PYTHON:
        raise SimulationError(
            f"the general engine failed at t = {t:.17g}: "
            + codes.REASONS.get(int(reason), f"reason {reason}")
        )
    limited = limit_status(status, t, opts.max_steps)
    if limited is not None:
        return limited
    if status == codes.ST_STALLED:
        return Status.STALLED, f"stalled at t = {t:.17g}: events without time advancing"
    return Status.SUCCESS, "reached t_end"


def _impact_table(rimp: np.ndarray) -> ImpactTable:
    """The kernel's impact rows (t, dof, stop, v_minus, v_plus) as the ImpactTable."""
    cols = [
        np.array(rimp[:, 0], dtype=float),
        np.array(rimp[:, 1], dtype=int),
        np.array(rimp[:, 2], dtype=int),
        np.array(rimp[:, 3], dtype=float),
        np.array(rimp[:, 4], dtype=float),
    ]
    for a in cols:
        a.setflags(write=False)
    return ImpactTable(*cols)


def _trajectory(out, model, t_start, y_hist, hist, opts, used, reason) -> Trajectory:
    """The Trajectory of the kernel's result."""
    (status, why, t, y, mode, t0, hs, Y0, FF, rimp, ev, uev, terminal, n_fev, n_rej) = out
    t = float(t)
    st, message = _status(int(status), int(why), t, opts)
    names = model.mode_names
    n = model.n_states

    # user events first at one instant (an impact, then the rest it ends in), except a
    # 'chatter' event, dated at or before the event that flushed it
    keyed = []
    for i, e in enumerate(ev):
        kind = codes.RECORDED_EVENTS[int(e[1])]
        order = 0 if kind == codes.EventKind.CHATTER else 2
        keyed.append(((float(e[0]), order, i), Event(float(e[0]), kind, f"stop {int(e[2])}")))
    for i, u in enumerate(uev):
        ev_def = model.events[int(u[1])]
        keyed.append(
            (
                (float(u[0]), 1, i),
                Event(
                    float(u[0]),
                    codes.EventKind.USER,
                    ev_def.name,
                    name=ev_def.name,
                    mode_before=names[int(u[2])],
                    mode_after=names[int(u[3])],
                    y_before=tuple(u[4 : 4 + n]),
                    y_after=tuple(u[4 + n : 4 + 2 * n]),
                ),
            )
        )
    keyed.sort(key=lambda kv: kv[0])
    events = tuple(e for _, e in keyed)
    term = None if int(terminal) < 0 else model.events[int(terminal)].name
    if term is not None:
        message = f"terminal event {term!r} at t = {t:.17g}"
    for a in (t0, hs, Y0, FF):
        a.setflags(write=False)
    info: dict[str, Any] = {
        "n_rejected": int(n_rej),
        "n_fev": int(n_fev),
        "engine": used,
        "terminal": term,
        "mode": names[int(mode)],
    }
    if reason is not None:
        info["engine_reason"] = reason
    return Trajectory(
        system=None,
        model=model,
        t_start=t_start,
        t_end=t,
        t0=t0,
        h=hs,
        y0=Y0,
        F=FF,
        y_hist=np.asarray(y_hist, dtype=float),
        history=hist,
        impacts=_impact_table(rimp),
        loop_intervals=np.empty((0, 2)),
        events=events,
        status=st,
        message=message,
        options=opts,
        loop_mode="off",
        info=info,
    )
