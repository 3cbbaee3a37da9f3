"""The measures of a sweep point's summary, fast and equal to the analysis functions' to the bit.

A sweep point's summary (settling time, closest approach, grazing, amplitude and peak speed)
costs more than its simulation when it goes through the general analysis functions: they
evaluate the dense output through :meth:`Trajectory.state <vibroimpact.Trajectory.state>`
(~0.5 us a sample for ~40,000 samples a point) and find the gap's minima one step at a time.
This module gives the same numbers, computed the same way, at a fraction of the cost:

* :func:`settling_time` is :func:`vibroimpact.settling_time`: the same samples, evaluated by the
  numba kernels of :mod:`vibroimpact.sweep._kernels` (the same operations in the same order),
  the same last crossing of mu and the same root search on the same interpolant (scipy's
  ``brentq`` iteration, operation for operation, in numba: :func:`._kernels.settling_root`);
* :func:`states` is ``Trajectory.state(t)[:, cols]``, by the same kernels;
* :func:`closeness` is ``closest_approach(traj, t_from=t).gap`` and ``bool(find_grazing(traj,
  t_from=t))`` (:mod:`vibroimpact.analysis.grazing`) at once: the same candidate steps, whose
  critical points are the roots of the gap's derivative from one stacked eigenvalue call (the
  companion matrices ``numpy.roots`` builds, so the same LAPACK routine on the same input), the
  same tests of each, and the same pruned search for the smallest.

Without numba, :func:`settling_time` and :func:`states` call the analysis functions themselves.
``tests/unit/test_sweep_summary.py`` checks the equality on runs of every kind (built-in 1-DOF
and 2-DOF, chatter, contact, general models with and without declared stops).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

try:  # the routine behind numpy.linalg.eigvals, without its checks (see _eigvals)
    from numpy.linalg import _umath_linalg
except ImportError:  # pragma: no cover - a numpy that moved it: numpy.linalg.eigvals instead
    _umath_linalg = None

from ..analysis.settling import SettlingTime
from ..engine.history import POWER_MATRIX
from ..errors import check_real

__all__ = [
    "settling_time",
    "states",
    "amplitude_and_speed",
    "window_extremes",
    "period_n",
    "closeness",
]

_DEFAULT_GRAZING_VELOCITY = 1e-6
#: scipy.optimize.brentq's default rtol (4 machine epsilons).
_BRENTQ_RTOL = 4 * float(np.finfo(float).eps)
#: settling_time's 8 samples per step, at these fractions of the step (not to be written to).
_THETA = np.linspace(0.0, 1.0, 9)[:-1]


_LOADED: list[Any] = []  # the kernels module (or None), once imported


def _kernels() -> Any:
    """The numba kernels, or None where numba is not available."""
    if not _LOADED:
        try:
            from . import _kernels as k
        except ImportError:  # numba missing or broken: the analysis functions instead
            k = None
        _LOADED.append(k)
    return _LOADED[0]


def _columns(traj: Any) -> tuple[list[int], tuple[str, ...]]:
    """The state columns :func:`vibroimpact.settling_time` measures, and their names."""
    if traj.system is not None:
        return list(range(traj.n_dof)), tuple(traj.system.names)
    cols = sorted({int(st.dof) for st in traj.stops}) or list(range(len(traj.states)))
    return cols, tuple(traj.states[i] for i in cols)


def settling_time(traj: Any, mu: float, period: float | None = None) -> Any:
    """:func:`vibroimpact.settling_time` ``(traj, mu, period=period)``, the same numbers faster.

    Parameters
    ----------
    traj : Trajectory
        A finished run.
    mu : float
        The threshold, > 0.
    period : float, optional
        The T of ``x(t) - x(t - T)`` (default: the trajectory's ``T``).

    Returns
    -------
    SettlingTime
    """
    k = _kernels()
    if k is None or traj.n_steps == 0 or traj.F.shape[1] != 7 or not traj.t0[0] >= traj.t_start:
        from ..analysis.settling import settling_time as reference

        return reference(traj, mu, period=period)
    mu = check_real("mu", mu, gt=0.0)
    T = traj.T if period is None else check_real("period", period, gt=0.0)
    cols, names = _columns(traj)
    return SettlingTime(mu=mu, per_dof=tuple(_settling_values(traj, k, mu, T, cols)), names=names)


def settling_values(traj: Any, mu: float) -> list[float | None]:
    """``settling_time(traj, mu).per_dof`` as a list, without the result's names.

    The sweep's per-point path: the same checks and the same numbers as :func:`settling_time`.
    """
    k = _kernels()
    if k is None or traj.n_steps == 0 or traj.F.shape[1] != 7 or not traj.t0[0] >= traj.t_start:
        return list(settling_time(traj, mu).per_dof)
    mu = check_real("mu", mu, gt=0.0)
    cols = list(range(traj.n_dof)) if traj.system is not None else _columns(traj)[0]
    return _settling_values(traj, k, mu, traj.T, cols)


def _settling_values(traj: Any, k: Any, mu: float, T: float, cols: list[int]) -> list[float | None]:
    """The settling time of each state ``cols`` (None: not settled), mu and T checked."""
    t_end = float(traj.t_end)
    constant = traj.history is None  # then Trajectory.state gives y_hist before the steps
    hist = np.asarray(traj.y_hist, dtype=float)
    # every column's scan and root in one call; the columns it leaves (code 3) as below
    codes, values = k.settling_columns(
        traj.t0, traj.h, traj.y0, traj.F, np.asarray(cols, dtype=np.int64), _THETA, float(T),
        mu, t_end, hist, constant, 1e-12, _BRENTQ_RTOL, 100,
    )  # fmt: skip
    out: list[float | None] = []
    for code, value, col in zip(codes.tolist(), values.tolist(), cols, strict=True):
        if code == 0:
            out.append(value)
        elif code == 1:
            out.append(None)
        elif code == 2:
            out.append(float(traj.t_start))
        else:
            out.append(_settling_column(traj, k, col, float(T), mu, t_end, hist, constant))
    return out


def _settling_column(
    traj: Any, k: Any, col: int, T: float, mu: float, t_end: float, hist: Any, constant: bool
) -> float | None:
    """settling_time of the state ``col``, step by step (what settling_columns leaves)."""
    theta = _THETA
    ok, end = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, col, t_end)  # states'
    if not ok:
        end = states(traj, np.array([t_end]), [col])[0, 0]
    last, left = k.settling_scan(
        traj.t0, traj.h, traj.y0, traj.F, col, theta, T, mu, end, t_end, hist[col], constant
    )
    if left.size:  # t - T in a history that is not constant: Trajectory.state knows it
        t = _sample_times(traj, theta, left)
        x = _step_samples(traj, theta, left, col)
        e = np.abs(x - traj.state(t - T)[:, col])
        if np.any(e >= mu):
            last = max(last, int(left[np.nonzero(e >= mu)[0][-1]]))
    return _last_crossing(traj, k, col, theta, last, mu, T)


def _sample_times(traj: Any, theta: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Times of settling_time's samples ``m``: ``t0_k + h_k theta_j``, the last ``t_end``."""
    k, j = np.divmod(m, theta.size)
    inside = k < traj.n_steps
    kk = np.minimum(k, traj.n_steps - 1)
    return np.where(inside, traj.t0[kk] + traj.h[kk] * theta[j], traj.t_end)


def _sample_time(traj: Any, theta: np.ndarray, m: int) -> Any:
    """:func:`_sample_times` of one sample, in scalars (the same float64 operations)."""
    k, j = divmod(m, theta.size)
    if k < traj.n_steps:
        return traj.t0[k] + traj.h[k] * theta[j]
    return np.float64(traj.t_end)


def _step_samples(traj: Any, theta: np.ndarray, m: np.ndarray, col: int) -> np.ndarray:
    """``x(t)`` at settling_time's samples ``m`` (the nested form at the fixed theta)."""
    k, j = np.divmod(m, theta.size)
    inside = k < traj.n_steps
    kk = np.minimum(k, traj.n_steps - 1)
    th = theta[j][:, None]
    y = np.zeros((m.size, 1))
    F = traj.F[kk][:, :, [col]]
    for i in range(F.shape[1] - 1, -1, -1):
        y = y + F[:, i]
        y = y * th if (F.shape[1] - 1 - i) % 2 == 0 else y * (1.0 - th)
    x = (y + traj.y0[kk][:, [col]])[:, 0]
    end = traj.state(np.array([traj.t_end]))[0, col]
    return np.where(inside, x, end)


def _last_crossing(
    traj: Any, k: Any, col: int, theta: np.ndarray, last: int, mu: float, T: float
) -> float | None:
    """settling_time's time from the last sample ``last`` at or above mu (-1: none)."""
    if last < 0:
        return float(traj.t_start)
    n_samples = traj.n_steps * theta.size + 1
    t = [_sample_time(traj, theta, m) for m in (last, min(last + 1, n_samples - 1))]
    if last == n_samples - 1 or t[0] > traj.t_end - T:
        return None

    status, root = k.settling_root(
        traj.t0, traj.h, traj.y0, traj.F, col, T, mu, t[0], t[1], 1e-12, _BRENTQ_RTOL, 100
    )
    if status == 0:
        return float(root)
    if status in (1, 2):  # brentq's ValueError: the sign change is a jump
        return float(t[1])
    # not converged (brentq raises) or a time before the steps: brentq itself

    def value(tt: float) -> float:
        ok, v = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, col, tt)
        return v if ok else float(traj.state(np.array([tt]))[0, col])

    def g(tt: float) -> float:
        return float(abs(value(tt) - value(tt - T)) - mu)

    try:
        return float(brentq(g, t[0], t[1], xtol=1e-12))
    except ValueError:  # the sign change is a jump (e.g. at an impact): take the sample time
        return float(t[1])


def states(traj: Any, t: np.ndarray, cols: list[int]) -> np.ndarray:
    """``traj.state(t)[:, cols]`` (side 'right'), the same numbers faster.

    Parameters
    ----------
    traj : Trajectory
        A finished run.
    t : ndarray, shape (m,)
        Times up to the end of the run.
    cols : list of int
        State columns.

    Returns
    -------
    ndarray, shape (m, len(cols))
    """
    t = np.asarray(t, dtype=float)
    k = _kernels()
    if k is None or traj.n_steps == 0 or t.size == 0:
        return traj.state(t).reshape(t.size, -1)[:, cols]
    if np.any(t > traj.t_end + 1e-12 * max(1.0, abs(traj.t_end))):
        raise ValueError(f"t = {t.max()!r} is after the end of the run ({traj.t_end!r})")
    out, before = k.dense_values(
        traj.t0, traj.h, traj.y0, traj.F, np.asarray(cols, dtype=np.int64), t
    )
    if before.any():
        out[before] = traj.state(t[before]).reshape(-1, traj.y0.shape[1])[:, cols]
    return out


def amplitude_and_speed(
    traj: Any, t: np.ndarray, xcols: list[int], vcols: list[int], t_from: float, v_minus: Any
) -> tuple[float, float]:
    """The sweep's ``amplitude`` and ``peak_speed`` from the states at ``t`` and the steps' starts.

    With ``y = np.vstack([traj.state(t), traj.y0[traj.t0 >= t_from]])``: the largest
    peak-to-peak ``y[:, xcols]`` (``max(max - min)`` over the columns) and the largest of
    ``|y[:, vcols]|`` and ``v_minus`` (0 for none), the same numbers faster.

    Parameters
    ----------
    traj : Trajectory
        A finished run.
    t : ndarray
        Sample times up to the end of the run.
    xcols, vcols : list of int
        Position and velocity columns.
    t_from : float
        The steps starting at or after it count too.
    v_minus : ndarray
        The incoming velocities of the window's impacts.

    Returns
    -------
    (float, float)
    """
    t = np.asarray(t, dtype=float)
    vm_max = float(np.max(v_minus, initial=0.0))
    k = _kernels()
    if k is not None and traj.n_steps and not np.any(t > traj.t_end):
        xmax, xmin, vmax, ok = k.extremes(
            traj.t0, traj.h, traj.y0, traj.F, np.asarray(xcols, dtype=np.int64),
            np.asarray(vcols, dtype=np.int64), t, float(t_from),
        )  # fmt: skip
        if ok:
            return float(np.max(xmax - xmin)), float(max(vmax, vm_max))
    cols = [*xcols, *vcols]
    y = np.vstack([states(traj, t, cols), traj.y0[traj.t0 >= t_from][:, cols]])
    x = y[:, : len(xcols)]
    amplitude = float(np.max(np.max(x, axis=0) - np.min(x, axis=0)))
    return amplitude, float(max(np.max(np.abs(y[:, len(xcols) :])), vm_max))


def window_extremes(
    traj: Any, n_per_period: int, xcols: list[int], vcols: list[int], t_from: float
) -> tuple[float, float] | None:
    """:func:`amplitude_and_speed` on ``traj.sample(n_per_period, t_from)`` up to the run's end.

    The grid made in the kernel (:func:`._kernels.extremes_grid`, with ``Trajectory.sample``'s
    operations and period), without the impacts' v_minus: returns (amplitude, the largest |v|
    of the samples and steps), or None where the kernels cannot decide (no numba, a sample
    before the steps, a NaN): then the caller samples the run.
    """
    k = _kernels()
    if k is None or not traj.n_steps:
        return None
    period = traj.T if traj.system is None else traj.system.period  # Trajectory.sample's
    xmax, xmin, vmax, ok = k.extremes_grid(
        traj.t0, traj.h, traj.y0, traj.F, np.asarray(xcols, dtype=np.int64),
        np.asarray(vcols, dtype=np.int64), float(t_from), float(period / n_per_period),
        float(traj.t_end),
    )  # fmt: skip
    if not ok:
        return None
    return float(np.max(xmax - xmin)), float(vmax)


def period_n(
    t: np.ndarray, v_minus: np.ndarray, stop: np.ndarray, period: float, n_max: int, tol: float
) -> int:
    """:func:`vibroimpact.sweep.classify_impacts` ``(t, v_minus, stop, period, n_max, tol)``.

    By its numba twin :func:`._kernels.period_of` (the same comparisons of the same float64
    values) where numba is available.

    Parameters
    ----------
    t, v_minus, stop : ndarray
        The impacts' times (ascending), incoming velocities and stops.
    period : float
        The excitation period.
    n_max : int
        The largest period (in excitation periods) looked for.
    tol : float
        The phase tolerance [rad] and v_minus tolerance (relative to the largest |v_minus|).

    Returns
    -------
    int
        The smallest n <= n_max after which the sequence repeats, or -1.
    """
    k = _kernels()
    if k is None:  # numba missing or broken
        from .point import classify_impacts

        return classify_impacts(t, v_minus, stop, period, n_max, tol)
    return int(
        k.period_of(
            np.asarray(t, dtype=float), np.asarray(v_minus, dtype=float),
            np.asarray(stop, dtype=np.int64), float(period), int(n_max), float(tol),
        )
    )  # fmt: skip


# --- the closest approach and grazing (analysis.grazing's search, its roots stacked) ----------
def _bernstein(n: int) -> np.ndarray:
    """B with ``b = B @ a``: the Bernstein coefficients on [0, 1] of ascending powers ``a``."""
    from math import comb

    B = np.zeros((n + 1, n + 1))
    for k in range(n + 1):
        for i in range(k + 1):
            B[k, i] = comb(k, i) / comb(n, i)
    return B


_BERNSTEIN_7 = _bernstein(7)
_BERNSTEIN_6 = _bernstein(6)
_BERNSTEIN_5 = _bernstein(5)


def _idle_matrices() -> tuple[np.ndarray, ...]:
    """:func:`._kernels.gap_idle`'s matrices: ``D``, ``dmax``, ``C``, ``cmax``, ``smax``.

    From numpy's float ``POWER_MATRIX`` ``P`` and Bernstein matrices, in exact rational
    arithmetic, each entry rounded once: ``D[k, i] = sum_m B6[k, m] (m + 1) P[m + 1, i]`` (the
    derivative's Bernstein coefficients from the stacked row), ``C[k, i] = sum_m B5[k, m]
    (m + 1) (m + 2) P[m + 2, i]`` (the second derivative's); the largest over i >= 1 of the
    same sums of absolute values per k, and of ``sum_m (m + 1) (m + 2) |P[m + 2, i]|``, rounded
    up. Their column 0 (the row's ``y0``) is zero.
    """
    from fractions import Fraction

    P = [[Fraction(float(x)) for x in row] for row in POWER_MATRIX]
    w = len(P)

    def build(B, order):
        rows, top = [], []
        for k in range(len(B)):
            exact, size = [], []
            for i in range(w):
                terms = [
                    Fraction(float(B[k][m]))
                    * math.prod(range(m + 1, m + 1 + order))
                    * P[m + order][i]
                    for m in range(len(B[k]))
                ]
                exact.append(sum(terms, Fraction(0)))
                size.append(sum((abs(t) for t in terms), Fraction(0)))
            rows.append([float(x) for x in exact])
            top.append(max(size[1:]))
            assert exact[0] == 0 and size[0] == 0
        return np.array(rows), np.array([math.nextafter(float(x), math.inf) for x in top])

    D, dmax = build(_BERNSTEIN_6, 1)
    C, cmax = build(_BERNSTEIN_5, 2)
    second = [sum((m + 1) * (m + 2) * abs(P[m + 2][i]) for m in range(w - 2)) for i in range(1, w)]
    smax = math.nextafter(float(max(second)), math.inf)
    return D, dmax, C, cmax, smax


_IDLE_D, _IDLE_DMAX, _IDLE_C, _IDLE_CMAX, _IDLE_SMAX = _idle_matrices()


def _candidates(traj: Any, st: Any, t_from: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The steps from ``t_from`` on that may hold a minimum of the gap to the stop ``st``.

    :func:`vibroimpact.analysis.grazing` leaves out the same steps (a constant gap, or a
    derivative whose Bernstein coefficients all have one sign): their indices, their gap's
    ascending power coefficients in theta and a lower bound of the gap on each.
    """
    d = st.dof
    k = _kernels()
    if k is not None:  # the same products (numpy's, on the same arrays), the rest in numba
        rows, stacked = k.gap_rows(traj.t0, traj.h, traj.y0, traj.F, d, float(t_from))
        g, dg = k.gap_from_power(
            stacked, stacked @ POWER_MATRIX.T, float(st.side), float(st.position)
        )
        keep, lower = k.gap_candidates(g, g @ _BERNSTEIN_7.T, dg @ _BERNSTEIN_6.T)
        return rows[keep], g[keep], lower
    rows = np.nonzero((traj.t0 + traj.h >= t_from) & (traj.t0 <= np.inf))[0]
    y0 = traj.y0[rows, d]
    stacked = np.concatenate([y0[:, None], traj.F[rows, :, d]], axis=1)
    g = -st.side * (stacked @ POWER_MATRIX.T)
    g[:, 0] = st.side * (st.position - y0)
    bern = g @ _BERNSTEIN_7.T
    dg = g[:, 1:] * np.arange(1, g.shape[1])
    dbern = dg @ _BERNSTEIN_6.T
    margin = 1e-9 * np.max(np.abs(dbern), axis=1, keepdims=True)
    monotone = np.all(dbern > margin, axis=1) | np.all(dbern < -margin, axis=1)
    keep = np.any(g[:, 1:] != 0.0, axis=1) & ~monotone
    # the lower bound of the kept steps only: row by row (a maximum, a minimum and a sum of
    # seven terms in one order), the same numbers as over all the steps
    g, bern = g[keep], bern[keep]
    size = np.max(np.abs(bern), axis=1)
    lower = np.maximum(
        g[:, 0] - np.sum(np.abs(g[:, 1:]), axis=1), np.min(bern, axis=1) - 1e-14 * size
    )
    return rows[keep], g, lower


def _roots(dc: np.ndarray) -> np.ndarray:
    """``numpy.roots`` of each row's polynomial (ascending coefficients), stacked by shape.

    As ``np.roots(dc[: nz[-1] + 1][::-1])`` for a row whose highest nonzero coefficient is
    ``nz[-1]``: the eigenvalues of the companion matrix of the coefficients between the highest
    and the lowest nonzero one, and a zero root per vanishing low coefficient. Row i of the
    result holds row i's roots, padded with NaN (a row of zeros has none).
    """
    n_rows, width = dc.shape
    out = np.full((n_rows, width - 1), np.nan, dtype=complex)
    k = _kernels()
    if k is not None:  # the same spans and matrices, without numpy's per-call overhead
        hi, lo = k.root_spans(dc)
    else:
        nonzero = dc != 0.0
        hi = np.where(nonzero.any(axis=1), width - 1 - np.argmax(nonzero[:, ::-1], axis=1), -1)
        lo = np.argmax(nonzero, axis=1)
    spans = {(a, b) for a, b in zip(hi.tolist(), lo.tolist(), strict=True) if a >= 0}
    for top, low in spans:
        if len(spans) == 1 and hi.min() >= 0:
            rows = np.arange(n_rows)
        else:
            rows = np.nonzero((hi == top) & (lo == low))[0]
        n = top - low + 1
        if n > 1:
            if k is not None:
                A = k.companions(dc, rows, low, top)
            else:
                p = dc[rows][:, low : top + 1][:, ::-1]  # descending, no leading/trailing zeros
                A = np.zeros((rows.size, n - 1, n - 1))
                A[:, np.arange(1, n - 1), np.arange(n - 2)] = 1.0
                A[:, 0, :] = -p[:, 1:] / p[:, :1]
            out[rows, : n - 1] = np.linalg.eigvals(A)
        out[rows, n - 1 : top] = 0.0
    return out


def _nonconvergence(err: Any, flag: Any) -> None:
    """numpy.linalg.eigvals' error handler: LAPACK's iteration did not converge."""
    raise np.linalg.LinAlgError("Eigenvalues did not converge")


@np.errstate(call=_nonconvergence, invalid="call", over="ignore", divide="ignore", under="ignore")
def _lapack_eigvals(A: np.ndarray) -> np.ndarray:
    """numpy.linalg.eigvals' LAPACK call, in its error state (the decorator sets it per call)."""
    return _umath_linalg.eigvals(A, signature="d->D")


def _eigvals(A: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvals(A)`` of a stack of finite real square matrices, as complex.

    The call numpy's function makes after its checks of the input (a finite float64 stack
    here: :func:`._kernels.companion_stack` checks it), in the same error state, without
    them; numpy would return the real parts where every imaginary part is zero (LAPACK's
    +0.0), which the complex roots' array holds the same.
    """
    if _umath_linalg is None:
        return np.asarray(np.linalg.eigvals(A), dtype=complex)
    return _lapack_eigvals(A)


def _fill_roots(k: Any, crit: np.ndarray, dc: np.ndarray, todo: np.ndarray) -> None:
    """``crit[todo] = _roots(dc[todo])``, the same numbers with less of numpy's machinery.

    Where the rows share one span of nonzero coefficients (:func:`._kernels.companion_stack`:
    nearly always), their companion matrices go to one :func:`_eigvals` call and
    :func:`._kernels.put_roots` writes the roots where ``_roots`` puts them (the rows of
    ``crit`` start as NaN); else ``_roots`` itself.
    """
    A, rows, low, top, code = k.companion_stack(dc, todo)
    if code == 1:
        k.put_roots(crit, _eigvals(A), rows, low, top)
    elif code == 2:
        crit[rows] = _roots(dc[rows])  # rows ascending: the rows the boolean mask selects


def _polyval(x: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``numpy.polynomial.polynomial.polyval(x[i], c[i])`` for every i (Horner, the same order)."""
    c0 = c[:, -1] + x * 0
    for i in range(2, c.shape[1] + 1):
        c0 = c[:, -i] + c0 * x
    return c0


def _minima(
    traj: Any, g: np.ndarray, steps: np.ndarray, released: set[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The interior local minima, gap >= 0, of the candidate steps' gaps: (row, t, gap).

    analysis.grazing's tests of each critical point (a real root of the derivative in [0, 1),
    not within 1e-3 of a release from the stop, a gap >= 0 and a positive curvature), on all
    of them at once.
    """
    # a step whose gap is concave on [0, 1] has no minimum: its second derivative's Bernstein
    # coefficients lie below -1e-12 of the sum of its |coefficients|, far beyond the rounding
    # of those coefficients and of Horner's value at any root in [0, 1] (< 1e-14 of that sum),
    # so the curvature test rejects every critical point there: no roots needed
    k = _kernels()
    if k is not None:
        dc, ddc, concave = k.gap_derivatives(g, _BERNSTEIN_5)
    else:
        dc = g[:, 1:] * np.arange(1, g.shape[1])  # numpy.polynomial's polyder, row by row
        ddc = dc[:, 1:] * np.arange(1, dc.shape[1])
        concave = np.max(ddc @ _BERNSTEIN_5.T, axis=1) < -1e-12 * np.sum(np.abs(ddc), axis=1)
    crit = np.full((g.shape[0], dc.shape[1] - 1), np.nan, dtype=complex)
    if not concave.all():
        crit[~concave] = _roots(dc[~concave])
    t0, h = traj.t0[steps], traj.h[steps]
    if k is not None:
        return k.gap_minima(crit, g, ddc, t0, h, np.array(sorted(released), dtype=float))
    real = (np.abs(crit.imag) < 1e-10) & (crit.real >= -1e-12) & (crit.real < 1.0)
    row, col = np.nonzero(real)
    th = np.clip(crit.real[row, col], 0.0, 1.0)
    t0, h = t0[row], h[row]
    if released:
        after = np.isin(t0, np.array(sorted(released)))
        keep = ~(after & (th < 1e-3))
        row, th, t0, h = row[keep], th[keep], t0[keep], h[keep]
    gm = _polyval(th, g[row])
    ok = ~(gm < 0.0) & ~(_polyval(th, ddc[row]) <= 0.0)
    return row[ok], (t0 + th * h)[ok], gm[ok]


def _closest_compiled(
    traj: Any, k: Any, st: Any, t_from: float, released: set[float], tol: float, best: float
) -> tuple[float, bool]:
    """The closest approach (with ``best``, the other stops') and the near-grazing verdict.

    :func:`_candidates`, :func:`_minima` and :func:`._kernels.closest_search` for the stop
    ``st``, the roots of few steps computed: the steps whose gap is not concave get a rigorous
    lower bound of every minimum analysis.grazing can compute on them
    (:func:`._kernels.gap_plan`); the roots (LAPACK, as :func:`_minima`) are computed first
    for the step with the smallest approximate minimum and for those within ``tol`` of the
    stop, then for every step whose bound is below the smallest minimum found
    (:func:`._kernels.gap_verdict`). The others cannot hold a smaller one, so the closest
    approach and the verdict are those of all the steps, unless the search by lower bounds
    would not find the smallest (``valid``): then every step's roots are computed.
    """
    t_from = float(t_from)
    if k.gap_idle(
        traj.t0, traj.h, traj.y0, traj.F, st.dof, t_from, float(st.side), _IDLE_D, _IDLE_DMAX,
        _IDLE_C, _IDLE_CMAX, _IDLE_SMAX,
    ):  # fmt: skip
        return best, False  # every step monotone or concave: gap_prepare would say idle
    rows, stacked = k.gap_rows(traj.t0, traj.h, traj.y0, traj.F, st.dof, t_from)
    g, dg = k.gap_from_power(stacked, stacked @ POWER_MATRIX.T, float(st.side), float(st.position))
    steps, g, lower, dc, ddc, t0, h, done, bound, crit, idle = k.gap_prepare(
        rows, g, g @ _BERNSTEIN_7.T, dg @ _BERNSTEIN_6.T, traj.t0, traj.h, t_from, tol,
        _BERNSTEIN_5, _BERNSTEIN_7, best,
    )  # fmt: skip
    if idle:
        # no candidate step, or none needs its roots and none can hold a minimum below best:
        # gap_verdict would find no minimum and ask for no more roots (the same (best, False))
        return best, False
    rel = np.array(sorted(released), dtype=float)
    todo = done
    while True:  # twice at most: the second round's rows are all those below the best
        _fill_roots(k, crit, dc, todo)
        b, near, more, valid = k.gap_verdict(
            crit, g, ddc, t0, h, rel, done, bound, lower, t_from, tol, best
        )
        if not more.any():
            break
        done = done | more
        todo = more
    if valid:
        return b, near
    row, t, gm = _minima(traj, g, steps, released)
    order = np.argsort(lower, kind="stable")
    return k.closest_search(order, lower, row, t, gm, t_from, tol, best)


def grazing_velocity(traj: Any) -> float:
    """The speed below which an impact grazes: the run's options' ``grazing_velocity``."""
    return float(getattr(traj.options, "grazing_velocity", _DEFAULT_GRAZING_VELOCITY))


def closeness(
    traj: Any, t_from: float, v_window: Any = None, slow: bool | None = None
) -> tuple[float, bool]:
    """The closest approach's gap and whether the window grazes, from ``t_from`` on.

    Parameters
    ----------
    traj : Trajectory
        A finished run.
    t_from : float
        Start of the window.
    v_window : ndarray, optional
        ``traj.impacts.v_minus[traj.impacts.t >= t_from]``, if the caller has it.
    slow : bool, optional
        Whether one of them grazes at low speed (``0 < v < grazing_velocity(traj)``), if the
        caller has it.

    Returns
    -------
    (float, bool)
        ``closest_approach(traj, t_from=t_from).gap`` (NaN for None) and
        ``bool(find_grazing(traj, t_from=t_from))``.
    """
    opts = traj.options
    atol = float(getattr(opts, "atol", 1e-12))
    rtol = float(getattr(opts, "rtol", 1e-10))
    if slow is None:
        if v_window is None:
            imp = traj.impacts
            v_window = imp.v_minus[imp.t >= t_from]
        # the impacts of the window (the same elements whichever way selected) grazing slowly
        slow = bool(np.any((v_window > 0.0) & (v_window < grazing_velocity(traj))))
    grazing = bool(slow)
    if traj.n_steps == 0:
        return math.nan, grazing
    best = math.inf
    releases = [(float(e.t), e.detail) for e in traj.events if e.kind == "release"]
    kern = _kernels()
    # a general run's stops are evaluated from its definition at every access: once here
    for j, st in enumerate(traj.stops):
        detail = f"stop {j}"
        released = {t for t, d in releases if d == detail}
        tol = atol + rtol * abs(st.position)
        if kern is not None:
            best, near = _closest_compiled(traj, kern, st, t_from, released, tol, best)
            grazing = grazing or near
            continue
        steps, g, lower = _candidates(traj, st, t_from)
        if steps.size == 0:
            continue
        row, t, gm = _minima(traj, g, steps, released)
        order = np.argsort(lower, kind="stable")
        inside = t_from <= t
        # find_grazing's near-grazing flights: a minimum within tol on a step whose bound allows
        grazing = grazing or bool(np.any(inside & (gm <= tol) & (lower[row] <= tol)))
        # closest_approach's search: steps by their lower bound, until one exceeds the best
        per_step = np.full(steps.size, math.inf)
        np.minimum.at(per_step, row[inside], gm[inside])
        for k in order:
            if best < math.inf and lower[k] > best:
                break
            best = min(best, per_step[k])
    return (best if best < math.inf else math.nan), grazing
