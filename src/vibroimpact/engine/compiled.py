"""The numba-compiled twin of the engine's hot path, behind the same API as :func:`integrate`.

The kernels (:mod:`vibroimpact.engine._kernels`) run the same algorithm as the Python engine
(:mod:`vibroimpact.engine.integrator`), which stays the reference twin and the test oracle:
DOP853 steps with scipy's tableau, the same error norm and step-size control, the same initial
step, breakpoints t_jump + j T, stage sides for the history lookups, impact detection from the
interpolant's critical points, Newton on the length of a real RK step (Brent's method as the
fallback, transcribed from scipy's C source) and Newton's law at the impacts. Every sum of
products is done in one fixed order, left to right, in both engines (:mod:`.arith`; no BLAS),
so the runs are identical to the bit (same steps, counters, impacts; checked by
``tests/unit/test_compiled_engine.py`` and fuzzed by ``tests/property/test_compiled_fuzz.py``)
on any machine, whatever BLAS it has. The eigenvalues of the impact search come from LAPACK's
dgeev on the same companion matrix as ``np.roots``.

One shortcut skips work without changing a bit of the result: the impact search skips the
eigenvalues (np.roots) on steps where the triangle inequality already shows that the gap
polynomial stays positive or is monotone. The first call compiles the kernels (about 15 s; numba
caches them on disk, later processes load them in about 0.2 s).

What is compiled: :class:`LinearSystem` with any number of DOFs and stops (either side), no
friction elements, ``loop_mode`` 'on' or 'off', kicks. Everything else falls back:

* statically (before the run): friction elements, ``loop_mode='supervised'`` or a supervisor,
  numba not installed;
* during the run: an impact that may end a chatter sequence (incoming velocity <=
  ``options.chatter_velocity``, or the jump criterion of :mod:`vibroimpact.engine.chatter`,
  checked by the same function compiled, on the same impacts, whatever
  ``options.accumulation`` says) or a stop with R = 0 (the mass may come to rest on the stop,
  a mode only the Python engine has), and
  the rare failures on which the Python engine raises (impact bracket without a sign change,
  Brent's method not converging, a non-finite interpolant, LAPACK failing); the Python engine
  then raises its own error, or runs if it does not fail.

:func:`integrate_compiled` raises :class:`_NeedsPythonEngine` in those cases;
:func:`integrate_auto` catches it and runs the Python engine from the start instead, recording
``info['engine']`` ('compiled' or 'python') and ``info['fallback']`` (the reason) on the result.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import ParameterError, SimulationError
from ..trajectory import Event, ImpactTable, Status, Trajectory
from . import tableau as tb
from .history import POWER_MATRIX
from .integrator import _ERR_EXP, _MAX_FACTOR, _MIN_FACTOR, _SAFETY, _SIDE, _Dynamics, integrate
from .options import Kick, SolverOptions, Supervisor

__all__ = ["integrate_compiled", "integrate_auto", "compiled_unsupported_reason"]


class _NeedsPythonEngine(Exception):
    """This run needs the Python engine (see the module docstring for when).

    ``reason`` says why; ``t`` is the time the compiled run reached and ``n_steps`` the steps it
    had taken (None: it did not start).
    """

    def __init__(self, reason: str, t: float | None = None, n_steps: int | None = None):
        self.reason = reason
        self.t = t
        self.n_steps = n_steps
        where = "" if t is None else f" (at t = {t:.17g})"
        super().__init__(f"the compiled engine does not handle this run: {reason}{where}")


_REASONS = {
    1: (
        "the end of a chatter sequence: an impact slower than options.chatter_velocity or at "
        "the accumulation jump (the mass may come to rest on the stop)"
    ),
    2: "a plastic impact, R = 0 (the mass may come to rest on the stop)",
    3: "an impact bracket on real steps without a sign change",
    4: "Brent's method did not converge",
    5: "a non-finite interpolant",
    6: "the eigenvalue solver failed",
}


def _kernels():
    try:
        from . import _kernels as k
    except ImportError as exc:  # numba missing or broken
        raise _NeedsPythonEngine(f"numba is not available ({exc})") from exc
    return k


def compiled_unsupported_reason(system, loop_mode: str, supervisor=None) -> str | None:
    """Why the compiled engine cannot run this case, or None if it can (before the run)."""
    if system.friction:
        return "friction elements"
    if supervisor is not None or loop_mode == "supervised":
        return "a supervised loop"
    if loop_mode not in ("on", "off"):
        return f"loop_mode {loop_mode!r}"
    return None


def _check_arguments(system, loop_mode, kicks) -> None:
    # the same validation as integrate()
    if loop_mode not in ("on", "off", "supervised"):
        raise ParameterError("loop", loop_mode, "must be 'on', 'off' or 'supervised'")
    for kick in kicks:
        if kick.dof >= system.n_dof:
            raise ParameterError("kick.dof", kick.dof, f"must be < n_dof = {system.n_dof}")


def integrate_compiled(
    system,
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
    _shortcut: bool = True,
) -> Trajectory:
    """:func:`~vibroimpact.engine.integrator.integrate` run by the compiled kernels.

    Same arguments and the same :class:`Trajectory` (with ``info['engine'] = 'compiled'``).
    Raises :class:`_NeedsPythonEngine` for what only the Python engine handles (module
    docstring). ``_shortcut=False`` makes the impact search call np.roots on every step, as the
    Python engine does, instead of only where the outcome is not known without it (tests check
    that both give the same run).

    The first call compiles the kernels (cached on disk by numba: later processes load them).
    """
    _check_arguments(system, loop_mode, kicks)
    why = compiled_unsupported_reason(system, loop_mode, supervisor)
    if why is not None:
        raise _NeedsPythonEngine(why)
    k = _kernels()
    n = system.n_dof
    opt = options
    dyn = _Dynamics(system)
    delayed = bool(system.has_loop and loop_mode != "off")
    MD = np.hstack([dyn.MC, dyn.MK, dyn.MGx, dyn.MGv, dyn.fc[:, None], dyn.fs[:, None]])
    mdl = (
        np.ascontiguousarray(MD, dtype=float),
        float(system.omega),
        float(system.delay),
        delayed,
    )
    stops = system.stops
    stop_dof = np.array([st.dof for st in stops], dtype=np.int64)
    stop_pos = np.array([st.position for st in stops], dtype=float)
    stop_side = np.array([st.side for st in stops], dtype=float)
    stop_R = np.array([st.R for st in stops], dtype=float)
    ks = sorted(kicks, key=lambda kk: kk.t)
    kick_t = np.array([kk.t for kk in ks], dtype=float)
    kick_dof = np.array([kk.dof for kk in ks], dtype=np.int64)
    kick_dx = np.array([kk.dx for kk in ks], dtype=float)
    kick_dv = np.array([kk.dv for kk in ks], dtype=float)
    tab = (tb.A, tb.B, tb.C, tb.E3, tb.E5, tb.D, np.asarray(_SIDE, dtype=np.int64), POWER_MATRIX)
    ctrl = (
        float(opt.rtol),
        float(opt.atol),
        float(opt.max_step) if opt.max_step is not None else math.inf,
        float(opt.first_step) if opt.first_step is not None else -1.0,
        int(opt.max_steps),
        int(opt.breakpoint_depth),
        float(opt.chatter_velocity),
        _SAFETY,
        _MIN_FACTOR,
        _MAX_FACTOR,
        _ERR_EXP,
        int(tb.ORDER),
    )
    t_start = float(t_start)
    y_start = np.concatenate([x0, v0]).astype(float)
    hist0 = np.array(y_hist, dtype=float)
    try:
        out = k.run(
            t_start,
            float(t_end),
            y_start,
            hist0,
            mdl,
            stop_dof,
            stop_pos,
            stop_side,
            stop_R,
            kick_t,
            kick_dof,
            kick_dx,
            kick_dv,
            tab,
            ctrl,
            bool(_shortcut),
        )
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        raise _NeedsPythonEngine(f"the kernel failed ({exc})") from exc
    (
        status,
        reason,
        t,
        y,
        nh,
        t0,
        hs,
        Y0,
        FF,
        n_imp,
        imp_t,
        imp_j,
        imp_vm,
        imp_vp,
        n_kick_ev,
        kick_ev_t,
        n_rejected,
        n_fev,
    ) = out
    if status == k.ST_KICK_VIOLATION:
        system.check_state(y[:n], tol=1e-12)  # raises the Python engine's ParameterError
        raise SimulationError("a kick violated a stop")  # pragma: no cover - check_state raised
    if status == k.ST_NEEDS_PYTHON:
        raise _NeedsPythonEngine(_REASONS.get(int(reason), f"reason {reason}"), float(t), int(nh))
    t = float(t)
    if status == k.ST_MAX_STEPS:
        st, message = (
            Status.MAX_STEPS,
            f"stopped at t = {t:.6g} after max_steps = {opt.max_steps} steps",
        )
    elif status == k.ST_UNDERFLOW:
        st, message = Status.STEP_UNDERFLOW, f"step size underflow at t = {t:.17g}"
    else:
        st, message = Status.SUCCESS, "reached t_end"
    rows = [
        (
            float(imp_t[i]),
            int(stops[imp_j[i]].dof),
            int(imp_j[i]),
            float(imp_vm[i]),
            float(imp_vp[i]),
        )
        for i in range(n_imp)
    ]
    events = tuple(Event(float(kick_ev_t[i]), "kick", f"dof {ks[i].dof}") for i in range(n_kick_ev))
    loop_on = loop_mode == "on"
    li = np.array([[t_start, t]] if loop_on else [], dtype=float).reshape(-1, 2)
    for a in (t0, hs, Y0, FF, li):
        a.setflags(write=False)
    return Trajectory(
        system=system,
        model=None,
        t_start=t_start,
        t_end=t,
        t0=t0,
        h=hs,
        y0=Y0,
        F=FF,
        y_hist=hist0,
        impacts=ImpactTable.from_rows(rows),
        loop_intervals=li,
        events=events,
        status=st,
        message=message,
        options=opt,
        loop_mode=loop_mode,
        info={"n_rejected": int(n_rejected), "n_fev": int(n_fev), "engine": "compiled"},
    )


def integrate_auto(
    system,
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
) -> Trajectory:
    """The compiled engine where it applies, else the Python engine (same arguments as
    :func:`~vibroimpact.engine.integrator.integrate`).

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
    )
    try:
        return integrate_compiled(system, t_end, supervisor=supervisor, **kw)
    except _NeedsPythonEngine as exc:
        reason = exc.reason
    traj = integrate(system, t_end, supervisor=supervisor, **kw)
    info = dict(traj.info, engine="python", fallback=reason)
    return dataclasses.replace(traj, info=info)
