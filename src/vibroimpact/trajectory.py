"""The result of a simulation: a frozen, dense record of one run.

A :class:`Trajectory` holds the step interpolants (so x and x' can be evaluated at any time, on
either side of an impact), the table of impacts, the loop's on/off intervals, the regime events,
a status with a message, and the model it came from. It computes nothing new; analyses and plots
take it as input.

A run of a user's :class:`~vibroimpact.models.general.GeneralModel` is a Trajectory too, with
``system`` None: its state is the model's states (``states``, ``state(t)``), its impacts those
of the events declared as rigid stops (``stops``), and what needs displacements and velocities
of degrees of freedom (``x``, ``v``, ``n_dof``) raises a ValueError that says so.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .engine.codes import EventKind
from .engine.history import dense_eval
from .events import Event

if TYPE_CHECKING:
    from collections.abc import Callable

    from .models import LinearSystem, Model, Stop

__all__ = ["Status", "ImpactTable", "Event", "Trajectory", "DecimatedTrajectory", "new_frozen"]


def new_frozen(cls: type, values: dict[str, Any]) -> Any:
    """``cls(**values)`` for a frozen dataclass without ``__post_init__`` (Trajectory, ImpactTable).

    Without the generated ``__init__``'s ``object.__setattr__`` per field (some 4 us of a
    Trajectory's 18): the instance's ``__dict__`` is ``values``, as the ``__init__`` would set
    it when ``values`` names every field in order. Anything else (a field missing, one more,
    another order) is handed to ``cls(**values)``, which fills the defaults or raises.
    """
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = _FIELD_NAMES[cls] = list(f.name for f in fields(cls))
    if list(values) != names:
        return cls(**values)
    obj: Any = object.__new__(cls)
    obj.__dict__.update(values)
    return obj


#: the field names of each class :func:`new_frozen` built, in order
_FIELD_NAMES: dict[type, list[str]] = {}


class Status(enum.Enum):
    """How a run ended.

    ``SUCCESS``: reached t_end. ``MAX_STEPS``: stopped after ``options.max_steps`` accepted
    steps (or as many rejected ones). ``STEP_UNDERFLOW``: the step size fell below rounding, or
    no step was accepted in 1000 tries. ``STALLED``: events kept following each other without
    time advancing (a Zeno point the engine could not pass). ``DIVERGED``: the state left the
    floating-point range (an unstable loop, gains or forces too large); the trajectory ends at
    the last finite step.
    """

    SUCCESS = "success"
    MAX_STEPS = "max_steps"
    STEP_UNDERFLOW = "step_underflow"
    STALLED = "stalled"
    DIVERGED = "diverged"

    @property
    def ok(self) -> bool:
        """Whether the run reached t_end."""
        return self is Status.SUCCESS


@dataclass(frozen=True)
class ImpactTable:
    """All impacts of a run, one row each (arrays of equal length).

    ``v_minus`` is the velocity towards the stop just before the impact (> 0 for a mass moving into
    it), ``v_plus = -R v_minus`` the velocity towards the stop just after (so <= 0); both in the
    stop's direction, i.e. ``side * x'``.
    """

    t: np.ndarray
    dof: np.ndarray
    stop: np.ndarray
    v_minus: np.ndarray
    v_plus: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)

    @staticmethod
    def from_rows(rows: list[tuple[float, int, int, float, float]]) -> ImpactTable:
        """The table of rows (t, dof, stop, v_minus, v_plus), read-only arrays."""
        if rows:
            t, dof, stop, vm, vp = (np.array(c) for c in zip(*rows, strict=True))
        else:
            t, vm, vp = np.empty(0), np.empty(0), np.empty(0)
            dof, stop = np.empty(0, dtype=int), np.empty(0, dtype=int)
        arrays = [
            np.asarray(t, float),
            np.asarray(dof, int),
            np.asarray(stop, int),
            np.asarray(vm, float),
            np.asarray(vp, float),
        ]
        for a in arrays:
            a.setflags(write=False)
        return ImpactTable(*arrays)

    def rows(self, last: int | None = None) -> list[dict[str, float | int]]:
        """The impacts as dicts, all or the ``last`` ones."""
        idx = range(len(self)) if last is None else range(max(0, len(self) - last), len(self))
        return [
            {
                "t": float(self.t[i]),
                "dof": int(self.dof[i]),
                "stop": int(self.stop[i]),
                "v_minus": float(self.v_minus[i]),
                "v_plus": float(self.v_plus[i]),
            }
            for i in idx
        ]


@dataclass(frozen=True)
class Trajectory:
    """A finished run (see :func:`vibroimpact.simulate`).

    Attributes
    ----------
    system : LinearSystem or None
        What was integrated; None for a run of a general model.
    model : Model, GeneralModel or None
        The physical-parameter model it came from (OneDOF, TwoDOF, ...); None for a bare
        LinearSystem.
    t0, h : ndarray, shape (N,)
        Start and length of each accepted step.
    y0 : ndarray, shape (N, 2 n_dof)
        State (x, x') at the start of each step (the right limit at an impact); for a general
        model, shape (N, n_states), the states in the order of :attr:`states`.
    F : ndarray, shape (N, 7, 2 n_dof)
        Interpolant coefficients of each step ((N, 7, n_states) for a general model).
    y_hist : ndarray, shape (2 n_dof,)
        The constant initial history for t < t_start.
    history : object or None
        A non-constant initial history (e.g. a periodic orbit) that replaces ``y_hist``.
    impacts : ImpactTable
    loop_intervals : ndarray, shape (K, 2)
        Intervals during which the delay loop was on.
    events : tuple of Event
    status : Status
    message : str
    """

    # None for a general model's run (typed as the built-in case: the analyses that read the
    # system are the built-in models'; a general run's stops are :attr:`stops`)
    system: LinearSystem
    model: Model | None
    t_start: float
    t_end: float
    t0: np.ndarray
    h: np.ndarray
    y0: np.ndarray
    F: np.ndarray
    y_hist: np.ndarray
    impacts: ImpactTable
    loop_intervals: np.ndarray
    events: tuple[Event, ...]
    status: Status
    message: str
    options: Any = None
    loop_mode: str = "on"
    history: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    # --- shape ------------------------------------------------------------------------------
    @property
    def is_general(self) -> bool:
        """Whether this is a run of a general model (``system`` None, named states)."""
        return self.system is None

    def _built_in_only(self, what: str) -> ValueError:
        return ValueError(
            f"{what} needs a built-in model's degrees of freedom; this is a run of a general "
            f"model with states {self.states}: use traj.state(t) (columns in that order)"
        )

    @property
    def n_dof(self) -> int:
        """The number of degrees of freedom (a general model's run: ValueError)."""
        if self.system is None:
            raise self._built_in_only("n_dof")
        return self.y0.shape[1] // 2

    @property
    def states(self) -> tuple[str, ...]:
        """The names of the state's components, in order.

        A general model's own state names; for a built-in model ('x', 'v') with one DOF, else
        ('x1', .., 'xn', 'v1', .., 'vn').
        """
        if self.system is None:
            general: Any = self.model
            return tuple(general.states)
        n = self.y0.shape[1] // 2
        if n == 1:
            return ("x", "v")
        return tuple(f"x{i + 1}" for i in range(n)) + tuple(f"v{i + 1}" for i in range(n))

    @property
    def stops(self) -> tuple[Stop, ...]:
        """The rigid stops: the system's, or a general model's declared impacts.

        For a general model, stop K is the K-th event declared with ``impact = {...}``, its
        ``dof`` the index of the position state (a column of :meth:`state`), its position and
        restitution those of the first mode.
        """
        if self.system is not None:
            return tuple(self.system.stops)
        from .models.system import Stop

        general: Any = self.model
        values = general.parameters()
        values.update(dict(general.modes[0].parameters))
        out = []
        for ev in general.events:
            spec = ev.impact
            if spec is None:
                continue
            subs = {_symbol(k): v for k, v in values.items()}
            s = float(spec.stop.expr.xreplace(subs))
            R = float(spec.restitution.expr.xreplace(subs))
            out.append(Stop(spec.position, s, spec.side, R))
        return tuple(out)

    @property
    def T(self) -> float:
        """The delay T of the system (the period used for x(t) - x(t - T)).

        For a general model, its first declared delay (ValueError if it has none).
        """
        if self.system is None:
            general: Any = self.model
            delays = general.delay_values()
            if not delays:
                raise ValueError("this general model declares no delay: T is undefined")
            return float(next(iter(delays.values())))
        return float(self.system.delay)

    @property
    def n_steps(self) -> int:
        """The number of accepted steps."""
        return int(self.t0.size)

    @property
    def t(self) -> np.ndarray:
        """Step boundaries, shape (N + 1,)."""
        if self.t0.size == 0:
            return np.array([self.t_start])
        return np.append(self.t0, self.t0[-1] + self.h[-1])

    # --- dense evaluation -------------------------------------------------------------------
    def state(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """The state (x, x') at times ``t``: shape (2 n,) for a scalar, (m, 2 n) for an array.

        ``side='left'`` gives the limit from before at an impact (the velocity v_minus),
        ``'right'`` the one from after. Times before ``t_start`` give the initial history.
        """
        if side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        if isinstance(t, float):  # numpy's float64 too: evaluated without arrays
            one = self._dense_at(float(t), side, self.y0.shape[1])
            if one is not None:
                return one
        scalar = np.ndim(t) == 0
        out = self.dense_columns(np.atleast_1d(np.asarray(t, dtype=float)), side, slice(None))
        return out[0] if scalar else out

    def _dense_at(self, t: float, side: str, width: int) -> np.ndarray | None:
        """:meth:`dense_columns` of one time ``t`` for the first ``width`` columns, or None.

        The same operations on Python floats (IEEE doubles, as numpy's element-wise ones): the
        same bits, without the dozens of numpy calls on arrays of one element (some 60 us of
        a call that evaluates one state). None where :meth:`dense_columns` must decide (a
        time after the end or not finite, a run without steps, a time before the first step
        with a non-constant initial history).
        """
        t0 = self.t0
        te = self.t_end
        if not (t0.size and -math.inf < t <= te + 1e-12 * max(1.0, abs(te))):
            return None
        eps = 4e-15 * max(1.0, abs(t))
        if side == "right":
            last = t0.size - 1
            # in the last step (the state at the end): the step both searches below find
            k = last if t >= t0[last] else int(t0.searchsorted(t + eps, "right")) - 1
            # a step starting exactly at t wins over later ones within eps (dense_columns): the
            # step found starts after t only then (else it is the last starting at or before t,
            # the one the exact search finds too)
            if k >= 0 and t0[k] > t:
                j = int(t0.searchsorted(t, "right")) - 1
                if j >= 0 and t0[j] == t:
                    k = j
        else:
            k = int(t0.searchsorted(t - eps, "left")) - 1
            j = int(t0.searchsorted(t, "left"))
            if j >= 1 and t0[min(j, t0.size - 1)] == t:
                k = j - 1
        if k < 0:
            if self.history is not None:
                return None
            return np.array(self.y_hist[:width], dtype=float)
        q = (t - t0.item(k)) / self.h.item(k)
        th = 0.0 if q < 0.0 else (1.0 if q > 1.0 else q)  # np.clip's value, -0.0 and NaN kept
        th1 = 1.0 - th
        dim = self.y0.shape[1]
        coef = self.F[k].ravel().tolist()  # row i: the i-th coefficient of every column
        y0 = self.y0[k].tolist()
        # history.dense_eval's nested form, from the inside out, written out for its seven
        # coefficients (the loop over them, operation for operation: 0.0 + the last included;
        # tableau.DENSE_POWER is 7 for DOP853's dense output, and the unpacking below raises
        # for another count: tests/unit/test_trajectory_scalar.py compares this with the array
        # path to the bit)
        out = []
        for c in range(width):
            a0, a1, a2, a3, a4, a5, a6 = coef[c::dim]
            y = (
                ((((((0.0 + a6) * th + a5) * th1 + a4) * th + a3) * th1 + a2) * th + a1) * th1 + a0
            ) * th
            out.append(y + y0[c])
        return np.array(out)

    def dense_columns(self, tt: np.ndarray, side: str, cols: slice) -> np.ndarray:
        """:meth:`state` at the times ``tt`` (1-D) for the state components ``cols`` only."""
        if np.any(tt > self.t_end + 1e-12 * max(1.0, abs(self.t_end))):
            raise ValueError(f"t = {tt.max()!r} is after the end of the run ({self.t_end!r})")
        eps = 4e-15 * np.maximum(1.0, np.abs(tt))
        if side == "right":
            k = np.searchsorted(self.t0, tt + eps, side="right") - 1
        else:
            k = np.searchsorted(self.t0, tt - eps, side="left") - 1
        if self.t0.size:
            # a time exactly on a step boundary (an impact time from ``impacts.t``) is
            # unambiguous: the step starting there (right) or the one ending there (left),
            # whatever other boundaries lie within the tolerance, which is for times computed
            # near a boundary (t_jump + T - T)
            last = self.t0.size - 1
            if side == "right":  # the last step starting at tt
                j = np.searchsorted(self.t0, tt, side="right") - 1
                k = np.where((j >= 0) & (self.t0[np.maximum(j, 0)] == tt), j, k)
            else:  # the step before the first one starting at tt
                j = np.searchsorted(self.t0, tt, side="left")
                on = (j >= 1) & (self.t0[np.minimum(j, last)] == tt)
                k = np.where(on, j - 1, k)
        width = len(range(*cols.indices(self.y0.shape[1])))
        out = np.empty((tt.size, width))
        before = k < 0
        if np.any(before):
            if self.history is not None:
                for i in np.nonzero(before)[0]:
                    out[i] = self.history.evaluate(float(tt[i]), 1 if side == "right" else -1)[cols]
            else:
                out[before] = self.y_hist[cols]
        after = ~before
        if np.any(after):
            kk = k[after]
            th = np.clip((tt[after] - self.t0[kk]) / self.h[kk], 0.0, 1.0)
            out[after] = dense_eval(th, self.y0[kk][:, cols], self.F[kk][:, :, cols])
        return out

    def x(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """Displacements at ``t``: (n,) or (m, n)."""
        if side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        if self.system is None:
            raise self._built_in_only("x()")
        if isinstance(t, float):  # numpy's float64 too: evaluated without arrays
            one = self._dense_at(float(t), side, self.y0.shape[1] // 2)
            if one is not None:
                return one
        out = self.dense_columns(
            np.atleast_1d(np.asarray(t, dtype=float)), side, slice(0, self.n_dof)
        )
        return out[0] if np.ndim(t) == 0 else out

    def v(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """Velocities at ``t``: (n,) or (m, n)."""
        if self.system is None:
            raise self._built_in_only("v()")
        return self.state(t, side)[..., self.n_dof :]

    def delay_difference(self, t: ArrayLike) -> np.ndarray:
        """x(t) - x(t - T) at ``t``, the signal the loop feeds back: (n,) or (m, n)."""
        t = np.asarray(t, dtype=float)
        return self.x(t) - self.x(t - self.T)

    def sample(self, n_per_period: int = 200, t_from: float | None = None) -> np.ndarray:
        """A uniform time grid over the run, ``n_per_period`` points per excitation period.

        For a general model, per its first delay (ValueError without one).
        """
        t_from = self.t_start if t_from is None else t_from
        period = self.T if self.system is None else self.system.period
        dt = period / n_per_period
        n = int(np.floor((self.t_end - t_from) / dt)) + 1
        return t_from + dt * np.arange(n)

    def loop_on(self, t: ArrayLike) -> np.ndarray:
        """Whether the loop was on at times ``t`` (bool array)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        on = np.zeros(t.shape, dtype=bool)
        for a, b in self.loop_intervals:
            on |= (t >= a) & (t < b)
        return on

    def regimes(self) -> tuple[tuple[float, float, str], ...]:
        """The run split into intervals ``(t_start, t_end, label)`` by its mode events.

        ``label`` is 'contact' while a mass rests on a stop (from a 'contact' or 'chatter' event
        to the 'release' of that stop), else 'stick' while a friction element sticks (from
        'stick' to its 'slip'), else 'free'. The intervals are contiguous, cover
        [t_start, t_end], have positive length (unless the run has none) and alternate in label.
        The loop's on/off intervals are separate (``loop_intervals``).

        Returns
        -------
        tuple of (float, float, str)
        """
        contact: set[str] = set()
        stuck: set[str] = set()
        changes: list[tuple[float, str]] = [(float(self.t_start), "free")]
        for ev in self.events:
            if ev.kind in (EventKind.CONTACT, EventKind.CHATTER):
                contact.add(ev.detail)
            elif ev.kind == EventKind.RELEASE:
                contact.discard(ev.detail)
            elif ev.kind == EventKind.STICK:
                stuck.add(ev.detail)
            elif ev.kind == EventKind.SLIP and not ev.detail.endswith("reverses"):
                stuck.discard(ev.detail)
            else:
                continue
            label = "contact" if contact else ("stick" if stuck else "free")
            t = float(ev.t)
            if changes[-1][0] >= t:  # several events at one instant: the last state holds
                changes[-1] = (changes[-1][0], label)
            else:
                changes.append((t, label))
        t_end = float(self.t_end)
        out: list[tuple[float, float, str]] = []
        for i, (a, label) in enumerate(changes):
            b = changes[i + 1][0] if i + 1 < len(changes) else t_end
            b = min(b, t_end)
            if b <= a and out:
                continue
            if out and out[-1][2] == label:
                out[-1] = (out[-1][0], b, label)
            else:
                out.append((a, max(a, b), label))
        return tuple(out)

    def modes(self) -> tuple[tuple[float, float, str], ...]:
        """A general model's run split into intervals ``(t_start, t_end, mode)`` by its modes.

        The mode changes are the user events whose ``mode_after`` differs from ``mode_before``;
        the first interval is in the run's starting mode. Contiguous, covering
        [t_start, t_end]. A built-in model's run has no named modes: one interval, 'free'
        (its stop and friction states are :meth:`regimes`).

        Returns
        -------
        tuple of (float, float, str)
        """
        if self.system is not None:
            return ((float(self.t_start), float(self.t_end), "free"),)
        first = next(
            (e.mode_before for e in self.events if e.kind == EventKind.USER and e.mode_before),
            self.info.get("mode") or self.model.mode_names[0],
        )
        out: list[tuple[float, float, str]] = []
        a, mode = float(self.t_start), first
        for ev in self.events:
            if ev.kind != EventKind.USER or not ev.mode_after or ev.mode_after == mode:
                continue
            if ev.t > a:
                out.append((a, float(ev.t), mode))
            a, mode = float(ev.t), ev.mode_after
        out.append((a, max(a, float(self.t_end)), mode))
        return tuple(out)

    # --- conveniences that delegate ---------------------------------------------------------
    def grazing(self, tol: float | None = None, velocity: float | None = None) -> Any:
        """See :func:`vibroimpact.analysis.find_grazing`."""
        from .analysis.grazing import find_grazing

        return find_grazing(self, tol=tol, velocity=velocity)

    def settling_time(self, mu: float | None = None, period: float | None = None) -> Any:
        """See :func:`vibroimpact.analysis.settling_time`."""
        from .analysis.settling import settling_time

        return settling_time(self, mu, period=period)

    def plot(self, kind: str = "transient", ax: Any = None, **kwargs: Any) -> Any:
        """Draw the run: ``kind`` is 'time', 'phase', 'transient' or 'impact_map'.

        See :mod:`vibroimpact.plot` (``impact_map``: each impact's phase mod the forcing
        period against its v_minus).
        """
        from . import plot

        funcs: dict[str, Callable[..., Any]] = {
            "time": plot.time_history,
            "phase": plot.phase_plane,
            "transient": plot.transient,
            "impact_map": plot.impact_map,
        }
        if kind not in funcs:
            raise ValueError(f"kind must be one of {sorted(funcs)}, got {kind!r}")
        return funcs[kind](self, ax=ax, **kwargs)


def _symbol(name: str) -> Any:
    import sympy as sp

    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class DecimatedTrajectory:
    """A long run that kept its impacts, events and a decimated trace, not its dense record.

    What ``simulate(..., keep="events")`` returns (see :mod:`vibroimpact.engine.longrun`):
    the same impacts, events, regimes, loop intervals, status and counters as the run with the
    full record, the state every ``sample_dt`` (``sample_t``, ``sample_y``: right limits), the
    dense record of the run's last delay (``tail``, a :class:`Trajectory`: ``state(t)`` there on
    either side of an impact) and the settling time computed during the run. ``state(t)``
    raises a ValueError outside what was kept; so does every attribute of the dense record
    (``t0``, ``h``, ``y0``, ``F``) with an AttributeError.

    Attributes
    ----------
    sample_dt : float
        Interval of the trace.
    sample_t : ndarray, shape (m,)
        ``t_start + k sample_dt``, k = 0 .. m - 1, up to ``t_end``.
    sample_y : ndarray, shape (m, 2 n_dof)
        The state at ``sample_t``, as :meth:`Trajectory.state` of the full run gives it.
    tail : Trajectory
        The dense record from one step before ``t_end - T`` to ``t_end``.
    settling : SettlingTime or None
        :func:`vibroimpact.analysis.settling_time` of the full run, for the mu it was computed
        with (``settling.mu``); None for a run without one (a bare LinearSystem).
    info : dict
        As a Trajectory's, and: ``n_steps`` (accepted steps of the run), ``segments``,
        ``recomputed_steps`` (the overlaps), ``restart_mismatches`` (segment starts whose
        overlap did not repeat the previous segment to the bit; empty when every restart
        was exact), ``inexact_restarts``, ``sample_dt``, ``segment``.
    """

    system: LinearSystem
    model: Model | None
    t_start: float
    t_end: float
    y_hist: np.ndarray
    impacts: ImpactTable
    loop_intervals: np.ndarray
    events: tuple[Event, ...]
    status: Status
    message: str
    options: Any
    loop_mode: str
    history: Any
    info: dict[str, Any]
    sample_dt: float
    sample_t: np.ndarray
    sample_y: np.ndarray
    tail: Trajectory
    settling: Any = None

    def _not_kept(self, what: str) -> AttributeError:
        return AttributeError(
            f"{what}: this run kept only impacts, events, the state every sample_dt = "
            f"{self.sample_dt:g} s and the dense record of [{self.tail.t_start:.6g}, "
            f"{self.t_end:.6g}] s (simulate(..., keep='events')); rerun with keep='all' for the "
            "full dense record (a file of what was kept: vibroimpact.engine.longrun.save_kept)"
        )

    @property
    def t0(self) -> np.ndarray:
        """Not kept (AttributeError); see :attr:`tail`."""
        raise self._not_kept("t0")

    @property
    def h(self) -> np.ndarray:
        """Not kept (AttributeError); see :attr:`tail`."""
        raise self._not_kept("h")

    @property
    def y0(self) -> np.ndarray:
        """Not kept (AttributeError); see :attr:`tail`."""
        raise self._not_kept("y0")

    @property
    def F(self) -> np.ndarray:
        """Not kept (AttributeError); see :attr:`tail`."""
        raise self._not_kept("F")

    @property
    def t(self) -> np.ndarray:
        """Not kept (AttributeError): the step boundaries; see :attr:`sample_t`."""
        raise self._not_kept("t (the step boundaries)")

    @property
    def is_general(self) -> bool:
        """False: only built-in models' runs are kept this way."""
        return False

    @property
    def n_dof(self) -> int:
        """The number of degrees of freedom."""
        return int(self.sample_y.shape[1] // 2)

    @property
    def n_steps(self) -> int:
        """The number of accepted steps of the run (not kept: counted)."""
        return int(self.info.get("n_steps", 0))

    @property
    def states(self) -> tuple[str, ...]:
        """The names of the state's components, in order (as :attr:`Trajectory.states`)."""
        n = self.n_dof
        if n == 1:
            return ("x", "v")
        return tuple(f"x{i + 1}" for i in range(n)) + tuple(f"v{i + 1}" for i in range(n))

    @property
    def stops(self) -> tuple[Stop, ...]:
        """The system's rigid stops."""
        return tuple(self.system.stops)

    @property
    def T(self) -> float:
        """The delay T of the system."""
        return float(self.system.delay)

    def state(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """The state at ``t`` where it was kept: shape (2 n,) for a scalar, (m, 2 n) for an array.

        In the :attr:`tail` on either side (as :meth:`Trajectory.state`); at the sample times
        ``sample_t`` (exactly those floats) the right limit. Anywhere else a ValueError.
        """
        if side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        scalar = np.ndim(t) == 0
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if np.any(tt > self.t_end + 1e-12 * max(1.0, abs(self.t_end))):
            raise ValueError(f"t = {tt.max()!r} is after the end of the run ({self.t_end!r})")
        out = np.empty((tt.size, self.sample_y.shape[1]))
        in_tail = tt >= self.tail.t_start
        if np.any(in_tail):
            out[in_tail] = self.tail.state(tt[in_tail], side)
        rest = ~in_tail
        if np.any(rest):
            k = np.clip(np.searchsorted(self.sample_t, tt[rest]), 0, max(0, self.sample_t.size - 1))
            hit = self.sample_t.size > 0 and side == "right"
            found = hit & (self.sample_t[k] == tt[rest]) if hit else np.zeros(k.size, bool)
            if not np.all(found):
                bad = tt[rest][~found][0]
                raise ValueError(
                    f"t = {bad!r} was not kept: this run (keep='events') kept the state at "
                    f"t_start + k sample_dt (sample_dt = {self.sample_dt:g} s, right limits) "
                    f"and on [{self.tail.t_start:.6g}, {self.t_end:.6g}] s; rerun with "
                    "keep='all' for the state at any time"
                )
            out[rest] = self.sample_y[k]
        return out[0] if scalar else out

    def x(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """Displacements at ``t`` where kept (see :meth:`state`): (n,) or (m, n)."""
        return self.state(t, side)[..., : self.n_dof]

    def v(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """Velocities at ``t`` where kept (see :meth:`state`): (n,) or (m, n)."""
        return self.state(t, side)[..., self.n_dof :]

    def delay_difference(self, t: ArrayLike) -> np.ndarray:
        """x(t) - x(t - T) where both were kept (see :meth:`state`)."""
        t = np.asarray(t, dtype=float)
        return self.x(t) - self.x(t - self.T)

    def loop_on(self, t: ArrayLike) -> np.ndarray:
        """Whether the loop was on at times ``t`` (bool array)."""
        return Trajectory.loop_on(self, t)  # type: ignore[arg-type]

    def regimes(self) -> tuple[tuple[float, float, str], ...]:
        """The run split into free, contact and stick intervals, as :meth:`Trajectory.regimes`."""
        return Trajectory.regimes(self)  # type: ignore[arg-type]

    def modes(self) -> tuple[tuple[float, float, str], ...]:
        """One interval, 'free': a built-in model's run has no named modes."""
        return ((float(self.t_start), float(self.t_end), "free"),)

    def settling_time(self, mu: float | None = None, period: float | None = None) -> Any:
        """The settling time computed during the run (:func:`vibroimpact.analysis.settling_time`).

        Only for the mu it was computed with (``KeepEvents(mu=...)``, default the model's) and
        the delay T; anything else needs the dense record (a ValueError says so).
        """
        st = self.settling
        if st is None:
            raise ValueError(
                "this run computed no settling time (no mu: give KeepEvents(mu=...)) and kept "
                "no dense record to compute one from"
            )
        if (mu is not None and float(mu) != st.mu) or (period is not None and period != self.T):
            raise ValueError(
                f"this run's settling time was computed during the run for mu = {st.mu:g} and "
                f"T = {self.T:g}; for mu = {mu!r}, period = {period!r} run again with "
                "KeepEvents(mu=...) or keep='all'"
            )
        return st

    def grazing(self, tol: float | None = None, velocity: float | None = None) -> Any:
        """Not available: :func:`vibroimpact.analysis.find_grazing` reads the dense record."""
        raise self._not_kept("grazing() (find_grazing scans the dense record)")

    def plot(self, kind: str = "impact_map", ax: Any = None, **kwargs: Any) -> Any:
        """Draw the run's impact map (:func:`vibroimpact.plot.impact_map`: impacts only).

        The figures that sample the dense record ('time', 'phase', 'transient') raise a
        ValueError: draw ``run.tail.plot(kind)`` (the last delay) or the trace.
        """
        if kind != "impact_map":
            raise ValueError(
                f"kind {kind!r} samples the dense record, which this run (keep='events') did "
                "not keep: draw run.tail.plot(kind) (its last delay) or the trace "
                "(run.sample_t, run.sample_y); kind='impact_map' draws the kept impacts"
            )
        from .plot import impact_map

        return impact_map(self, ax=ax, **kwargs)
