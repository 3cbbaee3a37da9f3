"""A slow, obvious oracle for general models: solve_ivp pieces, the method of steps, events.

It runs a :class:`~vibroimpact.models.general.GeneralModel` (any states, several constant
delays, modes, event surfaces with jump maps, mode switches and terminal events) and shares
no code with the engines: the equations are evaluated through :func:`sympy.lambdify` (not the
engines' generated code), every smooth piece is one :func:`scipy.integrate.solve_ivp` call,
and events are located by :func:`scipy.optimize.brentq` on the piece's dense output.

* **Method of steps.** A piece never spans more than the shortest delay, and every jump at
  t_j adds the breakpoints t_j + m tau_i (m = 1 .. ``breakpoint_depth``, every delay tau_i):
  pieces end there, so no piece's delayed window holds a jump.
* **Both limits.** The piece that ends at an event holds the left limit; the state after the
  jump map starts the next piece. A delayed lookup that lands within round-off of a jump time
  takes the side of the piece whose interior the delayed window overlaps.
* **Events.** Each active surface is sampled at the solver's steps and at ``samples`` points
  inside each (so a surface that crosses and recrosses within a step is seen when the
  sampling resolves it); the first crossing in the required direction is refined by brentq to
  ``xtol=1e-14``. At a restart, a surface that is exactly zero is not taken as crossed at the
  restart time itself.

Rigid-stop semantics beyond the jump map (chatter accumulation, resting on the stop) are not
reproduced: a run whose events accumulate raises :class:`~vibroimpact.errors.SimulationError`.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import SimulationError, check_int, check_real
from ..models.general import GeneralModel

__all__ = ["GeneralReferenceResult", "reference_simulate_general"]


@dataclass(frozen=True)
class GeneralReferenceResult:
    """The events and pieces of an oracle run.

    Attributes
    ----------
    events : list of (t, name, mode_before, mode_after, y_before, y_after)
    pieces : list of (t0, t1, mode, dense output)
    t_end : float
        Where the run ended (earlier than asked when a terminal event fired).
    terminal : str or None
        The terminal event that ended the run.
    """

    events: list
    pieces: list
    t_end: float
    terminal: str | None

    def state(self, t: float, side: str = "right") -> np.ndarray:
        """Return the state at ``t`` (at an event time, the limit from ``side``)."""
        for t0, t1, _, fun in self.pieces if side == "right" else reversed(self.pieces):
            inside = (t0 <= t < t1) if side == "right" else (t0 < t <= t1)
            if inside or (t == t1 == self.t_end):
                return np.asarray(fun(t), dtype=float)
        raise ValueError(f"t = {t} is outside the run")


class _Functions:
    """The model's equations as lambdified functions of (t, y, delayed, p)."""

    def __init__(self, model: GeneralModel):
        self.model = model
        t = sp.Symbol("t", real=True)
        ys = [sp.Symbol(n, real=True) for n in model.states]
        ps = [sp.Symbol(n, real=True) for n in model.parameters()]
        self.delayed: list[tuple[int, sp.Expr, sp.Symbol]] = []  # (state, delay, symbol)

        def slot_symbol(d) -> sp.Symbol:
            for i, delay, s in self.delayed:
                if i == model.states.index(d.state) and sp.simplify(delay - d.delay) == 0:
                    return s
            s = sp.Symbol(f"_yd{len(self.delayed)}", real=True)
            self.delayed.append((model.states.index(d.state), d.delay, s))
            return s

        def slotted(e) -> sp.Expr:
            return e.expr.xreplace({d.symbol: slot_symbol(d) for d in e.delayed})

        rhs_exprs = []
        for md in model.modes:
            over = dict(md.rhs)
            rhs_exprs.append([slotted(over.get(i, e)) for i, e in enumerate(model.rhs)])
        yd = [s for _, _, s in self.delayed]
        args = (t, ys, yd, ps)
        self.rhs = [sp.lambdify(args, r, modules="math") for r in rhs_exprs]
        self.surfaces = [sp.lambdify(args, ev.surface.expr, modules="math") for ev in model.events]
        self.jumps = [
            [(i, sp.lambdify(args, e.expr, modules="math")) for i, e in ev.jump]
            for ev in model.events
        ]
        pvals = model.parameters()
        self.params = []
        for md in model.modes:
            vals = {**pvals, **dict(md.parameters)}
            self.params.append([vals[n] for n in pvals])
        base = {sp.Symbol(k, real=True): v for k, v in pvals.items()}
        self.delay_values = [float(delay.xreplace(base)) for _, delay, _ in self.delayed]
        self.all_delays = sorted(
            {float(e.expr.xreplace(base)) for _, e in model.delays} | set(self.delay_values)
        )


def reference_simulate_general(
    model: GeneralModel,
    t_end: float,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-13,
    max_step: float | None = None,
    samples: int = 8,
    breakpoint_depth: int = 8,
    max_events: int = 100_000,
) -> GeneralReferenceResult:
    """Integrate ``model`` from t = 0 (its initial state and history) to ``t_end``.

    Parameters
    ----------
    model : GeneralModel
    t_end : float
        > 0.
    rtol, atol : float
        solve_ivp (DOP853) tolerances.
    max_step : float, optional
        The largest solver step (default: the shortest delay / 8, and t_end / 100).
    samples : int
        Event-surface samples inside each solver step.
    breakpoint_depth : int
        Breakpoints t_j + m tau for m up to this, for every delay.
    max_events : int
        More events than this raise SimulationError (accumulating events).
    """
    t_end = check_real("t_end", t_end, gt=0.0)
    samples = check_int("samples", samples, ge=1)
    f = _Functions(model)
    delays = f.all_delays
    if max_step is None:
        max_step = min([t_end / 100.0, *(d / 8.0 for d in delays)])
    y0 = np.array(model.initial_state, dtype=float)
    hist_fn = _history(model, y0)
    pieces: list = []  # (t0, t1, mode, fun)
    events: list = []
    bps: list[float] = []

    def add_jump(tj: float) -> None:
        for d in delays:
            for m in range(1, breakpoint_depth + 1):
                heapq.heappush(bps, tj + m * d)

    add_jump(0.0)

    def window(a: float, b: float, d: float) -> Callable[[float], np.ndarray]:
        """The state at delayed times in [a - d, b - d], from the pieces whose interior it meets.

        Chosen once per piece, so a delayed time that rounds to just before a jump time at
        the window's start still reads the right limit (and one at its end the left limit).
        """
        lo, hi = a - d, b - d
        tol = 1e-12 * max(1.0, abs(a))
        use = [pc for pc in pieces if min(pc[1], hi) - max(pc[0], lo) > tol]
        if not use:
            # a window shorter than round-off (a piece squeezed between a breakpoint and an
            # event within 1e-12 |t| of it) sits at a past jump: it reads the piece after it,
            # as the window's start would
            mid = 0.5 * (lo + hi)
            use = [pc for pc in pieces if pc[0] - tol <= mid <= pc[1] + tol][-1:]

        def at(s: float) -> np.ndarray:
            if s <= 0.0 and (not use or s < use[0][0]):
                return hist_fn(s)
            for t0, t1, _, fun in use:
                if t0 <= s <= t1:
                    return np.asarray(fun(s), dtype=float)
            t0, t1, _, fun = use[0] if s < use[0][0] else use[-1]
            return np.asarray(fun(min(max(s, t0), t1)), dtype=float)

        return at

    t, y, mode = 0.0, y0, 0
    fired_at_start: set[int] = set()
    while t < t_end:
        while bps and bps[0] <= t * (1 + 1e-15) + 1e-15:
            heapq.heappop(bps)
        b = min([t_end, t + min(delays) if delays else t_end, *(bps[:1])])
        p = f.params[mode]

        rhs = _piece_rhs(f, mode, p, [window(t, b, d) for d in f.delay_values])
        sol = solve_ivp(
            rhs, (t, b), y, method="DOP853", rtol=rtol, atol=atol, max_step=max_step,
            dense_output=True,
        )  # fmt: skip
        if not sol.success:
            raise SimulationError(f"solve_ivp failed at t = {t}: {sol.message}")
        hit = _first_event(model, f, sol, t, mode, p, samples, fired_at_start)
        if hit is None:
            pieces.append((t, b, mode, sol.sol))
            t, y = b, sol.sol(b)
            fired_at_start = set()
            continue
        k, te = hit
        pieces.append((t, te, mode, sol.sol))
        y_before = np.asarray(sol.sol(te), dtype=float)
        ev = model.events[k]
        y_after = y_before.copy()
        for i, fun in f.jumps[k]:
            y_after[i] = fun(te, list(y_before), [0.0] * len(f.delayed), p)
        new_mode = mode if ev.mode is None else model.mode_names.index(ev.mode)
        events.append((te, ev.name, model.mode_names[mode], model.mode_names[new_mode],
                       y_before, y_after))  # fmt: skip
        if len(events) > max_events:
            raise SimulationError(f"more than {max_events} events by t = {te}: accumulation?")
        if ev.terminal:
            return GeneralReferenceResult(events, pieces, te, ev.name)
        if ev.jump:
            add_jump(te)
        t, y, mode = te, y_after, new_mode
        fired_at_start = {j for j in range(len(model.events)) if _surface(f, j, te, y, p) == 0.0}
        fired_at_start.add(k)
    return GeneralReferenceResult(events, pieces, t_end, None)


def _piece_rhs(f: _Functions, mode: int, p: list, lookups: list) -> Callable:
    """The right-hand side of one piece (mode, parameters and delayed windows fixed)."""

    def rhs(tt: float, yy: np.ndarray) -> np.ndarray:
        yd = [
            look(tt - d)[i]
            for look, (i, _, _), d in zip(lookups, f.delayed, f.delay_values, strict=True)
        ]
        return np.array(f.rhs[mode](tt, list(yy), yd, p), dtype=float)

    return rhs


def _history(model: GeneralModel, y0: np.ndarray) -> Callable[[float], np.ndarray]:
    if model.history is None:
        return lambda s: y0
    t = sp.Symbol("t", real=True)
    ps = [sp.Symbol(k, real=True) for k in model.parameters()]
    fns = [sp.lambdify((t, ps), e.expr, modules="math") for e in model.history]
    pv = list(model.parameters().values())
    return lambda s: np.array([fn(s, pv) for fn in fns], dtype=float)


def _surface(f: _Functions, k: int, t: float, y, p) -> float:
    return float(f.surfaces[k](t, list(y), [0.0] * len(f.delayed), p))


def _first_event(model, f, sol, t0, mode, p, samples, skip_at_start):
    """The first event (index, time) inside the piece ``sol``, or None."""
    mode_name = model.mode_names[mode]
    active = [k for k, ev in enumerate(model.events) if not ev.modes or mode_name in ev.modes]
    if not active:
        return None
    ts = sol.t
    grid = np.unique(np.concatenate(
        [np.linspace(a, b, samples + 1) for a, b in zip(ts[:-1], ts[1:], strict=True)]
    ))  # fmt: skip
    ys = sol.sol(grid)
    best = None
    for k in active:
        g = np.array([_surface(f, k, tt, ys[:, i], p) for i, tt in enumerate(grid)])
        d = model.events[k].direction
        for i in range(len(grid) - 1):
            a, b = g[i], g[i + 1]
            if i == 0 and k in skip_at_start and a == 0.0:
                continue
            up = a < 0.0 <= b if a != 0.0 else (b > 0.0 and i > 0)
            down = a > 0.0 >= b if a != 0.0 else (b < 0.0 and i > 0)
            if (d == 1 and up) or (d == -1 and down) or (d == 0 and (up or down)):
                ta, tb = grid[i], grid[i + 1]
                if b == 0.0:
                    te = tb
                else:
                    te = brentq(
                        lambda s, k=k: _surface(f, k, s, sol.sol(s), p),
                        ta,
                        tb,
                        xtol=1e-14,
                        rtol=4 * np.finfo(float).eps,
                    )
                if best is None or te < best[1]:
                    best = (k, te)
                break
    if best is not None and best[1] <= t0 + 1e-14 * max(1.0, abs(t0)):
        return None if best[0] in skip_at_start else best
    return best
