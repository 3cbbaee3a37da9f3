"""Small frozen option objects passed to :func:`vibroimpact.simulate`.

Tolerances, the loop's supervision and injected disturbances are values, not attributes set on
functions, so one run is fully described by its arguments.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..errors import ParameterError, check_int, check_real

_INF = float("inf")

__all__ = ["SolverOptions", "Supervisor", "Kick", "LoopMode", "ENGINES", "check_run_arguments"]

LoopMode = Literal["on", "off", "supervised"]


@dataclass(frozen=True)
class SolverOptions:
    """Error control and event handling of the integrator.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute local error tolerances of the DOP853 stepper
        (1e-14 <= rtol < 1, atol > 0).
    max_step : float or None
        Largest step; the engine also never steps over the delay T.
    first_step : float or None
        Initial step (default: estimated).
    max_steps : int
        The run stops with status ``MAX_STEPS`` after this many accepted steps.
    breakpoint_depth : int
        A jump of the state at time t0 (an impact, a kick, the start) makes the delayed terms
        non-smooth at t0 + j T; steps end exactly there for j = 1 .. breakpoint_depth. The default
        8 keeps the full order of the 8th-order method.
    event_samples : int
        Points per step at which event functions are sampled before a root is located
        (a mass entering and leaving the stop inside a step is caught from the velocity sign).
    chatter_velocity : float
        Impacts with an incoming velocity below this [m/s] are treated as the end of a chatter
        sequence: the mass is put at rest on the stop (if the force presses it there). With
        ``accumulation`` on this is the fallback for sequences that are not geometric.
    accumulation : bool
        Jump to the accumulation point of a chatter sequence (:mod:`vibroimpact.engine.chatter`):
        at an impact whose two predecessors at the same stop (nothing in between) form a
        geometric sequence (flight times and impact speeds shrinking by R to a relative 1e-3)
        and whose next bounce would rise at most R^2 v_minus tau / 4 <= atol + rtol |s| above
        the stop, the mass rests on the stop at once if the net force (the delayed terms
        included) presses it there, and the 'chatter' event is dated at the accumulation point
        t_n + tau R / (1 - R). False: only ``chatter_velocity`` ends a sequence (the old
        behaviour, ~ln(1000) / ln(1 / R) more impacts per sequence). Both engines do the same.
    grazing_velocity : float
        Impacts with an incoming velocity below this [m/s] are reported as grazing by
        :func:`vibroimpact.analysis.find_grazing` (and ``Trajectory.grazing()``). Bookkeeping
        only: it does not change the integration.
    adaptive_breakpoints : bool or None
        Schedule the breakpoints t_i + j T of an impact at t_i only while the jump they mark can
        matter: the jump in the j-th derivative there is bounded by |dy| (g h)^j e^(a h) / j!
        (dy the impact's jump of the state, g and a the row-sum norms of the delayed and the
        instantaneous coupling, h the largest step), and j is scheduled only while that bound
        exceeds atol / 100 (at most ``breakpoint_depth``); a step boundary may miss j >= 2 by a
        width that keeps the non-smooth part below atol / 100. The start, kicks and the loop
        switching keep the full depth, exactly. False: j = 1 .. ``breakpoint_depth`` exactly
        for every jump. None (the default): wherever the engine can bound the windows, i.e.
        on in the built-in models' engines (both twins, long runs included) and off in the
        general-model engine, whose right-hand side has no coupling norms to bound them by
        (it refuses an explicit True with a ParameterError).
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step: float | None = None
    first_step: float | None = None
    max_steps: int = 2_000_000
    breakpoint_depth: int = 8
    event_samples: int = 8
    chatter_velocity: float = 1e-9
    accumulation: bool = True
    grazing_velocity: float = 1e-6
    adaptive_breakpoints: bool | None = None

    def __post_init__(self) -> None:
        # each check's fast path: a float or int of the exact type inside its range is what
        # check_real / check_int would return (the same object), so it is kept as it is; any
        # other value (another type, NaN, infinite, out of range) goes through the check, which
        # converts it or raises the error naming the field, its value and the valid range
        v: Any = self.rtol
        if not (type(v) is float and 1e-14 <= v < 1.0):
            object.__setattr__(self, "rtol", check_real("rtol", v, ge=1e-14, lt=1.0))
        v = self.atol
        if not (type(v) is float and 0.0 < v < _INF):
            object.__setattr__(self, "atol", check_real("atol", v, gt=0.0))
        v = self.max_step
        if v is not None and not (type(v) is float and 0.0 < v < _INF):
            object.__setattr__(self, "max_step", check_real("max_step", v, gt=0.0))
        v = self.first_step
        if v is not None and not (type(v) is float and 0.0 < v < _INF):
            object.__setattr__(self, "first_step", check_real("first_step", v, gt=0.0))
        v = self.max_steps
        if not (type(v) is int and v >= 1):
            object.__setattr__(self, "max_steps", check_int("max_steps", v, ge=1))
        v = self.breakpoint_depth
        if not (type(v) is int and v >= 0):
            object.__setattr__(self, "breakpoint_depth", check_int("breakpoint_depth", v, ge=0))
        v = self.event_samples
        if not (type(v) is int and v >= 2):
            object.__setattr__(self, "event_samples", check_int("event_samples", v, ge=2))
        v = self.chatter_velocity
        if not (type(v) is float and 0.0 <= v < _INF):
            object.__setattr__(self, "chatter_velocity", check_real("chatter_velocity", v, ge=0.0))
        if type(self.accumulation) is not bool:
            if isinstance(self.accumulation, np.bool_):
                object.__setattr__(self, "accumulation", bool(self.accumulation))
            if not isinstance(self.accumulation, bool):
                raise ParameterError(
                    "accumulation",
                    self.accumulation,
                    f"must be True or False (got type {type(self.accumulation).__name__})",
                )
        v = self.grazing_velocity
        if not (type(v) is float and 0.0 <= v < _INF):
            object.__setattr__(self, "grazing_velocity", check_real("grazing_velocity", v, ge=0.0))
        v = self.adaptive_breakpoints
        if v is not None and type(v) is not bool:
            if isinstance(v, np.bool_):
                object.__setattr__(self, "adaptive_breakpoints", bool(v))
            if not isinstance(self.adaptive_breakpoints, bool):
                raise ParameterError(
                    "adaptive_breakpoints",
                    self.adaptive_breakpoints,
                    "must be True, False or None (where the engine can bound the windows; got "
                    f"type {type(self.adaptive_breakpoints).__name__})",
                )


@dataclass(frozen=True)
class Supervisor:
    """Switching of the delay loop as the paper describes it.

    The loop switches on when max_i |x_i(t) - x_i(t - T)| rises above ``on_threshold`` (a
    disturbance) and off once it has stayed below ``off_threshold`` (the settling threshold mu)
    for ``hold`` periods of the delay T (the motion is periodic again).
    """

    on_threshold: float
    off_threshold: float
    hold: float = 1.0
    start_on: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "on_threshold", check_real("on_threshold", self.on_threshold, gt=0.0)
        )
        object.__setattr__(
            self, "off_threshold", check_real("off_threshold", self.off_threshold, gt=0.0)
        )
        if self.off_threshold > self.on_threshold:
            raise ParameterError(
                "off_threshold",
                self.off_threshold,
                f"must be <= on_threshold = {self.on_threshold:g}",
            )
        object.__setattr__(self, "hold", check_real("hold", self.hold, gt=0.0))


@dataclass(frozen=True)
class Kick:
    """A disturbance injected at time ``t``: x[dof] += dx, v[dof] += dv."""

    t: float
    dof: int = 0
    dv: float = 0.0
    dx: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "t", check_real("kick.t", self.t, gt=0.0))
        object.__setattr__(self, "dof", check_int("kick.dof", self.dof, ge=0))
        object.__setattr__(self, "dv", check_real("kick.dv", self.dv))
        object.__setattr__(self, "dx", check_real("kick.dx", self.dx))


#: the engines :func:`vibroimpact.simulate` can run
ENGINES = ("auto", "compiled", "python")


def check_run_arguments(
    loop: str | Supervisor = "on",
    engine: str = "auto",
    kicks: Sequence[Kick] = (),
    *,
    n_dof: int | None = None,
    t_start: float | None = None,
    t_end: float | None = None,
    mu: float = 1e-6,
) -> tuple[LoopMode, Supervisor | None, tuple[Kick, ...]]:
    """Check a run's loop, engine and kicks; the one validation every entry point calls.

    Parameters
    ----------
    loop : {'on', 'off', 'supervised'} or Supervisor
        The delay loop (as in :func:`vibroimpact.simulate`).
    engine : {'auto', 'compiled', 'python'}
        The engine.
    kicks : sequence of Kick
        The disturbances.
    n_dof : int, optional
        If given, every ``kick.dof`` must be below it.
    t_start, t_end : float, optional
        If both are given, every ``kick.t`` must lie strictly between them.
    mu : float
        The settling threshold of the default supervisor for ``loop='supervised'`` (on at
        10 mu, off below mu).

    Returns
    -------
    loop_mode : {'on', 'off', 'supervised'}
        The loop mode.
    supervisor : Supervisor or None
        The supervisor of a supervised loop (None for 'on' and 'off').
    kicks : tuple of Kick
        The kicks, as given.

    Raises
    ------
    ParameterError
        Naming the first argument that is not valid, its value and the valid choices.
    """
    supervisor: Supervisor | None = None
    if isinstance(loop, Supervisor):
        loop_mode, supervisor = "supervised", loop
    elif loop == "supervised":
        loop_mode = "supervised"
        supervisor = Supervisor(on_threshold=10 * mu, off_threshold=mu)
    elif loop in ("on", "off"):
        loop_mode = loop
    else:
        raise ParameterError("loop", loop, "must be 'on', 'off', 'supervised' or a Supervisor")
    if isinstance(kicks, Kick):
        kicks = (kicks,)
    try:
        kicks = tuple(kicks)
    except TypeError as exc:
        raise ParameterError("kicks", kicks, "must be a sequence of Kick instances") from exc
    for kick in kicks:
        if not isinstance(kick, Kick):
            raise ParameterError("kicks", kick, "must be Kick instances")
        if t_start is not None and t_end is not None and not t_start < kick.t < t_end:
            raise ParameterError("kick.t", kick.t, f"must lie in ({t_start:g}, {t_end:g})")
        if n_dof is not None and kick.dof >= n_dof:
            raise ParameterError("kick.dof", kick.dof, f"must be < n_dof = {n_dof}")
    if engine not in ENGINES:
        raise ParameterError("engine", engine, "must be 'auto', 'compiled' or 'python'")
    # loop_mode is one of LoopMode here: mypy does not narrow a str by ``in``
    return loop_mode, supervisor, kicks  # type: ignore[return-value]
