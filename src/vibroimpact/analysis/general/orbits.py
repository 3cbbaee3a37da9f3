"""Periodic orbits of a general model by multiple shooting over its event sequence.

An orbit of period P (k forcing periods) with m events per period is described by its event
sequence (which event fires, the mode after it), the event times t_j and the states just
before them y_j^-. Unknowns z = (t_1..t_m, y_1^-..y_m^-); equations

    g_{e_j}(t_j, y_j^-) = 0,    phi_j(t_{j+1}; t_j, h_j(t_j, y_j^-)) - y_{j+1}^- = 0,

with t_{m+1} = t_1 + P, y_{m+1}^- = y_1^- and phi_j the flow in the mode after event j
(:class:`~vibroimpact.analysis.general.flow.GeneralFlow`). The Jacobian is built from the
variational equations: d phi / d y0 = Phi, d phi / d t1 = f(t1, y1),
d phi / d t0 = -Phi f(t0, y0), and the jump map's derivatives. An orbit without events
(m = 0) is a fixed point of the stroboscopic map y(t0) -> y(t0 + P), t0 = 0. For an
autonomous model the period is an unknown instead of t_1, which the phase condition fixes at 0
(z = (P, t_2..t_m, y_1^-..y_m^-)); its monodromy has the trivial multiplier 1.

The monodromy matrix, from just after the first event over one period, is the product of
the flights' Phi and the events' saltation matrices; its eigenvalues are the Floquet
multipliers of the orbit of the ODE (with delays: of the orbit with the delay loop frozen;
see :func:`~vibroimpact.analysis.general.general_delayed_spectrum` for the delayed system).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ...errors import NoOrbitError, ParameterError, check_int
from ...models.general import GeneralModel
from .equations import ModelEquations, delay_multiples, is_autonomous, model_period
from .flow import ATOL, RTOL, GeneralFlow

__all__ = ["GeneralOrbit", "find_general_orbit", "general_monodromy", "GeneralShooting"]


@dataclass(frozen=True)
class GeneralOrbit:
    """A periodic orbit of a general model.

    Attributes
    ----------
    model : GeneralModel
        The model, with the parameter values of the orbit.
    period : float
        P, the orbit's period (k forcing periods).
    k : int
        Forcing periods per orbit period.
    events : tuple of str
        The event sequence: the name of each event in one period, in time order.
    event_index : tuple of int
        The same as indices into ``model.events``.
    modes : tuple of str
        The mode in force after each event (during the flight that follows it).
    t : ndarray, shape (m,)
        Event times, t[0] in [0, P).
    y_minus, y_plus : ndarray, shape (m, n)
        States just before and just after each event.
    durations : ndarray, shape (m,)
        Flight times from event j to event j + 1.
    speeds : ndarray, shape (m,)
        dg/dt along the flow just before each event, signed by the event's direction
        (> 0 for a crossing the event accepts; 0 is a grazing event).
    margin : float
        Smallest distance to firing, -direction * g, of any active surface inside the
        flights (inf if none): the orbit is admissible when ``margin > 0`` and every speed
        is > 0.
    monodromy : ndarray, shape (n, n)
        From just after the first event over one period (for m = 0: from t = 0).
    multipliers : ndarray, shape (n,)
        Its eigenvalues, largest modulus first.
    delay_multiples : tuple of int
        tau_i / P for each delayed slot.
    start : tuple
        (t0, y0, mode) where the orbit's first flight starts (after the first event).
    residual : float
        Max norm of the shooting equations at the solution.
    info : dict
        Newton iterations, tolerances, the closest approach's (event, time).
    shooting : GeneralShooting
        The shooting equations it solves (its flow evaluates :meth:`state`).
    autonomous : bool
        True for an orbit of an autonomous model: its period was an unknown (phase condition
        t_1 = 0) and one multiplier is 1 (the flow's direction), left out of :attr:`stable`.
    """

    model: GeneralModel
    period: float
    k: int
    events: tuple[str, ...]
    event_index: tuple[int, ...]
    modes: tuple[str, ...]
    t: np.ndarray
    y_minus: np.ndarray
    y_plus: np.ndarray
    durations: np.ndarray
    speeds: np.ndarray
    margin: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    delay_multiples: tuple[int, ...]
    start: tuple
    residual: float
    info: dict = field(default_factory=dict)
    shooting: Any = field(default=None, repr=False, compare=False)
    autonomous: bool = False

    @property
    def n_events(self) -> int:
        """Events per period."""
        return int(self.t.size)

    @property
    def admissible(self) -> bool:
        """True when no surface is crossed inside the flights and every event is crossed."""
        return bool(self.margin > 0 and np.all(self.speeds > 0))

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        """The multipliers without the trivial 1 of an autonomous orbit, shape (n or n-1,)."""
        mu = self.multipliers
        if not self.autonomous or not np.all(np.isfinite(mu)):
            return mu
        return np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))

    @property
    def stable(self) -> bool:
        """True when every (nontrivial) multiplier is inside the unit circle (delays frozen)."""
        return bool(np.max(np.abs(self.nontrivial_multipliers)) < 1.0)

    def to_dataset(self) -> Any:
        """Return the orbit as an :class:`xarray.Dataset` (layout: :mod:`~.general.files`)."""
        from .files import general_orbit_dataset

        return general_orbit_dataset(self)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the orbit to a NetCDF file (``.nc``), model included; ``vi.load`` reads it."""
        from .files import save_general_orbit

        return save_general_orbit(self, path)

    def state(self, t: float, side: str = "right") -> np.ndarray:
        """Return the orbit's state at time ``t`` (any real t), shape (n,).

        At an event time ``side`` picks the limit ('left': before the jump).
        """
        sh = self.shooting or GeneralShooting(self.model, period=self.period, k=1)
        t0, y0, mode = self.start
        P = self.period
        tau = (t - t0) % P
        if self.n_events == 0:
            return sh.flow.propagate(mode, t0, y0, t0 + tau, variational=False)[0]
        rel = np.append(self.t - self.t[0], P)
        eps = 1e-13 * P
        if side == "left" and tau < eps:
            tau = P
        j = int(np.searchsorted(rel, tau + (-eps if side == "left" else eps), side="right") - 1)
        j = min(max(j, 0), self.n_events - 1)
        m = self.model.mode_names.index(self.modes[j])
        ta = self.t[j]
        return sh.flow.propagate(m, ta, self.y_plus[j], ta + (tau - rel[j]), variational=False)[0]


class GeneralShooting:
    """The shooting equations of one model at given parameter values.

    Parameters
    ----------
    model : GeneralModel
        The model (its parameter values unless ``values`` is given).
    period : float, str or None
        The forcing period (see :func:`~vibroimpact.analysis.general.equations.model_period`).
    k : int
        Forcing periods per orbit period.
    values : mapping, optional
        Parameter values overriding the model's.
    eqs : ModelEquations, optional
        Reuse already derived equations of ``model``.
    rtol, atol : float
        The flow's tolerances.
    """

    def __init__(
        self, model, period=None, k=1, values=None, eqs=None, rtol=RTOL, atol=ATOL,
        autonomous_ok=False,
    ):  # fmt: skip
        self.model = model
        self.eqs = eqs if eqs is not None else ModelEquations(model)
        self.values = dict(model.parameters() if values is None else values)
        self.autonomous = is_autonomous(model)
        self.period_expr = model_period(model, period, autonomous_ok)
        self.k = k
        self.flow = GeneralFlow(self.eqs, self.values, rtol, atol)
        if self.autonomous:
            if self.eqs.slots:
                raise ParameterError(
                    "model", model.source or "(general model)",
                    "an autonomous model with delays: the orbit's period is unknown, so the "
                    "delays cannot be multiples of it; not supported",
                )  # fmt: skip
            # the period is an unknown: this is only the estimate (NaN when not given)
            self.period = math.nan
            self.multiples: list[int] = []
        if self.period_expr is None:  # autonomous, no estimate given
            return
        subs = {sp.Symbol(kk, real=True): v for kk, v in self.values.items()}
        self.period = float(self.period_expr.xreplace(subs)) * k
        if not (math.isfinite(self.period) and self.period > 0):
            raise ParameterError("period", self.period, "a finite number > 0")
        if not self.autonomous:
            self.multiples = delay_multiples(self.eqs, self.values, self.period)

    def times(self, z, m):
        """Return the event times and the period held in ``z``.

        Forced: z = (t_1..t_m, y...), P fixed. Autonomous (the phase condition t_1 = 0):
        z = (P, t_2..t_m, y...).
        """
        if self.autonomous:
            return np.concatenate([[0.0], z[1:m]]), float(z[0])
        return z[:m], self.period

    def to_unknowns(self, z, m, period):
        """Return the standard unknowns (t_1..t_m, y...) as this system's unknowns."""
        z = np.asarray(z, dtype=float)
        if not self.autonomous:
            return z
        if m == 0:
            raise ParameterError(
                "guess", "(no events)",
                "an autonomous orbit without events needs a Poincare section: not supported",
            )  # fmt: skip
        if not (math.isfinite(period) and period > 0):
            raise ParameterError(
                "period", period, "an estimate of the autonomous orbit's period (> 0)"
            )
        t = z[:m]
        return np.concatenate([[period], t[1:] - t[0], z[m:]])

    def residual(self, z, seq, start_mode=0, jacobian=True):
        """Return F(z) and dF/dz for the event sequence ``seq`` ((event, mode after) pairs).

        For an empty sequence z is the state at t = 0 (mode ``start_mode``). Without
        ``jacobian`` the variational equations are not integrated and dF/dz is None.
        """
        n, fl = self.eqs.n, self.flow
        m = len(seq)
        if m == 0:
            P = self.period
            y1, Phi, _ = fl.propagate(start_mode, 0.0, z, P, jacobian, dense=False)
            return y1 - z, (Phi - np.eye(n) if jacobian else None)
        t, P = self.times(z, m)
        ym = z[m:].reshape(m, n)
        N = m * (1 + n)
        F, J = np.empty(N), np.zeros((N, N))
        for j, (ev, _) in enumerate(seq):
            p0 = fl.p[seq[j - 1][1]]
            F[j] = self.eqs.g(ev, t[j], list(ym[j]), p0)
            if not (self.autonomous and j == 0):  # autonomous: dg/dt = 0 anyway
                J[j, j] = self.eqs.g_t(ev, t[j], list(ym[j]), p0)
            J[j, m + j * n : m + (j + 1) * n] = self.eqs.grad_g(ev, t[j], list(ym[j]), p0)
        for j, (ev, mode) in enumerate(seq):
            jn = (j + 1) % m
            before = seq[j - 1][1]
            t0, t1 = t[j], t[jn] + (P if jn == 0 else 0.0)
            if not t1 > t0:
                raise NoOrbitError("the events of the orbit are not in time order")
            pb = fl.p[before]
            y0 = self.eqs.h(ev, t0, list(ym[j]), pb)
            y1, Phi, _ = fl.propagate(mode, t0, y0, t1, jacobian, dense=False)
            rows = slice(m + j * n, m + (j + 1) * n)
            F[rows] = y1 - ym[jn]
            if not jacobian:
                continue
            # column 0 is t_1, or P when autonomous (t_1 = 0 fixed: the last flight ends at P)
            J[rows, jn] += fl.field(mode, t1, y1)
            if not (self.autonomous and j == 0):
                J[rows, j] += Phi @ (self.eqs.h_t(ev, t0, list(ym[j]), pb) - fl.field(mode, t0, y0))
            J[rows, m + j * n : m + (j + 1) * n] += Phi @ self.eqs.Jh(ev, t0, list(ym[j]), pb)
            J[rows, m + jn * n : m + (jn + 1) * n] -= np.eye(n)
        return F, (J if jacobian else None)

    def solve(self, z, seq, start_mode=0, tol=1e-11, max_iter=30):
        """Newton's method on :meth:`residual`; return (z, iterations)."""
        m = len(seq)
        z = np.asarray(z, dtype=float).copy()
        for it in range(1, max_iter + 1):
            F, J = self.residual(z, seq, start_mode)
            try:
                dz = np.linalg.solve(J, -F)
            except np.linalg.LinAlgError as exc:
                raise NoOrbitError(f"singular shooting Jacobian at Newton iteration {it}") from exc
            if not np.all(np.isfinite(dz)):
                raise NoOrbitError(f"non-finite Newton update at iteration {it}")
            z = z + dz
            ysc = max(1e-300, float(np.max(np.abs(z[m:]))))
            tsc = self.times(z, m)[1] if m else 1.0
            scale = np.concatenate([np.full(m, abs(tsc)), np.full(z.size - m, ysc)])
            if np.max(np.abs(dz) / scale) < tol:
                return z, it
        raise NoOrbitError(f"Newton shooting did not converge in {max_iter} iterations")

    def orbit(self, z, seq, start_mode=0, info=None, strict=True) -> GeneralOrbit:
        """Return the :class:`GeneralOrbit` of a solution ``z`` (monodromy, margin, speeds).

        With ``strict`` False an event that is not transversal gives a NaN monodromy instead
        of :class:`~vibroimpact.errors.NoOrbitError`.
        """
        n, fl, model = self.eqs.n, self.flow, self.model
        m = len(seq)
        P = self.times(z, m)[1] if m else self.period
        F, _ = self.residual(z, seq, start_mode, jacobian=False)
        events = model.events
        if m == 0:
            y0 = np.asarray(z, dtype=float)
            _, Mono, _ = fl.propagate(start_mode, 0.0, y0, P)
            _, _, sol = fl.propagate(start_mode, 0.0, y0, 1.5 * P, variational=False)
            ex = {(k, e) for k in range(len(events)) for e in ("start", "end")}
            margin, kk, tm = fl.closest_approach(start_mode, sol, 0.0, 1.5 * P, exclude=ex)
            t = np.empty(0)
            ym = yp = np.empty((0, n))
            dur = speeds = np.empty(0)
            start = (0.0, y0, start_mode)
        else:
            t = np.array(self.times(z, m)[0], dtype=float)
            shift = P * math.floor(t[0] / P)
            t = t - shift
            ym = np.array(z[m:], dtype=float).reshape(m, n)
            yp = np.empty_like(ym)
            dur = np.empty(m)
            speeds = np.empty(m)
            Mono = np.eye(n)
            margin, kk, tm = math.inf, -1, math.nan
            for j, (ev, _) in enumerate(seq):
                before = seq[j - 1][1]
                yp[j] = fl.jump(ev, before, t[j], ym[j])
                d = events[ev].direction
                sp_ = fl.speed(ev, before, t[j], ym[j])
                speeds[j] = sp_ * (d if d != 0 else math.copysign(1.0, sp_))
            for i in range(m):
                j = (i + 1) % m
                ev, mode = seq[i]
                t1 = t[j] + (P if j == 0 else 0.0)
                dur[i] = t1 - t[i]
                _, Phi, sol = fl.propagate(mode, t[i], yp[i], t1)
                ex = {(ev, "start"), (seq[j][0], "end")}
                res = fl.closest_approach(mode, sol, t[i], t1, exclude=ex)
                if res[0] < margin:
                    margin, kk, tm = res
                try:
                    S = fl.saltation(seq[j][0], mode, seq[j][1], t1, ym[j])
                except NoOrbitError:
                    if strict:
                        raise
                    S = np.full((n, n), np.nan)
                Mono = S @ (Phi @ Mono)
            start = (float(t[0]), yp[0].copy(), int(seq[0][1]))
        if np.all(np.isfinite(Mono)):
            mu = np.linalg.eigvals(Mono)
            mu = mu[np.argsort(-np.abs(mu))]
        else:
            mu = np.full(n, np.nan + 0j)
        info = dict(info or {})
        info.update({
            "closest": (events[kk].name if kk >= 0 else None, tm),
            "rtol": fl.rtol, "atol": fl.atol,
        })  # fmt: skip
        return GeneralOrbit(
            model=model if self.values == model.parameters() else model.replace(**self.values),
            period=P,
            k=self.k,
            events=tuple(events[ev].name for ev, _ in seq),
            event_index=tuple(int(ev) for ev, _ in seq),
            modes=tuple(model.mode_names[md] for _, md in seq),
            t=t,
            y_minus=ym,
            y_plus=yp,
            durations=dur,
            speeds=speeds,
            margin=float(margin),
            monodromy=Mono,
            multipliers=mu,
            delay_multiples=tuple(self.multiples),
            start=start,
            autonomous=self.autonomous,
            residual=float(np.max(np.abs(F))) if F.size else 0.0,
            info=info,
            shooting=self,
        )


def event_rows(result) -> list[tuple[float, str, str, str, np.ndarray]]:
    """(t, name, mode_before, mode_after, y_before) of each event of an oracle or engine run."""
    rows = []
    for e in result.events:
        if isinstance(e, tuple):
            rows.append((float(e[0]), e[1], e[2], e[3], np.asarray(e[4], dtype=float)))
        elif e.kind == "event":  # EventKind.USER, a StrEnum
            rows.append((float(e.t), e.name or e.detail, e.mode_before, e.mode_after,
                         np.asarray(e.y_before, dtype=float)))  # fmt: skip
        else:  # chatter, resting on a stop, release: not an orbit of isolated events
            rows.append((float(e.t), f"({e.kind}: {e.detail})", "", "", np.empty(0)))
    return rows


def _guess_from_run(model, result, P, t_end, autonomous=False):
    """The last period of a run as (z, seq, start_mode, period); checks the one before matches.

    Autonomous: ``P`` is an estimate; the events of the last estimated period give the
    sequence, and the period is the time since the same event one sequence earlier.
    """
    rows = event_rows(result)
    if autonomous:
        return _autonomous_guess(model, rows, P, t_end)
    last = [r for r in rows if t_end - P - 1e-9 * P <= r[0] < t_end - 1e-9 * P]
    prev = [r for r in rows if t_end - 2 * P - 1e-9 * P <= r[0] < t_end - P - 1e-9 * P]
    if [r[1] for r in last] != [r[1] for r in prev]:
        raise NoOrbitError(
            f"the run has not settled into a {P:.6g}-periodic orbit: events "
            f"{[r[1] for r in prev]} in the period before the last, {[r[1] for r in last]} in "
            "the last; give guess=, more transient_periods, or another k"
        )
    names, modes = [ev.name for ev in model.events], model.mode_names
    odd = [r for r in rows if r[1] not in names]
    if odd and (odd[-1][0] >= t_end - 2 * P or rows[-1][1] not in names):
        raise NoOrbitError(
            f"the run ends with {odd[-1][1]} at t = {odd[-1][0]:.6g}, not on an orbit of "
            "isolated events: give guess="
        )
    if not last:
        y = np.asarray(result.state(t_end - P), dtype=float).reshape(-1)
        mode = 0
        before = [r for r in rows if r[0] < t_end - P]
        if before:
            mode = modes.index(before[-1][3])
        return y, (), mode, P
    seq = tuple((names.index(r[1]), modes.index(r[3])) for r in last)
    z = np.concatenate([[r[0] for r in last], np.concatenate([r[4] for r in last])])
    return z, seq, 0, P


def _autonomous_guess(model, rows, P_est, t_end):
    names, modes = [ev.name for ev in model.events], model.mode_names
    m = sum(1 for r in rows if r[0] >= t_end - P_est)
    if m == 0 or len(rows) < 2 * m or any(r[1] not in names for r in rows[-2 * m :]):
        raise NoOrbitError(
            f"the run's last {P_est:.6g} (the period's estimate) holds {m} events, not the "
            "cycle of an orbit with events: give guess= or another period="
        )
    # the shortest cycle of events (at most those of the estimated period) that repeats
    scale = max(1e-300, max(float(np.max(np.abs(r[4]))) for r in rows[-2 * m :]))
    for c in range(1, m + 1):
        last, prev = rows[-c:], rows[-2 * c : -c]
        same = [r[1] for r in last] == [r[1] for r in prev]
        if same and np.max(np.abs(last[-1][4] - prev[-1][4])) < 1e-4 * scale:
            break
    else:
        raise NoOrbitError(
            f"the run has not settled: no cycle of events repeats in its last {P_est:.6g}; "
            "give guess= or more transient_periods"
        )
    seq = tuple((names.index(r[1]), modes.index(r[3])) for r in last)
    z = np.concatenate([[r[0] for r in last], np.concatenate([r[4] for r in last])])
    return z, seq, 0, float(last[0][0] - prev[0][0])


def find_general_orbit(
    model: GeneralModel,
    *,
    period: float | str | None = None,
    k: int = 1,
    guess: Any = None,
    transient_periods: int = 100,
    simulator: str = "auto",
    values: Mapping[str, float] | None = None,
    tol: float = 1e-11,
    max_iter: int = 30,
    rtol: float = RTOL,
    atol: float = ATOL,
) -> GeneralOrbit:
    """Find a periodic orbit of a general model by Newton multiple shooting.

    Parameters
    ----------
    model : GeneralModel
        The model. Every delay must be an integer multiple of the orbit's period.
    period : float, str or None
        The forcing period: a number, an expression of the parameters or delays
        (``"2*pi/w"``, ``"T"``), or None to read it from the harmonic terms of the equations.
    k : int
        Forcing periods per orbit period.
    guess : GeneralOrbit, run result, or dict, optional
        A :class:`GeneralOrbit`; a run of the model (the oracle's
        :class:`~vibroimpact.engine.reference_general.GeneralReferenceResult` or a
        :class:`~vibroimpact.Trajectory`) whose last period is taken, with ``guess_t_end``
        unknown: pass ``{"run": result, "t_end": t_end}``; or
        ``{"t": times, "y_minus": states, "events": names, "modes": modes}``;
        or ``{"y": state}`` for an orbit without events (the state at t = 0).
        Default: a run from the model's initial state for ``transient_periods`` periods
        (see ``simulator``), whose last period is taken.
    transient_periods : int
        Periods simulated for the default guess.
    simulator : {'auto', 'engine', 'frozen'}
        Who runs the default guess: 'engine' :func:`vibroimpact.simulate` (the delayed
        system, compiled); 'frozen' this package's integration of the model with each delayed
        state replaced by the current one (the same orbit; it converges when the orbit is
        stable with the delays frozen, whatever the delays do); 'auto' the engine, then the
        frozen model if the engine's run fails or has not settled.
    values : mapping, optional
        Parameter values overriding the model's.
    tol : float
        Newton stops when the scaled update is below ``tol``.
    max_iter : int
        Most Newton iterations.
    rtol, atol : float
        Tolerances of the flow (DOP853).

    Returns
    -------
    GeneralOrbit

    Raises
    ------
    ParameterError
        No period can be read, the model is autonomous, or a delay is not a multiple of P.
    NoOrbitError
        Newton does not converge, the run has not settled, or an event is not transversal.

    Examples
    --------
    A Duffing impact oscillator; the period is read from cos(w*t):

    >>> import numpy as np
    >>> from vibroimpact.models.general import GeneralModel
    >>> model = GeneralModel.from_dict({"model": {
    ...     "type": "general", "states": ["x", "v"],
    ...     "parameters": {"c": 0.1, "b": 0.5, "A": 0.3, "w": 1.2, "s": 0.4, "R": 0.8},
    ...     "rhs": {"x": "v", "v": "-c*v - x - b*x**3 + A*cos(w*t)"},
    ...     "events": [{"name": "impact", "surface": "x - s", "direction": 1,
    ...                 "jump": {"v": "-R*v"}}]}})
    >>> orbit = find_general_orbit(model)
    >>> orbit.events, round(float(orbit.speeds[0]), 6), np.round(np.abs(orbit.multipliers), 4)
    (('impact',), 0.603662, array([0.6157, 0.6157]))
    """
    k = check_int("k", k, ge=1)
    sh = GeneralShooting(model, period, k, values, rtol=rtol, atol=atol, autonomous_ok=True)
    z, seq, start_mode, P_guess = _parse_guess(model, sh, guess, transient_periods, simulator)
    z = sh.to_unknowns(z, len(seq), P_guess)
    z, it = sh.solve(z, seq, start_mode, tol=tol, max_iter=max_iter)
    return sh.orbit(z, seq, start_mode, info={"iterations": it, "period": period})


def _guess_from_simulation(model, sh, transient_periods, simulator):
    """The last period of a run from the model's initial state.

    'engine': :func:`vibroimpact.simulate` (the delayed system, compiled); 'frozen': this
    package's integration of the frozen-delay model; 'auto': the engine, and the frozen model
    when the engine's run fails or has not settled into a P-periodic orbit.
    """
    P = sh.period
    if simulator in ("auto", "engine"):
        from ...errors import VibroimpactError
        from ...simulation import simulate

        run_model = model if sh.values == model.parameters() else model.replace(**sh.values)
        try:
            traj = simulate(run_model, transient_periods * P, rtol=1e-10)
            if not traj.status.ok:
                raise NoOrbitError(f"the run ended early: {traj.message}")
            return _guess_from_run(model, traj, P, transient_periods * P, sh.autonomous)
        except VibroimpactError:
            if simulator == "engine":
                raise
    y0 = np.array(model.initial_state, dtype=float)
    fl = GeneralFlow(sh.eqs, sh.values, rtol=1e-10, atol=1e-13)
    t1 = (transient_periods - 2) * P
    _, y_end, mode_end = fl.simulate(0, 0.0, y0, t1, chunk=0.5 * P)
    more, _, _ = fl.simulate(mode_end, t1, y_end, transient_periods * P, chunk=0.5 * P)
    names = [ev.name for ev in model.events]
    modes = model.mode_names

    class _Run:
        events = [(r[0], names[r[1]], modes[r[2]], modes[r[3]], r[4]) for r in more]

        @staticmethod
        def state(t):
            return fl.simulate(mode_end, t1, y_end, t, chunk=0.5 * P)[1]

    if not more and not sh.autonomous:
        y = fl.simulate(mode_end, t1, y_end, t1 + P, chunk=0.5 * P)[1]
        return y, (), mode_end, P
    return _guess_from_run(model, _Run, P, transient_periods * P, sh.autonomous)


def _parse_guess(model, sh, guess, transient_periods, simulator="auto"):
    names, modes = [ev.name for ev in model.events], model.mode_names
    P = sh.period
    if guess is None:
        transient_periods = check_int("transient_periods", transient_periods, ge=2)
        if simulator not in ("auto", "engine", "frozen"):
            raise ParameterError("simulator", simulator, "'auto', 'engine' or 'frozen'")
        if not P > 0:  # NaN: an autonomous model without an estimate
            raise ParameterError(
                "period", None,
                "an estimate of the autonomous orbit's period, to run the model for a guess",
            )  # fmt: skip
        return _guess_from_simulation(model, sh, transient_periods, simulator)
    if isinstance(guess, GeneralOrbit):
        seq = tuple(
            (names.index(e), modes.index(md))
            for e, md in zip(guess.events, guess.modes, strict=True)
        )
        if not seq:
            return np.asarray(guess.start[1], dtype=float), (), int(guess.start[2]), P
        return np.concatenate([guess.t, guess.y_minus.ravel()]), seq, 0, guess.period
    if isinstance(guess, Mapping) and "run" in guess:
        return _guess_from_run(model, guess["run"], P, float(guess["t_end"]), sh.autonomous)
    if isinstance(guess, Mapping) and "y" in guess:
        mode = modes.index(guess.get("mode", modes[0]))
        return np.asarray(guess["y"], dtype=float), (), mode, P
    if isinstance(guess, Mapping) and "t" in guess:
        tt = np.atleast_1d(np.asarray(guess["t"], dtype=float))
        ym = np.atleast_2d(np.asarray(guess["y_minus"], dtype=float))
        evs = list(guess["events"])
        md = list(guess.get("modes", [modes[0]] * len(evs)))
        for e in evs:
            if e not in names:
                raise ParameterError("guess", e, f"event names are {names}")
        seq = tuple((names.index(e), modes.index(x)) for e, x in zip(evs, md, strict=True))
        return np.concatenate([tt, ym.ravel()]), seq, 0, float(guess.get("period", P))
    raise ParameterError(
        "guess", type(guess).__name__,
        'a GeneralOrbit, {"run": result, "t_end": t}, {"t", "y_minus", "events"} or {"y"}',
    )  # fmt: skip


def general_monodromy(orbit: GeneralOrbit) -> np.ndarray:
    """Return the orbit's monodromy matrix (flights and saltation matrices over one period)."""
    return orbit.monodromy
