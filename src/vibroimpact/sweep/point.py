"""One point of a sweep: simulate it and summarise its kept window (see :mod:`vibroimpact.sweep`).

A point depends only on its model, the :class:`~vibroimpact.sweep.SweepSettings` and the
:class:`~vibroimpact.SolverOptions`, so it gives the same result in whatever process it runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..engine.options import SolverOptions
from ..errors import VibroimpactError
from . import summary as _summary
from .settings import SweepSettings

__all__ = [
    "classify_impacts",
    "compute_point",
    "summarise",
    "stick_fraction",
    "CLASSIFICATIONS",
    "CLASS_DESCRIPTIONS",
    "CHATTER_IMPACTS_PER_PERIOD",
]

#: The values the ``classification`` variable takes ('period-n' stands for 'period-1', ...).
CLASSIFICATIONS: tuple[str, ...] = (
    "no impact",
    "contact",
    "period-n",
    "chatter",
    "stick-slip",
    "irregular",
    "failed",
)

#: What each class means, in the order the classification checks them (the README and
#: docs/sweeps.md print this table).
CLASS_DESCRIPTIONS: dict[str, str] = {
    "failed": "the run raised, or ended early without a chatter or sticking diagnosis",
    "contact": "no impact in the kept window and a mass rests on a stop in it (pressed there "
    "by the net force)",
    "chatter": "the engine reports a chatter sequence or a mass coming to rest on a stop in "
    "the window (or in its stop message), or at least CHATTER_IMPACTS_PER_PERIOD impacts per "
    "period",
    "stick-slip": "a friction element sticks during the window (stick_fraction > 0): it "
    "alternates sticking and slipping, or stays stuck",
    "no impact": "no impact in the window, nothing rests on a stop and no friction sticks",
    "period-n": "the window's impacts repeat after n excitation periods (period-1, period-2, ...)",
    "irregular": "impacts that do not repeat within periods_kept // 2 periods",
}

#: A window with at least this many impacts per excitation period is classified 'chatter'.
CHATTER_IMPACTS_PER_PERIOD: int = 20

#: The float-valued fields of a point's result (NaN where undefined; JSON null in the store).
FLOAT_FIELDS = (
    "v_minus",
    "phase",
    "settling_time",
    "min_v_minus",
    "min_gap",
    "amplitude",
    "peak_speed",
    "stick_fraction",
)

_CHATTER_EVENTS = ("chatter", "contact")
_SAMPLES_PER_PERIOD = 64


def classify_impacts(
    t: np.ndarray,
    v_minus: np.ndarray,
    stop: np.ndarray,
    period: float,
    n_max: int,
    tol: float,
) -> int:
    """The smallest n <= n_max such that an impact sequence repeats after n periods, or -1.

    The sequence ``(t, v_minus, stop)`` (time order) repeats after n periods when some m >= 1
    impacts make up n periods: impact i + m comes ``n * period`` after impact i (to ``tol``
    in phase, i.e. ``2 pi / period * dt``), at the same stop, with v_minus within
    ``tol * max|v_minus|``, for every i, and the sequence holds at least two copies (2 m impacts).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8.0)  # one impact per period of 1.0
    >>> classify_impacts(t, np.ones(8), np.zeros(8, int), 1.0, 4, 1e-6)
    1
    >>> classify_impacts(t, np.tile([1.0, 2.0], 4), np.zeros(8, int), 1.0, 4, 1e-6)
    2
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v_minus, dtype=float)
    stop = np.asarray(stop)
    n_imp = t.size
    if n_imp < 2:
        return -1
    omega = 2.0 * math.pi / period
    v_tol = tol * max(float(np.max(np.abs(v))), np.finfo(float).tiny)
    for n in range(1, n_max + 1):
        target = t[-1] - n * period
        j = int(np.searchsorted(t, target))
        cands = [c for c in (j - 1, j) if 0 <= c < n_imp - 1]
        if not cands:
            continue
        j = min(cands, key=lambda c: abs(t[c] - target))
        if omega * abs(t[j] - target) > tol:
            continue
        m = n_imp - 1 - j
        if n_imp < 2 * m:
            continue
        d_phase = np.abs(omega * (t[m:] - t[:-m]) - 2.0 * math.pi * n)
        d_v = np.abs(v[m:] - v[:-m])
        if np.all(d_phase <= tol) and np.all(d_v <= v_tol) and np.all(stop[m:] == stop[:-m]):
            return n
    return -1


def stick_fraction(traj: Any, t_from: float) -> float:
    """Fraction of ``[t_from, t_end]`` during which at least one friction element sticks.

    An element sticks from its 'stick' event to its next 'slip' event (a 'slip' whose detail
    ends in 'reverses' is a reversal of the slip direction, not an end of sticking), as in
    :meth:`vibroimpact.Trajectory.regimes`, but counted whether or not a mass also rests on a
    stop. 0 for a system without friction; NaN for an empty window.

    Parameters
    ----------
    traj : Trajectory
        A finished run.
    t_from : float
        Start of the window.

    Returns
    -------
    float
        In [0, 1].
    """
    t_end = float(traj.t_end)
    if not t_end > t_from:
        return math.nan
    stuck: set[str] = set()
    since = 0.0
    total = 0.0
    for ev in traj.events:
        if ev.kind not in ("stick", "slip"):
            continue
        was = bool(stuck)
        if ev.kind == "stick":
            stuck.add(ev.detail)
        elif not ev.detail.endswith("reverses"):
            stuck.discard(ev.detail)
        t = min(max(float(ev.t), t_from), t_end)
        if was and not stuck:
            total += t - since
        elif stuck and not was:
            since = t
    if stuck:
        total += t_end - since
    return min(1.0, total / (t_end - t_from))


def settling_times(traj: Any, mu: float) -> list[float]:
    """Return :func:`vibroimpact.settling_time` per DOF of ``traj``, None (not settled) as NaN.

    Computed by :func:`vibroimpact.sweep.summary.settling_values` (the same numbers, faster).
    """
    return [np.nan if v is None else float(v) for v in _summary.settling_values(traj, mu)]


def _closeness(
    traj: Any,
    system: Any,
    t_window: float,
    vm: np.ndarray | None = None,
    near: bool | None = None,
    extremes: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Return min_v_minus, min_gap, amplitude, peak_speed and grazing of ``t >= t_window``.

    By :mod:`vibroimpact.sweep.summary`: ``closest_approach``'s gap, ``find_grazing``'s verdict
    and the extremes of ``Trajectory.state``'s samples, the same numbers faster. ``vm``: the
    window's v_minus (``traj.impacts.v_minus[traj.impacts.t >= t_window]``), if the caller
    has it; ``near`` and ``extremes``: :func:`_window`'s, if the caller has them.
    """
    if vm is None:
        imp = traj.impacts
        vm = imp.v_minus[imp.t >= t_window]
    min_gap, grazing = _summary.closeness(traj, t_window, vm, near)
    if extremes is None:
        v_low = float(np.min(vm)) if vm.size else math.nan
        v_high = float(np.max(vm, initial=0.0))
    else:
        v_low = extremes[0] if vm.size else math.nan
        v_high = extremes[1]
    dofs = sorted({st.dof for st in system.stops})
    amplitude = peak_speed = math.nan
    if dofs and traj.n_steps and traj.t_end > t_window:
        vcols = [system.n_dof + d for d in dofs]
        found = _summary.window_extremes(traj, _SAMPLES_PER_PERIOD, dofs, vcols, t_window)
        if found is not None:
            amplitude, peak_speed = found[0], max(found[1], v_high)
        else:
            ts = traj.sample(_SAMPLES_PER_PERIOD, t_from=t_window)
            amplitude, peak_speed = _summary.amplitude_and_speed(
                traj, ts[ts <= traj.t_end], dofs, vcols, t_window, vm
            )
    return {
        "min_v_minus": v_low,
        "min_gap": min_gap,
        "amplitude": amplitude,
        "peak_speed": peak_speed,
        "grazing": grazing,
    }


def compute_point(
    index: int, model: Any, s: SweepSettings, options: SolverOptions
) -> dict[str, Any]:
    """Simulate one point and summarise its kept window (see :mod:`vibroimpact.sweep`).

    Parameters
    ----------
    index : int
        The point's index in the sweep (C order of the grid); returned in the result.
    model : OneDOF, TwoDOF, GeneralModel or GeneralPoint
        The point's model (a general model's with its period: :class:`~.general.GeneralPoint`).
    s : SweepSettings
        The sweep's settings.
    options : SolverOptions
        The integrator's options.

    Returns
    -------
    dict
        Plain Python values only (they go through pickling and JSON unchanged): the point's
        impacts, counts, settling times, period, classification, status and grazing measures.
    """
    from ..simulation import simulate, system_of
    from .general import GeneralPoint, compute_general_point, is_general

    if isinstance(model, GeneralPoint):
        return compute_general_point(index, model.model, s, options, period=model.period)
    if is_general(model):  # issue 12: summarised by the general model's own rules
        return compute_general_point(index, model, s, options)
    system = system_of(model)  # built once: simulate below finds it in the same cache
    n_dof = system.n_dof
    t_end = (s.transient_periods + s.window) * system.period
    result: dict[str, Any] = {
        "index": int(index),
        "v_minus": [],
        "phase": [],
        "impact_dof": [],
        "impact_stop": [],
        "n_impacts": 0,
        "settling_time": [math.nan] * n_dof,
        "period_n": -1,
        "classification": "failed",
        "status": "error",
        "message": "",
        "engine": "",
        "min_v_minus": math.nan,
        "min_gap": math.nan,
        "amplitude": math.nan,
        "peak_speed": math.nan,
        "grazing": False,
        "stick_fraction": math.nan,
    }
    try:
        traj = simulate(
            model,
            t_end,
            x0=s.x0,
            v0=s.v0,
            options=options,
            loop=s.loop,
            engine=s.engine,
        )
    except VibroimpactError as exc:
        result["message"] = " ".join(str(exc).split())
        return result
    return summarise(result, traj, model, s, system)


def summarise(
    result: dict[str, Any], traj: Any, model: Any, s: SweepSettings, system: Any = None
) -> dict[str, Any]:
    """Fill ``result`` (:func:`compute_point`'s) from the point's finished run ``traj``.

    Parameters
    ----------
    result : dict
        The point's result so far (its index, the NaN defaults); updated and returned.
    traj : Trajectory
        The point's run, ``transient_periods + periods_kept`` periods long.
    model : OneDOF or TwoDOF
        The point's model.
    s : SweepSettings
        The sweep's settings.
    system : LinearSystem, optional
        ``model.system()``, if the caller has it.

    Returns
    -------
    dict
        ``result``.
    """
    system = model.system() if system is None else system
    period = system.period
    t_window = s.transient_periods * period
    result["status"] = traj.status.value
    result["message"] = str(traj.message)
    result["engine"] = str(traj.info.get("engine", ""))
    # the window's impacts: sel = nonzero(t >= t_window), their t, v_minus (vm), dof, stop
    sel, t_sel, vm, dof_sel, stop_sel, near, extremes = _window(traj, t_window)
    # the last keep of them (x[sel][-keep:] is x[sel[-keep:]]); tolist: the same Python
    # floats and ints as float() and int() of each element, at once
    result["v_minus"] = vm[-s.keep :].astype(float, copy=False).tolist()
    result["phase"] = (
        np.mod(system.omega * t_sel[-s.keep :], 2.0 * math.pi).astype(float, copy=False).tolist()
    )
    result["impact_dof"] = dof_sel[-s.keep :].tolist()
    result["impact_stop"] = stop_sel[-s.keep :].tolist()
    result["n_impacts"] = int(sel.size)
    result["settling_time"] = settling_times(traj, float(model.mu if s.mu is None else s.mu))
    result.update(_closeness(traj, system, t_window, vm, near, extremes))
    result["stick_fraction"] = stick = stick_fraction(traj, t_window)
    result["classification"], result["period_n"] = _classify(
        traj, sel, s, period, t_window, stick, vm, t_sel, stop_sel
    )
    return result


def _window(traj: Any, t_window: float) -> tuple[Any, ...]:
    """The run's impacts at ``t >= t_window``: ``(sel, t, v_minus, dof, stop, near, extremes)``.

    ``sel``: ``np.nonzero(imp.t >= t_window)[0]``; then ``imp.X[sel]`` (dof and stop as
    int64); ``near``: whether one grazes at low speed (:func:`~.summary.closeness`' test; None:
    the closeness computes it); ``extremes``: ``(np.min(v), np.max(v, initial=0.0))`` of the
    window, or None (the caller asks numpy). By one kernel (:func:`._kernels.window_impacts`)
    where the times and velocities are float64, as the engines give them.
    """
    imp = traj.impacts
    k = _summary._kernels()
    if k is not None and imp.t.dtype == np.float64 and imp.v_minus.dtype == np.float64:
        velocity = _summary.grazing_velocity(traj)
        sel, t_sel, vm, dof_sel, stop_sel, near, low, high, exact = k.window_impacts(
            imp.t, imp.v_minus, imp.dof, imp.stop, float(t_window), velocity
        )
        return sel, t_sel, vm, dof_sel, stop_sel, near, ((low, high) if exact else None)
    sel = np.nonzero(imp.t >= t_window)[0]
    return (
        sel,
        imp.t[sel],
        imp.v_minus[sel],
        imp.dof[sel].astype(np.int64, copy=False),
        imp.stop[sel].astype(np.int64, copy=False),
        None,
        None,
    )


def _classify(
    traj: Any,
    sel: np.ndarray,
    s: SweepSettings,
    period: float,
    t_window: float,
    stick: float,
    vm: np.ndarray | None = None,
    t_sel: np.ndarray | None = None,
    stop_sel: np.ndarray | None = None,
) -> tuple[str, int]:
    """Return (classification, period_n) of a run's kept window (order: CLASS_DESCRIPTIONS).

    ``stick``: the window's :func:`stick_fraction`; ``vm``, ``t_sel``, ``stop_sel``:
    ``traj.impacts.v_minus[sel]``, ``.t[sel]`` and ``.stop[sel]``, if the caller has them.
    """
    chatter = any(e.kind in _CHATTER_EVENTS for e in traj.events if e.t >= t_window)
    sticks = stick > 0.0
    if not traj.status.ok:
        said = str(traj.message).lower()
        if chatter or any(word in said for word in _CHATTER_EVENTS):
            return "chatter", -1
        if sticks or "stick" in said:
            return "stick-slip", -1
        return "failed", -1
    imp = traj.impacts
    if sel.size == 0:
        resting = any(
            label == "contact" and b > t_window for a, b, label in traj.regimes() if b > a
        )
        if resting:
            return "contact", 0
        return ("stick-slip" if sticks else "no impact"), 0
    vm = imp.v_minus[sel] if vm is None else vm
    t_sel = imp.t[sel] if t_sel is None else t_sel
    stop_sel = imp.stop[sel] if stop_sel is None else stop_sel
    n = _summary.period_n(t_sel, vm, stop_sel, period, s.window // 2, s.tol)
    if chatter or sel.size >= CHATTER_IMPACTS_PER_PERIOD * s.window:
        return "chatter", int(n)
    if sticks:
        return "stick-slip", int(n)
    if n > 0:
        return f"period-{n}", int(n)
    return "irregular", int(n)
