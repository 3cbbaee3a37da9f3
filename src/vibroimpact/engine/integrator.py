"""The event-driven hybrid delay integrator.

Between events the system is a retarded delay differential equation in the state y = (x, x'),
integrated by the explicit Dormand-Prince 8(5,3) pair with its 7th-order dense output (the
delayed state y(t - T) is read from the dense history). Steps never straddle

* an impact, a kick or a mode change (they are located and the step is cut there),
* a breakpoint t_jump + j T, j = 1 .. ``breakpoint_depth``, where a past jump makes the delayed
  terms non-smooth,

so the method keeps its order. At an impact the step is cut so that the gap is zero to rounding
(Newton iterations on the length of a *real* RK step, not on the interpolant), the velocity
jumps by Newton's law, and the history keeps both sides of the jump.

Modes: a friction element may stick (relative velocity held at zero while the force it must carry
stays within f) and a mass may rest on a stop (after plastic impact or at the end of a chatter
sequence, while the net force presses it there). Constrained accelerations come from the
constraint forces lambda solving (G M^-1 G^T) lambda = -G a_free; release events watch lambda.

Chatter: a sequence of impacts at one stop that has become geometric ends at the impact where
the next bounce would rise less than atol + rtol |s| (:mod:`.chatter`): the mass rests on the
stop from that impact (if pressed there) and the 'chatter' event is dated at the accumulation
point t_inf, recorded once the run passes t_inf (or earlier, at t, if another event at t < t_inf
comes first or the run ends), so the events stay sorted. Sequences that are not geometric (and
all, with ``options.accumulation`` off) end at the first impact slower than
``chatter_velocity``.

Near a vanishing contact force the decisions "rest" and "leave" are taken on rounding noise. A
mass released from a stop (or refused rest there) lies free on it with v = 0; for such a stop a
crossing counts only once the interpolant is deeper than ``ground_tol`` (1e-14 max(1, |s|)),
and then as a touchdown (a plastic re-contact), not as an impact: noise-level dips of the gap
right after a release would otherwise be impacts with v_minus ~ 0, each followed by a rest and
a release at the same instant, without time advancing. An impact with v_minus <= 0 is no impact
(the mass moves away) and is not recorded. As a last guard, a run of events that leaves t
unchanged ends the run with status ``STALLED``. The compiled twin transcribes all of this,
friction and the supervisor included (see :mod:`.compiled` for what still falls back).
"""

from __future__ import annotations

import bisect
import heapq
import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..errors import SimulationError
from ..trajectory import Event, ImpactTable, Status, Trajectory
from . import codes
from . import tableau as tb
from .arith import lincomb, lincomb_rows, matvec, sumsq
from .chatter import accumulation_limit
from .codes import EventKind
from .dynamics import Dynamics, Mode, forcing_phase, pack_model, stage_forcing
from .history import (
    History,
    dense_eval,
    initial_breakpoints,
    power_coefficients,
    reached_tolerance,
)
from .options import Kick, SolverOptions, Supervisor, check_run_arguments

__all__ = ["integrate"]

_A = tb.A
_B = tb.B
_C = tb.C
_D = tb.D
_E3 = tb.E3
_E5 = tb.E5
_NS = tb.N_STAGES
_NX = tb.N_STAGES_EXTENDED
_SIDE = tb.STAGE_SIDE
_SAFETY = tb.SAFETY
_MIN_FACTOR = tb.MIN_FACTOR
_MAX_FACTOR = tb.MAX_FACTOR
_ERR_EXP = tb.ERR_EXP
#: most rejected steps in a row before a run gives up (each shrinks the step at least by
#: _SAFETY, so a step from T down to 1e-14 |t| takes ~330 at most)
MAX_REJECTED_IN_A_ROW = 1000
#: halvings of the impact guess tried for a bracket start clear of the stop (refine_impact)
BRACKET_TRIES = 16
#: a step clipped to a scheduled stop at most this fraction of the proposed length (the
#: slivers between an impact and a breakpoint t_i + j T next to it) is first tried as a
#: :meth:`_Integrator.sliver_step` (``_kernels._SLIVER_FRACTION``, the same value)
SLIVER_FRACTION = 1e-3
#: the sliver step is kept if its error estimate is at most this (``_kernels._SLIVER_ERROR``):
#: it estimates the error of the embedded second-order solution, and the step keeps the
#: third-order one, so its error stays far below the 1 that the DOP853 steps are allowed
SLIVER_ERROR = 1e-2


def _t_min(t: float) -> float:
    """The shortest step at time t: below it a step is lost in the rounding of t (45 ulps)."""
    return 1e-14 * max(1.0, abs(t))


def _finite(y: np.ndarray, F: np.ndarray) -> bool:
    """Whether a step's end state and interpolant are finite.

    An accepted step may have overflowed: with an infinite state the error scale is infinite
    and the error estimate zero.
    """
    return bool(np.all(np.isfinite(y)) and np.all(np.isfinite(F)))


def largest_step(system: Any, options: SolverOptions, delayed: bool) -> float:
    """The largest step of a run (both twins): max_step, the delay T, a quarter period.

    Nothing depends on t_end: a run is a prefix of any longer run. A quarter of the excitation
    period at most: where the tolerances are looser than the motion itself the error estimate
    no longer limits the step, and interpolants over longer steps dipped into a stop the mass
    lies on, touching down every microsecond without advancing.
    """
    period = 2.0 * math.pi / system.omega
    h_max = min(options.max_step or math.inf, system.delay if delayed else math.inf)
    return min(h_max, period / 4.0)


def _interpolant_weight_bound(n: int = 4096) -> float:
    """Max over theta in [0, 1] of sum_s |w_s(theta)|, the interpolant's weights of the stages.

    The dense output is y0 + h sum_s w_s(theta) K_s (``F`` as ``_Integrator.dense`` builds it,
    evaluated as ``history.dense_eval`` nests it), so a stage's error reaches the interpolant
    through at most this sum. Taken on n + 1 points of [0, 1] and raised by half a grid
    spacing times a bound on the derivative's sum (the same sums of the derivative weights on
    the grid, times 2): the sampled maximum of a piecewise polynomial is a lower bound, the
    margin makes it an upper one for these degree-7 weights (their derivatives vary by far
    less than a factor 2 over a spacing of 1 / 4096).
    """
    stages = tb.N_STAGES_EXTENDED
    eye = np.eye(stages)
    b = np.zeros(stages)
    b[: tb.N_STAGES] = tb.B
    rows = [b, eye[0] - b, 2.0 * b - (eye[tb.N_STAGES] + eye[0])]
    rows += [tb.D[r] for r in range(tb.D.shape[0])]
    th = np.linspace(0.0, 1.0, n + 1)[:, None]
    w = np.zeros((n + 1, stages))
    dw = np.zeros((n + 1, stages))
    for i in range(len(rows) - 1, -1, -1):  # acc = (acc + F_i) * (theta or 1 - theta)
        acc = w + rows[i]
        if (len(rows) - 1 - i) % 2 == 0:
            w, dw = acc * th, dw * th + acc
        else:
            w, dw = acc * (1.0 - th), dw * (1.0 - th) - acc
    slope = float(np.abs(dw).sum(1).max())
    return float(np.abs(w).sum(1).max()) + 2.0 * slope * 0.5 / n


#: a bound on the stage weights' sums of |coefficient| (B, E5, E3 and the interpolant's weights
#: at any theta): how much of a stage's error reaches the step's end state, its error estimate
#: and its interpolant (:func:`_interpolant_weight_bound`: ~20.9, the largest of the four; the
#: rows of D one by one sum to up to 1363, but the interpolant nests them with factors theta
#: and 1 - theta, and their large coefficients cancel)
_WEIGHT_BOUND = float(
    max(np.abs(tb.B).sum(), np.abs(tb.E5).sum(), np.abs(tb.E3).sum(), _interpolant_weight_bound())
)


def breakpoint_tables(MD: np.ndarray, h_max: float, options: SolverOptions) -> np.ndarray:
    """Which breakpoints t_i + j T an impact's jump dy schedules, and how far a step may miss them.

    A jump dy of the state at t_i makes y^(j) jump at t_i + j T by G^j dy, the higher derivatives
    there by at most that times a^m (a the instantaneous coupling); g and a are their row-sum
    norms (a >= 1 for x' = v), dy the max norm, h the largest step ``h_max``, and E = e^(a h).
    Row 0, the thresholds ``tau[j - 1]``: j is scheduled while dy > tau, i.e. while the error of
    a step of length h straddling the jump, at most dy (g h)^j E / j!, exceeds atol / 100 (a
    skipped one adds at most 1 % of the smallest error the step control allows, once per
    breakpoint). Row 1, ``P[j - 1]``: a step boundary delta from a scheduled one (j >= 2)
    leaves y' a non-smooth part only on the delta between them (measured from the smooth
    continuation of the solution on the step's side of the breakpoint). y^(j + m) jumps there
    by at most C(j + m, m) dy g^j a^m (the paths through j delays and m instantaneous
    couplings; the same count makes the threshold's sum exactly e^(a h)), so that part is at
    most dy g^j e^(a delta) (1 + a delta / j) delta^(j - 1) / (j - 1)!, an error of at most
    h Lambda times that in the step (Lambda: :data:`_WEIGHT_BOUND`), below atol / 100 for
    delta^(j - 1) e^(a delta) (1 + a delta / j) <= P / dy, P = atol / 100 (j - 1)! /
    (h Lambda g^j) (:func:`window_width`). Row 2: a. j = 1 (a jump of y' there) gets no
    width: a stage on the wrong side of it is an error of order h dy g whatever delta.

    With ``options.adaptive_breakpoints`` False, or where E or g^j overflow: tau = -inf and
    P = 0 (every j, exactly); None (the default) is on here: the built-in models' coupling
    norms bound the windows.

    Parameters
    ----------
    MD : ndarray
        The model matrix [MC | MK | MGx | MGv | fc | fs] (:func:`.dynamics.pack_model`).
    h_max : float
        The largest step (:func:`largest_step`).
    options : SolverOptions
        ``atol``, ``breakpoint_depth`` and ``adaptive_breakpoints``.

    Returns
    -------
    ndarray
        (3, breakpoint_depth): tau (nondecreasing), P and a; the same array for both twins.
    """
    depth = options.breakpoint_depth
    out = np.zeros((3, depth))
    if options.adaptive_breakpoints is False:
        out[0] = -math.inf
        return out
    n = MD.shape[0]
    g = max(float(np.sum(np.abs(MD[i, 2 * n : 4 * n]))) for i in range(n))
    a = max(1.0, max(float(np.sum(np.abs(MD[i, : 2 * n]))) for i in range(n)))
    tol = 0.01 * options.atol
    try:
        e = math.exp(a * h_max)
        bound = e
        for j in range(1, depth + 1):
            bound = bound * (g * h_max) / j  # (g h)^j E / j!
            out[0, j - 1] = tol / bound if bound > 0.0 else math.inf
            slope = h_max * _WEIGHT_BOUND * g**j / math.factorial(j - 1)
            out[1, j - 1] = tol / slope if slope > 0.0 and j >= 2 else 0.0
            out[2, j - 1] = a
    except OverflowError:
        # E or g^j beyond the floats (h_max a quarter of a long period without a delay loop,
        # or a stiff system): nothing bounds the windows, so every j is scheduled exactly
        out[0] = -math.inf
        out[1] = 0.0
    return out


def window_width(j: int, dy: float, tables: np.ndarray, h_max: float) -> float:
    """How far from t_i + j T a step boundary may be for an impact's jump dy (both twins).

    A delta with delta^(j - 1) e^(a delta) (1 + a delta / j) <= P / dy
    (:func:`breakpoint_tables`): first w0, the largest delta with delta^(j - 1) <= P / dy
    (P / dy for j = 2, for j >= 3 the (j - 1)-th root of min(P / dy, 1): ``x ** (1 / (j - 1))``,
    the power the step factor ``err ** ERR_EXP`` also takes in both twins: the same libm
    ``pow``, the same bits), at most h_max / 2; then w = w0 e^(-a w0) / (1 + a w0), which keeps
    the bound (for w <= w0 the two factors at w are at most their values at w0) and is w0 to
    a relative 2 a w0 (the windows are 1e-11 .. 1e-4 s, a ~ 10); 0 for j = 1 or P = 0. Not
    the square root for every j >= 3, also a lower bound where x < 1: it makes the windows of
    j >= 4 tens to hundreds of times narrower than the bound allows, and on the 2-DOF paper
    run the breakpoints of the last impacts, 1e-7 .. 1e-4 s after the next impact, then each
    take a step of their own.
    """
    p = tables[1, j - 1]
    if j == 1 or p == 0.0:
        return 0.0
    x = p / dy
    w = x if j == 2 else min(x, 1.0) ** (1.0 / (j - 1))
    w = min(w, 0.5 * h_max)
    a = tables[2, j - 1]
    return w * math.exp(-a * w) / (1.0 + a * w)


def jump_size(y_before: np.ndarray, y_after: np.ndarray) -> float:
    """max_c |y_after[c] - y_before[c]|, in the kernel's order (a NaN component is skipped)."""
    dy = 0.0
    for c in range(y_before.shape[0]):
        v = abs(float(y_after[c]) - float(y_before[c]))
        if v > dy:
            dy = v
    return dy


def jump_depth(dy: float, tau: np.ndarray) -> int:
    """How many breakpoints t_i + j T a jump dy schedules (row 0 of :func:`breakpoint_tables`)."""
    d = 0
    while d < tau.shape[0] and dy > tau[d]:
        d += 1
    return d


def jump_windows(
    t: float, dy: float, T: float, depth: int, tables: np.ndarray, h_max: float
) -> list[tuple[float, float]]:
    """The windows (end, start) of the breakpoints t + j T that a jump dy at t schedules.

    As ``_Integrator.add_jump`` pushes them: an impact's jump dy (finite) schedules j = 1 ..
    :func:`jump_depth`, each with :func:`window_width`; ``dy = inf`` is a jump of no bounded
    size (the start, a kick): j = 1 .. ``depth``, each exactly (end = start = t + j T).
    """
    exact = dy == math.inf
    d = depth if exact else jump_depth(dy, tables[0])
    out = []
    for j in range(1, d + 1):
        b = t + j * T
        w = 0.0 if exact else window_width(j, dy, tables, h_max)
        out.append((b + w, b - w))
    return out


def start_windows(
    initial: Any, t_start: float, T: float, depth: int, delayed: bool
) -> tuple[float, list[tuple[float, float]]]:
    """The breakpoint windows a run schedules at its start, for both twins.

    Returns ``(dy0, windows)``: the jump of the start (``inf``: j = 1 .. depth exactly, as for
    every start; a segment of a long run that restarts at an impact gives that impact's jump,
    so it schedules the impact's windows as the continuous run did) and the windows (end,
    start) still pending from the initial history: a :class:`~.longrun.SegmentHistory`'s
    ``windows`` (the continuous run's, widths included), otherwise the exact breakpoints of
    its ``jumps`` (:func:`~.history.initial_breakpoints`). Only windows that start after
    t_start (``next_stop``'s round-off, :func:`reached_tolerance`) are kept: the others are
    served already.
    """
    if not delayed:
        return math.inf, []
    if hasattr(initial, "windows"):
        eps = reached_tolerance(t_start, T)
        kept = [(float(e), float(s)) for e, s in initial.windows if s > t_start + eps]
        return float(initial.start_jump), kept
    return math.inf, [(b, b) for b in initial_breakpoints(initial, t_start, T, depth, delayed)]


def next_step(h: float, factor: float, hit_stop: bool, tiny: bool, h_proposed: float) -> float:
    """The length of the step after an accepted step of length h (both twins).

    ``factor``: the controller's growth factor from the step's error estimate (at most the
    maximum factor); ``h_proposed``: the length the controller proposed for the step before it
    was clipped to a scheduled stop (``hit_stop``). An unclipped step: h factor. A clipped
    step's length measures the distance to the stop, not the solution: after the impacts of a
    periodic orbit the breakpoints t_i + j T fall within round-off of the next impact, the
    step to one of them is ~1e-11 long, and growing from it by the maximum factor costs ten
    steps to get back to the length the controller had proposed. So

    * a step clipped below t_min (``tiny``: its error estimate is rounding): ``h_proposed``;
    * a clipped step too short for its error estimate to limit the next one (the factor is the
      maximum): ``max(h factor, h_proposed)``: the proposal stands, it was made by an accepted
      step at this place of the solution and is corrected by the next error estimate if the
      jump at the stop made the solution harder (a rejection, not a ramp);
    * a clipped step long enough for its estimate to say less than the maximum growth (the
      solution was measured on a comparable length, and closer to the next step than the
      proposal was): ``max(h factor, h)`` (following the proposal there instead rejects the
      next step where the estimate says shrink).
    """
    if not hit_stop:
        return h * factor
    if tiny:
        return h_proposed
    if factor == _MAX_FACTOR:
        return max(h * factor, h_proposed)
    return max(h * factor, h)


def diverged_message(t: float) -> str:
    """The message of a run that ends with Status.DIVERGED at time t (both twins)."""
    return f"the state overflowed after t = {t:.17g} (diverging motion)"


class _Integrator:
    def __init__(self, system, options: SolverOptions, loop_mode, supervisor, kicks, t_start):
        self.sys = system
        self.opt = options
        self.dyn = Dynamics(system)
        self.n = system.n_dof
        self.T = system.delay
        self.loop_mode = loop_mode
        self.supervisor = supervisor
        self.delayed = system.has_loop and loop_mode != "off"
        self.kicks = sorted(kicks, key=lambda k: k.t)
        self.t_start = t_start
        # windows (end, start) around the breakpoints, a heap on the end: a step boundary anywhere
        # in [start, end] serves the breakpoint (end = start = the breakpoint but for the
        # widths of an impact's breakpoints j >= 2 with adaptive_breakpoints)
        self.breakpoints: list[tuple[float, float]] = []
        self.impacts: list[tuple[float, int, int, float, float]] = []
        self.events: list[Event] = []
        self.loop_intervals: list[list[float]] = []
        self.n_rejected = 0
        self.n_fev = 0
        # stops on which a mass lies free (v = 0 at x = s) after a release or a refused rest
        self.grounded: set[int] = set()
        # friction elements slipping from zero relative velocity (after unsticking or a refused
        # stick), and the relative velocity [m/s] that counts as zero for them
        self.unstuck: set[int] = set()
        self.slip_tol = 1e-14
        # a chatter sequence cut at its accumulation point: (t_inf, stop, t_n); the mass rests
        # on the stop from the impact at t_n, the 'chatter' event is dated t_inf (flush_chatter)
        self.pending_chatter: tuple[float, int, float] | None = None

    # --- right-hand side --------------------------------------------------------------------
    def delayed_state(self, t: float, side: int) -> np.ndarray | None:
        if not (self.delayed and self.loop):
            return None
        return self.hist.evaluate(t - self.T, side)

    def f(self, t: float, y: np.ndarray, side: int = 1, forcing=None) -> np.ndarray:
        """The right-hand side; ``forcing``: a stage's cos and sin of omega t, or None (libm)."""
        n = self.n
        yd = self.delayed_state(t, side)
        if yd is None:
            a, _ = self.dyn.accel(t, y[:n], y[n:], None, None, False, self.mode, forcing)
        else:
            a, _ = self.dyn.accel(t, y[:n], y[n:], yd[:n], yd[n:], True, self.mode, forcing)
        self.n_fev += 1
        out = np.empty(2 * n)
        out[:n] = y[n:]
        out[n:] = a
        for j in self.mode.contact:
            out[self.sys.stops[j].dof] = 0.0
        return out

    def lam(self, t: float, y: np.ndarray, mode: Mode | None = None, side: int = 1):
        mode = self.mode if mode is None else mode
        n = self.n
        yd = self.delayed_state(t, side)
        if yd is None:
            return self.dyn.accel(t, y[:n], y[n:], None, None, False, mode)
        return self.dyn.accel(t, y[:n], y[n:], yd[:n], yd[n:], True, mode)

    # --- one RK step ------------------------------------------------------------------------
    def phase(self, t: float, h: float) -> tuple[float, float, float] | None:
        """The forcing's phase of the step from t with length h (:func:`.dynamics.forcing_phase`).

        None where |omega h| exceeds :data:`.tableau.PHASE_RANGE`: the stages call libm.
        """
        omega = self.dyn.omega
        if not abs(omega * h) <= tb.PHASE_RANGE:
            return None
        return forcing_phase(omega, t, h)

    def stage_forcing(self, phase, h: float, s: int) -> tuple[float, float] | None:
        """The forcing's cos and sin at stage s (:func:`.dynamics.stage_forcing`), or None."""
        if phase is None:
            return None
        return stage_forcing(phase[0], phase[1], phase[2], self.dyn.omega, h, _C[s] - 0.5)

    def stages(self, t: float, y: np.ndarray, h: float, K: np.ndarray, lo: int, hi: int):
        """The stages lo .. hi - 1 of the step from (t, y) with length h, into K."""
        phase = self.phase(t, h)
        for s in range(lo, hi):
            terms = tb.STAGE_TERMS[s]  # the zero coefficients after the first left out
            ys = y + h * lincomb(_A[s, terms], K[terms])
            K[s] = self.f(t + _C[s] * h, ys, _SIDE[s], self.stage_forcing(phase, h, s))

    def rk_step(self, t: float, y: np.ndarray, f0: np.ndarray, h: float):
        K = np.empty((_NX, y.size))
        K[0] = f0
        self.stages(t, y, h, K, 1, _NS)
        y_new = y + h * lincomb(_B[tb.B_TERMS], K[tb.B_TERMS])
        K[_NS] = self.f(t + h, y_new, -1, self.stage_forcing(self.phase(t, h), h, _NS))
        scale = self.opt.atol + self.opt.rtol * np.maximum(np.abs(y), np.abs(y_new))
        et = tb.ERROR_TERMS
        err5 = lincomb(_E5[et], K[et]) / scale
        err3 = lincomb(_E3[et], K[et]) / scale
        e5 = sumsq(err5)
        e3 = sumsq(err3)
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * y.size)
        return y_new, K, err

    def dense(self, t: float, y: np.ndarray, y_new: np.ndarray, K: np.ndarray, h: float):
        self.stages(t, y, h, K, _NS + 1, _NX)
        F = np.empty((tb.DENSE_POWER, y.size))
        dy = y_new - y
        F[0] = dy
        F[1] = h * K[0] - dy
        F[2] = 2.0 * dy - h * (K[_NS] + K[0])
        F[3:] = h * lincomb_rows(_D[:, tb.DENSE_TERMS], K[tb.DENSE_TERMS])
        return F

    def sliver_step(self, t: float, y: np.ndarray, f0: np.ndarray, h: float):
        """A short step clipped to a stop: Bogacki-Shampine 3(2), 3 right-hand sides (both twins).

        Returns ``(y_new, K, F, err)``: the third-order end state, the stages (K[0] f0, K[1],
        K[2], K[N_STAGES] the end's right-hand side from the left), the cubic Hermite
        interpolant in :func:`~.history.dense_eval`'s form (the first three rows of
        :meth:`dense`'s, the others zero) and the RMS error estimate of the embedded
        second-order solution on DOP853's scale. On the paper runs the steps between an impact
        and the breakpoint of an impact one delay before (1e-9 .. 1e-5 s) cost 3 right-hand
        sides instead of DOP853's 15, with estimates of ~1e-10 and below.
        """
        K = np.zeros((_NX, y.size))
        K[0] = f0
        K[1] = self.f(t + 0.5 * h, y + h * (0.5 * K[0]), 0)
        K[2] = self.f(t + 0.75 * h, y + h * (0.75 * K[1]), 0)
        y_new = y + h * ((2.0 / 9.0) * K[0] + (1.0 / 3.0) * K[1] + (4.0 / 9.0) * K[2])
        K[_NS] = self.f(t + h, y_new, -1)
        d = h * (
            (-5.0 / 72.0) * K[0] + (1.0 / 12.0) * K[1] + (1.0 / 9.0) * K[2] + (-1.0 / 8.0) * K[_NS]
        )
        d = d / (self.opt.atol + self.opt.rtol * np.maximum(np.abs(y), np.abs(y_new)))
        F = np.zeros((tb.DENSE_POWER, y.size))
        dy = y_new - y
        F[0] = dy
        F[1] = h * K[0] - dy
        F[2] = 2.0 * dy - h * (K[_NS] + K[0])
        return y_new, K, F, math.sqrt(sumsq(d) / y.size)

    # --- scheduling -------------------------------------------------------------------------
    def add_jump(self, t: float, depth: int | None = None, dy: float | None = None) -> None:
        """Schedule the breakpoints that a jump of the state (or of its derivative) at t makes.

        ``dy``: an impact's jump of the state, for the widths of its windows (:func:`window_width`).
        """
        if not self.delayed:
            return
        depth = self.opt.breakpoint_depth if depth is None else depth
        for j in range(1, depth + 1):
            b = t + j * self.T
            w = 0.0 if dy is None else window_width(j, dy, self.bp_tables, self.h_max)
            heapq.heappush(self.breakpoints, (b + w, b - w))

    def next_stop(self, t: float, t_end: float) -> float:
        eps = reached_tolerance(t, self.T)
        while self.breakpoints and self.breakpoints[0][1] <= t + eps:
            heapq.heappop(self.breakpoints)
        nxt = t_end
        if self.breakpoints:
            nxt = min(nxt, self.breakpoints[0][0])
        if self.kick_i < len(self.kicks):
            nxt = min(nxt, self.kicks[self.kick_i].t)
        if self.off_at is not None:
            nxt = min(nxt, self.off_at)
        return nxt

    # --- event functions on a step's interpolant -------------------------------------------
    def _sup_error(self, t, yy):
        """max_i |x_i(t) - x_i(t - T)| at sample times t (m,) with states yy (m, 2n)."""
        yd = self.hist.evaluate_many(t - self.T, 1)
        return np.max(np.abs(yy[:, : self.n] - yd[:, : self.n]), axis=1)

    def event_functions(self, t, h, y0, F):
        """Yield (name, index, g(theta) callable, samples) for the events active in this mode.

        Each g is positive before its event and the event is its first crossing to <= 0.
        """
        n = self.n
        m = self.opt.event_samples
        th = np.linspace(0.0, 1.0, m + 1)
        yy = dense_eval(th, y0, F)
        out = []
        for e in range(len(self.sys.friction)):
            w = self.dyn.W[e]
            if e in self.mode.stuck:

                def g(theta, e=e):
                    y = dense_eval(theta, y0, F)
                    _, lam = self.lam(t + theta * h, y)
                    return self.dyn.f[e] - abs(lam[len(self.mode.contact) + self._stuck_pos(e)])

                out.append(("slip", e, g, np.array([g(x) for x in th]), None, None))
            elif e in self.unstuck:
                # slipping from zero relative velocity: it sticks again only once the relative
                # velocity has really reversed (noise at zero would stick it at once, forever)
                sg, tol = self.mode.slip[e], self.slip_tol

                def g(theta, w=w, sg=sg, tol=tol):
                    return sg * (w @ dense_eval(theta, y0, F)[n:]) + tol

                out.append(("stick", e, g, sg * (yy[:, n:] @ w) + tol, None, None))
            else:
                sg = self.mode.slip[e]

                def g(theta, w=w, sg=sg):
                    return sg * (w @ dense_eval(theta, y0, F)[n:])

                out.append(("stick", e, g, sg * (yy[:, n:] @ w), None, None))
        for j in self.mode.contact:
            sd = self.sys.stops[j].side
            pos_j = sorted(self.mode.contact).index(j)

            def g(theta, sd=sd, pos_j=pos_j):
                y = dense_eval(theta, y0, F)
                _, lam = self.lam(t + theta * h, y)
                return -sd * lam[pos_j]

            out.append(("release", j, g, np.array([g(x) for x in th]), None, None))
        if self.supervisor is not None and not self.loop:
            thr = self.supervisor.on_threshold

            def g(theta):
                y = dense_eval(np.atleast_1d(theta), y0, F)
                return float(thr - self._sup_error(np.atleast_1d(t + theta * h), y)[0])

            out.append(("loop_on", 0, g, thr - self._sup_error(t + th * h, yy), None, None))
        return th, out

    def _stuck_pos(self, e: int) -> int:
        return sorted(self.mode.stuck).index(e)

    def ground_tol(self, j: int) -> float:
        """Depth a mass lying free on stop j must reach before it counts as touching down."""
        return 1e-14 * max(1.0, abs(self.sys.stops[j].position))

    def first_impact(self, y0, F) -> tuple[float, int] | None:
        """Earliest crossing into a stop inside the step: (theta, stop index) or None.

        The displacement interpolant is a polynomial of degree 7 in theta; between consecutive
        roots of its derivative it is monotone, so checking the gap at those points and the ends
        finds every crossing, however short the excursion into the stop.

        For a stop in ``self.grounded`` (a mass left lying on it with v = 0, free) the crossing
        is that of the depth ``ground_tol``: dips shallower than that are the rounding of a mass
        at rest under a vanishing force, and taking them as impacts stalls the run.
        """
        if not self.sys.stops:
            return None
        coef = power_coefficients(y0, F)
        best = None
        for j, st in enumerate(self.sys.stops):
            if j in self.mode.contact:
                continue
            c = -st.side * coef[:, st.dof]
            c[0] = st.side * (st.position - y0[st.dof])
            crit = np.roots(np.polynomial.polynomial.polyder(c)[::-1])
            real = (np.abs(crit.imag) < 1e-10) & (crit.real > 0) & (crit.real < 1)
            crit = np.sort(crit.real[real])
            pts = np.concatenate([[0.0], crit, [1.0]])
            gv = np.polynomial.polynomial.polyval(pts, c)
            if j in self.grounded:
                thr = -self.ground_tol(j)
                neg = np.nonzero(gv[1:] < thr)[0]
                if neg.size == 0:
                    continue
                i = neg[0] + 1
                if gv[i - 1] <= thr:
                    root = pts[i - 1]
                else:
                    root = brentq(
                        lambda q, c=c, thr=thr: np.polynomial.polynomial.polyval(q, c) - thr,
                        pts[i - 1],
                        pts[i],
                        xtol=1e-15,
                        rtol=1e-15,
                    )
                if best is None or root < best[0]:
                    best = (float(root), j)
                continue
            neg = np.nonzero(gv[1:] < 0.0)[0]
            if neg.size == 0:
                continue
            i = neg[0] + 1
            if gv[i - 1] <= 0.0:
                root = pts[i - 1]
            else:
                root = brentq(
                    lambda q, c=c: np.polynomial.polynomial.polyval(q, c),
                    pts[i - 1],
                    pts[i],
                    xtol=1e-15,
                    rtol=1e-15,
                )
            if best is None or root < best[0]:
                best = (float(root), j)
        return best

    def find_event(self, t, h, y0, F):
        """Earliest event inside the step: (theta, name, index) or None."""
        best = None
        imp = self.first_impact(y0, F)
        if imp is not None:
            best = (imp[0], "touchdown" if imp[1] in self.grounded else "impact", imp[1])
        if not (self.sys.friction or self.mode.contact or self.supervisor is not None):
            return best
        th, funcs = self.event_functions(t, h, y0, F)
        for name, idx, g, gs, _u, _us in funcs:
            root = None
            for k in range(1, th.size):
                if best is not None and th[k - 1] > best[0]:
                    break
                if gs[k] <= 0.0 and gs[k - 1] > 0.0:
                    root = brentq(g, th[k - 1], th[k], xtol=1e-15, rtol=1e-15)
                    break
                if gs[k] <= 0.0 and gs[k - 1] <= 0.0 and k == 1:
                    root = 0.0
                    break
            if root is not None and (best is None or root < best[0]):
                best = (root, name, idx)
        return best

    # --- supervisor bookkeeping -------------------------------------------------------------
    def update_supervisor(self, t, h, y0, F) -> None:
        """Track the last time max|x - x(t-T)| fell below the off threshold."""
        sup = self.supervisor
        if sup is None or not self.loop:
            return
        th = np.linspace(0.0, 1.0, self.opt.event_samples + 1)
        yy = dense_eval(th, y0, F)
        err = self._sup_error(t + th * h, yy) - sup.off_threshold
        above = np.nonzero(err >= 0.0)[0]
        if above.size == 0:
            if self.below_since is None:
                self.below_since = t
        else:
            k = above[-1]
            if k == th.size - 1:
                self.below_since = None
            else:

                def g(theta):
                    y = dense_eval(np.atleast_1d(theta), y0, F)
                    e = self._sup_error(np.atleast_1d(t + theta * h), y)[0]
                    return float(e - sup.off_threshold)

                self.below_since = t + h * brentq(g, th[k], th[k + 1], xtol=1e-15)
        self.off_at = None if self.below_since is None else self.below_since + sup.hold * self.T

    # --- event actions ----------------------------------------------------------------------
    def event(self, t: float, kind: EventKind, detail: str = "") -> None:
        """Record a mode event (or a kick) at t, after a pending 'chatter' event."""
        self.flush_chatter(t)
        self.events.append(Event(t, kind, detail))

    def flush_chatter(self, t: float) -> None:
        """Record the pending 'chatter' event at min(t, t_inf).

        at its accumulation point once the run has got there, or earlier at an event (or the
        end of the run) before it, so the events stay sorted and ``Trajectory.regimes``
        contiguous.
        """
        if self.pending_chatter is None:
            return
        t_inf, j, _ = self.pending_chatter
        self.pending_chatter = None
        self.events.append(Event(min(t, t_inf), EventKind.CHATTER, f"stop {j}"))

    def accumulation_point(self, t: float, j: int) -> float:
        """The accumulation point t_inf of the chatter sequence at stop j, else NaN.

        NaN unless the latest impact (at t, stop j, just recorded) may be the sequence's last
        resolved one (:func:`.chatter.accumulation_limit`).

        The two impacts before it must be at stop j too, Newton impacts (not touchdowns), with
        no event (kick, mode change, loop switch) since the first of them. The compiled twin
        checks the same on its arrays.
        """
        imp = self.impacts
        if len(imp) < 3:
            return math.nan
        t0, _, j0, _, p0 = imp[-3]
        t1, _, j1, v1, p1 = imp[-2]
        if j0 != j or j1 != j or p0 == 0.0 or p1 == 0.0:
            return math.nan
        if self.events and self.events[-1].t >= t0:
            return math.nan
        if self.pending_chatter is not None and self.pending_chatter[2] >= t0:
            return math.nan
        st = self.sys.stops[j]
        vm = imp[-1][3]
        tol = self.opt.atol + self.opt.rtol * abs(st.position)
        return accumulation_limit(t0, t1, t, v1, vm, st.R, tol)

    def set_loop(self, t: float, on: bool) -> None:
        if on == self.loop:
            return
        self.loop = on
        if on:
            self.loop_intervals.append([t, math.nan])
            self.event(t, EventKind.LOOP_ON)
        else:
            self.loop_intervals[-1][1] = t
            self.event(t, EventKind.LOOP_OFF)
        self.below_since = None
        self.off_at = None
        self.add_jump(t, max(self.opt.breakpoint_depth - 1, 0))

    def impact(self, t: float, y: np.ndarray, j: int, touchdown: bool = False) -> np.ndarray:
        """Newton's law at stop j.

        the end of a chatter sequence, a plastic impact, or a mass lying on the stop that
        touches down (``touchdown``) rests on the stop if pressed there.

        The end of a chatter sequence: an impact at which the sequence is geometric and the
        bounces left are below the tolerance (:func:`.chatter.accumulation_limit`; the
        'chatter' event is dated at the accumulation point t_inf, the mass rests from t), or,
        for sequences that are not geometric (or ``options.accumulation`` off), the first
        impact slower than ``options.chatter_velocity`` (the event at t). An impact at which
        the sequence could be cut but the force does not press the mass there is a normal one.
        """
        st = self.sys.stops[j]
        n, d = self.n, st.dof
        y_in = y
        y = y.copy()
        vm = st.side * y[n + d]
        y[d] = st.position
        slow = vm <= self.opt.chatter_velocity
        if touchdown or (slow and vm <= 0.0):
            # not an impact: a mass lying on the stop (or one rounding has put into it while
            # it moves away) is held at the stop; only a real approach is recorded
            vp = 0.0
            if vm > 0.0:
                self.impacts.append((t, d, j, vm, -0.0))
        else:
            vp = -st.R * vm
            self.impacts.append((t, d, j, vm, vp))
        y[n + d] = st.side * vp
        if self.mode.stuck:
            self.slip_jumped(t, y)
        t_inf = math.nan
        if self.opt.accumulation and not (slow or touchdown) and st.R > 0.0:
            t_inf = self.accumulation_point(t, j)
        accumulates = not math.isnan(t_inf)
        if slow or touchdown or st.R == 0.0 or accumulates:
            # end of a chatter sequence or a plastic impact: rest on the stop if pressed there
            rest = y.copy()
            rest[n + d] = 0.0
            trial = Mode(self.mode.contact | {j}, self.mode.stuck, self.mode.slip)
            _, lam = self.lam(t, rest, trial)
            pos_j = sorted(trial.contact).index(j)
            if -st.side * lam[pos_j] >= 0.0:
                y = rest
                self.mode = trial
                self.grounded.discard(j)
                if accumulates:
                    # held from t (not t_inf): the bounces skipped in between rise at most
                    # atol + rtol |s| (chatter.py); the sequence ends at its accumulation point
                    self.pending_chatter = (t_inf, j, t)
                else:
                    # 'chatter': a sequence of impacts ends; 'contact': a plastic impact, a mass
                    # that touches down or one that starts on the stop
                    chatter = slow and vm > 0.0 and st.R > 0 and not touchdown
                    self.event(t, EventKind.CHATTER if chatter else EventKind.CONTACT, f"stop {j}")
            elif accumulates:
                self.grounded.discard(j)  # not pressed there: the impact stands
            else:
                y = rest
                self.grounded.add(j)
        else:
            self.grounded.discard(j)
        dy = jump_size(y_in, y)
        self.add_jump(t, jump_depth(dy, self.bp_tables[0]), dy)
        return y

    def stick(self, t: float, y: np.ndarray, e: int) -> np.ndarray:
        """Relative velocity of element e reached zero: stick if the friction can hold."""
        n = self.n
        w, mw = self.dyn.W[e], self.dyn.MW[e]
        y = y.copy()
        v = y[n:]
        trial = Mode(self.mode.contact, self.mode.stuck | {e}, self.mode.slip)
        if self.mode.contact or self.mode.stuck:
            # the projection must keep the other constraints: a DOF resting on a stop stays
            # at zero velocity, other sticking elements stay stuck; the sums in fixed order
            # (arith.matvec, as Dynamics.accel's constraint part), not BLAS
            G, MGt, Sinv, fixed = self.dyn.constraints(trial)
            y[n:] = v + matvec(MGt, matvec(-Sinv, matvec(G, v)))
            for d in fixed:
                y[n + d] = 0.0
        else:
            y[n:] = v - mw * (w @ v) / (w @ mw)
        _, lam = self.lam(t, y, trial)
        le = lam[len(trial.contact) + sorted(trial.stuck).index(e)]
        if abs(le) <= self.dyn.f[e]:
            self.mode = trial
            self.unstuck.discard(e)
            self.event(t, EventKind.STICK, f"friction {e}")
        else:
            slip = list(self.mode.slip)
            slip[e] = -int(np.sign(le))
            self.mode = Mode(self.mode.contact, self.mode.stuck, tuple(slip))
            self.unstuck.add(e)
            self.event(t, EventKind.SLIP, f"friction {e} reverses")
        return y

    def unstick(self, t: float, y: np.ndarray, e: int) -> None:
        _, lam = self.lam(t, y)
        le = lam[len(self.mode.contact) + self._stuck_pos(e)]
        slip = list(self.mode.slip)
        slip[e] = -int(np.sign(le)) or 1
        self.mode = Mode(self.mode.contact, self.mode.stuck - {e}, tuple(slip))
        self.unstuck.add(e)
        self.event(t, EventKind.SLIP, f"friction {e}")

    def settle(self, t: float, y: np.ndarray) -> np.ndarray:
        """Resolve conditions that hold already at the current instant (no step needed)."""
        for _ in range(4 + 2 * len(self.sys.friction) + 2 * len(self.sys.stops)):
            changed = False
            if self.supervisor is not None and not self.loop:
                yd = self.hist.evaluate(t - self.T, 1)
                err = np.max(np.abs(y[: self.n] - yd[: self.n]))
                if err > self.supervisor.on_threshold:
                    self.set_loop(t, True)
                    changed = True
            if self.mode.stuck or self.mode.contact:
                _, lam = self.lam(t, y)
                nc = len(self.mode.contact)
                for i, j in enumerate(sorted(self.mode.contact)):
                    if -self.sys.stops[j].side * lam[i] < 0.0:
                        self.mode = Mode(self.mode.contact - {j}, self.mode.stuck, self.mode.slip)
                        self.event(t, EventKind.RELEASE, f"stop {j}")
                        self.grounded.add(j)
                        changed = True
                        break
                else:
                    for i, e in enumerate(sorted(self.mode.stuck)):
                        if abs(lam[nc + i]) > self.dyn.f[e]:
                            self.unstick(t, y, e)
                            changed = True
                            break
            for e in range(len(self.sys.friction)):
                if e in self.mode.stuck:
                    continue
                rel = self.dyn.W[e] @ y[self.n :]
                if e in self.unstuck and abs(rel) <= self.slip_tol:
                    continue  # zero to the tolerance: the direction chosen stands
                if rel != 0.0 and int(np.sign(rel)) != self.mode.slip[e]:
                    slip = list(self.mode.slip)
                    slip[e] = int(np.sign(rel))
                    self.mode = Mode(self.mode.contact, self.mode.stuck, tuple(slip))
                    changed = True
            if not changed:
                return y
        return y

    # --- the main loop ----------------------------------------------------------------------
    def initial_step(self, t: float, y: np.ndarray, f0: np.ndarray) -> float:
        if self.opt.first_step is not None:
            return self.opt.first_step
        scale = self.opt.atol + self.opt.rtol * np.abs(y)
        d0 = math.sqrt(sumsq(y / scale)) / math.sqrt(y.size)
        d1 = math.sqrt(sumsq(f0 / scale)) / math.sqrt(y.size)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, self.h_max)
        y1 = y + h0 * f0
        f1 = self.f(t + h0, y1)
        d2 = math.sqrt(sumsq((f1 - f0) / scale)) / math.sqrt(y.size) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / (tb.ORDER + 1))
        return min(100 * h0, h1, self.h_max)

    def refine_impact(self, t, y, f0, h_guess, j, h_full):
        """Length h of a real RK step from (t, y) that ends with zero gap at stop j."""
        st = self.sys.stops[j]
        n, d, sd = self.n, st.dof, st.side

        def gap(hh):
            y_new, K, err = self.rk_step(t, y, f0, hh)
            return sd * (st.position - y_new[d]), sd * y_new[n + d], (y_new, K, err)

        hh = h_guess
        tol = 4e-16 * max(1.0, abs(st.position))
        for _ in range(8):
            g, u, res = gap(hh)
            if abs(g) <= tol:
                return hh, res
            if u <= 0.0:
                break
            step = g / u
            hh = min(max(hh + step, 0.0), h_full)
            if abs(step) <= 1e-16 * max(1.0, t):
                return hh, gap(hh)[2]
        # slow but sure: bracket on real steps and bisect (grazing: the velocity is ~0)
        lo, hi = 0.0, h_full
        g_hi = gap(hi)[0]
        if g_hi > 0.0:  # the real step does not reach the stop: take the interpolant's root
            return h_guess, gap(h_guess)[2]
        lo = self.bracket_start(gap, sd * (st.position - y[d]), h_guess)
        hh = brentq(lambda q: gap(q)[0], lo, hi, xtol=1e-16 * max(1.0, t), rtol=1e-15)
        return hh, gap(hh)[2]

    @staticmethod
    def bracket_start(gap, g0: float, h_guess: float) -> float:
        """Low end of the impact bracket on real steps of length q (``gap(q)[0]``).

        0, or for a step that starts on the stop (gap g0 = 0, right after an impact) the first
        of h_guess / 2, / 4, ... clear of it, so that Brent's method does not return the
        step's start (an impact of zero length, with the mass moving away: it would be put at
        rest there).
        """
        if g0 > 0.0:
            return 0.0
        q = h_guess
        for _ in range(BRACKET_TRIES):
            q *= 0.5
            if gap(q)[0] > 0.0:
                return q
        return 0.0

    def start(
        self,
        t_end: float,
        x0: np.ndarray,
        v0: np.ndarray,
        y_hist: np.ndarray,
        initial: Any = None,
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Set up the run at t_start: history, breakpoints, mode, loop, step caps.

        Returns the start state y, f0 = f(t_start, y) and the first step length.
        """
        opt = self.opt
        n = self.n
        t = self.t_start
        y = np.concatenate([x0, v0]).astype(float)
        self.hist = History(2 * n, t, y_hist, initial=initial)
        dy0, windows = start_windows(initial, t, self.T, opt.breakpoint_depth, self.delayed)
        for window in windows:
            heapq.heappush(self.breakpoints, window)
        self.mode = Mode(frozenset(), frozenset(), tuple(1 for _ in self.sys.friction))
        self.kick_i = 0
        self.below_since = None
        self.off_at = None
        sup = self.supervisor
        self.loop = self.loop_mode == "on" or (sup is not None and sup.start_on)
        if self.loop:
            self.loop_intervals.append([t, math.nan])
        period = 2.0 * math.pi / self.sys.omega
        self.h_max = largest_step(self.sys, opt, self.delayed)
        self.bp_tables = breakpoint_tables(pack_model(self.dyn), self.h_max, opt)
        # while a mass rests on a stop (or a friction element sticks) the steps are at most
        # 1/32 period long, so the event samples (``event_samples`` per step) are at most
        # period/256 apart: a release whose window (where the contact force pulls) is shorter
        # than that can be missed, and the motion it would start stays within ~1e-12 m for
        # the paper's systems (pulling force ~ |f| w^2 w^2 / 8 over a window w: excursion
        # ~ |f| w^2 w^4 / 240 / m); longer steps would skip whole release windows.
        self.h_rest = min(self.h_max, period / 32.0)
        if dy0 == math.inf:
            self.add_jump(t)
        else:  # a long run's restart at an impact: that impact's windows
            self.add_jump(t, jump_depth(dy0, self.bp_tables[0]), dy0)
        # friction elements start slipping in the direction of the relative velocity, or, at
        # zero relative velocity, stuck if the friction can hold
        for e in range(len(self.sys.friction)):
            if self.dyn.W[e] @ y[n:] == 0.0:
                y = self.stick(t, y, e)
        y = self.settle(t, y)
        f0 = self.f(t, y)
        h = self.initial_step(t, y, f0)
        t_min = _t_min(t)
        if self.opt.first_step is None and h < t_min:
            # the estimate (0.01 |y| / |y'|) collapses for a start a few atol from zero at rest:
            # never start below the underflow limit (the error control corrects a long step)
            h = min(100.0 * t_min, self.h_max)
        return y, f0, h

    def step_to_event(
        self,
        t: float,
        y: np.ndarray,
        f0: np.ndarray,
        h: float,
        theta: float,
        name: str,
        idx: int,
        at_break: bool = False,
    ) -> tuple[float, np.ndarray]:
        """The real step from (t, y) that ends at the event, stored in the history.

        The event is at ``theta`` of the step of length h (Newton on the length for an impact).
        An impact less than t_min after a scheduled time the run has just stopped at
        (``at_break``: a breakpoint t_i + j T that falls within round-off of the impact) is at
        that time: no step (the shortest step is lost in the rounding of t, and the breakpoint
        is the impact's instant to that rounding).

        Returns its length (0: the event is at t, or the step is lost in the rounding of t) and
        its end state; None for the state if the step overflowed (nothing is stored).
        """
        if name == "impact":
            hh, (y_new, K, _) = self.refine_impact(t, y, f0, theta * h, idx, h)
            if at_break and hh < _t_min(t):
                return 0.0, y
        else:
            hh = theta * h
            if hh > 0:
                y_new, K, _ = self.rk_step(t, y, f0, hh)
        if not t + hh > t:  # a step lost in the rounding of t is no step
            return hh, y
        F = self.dense(t, y, y_new, K, hh)
        if not _finite(y_new, F):
            return hh, None
        self.hist.append(t, hh, y, F)
        self.update_supervisor(t, hh, y, F)
        return hh, y_new

    def sliver_to_impact(
        self, t: float, y: np.ndarray, f0: np.ndarray, h: float, theta: float, idx: int,
        at_break: bool,
    ):  # fmt: skip
        """:meth:`step_to_event` for an impact on sliver steps (both twins), if they serve.

        Newton on the length of a :meth:`sliver_step` (:meth:`refine_impact`'s iteration) from
        the interpolant's root ``theta`` h; (hh, y_new) as step_to_event, or None (nothing
        stored) where a sliver's estimate exceeds :data:`SLIVER_ERROR` or the iteration does
        not converge: step_to_event's DOP853 steps then do it.
        """
        st = self.sys.stops[idx]
        n, d, sd = self.n, st.dof, st.side
        hh = theta * h
        tol = 4e-16 * max(1.0, abs(st.position))
        done = None
        for _ in range(8):
            y_new, _, F, err = self.sliver_step(t, y, f0, hh)
            if not err <= SLIVER_ERROR:
                break
            g, u = sd * (st.position - y_new[d]), sd * y_new[n + d]
            if abs(g) <= tol:
                done = y_new, F
                break
            if u <= 0.0:
                break
            step = g / u
            hh = min(max(hh + step, 0.0), h)
            if abs(step) <= 1e-16 * max(1.0, t):
                y_new, _, F, err = self.sliver_step(t, y, f0, hh)
                done = (y_new, F) if err <= SLIVER_ERROR else None
                break
        if done is None:
            return None
        if at_break and hh < _t_min(t):
            return 0.0, y
        if not t + hh > t:
            return hh, y
        y_new, F = done
        if not _finite(y_new, F):
            return hh, None
        self.hist.append(t, hh, y, F)
        self.update_supervisor(t, hh, y, F)
        return hh, y_new

    def passed(self, t: float, y: np.ndarray) -> None:
        """Bookkeeping once the run has reached t: the pending 'chatter' event if due, lift."""
        if self.pending_chatter is not None and t >= self.pending_chatter[0]:
            self.flush_chatter(t)
        if self.grounded or self.unstuck:
            self.lift(y)

    def at_event(self, t: float, y: np.ndarray, name: str, idx: int):
        """The event a step ended at: bookkeeping, the event's action, settle; (y, f(t, y))."""
        self.passed(t, y)
        y = self.apply_event(t, y, name, idx)
        y = self.settle(t, y)
        return y, self.f(t, y)

    def run(
        self,
        t_end: float,
        x0: np.ndarray,
        v0: np.ndarray,
        y_hist: np.ndarray,
        initial: Any = None,
    ) -> Trajectory:
        """Integrate to t_end: steps between the scheduled stops, cut at the events."""
        opt = self.opt
        t = self.t_start
        y, f0, h = self.start(t_end, x0, v0, y_hist, initial)
        status, message = Status.SUCCESS, "reached t_end"
        n_steps = 0
        # events that leave t unchanged: a few in a row are normal (an impact that ends a
        # chatter sequence, then a release); an unbounded run of them is a Zeno point
        n_stalled = 0
        max_stalled = 64 + 8 * (len(self.sys.stops) + len(self.sys.friction))
        # rejected steps: in a row (each shrinks the step, so the run gives up or underflows)
        # and in all (at most max_steps); h_rejected is the last rejected length at this t
        n_rejected_row = 0
        h_rejected = math.inf
        at_break = False  # t is a scheduled time the run has stopped at (next_stop)
        while t < t_end:
            if n_steps >= opt.max_steps:
                status = Status.MAX_STEPS
                message = f"stopped at t = {t:.6g} after max_steps = {opt.max_steps} steps"
                break
            if self.n_rejected >= opt.max_steps:
                status = Status.MAX_STEPS
                message = f"stopped at t = {t:.6g} after max_steps = {opt.max_steps} rejected steps"
                break
            if n_rejected_row >= MAX_REJECTED_IN_A_ROW:
                status = Status.STEP_UNDERFLOW
                message = f"no acceptable step at t = {t:.17g}: {n_rejected_row} rejected in a row"
                break
            t_min = _t_min(t)
            t_stop = self.next_stop(t, t_end)
            h = min(h, self.h_rest if self.mode.contact or self.mode.stuck else self.h_max)
            h_proposed = h
            hit_stop = False
            # snap to a scheduled time just ahead, but never back to a length just rejected
            if t + h >= t_stop - 4e-15 * max(1.0, abs(t_stop)) and t_stop - t < h_rejected:
                h = t_stop - t
                hit_stop = True
            if hit_stop and h <= 0.0:  # a scheduled time already passed: act on it now
                y, f0 = self.at_stop(t, y)
                h = h_proposed
                at_break = True
                continue
            # a stop closer than t_min is reached by a real (short) step, so the steps stay
            # contiguous: a gap at an impact would hand its right limit to the step before
            tiny = hit_stop and h < t_min
            if h < t_min and not hit_stop:
                status = Status.STEP_UNDERFLOW
                message = f"step size underflow at t = {t:.17g}"
                break
            err = 2.0
            if hit_stop and h <= SLIVER_FRACTION * h_proposed:
                y_new, K, F, err = self.sliver_step(t, y, f0, h)
            if err <= SLIVER_ERROR:
                err = 0.0  # the next step: the proposal (next_step at the maximum factor)
            else:
                y_new, K, err = self.rk_step(t, y, f0, h)
                if not err <= 1.0:
                    factor = (
                        max(_MIN_FACTOR, _SAFETY * err**_ERR_EXP) if math.isfinite(err) else 0.1
                    )
                    h_rejected = h
                    h *= factor
                    self.n_rejected += 1
                    n_rejected_row += 1
                    continue
                F = self.dense(t, y, y_new, K, h)
            n_rejected_row = 0
            h_rejected = math.inf
            if not _finite(y_new, F):
                status, message = Status.DIVERGED, diverged_message(t)
                break
            ev = self.find_event(t, h, y, F)
            factor = _MAX_FACTOR if err == 0 else min(_MAX_FACTOR, _SAFETY * err**_ERR_EXP)
            if ev is not None:
                theta, name, idx = ev
                res = None
                if name == "impact" and theta * h <= SLIVER_FRACTION * h_proposed:
                    res = self.sliver_to_impact(t, y, f0, h, theta, idx, at_break)
                if res is None:
                    res = self.step_to_event(t, y, f0, h, theta, name, idx, at_break)
                hh, y_ev = res
                at_break = False
                if y_ev is None:
                    status, message = Status.DIVERGED, diverged_message(t)
                    break
                y = y_ev
                n_steps += t + hh > t
                t_prev = t
                t = t + hh
                y, f0 = self.at_event(t, y, name, idx)
                n_stalled = n_stalled + 1 if t == t_prev else 0
                if n_stalled > max_stalled:
                    status = Status.STALLED
                    message = (
                        f"stalled at t = {t:.17g}: {n_stalled} events without time advancing "
                        f"(last: {name})"
                    )
                    break
                h = next_step(h, factor, hit_stop, tiny, h_proposed)
                continue
            self.hist.append(t, h, y, F)
            self.update_supervisor(t, h, y, F)
            n_steps += 1
            t, y = (t_stop if hit_stop else t + h), y_new
            n_stalled = 0
            at_break = hit_stop
            self.passed(t, y)
            f0 = K[_NS]
            if hit_stop and not self.fsal_serves(t):
                # the last stage saw the delayed state from the left of the breakpoint; the next
                # step needs it from the right, so the first-same-as-last stage is recomputed
                y, f0 = self.at_stop(t, y)
            h = next_step(h, factor, hit_stop, tiny, h_proposed)
        return self.finish(t, status, message)

    def unhold(self, t: float, y: np.ndarray, dof: int) -> None:
        """A kick has moved ``dof``.

        a contact on it and friction elements it has set slipping no longer hold (what
        follows is decided by the new state: an impact, a flight, ...).
        """
        for j in sorted(self.mode.contact):
            if self.sys.stops[j].dof == dof:
                self.mode = Mode(self.mode.contact - {j}, self.mode.stuck, self.mode.slip)
                self.event(t, EventKind.RELEASE, f"stop {j}")
        self.slip_jumped(t, y)

    def slip_jumped(self, t: float, y: np.ndarray) -> None:
        """Sticking elements whose relative velocity a jump (impact, kick) has made nonzero slip.

        a Coulomb element carries a bounded force, so it cannot pass on an impulse.
        """
        for e in sorted(self.mode.stuck):
            rel = float(self.dyn.W[e] @ y[self.n :])
            if rel != 0.0:
                slip = list(self.mode.slip)
                slip[e] = 1 if rel > 0.0 else -1
                self.mode = Mode(self.mode.contact, self.mode.stuck - {e}, tuple(slip))
                self.event(t, EventKind.SLIP, f"friction {e}")

    def lift(self, y: np.ndarray) -> None:
        """Forget the masses and friction elements that have left their rest by the tolerance.

        A mass lying on a stop that has moved clear of it by more than the tolerance is no
        longer lying there; a friction element whose relative velocity has left zero by more
        than the tolerance no longer slips from zero.
        """
        for j in tuple(self.grounded):
            st = self.sys.stops[j]
            if st.side * (st.position - y[st.dof]) > self.ground_tol(j):
                self.grounded.discard(j)
        for e in tuple(self.unstuck):
            if abs(self.dyn.W[e] @ y[self.n :]) > self.slip_tol:
                self.unstuck.discard(e)

    def fsal_serves(self, t: float) -> bool:
        """Whether the last stage of the step that ended at the stop t serves as the next first.

        The last stage looked the delayed state up from the left at t - T, the next step's
        first stage takes it from the right: the two are the same segment of the history (the
        same polynomial at the same point) unless a step boundary of the run's own history lies
        within the lookup's tolerance of t - T (the right limit of an impact's jump, or of a
        step boundary, where the two polynomials differ by their errors). So where none does
        and nothing else acts at t (no kick, no switch of the loop, no friction element, no
        mass lying on a stop, free flight), :meth:`at_stop` would only recompute the stage it
        has: a stop that only a breakpoint window's end or a breakpoint j >= 2 the run passed
        one delay earlier without a boundary put there. Before the start the steps are those of
        a tabulated initial history (an orbit's, a long run's segment: the kernel holds them
        ahead of its own), so a restarted segment keeps the stages the continuous run kept.
        ``_kernels.run`` decides the same.
        """
        if self.sys.friction or self.grounded or self.supervisor is not None:
            return False
        if self.mode.contact or self.mode.stuck:
            return False
        if self.kick_i < len(self.kicks) and self.kicks[self.kick_i].t <= t * (1 + 1e-15):
            return False
        if not self.delayed:
            return True
        u = t - self.T
        k = self.hist.segment(u, -1)
        if k != self.hist.segment(u, 1):
            return False
        initial = self.hist.initial
        if k >= 0 or initial is None:  # a step of the run, or the constant history
            return True
        t0 = getattr(initial, "t0", None)  # a tabulated history: the same test on its steps
        if t0 is None:
            return False
        eps = 4e-15 * max(1.0, abs(u))
        k = bisect.bisect_left(t0, u - eps) - 1
        return k >= 0 and bisect.bisect_right(t0, u + eps) - 1 == k

    def at_stop(self, t: float, y: np.ndarray):
        """Actions due at a scheduled time: kicks, the loop switching off, breakpoints."""
        changed = False
        while self.kick_i < len(self.kicks) and self.kicks[self.kick_i].t <= t * (1 + 1e-15):
            kick = self.kicks[self.kick_i]
            y = y.copy()
            y[kick.dof] += kick.dx
            y[self.n + kick.dof] += kick.dv
            self.event(t, EventKind.KICK, f"dof {kick.dof}")
            self.add_jump(t)
            self.kick_i += 1
            self.grounded.clear()
            self.unstuck.clear()
            if kick.dx != 0.0 or kick.dv != 0.0:
                self.unhold(t, y, kick.dof)
            changed = True
        if self.off_at is not None and t >= self.off_at * (1 - 1e-15):
            self.set_loop(t, False)
            changed = True
        if changed:
            self.sys.check_state(y[: self.n], tol=1e-12)
            y = self.settle(t, y)
        return y, self.f(t, y)

    def apply_event(self, t: float, y: np.ndarray, name: str, idx: int) -> np.ndarray:
        if name == "impact":
            return self.impact(t, y, idx)
        if name == "stick":
            y = self.stick(t, y, idx)
            # the friction force jumps from -f slip to the force that holds the element, or to
            # +f slip (a reversal): y' jumps, so the delayed terms are non-smooth at t + j T as
            # after the loop switching (a jump of y^(j + 1) there)
            self.add_jump(t, max(self.opt.breakpoint_depth - 1, 0))
            return y
        if name == "slip":
            self.unstick(t, y, idx)
            return y
        if name == "touchdown":
            return self.impact(t, y, idx, touchdown=True)
        if name == "release":
            self.mode = Mode(self.mode.contact - {idx}, self.mode.stuck, self.mode.slip)
            self.event(t, EventKind.RELEASE, f"stop {idx}")
            self.grounded.add(idx)
            return y
        if name == "loop_on":
            self.set_loop(t, True)
            return y
        raise AssertionError(name)

    def finish(self, t: float, status: Status, message: str) -> Trajectory:
        self.flush_chatter(t)
        if self.loop_intervals and math.isnan(self.loop_intervals[-1][1]):
            self.loop_intervals[-1][1] = t
        arrays = self.hist.freeze()
        li = np.array(self.loop_intervals, dtype=float).reshape(-1, 2)
        li.setflags(write=False)
        return Trajectory(
            system=self.sys,
            model=None,
            t_start=self.t_start,
            t_end=t,
            t0=arrays["t0"],
            h=arrays["h"],
            y0=arrays["y0"],
            F=arrays["F"],
            y_hist=self.hist.y_hist,
            history=self.hist.initial,
            impacts=ImpactTable.from_rows(self.impacts),
            loop_intervals=li,
            events=tuple(self.events),
            status=status,
            message=message,
            options=self.opt,
            loop_mode=self.loop_mode,
            info={"n_rejected": self.n_rejected, "n_fev": self.n_fev},
        )


def limit_status(code: int, t: float, max_steps: int) -> tuple[Status, str] | None:
    """The status and message of a compiled kernel's end code shared by both kernels.

    ``code`` one of :mod:`.codes`' ``ST_*``: the step limits, step underflow, divergence and
    rejection (the built-in and the general kernel end these the same way); None for any other
    code, which each caller maps itself.
    """
    if code == codes.ST_MAX_STEPS:
        return Status.MAX_STEPS, f"stopped at t = {t:.6g} after max_steps = {max_steps} steps"
    if code == codes.ST_UNDERFLOW:
        return Status.STEP_UNDERFLOW, f"step size underflow at t = {t:.17g}"
    if code == codes.ST_DIVERGED:
        return Status.DIVERGED, diverged_message(t)
    if code == codes.ST_REJECTED:
        return (
            Status.STEP_UNDERFLOW,
            f"no acceptable step at t = {t:.17g}: {MAX_REJECTED_IN_A_ROW} rejected in a row",
        )
    if code == codes.ST_MAX_REJECTED:
        return (
            Status.MAX_STEPS,
            f"stopped at t = {t:.6g} after max_steps = {max_steps} rejected steps",
        )
    return None


def integrate(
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
) -> Trajectory:
    """Integrate ``system`` from ``t_start`` to ``t_end`` (see :func:`vibroimpact.simulate`).

    ``initial``, if given, replaces the constant history ``y_hist`` for t < t_start: an object
    with ``evaluate(t, side)`` and ``jumps`` (e.g. :class:`~.history.OrbitHistory`).
    """
    check_run_arguments(loop_mode, kicks=kicks, n_dof=system.n_dof)
    sim = _Integrator(system, options, loop_mode, supervisor, kicks, t_start)
    try:
        # an overflowing state is detected and ends the run (Status.DIVERGED); numpy's
        # warnings on the way there say nothing more
        with np.errstate(over="ignore", invalid="ignore"):
            return sim.run(t_end, x0, v0, y_hist, initial)
    except (FloatingPointError, np.linalg.LinAlgError) as exc:  # pragma: no cover - defensive
        raise SimulationError(f"integration failed: {exc}") from exc
