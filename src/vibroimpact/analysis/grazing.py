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

The engine finds every crossing of the interpolant into a stop, however shallow (see
:meth:`~vibroimpact.engine.integrator._Integrator.first_impact`); grazing impacts are therefore
in the impact table, and this module only labels them.
"""

from __future__ import annotations

import numpy as np

from ..engine.history import POWER_MATRIX
from ..errors import check_real
from ..trajectory import Event, Trajectory

__all__ = ["find_grazing"]

_DEFAULT_GRAZING_VELOCITY = 1e-6


def _gap_coefficients(traj: Trajectory, j: int) -> np.ndarray:
    """Ascending power coefficients in theta of the gap to stop j on each step, (N, 8)."""
    st = traj.system.stops[j]
    d = st.dof
    stacked = np.concatenate([traj.y0[:, None, d], traj.F[:, :, d]], axis=1)  # (N, 8)
    coef = stacked @ POWER_MATRIX.T
    g = -st.side * coef
    g[:, 0] = st.side * (st.position - traj.y0[:, d])
    return g


def _near_grazing_times(traj: Trajectory, j: int, tol: float) -> list[float]:
    if traj.n_steps == 0:
        return []
    g = _gap_coefficients(traj, j)
    lower = g[:, 0] - np.sum(np.abs(g[:, 1:]), axis=1)
    moving = np.any(g[:, 1:] != 0.0, axis=1)  # a mass resting on the stop has a constant gap
    released = {float(e.t) for e in traj.events if e.kind == "release" and e.detail == f"stop {j}"}
    times: list[float] = []
    for i in np.nonzero((lower <= tol) & moving)[0]:
        c = g[i]
        dc = np.polynomial.polynomial.polyder(c)
        ddc = np.polynomial.polynomial.polyder(dc)
        nz = np.nonzero(dc)[0]
        if nz.size == 0:
            continue
        crit = np.roots(dc[: nz[-1] + 1][::-1])
        real = (np.abs(crit.imag) < 1e-10) & (crit.real >= -1e-12) & (crit.real < 1.0)
        t0, h = float(traj.t0[i]), float(traj.h[i])
        # a mass released from the stop leaves it with zero velocity: a minimum at the
        # release itself is the end of a contact, not a near graze
        after_release = t0 in released
        for th in np.sort(np.clip(crit.real[real], 0.0, 1.0)):
            if after_release and th < 1e-3:
                continue
            gm = float(np.polynomial.polynomial.polyval(th, c))
            if not 0.0 <= gm <= tol:
                continue
            if float(np.polynomial.polynomial.polyval(th, ddc)) <= 0.0:
                continue  # a maximum of the gap or an inflexion
            t = float(t0 + th * h)
            if times and abs(t - times[-1]) <= 1e-9 * max(1.0, abs(t)):
                continue  # the same minimum seen from both sides of a step boundary
            times.append(t)
    return times


def find_grazing(
    trajectory: Trajectory, tol: float | None = None, velocity: float | None = None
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
    >>> [(e.kind, e.detail, round(e.t, 4)) for e in find_grazing(tr, velocity=1e-4)]
    [('grazing', 'stop 0', 1.0)]
    >>> tr = vi.simulate(sysm, 1.5, v0=[1.0 - 1e-9])  # apex 1e-9 short of the stop, at t = 1
    >>> [(e.kind, round(e.t, 6)) for e in find_grazing(tr, tol=1e-8)]
    [('near-grazing', 1.0)]
    """
    opts = trajectory.options
    if velocity is None:
        velocity = float(getattr(opts, "grazing_velocity", _DEFAULT_GRAZING_VELOCITY))
    velocity = check_real("velocity", velocity, ge=0.0)
    if tol is not None:
        tol = check_real("tol", tol, ge=0.0)
    atol = float(getattr(opts, "atol", 1e-12))
    rtol = float(getattr(opts, "rtol", 1e-10))
    events: list[Event] = []
    imp = trajectory.impacts
    for i in np.nonzero((imp.v_minus > 0.0) & (imp.v_minus < velocity))[0]:
        events.append(Event(float(imp.t[i]), "grazing", f"stop {int(imp.stop[i])}"))
    for j, st in enumerate(trajectory.system.stops):
        tol_j = atol + rtol * abs(st.position) if tol is None else tol
        for t in _near_grazing_times(trajectory, j, tol_j):
            events.append(Event(t, "near-grazing", f"stop {j}"))
    events.sort(key=lambda e: e.t)
    return tuple(events)
