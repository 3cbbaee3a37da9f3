"""Multipliers measured from a simulation: the contraction a run actually shows.

Near a stable periodic orbit the deviations d_k of successive impacts from the orbit obey, to
first order, a linear recurrence whose characteristic roots are the dominant multipliers. We fit
d_{k+r} = a_1 d_{k+r-1} + ... + a_r d_k by least squares (Prony's method) over the impacts
whose deviation lies between ``lo`` and ``hi`` (above rounding, below nonlinearity).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import NoOrbitError, check_int

if TYPE_CHECKING:
    from ..trajectory import Trajectory
    from .orbits import PeriodicOrbit

__all__ = ["measured_multipliers", "measured_contraction", "measured_rate"]


def _deviations(trajectory, orbit, lo, hi):
    if orbit.n_impacts != 1:
        raise NotImplementedError("measured rates handle orbits with one impact per period")
    imp = trajectory.impacts
    d = imp.v_minus[imp.stop == orbit.stops[0]] - orbit.v_minus[0]
    idx = np.nonzero((np.abs(d) < hi) & (np.abs(d) > lo))[0]
    return d[idx[0] : idx[-1] + 1] if idx.size else d[:0]


def _prony(d: np.ndarray, order: int) -> np.ndarray:
    A = np.column_stack([d[order - 1 - i : d.size - 1 - i] for i in range(order)])
    coef, *_ = np.linalg.lstsq(A, d[order:], rcond=None)
    roots = np.roots(np.concatenate([[1.0], -coef]))
    return roots[np.argsort(-np.abs(roots))]


def measured_contraction(
    trajectory: Trajectory,
    orbit: PeriodicOrbit,
    *,
    stride: int = 2,
    lo: float = 1e-12,
    hi: float = 1e-5,
) -> float:
    """Asymptotic contraction per period shown by a run converging to ``orbit``.

    With the delay loop the linearised map is piecewise linear (two pieces, chosen at each
    impact by which comes first: the impact or the delayed velocity jump; see
    :mod:`~vibroimpact.analysis.delayed`). The pieces alternate with a complex dominant pair,
    so the impacts taken every ``stride`` periods follow one linear map: a second-order Prony
    fit on each of the ``stride`` interleaved subsequences gives its dominant root lambda, and
    the rate is |lambda|^(1/stride), averaged over the subsequences.
    """
    return measured_rate(trajectory, orbit, stride=stride, lo=lo, hi=hi)[0]


def _sub_rates(d: np.ndarray, stride: int) -> list[float]:
    return [float(np.abs(_prony(d[k::stride], 2)[0]) ** (1.0 / stride)) for k in range(stride)]


def measured_rate(
    trajectory: Trajectory,
    orbit: PeriodicOrbit,
    *,
    stride: int = 2,
    lo: float = 1e-12,
    hi: float = 1e-5,
) -> tuple[float, float]:
    """:func:`measured_contraction` and its estimated error.

    The error is the spread (max - min) of the ``stride`` interleaved subsequences' rates:
    each sees the same linear map, so they differ by the fit's error (truncation of the
    linear regime, the run's own error). On the paper's 1-DOF case it bounds the distance to
    the exact rate (:func:`~vibroimpact.analysis.delayed_spectrum`) at four gain sets, by a
    factor ~2 (``tests/analytic/test_rate_accuracy.py``). With ``stride`` = 1 there is one
    subsequence and the error is NaN (unknown).

    Returns
    -------
    rate, error : float
    """
    stride = check_int("stride", stride, ge=1)
    d = _deviations(trajectory, orbit, lo, hi)
    if d.size < stride * 8:
        raise NoOrbitError(
            f"only {d.size} impacts deviate from the orbit by {lo:g}..{hi:g}; run longer"
        )
    rates = _sub_rates(d, stride)
    err = float(np.ptp(rates)) if stride > 1 else float("nan")
    return float(np.mean(rates)), err


def measured_multipliers(
    trajectory: Trajectory,
    orbit: PeriodicOrbit,
    *,
    order: int = 2,
    lo: float = 1e-11,
    hi: float = 1e-5,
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
    d = _deviations(trajectory, orbit, lo, hi)
    if d.size < 3 * order + 2:
        raise NoOrbitError(
            f"only {d.size} impacts deviate from the orbit by {lo:g}..{hi:g}; run longer"
        )
    return _prony(d, order)
