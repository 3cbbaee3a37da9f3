"""Grazing impacts and near-grazing flights of a finished run.

Found after the run from the impact table and the step interpolants, so runs of either engine
(compiled or Python) are covered in the same way and the integration is not touched:

* a **grazing impact** is an impact whose incoming velocity v_minus is below a threshold
  (``SolverOptions.grazing_velocity``, 1e-6 m/s by default): the mass reaches the stop almost
  tangentially, where the impact map is singular (its derivative grows like 1/v_minus);
* a **near-grazing flight** comes within ``tol`` of a stop without reaching it: an interior
  local minimum of the gap with 0 <= gap <= tol inside a step. The displacement interpolant of a
  step is a polynomial in theta (degree 7), so its minima are roots of its derivative; steps
  whose gap provably stays above ``tol`` (the triangle inequality on the coefficients) are
  skipped without root finding.

:func:`closest_approach` returns the smallest of those minima in a time window without the
``tol`` cut: how close the flights come to grazing (a sweep's ``min_gap``).

The engine finds every crossing of the interpolant into a stop, however shallow (see
:meth:`~vibroimpact.engine.integrator._Integrator.first_impact`); grazing impacts are therefore
in the impact table, and this module only labels them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..engine.history import POWER_MATRIX
from ..errors import check_real
from ..events import Event

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = ["find_grazing", "closest_approach", "Approach"]

_DEFAULT_GRAZING_VELOCITY = 1e-6


def _bernstein(n: int) -> np.ndarray:
    """B with ``b = B @ a``: the Bernstein coefficients on [0, 1] of ascending powers ``a``."""
    from math import comb

    B = np.zeros((n + 1, n + 1))
    for k in range(n + 1):
        for i in range(k + 1):
            B[k, i] = comb(k, i) / comb(n, i)
    return B


# the gap (degree 7) and its derivative (degree 6) on a step; a polynomial lies between the
# smallest and the largest of its Bernstein coefficients on [0, 1]
_BERNSTEIN_7 = _bernstein(7)
_BERNSTEIN_6 = _bernstein(6)


def _gap_coefficients(traj: Trajectory, j: int, rows: np.ndarray | None = None) -> np.ndarray:
    """Return the gap to stop j on each step as ascending power coefficients in theta, (N, 8).

    Only the steps ``rows`` when given.
    """
    st = traj.stops[j]
    d = st.dof
    y0 = traj.y0[:, d] if rows is None else traj.y0[rows, d]
    F = traj.F[:, :, d] if rows is None else traj.F[rows, :, d]
    stacked = np.concatenate([y0[:, None], F], axis=1)  # (N, 8)
    coef = stacked @ POWER_MATRIX.T
    g = -st.side * coef
    g[:, 0] = st.side * (st.position - y0)
    return g


def _step_minima(traj: Trajectory, c: np.ndarray, i: int, released: set[float]):
    """The interior local minima ``(t, gap)``, gap >= 0, of the gap polynomial ``c`` of step i."""
    dc = np.polynomial.polynomial.polyder(c)
    nz = np.nonzero(dc)[0]
    if nz.size == 0:
        return []
    ddc = np.polynomial.polynomial.polyder(dc)
    crit = np.roots(dc[: nz[-1] + 1][::-1])
    real = (np.abs(crit.imag) < 1e-10) & (crit.real >= -1e-12) & (crit.real < 1.0)
    t0, h = float(traj.t0[i]), float(traj.h[i])
    # a mass released from the stop leaves it with zero velocity: a minimum at the
    # release itself is the end of a contact, not a near graze
    after_release = t0 in released
    out = []
    for th in np.sort(np.clip(crit.real[real], 0.0, 1.0)):
        if after_release and th < 1e-3:
            continue
        gm = float(np.polynomial.polynomial.polyval(th, c))
        if gm < 0.0:
            continue
        if float(np.polynomial.polynomial.polyval(th, ddc)) <= 0.0:
            continue  # a maximum of the gap or an inflexion
        out.append((float(t0 + th * h), gm))
    return out


def _candidate_steps(traj: Trajectory, j: int, t_from: float, t_to: float):
    """Return the steps in ``[t_from, t_to]`` that may hold a local minimum of the gap to stop j.

    Returned: their indices, their gap coefficients, a lower bound of the gap on each, and the
    release times from stop j.

    A step is left out when the gap is constant on it (a mass resting on the stop) or provably
    monotone: the Bernstein coefficients of its derivative all have one sign with a margin of
    1e-9 of their largest size, so the derivative has no root on [0, 1], nor within 1e-12 of it
    (the root search's reach). The lower bound is the larger of g0 - sum |g_k| and the smallest
    Bernstein coefficient of the gap (less a rounding margin).
    """
    rows = np.nonzero((traj.t0 + traj.h >= t_from) & (traj.t0 <= t_to))[0]
    g = _gap_coefficients(traj, j, rows)
    bern = g @ _BERNSTEIN_7.T
    size = np.max(np.abs(bern), axis=1)
    lower = np.maximum(
        g[:, 0] - np.sum(np.abs(g[:, 1:]), axis=1), np.min(bern, axis=1) - 1e-14 * size
    )
    dg = g[:, 1:] * np.arange(1, g.shape[1])
    dbern = dg @ _BERNSTEIN_6.T
    margin = 1e-9 * np.max(np.abs(dbern), axis=1, keepdims=True)
    monotone = np.all(dbern > margin, axis=1) | np.all(dbern < -margin, axis=1)
    moving = np.any(g[:, 1:] != 0.0, axis=1)  # a mass resting on the stop has a constant gap
    keep = moving & ~monotone
    released = {float(e.t) for e in traj.events if e.kind == "release" and e.detail == f"stop {j}"}
    return rows[keep], g[keep], lower[keep], released


def _near_grazing_times(
    traj: Trajectory, j: int, tol: float, t_from: float = -np.inf, t_to: float = np.inf
) -> list[float]:
    if traj.n_steps == 0:
        return []
    steps, g, lower, released = _candidate_steps(traj, j, t_from, t_to)
    times: list[float] = []
    for k in np.nonzero(lower <= tol)[0]:
        for t, gm in _step_minima(traj, g[k], int(steps[k]), released):
            if gm > tol or not t_from <= t <= t_to:
                continue
            if times and abs(t - times[-1]) <= 1e-9 * max(1.0, abs(t)):
                continue  # the same minimum seen from both sides of a step boundary
            times.append(t)
    return times


@dataclass(frozen=True)
class Approach:
    """The closest approach of a flight to a stop: an interior local minimum of the gap.

    Attributes
    ----------
    gap : float
        The gap [m] at the minimum, >= 0.
    t : float
        Its time [s].
    stop : int
        The stop's index in ``trajectory.stops``.
    """

    gap: float
    t: float
    stop: int


def closest_approach(
    trajectory: Trajectory, t_from: float | None = None, t_to: float | None = None
) -> Approach | None:
    """The smallest interior minimum of the gap to any stop in ``[t_from, t_to]``, or None.

    The same minima as the near-grazing flights of :func:`find_grazing`, without the ``tol``
    cut: local minima of the gap strictly inside a flight (zero derivative, positive
    curvature, gap >= 0), found as the roots of the derivative of each step's displacement
    polynomial; steps whose lower bound on the gap exceeds the best minimum found so far are
    skipped. A flight's ends at impacts are not minima (the gap falls to zero with velocity
    v_minus there), nor is a release from a contact, nor a mass resting on a stop (a constant
    gap). None when the window holds no such minimum (e.g. each flight rises from the stop and
    falls back into it without turning towards it in between).

    Parameters
    ----------
    trajectory : Trajectory
    t_from, t_to : float, optional
        The time window (default: the whole run); minima at times outside it are ignored.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> sysm = vi.LinearSystem(M=[[1.0]], C=[[0.0]], K=[[0.0]], f_cos=[-1.0], f_sin=[0.0],
    ...                        omega=1e-12, stops=(vi.Stop(0, 0.5, 1, 0.8),))
    >>> tr = vi.simulate(sysm, 1.5, v0=[1.0 - 1e-6])  # apex (1 - 1e-6)^2 / 2 at t = 1 - 1e-6
    >>> a = closest_approach(tr)
    >>> round(a.gap, 9), round(a.t, 6), a.stop
    (1e-06, 0.999999, 0)
    >>> closest_approach(tr, t_to=0.9) is None
    True
    """
    t_lo = -np.inf if t_from is None else check_real("t_from", t_from)
    t_hi = np.inf if t_to is None else check_real("t_to", t_to)
    if trajectory.n_steps == 0:
        return None
    best: Approach | None = None
    for j in range(len(trajectory.stops)):
        steps, g, lower, released = _candidate_steps(trajectory, j, t_lo, t_hi)
        for k in np.argsort(lower, kind="stable"):
            if best is not None and lower[k] > best.gap:
                break  # sorted by the lower bound: no later step can do better
            for t, gm in _step_minima(trajectory, g[k], int(steps[k]), released):
                if t_lo <= t <= t_hi and (best is None or gm < best.gap):
                    best = Approach(gap=gm, t=t, stop=j)
    return best


def find_grazing(
    trajectory: Trajectory,
    tol: float | None = None,
    velocity: float | None = None,
    *,
    t_from: float | None = None,
    t_to: float | None = None,
) -> tuple[Event, ...]:
    """Grazing impacts and near-grazing flights of a run, as events in time order.

    Parameters
    ----------
    trajectory : Trajectory
        A finished run (either engine).
    tol : float, optional
        Largest gap [m] of a near-grazing flight, >= 0. Default: the run's error tolerance at
        the stop, ``atol + rtol |s|`` (a closer approach cannot be told from a grazing impact).
    velocity : float, optional
        Impacts with 0 < v_minus < ``velocity`` [m/s] are grazing, >= 0. Default: the run's
        ``options.grazing_velocity`` (1e-6).
    t_from, t_to : float, optional
        Only events at times in ``[t_from, t_to]`` (default: the whole run).

    Returns
    -------
    tuple of Event
        Kind 'grazing' (at the impact time) or 'near-grazing' (at the closest approach),
        detail ``'stop j'``.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> sysm = vi.LinearSystem(M=[[1.0]], C=[[0.0]], K=[[0.0]], f_cos=[-1.0], f_sin=[0.0],
    ...                        omega=1e-12, stops=(vi.Stop(0, 0.5, 1, 0.8),))
    >>> tr = vi.simulate(sysm, 1.5, v0=[1.0 + 1e-9])  # apex 1e-9 beyond the stop: v- = 4.5e-5
    >>> [(str(e.kind), e.detail, round(e.t, 4)) for e in find_grazing(tr, velocity=1e-4)]
    [('grazing', 'stop 0', 1.0)]
    >>> tr = vi.simulate(sysm, 1.5, v0=[1.0 - 1e-9])  # apex 1e-9 short of the stop, at t = 1
    >>> [(str(e.kind), round(e.t, 6)) for e in find_grazing(tr, tol=1e-8)]
    [('near-grazing', 1.0)]
    """
    opts = trajectory.options
    if velocity is None:
        velocity = float(getattr(opts, "grazing_velocity", _DEFAULT_GRAZING_VELOCITY))
    velocity = check_real("velocity", velocity, ge=0.0)
    if tol is not None:
        tol = check_real("tol", tol, ge=0.0)
    t_lo = -np.inf if t_from is None else check_real("t_from", t_from)
    t_hi = np.inf if t_to is None else check_real("t_to", t_to)
    atol = float(getattr(opts, "atol", 1e-12))
    rtol = float(getattr(opts, "rtol", 1e-10))
    events: list[Event] = []
    imp = trajectory.impacts
    slow = (imp.v_minus > 0.0) & (imp.v_minus < velocity) & (imp.t >= t_lo) & (imp.t <= t_hi)
    # Event converts a str kind to its EventKind
    for i in np.nonzero(slow)[0]:
        events.append(Event(float(imp.t[i]), "grazing", f"stop {int(imp.stop[i])}"))  # type: ignore[arg-type]
    for j, st in enumerate(trajectory.stops):
        tol_j = atol + rtol * abs(st.position) if tol is None else tol
        for t in _near_grazing_times(trajectory, j, tol_j, t_lo, t_hi):
            events.append(Event(t, "near-grazing", f"stop {j}"))  # type: ignore[arg-type]
    events.sort(key=lambda e: e.t)
    return tuple(events)
