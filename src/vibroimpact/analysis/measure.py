"""Multipliers measured from a simulation: the contraction a run actually shows.

Near a stable periodic orbit the deviations d_k of successive impacts from the orbit obey, to
first order, a linear recurrence whose characteristic roots are the dominant multipliers. We fit
d_{k+r} = a_1 d_{k+r-1} + ... + a_r d_k by least squares (Prony's method) over the impacts
whose deviation lies between ``lo`` and ``hi`` (above rounding, below nonlinearity).
"""

from __future__ import annotations

import numpy as np

from ..errors import NoOrbitError, check_int

__all__ = ["measured_multipliers"]


def measured_multipliers(
    trajectory, orbit, *, order: int = 2, lo: float = 1e-11, hi: float = 1e-5
) -> np.ndarray:
    """Dominant multipliers per orbit period estimated from a run's impacts (Prony fit).

    Parameters
    ----------
    trajectory : Trajectory
        A run that converges to ``orbit`` (one impact per period at its first stop).
    orbit : PeriodicOrbit
    order : int
        How many multipliers to fit (2 for a complex pair).
    lo, hi : float
        Range of |v_minus - v_minus*| used: above the run's error, inside the linear regime.

    Returns
    -------
    ndarray of complex, sorted by decreasing modulus.
    """
    order = check_int("order", order, ge=1)
    if orbit.n_impacts != 1:
        raise NotImplementedError("measured_multipliers handles orbits with one impact per period")
    imp = trajectory.impacts
    sel_stop = imp.stop == orbit.stops[0]
    d = imp.v_minus[sel_stop] - orbit.v_minus[0]
    idx = np.nonzero((np.abs(d) < hi) & (np.abs(d) > lo))[0]
    if idx.size < 3 * order + 2:
        raise NoOrbitError(
            f"only {idx.size} impacts deviate from the orbit by {lo:g}..{hi:g}; run longer"
        )
    dd = d[idx[0] : idx[-1] + 1]
    A = np.column_stack([dd[order - 1 - i : dd.size - 1 - i] for i in range(order)])
    b = dd[order:]
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    roots = np.roots(np.concatenate([[1.0], -coef]))
    return roots[np.argsort(-np.abs(roots))]
