"""numba kernels of a sweep point's summary: the dense output sampled as the analysis samples it.

Each function repeats, operation for operation, a numpy evaluation of
:class:`~vibroimpact.Trajectory` (so its values are the same to the last bit; the tests of
:mod:`vibroimpact.sweep.summary` compare them):

* :func:`locate` is the step that ``Trajectory.state(t)`` (side 'right') evaluates at ``t``:
  the last step starting at or before ``t + 4e-15 max(1, |t|)``, or the last one starting
  exactly at ``t``;
* :func:`dense_value` is :func:`vibroimpact.engine.history.dense_eval` of that step (the nested
  form ``y0 + th (F0 + (1 - th) (F1 + ...))`` from the inside out, ``th`` clipped to [0, 1]);
* :func:`settling_scan` finds the last sample of the signal ``|x(t) - x(t - T)|`` that
  :func:`vibroimpact.settling_time` samples at or above mu: ``x(t)`` at ``t0_k + theta_j h_k``
  by the nested form at the fixed ``theta_j`` of every step, ``x(t - T)`` as
  :func:`dense_value`;
* :func:`settling_root` is ``scipy.optimize.brentq`` on that signal minus mu (the last
  crossing of mu), the same iteration in numba.

A time before the first step (the initial history) is flagged, not evaluated: the caller takes
it from ``Trajectory.state``, which knows the history.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..engine._kernels import brent_iteration

#: SHA-256 of the source of the engine's brent_iteration and of what it calls, inlined into
#: settling_root: numba's cache of this module knows only this file, so a change there must
#: change this line (``tests/unit/test_sweep_summary.py`` checks it; :func:`brent_source_hash`)
BRENT_SOURCE_HASH = "aaf18d6ee8d25d822a9cd316b53510eac842af7a72060b5e71960f785a1b9421"


@njit(cache=True, error_model="numpy")
def _bisect(t0, q):
    """The number of ``t0`` values <= ``q`` (``t0`` sorted), by bisection."""
    lo, hi = 0, t0.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if t0[mid] <= q:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, error_model="numpy")
def locate(t0, tt, p):
    """The step ``Trajectory.state(tt)`` evaluates (-1: before the first), and the walk's hint.

    ``p``: the hint returned for the previous time (0 to start): the number of ``t0`` values
    <= ``tt + eps`` is found by walking forward from it (a time before the previous one, and a
    step starting within eps after ``tt``, are rare: bisection, out of line).
    """
    q = tt + 4e-15 * max(1.0, abs(tt))
    n = t0.shape[0]
    if p > 0 and t0[p - 1] > q:
        p = _bisect(t0, q)
    while p < n and t0[p] <= q:
        p += 1
    k = p - 1
    if k >= 0 and t0[k] > tt:  # a step starts within eps after tt: unless one starts at tt
        j = _bisect(t0, tt) - 1
        if j >= 0 and t0[j] == tt:
            k = j
    return k, p


@njit(cache=True, error_model="numpy", inline="always")
def _nested(y0, F, k, col, th):
    """The nested form of step ``k``'s interpolant at ``th`` for the state ``col``."""
    y = 0.0
    times_th = True  # th for the innermost coefficient, then (1 - th) and th by turns
    for i in range(F.shape[1] - 1, -1, -1):
        y = y + F[k, i, col]
        if times_th:
            y = y * th
        else:
            y = y * (1.0 - th)
        times_th = not times_th
    return y + y0[k, col]


@njit(cache=True, error_model="numpy", inline="always")
def _theta(t0, h, k, tt):
    th = (tt - t0[k]) / h[k]
    if th < 0.0:
        th = 0.0
    elif th > 1.0:
        th = 1.0
    return th


@njit(cache=True, error_model="numpy")
def dense_value(t0, h, y0, F, col, tt):
    """State ``col`` at ``tt`` as ``Trajectory.state`` gives it; (False, nan) before the steps."""
    k, _ = locate(t0, tt, _bisect(t0, tt))  # any hint gives the same step
    if k < 0:
        return False, np.nan
    return True, _nested(y0, F, k, col, _theta(t0, h, k, tt))


@njit(cache=True, error_model="numpy")
def dense_values(t0, h, y0, F, cols, tt):
    """States ``cols`` at the times ``tt`` (any order); rows before the steps flagged."""
    out = np.empty((tt.shape[0], cols.shape[0]))
    before = np.zeros(tt.shape[0], dtype=np.bool_)
    n = t0.shape[0]
    p = 0
    for m in range(tt.shape[0]):
        # locate(t0, tt[m], p), written out: numba calls a function, and the loop is 3x slower
        q = tt[m] + 4e-15 * max(1.0, abs(tt[m]))
        if m == 0 or (p > 0 and t0[p - 1] > q):  # the first time, or one before the last
            p = _bisect(t0, q)
        while p < n and t0[p] <= q:
            p += 1
        k = p - 1
        if k >= 0 and t0[k] > tt[m]:
            j = _bisect(t0, tt[m]) - 1
            if j >= 0 and t0[j] == tt[m]:
                k = j
        if k < 0:
            before[m] = True
            for c in range(cols.shape[0]):
                out[m, c] = np.nan
            continue
        th = _theta(t0, h, k, tt[m])
        for c in range(cols.shape[0]):
            out[m, c] = _nested(y0, F, k, cols[c], th)
    return out, before


@njit(cache=True, error_model="numpy")
def candidate_rows(g, dbern):
    """``moving & ~monotone`` of :mod:`vibroimpact.analysis.grazing`'s candidate steps.

    Row by row, as its numpy expressions: a step moves when a coefficient of its gap after the
    constant is nonzero; it is monotone when the Bernstein coefficients ``dbern`` of the gap's
    derivative all exceed ``1e-9 max|dbern|``, or all lie below its negative (comparisons and a
    maximum only: no rounding, the same booleans).
    """
    n = g.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    for r in range(n):
        big = 0.0
        for c in range(dbern.shape[1]):
            a = abs(dbern[r, c])
            if a > big or np.isnan(a):  # numpy's maximum propagates NaN
                big = a
        margin = 1e-9 * big
        up = True
        down = True
        for c in range(dbern.shape[1]):
            if not dbern[r, c] > margin:
                up = False
            if not dbern[r, c] < -margin:
                down = False
        moving = False
        for c in range(1, g.shape[1]):
            if g[r, c] != 0.0:
                moving = True
        keep[r] = moving and not (up or down)
    return keep


@njit(cache=True, error_model="numpy")
def gap_rows(t0, h, y0, F, d, t_from):
    """The steps with ``t0 + h >= t_from`` (and ``t0 <= inf``) and their stacked coefficients.

    As :mod:`vibroimpact.analysis.grazing`'s ``np.nonzero((t0 + h >= t_from) & (t0 <= inf))``
    and ``np.concatenate([y0[rows, d][:, None], F[rows, :, d]], axis=1)`` (C order, (N, 8)).
    """
    n = t0.shape[0]
    rows = np.empty(n, dtype=np.int64)
    m = 0
    for k in range(n):
        if t0[k] + h[k] >= t_from and t0[k] <= np.inf:
            rows[m] = k
            m += 1
    stacked = np.empty((m, F.shape[1] + 1))
    for r in range(m):
        stacked[r, 0] = y0[rows[r], d]
        for i in range(F.shape[1]):
            stacked[r, i + 1] = F[rows[r], i, d]
    return rows[:m], stacked


@njit(cache=True, error_model="numpy")
def gap_from_power(stacked, coef, side, position):
    """The gap ``g`` and its derivative's coefficients ``dg`` from ``stacked @ POWER_MATRIX.T``.

    analysis.grazing's ``g = -side * coef``, ``g[:, 0] = side * (position - y0)`` (``y0``:
    ``stacked[:, 0]``) and numpy's polyder ``g[:, 1:] * arange(1, 8)``, element by element.
    """
    n, w = coef.shape
    g = np.empty((n, w))
    dg = np.empty((n, w - 1))
    for r in range(n):
        g[r, 0] = side * (position - stacked[r, 0])
        for i in range(1, w):
            g[r, i] = -side * coef[r, i]
            dg[r, i - 1] = g[r, i] * float(i)
    return g, dg


@njit(cache=True, error_model="numpy", inline="always")
def _nan_max(a, b):
    """The maximum of two floats as numpy.maximum (NaN if either is; ``b`` if they are equal)."""
    if a > b or np.isnan(a):
        return a
    return b


@njit(cache=True, error_model="numpy")
def gap_candidates(g, bern, dbern):
    """analysis.grazing's candidate steps: their row indices and lower bounds of the gap.

    The rows kept by :func:`candidate_rows`; for each, ``max(g0 - sum|g_1..g_7|, min(bern) -
    1e-14 max|bern|)`` as numpy's expressions (NaN propagated; the sum left to right from 0,
    as numpy's for fewer than 8 terms).
    """
    keep = candidate_rows(g, dbern)
    n = 0
    for r in range(keep.shape[0]):
        if keep[r]:
            n += 1
    idx = np.empty(n, dtype=np.int64)
    lower = np.empty(n)
    m = 0
    for r in range(keep.shape[0]):
        if not keep[r]:
            continue
        s = 0.0
        for i in range(1, g.shape[1]):
            s += abs(g[r, i])
        size = abs(bern[r, 0])
        small = bern[r, 0]
        for i in range(1, bern.shape[1]):
            size = _nan_max(abs(bern[r, i]), size)
            small = -_nan_max(-bern[r, i], -small)
        idx[m] = r
        lower[m] = _nan_max(g[r, 0] - s, small - 1e-14 * size)
        m += 1
    return idx, lower


@njit(cache=True, error_model="numpy")
def gap_derivatives(g, bern5):
    """The gap's derivatives and whether each step's gap is concave.

    numpy's polyder of each row, twice (``dc = g[:, 1:] * arange(1, 8)``, ``ddc`` likewise),
    and ``concave``: the Bernstein coefficients ``bern5 @ ddc`` of the second derivative all
    below ``-1e-12 sum|ddc|`` (a proof that the gap has no minimum on the step; its margin
    dwarfs the rounding of these sums, so their order does not matter).
    """
    n, w = g.shape
    dc = np.empty((n, w - 1))
    ddc = np.empty((n, w - 2))
    concave = np.zeros(n, dtype=np.bool_)
    for r in range(n):
        for i in range(1, w):
            dc[r, i - 1] = g[r, i] * float(i)
        for i in range(1, w - 1):
            ddc[r, i - 1] = dc[r, i] * float(i)
        s = 0.0
        for i in range(w - 2):
            s += abs(ddc[r, i])
        top = -np.inf
        for k in range(w - 2):
            b = 0.0
            for i in range(w - 2):
                b += bern5[k, i] * ddc[r, i]
            if b > top or np.isnan(b):
                top = b
        concave[r] = top < -1e-12 * s
    return dc, ddc, concave


@njit(cache=True, error_model="numpy")
def root_spans(dc):
    """Each row's highest and lowest nonzero coefficient (NaN counts as nonzero; -1: none).

    As :mod:`vibroimpact.sweep.summary`'s ``_roots``: ``hi`` is ``width - 1 -
    argmax(dc[r, ::-1] != 0)`` where a coefficient is nonzero, ``lo`` ``argmax(dc[r] != 0)``.
    """
    n, w = dc.shape
    hi = np.full(n, -1, dtype=np.int64)
    lo = np.zeros(n, dtype=np.int64)
    for r in range(n):
        for i in range(w):
            if dc[r, i] != 0.0:
                lo[r] = i
                break
        for i in range(w - 1, -1, -1):
            if dc[r, i] != 0.0:
                hi[r] = i
                break
    return hi, lo


@njit(cache=True, error_model="numpy")
def companions(dc, rows, low, top):
    """The companion matrices ``numpy.roots`` builds for the rows ``rows`` of ``dc``.

    The polynomial ``p = dc[r, low : top + 1][::-1]`` (descending): ones below the diagonal,
    the first row ``-p[1:] / p[0]`` (numpy's negation, then its division), zeros elsewhere.
    """
    n = top - low
    A = np.zeros((rows.shape[0], n, n))
    for m in range(rows.shape[0]):
        r = rows[m]
        lead = dc[r, top]
        for j in range(n):
            A[m, 0, j] = -dc[r, top - 1 - j] / lead
        for i in range(1, n):
            A[m, i, i - 1] = 1.0
    return A


@njit(cache=True, error_model="numpy")
def gap_minima(crit, g, ddc, t0, h, released):
    """analysis.grazing's tests of each critical point: the interior minima, gap >= 0.

    ``crit``: the roots of each row's derivative (NaN padded). A root counts if it is real
    (``|imag| < 1e-10``) in ``[-1e-12, 1)``, clipped to [0, 1] (numpy's clip), not within 1e-3
    after a release (a step starting at a time in the sorted ``released``), with a gap
    ``polyval(th, g) >= 0`` (or NaN) and a curvature ``polyval(th, ddc) > 0`` (or NaN), in
    numpy's row-major order. Returns (row, t, gap).
    """
    n, m = crit.shape
    rows = np.empty(n * m, dtype=np.int64)
    ts = np.empty(n * m)
    gms = np.empty(n * m)
    k = 0
    for r in range(n):
        after = False
        for x in released:
            if x == t0[r]:
                after = True
        for c in range(m):
            z = crit[r, c]
            if not (abs(z.imag) < 1e-10 and z.real >= -1e-12 and z.real < 1.0):
                continue
            th = z.real if z.real >= 0.0 else 0.0
            th = th if th <= 1.0 else 1.0
            if after and th < 1e-3:
                continue
            gm = g[r, g.shape[1] - 1] + th * 0
            for i in range(2, g.shape[1] + 1):
                gm = g[r, g.shape[1] - i] + gm * th
            cv = ddc[r, ddc.shape[1] - 1] + th * 0
            for i in range(2, ddc.shape[1] + 1):
                cv = ddc[r, ddc.shape[1] - i] + cv * th
            if gm < 0.0 or cv <= 0.0:
                continue
            rows[k] = r
            ts[k] = t0[r] + th * h[r]
            gms[k] = gm
            k += 1
    return rows[:k], ts[:k], gms[:k]


@njit(cache=True, error_model="numpy")
def _step_minima(row, t, gm, lower, t_from, tol, n):
    """Each of the ``n`` steps' smallest minimum at ``t >= t_from`` and the near-grazing flag.

    The minima ``(row, t, gm)`` (step, time, gap); ``per_step[r]``: step r's smallest (numpy's
    minimum.at: a NaN stays), inf where it has none; ``near``: a minimum within ``tol`` on a
    step whose lower bound is within ``tol``. Returns ``(per_step, near)``.
    """
    per_step = np.full(n, np.inf)
    near = False
    for i in range(row.shape[0]):
        if not t_from <= t[i]:
            continue
        r = row[i]
        if gm[i] <= tol and lower[r] <= tol:
            near = True
        if not (per_step[r] < gm[i] or np.isnan(per_step[r])):
            per_step[r] = gm[i]
    return per_step, near


@njit(cache=True, error_model="numpy")
def closest_search(order, lower, row, t, gm, t_from, tol, best):
    """analysis.grazing's verdicts from the candidate steps' minima (row, t, gap).

    ``near``: a minimum at ``t >= t_from`` within ``tol`` on a step whose lower bound is within
    ``tol`` (find_grazing's near-grazing flight); the closest approach: the steps in ``order``
    (their lower bounds ascending), each step's smallest minimum at ``t >= t_from`` (numpy's
    minimum.at), until a lower bound exceeds the best so far (Python's min). Returns
    (best, near).
    """
    per_step, near = _step_minima(row, t, gm, lower, t_from, tol, lower.shape[0])
    for k in order:
        if best < np.inf and lower[k] > best:
            break
        if per_step[k] < best:
            best = per_step[k]
    return best, near


#: The unit roundoff of float64: every rounding error bound below is a multiple of it.
_U = 2.0**-53


@njit(cache=True, error_model="numpy")
def _gap_floor(g, r, bern7):
    """A lower bound, in exact arithmetic, of the gap polynomial ``g[r]`` on [0, 1].

    ``g[r]``: ascending powers of theta (degree 7). Returns ``(floor, s, value, th,
    interior)``: the larger of two rigorous bounds (every computed quantity widened by its
    rounding bound, u the unit roundoff), ``s = sum|g[r]|``, the gap ``value`` at a point
    ``th`` near the smallest value (Newton's iteration; it need not be exact) and whether
    ``th`` is an interior minimum (0 < th < 1, positive curvature). -inf where a coefficient is
    not finite.

    * Taylor: ``c_j``, the coefficients of ``p(th + x)`` (the Taylor shift by repeated
      synthetic division), are each within ``gamma_15 m_j`` of the exact ones, ``m_j`` the same
      shift of ``|g|`` (every term passes through at most 15 roundings; ``17 u m_j`` here). On
      each side of ``th`` (``0 <= x <= 1 - th``, ``-th <= x <= 0``) the terms of degree >= 3
      are at least ``-sum_j n_j r^(j-2) x^2`` (``n_j`` the negative part of ``c_j`` times the
      sign of ``x^j``, ``r`` the side's length), so p is at least the quadratic
      ``c_0 + c_1 x + a x^2``: at least ``c_0 - c_1^2 / (4 a)`` if ``a > 0``, else its value
      at the side's end. Near a minimum ``c_1`` is at rounding level, and the bound is
      ``p(th)`` less a few units of rounding of ``sum|g|``.
    * Bernstein: the smallest Bernstein coefficient (``bern7`` times the row: each within
      ``(u + gamma_8) s`` of the exact one, ``12 u s`` here), which holds far from a minimum.
    """
    n = g.shape[1] - 1
    s = 0.0
    for i in range(n + 1):
        if not np.isfinite(g[r, i]):
            return -np.inf, np.inf, np.nan, np.nan, False
        s += abs(g[r, i])
    small = np.inf
    for k in range(n + 1):
        b = 0.0
        for i in range(n + 1):
            b += bern7[k, i] * g[r, i]
        small = min(small, b)
    bern = small - 12.0 * _U * s - 4.0 * _U * abs(small)
    # a point near the smallest value: the best of nine samples, then Newton on p'
    th = 0.0
    low = np.inf
    for k in range(9):
        x = k / 8.0
        v = g[r, n]
        for i in range(n - 1, -1, -1):
            v = g[r, i] + v * x
        if v < low:
            low = v
            th = x
    d2 = 0.0
    for _ in range(12):
        d1 = n * g[r, n]
        d2 = n * (n - 1) * g[r, n]
        for i in range(n - 1, 0, -1):
            d1 = i * g[r, i] + d1 * th
        for i in range(n - 1, 1, -1):
            d2 = i * (i - 1) * g[r, i] + d2 * th
        if not d2 > 0.0:
            break
        nt = th - d1 / d2
        nt = 0.0 if nt < 0.0 else (1.0 if nt > 1.0 else nt)
        if nt == th:
            break
        th = nt
    interior = 0.0 < th < 1.0 and d2 > 0.0
    # the Taylor shift of g (c) and of |g| (m) to th
    c = np.empty(n + 1)
    m = np.empty(n + 1)
    for i in range(n + 1):
        c[i] = g[r, i]
        m[i] = abs(g[r, i])
    for p in range(n):
        for i in range(n - 1, p - 1, -1):
            c[i] = c[i] + th * c[i + 1]
            m[i] = m[i] + th * m[i + 1]
    c0 = c[0] - 17.0 * _U * m[0]
    c1 = abs(c[1]) + 17.0 * _U * m[1]
    c2 = c[2] - 17.0 * _U * m[2]
    taylor = np.inf
    for side in (1.0, -1.0):
        reach = 1.0 - th if side > 0.0 else th
        a = c2
        mag = abs(c2)
        rp = 1.0
        sign = 1.0
        for j in range(3, n + 1):
            rp = rp * reach
            sign = sign * side
            neg = max(0.0, 17.0 * _U * m[j] - sign * c[j]) * rp
            a -= neg
            mag += neg
        a -= 16.0 * _U * mag
        if a > 0.0:
            drop = c1 * c1 / (4.0 * a) * (1.0 + 16.0 * _U)
        else:
            drop = (c1 * reach - a * reach * reach) * (1.0 + 16.0 * _U)
        taylor = min(taylor, c0 - drop - 4.0 * _U * (abs(c0) + drop))
    return max(taylor, bern), s, c[0], th, interior


@njit(cache=True, error_model="numpy")
def gap_plan(g, concave, t0, h, t_from, tol, bern7):
    """Which candidate steps need their roots first, and a lower bound of each step's minima.

    ``bound[r]``: a lower bound of every value analysis.grazing can compute for a minimum of
    row ``r`` (Horner's value at a root in [0, 1]): :func:`_gap_floor` less Horner's rounding,
    for the rows that are not ``concave`` (+inf for the others: they have no minimum).
    ``need``: the rows whose minima must be computed before any other: those whose bound is
    within ``tol`` (find_grazing's near-grazing flights) or not finite, and the row whose
    approximate minimum at ``t >= t_from`` is the smallest (a good first value of the closest
    approach, against which the other rows' bounds are tested).
    """
    n = g.shape[0]
    bound = np.full(n, np.inf)
    need = np.zeros(n, dtype=np.bool_)
    first = -1
    first_value = np.inf
    for r in range(n):
        if concave[r]:
            continue
        floor, s, value, th, interior = _gap_floor(g, r, bern7)
        # a minimum's value is Horner's at a root in [0, 1]: at least the floor less its
        # rounding, gamma_14 sum|g| (Higham's bound; 16 u s here)
        eh = 16.0 * _U * s
        lo = floor - eh - 4.0 * _U * (abs(floor) + eh)
        bound[r] = lo
        if not lo > tol:
            need[r] = True
        if interior and t0[r] + th * h[r] >= t_from and value < first_value:
            first_value = value
            first = r
    if first >= 0:
        need[first] = True
    return need, bound


@njit(cache=True, error_model="numpy")
def gap_verdict(crit, g, ddc, t0, h, released, done, bound, lower, t_from, tol, best):
    """The closest approach and the near-grazing verdict from the rows whose roots are known.

    ``crit`` holds the roots of the rows ``done`` (NaN in the others). With the minima of those
    rows (:func:`gap_minima`), ``b``: the smallest at ``t >= t_from`` (or ``best``, the other
    stops' closest approach, if smaller). Every other row's minima are at least its ``bound``;
    those with a bound below ``b`` are returned in ``more`` (their roots are needed: call again
    with them done). When ``more`` is empty, the closest approach is ``b``, the same value as
    :func:`closest_search` on every row's minima: analysis.grazing's search by ascending lower
    bounds finds the smallest minimum of all whenever the step holding it has a lower bound
    not above it, which ``valid`` checks (False: the caller searches all the rows). Returns
    ``(best, near, more, valid)``.
    """
    row, ts, gm = gap_minima(crit, g, ddc, t0, h, released)
    n = g.shape[0]
    per_step, near = _step_minima(row, ts, gm, lower, t_from, tol, n)
    b = best
    for r in range(n):
        if per_step[r] < b:
            b = per_step[r]
    more = np.zeros(n, dtype=np.bool_)
    for r in range(n):
        if not done[r] and not bound[r] >= b:
            more[r] = True
    valid = not b < best
    for r in range(n):
        if per_step[r] == b and lower[r] <= b:
            valid = True
    return b, near, more, valid


@njit(cache=True, error_model="numpy")
def gap_prepare(rows, g, bern, dbern, t0, h, t_from, tol, bern5, bern7, best):
    """:func:`gap_candidates`, :func:`gap_derivatives` and :func:`gap_plan` of one stop at once.

    ``rows``, ``g``: :func:`gap_rows`' steps and their gap coefficients (``bern``, ``dbern``:
    the gap's and its derivative's Bernstein coefficients, numpy's products). Returns the
    candidate steps, their gap coefficients, lower bounds, derivatives (``dc``, ``ddc``), the
    steps' starts and lengths, and gap_plan's ``need`` and ``bound``, with ``crit``: NaN
    roots to fill (one row per candidate, ``dc``'s width less one), and ``idle``: no candidate,
    or none that needs its roots and every ``bound`` at or above ``best`` (the other stops'
    closest approach): then :func:`gap_verdict` would find nothing below ``best``.
    """
    keep, lower = gap_candidates(g, bern, dbern)
    n = keep.shape[0]
    gk = np.empty((n, g.shape[1]))
    steps = np.empty(n, dtype=np.int64)
    t0k = np.empty(n)
    hk = np.empty(n)
    for i in range(n):
        r = keep[i]
        steps[i] = rows[r]
        t0k[i] = t0[rows[r]]
        hk[i] = h[rows[r]]
        for c in range(g.shape[1]):
            gk[i, c] = g[r, c]
    dc, ddc, concave = gap_derivatives(gk, bern5)
    need, bound = gap_plan(gk, concave, t0k, hk, t_from, tol, bern7)
    crit = np.full((n, dc.shape[1] - 1), np.nan + 0j)
    idle = True
    for i in range(n):
        if need[i] or not bound[i] >= best:
            idle = False
    return steps, gk, lower, dc, ddc, t0k, hk, need, bound, crit, idle


@njit(cache=True, error_model="numpy")
def gap_idle(t0, h, y0, F, d, t_from, side, D, dmax, C, cmax, smax):
    """Whether no step from ``t_from`` on can hold a minimum of the gap, without numpy's products.

    True only if every step :func:`gap_rows` selects is, in the numbers :func:`gap_prepare`
    would get from numpy's products, either monotone (not a candidate of
    :func:`candidate_rows`) or concave (:func:`gap_derivatives`): then gap_prepare has no step
    that needs roots and every bound is +inf, and the closest approach stays the other
    stops'. False where that is not proved (the caller takes numpy's way).

    With the stacked row ``s`` (``y0``, then the 7 coefficients), the derivative's Bernstein
    coefficients are ``-side (D @ s)`` and the second derivative's ``-side (C @ s)`` in exact
    arithmetic (``D``, ``C``: the products of numpy's float ``POWER_MATRIX``, Bernstein
    matrices and derivative factors, each entry rounded once). Numpy's way rounds them by at
    most ~17 u (the 8-term product, the derivative's factors, the 7- or 6-term Bernstein
    product: ``gamma_8 + 2 u + gamma_7``) times ``sum_i |B| (i + 1) |P| |s|``, this one by ~8 u
    (one rounded matrix, a 7-term sum): both within ``32 u dmax_k sigma`` (``cmax_k`` for
    ``C``), ``sigma = sum_{i >= 1} |s_i|`` (the column of ``y0`` has zero weight), and the
    sum of |second derivative| is at most ``smax sigma (1 + 18 u)``. A step is monotone when
    every coefficient clears numpy's margin ``1e-9 max|dbern|`` by those errors, concave when
    the largest second-derivative coefficient lies below ``-1e-12`` times that sum by them
    (1 % more on each side covers the rounding of the tests themselves). ``side``: +-1.
    """
    if not (side == 1.0 or side == -1.0) or F.shape[1] + 1 != D.shape[1]:
        return False
    w = D.shape[1]
    s = np.empty(w)
    db = np.empty(D.shape[0])
    slack = 1.01 * 32.0 * _U
    for r in range(t0.shape[0]):
        if not (t0[r] + h[r] >= t_from and t0[r] <= np.inf):
            continue
        sigma = 0.0
        for i in range(1, w):
            s[i] = F[r, i - 1, d]
            sigma += abs(s[i])
        if not np.isfinite(sigma):
            return False
        big = 0.0
        emax = 0.0
        for k in range(D.shape[0]):
            v = 0.0
            for i in range(1, w):
                v += D[k, i] * s[i]
            db[k] = -side * v
            big = max(big, abs(db[k]))
            emax = max(emax, slack * dmax[k] * sigma)
        margin = 1.01 * 1e-9 * (big + emax)
        up = True
        down = True
        for k in range(D.shape[0]):
            e = 1.01 * slack * dmax[k] * sigma
            if not db[k] - e > margin:
                up = False
            if not db[k] + e < -margin:
                down = False
        if up or down:
            continue
        top = -np.inf
        for k in range(C.shape[0]):
            v = 0.0
            for i in range(1, w):
                v += C[k, i] * s[i]
            top = max(top, -side * v + 1.01 * slack * cmax[k] * sigma)
        if not top < -1.01 * 1e-12 * (1.01 * smax * sigma):
            return False
    return True


@njit(cache=True, error_model="numpy")
def companion_stack(dc, todo):
    """The companion matrices of ``numpy.roots`` for the rows ``todo`` of ``dc``, if one span.

    ``todo``: a boolean mask of ``dc``'s rows. Returns ``(A, rows, low, top, code)``: ``rows``
    the indices of ``todo`` (ascending, the rows ``dc[todo]`` selects), and ``code`` 0 where
    there is none, 1 where every one has the same highest and lowest nonzero coefficient
    (:func:`root_spans`: ``top``, ``low``), at least two of them, and ``A`` (:func:`companions`
    of those rows) is finite: then ``numpy.linalg.eigvals(A)`` gives the rows' roots as
    ``_roots`` stacks them. ``code`` 2 (``A`` empty) otherwise: the caller takes ``_roots``'s
    way, which also raises numpy's error on a matrix that is not finite.
    """
    n = 0
    for r in range(todo.shape[0]):
        if todo[r]:
            n += 1
    rows = np.empty(n, dtype=np.int64)
    m = 0
    for r in range(todo.shape[0]):
        if todo[r]:
            rows[m] = r
            m += 1
    empty = np.zeros((0, 0, 0))
    if n == 0:
        return empty, rows, 0, -1, 0
    sub = np.empty((n, dc.shape[1]))
    for m in range(n):
        for c in range(dc.shape[1]):
            sub[m, c] = dc[rows[m], c]
    hi, lo = root_spans(sub)
    top = hi[0]
    low = lo[0]
    for m in range(n):
        if hi[m] != top or lo[m] != low:
            return empty, rows, 0, -1, 2
    if top < 0 or top - low < 1:
        return empty, rows, 0, -1, 2
    A = companions(sub, np.arange(n), low, top)
    for m in range(n):
        for j in range(top - low):
            if not np.isfinite(A[m, 0, j]):
                return empty, rows, 0, -1, 2
    return A, rows, low, top, 1


@njit(cache=True, error_model="numpy")
def put_roots(crit, w, rows, low, top):
    """Write the roots of :func:`companion_stack`'s rows into ``crit`` as ``_roots`` does.

    ``w``: ``numpy.linalg.eigvals`` of its matrices (code 1). Row ``rows[m]`` of ``crit`` gets
    its ``top - low`` eigenvalues, then ``low`` zero roots (the vanishing low coefficients);
    the columns after them are left as they are (NaN).
    """
    n = top - low
    for m in range(rows.shape[0]):
        r = rows[m]
        for c in range(n):
            crit[r, c] = w[m, c]
        for c in range(n, top):
            crit[r, c] = 0.0


@njit(cache=True, error_model="numpy")
def extremes(t0, h, y0, F, xcols, vcols, tt, t_from):
    """Extremes of states at the times ``tt`` and at the steps' starts from ``t_from`` on.

    The states as ``Trajectory.state`` gives them (:func:`dense_values`) and the rows of
    ``y0`` with ``t0 >= t_from``. Returns ``(xmax, xmin, vmax, ok)``: the largest and smallest
    value of each ``xcols`` state, the largest ``|v|`` over the ``vcols`` states, and False if a
    time is before the steps or a value is NaN (then the caller computes them).

    A sample is not evaluated when its step's enclosure (:func:`_enclosed`) lies strictly
    inside the extremes of the steps' starts, which count as well: it can be neither the
    largest nor the smallest value (nor a NaN), so the extremes are the same.
    """
    # the steps with t0 >= t_from: those from the first (t0 ascending, as locate assumes)
    first = np.searchsorted(t0, t_from)
    nx = xcols.shape[0]
    nc = nx + vcols.shape[0]
    cols = np.concatenate((xcols, vcols))
    xmax = np.full(nx, -np.inf)
    xmin = np.full(nx, np.inf)
    vmax = -np.inf
    # the extremes of the steps' starts (NaN: none, and no sample is skipped)
    top = np.full(nx, -np.inf)
    bottom = np.full(nx, np.inf)
    speed = -np.inf
    clean = True
    for r in range(first, t0.shape[0]):
        for c in range(nc):
            v = y0[r, cols[c]]
            if np.isnan(v):
                clean = False
            elif c < nx:
                top[c] = max(top[c], v)
                bottom[c] = min(bottom[c], v)
            else:
                speed = max(speed, abs(v))
    n = t0.shape[0]
    p = 0
    inside = False
    last = -1
    for m in range(tt.shape[0]):
        # dense_values' step of tt[m] (locate's), written out
        q = tt[m] + 4e-15 * max(1.0, abs(tt[m]))
        if m == 0 or (p > 0 and t0[p - 1] > q):
            p = _bisect(t0, q)
        while p < n and t0[p] <= q:
            p += 1
        k = p - 1
        if k >= 0 and t0[k] > tt[m]:
            j = _bisect(t0, tt[m]) - 1
            if j >= 0 and t0[j] == tt[m]:
                k = j
        if k < 0:
            return xmax, xmin, vmax, False
        if k != last:
            last = k
            inside = clean and _enclosed(y0, F, h, k, cols, nx, top, bottom, speed)
        if inside:
            continue
        th = _theta(t0, h, k, tt[m])
        for c in range(nc):
            v = _nested(y0, F, k, cols[c], th)
            if np.isnan(v):
                return xmax, xmin, vmax, False
            if c < nx:
                xmax[c] = max(xmax[c], v)
                xmin[c] = min(xmin[c], v)
            else:
                vmax = max(vmax, abs(v))
    for r in range(first, t0.shape[0]):
        for c in range(nc):
            v = y0[r, cols[c]]
            if np.isnan(v):
                return xmax, xmin, vmax, False
            if c < nx:
                xmax[c] = max(xmax[c], v)
                xmin[c] = min(xmin[c], v)
            else:
                vmax = max(vmax, abs(v))
    return xmax, xmin, vmax, True


@njit(cache=True, error_model="numpy", inline="always")
def _enclosed(y0, F, h, k, cols, nx, top, bottom, speed):
    """Whether every value of step ``k``'s nested forms lies strictly inside the extremes.

    With ``th`` in [0, 1] (a step of positive length clips it there) the nested form is
    ``y0 + sum_i F_i b_i`` with ``b_i = th^a (1 - th)^c`` in [0, 1], so it lies within
    ``sum|F_i|`` of ``y0``, and its computed value within ``gamma_22 (|y0| + sum|F_i|)`` of
    that (22 roundings of terms bounded by |y0| and |F_i|; ``64 u`` here, which covers the
    rounding of these sums too): inside ``(bottom, top)`` for the ``nx`` first ``cols``,
    below ``speed`` in magnitude for the others. False for a NaN. (The tighter enclosure by
    each ``b_i``'s largest value skips ~15 % more steps but made the loop slower.)
    """
    if not h[k] > 0.0:
        return False
    for c in range(cols.shape[0]):
        col = cols[c]
        size = 0.0
        for i in range(F.shape[1]):
            size += abs(F[k, i, col])
        mid = y0[k, col]
        reach = size + 64.0 * _U * (abs(mid) + size)
        if c < nx:
            if not (mid + reach < top[c] and mid - reach > bottom[c]):
                return False
        elif not abs(mid) + reach < speed:
            return False
    return True


@njit(cache=True, error_model="numpy")
def extremes_grid(t0, h, y0, F, xcols, vcols, t_from, dt, t_end):
    """:func:`extremes` at the grid of ``Trajectory.sample`` from ``t_from``, up to ``t_end``.

    The grid ``t_from + dt * arange(n)``, ``n = floor((t_end - t_from) / dt) + 1`` (the same
    float64 operations), its times after ``t_end`` dropped, as the sweep samples its window.
    """
    n = int(np.floor((t_end - t_from) / dt)) + 1
    tt = np.empty(n)
    m = 0
    for i in range(n):
        t = t_from + dt * float(i)
        if t <= t_end:
            tt[m] = t
            m += 1
    return extremes(t0, h, y0, F, xcols, vcols, tt[:m], t_from)


@njit(cache=True, error_model="numpy", inline="always")
def _delayed(y0, F, col, kd, td):
    """``x`` on step ``kd`` at ``td`` clipped to [0, 1] (:func:`dense_value`'s nested form)."""
    if td < 0.0:
        td = 0.0
    elif td > 1.0:
        td = 1.0
    ud = 1.0 - td
    y = (0.0 + F[kd, 6, col]) * td
    y = (y + F[kd, 5, col]) * ud
    y = (y + F[kd, 4, col]) * td
    y = (y + F[kd, 3, col]) * ud
    y = (y + F[kd, 2, col]) * td
    y = (y + F[kd, 1, col]) * ud
    y = (y + F[kd, 0, col]) * td
    return y + y0[kd, col]


@njit(cache=True, error_model="numpy", inline="always")
def _below(y0, F, t0, h, col, k, d, T, limit):
    """Whether every ``|x(t) - x(t - T)|`` :func:`settling_scan` computes on steps k and d < mu.

    For the samples ``t = t0_k + h_k theta`` (theta in [0, 1]) whose delayed time it evaluates
    on step ``d`` (:func:`_delayed` at ``td``, the computed ``((t - T) - t0_d) / h_d`` clipped),
    a bound in exact arithmetic of what it computes, ``N_k(theta)`` and ``N_d(td)`` (``N``: a
    step's nested form ``y0 + sum_i F_i b_i``, ``b_i = theta^a (1 - theta)^c``, ``a + c = i +
    1``, so ``0 <= b_i <= 1`` and ``|b_i'| <= i + 1`` on [0, 1]):
    ``|N_k(theta) - N_d(theta)| <= |y0_k - y0_d| + sum|F_k,i - F_d,i|``;
    ``|N_d(theta) - N_d(td)| <= sum (i + 1) |F_d,i| |td - theta|`` with ``|td - theta| <=
    (|t0_k - T - t0_d| + |h_k - h_d|) / h_d`` plus the rounding of ``td`` (the clip only brings
    it closer to theta: below ``8 u`` of the times over h_d, u the unit roundoff); and each
    computed nested form within ``gamma_22 (|y0| + sum|F_i|)`` of the exact one (22 roundings
    of terms bounded by |y0| and |F_i|: |theta|, |1 - theta| <= 1; ``64 u`` here). True when
    that bound is below ``limit`` (mu / 2: the factor 2 covers the rounding of the bound's own
    sums, ~20 u relative, and of the final ``|a - b|``); False for a NaN or an infinity.
    """
    hd = h[d]
    if not hd > 0.0:
        return False
    tk, hk, td0 = t0[k], h[k], t0[d]
    yd = y0[d, col]
    # two partial sums of each (independent chains: the loop is latency-bound); any order of
    # these sums of nonnegative terms rounds by at most 8 u relative, inside the factor 2
    diff = abs(y0[k, col] - yd) + abs(F[k, 0, col] - F[d, 0, col])
    diff2 = abs(F[k, 1, col] - F[d, 1, col])
    slope = abs(F[d, 0, col])
    slope2 = 2.0 * abs(F[d, 1, col])
    for i in range(2, 7, 2):
        diff += abs(F[k, i, col] - F[d, i, col])
        slope += (i + 1.0) * abs(F[d, i, col])
    for i in range(3, 7, 2):
        diff2 += abs(F[k, i, col] - F[d, i, col])
        slope2 += (i + 1.0) * abs(F[d, i, col])
    diff += diff2
    slope += slope2
    # |y0_k| + |y0_d| + sum(|F_k,i| + |F_d,i|) <= 2 |y0_d| + 2 sum|F_d,i| + diff (the
    # triangle inequality, sum|F_d,i| <= slope): the rounding terms' size without its sums
    # (65 u instead of 64 u covers the rounding of this bound of it)
    size = 2.0 * (abs(yd) + slope) + diff
    times = abs(tk) + hk + abs(T) + abs(td0) + hd
    shift = (abs((tk - T) - td0) + abs(hk - hd) + 8.0 * _U * times) / hd * (1.0 + 8.0 * _U)
    bound = diff + slope * (shift + 8.0 * _U) + 65.0 * _U * size
    return bound < limit


@njit(cache=True, error_model="numpy")
def settling_scan(t0, h, y0, F, col, theta, T, mu, x_end, t_end, x_hist, constant):
    """The last sample of ``|x(t) - x(t - T)| >= mu`` of :func:`vibroimpact.settling_time`.

    For the state ``col`` of a run whose dense output has 7 coefficient vectors
    (``F.shape[1] == 7``). The samples: every step at ``theta``
    (``t0_k + h_k theta_j``, sample ``k * len(theta) + j``), then ``t_end`` (``x_end``);
    ``x(t)`` by the nested form at the fixed ``theta_j``, ``x(t - T)`` as ``Trajectory.state``
    gives it. Where ``t - T`` is before the steps, ``x(t - T)`` is ``x_hist`` if the history is
    ``constant``; otherwise the sample is left to the caller. Returns ``(last, left)``: the
    index of the last sample at or above ``mu`` among the others (-1: none), and the indices,
    ascending, of the samples left to the caller after it (those before it cannot be the last).
    """
    n = t0.shape[0]
    s = theta.shape[0]
    left = np.empty(0 if constant else n * s + 1, dtype=np.int64)
    n_left = 0
    # from the last sample back to the first: the first one at or above mu found is the last
    # (a run that has not settled is decided at its end; the samples left to the caller before
    # it cannot change it, they are earlier). The last sample, at t_end: x(t_end - T) as
    # dense_value
    tt = t_end - T
    kd, _ = locate(t0, tt, _bisect(t0, tt))
    if kd >= 0 or constant:
        xd = x_hist
        if kd >= 0:
            xd = _nested(y0, F, kd, col, _theta(t0, h, kd, tt))
        if abs(x_end - xd) >= mu:
            return n * s, left[:0]
    else:
        left[n_left] = n * s
        n_left += 1
    p = n
    xs = np.empty(s)
    ts = np.empty(s)
    qs = np.empty(s)
    e = np.empty(s)
    # _below's rounding bounds hold for samples inside their step; with theta ascending the
    # samples' delayed times ascend (each a sum and a product rounded, monotone in theta)
    bounded = s >= 2
    for jj in range(s):
        if not (0.0 <= theta[jj] <= 1.0) or (jj > 0 and not theta[jj] > theta[jj - 1]):
            bounded = False
    # the nested form (dense_eval's order: th, 1 - th, th, ... from F6 in) and the steps and
    # samples as loops: with calls the loop is 1.8x slower. x(t - T) of a step's samples: the
    # number of steps starting at or before t - T + eps (locate's) grows with t, so when the
    # first and the last sample find the steps lo and hi = lo or lo + 1 and the delayed times
    # are not within eps before a step's start (locate's exception), the samples before hi's
    # start are on lo and the others on hi: both evaluated on all of them (vector loops), the
    # right one kept. Else (an impact-short step, the history) sample by sample
    for k in range(n - 1, -1, -1):
        f0, f1, f2, f3 = F[k, 0, col], F[k, 1, col], F[k, 2, col], F[k, 3, col]
        f4, f5, f6 = F[k, 4, col], F[k, 5, col], F[k, 6, col]
        yk, tk, hk = y0[k, col], t0[k], h[k]
        # the last and the first sample's delayed times find hi and lo; the others' only
        # matter when they differ
        tt = (tk + hk * theta[s - 1]) - T
        q = tt + 4e-15 * max(1.0, abs(tt))
        while p > 0 and t0[p - 1] > q:
            p -= 1
        while p < n and t0[p] <= q:
            p += 1
        hi = p - 1
        tt = (tk + hk * theta[0]) - T
        q = tt + 4e-15 * max(1.0, abs(tt))
        while p > 0 and t0[p - 1] > q:
            p -= 1
        while p < n and t0[p] <= q:
            p += 1
        lo = p - 1
        fast = lo >= 0 and hi - lo <= 1 and not t0[lo] > tt
        if fast and bounded and _below(y0, F, t0, h, col, k, hi, T, 0.5 * mu):
            if hi == lo:
                continue  # every sample is on hi and below mu
            # the first sample is on lo (t0_hi > its q); if the second's delayed time is at
            # or after t0_hi, so are those after it (h_k >= 0: ascending): on hi, below mu
            tt = (tk + hk * theta[1]) - T
            if hk >= 0.0 and tt >= t0[hi]:
                th = theta[0]
                u = 1.0 - th
                y = (0.0 + f6) * th
                y = (y + f5) * u
                y = (y + f4) * th
                y = (y + f3) * u
                y = (y + f2) * th
                y = (y + f1) * u
                y = (y + f0) * th
                tt = (tk + hk * th) - T
                if abs((y + yk) - _delayed(y0, F, col, lo, (tt - t0[lo]) / h[lo])) >= mu:
                    return k * s, left[:n_left][::-1].copy()
                continue
        for jj in range(s):
            tt = (tk + hk * theta[jj]) - T
            ts[jj] = tt
            qs[jj] = tt + 4e-15 * max(1.0, abs(tt))
        if fast and hi > lo:
            for jj in range(s):
                if t0[hi] <= qs[jj] and t0[hi] > ts[jj]:
                    fast = False
        if fast and hi > lo and bounded and _below(y0, F, t0, h, col, k, hi, T, 0.5 * mu):
            # every sample on hi is below mu: only those on lo (before hi's start) are
            # evaluated, as below (the same operations), the last first
            for jj in range(s - 1, -1, -1):
                if t0[hi] <= qs[jj]:
                    continue
                th = theta[jj]
                u = 1.0 - th
                y = (0.0 + f6) * th
                y = (y + f5) * u
                y = (y + f4) * th
                y = (y + f3) * u
                y = (y + f2) * th
                y = (y + f1) * u
                y = (y + f0) * th
                if abs((y + yk) - _delayed(y0, F, col, lo, (ts[jj] - t0[lo]) / h[lo])) >= mu:
                    return k * s + jj, left[:n_left][::-1].copy()
            continue
        for jj in range(s):
            th = theta[jj]
            u = 1.0 - th
            y = (0.0 + f6) * th
            y = (y + f5) * u
            y = (y + f4) * th
            y = (y + f3) * u
            y = (y + f2) * th
            y = (y + f1) * u
            y = (y + f0) * th
            xs[jj] = y + yk
        if fast:
            a0, a1, a2, a3 = F[lo, 0, col], F[lo, 1, col], F[lo, 2, col], F[lo, 3, col]
            a4, a5, a6, ay = F[lo, 4, col], F[lo, 5, col], F[lo, 6, col], y0[lo, col]
            at, ah = t0[lo], h[lo]
            for jj in range(s):
                td = (ts[jj] - at) / ah
                td = 0.0 if td < 0.0 else td
                td = 1.0 if td > 1.0 else td
                ud = 1.0 - td
                y = (0.0 + a6) * td
                y = (y + a5) * ud
                y = (y + a4) * td
                y = (y + a3) * ud
                y = (y + a2) * td
                y = (y + a1) * ud
                y = (y + a0) * td
                e[jj] = abs(xs[jj] - (y + ay))
            if hi > lo:  # the same on hi, kept for the samples at or after its start
                b0, b1, b2, b3 = F[hi, 0, col], F[hi, 1, col], F[hi, 2, col], F[hi, 3, col]
                b4, b5, b6, by = F[hi, 4, col], F[hi, 5, col], F[hi, 6, col], y0[hi, col]
                bt, bh = t0[hi], h[hi]
                for jj in range(s):
                    td = (ts[jj] - bt) / bh
                    td = 0.0 if td < 0.0 else td
                    td = 1.0 if td > 1.0 else td
                    ud = 1.0 - td
                    y = (0.0 + b6) * td
                    y = (y + b5) * ud
                    y = (y + b4) * td
                    y = (y + b3) * ud
                    y = (y + b2) * td
                    y = (y + b1) * ud
                    y = (y + b0) * td
                    eb = abs(xs[jj] - (y + by))
                    e[jj] = eb if bt <= qs[jj] else e[jj]
            for jj in range(s - 1, -1, -1):
                if e[jj] >= mu:
                    return k * s + jj, left[:n_left][::-1].copy()
            continue
        for jj in range(s - 1, -1, -1):
            tt = ts[jj]
            q = qs[jj]
            while p > 0 and t0[p - 1] > q:
                p -= 1
            while p < n and t0[p] <= q:
                p += 1
            kd = p - 1
            if kd >= 0 and t0[kd] > tt:  # a step starts within eps after tt: unless one at tt
                j = _bisect(t0, tt) - 1
                if j >= 0 and t0[j] == tt:
                    kd = j
            if kd >= 0:
                ee = abs(xs[jj] - _delayed(y0, F, col, kd, (tt - t0[kd]) / h[kd]))
            elif constant:
                ee = abs(xs[jj] - x_hist)
            else:
                left[n_left] = k * s + jj
                n_left += 1
                continue
            if ee >= mu:
                return k * s + jj, left[:n_left][::-1].copy()
    return -1, left[:n_left][::-1].copy()


@njit(cache=True, error_model="numpy")
def _gap_to_mu(t0, h, y0, F, col, T, mu, tt):
    """``|x(tt) - x(tt - T)| - mu`` by :func:`dense_value`; (False, nan) before the steps."""
    ok, a = dense_value(t0, h, y0, F, col, tt)
    ok2, b = dense_value(t0, h, y0, F, col, tt - T)
    return ok and ok2, abs(a - b) - mu


@njit(cache=True, error_model="numpy")
def settling_root(t0, h, y0, F, col, T, mu, xa, xb, xtol, rtol, maxiter):
    """``scipy.optimize.brentq`` of ``|x(t) - x(t - T)| - mu`` on ``[xa, xb]``, in numba.

    scipy's brentq iteration (its C routine, operation for operation) is the engine's
    :func:`~vibroimpact.engine._kernels.brent_iteration`, with scipy's guards around it, so the
    same root to the last bit; the function as :func:`settling_time`'s ``g``. Returns
    ``(status, x)``: status 0 converged (x the root), 1 the same sign, nonzero, at both ends
    (scipy: ValueError), 2 a NaN value (scipy: ValueError), 3 not converged in ``maxiter``
    iterations (scipy: RuntimeError), 4 a time before the steps (the caller evaluates those
    with ``Trajectory.state``).
    """
    xpre, xcur = xa, xb
    ok, fpre = _gap_to_mu(t0, h, y0, F, col, T, mu, xpre)
    if not ok:
        return 4, np.nan
    if np.isnan(fpre):
        return 2, np.nan
    ok, fcur = _gap_to_mu(t0, h, y0, F, col, T, mu, xcur)
    if not ok:
        return 4, np.nan
    if np.isnan(fcur):
        return 2, np.nan
    if fpre != 0 and fcur != 0 and np.signbit(fpre) == np.signbit(fcur):
        return 1, np.nan
    if fpre == 0:
        return 0, xpre
    if fcur == 0:
        return 0, xcur
    xblk = fblk = spre = scur = 0.0
    for _ in range(maxiter):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return 0, xcur
        ok, fcur = _gap_to_mu(t0, h, y0, F, col, T, mu, xcur)
        if not ok:
            return 4, np.nan
        if np.isnan(fcur):
            return 2, np.nan
    return 3, xcur


@njit(cache=True, error_model="numpy")
def window_impacts(t, v, dof, stop, t_window, velocity):
    """The kept window's impacts, as :func:`vibroimpact.sweep.point.summarise` selects them.

    ``sel``: numpy's ``nonzero(t >= t_window)`` (ascending); the window's ``t``, ``v``, ``dof``
    and ``stop`` (``x[sel]``; the integers as int64); ``near``: numpy's ``any((v > 0) & (v <
    velocity))`` over the window (NaN: False); ``low`` and ``high``: the window's smallest
    v and the largest of 0 and its values, and ``exact``: whether they are numpy's
    ``min(v)`` and ``max(v, initial=0.0)`` (no NaN and no zero in the window: the extremes are
    then single values; else the caller asks numpy). Returns ``(sel, t, v, dof, stop, near,
    low, high, exact)``.
    """
    n = t.shape[0]
    sel = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if t[i] >= t_window:
            sel[m] = i
            m += 1
    ts = np.empty(m)
    vs = np.empty(m)
    ds = np.empty(m, dtype=np.int64)
    ss = np.empty(m, dtype=np.int64)
    near = False
    exact = True
    low = np.inf
    high = 0.0
    for j in range(m):
        i = sel[j]
        x = v[i]
        ts[j] = t[i]
        vs[j] = x
        ds[j] = dof[i]
        ss[j] = stop[i]
        if x > 0.0 and x < velocity:
            near = True
        if np.isnan(x) or x == 0.0:
            exact = False
        low = min(low, x)
        high = max(high, x)
    return sel[:m], ts, vs, ds, ss, near, low, high, exact


@njit(cache=True, error_model="numpy")
def period_of(t, v, stop, period, n_max, tol):
    """:func:`vibroimpact.sweep.point.classify_impacts` ``(t, v, stop, period, n_max, tol)``.

    The same comparisons of the same float64 values (``omega = 2 pi / period``, the phase
    differences ``omega (t_{i+m} - t_i) - 2 pi n``, the v_minus tolerance ``tol max|v|``), in
    the same order of n; ``stop`` as int64.
    """
    n_imp = t.shape[0]
    if n_imp < 2:
        return -1
    omega = 2.0 * np.pi / period
    big = 0.0
    for i in range(n_imp):
        a = abs(v[i])
        if a > big or np.isnan(a):  # numpy's max propagates NaN
            big = a
    tiny = 2.2250738585072014e-308  # np.finfo(float).tiny
    v_tol = tol * (big if big > tiny or np.isnan(big) else tiny)
    for n in range(1, n_max + 1):
        target = t[n_imp - 1] - n * period
        j = np.searchsorted(t, target)
        c = -1
        for cand in (j - 1, j):
            if 0 <= cand < n_imp - 1 and (c < 0 or abs(t[cand] - target) < abs(t[c] - target)):
                c = cand
        if c < 0:
            continue
        if omega * abs(t[c] - target) > tol:
            continue
        m = n_imp - 1 - c
        if n_imp < 2 * m:
            continue
        ok = True
        two_pi_n = 2.0 * np.pi * n
        for i in range(n_imp - m):
            if not (
                abs(omega * (t[i + m] - t[i]) - two_pi_n) <= tol
                and abs(v[i + m] - v[i]) <= v_tol
                and stop[i + m] == stop[i]
            ):
                ok = False
                break
        if ok:
            return n
    return -1


@njit(cache=True, error_model="numpy")
def _sample_time(t0, h, theta, t_end, m):
    """settling_time's sample ``m``: ``t0_k + h_k theta_j``, ``t_end`` after the steps.

    ``k, j = divmod(m, len(theta))``, as :mod:`vibroimpact.sweep.summary`'s ``_sample_time``.
    """
    k, j = divmod(m, theta.shape[0])
    if k < t0.shape[0]:
        return t0[k] + h[k] * theta[j]
    return t_end


@njit(cache=True, error_model="numpy")
def settling_columns(t0, h, y0, F, cols, theta, T, mu, t_end, hist, constant, xtol, rtol, it):
    """:func:`vibroimpact.settling_time` of each state ``cols``: its scan and its root at once.

    As :mod:`vibroimpact.sweep.summary`'s ``settling_time`` with :func:`settling_scan`,
    :func:`dense_value` and :func:`settling_root`. Returns ``(code, value)`` per column:
    code 0, the settling time ``value``; 1, not settled (None); 2, settled from the run's
    start; 3, left to the caller (a time before the steps, a history that is not constant,
    a root search that brentq itself must decide).
    """
    nc = cols.shape[0]
    code = np.full(nc, 3, dtype=np.int64)
    value = np.full(nc, np.nan)
    n_samples = t0.shape[0] * theta.shape[0] + 1
    for c in range(nc):
        col = cols[c]
        ok, end = dense_value(t0, h, y0, F, col, t_end)
        if not ok:
            continue
        last, left = settling_scan(t0, h, y0, F, col, theta, T, mu, end, t_end, hist[col], constant)
        if left.shape[0] > 0:
            continue
        if last < 0:
            code[c] = 2
            continue
        ta = _sample_time(t0, h, theta, t_end, last)
        tb = _sample_time(t0, h, theta, t_end, min(last + 1, n_samples - 1))
        if last == n_samples - 1 or ta > t_end - T:
            code[c] = 1
            continue
        status, root = settling_root(t0, h, y0, F, col, T, mu, ta, tb, xtol, rtol, it)
        if status == 0:
            code[c] = 0
            value[c] = root
        elif status == 1 or status == 2:
            code[c] = 0
            value[c] = tb
    return code, value


def brent_source_hash() -> str:
    """SHA-256 (hex) of the source of the engine's brent_iteration and of its ``_signbit``."""
    import hashlib
    import inspect

    from ..engine import _kernels as engine

    text = "".join(inspect.getsource(f.py_func) for f in (engine._brent_iteration, engine._signbit))
    return hashlib.sha256(text.encode()).hexdigest()


def _user_cache() -> None:
    """Put numba's cache of these kernels in the user's cache directory, as the engine's."""
    from ..engine.numba_cache import use_user_cache

    use_user_cache(globals())


_user_cache()
