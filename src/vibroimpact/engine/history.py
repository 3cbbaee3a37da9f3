"""The dense history of a run: one 7th-order interpolant per accepted step.

Steps end exactly at every impact and kick, so a jump of the velocity is a boundary between two
steps: the step that ends there holds the left limit, the next one the right limit. A lookup
names the side it wants, and ``x'(t - T)`` just before and just after a past impact is exact.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from typing import Any

import numpy as np

from .arith import lincomb_rows
from .tableau import DENSE_POWER

__all__ = ["History", "dense_eval", "OrbitHistory"]


class OrbitHistory:
    """A periodic orbit used as the initial history (to start a run on or near the orbit).

    The orbit's exact flow over the delay before ``t_start`` is tabulated once as interpolants in
    the engine's own dense-output form (:func:`tabulate_orbit`): steps that end at the orbit's
    impacts (so a lookup gets the left or the right limit, as in the engine's own history), each
    a degree-7 polynomial through the exact state at 8 Chebyshev-Lobatto points. Both engines then
    read the same arrays with the same arithmetic (the compiled one prepends them to its history),
    so a run started on an orbit is compiled and bit-identical across the twins; the tabulation
    error is below 1e-13 relative (checked in the tests against the exact flow).

    ``evaluate(t, side)`` gives the state before ``t_start`` (the exact orbit further back than
    the table); ``jumps`` are the orbit's impact times, for the breakpoints they cause.
    """

    def __init__(self, orbit, t_start: float, depth: int, delay: float | None = None):
        self.orbit = orbit
        P = orbit.period
        jumps = []
        for tj in orbit.t:
            n_back = int(np.floor((t_start - tj) / P))
            for r in range(n_back, n_back - depth - 1, -1):
                jumps.append(tj + r * P)
        self.jumps = tuple(sorted(j for j in jumps if j <= t_start))
        T = float(P if delay is None or not delay > 0 else delay)
        self.t0, self.h, self.y0, self.F = tabulate_orbit(orbit, t_start - T, t_start)

    def evaluate(self, t: float, side: int) -> np.ndarray:
        """The state at t before t_start, as :meth:`History.evaluate` (``side`` +1, -1 or 0)."""
        t0 = self.t0
        eps = 4e-15 * max(1.0, abs(t)) if side != 0 else 0.0
        if side >= 0:
            k = bisect_right(t0, t + eps) - 1
        else:
            k = bisect_left(t0, t - eps) - 1
        if k < 0:
            return self.orbit.state(t, side="right" if side >= 0 else "left")[0]
        th = (t - t0[k]) / self.h[k]
        if th > 1.0:
            th = 1.0
        return dense_eval(th, self.y0[k], self.F[k])


def reached_tolerance(t: float, T: float) -> float:
    """How close ahead of t a breakpoint window's start counts as reached (both twins).

    2e-15 max(1, min(|t|, |t - T|)): a breakpoint b = t_k + T dropped as reached at t must be
    one the first stage's lookup at t - T finds on the history's boundary t_k, and that lookup
    counts a time as on a boundary within 4e-15 max(1, |t - T|) (``history.History.evaluate``,
    ``_kernels._segment``): half of it leaves room for the rounding of t_k + T and of t - T.
    With the tolerance taken from |t| (4e-15 |t|, up to 31 ulps beyond the lookup's at
    t = 110 s on the 1-DOF paper run) a breakpoint 4.4e-13 s after an impact was dropped, the
    first stage after the impact read the delayed state from before the jump at t_k, and the
    step was rejected 19 times down to 8.6e-6 s, accepted with an error of ~1e-10 s in the
    impact times that followed.
    """
    return 2e-15 * max(1.0, min(abs(t), abs(t - T)))


def initial_breakpoints(
    initial: Any, t_start: float, T: float, depth: int, delayed: bool
) -> list[float]:
    """The breakpoints tj + j T that the jumps tj of an initial history cause.

    j = 1 .. depth, after t_start; empty without a delay loop or without jumps. Both engines use
    this list. A breakpoint within :func:`reached_tolerance` ahead of t_start is left out, as
    ``next_stop`` would drop it there: the first stage's lookup at t_start - T finds its jump
    on the history's boundary; one further ahead is kept, so the run steps to it.
    """
    if not delayed:
        return []
    eps = reached_tolerance(t_start, T)
    return [
        tj + j * T
        for tj in getattr(initial, "jumps", ())
        for j in range(1, depth + 1)
        if tj + j * T > t_start + eps
    ]


#: Chebyshev-Lobatto points on [0, 1]: the interpolation nodes of :func:`tabulate_orbit`
_NODES = 0.5 * (1.0 - np.cos(np.pi * np.arange(DENSE_POWER + 1) / DENSE_POWER))


def tabulate_orbit(
    orbit: Any, t_from: float, t_to: float, steps_per_period: int = 64
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The orbit's exact flow on [t_from, t_to] as dense-output steps ``(t0, h, y0, F)``.

    Step boundaries: every impact of the orbit in (t_from, t_to), and at most
    ``period / steps_per_period`` apart. On each step the polynomial of degree 7 through the exact
    state at the 8 Chebyshev-Lobatto points of [0, 1] is written in :func:`dense_eval`'s nested
    form (``y0`` is the exact state at the start, the right limit at an impact; the value at
    theta = 1 is the left limit at the step's end). For the paper's orbits (period ~2.2 s) the
    interpolation error is ~1e-15 relative at 64 steps per period.
    """
    P = orbit.period
    t_from, t_to = float(t_from), float(t_to)
    cuts = [t_from, t_to]
    n0 = int(np.floor((t_from - orbit.t[0]) / P)) - 1
    n1 = int(np.ceil((t_to - orbit.t[0]) / P)) + 1
    for r in range(n0, n1 + 1):
        for tj in orbit.t:
            tt = float(tj + r * P)
            if t_from < tt < t_to:
                cuts.append(tt)
    cuts = np.unique(np.array(cuts))
    h_max = P / steps_per_period
    bounds = [cuts[0]]
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        m = max(1, int(np.ceil((b - a) / h_max * (1.0 - 1e-12))))
        bounds.extend(a + (b - a) * np.arange(1, m) / m)
        bounds.append(b)
    bounds = np.array(bounds)
    t0 = bounds[:-1]
    h = np.diff(bounds)
    dim = 2 * orbit.system.n_dof
    # y(theta) - y0 has no constant term, and neither has the F part of the nested form
    # (POWER_MATRIX maps y0 to c0 alone): solve for c1..c7 at the 7 nodes after 0, then for F
    V = np.vander(_NODES[1:], DENSE_POWER + 1, increasing=True)[:, 1:]
    P1 = POWER_MATRIX[1:, 1:]
    y0 = np.empty((t0.size, dim))
    F = np.empty((t0.size, DENSE_POWER, dim))
    for i in range(t0.size):
        tt = t0[i] + h[i] * _NODES
        Y = np.empty((_NODES.size, dim))
        Y[:-1] = orbit.state(tt[:-1], side="right")
        Y[-1] = orbit.state(tt[-1:], side="left")[0]
        coef = np.linalg.solve(V, Y[1:] - Y[0])  # power coefficients c1..c7 in theta
        y0[i] = Y[0]
        F[i] = np.linalg.solve(P1, coef)
    for a in (t0, h, y0, F):
        a.setflags(write=False)
    return t0, h, y0, F


def dense_eval(theta: float | np.ndarray, y0: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Evaluate the DOP853 interpolant of one step, or of one step per point.

    The nested form ``y0 + th (F0 + (1 - th) (F1 + th (F2 + ...)))``, evaluated from the inside
    out; the one Python evaluation (the kernels' ``dense_eval`` is its numba twin, the same
    operations in the same order).

    Parameters
    ----------
    theta : float or ndarray, shape (m,)
        Position in the step, in [0, 1].
    y0 : ndarray, shape (dim,) or (m, dim)
        The state at the step's start (one row per point for ``F`` of shape (m, 7, dim)).
    F : ndarray, shape (7, dim) or (m, 7, dim)
        The dense-output coefficients.

    Returns
    -------
    ndarray, shape (dim,) or (m, dim)
        The state at ``theta``.
    """
    th = np.asarray(theta, dtype=float)
    if th.ndim == 0:
        y = np.zeros_like(y0)
    else:
        th = th[:, None]
        y = np.zeros((th.shape[0], y0.shape[-1]))
    for i in range(DENSE_POWER - 1, -1, -1):
        y = y + F[..., i, :]
        if (DENSE_POWER - 1 - i) % 2 == 0:
            y = y * th
        else:
            y = y * (1.0 - th)
    return y + y0


class History:
    """Growable store of step interpolants, with a constant initial history before ``t_start``.

    Parameters
    ----------
    dim : int
        Size of the state (2 n_dof).
    t_start : float
        Time at which the integration starts.
    y_hist : ndarray, shape (dim,)
        The state for t < t_start (and at t_start from the left).
    """

    def __init__(
        self, dim: int, t_start: float, y_hist: np.ndarray, capacity: int = 1024, initial=None
    ):
        self.dim = dim
        self.t_start = float(t_start)
        self.y_hist = np.array(y_hist, dtype=float)
        self.initial = initial  # an object with evaluate(t, side), or None: constant y_hist
        self._t0: list[float] = []
        self._cap = capacity
        self.n = 0
        self.h = np.empty(capacity)
        self.y0 = np.empty((capacity, dim))
        self.F = np.empty((capacity, DENSE_POWER, dim))

    def append(self, t0: float, h: float, y0: np.ndarray, F: np.ndarray) -> None:
        """Store the step [t0, t0 + h] with its interpolant (y0, F)."""
        if self.n == self._cap:
            self._cap *= 2
            self.h = np.resize(self.h, self._cap)
            self.y0 = np.resize(self.y0, (self._cap, self.dim))
            self.F = np.resize(self.F, (self._cap, DENSE_POWER, self.dim))
        self._t0.append(t0)
        self.h[self.n] = h
        self.y0[self.n] = y0
        self.F[self.n] = F
        self.n += 1

    @property
    def t0(self) -> np.ndarray:
        """The steps' start times."""
        return np.asarray(self._t0)

    @property
    def t_last(self) -> float:
        """The end of the last step stored (t_start before the first)."""
        if self.n == 0:
            return self.t_start
        return self._t0[-1] + self.h[self.n - 1]

    def segment(self, t: float, side: int) -> int:
        """Index of the step holding time ``t`` (-1: the initial history).

        ``side`` = +1 asks for the right limit at a step boundary, -1 for the left one. Times that
        lie within a few ulps of a boundary count as on it, so ``t_jump + T - T`` still finds the
        intended side of the jump. ``side`` = 0 (a step's interior stages, which lie strictly
        inside the step) takes the step that holds ``t`` itself, with no tolerance.
        """
        t0 = self._t0
        eps = 4e-15 * max(1.0, abs(t)) if side != 0 else 0.0
        if side >= 0:
            k = bisect_right(t0, t + eps) - 1
        else:
            k = bisect_left(t0, t - eps) - 1
        return k

    def evaluate(self, t: float, side: int = 1) -> np.ndarray:
        """The state at time ``t`` (scalar), shape (dim,)."""
        k = self.segment(t, side)
        if k < 0:
            if self.initial is not None:
                return self.initial.evaluate(t, side)
            return self.y_hist.copy()
        th = (t - self._t0[k]) / self.h[k]
        if th > 1.0:
            th = 1.0  # within eps of the end of the last step
        return dense_eval(th, self.y0[k], self.F[k])

    def evaluate_many(self, t: np.ndarray, side: int = 1) -> np.ndarray:
        """The state at the times ``t`` (m,), shape (m, dim)."""
        t = np.asarray(t, dtype=float)
        out = np.empty((t.size, self.dim))
        if t.size == 0:
            return out
        t0 = self.t0
        eps = 4e-15 * np.maximum(1.0, np.abs(t))
        if side > 0:
            k = np.searchsorted(t0, t + eps, side="right") - 1
        else:
            k = np.searchsorted(t0, t - eps, side="left") - 1
        before = k < 0
        if self.initial is not None:
            for i in np.nonzero(before)[0]:
                out[i] = self.initial.evaluate(float(t[i]), side)
        else:
            out[before] = self.y_hist
        for seg in np.unique(k[~before]):
            sel = k == seg
            th = np.clip((t[sel] - t0[seg]) / self.h[seg], 0.0, 1.0)
            out[sel] = dense_eval(th, self.y0[seg], self.F[seg])
        return out

    def freeze(self) -> dict[str, np.ndarray]:
        """Trimmed copies of the arrays, for the Trajectory."""
        n = self.n
        arrays = {
            "t0": np.asarray(self._t0, dtype=float),
            "h": self.h[:n].copy(),
            "y0": self.y0[:n].copy(),
            "F": self.F[:n].copy(),
        }
        for a in arrays.values():
            a.setflags(write=False)
        return arrays


def _power_matrix() -> np.ndarray:
    """P (8, 8) with power-basis coefficients c = P @ [y0, F0, .., F6] of the interpolant.

    The interpolant is linear in (y0, F), so applying :func:`dense_eval`'s nested form to unit
    vectors, sampled at 8 points and solved against the Vandermonde matrix, gives the map.
    """
    m = DENSE_POWER + 1
    theta = np.linspace(0.0, 1.0, m)
    V = np.vander(theta, m, increasing=True)
    P = np.empty((m, m))
    for j in range(m):
        y0 = np.zeros(1)
        F = np.zeros((DENSE_POWER, 1))
        if j == 0:
            y0[0] = 1.0
        else:
            F[j - 1, 0] = 1.0
        P[:, j] = np.linalg.solve(V, dense_eval(theta, y0, F)[:, 0])
    return P


POWER_MATRIX = _power_matrix()
POWER_MATRIX.setflags(write=False)


def power_coefficients(y0: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Ascending power-basis coefficients in theta of each state component, shape (8, dim)."""
    return lincomb_rows(POWER_MATRIX, np.vstack([y0[None, :], F]))
