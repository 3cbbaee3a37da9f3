"""Grazing transitions between neighbouring points of a sweep (:func:`grazing_transitions`).

Between neighbouring points along each swept axis (neighbours in the order of the parameter's
values; variables on the extra dim ``axis``, stored at the point with the smaller value), the
sweep marks (:func:`grazing_transitions`):

* ``transition``: the *impact pattern* differs and neither point failed. The pattern of a
  'no impact' or 'period-n' point is (classification, period_n, n_impacts_per_period); of a
  'chatter' or 'irregular' point only its classification (their counts are not a pattern).
* ``grazing_transition``: a transition that a grazing explains. Two dimensionless measures of a
  point vanish linearly at a grazing bifurcation at p*, where a flight's gap minimum reaches the
  stop: on the side without the new impact the closest approach
  ``g_F = min_gap / amplitude ~ |p - p*|``; on the side with it the new impact is slow,
  ``v_minus ~ sqrt(|p - p*|)``, so ``g_M = (min_v_minus / peak_speed)^2 ~ |p - p*|`` (for a
  near-harmonic motion g_M ~ 4 x the relative depth the orbit without the impact would reach
  beyond the stop). The side with fewer impacts per period is tested with g_F, the one with more
  with g_M (with equal counts both sides with both; a chatter side is not tested with g_M, its
  accumulating impacts are always slow). A side f, with its neighbour c across the transition
  and its outer neighbour o (the next point beyond f, away from c), and g finite at f:

  - if o can give a rate (o has f's pattern, both are 'no impact' or 'period-n', g is finite
    at o), f is *grazing* when g closes towards the transition, g(o) > g(f), and its linear
    extrapolation through o and f vanishes within :data:`GRAZING_SPACINGS` (2) spacings
    |p_c - p_f| of f: ``delta = g(f) |p_f - p_o| / (g(o) - g(f)) <= 2 |p_c - p_f|``;
    ``grazing_parameter`` is then p_f + delta towards c, the estimated p*;
  - if not (the end of the sweep, another pattern beyond f, irregular motion), f is grazing
    when g(f) <= :data:`GRAZING_MEASURE` (0.01; no estimate).

  The transition is grazing when a side is (the first in the order g_F, g_M gives the
  estimate).

  What this implies on a grid of spacing d: a grazing bifurcation lies within d of the point
  on either side of it, so there g ~ g' delta with delta <= d, and the secant through that
  point and the next one recovers delta: the grazing is marked whatever d, as long as g is
  close to linear over a couple of spacings (the factor 2 absorbs the secant's bias from the
  curvature of g, and a p* right next to c). Which side carries it depends on the grazing: if
  the motion past it is the orbit born with the slow impact, both; if it jumps to a distant
  motion, only the side that follows the grazing orbit (the paper's 1-DOF case at
  omega_ratio = 0.826 is of this kind: the two-impact motion below has its slowest impact at
  55 % of the peak speed). Another transition (a fold, a period doubling) at a distance D from
  the extrapolated grazing of an orbit beside it is marked only if D <= 2 d, when the grid
  cannot separate the two; refining the grid removes the mark. Near a fold at p_f the
  measures stay away from zero, g ~ g0 + b sqrt|p - p_f| with g0 > 0, and the secant slope
  grows only like b / sqrt(d), so delta / d >~ g0 / (b sqrt(d)) grows as the grid is refined
  (the fold of the two-impact motion at 0.8745 in that case: delta ~ 4 d at d = 0.01). The fixed
  threshold 0.01 (1 % of the amplitude, or a slow impact at 10 % of the peak speed) is the
  fallback where no rate can be measured; it catches a grazing only within 0.01 / g' of it
  (0.003 in omega_ratio for the paper's 1-DOF case, where g' ~ 3.5 per unit omega_ratio).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["grazing_transitions", "GRAZING_SPACINGS", "GRAZING_MEASURE"]

#: A grazing measure that extrapolates to zero within this many grid spacings marks a grazing
#: transition (see the module docstring).
GRAZING_SPACINGS: float = 2.0

#: The threshold on a grazing measure where no rate can be measured (no outer neighbour).
GRAZING_MEASURE: float = 0.01


def _is_periodic(cls: str) -> bool:
    return cls == "no impact" or cls.startswith("period-")


def _pattern(cls: str, period_n: int, per_period: float) -> tuple:
    if cls in ("chatter", "irregular"):
        return (cls,)
    return (cls, int(period_n), float(per_period))


def _graze_side(
    p: list[float],
    pattern: list[tuple],
    periodic: list[bool],
    g: list[float],
    f: int,
    c: int,
    o: int | None,
) -> tuple[bool, float]:
    """Whether side ``f`` (across: ``c``, outer neighbour: ``o``) is grazing by measure ``g``.

    Returns (grazing, estimated grazing parameter or NaN). See the module docstring.
    """
    gf = g[f]
    if not math.isfinite(gf):
        return False, math.nan
    spacing = abs(p[c] - p[f])
    usable = o is not None and p[o] != p[f] and math.isfinite(g[o])
    if usable and periodic[f] and pattern[o] == pattern[f]:
        if not g[o] > gf:
            return False, math.nan  # the approach does not close towards the transition
        delta = gf * abs(p[f] - p[o]) / (g[o] - gf)
        if delta <= GRAZING_SPACINGS * spacing:
            return True, p[f] + math.copysign(delta, p[c] - p[f])
        return False, math.nan
    return gf <= GRAZING_MEASURE, math.nan


def _line_marks(
    p: list[float],
    cls: list[str],
    pattern: list[tuple],
    per_period: list[float],
    g_f: list[float],
    g_m: list[float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the marks along one line of points, ``p`` sorted ascending, per interval."""
    m = len(p)
    trans = np.zeros(m, dtype=bool)
    graz = np.zeros(m, dtype=bool)
    est = np.full(m, np.nan)
    periodic = [_is_periodic(c) for c in cls]
    for i in range(m - 1):
        j = i + 1
        if "failed" in (cls[i], cls[j]) or pattern[i] == pattern[j] or not p[j] > p[i]:
            continue
        trans[i] = True
        if per_period[i] < per_period[j]:
            roles = [(i, j, g_f), (j, i, g_m)]  # (side, across, measure)
        elif per_period[i] > per_period[j]:
            roles = [(j, i, g_f), (i, j, g_m)]
        else:
            roles = [(i, j, g_f), (j, i, g_f), (i, j, g_m), (j, i, g_m)]
        for f, c, g in roles:
            if g is g_m and cls[f] == "chatter":
                continue  # a chatter sequence's accumulating impacts are always slow
            o = 2 * f - c
            hit, at = _graze_side(p, pattern, periodic, g, f, c, o if 0 <= o < m else None)
            if hit:
                graz[i], est[i] = True, at
                break
    return trans, graz, est


def grazing_transitions(ds: Any) -> Any:
    """Return the transitions of a sweep between neighbouring points, and which are grazing.

    The criterion is in the module docstring. Works on any dataset with
    the per-point variables of a sweep (``classification``, ``period_n``,
    ``n_impacts_per_period``, ``min_v_minus``, ``min_gap``, ``amplitude``, ``peak_speed``) over
    one or more swept dims; :func:`sweep` and :func:`sweep2d` add its result to theirs.

    Returns
    -------
    xarray.Dataset
        ``transition``, ``grazing_transition`` (bool) and ``grazing_parameter`` (float, NaN
        where not estimated), dims ``(*swept dims, 'axis')``, the coordinate ``axis`` naming the
        swept dims: the value at a point and axis refers to the interval between that point and
        its neighbour with the next larger value along that axis (False / NaN at the largest).

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> w = np.array([0.82, 0.825, 0.83, 0.835])
    >>> per_point = dict(
    ...     classification=["period-1"] * 4, period_n=[1] * 4,
    ...     n_impacts_per_period=[2.0, 2.0, 1.0, 1.0],
    ...     min_v_minus=[0.0039, 0.0039, 0.0089, 0.0087],
    ...     min_gap=[np.nan, np.nan, 3.8e-5, 8.3e-5],  # closing in linearly towards 0.826
    ...     amplitude=[0.0027] * 4, peak_speed=[0.009] * 4)
    >>> ds = xr.Dataset({k: ("omega_ratio", v) for k, v in per_point.items()},
    ...                 coords={"omega_ratio": w})
    >>> marks = grazing_transitions(ds)
    >>> marks.grazing_transition.sel(axis="omega_ratio").values
    array([False,  True, False, False])
    >>> round(float(marks.grazing_parameter.sel(axis="omega_ratio")[1]), 4)
    0.8258
    """
    import xarray as xr

    cls_da = ds["classification"]
    dims = tuple(cls_da.dims)
    shape = tuple(cls_da.shape)
    cls = np.asarray(cls_da.values, dtype=object).astype(str)

    def values(name: str) -> np.ndarray:
        return np.asarray(ds[name].transpose(*dims).values)

    per_period = values("n_impacts_per_period").astype(float)
    period_n = values("period_n").astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g_f = values("min_gap").astype(float) / values("amplitude").astype(float)
        g_m = (values("min_v_minus").astype(float) / values("peak_speed").astype(float)) ** 2
    g_f = np.where(np.isfinite(g_f), g_f, np.nan)
    g_m = np.where(np.isfinite(g_m), g_m, np.nan)
    trans = np.zeros(shape + (len(dims),), dtype=bool)
    graz = np.zeros(shape + (len(dims),), dtype=bool)
    est = np.full(shape + (len(dims),), np.nan)
    for a, name in enumerate(dims):
        coord = np.asarray(ds[name].values, dtype=float)
        order = np.argsort(coord, kind="stable")
        p = coord[order].tolist()
        for rest in np.ndindex(*(shape[:a] + shape[a + 1 :])):
            idx = [rest[:a] + (int(k),) + rest[a:] for k in order]
            line_cls = [cls[i] for i in idx]
            pattern = [_pattern(cls[i], period_n[i], per_period[i]) for i in idx]
            t, g, e = _line_marks(
                p,
                line_cls,
                pattern,
                [per_period[i] for i in idx],
                [float(g_f[i]) for i in idx],
                [float(g_m[i]) for i in idx],
            )
            for k, i in enumerate(idx):
                trans[i + (a,)], graz[i + (a,)], est[i + (a,)] = t[k], g[k], e[k]
    grid = dims + ("axis",)
    axis = np.empty(len(dims), dtype=object)
    axis[:] = list(dims)
    return xr.Dataset(
        {
            "transition": (
                grid,
                trans,
                {
                    "long_name": "the impact pattern changes between this point and the next "
                    "larger value along axis",
                },
            ),
            "grazing_transition": (
                grid,
                graz,
                {
                    "long_name": "a grazing explains the transition to the next larger value "
                    "along axis",
                    "grazing_spacings": GRAZING_SPACINGS,
                    "grazing_measure": GRAZING_MEASURE,
                },
            ),
            "grazing_parameter": (
                grid,
                est,
                {
                    "long_name": "estimated parameter value of the grazing (the axis' "
                    "parameter; NaN: none or not estimated)",
                },
            ),
        },
        coords={"axis": ("axis", axis)},
    )
