"""The flow of a general model between events, its variational equations and saltation.

Between events the model's mode is fixed and the state obeys y' = f(t, y, yd); on an orbit
whose delays are integer multiples of its period every delayed slot equals the current state,
so the flow integrated here is that of y' = f(t, y, y) (:meth:`ModelEquations.f_orbit`),
together with the variational equations Phi' = (df/dy + sum_i df/dyd_i) Phi, Phi(t0) = I, in
one :func:`scipy.integrate.solve_ivp` call (DOP853, ``rtol`` 1e-12 and ``atol`` 1e-14 by
default: the shooting residuals are then exact to about 1e-12 of the state's size).

Events are located on the dense output: every active surface is sampled at the solver's
steps and ``samples`` points inside each, and a sign change in the event's direction is
refined by :func:`scipy.optimize.brentq` (``xtol`` 1e-15 relative to the time).

At an event with surface g, jump map h, fields f- before and f+ after, the saltation matrix
(Mueller 1995; Leine and Nijmeijer 2004) is

    S = dh/dy + (f+ - dh/dy f- - dh/dt) (dg/dy)^T / (dg/dy . f- + dg/dt),

which reduces to :func:`vibroimpact.analysis.saltation_matrix` for a rigid-stop impact of
the built-in models.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ...errors import NoOrbitError, SimulationError
from .equations import ModelEquations

__all__ = ["GeneralFlow", "RTOL", "ATOL", "TRANSVERSAL_TOL"]

#: Default solve_ivp tolerances of the flow and its variational equations.
RTOL = 1e-12
ATOL = 1e-14
#: An event is transversal when |dg/dt| > this times |dg/dy| |f| (+ |dg/dt|) at the orbit.
TRANSVERSAL_TOL = 1e-9


class GeneralFlow:
    """Propagation of a general model (delayed slots replaced by the current state).

    Parameters
    ----------
    eqs : ModelEquations
        The model's equations.
    values : mapping of str to float
        Parameter values.
    rtol, atol : float
        solve_ivp (DOP853) tolerances.
    """

    def __init__(self, eqs: ModelEquations, values: Mapping[str, float], rtol=RTOL, atol=ATOL):
        self.eqs = eqs
        self.values = dict(values)
        self.n = eqs.n
        self.p = [eqs.parameter_vector(m, values) for m in range(len(eqs.model.modes))]
        self.rtol, self.atol = rtol, atol

    # --- fields ---------------------------------------------------------------------------
    def field(self, mode: int, t: float, y: np.ndarray) -> np.ndarray:
        """Return the vector field f(t, y, y) in ``mode``, shape (n,)."""
        return self.eqs.f_orbit(mode, t, list(y), self.p[mode])

    def propagate(self, mode, t0, y0, t1, variational=True, dense=True):
        """Integrate from (t0, y0) to t1 in ``mode``.

        Returns
        -------
        y1 : ndarray, shape (n,)
        Phi : ndarray, shape (n, n) or None
            d y1 / d y0 (None when ``variational`` is False).
        sol : OdeSolution or None
            The dense output of the state (and of Phi), when ``dense``.
        """
        n, p = self.n, self.p[mode]
        y0 = np.asarray(y0, dtype=float)
        fn = self.eqs.flow_rhs(mode, variational)

        def rhs(t, u):
            return fn(t, u, p)

        u0 = np.concatenate([y0, np.eye(n).ravel()]) if variational else y0
        if t1 == t0:
            return y0.copy(), (np.eye(n) if variational else None), None
        atol = np.full(u0.size, self.atol)
        sol = solve_ivp(
            rhs, (t0, t1), u0, method="DOP853", rtol=self.rtol, atol=atol, dense_output=dense
        )
        if not sol.success:
            raise SimulationError(f"solve_ivp failed between t = {t0} and {t1}: {sol.message}")
        u1 = sol.y[:, -1]
        Phi = u1[n:].reshape(n, n) if variational else None
        return u1[:n].copy(), Phi, (sol.sol if dense else None)

    # --- events ---------------------------------------------------------------------------
    def active(self, mode: int) -> list[int]:
        """Return the indices of the events active in ``mode``."""
        name = self.eqs.model.mode_names[mode]
        return [k for k, ev in enumerate(self.eqs.model.events) if not ev.modes or name in ev.modes]

    def g(self, k: int, t: float, y, mode: int = 0) -> float:
        """Return event k's surface at (t, y) with the parameters of ``mode``."""
        return self.eqs.g(k, t, list(y), self.p[mode])

    def speed(self, k: int, mode: int, t: float, y_minus) -> float:
        """Return d/dt g_k along the flow at (t, y_minus) in ``mode``."""
        p = self.p[mode]
        f = self.field(mode, t, y_minus)
        return float(
            self.eqs.grad_g(k, t, list(y_minus), p) @ f + self.eqs.g_t(k, t, list(y_minus), p)
        )

    def jump(self, k: int, mode: int, t: float, y_minus) -> np.ndarray:
        """Return the state after event k's jump map, shape (n,)."""
        return self.eqs.h(k, t, list(y_minus), self.p[mode])

    def saltation(self, k: int, mode_before: int, mode_after: int, t: float, y_minus) -> np.ndarray:
        """Return the saltation matrix of event ``k`` at (t, y_minus) (see the module doc).

        Raises
        ------
        NoOrbitError
            When the flow is not transversal to the event's surface there.
        """
        eqs, p = self.eqs, self.p[mode_before]
        ym = list(y_minus)
        yp = eqs.h(k, t, ym, p)
        fm = self.field(mode_before, t, y_minus)
        fp = self.field(mode_after, t, yp)
        n = eqs.grad_g(k, t, ym, p)
        gt = eqs.g_t(k, t, ym, p)
        Jh = eqs.Jh(k, t, ym, p)
        denom = float(n @ fm + gt)
        scale = float(np.linalg.norm(n) * np.linalg.norm(fm) + abs(gt))
        if not abs(denom) > TRANSVERSAL_TOL * scale:
            name = eqs.model.events[k].name
            raise NoOrbitError(
                f"event {name!r} is not transversal at t = {t:.12g}: dg/dt = {denom:.3g} along "
                "the flow (a grazing event): the saltation matrix does not exist"
            )
        return Jh + np.outer(fp - Jh @ fm - eqs.h_t(k, t, ym, p), n) / denom

    def first_event(self, mode, sol, t0, t1, skip_start=(), samples: int = 16):
        """Return the first event (index, time) of the segment's dense output, or None.

        ``skip_start``: events not taken at the segment's start (the one that began it).
        """
        best = None
        grid = _grid(sol, t0, t1, samples)
        ys = sol(grid)[: self.n]
        eps = 1e-12 * max(1.0, abs(t1 - t0))
        for k in self.active(mode):
            d = self.eqs.model.events[k].direction
            g = np.array([self.g(k, tt, ys[:, i], mode) for i, tt in enumerate(grid)])
            for i in range(grid.size - 1):
                a, b = g[i], g[i + 1]
                crosses = (a < 0.0 <= b and d >= 0) or (a > 0.0 >= b and d <= 0)
                if not crosses or (k in skip_start and grid[i] - t0 < eps):
                    continue
                te = grid[i + 1] if b == 0.0 else brentq(
                    lambda s, k=k: self.g(k, s, sol(s)[: self.n], mode), grid[i], grid[i + 1],
                    xtol=1e-15 * max(1.0, abs(grid[i])), rtol=4 * np.finfo(float).eps,
                )  # fmt: skip
                if best is None or te < best[1]:
                    best = (k, te)
                break
        return best

    def closest_approach(self, mode, sol, t0, t1, exclude=(), samples: int = 16):
        """Return (value, event, time) of the closest approach to any active surface.

        The distance to firing is -direction * g (for direction 0: |g|); its smallest
        interior local minimum (and its values at the segment's ends, unless zero there: a
        surface through the event that ends or starts the segment) is returned.
        ``exclude`` lists (event, end) pairs not counted at a segment end ('start' or 'end'),
        the events the segment begins and ends with. Negative: the segment crosses a surface.
        """
        best = (math.inf, -1, math.nan)
        grid = _grid(sol, t0, t1, samples)
        ys = sol(grid)[: self.n]
        for k in self.active(mode):
            d = self.eqs.model.events[k].direction
            g = np.array([self.g(k, tt, ys[:, i], mode) for i, tt in enumerate(grid)])
            sgn = -float(d) if d != 0 else 1.0

            def dist(s, k=k, sgn=sgn, d=d):
                v = self.g(k, s, sol(s)[: self.n], mode)
                return sgn * v if d != 0 else abs(v)

            q = sgn * g if d != 0 else np.abs(g)
            for i in range(1, grid.size - 1):
                if q[i] <= q[i - 1] and q[i] <= q[i + 1]:
                    res = minimize_scalar(
                        dist, bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                        options={"xatol": 1e-14 * max(1.0, abs(t1))},
                    )  # fmt: skip
                    if res.fun < best[0]:
                        best = (float(res.fun), k, float(res.x))
            # at an end, a surface through the event's point (a zero there) is that event's
            zero = 1e-12 * max(1.0, float(np.max(np.abs(ys))))
            if (k, "start") not in exclude and abs(q[0]) > zero and q[0] < best[0]:
                best = (float(q[0]), k, float(grid[0]))
            if (k, "end") not in exclude and abs(q[-1]) > zero and q[-1] < best[0]:
                best = (float(q[-1]), k, float(grid[-1]))
        return best

    def simulate(self, mode, t0, y0, t_end, chunk=math.inf, max_events=100_000):
        """Run the frozen-delay model from (t0, y0) to ``t_end`` with its events.

        Each solve_ivp call spans at most ``chunk`` (events are searched in it).

        Returns
        -------
        rows : list of (t, event, mode_before, mode_after, y_before)
        y_end : ndarray, shape (n,)
            The state at ``t_end``.
        mode_end : int
        """
        model = self.eqs.model
        t, y, rows = float(t0), np.asarray(y0, dtype=float), []
        skip: tuple[int, ...] = ()
        while t < t_end:
            t1 = min(t_end, t + chunk)
            _, _, sol = self.propagate(mode, t, y, t1, variational=False)
            hit = self.first_event(mode, sol, t, t1, skip_start=skip)
            if hit is None:
                t, y, skip = t1, sol(t1)[: self.n], ()
                continue
            k, te = hit
            ym = sol(te)[: self.n]
            ev = model.events[k]
            after = mode if ev.mode is None else model.mode_names.index(ev.mode)
            rows.append((te, k, mode, after, ym))
            if ev.terminal:
                raise NoOrbitError(f"the terminal event {ev.name!r} fired at t = {te:.12g}")
            if len(rows) > max_events:
                raise NoOrbitError(f"more than {max_events} events by t = {te:.12g}: chatter?")
            t, y, mode, skip = te, self.jump(k, mode, te, ym), after, (k,)
        return rows, y, mode


def _grid(sol, t0: float, t1: float, samples: int) -> np.ndarray:
    ts = np.asarray(sol.ts, dtype=float)
    ts = ts[(ts >= t0) & (ts <= t1)]
    ts = np.unique(np.concatenate([[t0, t1], ts]))
    return np.unique(
        np.concatenate(
            [np.linspace(a, b, samples + 1) for a, b in zip(ts[:-1], ts[1:], strict=True)]
        )
    )
