"""Periodic impact orbits as data, found by Newton shooting on the exact impact map.

A periodic impact orbit of period P = 2 pi k / omega is described by its impact sequence (which
stop, in what order), the impact times t_j in one period, the states just before (y_j^-) and just
after (y_j^+) each impact, and the flight durations. Between impacts the flow of the linear system
is exact (:class:`~vibroimpact.analysis.flow.LinearFlow`); on a T-periodic orbit with T = P the
delay loop vanishes, so the same orbit exists with and without the loop.

Unknowns of the multiple shooting: (t_j, y_j^-) for j = 1..m; equations: y_j^- on stop j's
surface and  flow(t_j -> t_{j+1}; reset_j(y_j^-)) = y_{j+1}^-  with t_{m+1} = t_1 + P,
y_{m+1}^- = y_1^-. The Jacobian is exact (matrix exponentials and vector fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from ..errors import NoOrbitError, ParameterError, check_int
from .flow import LinearFlow
from .shooting import reset_matrix, shooting_residual, sorted_multipliers, split_unknowns

if TYPE_CHECKING:
    from ..models import LinearSystem, Model

__all__ = [
    "PeriodicOrbit",
    "find_periodic_orbit",
    "monodromy",
    "floquet_multipliers",
    "section_map_jacobian",
    "gap_margin",
    "saltation_matrix",
    "orbit_from_shooting",
]


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic impact orbit.

    Attributes
    ----------
    system : LinearSystem
    period : float
        P = 2 pi k / omega.
    k : int
        Excitation periods per orbit period.
    stops : tuple of int
        The impact sequence: index of the stop hit at each impact, in order.
    t : ndarray, shape (m,)
        Impact times, t[0] in [0, P).
    y_minus, y_plus : ndarray, shape (m, 2 n)
        States just before and just after each impact.
    durations : ndarray, shape (m,)
        Flight times from impact j to impact j + 1.
    v_minus : ndarray, shape (m,)
        Incoming velocity towards the stop (> 0 for an admissible impact).
    margin : float
        Smallest interior local minimum of any gap along the flights (inf if none); the orbit is
        admissible when ``margin > 0`` and every ``v_minus > 0``.
    residual : float
        Norm of the shooting equations at the solution.
    """

    system: Any
    period: float
    k: int
    stops: tuple[int, ...]
    t: np.ndarray
    y_minus: np.ndarray
    y_plus: np.ndarray
    durations: np.ndarray
    v_minus: np.ndarray
    margin: float
    residual: float
    info: dict = field(default_factory=dict)

    @property
    def n_impacts(self) -> int:
        """Impacts per period."""
        return int(self.t.size)

    @property
    def admissible(self) -> bool:
        """True when no gap crosses its stop between impacts and every impact is incoming."""
        return bool(self.margin > 0 and np.all(self.v_minus > 0))

    @property
    def impact_phase(self) -> np.ndarray:
        """Return omega t_j mod 2 pi, the phase of the excitation cos(omega t) at each impact."""
        return np.mod(self.system.omega * self.t, 2 * math.pi)

    @cached_property
    def flow(self) -> LinearFlow:
        """The exact flow of the orbit's system between impacts."""
        return LinearFlow(self.system)

    def state(self, t: ArrayLike, side: str = "right") -> np.ndarray:
        """The orbit's state at times ``t`` (any real times), shape (m, 2 n).

        ``side`` picks the limit at an impact time: 'left' gives y_minus, 'right' y_plus.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        P = self.period
        tau = np.mod(t - self.t[0], P)
        out = np.empty((t.size, 2 * self.system.n_dof))
        starts = self.t - self.t[0]
        eps = 1e-12 * P
        for i, (tt, ta) in enumerate(zip(t, tau, strict=True)):
            if side == "left":
                # at (or within rounding after) an impact, continue the flight that ends there
                ta_l = ta if ta > eps else ta + P
                j = int(np.searchsorted(starts, ta_l - eps, side="left") - 1)
                t_abs0 = tt - (ta_l - starts[j])
            else:
                ta_r = ta if ta < P - eps else ta - P
                j = int(np.searchsorted(starts, ta_r + eps, side="right") - 1)
                t_abs0 = tt - (ta_r - starts[j])
            out[i] = self.flow.propagate(t_abs0, self.y_plus[j], tt)
        return out

    def multipliers(self) -> np.ndarray:
        """Floquet multipliers of the orbit without the loop (saltation monodromy)."""
        return floquet_multipliers(self)


def _guess_from_simulation(model, seq_len: int, period: float, transient_periods: int):
    from ..simulation import simulate

    traj = simulate(model, transient_periods * period, loop="off", rtol=1e-10)
    imp = traj.impacts
    if len(imp) < seq_len + 1:
        raise NoOrbitError(
            f"the simulation from rest made {len(imp)} impacts in {transient_periods} periods; "
            "give a guess for the orbit"
        )
    tt = imp.t[-seq_len:]
    ym = traj.state(tt, side="left")
    seq = tuple(int(s) for s in imp.stop[-seq_len:])
    return tt, ym, seq


def find_periodic_orbit(
    model: Model | LinearSystem,
    *,
    k: int | None = None,
    n_impacts: int = 1,
    guess: Any = None,
    transient_periods: int = 100,
    tol: float = 1e-13,
    max_iter: int = 50,
) -> PeriodicOrbit:
    """Find a periodic impact orbit by Newton shooting on the exact impact map.

    Parameters
    ----------
    model : OneDOF, TwoDOF or LinearSystem
    k : int, optional
        Excitation periods per orbit period (default: the model's ``k``, else 1).
    n_impacts : int
        Impacts per orbit period (used when the guess comes from a simulation).
    guess : PeriodicOrbit, Trajectory, or (t, y_minus, stops), optional
        Start of the Newton iteration. By default the model is simulated from rest without
        the loop for ``transient_periods`` periods and the last impacts are taken.
    tol : float
        Newton stops when the update and the residual are below ``tol`` (relative).

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    NoOrbitError
        If Newton does not converge or no guess can be found.

    Examples
    --------
    The paper's 1-DOF orbit: one impact per excitation period, on stop 0:

    >>> import vibroimpact as vi
    >>> from vibroimpact import analysis as an
    >>> orbit = an.find_periodic_orbit(vi.preset("paper-1dof"))
    >>> orbit.stops, orbit.admissible, round(float(orbit.v_minus[0]), 6)
    ((0,), True, 0.006765)
    """
    system = model.system()
    if k is None:
        k = int(getattr(model, "k", 1))
    k = check_int("k", k, ge=1)
    n_impacts = check_int("n_impacts", n_impacts, ge=1)
    if not system.stops:
        raise ParameterError("stops", (), "the system has no stop: there is no impact orbit")
    period = 2 * math.pi * k / system.omega
    flow = LinearFlow(system)
    if guess is None:
        tt, ym, seq = _guess_from_simulation(model, n_impacts, period, transient_periods)
    elif isinstance(guess, PeriodicOrbit):
        tt, ym, seq = guess.t, guess.y_minus, guess.stops
    elif hasattr(guess, "impacts"):
        imp = guess.impacts
        tt = imp.t[-n_impacts:]
        ym = guess.state(tt, side="left")
        seq = tuple(int(s) for s in imp.stop[-n_impacts:])
    else:
        tt, ym, seq = guess
        tt = np.atleast_1d(np.asarray(tt, float))
        ym = np.atleast_2d(np.asarray(ym, float))
        seq = tuple(int(s) for s in seq)
    m = len(seq)
    dim = 2 * system.n_dof
    # order the impacts in time and shift the first into [0, P)
    tt = np.asarray(tt, float) - period * math.floor(float(tt[0]) / period)
    z = np.concatenate([tt, np.asarray(ym, float).ravel()])
    scale = np.concatenate([np.full(m, period), np.full(m * dim, 1.0)])
    converged = False
    for it in range(max_iter):
        F, J = shooting_residual(z, flow, seq, period)
        try:
            dz = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError as exc:
            raise NoOrbitError(f"singular shooting Jacobian at iteration {it}") from exc
        z = z + dz
        ysc = max(1e-300, float(np.max(np.abs(z[m:]))))
        scale[m:] = ysc
        if np.max(np.abs(dz) / scale) < tol:
            converged = True
            break
    F, _ = shooting_residual(z, flow, seq, period)
    if not converged or not np.all(np.isfinite(F)):
        raise NoOrbitError(f"Newton shooting did not converge in {max_iter} iterations")
    return orbit_from_shooting(system, flow, k, seq, z, period, info={"iterations": it + 1})


def orbit_from_shooting(
    system: Any,
    flow: LinearFlow,
    k: int,
    seq: tuple[int, ...],
    z: np.ndarray,
    period: float,
    *,
    margin: bool = True,
    info: dict | None = None,
) -> PeriodicOrbit:
    """Return the :class:`PeriodicOrbit` of a solution ``z`` of the shooting equations.

    Parameters
    ----------
    system : LinearSystem
        The system the orbit belongs to.
    flow : LinearFlow
        Its exact flow (used for the residual and the gap margin).
    k : int
        Excitation periods per orbit period.
    seq : tuple of int
        The impact sequence.
    z : ndarray, shape (m (1 + 2 n),)
        Impact times and states just before the impacts
        (:func:`~vibroimpact.analysis.shooting.split_unknowns`).
    period : float
        The period P = 2 pi k / omega.
    margin : bool
        Compute :func:`gap_margin` (else the orbit's margin is inf).
    info : dict, optional
        Stored as the orbit's ``info``.

    Returns
    -------
    PeriodicOrbit
        With the first impact time shifted into [0, P).

    Raises
    ------
    NoOrbitError
        If the impacts are not in time order.
    """
    m = len(seq)
    dim = 2 * system.n_dof
    z = np.asarray(z, float)
    F, _ = shooting_residual(z, flow, seq, period)
    tt, ym = split_unknowns(z, m, dim)
    tt = tt - period * math.floor(tt[0] / period)
    yp = np.array([reset_matrix(system, seq[j]) @ ym[j] for j in range(m)])
    dur = np.array([(tt[(j + 1) % m] + (period if j == m - 1 else 0.0)) - tt[j] for j in range(m)])
    if np.any(dur <= 0):
        raise NoOrbitError("the impacts of the orbit are not in time order")
    n = system.n_dof
    vm = np.array(
        [system.stops[seq[j]].side * ym[j, n + system.stops[seq[j]].dof] for j in range(m)]
    )
    orbit = PeriodicOrbit(
        system=system,
        period=period,
        k=k,
        stops=tuple(seq),
        t=tt,
        y_minus=np.array(ym),
        y_plus=yp,
        durations=dur,
        v_minus=vm,
        margin=math.inf,
        residual=float(np.max(np.abs(F))),
        info={} if info is None else dict(info),
    )
    if margin:
        orbit = PeriodicOrbit(**{**orbit.__dict__, "margin": gap_margin(orbit, flow)})
    return orbit


def gap_margin(orbit: PeriodicOrbit, flow: LinearFlow | None = None, samples: int = 400) -> float:
    """Smallest interior local minimum of any stop's gap along the orbit's flights.

    Each flight is sampled at ``samples`` points; every sampled local minimum (and each flight
    end next to a non-impacting stop) is refined by a bounded scalar minimisation of the exact
    flow. Negative: the orbit crosses a stop between impacts (not admissible).
    """
    flow = LinearFlow(orbit.system) if flow is None else flow
    system = orbit.system
    best = math.inf
    for j in range(orbit.n_impacts):
        t0, y0, dur = orbit.t[j], orbit.y_plus[j], orbit.durations[j]
        tau = np.linspace(0.0, dur, samples)
        ys = flow.propagate(t0, y0, t0 + tau)
        hit_start = orbit.stops[j]
        hit_end = orbit.stops[(j + 1) % orbit.n_impacts]
        for js, st in enumerate(system.stops):
            g = st.side * (st.position - ys[:, st.dof])
            idx = [i for i in range(1, samples - 1) if g[i] <= g[i - 1] and g[i] <= g[i + 1]]

            def gap(q, st=st, t0=t0, y0=y0):
                return st.side * (st.position - flow.propagate(t0, y0, t0 + q)[st.dof])

            for i in idx:
                res = minimize_scalar(
                    gap,
                    bounds=(tau[i - 1], tau[i + 1]),
                    method="bounded",
                    options={"xatol": 1e-14 * max(1.0, dur)},
                )
                best = min(best, float(res.fun))
            # a stop other than the impacting ones may be closest at a flight end
            if js != hit_start:
                best = min(best, float(g[0]))
            if js != hit_end:
                best = min(best, float(g[-1]))
    return best


def saltation_matrix(
    system: Any, j: int, t: float, y_minus: np.ndarray, flow: LinearFlow
) -> np.ndarray:
    """Return the saltation matrix of stop j's impact at (t, y_minus).

    S = R + (f+ - R f-) n^T / (n^T f-), n the gradient of the gap.
    """
    n_dof = system.n_dof
    st = system.stops[j]
    Rm = reset_matrix(system, j)
    y_plus = Rm @ y_minus
    f_m = flow.field(t, y_minus)
    f_p = flow.field(t, y_plus)
    nvec = np.zeros(2 * n_dof)
    nvec[st.dof] = -st.side
    denom = nvec @ f_m
    if abs(denom) < 1e-300:
        raise NoOrbitError("grazing impact: the saltation matrix is singular")
    return Rm + np.outer(f_p - Rm @ f_m, nvec) / denom


def monodromy(orbit: PeriodicOrbit, flow: LinearFlow | None = None) -> np.ndarray:
    """Return the monodromy matrix over one period, from just after the first impact.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The orbit.
    flow : LinearFlow, optional
        The flow of ``orbit.system`` to use (default: a new :class:`LinearFlow`).

    Returns
    -------
    ndarray, shape (2 n, 2 n)
        Flights and saltation matrices multiplied over one period.
    """
    flow = LinearFlow(orbit.system) if flow is None else flow
    m = orbit.n_impacts
    Mono = np.eye(2 * orbit.system.n_dof)
    for i in range(m):
        j = (i + 1) % m
        Mono = flow.E(orbit.durations[i]) @ Mono
        t_imp = orbit.t[j] + (orbit.period if j == 0 else 0.0)
        Mono = saltation_matrix(orbit.system, orbit.stops[j], t_imp, orbit.y_minus[j], flow) @ Mono
    return Mono


def floquet_multipliers(orbit: PeriodicOrbit) -> np.ndarray:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus.

    Without the delay loop these decide the orbit's stability; with it, see
    :func:`delayed_spectrum`.

    Examples
    --------
    >>> import numpy as np, vibroimpact as vi
    >>> from vibroimpact import analysis as an
    >>> orbit = an.find_periodic_orbit(vi.preset("paper-1dof"))
    >>> np.round(np.abs(an.floquet_multipliers(orbit)), 4)
    array([0.6356, 0.6356])
    """
    return sorted_multipliers(monodromy(orbit))


def section_map_jacobian(orbit: PeriodicOrbit, eps: float = 1e-7) -> np.ndarray:
    """Return central finite differences of the exact impact map over one period.

    An independent check of :func:`monodromy`.

    The map takes the state on the first stop's surface just after impact, parametrised by
    (t, y^+ without the surface coordinate), to the same surface one period later. Each flight
    ends at the first root of the gap of the exact flow, located by bracketing and brentq.
    """
    from scipy.optimize import brentq

    system = orbit.system
    flow = LinearFlow(system)
    n = system.n_dof
    dim = 2 * n
    d0 = system.stops[orbit.stops[0]].dof
    free = [i for i in range(dim) if i != d0]

    def one_period(t0, y0):
        t, y = t0, y0
        for i in range(orbit.n_impacts):
            j = (i + 1) % orbit.n_impacts
            st = system.stops[orbit.stops[j]]
            dur = orbit.durations[i]

            def g(q, t=t, y=y, st=st):
                return st.side * (st.position - flow.propagate(t, y, t + q)[st.dof])

            lo, hi = 0.5 * dur, 1.5 * dur
            qs = np.linspace(lo, hi, 201)
            gs = st.side * (st.position - flow.propagate(t, y, t + qs)[:, st.dof])
            k_ = int(np.argmax(gs <= 0))
            if gs[k_] > 0:
                raise NoOrbitError("the perturbed flight does not reach the stop")
            q = brentq(g, qs[k_ - 1], qs[k_], xtol=1e-15, rtol=1e-15)
            ym = flow.propagate(t, y, t + q)
            t, y = t + q, reset_matrix(system, orbit.stops[j]) @ ym
        return t, y

    base_t, base_y = orbit.t[0], orbit.y_plus[0]
    Jac = np.empty((dim, dim))
    for c in range(dim):
        cols = []
        for sgn in (+1, -1):
            t0, y0 = base_t, base_y.copy()
            if c == 0:
                t0 = t0 + sgn * eps * orbit.period
            else:
                y0[free[c - 1]] += sgn * eps * max(1e-3, np.max(np.abs(base_y)))
            t1, y1 = one_period(t0, y0)
            cols.append(np.concatenate([[t1 - orbit.period], y1[free]]))
        h = 2 * (eps * orbit.period if c == 0 else eps * max(1e-3, np.max(np.abs(base_y))))
        Jac[:, c] = (cols[0] - cols[1]) / h
    return Jac
