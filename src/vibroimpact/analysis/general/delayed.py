"""Stability of a general model's periodic orbit under its delays: the delayed spectrum.

On an orbit of period P whose delays are tau_i = k_i P every delayed state equals the current
one, but perturbations d obey the linear delay equation

    d' = A(t) d + sum_i B_i(t) d(t - tau_i),   A = df/dy,  B_i = df/dyd_i  (on the orbit),

between events, with the saltation matrix S_j at event j (:class:`GeneralFlow.saltation`).
The history over K = max k_i periods is discretised on each flight by Chebyshev points
(N + 1 per flight, the same nodes in every period, so the delayed values are nodes of an
earlier period) and the equation collocated: spectral convergence in N. This generalises
:func:`vibroimpact.analysis.delayed_spectrum` (one delay T = P, constant A and B) to
time-dependent A, B, several delays and any jump map.

The delayed jump. At event j the delayed slots of delay tau_i jump too (from y_j^- to
y_j^+ of the event k_i periods ago). A perturbed motion shifts the current event by dt_now
and the arrival of delay i's jump by dt_old_i (the shift of that earlier event). Between the
instants the field differs from the orbit's: before the current event by
f(y^-, yd with the arrived jumps) - f(y^-, yd^-), after it by f(y^+, yd with the arrived
jumps) - f(y^+, yd^+). The impulses before the event move the event (dt_now solves
dt_now = -n . (pre + impulse), n = dg/dy / (dg/dy . f^- + dg/dt)) and pass through S; the
ones after it add to the state after the event. For one delay with n . impulse = 0 this is
the built-in's two-case treatment ('A': the current event first, 'B': the delayed jump
first). The linearised map is piecewise linear in the ordering of the instants: the spectrum
of the piece 'A' (every delayed jump after the current event) and 'B' (every one before)
is returned, and the asymptotic contraction per period of the piecewise map, iterated with
the ordering chosen at every event: the rate a simulation shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError, check_int
from ..delayed import DelayedSpectrum, growth_rate
from .orbits import GeneralOrbit, GeneralShooting

__all__ = ["general_delayed_spectrum"]


def chebyshev(N: int):
    """Chebyshev points x_k = cos(pi k / N) and the differentiation matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


@dataclass
class _Event:
    S: np.ndarray  # saltation matrix
    n: np.ndarray  # dg/dy / (dg/dy . f- + dg/dt)
    pre: list  # pre[J]: field change before the event with the groups in J arrived
    post: list  # post[J]: field change after it with the groups in J arrived
    Jh: np.ndarray


class _Linearised:
    """The linearised delayed map over one period, on Chebyshev nodes."""

    def __init__(self, orbit: GeneralOrbit, N: int):
        sh = orbit.shooting or GeneralShooting(orbit.model, orbit.info.get("period"), orbit.k)
        eqs, fl = sh.eqs, sh.flow
        self.n, self.N = eqs.n, N
        if not eqs.slots:
            raise ParameterError("orbit", "(no delays)", "the model has no delayed states")
        ks = list(orbit.delay_multiples)
        self.groups = sorted(set(ks))  # one group per delay multiple k
        self.gslots = [[s for s, k in enumerate(ks) if k == g] for g in self.groups]
        self.K = max(self.groups)
        m = orbit.n_events
        self.m = max(m, 1)
        D, xc = chebyshev(N)
        modes = orbit.model.mode_names
        self.seg = []
        for j in range(self.m):
            if m == 0:
                t0, y0, mode = orbit.start
                dur = orbit.period
            else:
                t0, y0 = orbit.t[j], orbit.y_plus[j]
                mode, dur = modes.index(orbit.modes[j]), orbit.durations[j]
            tau = dur * (1.0 - xc) / 2.0  # ascending from 0 to dur
            _, _, sol = fl.propagate(mode, t0, y0, t0 + dur, variational=False)
            p = fl.p[mode]
            A_blocks: list[np.ndarray] = []
            B_blocks: list[list[np.ndarray]] = [[] for _ in self.groups]
            for q in tau[1:]:
                y = sol(t0 + q)[: self.n]
                yd = eqs.delayed_slots_on_orbit(y)
                A_blocks.append(eqs.A(mode, t0 + q, list(y), yd, p))
                Bs = eqs.B(mode, t0 + q, list(y), yd, p)
                for gi, slots in enumerate(self.gslots):
                    Bg = np.zeros((self.n, self.n))
                    for s in slots:
                        Bg[:, eqs.slots[s].state] += Bs[:, s]
                    B_blocks[gi].append(Bg)
            Dt = -2.0 / dur * D
            L = np.kron(Dt[1:, 1:], np.eye(self.n)) - _blockdiag(A_blocks)
            self.seg.append({
                "Linv": np.linalg.inv(L), "D0": Dt[1:, 0],
                "B": [_blockdiag(b) for b in B_blocks],
            })  # fmt: skip
        self.events = [self._event(orbit, sh, j) for j in range(m)] if m else []
        self.block = self.m * (N + 1) * self.n
        self.size = self.K * (self.block + m)

    def _event(self, orbit, sh, j) -> _Event:
        eqs, fl = sh.eqs, sh.flow
        modes = orbit.model.mode_names
        k = orbit.event_index[j]
        before = modes.index(orbit.modes[j - 1])
        after = modes.index(orbit.modes[j])
        t, ym, yp = orbit.t[j], orbit.y_minus[j], orbit.y_plus[j]
        S = fl.saltation(k, before, after, t, ym)
        pb, pa = fl.p[before], fl.p[after]
        grad = eqs.grad_g(k, t, list(ym), pb)
        nvec = grad / (grad @ fl.field(before, t, ym) + eqs.g_t(k, t, list(ym), pb))
        G = len(self.groups)

        def slots(J):
            yd = list(ym[[s.state for s in eqs.slots]])
            for gi in J:
                for s in self.gslots[gi]:
                    yd[s] = float(yp[eqs.slots[s].state])
            return yd

        subsets = range(1 << G)
        members = [[gi for gi in range(G) if J >> gi & 1] for J in subsets]
        f_pre0 = eqs.f(before, t, list(ym), slots([]), pb)
        f_post1 = eqs.f(after, t, list(yp), slots(range(G)), pa)
        pre = [eqs.f(before, t, list(ym), slots(J), pb) - f_pre0 for J in members]
        post = [eqs.f(after, t, list(yp), slots(J), pa) - f_post1 for J in members]
        return _Event(S, nvec, pre, post, eqs.Jh(k, t, list(ym), pb))

    def split(self, u):
        K, m, N, n = self.K, self.m, self.N, self.n
        nodes = u[: K * self.block].reshape(K, m, N + 1, n)
        dts = u[K * self.block :].reshape(K, len(self.events)) if self.events else None
        return nodes, dts

    def jump(self, ev: _Event, pre, dt_old, order):
        """The state after an event and its time shift, for an ordering of the instants.

        ``order``: None (chosen by the times), 'A' (delayed jumps after the event) or 'B'
        (before), groups in index order within a forced case.
        """
        nd = ev.n
        G = len(dt_old)
        groups = sorted(range(G), key=lambda g: dt_old[g]) if order is None else list(range(G))
        eps = np.zeros(self.n)
        J, last = 0, 0.0
        dt = -(nd @ pre)
        pending = list(groups)
        while pending:
            g = pending[0]
            # the event would come at dt with the groups in J arrived: does g arrive first?
            first = (order == "B") if order is not None else dt_old[g] < dt
            if not first:
                break
            eps = eps + ev.pre[J] * (dt_old[g] - last)
            last = dt_old[g]
            J |= 1 << g
            pending.pop(0)
            dpre = ev.pre[J]
            dt = (-(nd @ (pre + eps)) + (nd @ dpre) * last) / (1.0 + nd @ dpre)
        eps = eps + ev.pre[J] * (dt - last)
        out = ev.S @ (pre + eps)
        last = dt
        for g in pending:
            out = out + ev.post[J] * (dt_old[g] - last)
            last = dt_old[g]
            J |= 1 << g
        return out, dt

    def step(self, u, order=None):
        """One period of the linearised map; return the new state and the orderings used."""
        old, dts = self.split(u)
        new = np.empty_like(old[0])
        new_dts = np.zeros(len(self.events))
        cases = []
        for j, sg in enumerate(self.seg):
            pre = old[0, self.m - 1, -1] if j == 0 else new[j - 1, -1]
            if self.events:
                ev = self.events[j]
                dt_old = [dts[g - 1, j] for g in self.groups]
                y0, dt = self.jump(ev, pre, dt_old, order)
                new_dts[j] = dt
                cases.append("A" if all(d >= dt for d in dt_old) else "B")
            else:
                y0 = pre
            rhs = -np.kron(sg["D0"], y0)
            for gi, g in enumerate(self.groups):
                rhs = rhs + sg["B"][gi] @ old[g - 1, j, 1:].ravel()
            new[j, 0] = y0
            new[j, 1:] = (sg["Linv"] @ rhs).reshape(self.N, self.n)
        nodes = np.concatenate([new[None], old[:-1]])
        parts = [nodes.ravel()]
        if self.events:
            parts.append(np.concatenate([new_dts[None], dts[:-1]]).ravel())
        return np.concatenate(parts), "".join(cases)

    def matrix(self, order) -> np.ndarray:
        Mx = np.empty((self.size, self.size))
        e = np.zeros(self.size)
        for i in range(self.size):
            e[:] = 0.0
            e[i] = 1.0
            Mx[:, i] = self.step(e, order)[0]
        return Mx


def _blockdiag(blocks) -> np.ndarray:
    n = blocks[0].shape[0]
    out = np.zeros((n * len(blocks), n * len(blocks)))
    for i, b in enumerate(blocks):
        out[i * n : (i + 1) * n, i * n : (i + 1) * n] = b
    return out


def general_delayed_spectrum(
    orbit: GeneralOrbit,
    N: int = 24,
    n_iter: int = 3000,
    n_show: int = 6,
    rng: np.random.Generator | None = None,
    estimate_error: bool = True,
) -> DelayedSpectrum:
    """Dominant spectrum of the linearised delayed hybrid map of a general model's orbit.

    Parameters
    ----------
    orbit : GeneralOrbit or DDEOrbit
        From :func:`~vibroimpact.analysis.general.find_general_orbit` (each delay a multiple
        of the period), or from :func:`~vibroimpact.analysis.general.find_dde_orbit` (any
        delays; then :func:`~vibroimpact.analysis.general.dde_orbit_spectrum` on the orbit's
        own mesh and degree, ``N``, ``n_iter`` and ``rng`` unused, both pieces the same
        linear map and ``rate`` its spectral radius, ``rate_error`` from the orbit
        recollocated at N + 4). The model must have delayed states.
    N : int
        Chebyshev degree per flight (spectral convergence; check with 2N).
    n_iter : int
        Periods of the piecewise-linear iteration that measures the asymptotic rate.
    n_show : int
        How many dominant multipliers of each piece to return.
    rng : numpy.random.Generator, optional
        For the iteration's start vector (default: a fixed seed).
    estimate_error : bool
        Estimate ``rate_error`` with the collocation at N + 4 too (default); without, it is
        only the iteration's part.

    Returns
    -------
    DelayedSpectrum
        As :func:`vibroimpact.analysis.delayed_spectrum`: 'A' and 'B' multipliers and radii,
        ``rate`` (< 1: stable under the delays), the ordering ``pattern`` and ``rate_error``.
        Without delayed-jump impulses (no event, or no delayed state that jumps) the map is
        linear and ``rate`` is its spectral radius; otherwise the rate of the iterated
        piecewise map, averaged as the built-in does (its weighted Birkhoff average and
        error estimate, :func:`vibroimpact.analysis.delayed.growth_rate`).
    """
    N = check_int("N", N, ge=2)
    from .dde_orbit import DDEOrbit, as_delayed_spectrum

    if isinstance(orbit, DDEOrbit):  # delays not tied to the period: N is the orbit's own
        return as_delayed_spectrum(orbit, n_show, estimate_error)
    lin = _Linearised(orbit, N)
    mults, radius = {}, {}
    for c in ("A", "B"):
        ev = np.linalg.eigvals(lin.matrix(c))
        ev = ev[np.argsort(-np.abs(ev))]
        mults[c] = ev[:n_show]
        radius[c] = float(np.abs(ev[0]))
    disc = 0.0
    if estimate_error:
        finer = _Linearised(orbit, N + 4)
        for c in ("A", "B"):
            top = float(np.max(np.abs(np.linalg.eigvals(finer.matrix(c)))))
            disc = max(disc, 2.0 * abs(top - radius[c]))
    impulses = [np.any(p) for ev in lin.events for p in (*ev.pre, *ev.post)]
    if not any(impulses):
        rate = radius["A"]
        return DelayedSpectrum(mults, radius, rate, "A", N, disc + 1e-12 * max(rate, 1e-300))
    rng = rng or np.random.default_rng(12345)
    u = rng.standard_normal(lin.size)
    u /= np.linalg.norm(u)
    logs, pats = [], []
    for _ in range(n_iter):
        u, pat = lin.step(u)
        nu = np.linalg.norm(u)
        if nu == 0.0:
            return DelayedSpectrum(mults, radius, 0.0, pat, N, 0.0)
        logs.append(math.log(nu))
        pats.append(pat)
        u /= nu
    rate, err = growth_rate(np.asarray(logs))
    last = "".join(pats[-8:])
    pattern = last[0] if len(set(last)) == 1 else last
    return DelayedSpectrum(mults, radius, rate, pattern, N, err + disc)
