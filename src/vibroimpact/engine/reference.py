"""A slow, obvious reference integrator: the test oracle for the fast engine.

It solves the model of :class:`~vibroimpact.models.LinearSystem` (eq. (1) and eqs. (18)-(19) of
the paper, without friction) in first-order form y = (x, v):

    M v' = f_cos cos(omega t) + f_sin sin(omega t) - C v - K x
           + G_x [x(t) - x(t - T)] + G_v [v(t) - v(t - T)],

with Newton restitution v[dof] -> -R v[dof] at every stop. It shares no code with the fast
engine: every smooth piece is one call of :func:`scipy.integrate.solve_ivp`, the delay is handled
by the method of steps on the stored dense outputs, and impacts are terminal events.

Design (why it can be trusted):

* **Method of steps.** Each ``solve_ivp`` call covers an interval [a, b] with b - a <= T, so the
  delayed time t - T always lies in already stored segments.
* **Breakpoints.** Every jump time t_j (t = 0 and every impact) adds the breakpoints t_j + m T,
  m = 1 .. ``breakpoint_depth``; calls end exactly there. So the delayed window [a - T, b - T] of
  a call never has a jump inside it, and the high-order method never steps over a kink of the
  delayed terms.
* **Left and right limits.** The segment that ends at an impact holds the left limit, the next
  segment the right limit. Each call picks, once, the stored segments that overlap the *interior*
  of its delayed window (overlap larger than a round-off tolerance) and evaluates the history only
  in those, with the delayed time clamped into the window. So a call that starts at t_j + T reads
  the right limit at t_j even if t_j + T - T rounds to slightly below t_j. Jumps closer together
  than the tolerance are resolved by the call's interval, not by floating comparisons.
* **Events.** A stop's gap ``side * (position - x[dof])`` crossing zero downwards ends the call.
  At a restart the gap is exactly 0 (x[dof] is set to the stop position), so the event function
  reports +1 at the call's start time and the restart cannot re-trigger itself. The impact time is
  re-located by :func:`scipy.optimize.brentq` on the step's dense output (``xtol=1e-14``); when the
  step starts at the stop, the bracket starts at the apex of the flight (the zero of the gap's
  rate), so a flight shorter than one step is still found.
* **max_step.** Events are only seen as sign changes between step ends, so a step must not carry
  the mass into the stop and out again. The default ``max_step`` is the smallest of T/4, 1/16 of
  the excitation period and 1/16 of the shortest natural period of M^-1 K.

Chatter (impacts accumulating in finite time) and sticking are not resolved: the run raises
:class:`~vibroimpact.errors.SimulationError`. Friction is not supported.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import ParameterError, SimulationError, check_int, check_real, check_state_vector
from ..models.system import LinearSystem, Stop

__all__ = ["ReferenceResult", "reference_simulate"]

_METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")


def _time_tol(t: float) -> float:
    """Two times closer than this are the same event time (round-off of t_j + T - T)."""
    return 1e-12 * max(1.0, abs(t))


@dataclass(frozen=True)
class _Segment:
    """A smooth piece of the solution on [t0, t1]; ``fun(t)`` returns the state, shape (2n,)."""

    t0: float
    t1: float
    fun: Callable[[float], np.ndarray]

    def __call__(self, t):
        return self.fun(t)


def _constant(y: np.ndarray) -> Callable:
    y = np.array(y, dtype=float)

    def fun(t):
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return y.copy()
        return np.repeat(y[:, None], t.shape[0], axis=1)

    return fun


@dataclass(frozen=True)
class ReferenceResult:
    """Result of :func:`reference_simulate`.

    Attributes
    ----------
    impact_times : ndarray, shape (n_impacts,)
    impact_dof : ndarray of int, shape (n_impacts,)
        The DOF that hit a stop.
    impact_stop : ndarray of int, shape (n_impacts,)
        Index of the stop in ``system.stops``.
    v_minus : ndarray, shape (n_impacts,)
        Velocity just before the impact, ``side * v[dof]``: > 0 for a mass moving into the stop.
    v_plus : ndarray, shape (n_impacts,)
        Velocity just after, same sign convention: ``v_plus = -R v_minus``.
    t_end : float
        End of the run.
    n_dof : int
    """

    impact_times: np.ndarray
    impact_dof: np.ndarray
    impact_stop: np.ndarray
    v_minus: np.ndarray
    v_plus: np.ndarray
    t_end: float
    n_dof: int
    _segments: tuple[_Segment, ...] = field(repr=False, compare=False)

    @property
    def n_impacts(self) -> int:
        """The number of impacts."""
        return int(self.impact_times.shape[0])

    def evaluate(self, t: ArrayLike, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """Displacements and velocities at the times ``t`` from the stored dense outputs.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Times in (-inf, t_end]; for t < 0 the initial history (x0, v0) is returned.
        side : {"right", "left"}
            At an exact impact time, the limit from the right (after the impact) or from the
            left (before it). Elsewhere both give the same values.

        Returns
        -------
        x, v : ndarray, shape (m, n_dof)
        """
        if side not in ("left", "right"):
            raise ParameterError("side", side, 'must be "left" or "right"')
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        if ts.ndim != 1 or not np.all(np.isfinite(ts)):
            raise ParameterError("t", t, "must be finite times, a scalar or a 1-D array")
        if ts.size and ts.max() > self.t_end + _time_tol(self.t_end):
            raise ParameterError("t", float(ts.max()), f"must be <= t_end = {self.t_end:g}")
        segs = self._segments
        t0s = np.array([s.t0 for s in segs])
        t1s = np.array([s.t1 for s in segs])
        if side == "right":
            idx = np.searchsorted(t0s, ts, side="right") - 1
        else:
            idx = np.searchsorted(t1s, ts, side="left")
        idx = np.clip(idx, 0, len(segs) - 1)
        n = self.n_dof
        y = np.empty((ts.shape[0], 2 * n))
        for i in np.unique(idx):
            mask = idx == i
            y[mask] = np.asarray(segs[i](ts[mask])).T
        return y[:, :n], y[:, n:]


def _default_max_step(system: LinearSystem) -> float:
    h = system.delay / 4.0
    h = min(h, system.period / 16.0)
    lam = np.linalg.eigvals(np.linalg.solve(system.M, system.K))
    wmax = float(np.sqrt(np.max(np.abs(lam))))
    if wmax > 0:
        h = min(h, 2.0 * math.pi / wmax / 16.0)
    return h


def _locate_impact(interp, st: Stop, n: int) -> float:
    """Impact time inside the step covered by ``interp`` (a DenseOutput), by brentq."""
    ta, tb = interp.t_min, interp.t_max

    def gap(t):
        return st.side * (st.position - interp(t)[st.dof])

    def rate(t):  # d gap / dt
        return -st.side * interp(t)[n + st.dof]

    ga, gb = gap(ta), gap(tb)
    if gb > 0.0:
        # the interpolant ends (round-off) just admissible: the crossing is at the step end
        return tb
    if ga > 0.0:
        return brentq(gap, ta, tb, xtol=1e-14)
    # the step starts at the stop: bracket from the apex of the flight
    if rate(ta) <= 0.0 or rate(tb) >= 0.0:
        raise SimulationError(
            f"the mass stays at stop x[{st.dof}] = {st.position:g} at t = {ta:.15g} "
            "(sticking or chatter); the reference integrator does not resolve it"
        )
    t_apex = brentq(rate, ta, tb, xtol=1e-15)
    if gap(t_apex) <= 0.0:
        raise SimulationError(
            f"flight after the impact at t = {ta:.15g} too short to resolve (chatter)"
        )
    return brentq(gap, t_apex, tb, xtol=1e-14)


def reference_simulate(
    system: LinearSystem,
    t_end: float,
    *,
    x0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
    breakpoint_depth: int = 3,
    loop_on: bool = True,
    max_step: float | None = None,
    max_impacts: int = 100_000,
) -> ReferenceResult:
    """Integrate ``system`` on [0, t_end] with scipy's ``solve_ivp`` (the test oracle).

    Parameters
    ----------
    system : LinearSystem
        Any model's ``.system()``; friction elements with f > 0 are not supported.
    t_end : float
        End time, > 0.
    x0, v0 : array_like, shape (n_dof,), optional
        State at t = 0 (default zeros); the history for t < 0 is this constant state.
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    method : str
        A ``solve_ivp`` method.
    breakpoint_depth : int
        Calls end at t_j + m T, m = 1 .. breakpoint_depth, for every jump time t_j (t = 0 and
        the impacts).
    loop_on : bool
        Include the delay loop G_x, G_v.
    max_step : float, optional
        Largest step of ``solve_ivp``; default min(T/4, period/16, natural period/16), so that no
        step carries the mass into a stop and out again.
    max_impacts : int
        Raise SimulationError after this many impacts.

    Returns
    -------
    ReferenceResult

    Examples
    --------
    >>> from vibroimpact.models import OneDOF
    >>> r = reference_simulate(OneDOF(omega_ratio=0.99).system(), 10.0)
    >>> bool(r.n_impacts > 0 and abs(r.v_plus[0] + 0.65 * r.v_minus[0]) < 1e-12)
    True
    """
    max_step = _check_arguments(
        system, t_end, rtol, atol, method, breakpoint_depth, loop_on, max_step, max_impacts
    )
    n = system.n_dof
    x_init = check_state_vector("x0", x0, n)
    v_init = check_state_vector("v0", v0, n)
    system.check_state(x_init)
    run = _ReferenceRun(
        system,
        np.concatenate([x_init, v_init]),
        rtol=float(rtol),
        atol=float(atol),
        method=method,
        depth=int(breakpoint_depth),
        use_loop=loop_on and system.has_loop,
        max_step=max_step,
        max_impacts=int(max_impacts),
    )
    return run.run(float(t_end))


def _check_arguments(
    system: LinearSystem,
    t_end: float,
    rtol: float,
    atol: float,
    method: str,
    breakpoint_depth: int,
    loop_on: bool,
    max_step: float | None,
    max_impacts: int,
) -> float:
    """Validate :func:`reference_simulate`'s arguments; returns the max_step to use."""
    if not isinstance(system, LinearSystem):
        raise ParameterError("system", type(system).__name__, "must be a LinearSystem")
    if any(el.f != 0.0 for el in system.friction):
        raise NotImplementedError("reference_simulate does not support friction elements")
    check_real("t_end", t_end, gt=0.0)
    check_real("rtol", rtol, gt=0.0, lt=1.0)
    check_real("atol", atol, gt=0.0)
    if method not in _METHODS:
        raise ParameterError("method", method, "must be one of " + ", ".join(_METHODS))
    check_int("breakpoint_depth", breakpoint_depth, ge=0)
    check_int("max_impacts", max_impacts, ge=0)
    if not isinstance(loop_on, bool):
        raise ParameterError("loop_on", loop_on, "must be True or False")
    if max_step is None:
        max_step = _default_max_step(system)
    else:
        max_step = check_real("max_step", max_step, gt=0.0)
    return min(max_step, system.delay / 4.0)


def _frozen(a: list, dtype: type = float) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


class _ReferenceRun:
    """One run of :func:`reference_simulate`: the stored segments, impacts and breakpoints."""

    def __init__(
        self,
        system: LinearSystem,
        y_init: np.ndarray,
        *,
        rtol: float,
        atol: float,
        method: str,
        depth: int,
        use_loop: bool,
        max_step: float,
        max_impacts: int,
    ) -> None:
        self.system = system
        self.n = n = system.n_dof
        self.y_init = y_init
        self.rtol, self.atol, self.method, self.max_step = rtol, atol, method, max_step
        self.depth = depth
        self.use_loop = use_loop
        self.max_impacts = max_impacts
        self.T = system.delay
        M = system.M
        Gx = system.G_x if use_loop else np.zeros((n, n))
        Gv = system.G_v if use_loop else np.zeros((n, n))
        self.Ax = np.linalg.solve(M, Gx - system.K)
        self.Av = np.linalg.solve(M, Gv - system.C)
        self.Dx = np.linalg.solve(M, -Gx)
        self.Dv = np.linalg.solve(M, -Gv)
        self.fc = np.linalg.solve(M, system.f_cos)
        self.fs = np.linalg.solve(M, system.f_sin)
        self.omega = system.omega
        self.segments: list[_Segment] = [_Segment(-math.inf, 0.0, _constant(y_init))]
        self.seg_t1: list[float] = [0.0]  # the t1 of each segment (segments are contiguous)
        self.breakpoints: list[float] = []
        self.impacts: list[tuple[float, int, int, float, float]] = []

    def delayed_lookup(self, a: float, b: float) -> Callable[[float], np.ndarray]:
        """History y(s) for s in the window [a - T, b - T] of the call on [a, b]."""
        segments, seg_t1 = self.segments, self.seg_t1
        wlo, whi = a - self.T, b - self.T
        tol = _time_tol(b)
        if whi - wlo > 2.0 * tol:
            lo, hi = wlo + tol, whi - tol
            # segments whose interior overlaps (lo, hi): t1 > lo and t0 < hi
            i0 = bisect_left(seg_t1, lo)
            cands = [sg for sg in segments[i0:] if sg.t0 < hi and sg.t1 > lo]
        else:
            mid = 0.5 * (wlo + whi)
            i0 = min(bisect_left(seg_t1, mid), len(segments) - 1)
            cands = [segments[i0]]
        if not cands:  # cannot happen: the window lies in the stored past
            raise SimulationError(f"no stored history for the window [{wlo:g}, {whi:g}]")
        t1s = [sg.t1 for sg in cands]
        last = len(cands) - 1

        def hist(s: float) -> np.ndarray:
            s = min(max(s, wlo), whi)
            return cands[min(bisect_left(t1s, s), last)](s)

        return hist

    def make_rhs(self, hist: Callable | None) -> Callable:
        """The right-hand side of one call (``hist``: the delayed state, None without loop)."""
        n, T, omega = self.n, self.T, self.omega
        Ax, Av, Dx, Dv, fc, fs = self.Ax, self.Av, self.Dx, self.Dv, self.fc, self.fs
        if hist is None:

            def rhs(t, y):
                x, v = y[:n], y[n:]
                a = Ax @ x + Av @ v + fc * math.cos(omega * t) + fs * math.sin(omega * t)
                return np.concatenate([v, a])

        else:

            def rhs(t, y):
                x, v = y[:n], y[n:]
                yd = hist(t - T)
                a = (
                    Ax @ x
                    + Av @ v
                    + Dx @ yd[:n]
                    + Dv @ yd[n:]
                    + fc * math.cos(omega * t)
                    + fs * math.sin(omega * t)
                )
                return np.concatenate([v, a])

        return rhs

    def make_events(self, t_start: float) -> list[Callable]:
        """One terminal event per stop: its gap crossing zero downwards."""
        events = []
        for st in self.system.stops:

            def ev(t, y, st=st):
                if t == t_start:
                    # at a restart the gap is exactly 0: report "admissible" so it cannot fire
                    return 1.0
                return st.side * (st.position - y[st.dof])

            ev.terminal = True
            ev.direction = -1.0
            events.append(ev)
        return events

    def add_jump(self, tj: float) -> None:
        """The breakpoints tj + m T, m = 1 .. depth."""
        for m in range(1, self.depth + 1):
            heapq.heappush(self.breakpoints, tj + m * self.T)

    def apply_impact(self, t: float, y: np.ndarray, j: int) -> np.ndarray:
        """Newton's law at stop j; the impact recorded, its breakpoints scheduled."""
        st = self.system.stops[j]
        n = self.n
        if len(self.impacts) >= self.max_impacts:
            raise SimulationError(
                f"more than max_impacts = {self.max_impacts} impacts by t = {t:g}"
            )
        vm = st.side * y[n + st.dof]
        y = y.copy()
        y[st.dof] = st.position
        y[n + st.dof] = -st.R * y[n + st.dof]
        self.impacts.append((t, st.dof, j, float(vm), float(st.side * y[n + st.dof])))
        self.add_jump(t)
        return y

    def store(self, seg: _Segment) -> None:
        self.segments.append(seg)
        self.seg_t1.append(seg.t1)

    def call_end(self, t: float, t_end: float) -> float:
        """The end of the call from t: t_end, t + T or the next breakpoint, whichever first."""
        tol = _time_tol(t)
        while self.breakpoints and self.breakpoints[0] <= t + tol:
            heapq.heappop(self.breakpoints)
        b = min(t_end, t + self.T)
        if self.breakpoints:
            b = min(b, self.breakpoints[0])
        if t_end - b <= _time_tol(t_end):
            b = t_end
        return b

    def step(self, t: float, y: np.ndarray, b: float) -> tuple[float, np.ndarray]:
        """One solve_ivp call on [t, b], to b or to the first impact; the new (t, y)."""
        stops = self.system.stops
        hist = self.delayed_lookup(t, b) if self.use_loop else None
        sol = solve_ivp(
            self.make_rhs(hist),
            (t, b),
            y,
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            max_step=self.max_step,
            dense_output=True,
            events=self.make_events(t) if stops else None,
        )
        if sol.status == -1:
            raise SimulationError(f"solve_ivp failed on [{t:.15g}, {b:.15g}]: {sol.message}")
        dense = sol.sol
        if sol.status != 1:
            self.store(_Segment(t, b, dense))
            return b, np.asarray(sol.y[:, -1], dtype=float)
        if dense is None or len(sol.t) < 2:
            raise SimulationError(
                f"an impact at the start of the call at t = {t:.15g} (sticking or chatter)"
            )
        interp = dense.interpolants[-1]
        hits = [j for j, te in enumerate(sol.t_events) if len(te) > 0]
        t_imp, j = min((_locate_impact(interp, stops[j], self.n), j) for j in hits)
        if t_imp - t <= _time_tol(t):
            if self.impacts and self.impacts[-1][0] == t:
                raise SimulationError(f"impact located at the restart time t = {t:.15g}")
            # the previous call ended at a breakpoint that is also an impact time (common
            # on a T-periodic orbit): the impact is at the call's start
            return t, self.apply_impact(t, y, j)
        self.store(_Segment(t, t_imp, dense))
        y_left = np.asarray(interp(t_imp), dtype=float)
        return t_imp, self.apply_impact(t_imp, y_left, j)

    def run(self, t_end: float) -> ReferenceResult:
        """Integrate from 0 to t_end, call by call."""
        n = self.n
        t = 0.0
        y = self.y_init.copy()
        self.add_jump(0.0)
        while True:
            # a mass resting exactly at a stop and moving into it (only possible at the start)
            for j, st in enumerate(self.system.stops):
                if st.gap(y[:n]) <= 0.0 and st.side * y[n + st.dof] > 0.0:
                    if not self.impacts or self.impacts[-1][0] != t:
                        y = self.apply_impact(t, y, j)
            if t_end - t <= _time_tol(t):
                if t < t_end:
                    self.store(_Segment(t, t_end, _constant(y)))
                break
            t, y = self.step(t, y, self.call_end(t, t_end))
        cols = list(zip(*self.impacts, strict=True)) if self.impacts else [[]] * 5
        return ReferenceResult(
            impact_times=_frozen(list(cols[0])),
            impact_dof=_frozen(list(cols[1]), int),
            impact_stop=_frozen(list(cols[2]), int),
            v_minus=_frozen(list(cols[3])),
            v_plus=_frozen(list(cols[4])),
            t_end=t_end,
            n_dof=n,
            _segments=tuple(self.segments),
        )
