"""Long runs in bounded memory: a run in segments that keeps its impacts, events and a trace.

``simulate(..., keep="events")`` (or ``keep=KeepEvents(...)``) runs the engine in segments of
bounded length and keeps, of each, what a long run is usually wanted for: every impact and
mode event, the state every ``sample_dt`` (the decimated trace), the settling time, and at the
end the dense record of the last delay (so ``state(t)`` works there on both sides of an impact).
The rest of the dense record is dropped once a segment is done, so the memory is
O(impacts + events + (t_end - t_start) / sample_dt + one segment), whatever t_end.

**The restart is exact.** Each segment starts where the previous one left off, from the
engine's own state there:

* at an impact time b of the previous segment, in free flight: the engine recomputes the
  right-hand side there from the right and schedules the impact's breakpoint windows around
  b + j T itself (from its jump, the history's ``start_jump``), as a continuous run does at an
  impact;
* its past is the previous segment's dense record over the last delay before b, passed as a
  tabulated initial history (:class:`SegmentHistory`, the form of the orbit-history start):
  the same steps, looked up with the same arithmetic;
* the breakpoint windows still pending at b (those of the jumps of the last
  ``breakpoint_depth`` delays, as the continuous run scheduled them: with adaptive
  breakpoints each impact's depth and widths from its jump) are the history's ``windows``;
* its first step is the accepted length of the step that started at b (``first_step``): the
  length the continuous run went on with, whether or not it was reached after rejections; if
  that step was clipped to a breakpoint, the length of the first step after it that ends at no
  scheduled stop (:func:`_first_step`).

What a continuous run carries and a tabulated restart cannot is kept away from b: a mass
resting on a stop (b in a 'contact' regime, no kick or contact event within one delay or
period of b), one that may still lie on another stop after a release or a slow or plastic
impact there (within a delay or period before b), a chatter sequence about to end (a chatter
event between b and the third impact after it: the mass held from an impact while its
'chatter' event is still pending, or the criterion firing at one of the next two impacts,
which reads the two impacts before each and so b and the one before it, not carried), a step
after b cut short by an event, two impacts at one time, a slow or plastic impact at b.
Friction elements and the supervised loop (whose state is more than the dense record) are
refused.

**The restart is checked.** Each segment runs past its boundary by at least
``(breakpoint_depth + 1)`` delays plus a period, and the next segment recomputes that overlap:
its steps must equal the previous segment's there to the bit (t0, h, y0, F), which also covers
every breakpoint pending at b. ``info["restart_mismatches"]`` lists the boundaries where they
did not (none is known; a segment without a usable impact restarts at an ordinary step
boundary instead, where the breakpoints the engine schedules at its start are spurious and the
run is then only within the tolerance of the continuous one: those appear there too).
"""

from __future__ import annotations

import dataclasses
import math
import os
from bisect import bisect_left, bisect_right
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError, SimulationError, check_real
from ..trajectory import DecimatedTrajectory, Event, ImpactTable, Status, Trajectory
from .codes import EventKind
from .dynamics import Dynamics, pack_model
from .history import dense_eval
from .integrator import breakpoint_tables, jump_windows, largest_step
from .options import SolverOptions

__all__ = [
    "KeepEvents",
    "SegmentHistory",
    "resolve_keep",
    "integrate_kept",
    "save_kept",
    "load_kept",
    "KEPT_FORMAT",
]

#: the default segment length, in excitation periods
SEGMENT_PERIODS = 512
#: the default sample interval of the trace, in excitation periods
SAMPLES_PER_PERIOD = 16
#: how many times a segment without a usable boundary is doubled before the run gives up
MAX_DOUBLINGS = 4


@dataclass(frozen=True)
class KeepEvents:
    """What a long run keeps: impacts, events, a trace every ``sample_dt``, the settling time.

    Parameters
    ----------
    sample_dt : float or None
        Interval of the decimated trace [s], > 0 (default: the excitation period / 16). The
        trace holds the state at ``t_start + k sample_dt`` (right limits), k = 0, 1, ...
    segment : float or None
        Length of the segments the run is computed in [s] (default: 512 excitation periods).
        At least ``4 (breakpoint_depth + 2)`` delays (and periods): each segment runs past its
        boundary by ``breakpoint_depth + 2`` of them to check the restart. Memory is linear in
        it; the recomputed overlap costs about ``(breakpoint_depth + 2) / segment`` delays.
    mu : float or None
        The threshold of the settling time computed on the way (default: the model's ``mu``;
        none is computed for a bare LinearSystem without one), > 0.
    settling : bool
        Compute the settling time on the way (default True). It samples every step 8 times,
        as :func:`~vibroimpact.analysis.settling_time` does: about 60 % of the integration's
        cost again on the paper's 1-DOF run (docs/engine.md, "Long runs").

    Examples
    --------
    >>> import vibroimpact as vi
    >>> model = vi.preset("paper-1dof", q=-0.01)
    >>> run = vi.simulate(model, t_end=300.0, keep=KeepEvents(segment=100.0))
    >>> run.info["segments"], run.info["restart_mismatches"]
    (4, [])
    >>> full = vi.simulate(model, t_end=300.0)
    >>> bool((run.impacts.t == full.impacts.t).all())
    True
    >>> [round(t, 1) for t in run.settling_time().per_dof]
    [37.9]
    """

    sample_dt: float | None = None
    segment: float | None = None
    mu: float | None = None
    settling: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.settling, bool):
            raise ParameterError("settling", self.settling, "must be True or False")
        for name in ("sample_dt", "segment", "mu"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_real(name, value, gt=0.0))


def resolve_keep(keep: Any) -> KeepEvents | None:
    """The :class:`KeepEvents` of ``simulate``'s ``keep`` argument (None: keep everything).

    Raises
    ------
    ParameterError
        For anything but 'all', 'events' or a KeepEvents.
    """
    if isinstance(keep, KeepEvents):
        return keep
    if isinstance(keep, str) and keep == "all":
        return None
    if isinstance(keep, str) and keep == "events":
        return KeepEvents()
    raise ParameterError(
        "keep", keep, "must be 'all' (the dense record), 'events' or a KeepEvents(...)"
    )


class SegmentHistory:
    """The dense record of the last delay before a segment's start, as its initial history.

    The engine's own steps ``(t0, h, y0, F)`` (both kernels prepend them to their history, the
    Python twin reads them through :meth:`evaluate`, as :class:`~.history.OrbitHistory`), the
    ``jumps`` before the start whose breakpoints may still be pending, and what the engine
    schedules at the start (:func:`.integrator.start_windows`): ``windows``, the pending
    breakpoint windows (end, start) of those jumps as the continuous run scheduled them
    (widths included), and ``start_jump``, the jump of the impact the segment starts at (inf:
    not at an impact, the start's breakpoints exact). Before the first step, the constant
    history ``y_hist`` (never looked up: the steps cover a delay and more).
    """

    def __init__(self, t0, h, y0, F, jumps, y_hist, windows=(), start_jump=math.inf):
        self.t0 = np.array(t0, dtype=float)
        self.h = np.array(h, dtype=float)
        self.y0 = np.array(y0, dtype=float)
        self.F = np.array(F, dtype=float)
        self.jumps = tuple(float(j) for j in jumps)
        self.windows = tuple((float(e), float(s)) for e, s in windows)
        self.start_jump = float(start_jump)
        self.y_hist = np.array(y_hist, dtype=float)
        self._t0 = self.t0.tolist()

    def evaluate(self, t: float, side: int) -> np.ndarray:
        """The state at t before the start, as :meth:`~.history.History.evaluate`."""
        eps = 4e-15 * max(1.0, abs(t)) if side != 0 else 0.0
        if side >= 0:
            k = bisect_right(self._t0, t + eps) - 1
        else:
            k = bisect_left(self._t0, t - eps) - 1
        if k < 0:
            return self.y_hist.copy()
        th = (t - self._t0[k]) / self.h[k]
        if th > 1.0:
            th = 1.0
        return dense_eval(th, self.y0[k], self.F[k])


@dataclass
class _Segment:
    """Where a segment starts: time, state, past, first step, and the steps to check."""

    t: float
    y: np.ndarray
    history: Any
    first_step: float | None
    check: tuple[np.ndarray, ...] | None = None  # the previous segment's steps from t on


def _settings(system: Any, options: SolverOptions, keep: KeepEvents, loop_mode: str) -> dict:
    P = float(system.period)
    T = float(system.delay)
    delayed = bool(system.has_loop and loop_mode != "off")
    span = max(T, P)
    W = (options.breakpoint_depth + 1) * span
    sample_dt = keep.sample_dt if keep.sample_dt is not None else P / SAMPLES_PER_PERIOD
    segment = keep.segment if keep.segment is not None else SEGMENT_PERIODS * P
    shortest = 4.0 * (options.breakpoint_depth + 2) * span
    if segment < shortest:
        raise ParameterError(
            "segment",
            segment,
            f"must be >= {shortest:.6g} s: 4 (breakpoint_depth + 2) delays or periods "
            "(each segment overlaps the next by breakpoint_depth + 2 of them)",
        )
    # the engine's longest step (_Integrator.h_max): the last trial step that can reach the end
    h_max = largest_step(system, options, delayed)
    # the breakpoint windows of the jumps, as the engine schedules them (both twins)
    tables = breakpoint_tables(pack_model(Dynamics(system)), h_max, options)
    return dict(
        P=P, T=T, span=span, delayed=delayed, W=W, sample_dt=sample_dt, segment=segment,
        h_max=h_max, depth=options.breakpoint_depth, tables=tables,
    )  # fmt: skip


def check_segmentable(system: Any, loop_mode: str, supervisor: Any) -> None:
    """Refuse what a segmented run cannot restart exactly (friction, a supervised loop)."""
    if system.friction:
        raise ParameterError(
            "keep",
            "events",
            "cannot run a system with friction elements (their stick/slip state is not in "
            "the dense record a segment restarts from): use keep='all'",
        )
    if supervisor is not None or loop_mode == "supervised":
        raise ParameterError(
            "keep",
            "events",
            "cannot run a supervised loop (its on/off state and timers are not in the dense "
            "record a segment restarts from): use keep='all' or loop='on'/'off'",
        )


def integrate_kept(
    run: Callable[..., Trajectory],
    system: Any,
    t_end: float,
    *,
    x0: np.ndarray,
    v0: np.ndarray,
    y_hist: np.ndarray,
    t_start: float,
    options: SolverOptions,
    loop_mode: str,
    supervisor: Any = None,
    kicks: tuple = (),
    initial: Any = None,
    keep: KeepEvents,
    mu: float | None = None,
) -> DecimatedTrajectory:
    """Run ``run`` (an engine's ``integrate``) in segments, keeping impacts, events and a trace.

    Parameters
    ----------
    run : callable
        :func:`~.integrator.integrate`, :func:`~.compiled.integrate_compiled` or
        :func:`~.compiled.integrate_auto`: what runs each segment.
    system, t_end, x0, v0, y_hist, t_start, options, loop_mode, supervisor, kicks, initial
        As for :func:`~.integrator.integrate`.
    keep : KeepEvents
    mu : float, optional
        The settling threshold when ``keep.mu`` is None (the model's); None: no settling time.

    Returns
    -------
    DecimatedTrajectory
    """
    check_segmentable(system, loop_mode, supervisor)
    cfg = _settings(system, options, keep, loop_mode)
    mu = keep.mu if keep.mu is not None else mu
    n = system.n_dof
    dim = 2 * n
    t_start, t_end = float(t_start), float(t_end)
    n_samples = int(np.floor((t_end - t_start) / cfg["sample_dt"])) + 1
    sample_t = t_start + cfg["sample_dt"] * np.arange(n_samples)
    sample_y = np.empty((n_samples, dim))
    settle = None
    if mu is not None and keep.settling:
        settle = _Settling(mu, cfg["T"], tuple(system.names), t_start)
    acc = _Kept(initial, t_start, cfg["W"])
    start = _Segment(t_start, np.concatenate([x0, v0]).astype(float), initial, options.first_step)
    length = cfg["segment"]
    while True:
        a = start.t
        e = min(t_end, a + length)
        seg_options = dataclasses.replace(
            options,
            first_step=start.first_step,
            max_steps=max(1, options.max_steps - acc.n_steps),
        )
        seg = run(
            system,
            e,
            x0=start.y[:n],
            v0=start.y[n:],
            y_hist=y_hist,
            t_start=a,
            options=seg_options,
            loop_mode=loop_mode,
            supervisor=None,
            kicks=tuple(k for k in kicks if k.t > a) if a > t_start else tuple(kicks),
            initial=start.history,
        )
        acc.account(seg)
        if start.check is not None:
            acc.verify(a, start.check, seg)
            start.check = None
        local = _joined(start.history, seg) if a > t_start else seg
        last = seg.status is not Status.SUCCESS or e >= t_end
        found = None if last else _boundary(local, seg, a, e, cfg, options, acc)
        if not last and found is None and length < cfg["segment"] * 2**MAX_DOUBLINGS:
            length *= 2.0  # no free-flight impact to restart from: run this segment longer
            continue
        if not last and found is None:
            found = _plain_boundary(local, a, e, cfg, acc)  # restarts inexactly (flagged)
            if found is None:
                raise SimulationError(
                    f"keep='events': no free-flight boundary in [{a:.6g}, {e:.6g}] s (masses "
                    "rest on a stop or chatter throughout): run with keep='all'"
                )
        b_idx = None if found is None else found[0]
        b = float(local.t0[b_idx]) if b_idx is not None else float(seg.t_end)
        lo = int(np.searchsorted(sample_t, a, side="left"))
        hi = int(
            np.searchsorted(sample_t, seg.t_end if last else b, side="right" if last else "left")
        )
        if hi > lo:
            sample_y[lo:hi] = local.state(sample_t[lo:hi])
        if settle is not None:
            settle.update(local, a, b, seg.t_end if last else None)
        acc.keep(seg, b, last)
        if last:
            return acc.result(
                seg,
                local,
                system,
                t_start,
                y_hist,
                initial,
                options,
                loop_mode,
                cfg,
                sample_t[:hi],  # views: the trace is the run's largest array
                sample_y[:hi],
                settle,
            )
        start = acc.next_start(local, found[0], found[1], cfg, y_hist)
        length = cfg["segment"]


def _joined(history: SegmentHistory, seg: Trajectory) -> Trajectory:
    """The segment's Trajectory with its past steps in front (lookups as in the whole run)."""
    return dataclasses.replace(
        seg,
        t0=np.concatenate([history.t0, seg.t0]),
        h=np.concatenate([history.h, seg.h]),
        y0=np.concatenate([history.y0, seg.y0]),
        F=np.concatenate([history.F, seg.F]),
        history=None,
    )


def _near(times: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each interval [lo_i, hi_i] holds one of the sorted ``times``."""
    return np.searchsorted(times, hi, side="right") > np.searchsorted(times, lo, side="left")


def _boundary(local, seg, a, e, cfg, options, acc) -> tuple[int, float] | None:
    """The step of ``local`` starting at the latest usable impact and the first step, or None.

    Usable (see the module docstring): at least a delay and a period after ``a`` and an overlap
    before ``e``; alone at its time, neither slow nor plastic; in a 'free' regime; no kick or
    contact event, nor a release of, or a slow or plastic impact at, another stop (a mass that
    may still lie there) within one delay or period before it; no chatter event from it to the
    third impact after it (a sequence ending there, or a criterion that reads the impacts
    before it); followed by a step not cut short by an event.
    """
    W, P, T, X = cfg["W"], cfg["P"], cfg["T"], cfg["span"]
    imp = seg.impacts
    if len(imp) == 0:
        return None
    ti, stop = imp.t, imp.stop
    ok = (ti >= a + T + P) & (ti <= e - W - P)
    ok &= (imp.v_plus != 0.0) & (imp.v_minus > options.chatter_velocity)
    ok &= np.concatenate([[True], np.diff(ti) > 0]) & np.concatenate([np.diff(ti) > 0, [True]])
    for lo, hi, label in seg.regimes():  # a mass resting on a stop
        if label != "free":
            ok &= (ti < lo) | (ti > hi)
    kinds = np.array([str(ev.kind) for ev in seg.events], dtype=object)
    ev_t = np.array([float(ev.t) for ev in seg.events])
    ev_stop = np.array(
        [int(ev.detail.split()[-1]) if ev.detail.startswith("stop") else -1 for ev in seg.events]
    )
    sharp = (kinds == EventKind.KICK) | (kinds == EventKind.CONTACT)
    if np.any(sharp):
        ok &= ~_near(np.sort(ev_t[sharp]), ti - X, ti + X)
    slow = (imp.v_plus == 0.0) | (imp.v_minus <= options.chatter_velocity)
    lying_t = np.concatenate([ev_t[kinds == EventKind.RELEASE], ti[slow]])
    lying_stop = np.concatenate([ev_stop[kinds == EventKind.RELEASE], stop[slow]])
    for j in np.unique(lying_stop):
        near = _near(np.sort(lying_t[lying_stop == j]), ti - X, ti)
        ok &= ~(near & (stop != j))
    chatter_t = np.sort(ev_t[kinds == EventKind.CHATTER])
    if chatter_t.size:
        third = np.concatenate([ti[3:], np.full(min(3, ti.size), e)])
        ok &= ~_near(chatter_t, ti, third)
    marks = np.sort(np.concatenate([ti, ev_t]))
    kicks = [(t, math.inf) for t in ev_t[kinds == EventKind.KICK].tolist()]
    stops = _stops(acc.jumps + _impact_jumps(seg, np.ones(len(imp), bool)) + kicks, cfg)
    for k in np.nonzero(ok)[0][::-1]:
        i = int(np.searchsorted(local.t0, ti[k]))
        if i + 3 >= local.t0.size or local.t0[i] != ti[k]:
            continue
        fs = _first_step(local, i, marks, stops)
        if fs is not None:
            return i, fs
    return None


def _stops(jumps: list[tuple[float, float]], cfg: dict) -> np.ndarray:
    """The scheduled stops the jumps (t_j, dy_j) (and kicks) make, sorted.

    The ends of their breakpoint windows (:func:`.integrator.jump_windows`: t_j + j T, or
    t_j + j T + w for an impact's adaptive window), computed as the engine computes them, so a
    step the engine clipped to one ends exactly at an element; the kicks themselves are stops
    too.
    """
    pts = [float(t) for t, _ in jumps]
    if cfg["delayed"]:
        T, depth, tables, h_max = cfg["T"], cfg["depth"], cfg["tables"], cfg["h_max"]
        for t, dy in jumps:
            pts += [e for e, _ in jump_windows(t, dy, T, depth, tables, h_max)]
    return np.unique(np.array(pts, dtype=float))


def _impact_jumps(seg: Trajectory, sel: np.ndarray) -> list[tuple[float, float]]:
    """The impacts ``sel`` of a segment as jumps (t, dy), dy the engine's jump of the state.

    The jump :func:`.integrator.jump_size` measures at an impact is its velocity's,
    |v_plus - v_minus| (the position is set to the stop's, a change at round-off), or
    v_minus where the mass rests on the stop after it (the end of a chatter sequence at its
    accumulation point, whose row holds the v_plus of Newton's law): the velocity of the step
    that starts there is zero.
    """
    imp = seg.impacts
    n = seg.system.n_dof
    out = []
    for k in np.nonzero(sel)[0]:
        t, vm, vp = float(imp.t[k]), float(imp.v_minus[k]), float(imp.v_plus[k])
        i = int(np.searchsorted(seg.t0, t))
        rests = i < seg.t0.size and seg.t0[i] == t and seg.y0[i][n + int(imp.dof[k])] == 0.0
        out.append((t, vm if rests else abs(vp - vm)))
    return out


def _first_step(local: Trajectory, i: int, marks: np.ndarray, stops: np.ndarray) -> float | None:
    """The first step to restart with at ``local.t0[i]``: a proposal the run's steps repeat.

    A step that ends at no scheduled stop: its accepted length (the proposal, or what the
    rejections made of it, which a restart proposing it repeats). A step clipped to a stop (a
    breakpoint t_j + j T, a kick: ``stops``): the run went on with a length that may be its
    proposal (:func:`.integrator.next_step`: after a clip too short to measure the next step),
    which the record does not hold; a restart proposing the length of the next step that
    ends at no stop (at least the clipped lengths before it) clips to the same stops and hands
    the same lengths on. None where a step that matters ends at an event (cut short by it: its
    length is not the proposal) or no step within 8 ends away from a stop.
    """
    fs = 0.0
    for j in range(i, min(i + 8, local.t0.size - 1)):
        end = local.t0[j] + local.h[j]
        m = int(np.searchsorted(marks, end))
        if m < marks.size and marks[m] == end:
            return None  # the step ends at an event
        fs = max(fs, float(local.h[j]))
        k = int(np.searchsorted(stops, local.t0[j + 1]))
        if not (k < stops.size and stops[k] == local.t0[j + 1]):
            return fs
    return None


def _plain_boundary(local, a, e, cfg, acc) -> tuple[int, float] | None:
    """A step boundary in free flight when no impact qualifies (inexact restart, flagged)."""
    W, P, T = cfg["W"], cfg["P"], cfg["T"]
    ev_t = np.sort(np.array(acc.recent_events + [float(ev.t) for ev in local.events]))
    marks = np.sort(np.concatenate([local.impacts.t, ev_t]))
    t0 = local.t0
    for i in range(t0.size - 4, 0, -1):
        b = t0[i]
        if b > e - W - P:
            continue
        if b < a + T + P:
            return None
        X = cfg["span"]
        if ev_t.size and _near(ev_t, np.array([b - X]), np.array([b + X]))[0]:
            continue
        jumps = acc.jumps + _impact_jumps(local, np.ones(len(local.impacts), bool))
        fs = _first_step(local, i, marks, _stops(jumps, cfg))
        if fs is not None:
            acc.inexact.append(float(b))
            return i, fs
    return None


class _Kept:
    """What the run keeps as it goes: impacts, events, jumps, counters, restart checks."""

    def __init__(self, initial: Any, t_start: float, W: float):
        self.W = W
        self.imp: list[np.ndarray] = []
        self.events: list[Event] = []
        # (t, dy): the jumps whose breakpoints may be pending (dy = inf: scheduled exactly)
        self.jumps: list[tuple[float, float]] = [
            (float(t), math.inf) for t in getattr(initial, "jumps", ())
        ] + [(float(t_start), math.inf)]
        self.recent_events: list[float] = []
        self.recent_bad: list[float] = []
        self.n_steps = 0
        self.n_rejected = 0
        self.n_fev = 0
        self.recomputed = 0
        self.segments = 0
        self.engines: dict[str, int] = {}
        self.fallbacks: list[str] = []
        self.mismatches: list[float] = []
        self.inexact: list[float] = []

    def account(self, seg: Trajectory) -> None:
        """Count a segment's work (every segment run, overlaps included)."""
        self.segments += 1
        self.n_rejected += int(seg.info.get("n_rejected", 0))
        self.n_fev += int(seg.info.get("n_fev", 0))
        name = str(seg.info.get("engine", "python"))
        self.engines[name] = self.engines.get(name, 0) + 1
        if "fallback" in seg.info:
            self.fallbacks.append(str(seg.info["fallback"]))

    def verify(self, a: float, check: tuple[np.ndarray, ...], seg: Trajectory) -> None:
        """Compare the overlap's steps, as the previous segment took them, with this one's."""
        m = min(check[0].size, seg.t0.size)
        self.recomputed += m
        same = check[0].size <= seg.t0.size or seg.status is not Status.SUCCESS
        for old, new in zip(check, (seg.t0, seg.h, seg.y0, seg.F), strict=True):
            same = same and np.array_equal(old[:m], new[:m])
        if not same:
            self.mismatches.append(a)

    def keep(self, seg: Trajectory, b: float, last: bool) -> None:
        """Keep the impacts (to b included), events (before b) and step count of a segment."""
        imp = seg.impacts
        sel = np.ones(len(imp), bool) if last else imp.t <= b
        self.imp.append(
            np.column_stack([imp.t[sel], imp.dof[sel], imp.stop[sel], imp.v_minus[sel],
                             imp.v_plus[sel]])
        )  # fmt: skip
        evs = [ev for ev in seg.events if last or ev.t < b]
        self.events.extend(evs)
        self.n_steps += int(seg.t0.size if last else np.count_nonzero(seg.t0 < b))
        horizon = b - 2.0 * self.W
        bad = (imp.v_plus[sel] == 0.0) | (imp.v_minus[sel] <= seg.options.chatter_velocity)
        self.recent_bad = [t for t in self.recent_bad if t >= horizon]
        self.recent_bad += [float(t) for t in imp.t[sel][bad]]
        self.recent_events = [t for t in self.recent_events if t >= horizon]
        self.recent_events += [float(ev.t) for ev in evs]
        kicks = [(float(ev.t), math.inf) for ev in evs if ev.kind == EventKind.KICK]
        self.jumps = [jump for jump in self.jumps if jump[0] >= horizon]
        self.jumps += sorted(_impact_jumps(seg, sel) + kicks)

    def next_start(
        self, local: Trajectory, i: int, first_step: float, cfg: dict, y_hist: np.ndarray
    ) -> _Segment:
        """The next segment's start: the step ``i`` of ``local`` begins at its impact."""
        b = float(local.t0[i])
        T = cfg["T"]
        ends = local.t0 + local.h
        # the steps back to one before the one holding b - T (lookups reach b - T - 4e-15 |t|)
        w0 = max(0, int(np.searchsorted(ends, b - T - 1e-12 * max(1.0, abs(b)))) - 1)
        jumps = [jump for jump in self.jumps if jump[0] < b]
        # the impact at b, if the segment starts at one (else an inexact restart: exact start)
        start_jump = next((dy for t, dy in self.jumps if t == b), math.inf)
        windows = []
        if cfg["delayed"]:
            T, depth, tables, h_max = cfg["T"], cfg["depth"], cfg["tables"], cfg["h_max"]
            for t, dy in jumps:
                windows += jump_windows(t, dy, T, depth, tables, h_max)
        hist = SegmentHistory(
            local.t0[w0:i], local.h[w0:i], local.y0[w0:i], local.F[w0:i],
            [t for t, _ in jumps], y_hist, windows, start_jump,
        )  # fmt: skip
        # a trial step cut at the segment's end (and an event step refined from it) is not the
        # continuous run's: compare the steps that start more than the longest step before it
        e = float(local.t_end)
        stop = int(np.searchsorted(local.t0, e - cfg["h_max"] - 1e-14 * max(1.0, abs(e))))
        check = tuple(np.array(x[i:stop]) for x in (local.t0, local.h, local.y0, local.F))
        return _Segment(b, np.array(local.y0[i]), hist, first_step, check)

    def result(
        self,
        seg,
        local,
        system,
        t_start,
        y_hist,
        initial,
        options,
        loop_mode,
        cfg,
        sample_t,
        sample_y,
        settle,
    ) -> DecimatedTrajectory:
        """The :class:`DecimatedTrajectory` of the finished run (``seg`` the last segment)."""
        rows = (
            np.concatenate([r.reshape(-1, 5) for r in self.imp]) if self.imp else np.empty((0, 5))
        )
        impacts = ImpactTable(
            t=rows[:, 0].copy(),
            dof=rows[:, 1].astype(int),
            stop=rows[:, 2].astype(int),
            v_minus=rows[:, 3].copy(),
            v_plus=rows[:, 4].copy(),
        )
        for arr in (impacts.t, impacts.dof, impacts.stop, impacts.v_minus, impacts.v_plus):
            arr.setflags(write=False)
        t_end = float(seg.t_end)
        ends = local.t0 + local.h
        w0 = max(0, int(np.searchsorted(ends, t_end - cfg["T"] - 1e-12 * max(1.0, t_end))) - 1)
        if local.t0.size == 0:
            tail = dataclasses.replace(local, history=initial)
        else:
            tail = dataclasses.replace(
                local,
                t_start=float(local.t0[w0]),
                t0=local.t0[w0:].copy(),
                h=local.h[w0:].copy(),
                y0=local.y0[w0:].copy(),
                F=local.F[w0:].copy(),
                history=None,
                impacts=ImpactTable.from_rows([]),
                events=(),
            )
        li = np.array([[t_start, t_end]] if loop_mode == "on" else [], float).reshape(-1, 2)
        for arr in (li, sample_t, sample_y):
            arr.setflags(write=False)
        engine = next(iter(self.engines)) if len(self.engines) == 1 else "mixed"
        info: dict[str, Any] = {
            "n_rejected": self.n_rejected,
            "n_fev": self.n_fev,
            "engine": engine,
            "n_steps": self.n_steps,
            "segments": self.segments,
            "recomputed_steps": self.recomputed,
            "restart_mismatches": list(self.mismatches),
            "inexact_restarts": list(self.inexact),
            "keep": "events",
            "sample_dt": cfg["sample_dt"],
            "segment": cfg["segment"],
        }
        if self.fallbacks:
            info["fallback"] = self.fallbacks[0]
        # a segment's max_steps is what the run had left: the message names the run's
        message = seg.message.replace(
            f"max_steps = {seg.options.max_steps} ", f"max_steps = {options.max_steps} "
        )
        return DecimatedTrajectory(
            system=system,
            model=None,
            t_start=t_start,
            t_end=t_end,
            y_hist=np.array(y_hist, dtype=float),
            impacts=impacts,
            loop_intervals=li,
            events=tuple(self.events),
            status=seg.status,
            message=message,
            options=options,
            loop_mode=loop_mode,
            history=initial,
            info=info,
            sample_dt=float(cfg["sample_dt"]),
            sample_t=sample_t,
            sample_y=sample_y,
            tail=tail,
            settling=None if settle is None else settle.result(t_end),
        )


class _Settling:
    """:func:`vibroimpact.analysis.settling_time` computed segment by segment.

    The same samples (8 a step), the same lookups and the same root finding as on the whole
    run, on each segment's steps with its past in front, so the result is the same number: the
    last upward crossing of mu is located in the segment where it lies and kept until a later
    segment has one.
    """

    #: steps per block of samples
    CHUNK = 256

    def __init__(self, mu: float, T: float, names: tuple[str, ...], t_start: float):
        n = len(names)
        self.names = tuple(names)
        self.mu = check_real("mu", mu, gt=0.0)
        self.T = T
        self.cols = list(range(n))
        self.t_start = t_start
        self.theta = np.linspace(0.0, 1.0, 9)[:-1]
        # per DOF: (time of the last sample at or above mu, its crossing, is it the end sample)
        self.last: list[tuple[float, float, bool] | None] = [None] * n

    def _part(self, traj: Trajectory, tt: np.ndarray) -> np.ndarray:
        # settling_time's part(): state(tt)[:, cols], evaluated for the displacements only
        # (the same operations on each column, so the same bits)
        return traj.dense_columns(np.atleast_1d(tt), "right", slice(0, len(self.cols)))

    def _samples(self, local, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sample times of the steps ``rows`` and the state columns there (settling's)."""
        t0, h = local.t0[rows], local.h[rows]
        t = (t0[:, None] + h[:, None] * self.theta[None, :]).ravel()
        y0 = local.y0[rows][:, self.cols]
        F = local.F[rows][:, :, self.cols]
        x_now = np.empty((rows.size, self.theta.size, len(self.cols)))
        for j, th in enumerate(self.theta):
            x_now[:, j] = dense_eval(th, y0, F)
        return t, x_now.reshape(-1, len(self.cols))

    def update(self, local, a: float, b: float, t_end: float | None) -> None:
        """Samples of the steps of ``local`` in [a, b) (to t_end, and t_end, for the last).

        In blocks of ``CHUNK`` steps, so that the lookups' temporaries stay small.
        """
        from scipy.optimize import brentq

        if t_end is None:
            rows = np.nonzero((local.t0 >= a) & (local.t0 < b))[0]
        else:
            rows = np.nonzero(local.t0 >= a)[0]
        found: list[tuple[float, float, bool] | None] = [None] * len(self.cols)
        starts = list(range(0, rows.size, self.CHUNK)) or [0]
        for c0 in starts:
            r = rows[c0 : c0 + self.CHUNK]
            more = c0 + self.CHUNK < rows.size
            t, x_now = self._samples(local, r)
            if t_end is not None and not more:
                t = np.append(t, t_end)
                x_now = np.concatenate([x_now, self._part(local, np.array([t_end]))])
            if t.size == 0:
                continue
            e = np.abs(x_now - self._part(local, t - self.T))
            # the sample after the block: the next step's start (theta 0), b for the last
            t_after = float(local.t0[rows[c0 + self.CHUNK]]) if more else b
            for i in range(len(self.cols)):
                above = np.nonzero(e[:, i] >= self.mu)[0]
                if above.size:
                    k = int(above[-1])
                    at_end = t_end is not None and not more and k == t.size - 1
                    t_next = float(t[k + 1]) if k + 1 < t.size else t_after
                    found[i] = (float(t[k]), t_next, at_end)
        for i, rec in enumerate(found):
            if rec is None:
                continue
            t_k, t_next, at_end = rec
            if at_end:
                self.last[i] = (t_k, math.nan, True)
                continue

            def g(tt, i=i):
                d = self._part(local, np.array([tt])) - self._part(local, np.array([tt - self.T]))
                return float(abs(d[0, i]) - self.mu)

            try:
                c = float(brentq(g, t_k, t_next, xtol=1e-12))
            except ValueError:  # a jump: the sample time, as settling_time takes it
                c = t_next
            self.last[i] = (t_k, c, False)

    def result(self, t_end: float) -> Any:
        """The :class:`~vibroimpact.analysis.SettlingTime` of the whole run."""
        from ..analysis.settling import SettlingTime

        out: list[float | None] = []
        for rec in self.last:
            if rec is None:
                out.append(float(self.t_start))
            elif rec[2] or rec[0] > t_end - self.T:
                out.append(None)
            else:
                out.append(rec[1])
        return SettlingTime(mu=self.mu, per_dof=tuple(out), names=self.names)


# --- files ------------------------------------------------------------------------------------
#: the ``format`` attribute of a kept run's NetCDF file
KEPT_FORMAT = "vibroimpact.kept_run"
KEPT_VERSION = 1


def save_kept(run: DecimatedTrajectory, path: str | os.PathLike) -> Path:
    """Write a kept run (``keep='events'``) to a NetCDF file: what it kept, nothing else.

    The impacts, the events, the trace (``sample_t``, ``sample_y``), the dense record of the
    last delay (``tail_*``), the status, the settling time, the system and the provenance
    attributes (:func:`kept_dataset`); :func:`load_kept` reads it back. A run started on a
    periodic orbit's history is written with that history by
    :func:`vibroimpact.io.save_kept_run`.

    Parameters
    ----------
    run : DecimatedTrajectory
    path : str or path-like
        A ``.nc`` file.

    Returns
    -------
    Path
    """
    from .. import io

    if isinstance(run, DecimatedTrajectory) and run.history is not None:
        raise ParameterError(
            "run",
            "history",
            "started on a tabulated history: written with it by vibroimpact.io.save_kept_run",
        )
    return io.write_netcdf(kept_dataset(run), path)


def kept_dataset(run: DecimatedTrajectory) -> Any:
    """The dataset :func:`save_kept` writes: what the run kept, without its initial history.

    A run started on a tabulated history (``run.history``) gives the same variables; the
    history's own variables are :func:`vibroimpact.io.save_kept_run`'s to add.

    Parameters
    ----------
    run : DecimatedTrajectory

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    from .. import io
    from ..serialize import dumps, provenance

    if not isinstance(run, DecimatedTrajectory):
        raise ParameterError("run", type(run).__name__, "must be a DecimatedTrajectory")
    tail = run.tail
    if tail.history is not None:  # the tail's own steps are what the file keeps of it
        tail = dataclasses.replace(tail, history=None)
    n2 = run.sample_y.shape[1]
    # the tail as a dense trajectory gives the system's variables and attributes
    full = io.trajectory_dataset(tail)
    skip = ("t0", "h", "y0", "F")
    variables: dict[str, Any] = {
        name: full[name]
        for name in full.data_vars
        if name not in skip and not name.startswith(("impact_", "event_"))
    }
    imp = run.impacts
    variables.update(
        {
            "tail_t0": (("tail_step",), np.asarray(tail.t0, float)),
            "tail_h": (("tail_step",), np.asarray(tail.h, float)),
            "tail_y0": (("tail_step", "state"), np.asarray(tail.y0, float).reshape(-1, n2)),
            "tail_F": (("tail_step", "stage", "state"), np.asarray(tail.F, float)),
            "sample_t": (("sample",), np.asarray(run.sample_t, float)),
            "sample_y": (("sample", "state"), np.asarray(run.sample_y, float).reshape(-1, n2)),
            "impact_t": (("impact",), np.asarray(imp.t, float)),
            "impact_dof": (("impact",), np.asarray(imp.dof, np.int64)),
            "impact_stop": (("impact",), np.asarray(imp.stop, np.int64)),
            "impact_v_minus": (("impact",), np.asarray(imp.v_minus, float)),
            "impact_v_plus": (("impact",), np.asarray(imp.v_plus, float)),
            "event_t": (("event",), np.array([float(e.t) for e in run.events], dtype=float)),
            "event_kind": (("event",), np.array([e.kind for e in run.events], dtype=object)),
            "event_detail": (("event",), np.array([e.detail for e in run.events], dtype=object)),
        }
    )
    ds = xr.Dataset(variables)
    attrs = dict(full.attrs)
    attrs.update(provenance(KEPT_FORMAT, KEPT_VERSION, run.model))
    attrs.update(
        {
            "t_start": float(run.t_start),
            "t_end": float(run.t_end),
            "tail_start": float(tail.t_start),
            "status": run.status.value,
            "message": str(run.message),
            "info": dumps(run.info),
            "sample_dt": float(run.sample_dt),
            "settling": dumps(
                None
                if run.settling is None
                else {"mu": run.settling.mu, "per_dof": list(run.settling.per_dof)}
            ),
        }
    )
    ds.attrs = attrs
    return ds


def load_kept(path: str | os.PathLike) -> DecimatedTrajectory:
    """Read a kept run written by :func:`save_kept`.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    DecimatedTrajectory
        Equal to the run saved (the same arrays, to the bit).
    """
    from .. import io

    path = Path(path)
    return kept_from_dataset(io.open_result(path, "kept run"), path)


def kept_from_dataset(ds: Any, path: str | os.PathLike) -> DecimatedTrajectory:
    """The kept run a dataset of :func:`kept_dataset` holds (``path``: for messages).

    Its ``history`` is None: :func:`vibroimpact.io.load_kept_run` restores an orbit history.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or path-like

    Returns
    -------
    DecimatedTrajectory
    """
    import json

    from .. import io
    from ..analysis.settling import SettlingTime
    from ..serialize import rebuild_model

    io.check_format(ds, Path(path), KEPT_FORMAT, KEPT_VERSION, "kept run")
    a = ds.attrs

    def arr(name: str, dtype: Any = float) -> np.ndarray:
        out = np.asarray(ds[name].values, dtype=dtype)
        out.setflags(write=False)
        return out

    system = io.system_from_dataset(ds)
    n2 = ds.sizes["state"]
    n_events = ds.sizes.get("event", 0)
    events = tuple(
        Event(float(t), k, d)  # type: ignore[arg-type]
        for t, k, d in zip(
            arr("event_t").reshape(n_events),
            io.decode_strings(ds["event_kind"].values) if n_events else [],
            io.decode_strings(ds["event_detail"].values) if n_events else [],
            strict=True,
        )
    )
    options = io.options_from_attrs(a)
    status = Status(a["status"])
    model = rebuild_model(a)
    tail = Trajectory(
        system=system,
        model=model,
        t_start=float(a["tail_start"]),
        t_end=float(a["t_end"]),
        t0=arr("tail_t0"),
        h=arr("tail_h"),
        y0=arr("tail_y0").reshape(-1, n2),
        F=arr("tail_F"),
        y_hist=arr("y_hist").copy(),
        impacts=ImpactTable.from_rows([]),
        loop_intervals=arr("loop_intervals").reshape(-1, 2),
        events=(),
        status=status,
        message=str(a["message"]),
        options=options,
        loop_mode=str(a.get("loop_mode", "on")),
    )
    st = json.loads(a.get("settling", "null"))
    return DecimatedTrajectory(
        system=system,
        model=model,
        t_start=float(a["t_start"]),
        t_end=float(a["t_end"]),
        y_hist=arr("y_hist").copy(),
        impacts=ImpactTable(
            t=arr("impact_t"),
            dof=arr("impact_dof", int),
            stop=arr("impact_stop", int),
            v_minus=arr("impact_v_minus"),
            v_plus=arr("impact_v_plus"),
        ),
        loop_intervals=arr("loop_intervals").reshape(-1, 2),
        events=events,
        status=status,
        message=str(a["message"]),
        options=options,
        loop_mode=str(a.get("loop_mode", "on")),
        history=None,
        info=json.loads(a.get("info", "{}")),
        sample_dt=float(a["sample_dt"]),
        sample_t=arr("sample_t"),
        sample_y=arr("sample_y").reshape(-1, n2),
        tail=tail,
        settling=None
        if st is None
        else SettlingTime(
            mu=float(st["mu"]),
            per_dof=tuple(st["per_dof"]),
            names=tuple(system.names),
        ),
    )
