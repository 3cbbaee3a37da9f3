"""Periodic orbits of a general model whose delays are not multiples of the period.

On a P-periodic orbit with a delay tau that is not a multiple of P, the delayed state
y(t - tau) is the orbit itself read tau earlier (its periodic extension), so the orbit is a
periodic solution of the delay equation, not of an ODE. It is found by piecewise collocation:

* the mesh over one period: the event times t_j (unknowns) and the breakpoints
  t_j + sum_i l_i tau_i (mod P), 1 <= sum_i l_i <= L: where the delayed argument crosses an
  event (sum 1: the delayed state jumps, so y' jumps) and where that kink propagates (sum
  l: y^(l) jumps); the mesh moves with the unknown event times;
* on each piece, the state's values at N + 1 Chebyshev-Lobatto points (a polynomial of degree
  N), collocated at the N Gauss-Legendre points: y' = f(t, y, y(t - tau_i)), the delayed
  values interpolated on the pieces of the orbit itself;
* at a breakpoint, continuity; at event j, the jump map y^+ = h_j(t_j, y^-) and the event
  condition g_j(t_j, y^-) = 0; the last piece ends at t_1 + P (periodicity).

Newton on all of it, with a forward-difference Jacobian. Within each piece the solution is
smooth up to the kinks of order > L, so the error falls geometrically in N until it reaches
that floor (see docs/general-analysis.md for the measured rates).

Stability (:func:`dde_orbit_spectrum`): the linearised delay equation
d' = A(t) d + sum_i B_i(t) d(t - tau_i) collocated on the same mesh, the monodromy over one
period acting on the history of ceil(max tau / P) periods (node values and event-time shifts),
with the saltation matrices (fields with the orbit's actual delayed values) at the events and,
at each arrival t_j + tau_i of a delayed jump, the impulse -(f(.., yd^+) - f(.., yd^-)) dt_j
(the shift dt_j of the event tau_i earlier moves the arrival). An arrival that coincides with
a current event with a nonzero impulse (tau_i a multiple of P) is refused here:
:func:`~vibroimpact.analysis.general.general_delayed_spectrum` treats it.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from ...errors import NoOrbitError, ParameterError, check_int
from .delayed import chebyshev
from .equations import ModelEquations, model_period
from .orbits import event_rows

__all__ = ["DDEOrbit", "DDESpectrum", "dde_orbit_spectrum", "find_dde_orbit", "refine_dde_orbit"]


@dataclass(frozen=True)
class _Item:
    """A mesh point: event ``j`` (``level == 0``) or breakpoint t_j + tau - w P.

    ``tau`` = sum_i l_i tau_i with ``level`` = sum_i l_i (level 1: a delayed jump arrives).
    """

    j: int
    level: int
    tau: float
    w: int


def _shifts(taus, L):
    """Every sum of the delays with 1 <= total multiplicity <= L, shortest first, once each."""
    out: dict = {}
    for counts in itertools.product(range(L + 1), repeat=len(taus)):
        lv = sum(counts)
        if 1 <= lv <= L:
            shift = sum(c * t for c, t in zip(counts, taus, strict=True))
            out.setdefault(round(shift, 12), (shift, lv))
    return sorted(out.values(), key=lambda v: (v[1], v[0]))


def _nodes(N: int):
    """Ascending Chebyshev-Lobatto nodes, weights, differentiation; Gauss points and maps."""
    D, x = chebyshev(N)
    x, D = x[::-1].copy(), D[::-1, ::-1].copy()
    w = (-1.0) ** np.arange(N + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    xg = np.polynomial.legendre.leggauss(N)[0]
    E = np.array([_bary(v, x, w) for v in xg])
    return x, w, D, xg, E, E @ D


def _bary(v, x, w):
    d = v - x
    k = np.flatnonzero(np.abs(d) < 1e-15)
    if k.size:
        row = np.zeros_like(x)
        row[k[0]] = 1.0
        return row
    r = w / d
    return r / r.sum()


@dataclass
class DDEOrbit:
    """A periodic orbit of a delay equation with events, by piecewise collocation.

    Attributes
    ----------
    model : GeneralModel
        The model.
    period : float
        The forcing period P (the orbit's).
    t, y_minus, y_plus : numpy.ndarray
        The event times in [t_1, t_1 + P) and the states just before and after them.
    events, modes : tuple of str
        Each event's name and the mode after it.
    N : int
        Collocation degree per piece.
    bounds : numpy.ndarray
        The mesh (piece ends), length pieces + 1, from t_1 to t_1 + P.
    values : numpy.ndarray
        Node values, shape (pieces, N + 1, n_states).
    residual : float
        The final residual's max norm.
    iterations : int
        Newton iterations.
    """

    model: Any
    period: float
    t: np.ndarray
    y_minus: np.ndarray
    y_plus: np.ndarray
    events: tuple
    modes: tuple
    N: int
    bounds: np.ndarray
    values: np.ndarray
    residual: float
    iterations: int
    problem: Any = field(repr=False, default=None)

    @property
    def n_events(self) -> int:
        """Events per period."""
        return len(self.events)

    def to_dataset(self) -> Any:
        """Return the orbit as an :class:`xarray.Dataset` (layout: :mod:`~.general.files`)."""
        from .files import dde_orbit_dataset

        return dde_orbit_dataset(self)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the orbit to a NetCDF file (``.nc``), model included; ``vi.load`` reads it."""
        from .files import save_dde_orbit

        return save_dde_orbit(self, path)

    def state(self, t, side: str = "right") -> np.ndarray:
        """Return the orbit's state at time ``t`` (periodic extension; ``side`` at a jump)."""
        return self.problem.evaluate(self.bounds, self.values, float(t), side)


class CollocationProblem:
    """The collocation equations of one event sequence on a fixed mesh structure."""

    def __init__(self, model, P, seq, t_guess, N, L):
        self.model, self.P, self.seq, self.N, self.L = model, P, seq, N, L
        self.eqs = eqs = ModelEquations(model)
        self.values = dict(model.parameters())
        self.n, self.m = eqs.n, len(seq)
        self.delays = eqs.slot_delays(self.values)
        self.slot_state = [s.state for s in eqs.slots]
        self.p = [eqs.parameter_vector(i, self.values) for i in range(len(model.modes))]
        self.x, self.w, self.D, self.xg, self.E, self.DE = _nodes(N)
        t0 = t_guess[0]
        items = [(_Item(j, 0, 0.0, 0), t_guess[j]) for j in range(self.m)]
        self.arrivals: dict = {}  # breakpoint -> the delayed jumps (j, tau, w) arriving there
        for shift, lv in _shifts(sorted(set(self.delays)), L):
            for j in range(self.m):
                s = t_guess[j] + shift
                w = math.floor((s - t0) / P)
                tt = s - w * P
                near = [abs((tt - u + P / 2) % P - P / 2) for _, u in items]
                i = int(np.argmin(near))
                if near[i] > 1e-7 * P:
                    items.append((_Item(j, lv, shift, w), tt))
                    i = len(items) - 1
                if lv == 1 and items[i][0].level > 0:  # a delayed jump arrives here
                    self.arrivals.setdefault(items[i][0], []).append((j, shift, w))
        items.sort(key=lambda it: it[1])
        self.items = [it for it, _ in items]
        self.n_pieces = len(self.items)
        mode, self.piece_mode = seq[-1][1], []
        for it in self.items:
            if it.level == 0:
                mode = seq[it.j][1]
            self.piece_mode.append(mode)
        self.size = self.m + self.n_pieces * (N + 1) * self.n

    def bounds(self, t):
        b = np.asarray([*(t[it.j] + it.tau - it.w * self.P for it in self.items), t[0] + self.P])
        if np.any(np.diff(b) <= 0.0):
            raise NoOrbitError("the events and delay breakpoints of the orbit left their order")
        return b

    def split(self, z):
        return z[: self.m], z[self.m :].reshape(self.n_pieces, self.N + 1, self.n)

    def locate(self, bounds, s, side="right"):
        """(periods back w >= 0 or -1 for ahead, piece, barycentric row) for time s."""
        u = s - bounds[0]
        w = math.floor(u / self.P)
        u -= w * self.P
        q = int(np.searchsorted(bounds, bounds[0] + u, side=side)) - 1
        q = min(max(q, 0), self.n_pieces - 1)
        a, b = bounds[q], bounds[q + 1]
        return -w - 1, q, _bary(2.0 * (bounds[0] + u - a) / (b - a) - 1.0, self.x, self.w)

    def evaluate(self, bounds, V, s, side="right"):
        _, q, row = self.locate(bounds, s, "left" if side == "left" else "right")
        return row @ V[q]

    def delayed(self, bounds, V, s):
        return [
            float(self.evaluate(bounds, V, s - d)[k])
            for d, k in zip(self.delays, self.slot_state, strict=True)
        ]

    def residual(self, z):
        t, V = self.split(z)
        b = self.bounds(t)
        eqs, out = self.eqs, []
        for q in range(self.n_pieces):
            a, h, mode = b[q], b[q + 1] - b[q], self.piece_mode[q]
            tg = a + h * (self.xg + 1.0) / 2.0
            Yg, dY = self.E @ V[q], self.DE @ V[q] * (2.0 / h)
            for i, s in enumerate(tg):
                yd = self.delayed(b, V, s)
                out.append(dY[i] - eqs.f(mode, s, list(Yg[i]), yd, self.p[mode]))
            nxt = (q + 1) % self.n_pieces
            end = V[q, -1]
            it = self.items[nxt]
            if it.level == 0:
                k = self.seq[it.j][0]
                te = b[q + 1]
                p = self.p[mode]
                out.append(V[nxt, 0] - eqs.h(k, te, list(end), p))
                out.append([eqs.g(k, te, list(end), p)])
            else:
                out.append(V[nxt, 0] - end)
        return np.concatenate([np.atleast_1d(np.asarray(r, dtype=float)) for r in out])

    def solve(self, z, tol=1e-12, max_iter=40):
        scale = np.concatenate([np.full(self.m, self.P), np.full(z.size - self.m, 1.0)])
        for it in range(1, max_iter + 1):
            r = self.residual(z)
            J = np.empty((r.size, z.size))
            for i in range(z.size):
                hh = 1e-7 * scale[i] * max(1.0, abs(z[i]) / scale[i])
                zz = z.copy()
                zz[i] += hh
                J[:, i] = (self.residual(zz) - r) / hh
            try:
                dz = np.linalg.solve(J, -r)
            except np.linalg.LinAlgError as exc:
                raise NoOrbitError(f"singular collocation Jacobian at iteration {it}") from exc
            z = z + dz
            if np.max(np.abs(dz) / scale) < tol:
                return z, float(np.max(np.abs(self.residual(z)))), it
        raise NoOrbitError(f"collocation Newton did not converge in {max_iter} iterations")


def _period(model, period) -> float:
    expr = model_period(model, period)
    if expr is None:  # model_period raises for an autonomous model; kept for the types
        raise ParameterError("period", period, "a forcing period (the model is autonomous)")
    subs = {sp.Symbol(k, real=True): float(v) for k, v in model.parameters().items()}
    return float(expr.xreplace(subs))


def _guess_run(model, P, transient_periods):
    from ...simulation import simulate

    t_end = transient_periods * P
    traj = simulate(model, t_end, rtol=1e-11)
    if not traj.status.ok:
        raise NoOrbitError(f"the guess run ended early: {traj.message}")
    return traj, t_end


def find_dde_orbit(
    model,
    period: float | str | None = None,
    *,
    N: int = 20,
    levels: int = 3,
    guess=None,
    transient_periods: int = 200,
) -> DDEOrbit:
    """Find a periodic orbit of a general model with delays not tied to the period.

    Parameters
    ----------
    model : GeneralModel
        A non-autonomous model with at least one event per period on the orbit.
    period : float or str, optional
        The period (as :func:`find_general_orbit`); by default read from the forcing.
    N : int
        Polynomial degree per piece (N Gauss collocation points).
    levels : int
        Breakpoints t_j + sum_i l_i tau_i with 1 <= sum_i l_i <= levels enter the mesh.
    guess : Trajectory, optional
        A run of the model settled on the orbit (its last period is taken); by default
        :func:`vibroimpact.simulate` over ``transient_periods`` periods (compiled engine).
    transient_periods : int
        Length of the default guess run.

    Returns
    -------
    DDEOrbit
    """
    N = check_int("N", N, ge=2)
    levels = check_int("levels", levels, ge=1)
    P = _period(model, period)
    if guess is None:
        traj, t_end = _guess_run(model, P, check_int("transient_periods", transient_periods, ge=3))
    else:
        traj, t_end = guess, float(guess.t_end)
    rows = [r for r in event_rows(traj) if t_end - P <= r[0] < t_end]
    names, modes = [ev.name for ev in model.events], model.mode_names
    if not rows or any(r[1] not in names for r in rows):
        raise NoOrbitError(
            "the last period of the guess run has no isolated events "
            f"({[r[1] for r in rows]}): orbits without events are not done here"
        )
    seq = tuple((names.index(r[1]), modes.index(r[3])) for r in rows)
    t_guess = np.array([r[0] for r in rows])
    return _collocate(model, P, seq, t_guess, N, levels, traj.state, shift=P)


def _collocate(model, P, seq, t_guess, N, levels, state, shift) -> DDEOrbit:
    """Solve the collocation from ``state(t, side)`` (read at t - ``shift``) as the guess."""
    names, modes = [ev.name for ev in model.events], model.mode_names
    prob = CollocationProblem(model, P, seq, t_guess, N, levels)
    b = prob.bounds(t_guess)
    V = np.empty((prob.n_pieces, N + 1, prob.n))
    for q in range(prob.n_pieces):
        s = b[q] + (b[q + 1] - b[q]) * (prob.x + 1.0) / 2.0 - shift
        V[q, :-1] = np.asarray(state(s[:-1], side="right"))
        V[q, -1] = np.asarray(state(s[-1], side="left"))
    z, res, its = prob.solve(np.concatenate([t_guess, V.ravel()]))
    t, V = prob.split(z)
    b = prob.bounds(t)
    ym, yp = [], []
    for j in range(prob.m):
        q = prob.items.index(_Item(j, 0, 0.0, 0))
        ym.append(V[q - 1, -1])
        yp.append(V[q, 0])
    return DDEOrbit(
        model, P, t.copy(), np.array(ym), np.array(yp), tuple(names[k] for k, _ in seq),
        tuple(modes[md] for _, md in seq), N, b, V, res, its, prob,
    )  # fmt: skip


def refine_dde_orbit(orbit: DDEOrbit, N: int) -> DDEOrbit:
    """Return the orbit collocated with degree ``N`` per piece, started from ``orbit``.

    Parameters
    ----------
    orbit : DDEOrbit
        A collocated orbit.
    N : int
        The new degree.

    Returns
    -------
    DDEOrbit
    """
    pr = orbit.problem

    def state(s, side="right"):
        return np.array([orbit.state(v, side) for v in np.atleast_1d(s)])

    N = check_int("N", N, ge=2)
    return _collocate(orbit.model, orbit.period, pr.seq, orbit.t, N, pr.L, state, shift=0.0)


@dataclass
class DDESpectrum:
    """Dominant Floquet multipliers of a :class:`DDEOrbit` under its delays.

    Attributes
    ----------
    multipliers : numpy.ndarray
        Largest first.
    radius : float
        The spectral radius (< 1: stable).
    N : int
        Collocation degree per piece.
    """

    multipliers: np.ndarray
    radius: float
    N: int

    @property
    def stable(self) -> bool:
        """Whether every multiplier is inside the unit circle."""
        return self.radius < 1.0


class _Linear:
    """The linearised delay equation on the orbit's mesh: one period's monodromy."""

    def __init__(self, orbit: DDEOrbit):
        pr = orbit.problem
        self.pr, self.orbit = pr, orbit
        b, V, P = orbit.bounds, orbit.values, orbit.period
        self.H = max(1, math.ceil(max(pr.delays) / P - 1e-12))
        self.block = pr.n_pieces * (pr.N + 1) * pr.n
        self.size = self.H * (self.block + pr.m)
        eqs, n = pr.eqs, pr.n
        self.pieces = []
        for q in range(pr.n_pieces):
            a, h, mode = b[q], b[q + 1] - b[q], pr.piece_mode[q]
            tg = a + h * (pr.xg + 1.0) / 2.0
            Yg = pr.E @ V[q]
            rows, Ablk, Bs = [], np.zeros((pr.N * n, pr.N * n)), []
            for i, s in enumerate(tg):
                yd = pr.delayed(b, V, s)
                Ablk[i * n : (i + 1) * n, i * n : (i + 1) * n] = eqs.A(
                    mode, s, list(Yg[i]), yd, pr.p[mode]
                )
                Bs.append(eqs.B(mode, s, list(Yg[i]), yd, pr.p[mode]))
                rows.append([pr.locate(b, s - d) for d in pr.delays])
            C = np.kron(pr.DE * (2.0 / h), np.eye(n)) - Ablk @ np.kron(pr.E, np.eye(n))
            self.pieces.append({"Cinv": np.linalg.inv(C[:, n:]), "C0": C[:, :n], "B": Bs,
                                "rows": rows})  # fmt: skip
        self.joins = [self._join(q) for q in range(pr.n_pieces)]

    def _join(self, q):
        """The map at the start of piece q: saltation at an event, impulse at an arrival."""
        pr, orb, eqs = self.pr, self.orbit, self.pr.eqs
        b, V = orb.bounds, orb.values
        it, prev = pr.items[q], (q - 1) % pr.n_pieces
        te = b[q]
        before, after = pr.piece_mode[prev], pr.piece_mode[q]
        ym, yp = V[prev, -1], V[q, 0]
        yd = pr.delayed(b, V, te)
        if it.level == 0:
            k = pr.seq[it.j][0]
            fm = eqs.f(before, te, list(ym), yd, pr.p[before])
            fp = eqs.f(after, te, list(yp), yd, pr.p[after])
            Jh, ht = eqs.Jh(k, te, list(ym), pr.p[before]), eqs.h_t(k, te, list(ym), pr.p[before])
            grad = eqs.grad_g(k, te, list(ym), pr.p[before])
            nvec = grad / (grad @ fm + eqs.g_t(k, te, list(ym), pr.p[before]))
            S = Jh + np.outer(fp - Jh @ fm - ht, nvec)
            self._check_simultaneous(te, q)
            return {"event": it.j, "S": S, "n": nvec}
        arrivals = pr.arrivals.get(it, [])
        if not arrivals:
            return {}
        # each delayed jump of event j arriving here switches its delay's slots y^- -> y^+
        # (with several at once, each from the common state: exact where f is affine in them)
        out = []
        for j, tau, w in arrivals:
            lo, hi = list(yd), list(yd)
            for s, (d, k) in enumerate(zip(pr.delays, pr.slot_state, strict=True)):
                if d == tau:
                    lo[s], hi[s] = float(orb.y_minus[j][k]), float(orb.y_plus[j][k])
            fhi = eqs.f(after, te, list(ym), hi, pr.p[after])
            out.append((-(fhi - eqs.f(after, te, list(ym), lo, pr.p[after])), j, w))
        return {"impulses": out}

    def _check_simultaneous(self, te, q):
        """Refuse a delayed jump that arrives exactly at a current event with an impulse."""
        pr, orb = self.pr, self.orbit
        for j in range(pr.m):
            for s, (d, k) in enumerate(zip(pr.delays, pr.slot_state, strict=True)):
                u = (orb.t[j] + d - te) / orb.period
                if abs(u - round(u)) < 1e-7 and orb.y_plus[j][k] != orb.y_minus[j][k]:
                    yd = pr.delayed(orb.bounds, orb.values, te)
                    hi = list(yd)
                    hi[s] = float(orb.y_plus[j][k])
                    lo = list(yd)
                    lo[s] = float(orb.y_minus[j][k])
                    md = pr.piece_mode[q]
                    ym = orb.values[(q - 1) % pr.n_pieces, -1]
                    df = pr.eqs.f(md, te, list(ym), hi, pr.p[md]) - pr.eqs.f(
                        md, te, list(ym), lo, pr.p[md]
                    )
                    if np.any(np.abs(df) > 0.0):
                        raise ParameterError(
                            "delay", d,
                            "a delayed jump arrives at the same time as a current event (the "
                            "delay is a multiple of the period): use general_delayed_spectrum",
                        )  # fmt: skip

    def step(self, u):
        pr, n, N = self.pr, self.pr.n, self.pr.N
        hist = u[: self.H * self.block].reshape(self.H, pr.n_pieces, N + 1, n)
        dts = u[self.H * self.block :].reshape(self.H, pr.m)
        new = np.zeros((pr.n_pieces, N + 1, n))
        ndt = np.zeros(pr.m)

        def read(w, q):
            return new[q] if w < 0 else hist[w, q]

        for q in range(pr.n_pieces):
            pre = hist[0, -1, -1] if q == 0 else new[q - 1, -1]
            jn = self.joins[q]
            if "S" in jn:
                ndt[jn["event"]] = -(jn["n"] @ pre)
                d0 = jn["S"] @ pre
            elif "impulses" in jn:
                d0 = pre.copy()
                for imp, j, w in jn["impulses"]:
                    d0 = d0 + imp * (ndt[j] if w == 0 else dts[w - 1, j])
            else:
                d0 = pre
            pc = self.pieces[q]
            rhs = -pc["C0"] @ d0
            for i in range(N):
                acc = np.zeros(n)
                for s, (w, qq, row) in enumerate(pc["rows"][i]):
                    acc += pc["B"][i][:, s] * (row @ read(w, qq)[:, pr.slot_state[s]])
                rhs[i * n : (i + 1) * n] += acc
            new[q, 0] = d0
            new[q, 1:] = (pc["Cinv"] @ rhs).reshape(N, n)
        nodes = np.concatenate([new[None], hist[:-1]])
        dd = np.concatenate([ndt[None], dts[:-1]])
        return np.concatenate([nodes.ravel(), dd.ravel()])


def dde_orbit_spectrum(orbit: DDEOrbit, n_show: int = 6) -> DDESpectrum:
    """Dominant Floquet multipliers of a :class:`DDEOrbit` (delays not tied to the period).

    Parameters
    ----------
    orbit : DDEOrbit
        From :func:`find_dde_orbit`; its degree N is the discretisation's.
    n_show : int
        How many multipliers to return.

    Returns
    -------
    DDESpectrum

    Raises
    ------
    ParameterError
        When a delayed jump arrives at a current event with a nonzero impulse.
    """
    if not orbit.problem.delays:
        raise ParameterError("orbit", "(no delays)", "the model has no delayed states")
    lin = _Linear(orbit)
    M = np.empty((lin.size, lin.size))
    e = np.zeros(lin.size)
    for i in range(lin.size):
        e[:] = 0.0
        e[i] = 1.0
        M[:, i] = lin.step(e)
    ev = np.linalg.eigvals(M)
    ev = ev[np.argsort(-np.abs(ev))]
    return DDESpectrum(ev[:n_show], float(abs(ev[0])), orbit.N)


def as_delayed_spectrum(orbit: DDEOrbit, n_show: int, estimate_error: bool):
    """The spectrum as a :class:`vibroimpact.analysis.delayed.DelayedSpectrum` (one piece)."""
    from ..delayed import DelayedSpectrum

    spec = dde_orbit_spectrum(orbit, n_show)
    err = 1e-12 * spec.radius
    if estimate_error:
        finer = dde_orbit_spectrum(refine_dde_orbit(orbit, orbit.N + 4), n_show)
        err += 2.0 * abs(finer.radius - spec.radius)
    mults = {"A": spec.multipliers, "B": spec.multipliers}
    radius = {"A": spec.radius, "B": spec.radius}
    return DelayedSpectrum(mults, radius, spec.radius, "A", orbit.N, err)
