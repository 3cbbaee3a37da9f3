"""One point of a sweep over a general model's parameters (issue 12).

A :class:`~vibroimpact.models.general.GeneralModel` declares no excitation period, no DOFs and
no delay loop, so its points are summarised here, with the same result fields as
:func:`vibroimpact.sweep.point.compute_point`:

* the window is ``transient_periods`` and ``periods_kept`` periods of
  :attr:`SweepSettings.period <vibroimpact.sweep.SweepSettings>` (a number or an expression of
  the model's parameters such as ``"2*pi/w"``, evaluated at each point; by default the period
  of the harmonic forcing in its equations, :func:`point_period`), and each point starts from
  the model's ``[initial]`` state and history;
* with declared impacts (``impact = {...}`` events) the kept "impacts" are the rows of
  ``traj.impacts`` (``v_minus``, the phase ``2 pi t / period mod 2 pi``, the position state's
  index as ``impact_dof``, the stop index) and ``period_n`` is their repetition, exactly as for
  the built-in models (:func:`~vibroimpact.sweep.classify_impacts`);
* without declared impacts the user events take their place: each fired event in the window is
  a row (``impact_stop`` = the event's index in ``model.events``, ``impact_dof`` = -1,
  ``v_minus`` NaN) and ``period_n`` is the smallest n such that the sequence of events repeats
  after n periods: the same events in the same order, each ``n * period`` later to ``tol`` in
  phase, with every state just before it within ``tol`` times that state's largest magnitude
  over the window's events (:func:`classify_events`);
* the classification follows the built-in order ('failed', 'contact', 'no impact', 'chatter',
  'period-n', 'irregular'); ``amplitude`` and ``peak_speed`` are those of the declared
  impacts' position and velocity states, ``min_v_minus`` that of the declared impacts, and
  ``min_gap`` and ``grazing`` come from :func:`~vibroimpact.analysis.closest_approach` and
  :func:`~vibroimpact.analysis.find_grazing` on the declared stops
  (:attr:`Trajectory.stops <vibroimpact.Trajectory.stops>`), as for the built-in models; all
  NaN (``grazing`` False) without declared impacts; ``stick_fraction`` is 0 (a general model
  has no friction element);
* the settling time by the paper's definition, as :func:`vibroimpact.settling_time` gives it
  for a general run (:func:`settling_period`): for the position state of each declared stop
  (every state if none is declared), the time after which ``|x(t) - x(t - T)| < mu`` for good,
  with T the model's first delay (the period of its loop) or, for a model without a delay, the
  sweep's period, and mu the sweep's ``mu`` or else the model's parameter named ``mu``; NaN
  where the run has not settled, at the other states, and for every state when neither mu is
  given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..engine.options import SolverOptions
from ..errors import ParameterError, VibroimpactError
from .settings import SweepSettings

__all__ = [
    "is_general",
    "point_period",
    "settling_period",
    "classify_events",
    "compute_general_point",
    "GeneralPoint",
]

_CHATTER_EVENTS = ("chatter", "contact", "stick")
_SAMPLES_PER_PERIOD = 64


@dataclass(frozen=True)
class GeneralPoint:
    """A general model's sweep point with its excitation period, as a sweep's task carries it.

    The sweep checks every point's period before any point runs (:func:`point_period`, which
    reads the forcing from the equations with sympy); the task carries that number, so the
    worker that computes the point does not derive it again.

    Attributes
    ----------
    model : GeneralModel
        The point's model.
    period : float
        ``point_period(model, settings.period)``.
    """

    model: Any
    period: float


def is_general(model: Any) -> bool:
    """Whether ``model`` is a general model (defined by its equations, not a LinearSystem)."""
    return callable(getattr(model, "definition", None)) and not hasattr(model, "system")


def point_period(model: Any, period: float | str | None) -> float:
    """The excitation period of a general model's sweep point: > 0 and finite.

    Parameters
    ----------
    model : GeneralModel
    period : float, str or None
        A number, or an expression of the model's parameters and named delays (e.g.
        ``"2*pi/w"``, or ``"T"`` where the model declares ``delays = { T = "2*pi/w" }``);
        None: the period of the harmonic forcing ``sin(a*t)``, ``cos(a*t)`` of its equations,
        as the analysis reads it (:func:`vibroimpact.analysis.general.equations.model_period`).

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        If ``period`` is missing, does not parse, or is not a finite positive number here.

    Examples
    --------
    >>> from vibroimpact.models.general import GeneralModel
    >>> m = GeneralModel.from_dict({"model": {"type": "general", "states": ["x"],
    ...     "parameters": {"w": 2.0}, "rhs": {"x": "-x"}}})
    >>> round(point_period(m, "2*pi/w"), 12)
    3.14159265359
    >>> point_period(m.replace(w=4.0), "pi/w") == point_period(m, "pi/w") / 2
    True
    >>> forced = GeneralModel.from_dict({"model": {"type": "general", "states": ["x"],
    ...     "parameters": {"w": 2.0}, "rhs": {"x": "-x + cos(w*t)"}}})
    >>> point_period(forced, None) == point_period(forced, "2*pi/w")
    True
    """
    from ..models.expressions import ModelDefinitionError, Names, parse_expression
    from ..models.general import evaluate_expression

    valid = (
        "must be the excitation period of the general model's sweep: a number > 0 or an "
        "expression of its parameters, e.g. SweepSettings(period='2*pi/w')"
    )
    if period is None:
        from ..analysis.general.equations import model_period

        try:
            forcing = model_period(model, None)
        except ParameterError as exc:
            raise ParameterError("period", period, f"{valid} ({exc.valid})") from None
        return evaluate_expression(forcing, model.parameters(), source=model.source, field="period")
    try:
        delays = {name: e.expr for name, e in model.delays}
        names = Names(
            parameters=tuple(model.parameters()), delays=delays, time=False, delayed=False
        )
        e = parse_expression(period, names, field="period", source=model.source)
        value = evaluate_expression(e.expr, model.parameters(), source=model.source, field="period")
    except ModelDefinitionError as exc:
        raise ParameterError("period", period, f"{valid} ({exc.problem})") from None
    if not value > 0.0:
        raise ParameterError("period", period, f"{valid} (it is {value!r} here)")
    return value


def settling_period(model: Any, period: float) -> float:
    """The T of a general point's settling time ``|x(t) - x(t - T)| < mu``.

    Parameters
    ----------
    model : GeneralModel
        The point's model.
    period : float
        The point's excitation period (:func:`point_period`).

    Returns
    -------
    float
        The model's first delay (the period of its loop), or ``period`` if it declares no
        delay.

    Examples
    --------
    >>> from vibroimpact.models.general import GeneralModel
    >>> m = GeneralModel.from_dict({"model": {"type": "general", "states": ["x"],
    ...     "parameters": {"w": 2.0}, "delays": {"T": "4*pi/w"}, "rhs": {"x": "-x(t - T)"}}})
    >>> round(settling_period(m, 3.14), 12)  # the delay, 2 pi, not the given period
    6.28318530718
    """
    delays = model.delay_values()
    return float(next(iter(delays.values()))) if delays else float(period)


def _settling(traj: Any, model: Any, mu: float | None, period: float) -> list[float]:
    """Settling time per state of ``model`` (NaN where not settled or not measured)."""
    from .summary import settling_time

    out = [math.nan] * model.n_states
    if mu is None:
        mu = model.parameters().get("mu")
    if mu is None:
        return out
    res = settling_time(traj, float(mu), period=settling_period(model, period))
    for name, v in zip(res.names, res.per_dof, strict=True):
        out[model.states.index(name)] = math.nan if v is None else float(v)
    return out


def classify_events(
    t: np.ndarray,
    values: np.ndarray,
    kind: np.ndarray,
    period: float,
    n_max: int,
    tol: float,
) -> int:
    """The smallest n <= n_max such that an event sequence repeats after n periods, or -1.

    As :func:`~vibroimpact.sweep.classify_impacts`, with a vector per event: the sequence
    ``(t, values, kind)`` (time order; ``values`` shape (k, m), ``kind`` the event's identity)
    repeats after n periods when some r >= 1 events make up n periods: event i + r comes
    ``n * period`` after event i (to ``tol`` in phase), is of the same kind, and each column
    of its values lies within ``tol`` times that column's largest magnitude, for every i, and
    the sequence holds at least two copies (2 r events).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8.0) / 2  # two events per period of 1.0, alternating
    >>> kind = np.tile([0, 1], 4)
    >>> values = np.column_stack([np.tile([1.0, -1.0], 4), np.ones(8)])
    >>> classify_events(t, values, kind, 1.0, 4, 1e-6)
    1
    >>> values[:, 0] = np.tile([1.0, -1.0, 2.0, -2.0], 2)  # the first state alternates
    >>> classify_events(t, values, kind, 1.0, 4, 1e-6)
    2
    """
    t = np.asarray(t, dtype=float)
    values = np.asarray(values, dtype=float).reshape(t.size, -1)
    kind = np.asarray(kind)
    k = t.size
    if k < 2:
        return -1
    omega = 2.0 * math.pi / period
    scale = np.maximum(np.max(np.abs(values), axis=0), np.finfo(float).tiny)
    for n in range(1, n_max + 1):
        target = t[-1] - n * period
        j = int(np.searchsorted(t, target))
        cands = [c for c in (j - 1, j) if 0 <= c < k - 1]
        if not cands:
            continue
        j = min(cands, key=lambda c: abs(t[c] - target))
        if omega * abs(t[j] - target) > tol:
            continue
        r = k - 1 - j
        if k < 2 * r:
            continue
        d_phase = np.abs(omega * (t[r:] - t[:-r]) - 2.0 * math.pi * n)
        d_values = np.abs(values[r:] - values[:-r])
        if (
            np.all(d_phase <= tol)
            and np.all(d_values <= tol * scale)
            and np.all(kind[r:] == kind[:-r])
        ):
            return n
    return -1


def _empty_result(index: int, n_states: int) -> dict[str, Any]:
    from .point import FLOAT_FIELDS

    result = {
        "index": int(index),
        "v_minus": [],
        "phase": [],
        "impact_dof": [],
        "impact_stop": [],
        "n_impacts": 0,
        "settling_time": [math.nan] * n_states,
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
    }
    for key in FLOAT_FIELDS:  # any measure of the built-in points not defined here: NaN
        result.setdefault(key, math.nan)
    return result


def _grazing(traj: Any, t_window: float) -> tuple[float, bool]:
    """``min_gap`` and ``grazing`` of the window, on the declared stops."""
    from .summary import closeness

    return closeness(traj, t_window)


def _scales(traj: Any, model: Any, period: float, t_window: float) -> tuple[float, float]:
    """Peak-to-peak position and largest speed of the declared impacts' states in the window."""
    pairs = sorted({(ev.impact.position, ev.impact.velocity) for ev in model.events if ev.impact})
    if not pairs or not traj.n_steps or traj.t_end <= t_window:
        return math.nan, math.nan
    dt = period / _SAMPLES_PER_PERIOD
    ts = t_window + dt * np.arange(int(np.floor((traj.t_end - t_window) / dt)) + 1)
    from .summary import amplitude_and_speed

    imp = traj.impacts
    vm = imp.v_minus[imp.t >= t_window]
    xcols, vcols = [p for p, _ in pairs], [q for _, q in pairs]
    return amplitude_and_speed(traj, ts[ts <= traj.t_end], xcols, vcols, t_window, vm)


def compute_general_point(
    index: int, model: Any, s: SweepSettings, options: SolverOptions, period: float | None = None
) -> dict[str, Any]:
    """Simulate one point of a general model's sweep and summarise its kept window.

    Parameters
    ----------
    index : int
        The point's index in the sweep (C order of the grid); returned in the result.
    model : GeneralModel
        The point's model.
    s : SweepSettings
        The sweep's settings (``period`` given).
    options : SolverOptions
        The integrator's options.
    period : float, optional
        The point's ``point_period(model, s.period)``, if the caller has it.

    Returns
    -------
    dict
        The fields of :func:`vibroimpact.sweep.point.compute_point`'s result (see the module
        docstring for what they hold for a general model).
    """
    from ..simulation import simulate

    result = _empty_result(index, model.n_states)
    try:
        period = point_period(model, s.period) if period is None else float(period)
        t_window = s.transient_periods * period
        traj = simulate(model, (s.transient_periods + s.window) * period, options=options,
                        engine=s.engine)  # fmt: skip
    except VibroimpactError as exc:
        result["message"] = " ".join(str(exc).split())
        return result
    result["status"] = traj.status.value
    result["message"] = str(traj.message)
    result["engine"] = str(traj.info.get("engine", ""))
    declared = any(ev.impact is not None for ev in model.events)
    if declared:
        imp = traj.impacts
        sel = np.nonzero(imp.t >= t_window)[0]
        t, vm, kind = imp.t[sel], imp.v_minus[sel], imp.stop[sel]
        dof = imp.dof[sel]
    else:
        user = [e for e in traj.events if e.kind == "event" and e.t >= t_window]
        names = [ev.name for ev in model.events]
        t = np.array([e.t for e in user], dtype=float)
        kind = np.array([names.index(e.name) for e in user], dtype=np.int64)
        # the states just before each event: what the repetition test compares
        values = np.array([e.y_before for e in user], dtype=float).reshape(
            len(user), model.n_states
        )
        vm = np.full(t.size, np.nan)
        dof = np.full(t.size, -1, dtype=np.int64)
    last = slice(max(0, t.size - s.keep), t.size)
    result["v_minus"] = [float(v) for v in vm[last]]
    result["phase"] = [float(p) for p in np.mod(2.0 * math.pi / period * t[last], 2.0 * math.pi)]
    result["impact_dof"] = [int(d) for d in dof[last]]
    result["impact_stop"] = [int(j) for j in kind[last]]
    result["n_impacts"] = int(t.size)
    if declared and t.size:
        result["min_v_minus"] = float(np.min(vm))
    from .point import stick_fraction

    result["stick_fraction"] = stick_fraction(traj, t_window)  # 0: no friction element
    result["settling_time"] = _settling(traj, model, s.mu, period)
    result["amplitude"], result["peak_speed"] = _scales(traj, model, period, t_window)
    if declared:
        result["min_gap"], result["grazing"] = _grazing(traj, t_window)
    chatter = any(e.kind in _CHATTER_EVENTS for e in traj.events if e.t >= t_window)
    if not traj.status.ok:
        said = str(traj.message).lower()
        if chatter or any(word in said for word in _CHATTER_EVENTS):
            result["classification"] = "chatter"
        return result
    if t.size == 0:
        result["period_n"] = 0
        resting = any(
            label == "contact" and b > t_window for a, b, label in traj.regimes() if b > a
        )
        result["classification"] = "contact" if resting else "no impact"
        return result
    from .point import CHATTER_IMPACTS_PER_PERIOD, classify_impacts

    if declared:  # exactly the built-in models' test
        n = classify_impacts(t, vm, kind, period, s.window // 2, s.tol)
    else:
        n = classify_events(t, values, kind, period, s.window // 2, s.tol)
    result["period_n"] = int(n)
    if chatter or t.size >= CHATTER_IMPACTS_PER_PERIOD * s.window:
        result["classification"] = "chatter"
    elif n > 0:
        result["classification"] = f"period-{n}"
    else:
        result["classification"] = "irregular"
    return result


def check_general(model: Any, settings: SweepSettings) -> None:
    """Check what a general model's sweep needs: a period, no x0 / v0, the loop left 'on'."""
    point_period(model, settings.period)
    for name in ("x0", "v0"):
        if getattr(settings, name) is not None:
            raise ParameterError(
                name,
                getattr(settings, name),
                "must be None for a general model: its points start from the model's "
                "[initial] state and history",
            )
    if settings.loop != "on":
        raise ParameterError(
            "loop", settings.loop, "must be 'on' for a general model (it has no loop to switch)"
        )
