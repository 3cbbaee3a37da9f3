"""Design of the delay loop: the paper's analytic choice (eq. 8) and the exact stability chart.

On a T-periodic orbit the loop vanishes, so the orbit is the same for every (p, q); only its
stability changes. :func:`stability_chart` evaluates the exact asymptotic contraction per period
(:func:`~vibroimpact.analysis.delayed.delayed_spectrum`) over a grid of gains, and
:func:`optimal_loop` refines the best grid point by Nelder-Mead.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import minimize

from ..errors import ParameterError, check_int, check_real
from ..serialize import provenance, rebuild_model
from .delayed import delayed_spectrum
from .orbit_io import orbit_variables, orbits_from_dataset
from .orbits import PeriodicOrbit, find_periodic_orbit

if TYPE_CHECKING:
    from ..models import Model, OneDOF, TwoDOF

__all__ = [
    "StabilityChart",
    "LoopDesign",
    "stability_chart",
    "optimal_loop",
    "paper_loop_coefficients",
    "contraction_rate",
    "rate_with_error",
    "design_loop",
    "LoopOptimum",
    "load_chart",
    "CHART_FORMAT",
    "MIN_BUDGET",
]

#: The ``format`` attribute of stability-chart files.
CHART_FORMAT = "vibroimpact.chart"
_CHART_FORMAT_VERSION = 1


def _orbit_with_gains(model, orbit: PeriodicOrbit, p: float, q: float) -> PeriodicOrbit:
    sysm = model.replace(p=float(p), q=float(q)).system()
    return dataclasses.replace(orbit, system=sysm)


def contraction_rate(
    model: Model,
    p: float,
    q: float,
    orbit: PeriodicOrbit | None = None,
    N: int = 12,
    n_iter: int = 800,
) -> float:
    """Exact asymptotic contraction per period of the orbit under the loop (p, q)."""
    orbit = orbit or find_periodic_orbit(model)
    return delayed_spectrum(_orbit_with_gains(model, orbit, p, q), N=N, n_iter=n_iter).rate


def rate_with_error(
    model: Model,
    p: float,
    q: float,
    orbit: PeriodicOrbit | None = None,
    N: int = 12,
    n_iter: int = 800,
) -> tuple[float, float]:
    """:func:`contraction_rate` and its estimated error (``DelayedSpectrum.rate_error``).

    Returns
    -------
    rate, rate_error : float
    """
    orbit = orbit or find_periodic_orbit(model)
    ds = delayed_spectrum(_orbit_with_gains(model, orbit, p, q), N=N, n_iter=n_iter)
    return ds.rate, ds.rate_error


@dataclass(frozen=True)
class StabilityChart:
    """Contraction per period over a grid of loop gains.

    Attributes
    ----------
    p, q : ndarray, shape (n_p,), (n_q,)
        The grid of loop gains.
    rate : ndarray, shape (n_p, n_q)
        Asymptotic contraction per period of the piecewise-linear map (< 1: stable).
    radius_A, radius_B : ndarray, shape (n_p, n_q)
        Spectral radii of its two linear pieces.
    orbit : PeriodicOrbit
        The orbit (the same for every gain: the loop vanishes on it).
    model : OneDOF or TwoDOF
        The model whose gains are replaced by each grid point.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> chart = stability_chart(vi.preset("paper-1dof"), [0.0], [-0.05, 0.0])
    >>> [round(float(r), 3) for r in chart.rate[0]]
    [0.543, 0.636]
    """

    p: np.ndarray
    q: np.ndarray
    rate: np.ndarray
    radius_A: np.ndarray
    radius_B: np.ndarray
    orbit: PeriodicOrbit
    model: Model | None

    def best(self) -> tuple[float, float, float]:
        """(p, q, rate) of the grid point with the smallest rate."""
        i, j = np.unravel_index(np.argmin(self.rate), self.rate.shape)
        return float(self.p[i]), float(self.q[j]), float(self.rate[i, j])

    def to_dataset(self) -> Any:
        """Return the chart as an :class:`xarray.Dataset` (dims p, q).

        With its orbit in full (``orbit_*`` variables) and the provenance of the model in the
        attributes.
        """
        import xarray as xr

        return xr.Dataset(
            {
                "rate": (("p", "q"), self.rate),
                "radius_A": (("p", "q"), self.radius_A),
                "radius_B": (("p", "q"), self.radius_B),
                **orbit_variables([self.orbit], "orbit", "orbit_"),
            },
            coords={"p": self.p, "q": self.q},
            attrs={
                **provenance(CHART_FORMAT, _CHART_FORMAT_VERSION, self.model),
                "quantity": "asymptotic contraction per period of the delayed hybrid system",
            },
        )

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` to a NetCDF file, atomically; see :func:`load_chart`.

        Parameters
        ----------
        path : str or path-like
            Must end in ``.nc``.

        Returns
        -------
        Path
            The file written.
        """
        from ..files import atomic_path

        path = Path(path)
        if path.suffix.lower() != ".nc":
            raise ParameterError("path", str(path), "must end in .nc")
        ds = self.to_dataset()
        enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=enc)
        return path


def load_chart(path: str | os.PathLike) -> StabilityChart:
    """Read a :class:`StabilityChart` written by :meth:`StabilityChart.save`, every field.

    Parameters
    ----------
    path : str or path-like
        A file of format "vibroimpact.chart".

    Returns
    -------
    StabilityChart
        With its model rebuilt from the file's provenance and its orbit as it was saved.

    Raises
    ------
    ParameterError
        If the file is not a chart file or was written by a newer format version.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("path", str(path), f"not a readable NetCDF file ({exc})") from exc
    a = ds.attrs
    if a.get("format") != CHART_FORMAT:
        raise ParameterError("path", str(path), "not a vibroimpact stability chart file")
    if int(a.get("format_version", 0)) > _CHART_FORMAT_VERSION:
        raise ParameterError(
            "path", str(path), f"format version {a['format_version']} is newer than this reader"
        )
    model = rebuild_model(a)
    (orbit,) = orbits_from_dataset(ds, "orbit_", [model.system()])  # type: ignore[union-attr]
    return StabilityChart(
        p=np.array(ds["p"].values, float),
        q=np.array(ds["q"].values, float),
        rate=np.array(ds["rate"].values, float),
        radius_A=np.array(ds["radius_A"].values, float),
        radius_B=np.array(ds["radius_B"].values, float),
        orbit=orbit,
        model=model,
    )


def stability_chart(
    model: Model,
    p_values: Sequence[float] | np.ndarray,
    q_values: Sequence[float] | np.ndarray,
    *,
    N: int = 12,
    n_iter: int = 800,
    progress: Callable[[int, int], None] | None = None,
) -> StabilityChart:
    """The exact contraction per period over the grid ``p_values`` x ``q_values``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        Its loop gains are replaced by each grid point.
    N : int
        Chebyshev degree per flight of the delayed spectrum (12 converges the dominant
        multipliers of the paper's cases to ~1e-8).
    n_iter : int
        Periods of the piecewise-linear iteration for the rate (its error, typically 1e-7 to
        1e-5 at 800, is ``DelayedSpectrum.rate_error``; :func:`rate_with_error` returns it).
    progress : callable(done, total), optional
    """
    p = np.asarray(p_values, dtype=float).ravel()
    q = np.asarray(q_values, dtype=float).ravel()
    if p.size == 0 or q.size == 0:
        raise ParameterError("p_values/q_values", (p.size, q.size), "must not be empty")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ParameterError("p_values/q_values", "non-finite", "must be finite numbers")
    orbit = find_periodic_orbit(model)
    rate = np.empty((p.size, q.size))
    ra = np.empty_like(rate)
    rb = np.empty_like(rate)
    total = p.size * q.size
    for i, pi in enumerate(p):
        for j, qj in enumerate(q):
            ds = delayed_spectrum(_orbit_with_gains(model, orbit, pi, qj), N=N, n_iter=n_iter)
            rate[i, j], ra[i, j], rb[i, j] = ds.rate, ds.radius["A"], ds.radius["B"]
            if progress is not None:
                progress(i * q.size + j + 1, total)
    return StabilityChart(p, q, rate, ra, rb, orbit, model)


@dataclass(frozen=True)
class LoopDesign:
    """The loop gains that minimise the contraction per period (locally, from a grid point).

    Attributes
    ----------
    p, q : float
        The gains found.
    rate : float
        The contraction per period there.
    rate_without_loop : float
        The contraction per period with p = q = 0.
    on_edge : str
        '' when (p, q) is inside the searched ranges, else the edges it lies on ('q_min',
        ...): then it is the optimum of the range, not of the loop (:func:`design_loop`
        extends the range).
    rate_error : float
        The estimated error of ``rate`` (``DelayedSpectrum.rate_error``).
    """

    p: float
    q: float
    rate: float
    rate_without_loop: float
    on_edge: str = ""
    rate_error: float = math.nan


def optimal_loop(
    model: Model,
    chart: StabilityChart | None = None,
    *,
    p_range: tuple[float, float] = (-1.0, 1.0),
    q_range: tuple[float, float] = (-0.1, 0.1),
    N: int = 12,
) -> LoopDesign:
    """Minimise the exact contraction per period over (p, q), from the chart's best point.

    The search is kept inside the chart's (or the given) ranges; ``on_edge`` says when the
    result lies on their edge (use :func:`design_loop` to extend them).
    """
    if chart is None:
        chart = stability_chart(model, np.linspace(*p_range, 9), np.linspace(*q_range, 9), N=N)
    p_lo, p_hi = float(chart.p.min()), float(chart.p.max())
    q_lo, q_hi = float(chart.q.min()), float(chart.q.max())
    orbit = chart.orbit
    p0, q0, _ = chart.best()

    def f(z):
        pz, qz = float(np.clip(z[0], p_lo, p_hi)), float(np.clip(z[1], q_lo, q_hi))
        return contraction_rate(model, pz, qz, orbit, N=N, n_iter=1500)

    scale = np.array([max(p_hi - p_lo, 1e-12), max(q_hi - q_lo, 1e-12)]) / 20
    simplex = np.array([[p0, q0], [p0 + scale[0], q0], [p0, q0 + scale[1]]])
    res = minimize(
        f,
        [p0, q0],
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "xatol": 1e-5, "fatol": 1e-6, "maxiter": 200},
    )
    p_opt = float(np.clip(res.x[0], p_lo, p_hi))
    q_opt = float(np.clip(res.x[1], q_lo, q_hi))
    rate, err = rate_with_error(model, p_opt, q_opt, orbit, N=N, n_iter=1500)
    return LoopDesign(
        p=p_opt,
        q=q_opt,
        rate=rate,
        rate_without_loop=contraction_rate(model, 0.0, 0.0, orbit, N=N, n_iter=1500),
        on_edge=_on_edge(p_opt, q_opt, (p_lo, p_hi), (q_lo, q_hi)),
        rate_error=err,
    )


def _on_edge(p: float, q: float, p_range: tuple, q_range: tuple) -> str:
    """The edges of the ranges that (p, q) lies on, comma-separated ('' if inside)."""
    (p_lo, p_hi), (q_lo, q_hi) = p_range, q_range
    tol_p = 1e-9 * max(1.0, p_hi - p_lo)
    tol_q = 1e-9 * max(1.0, q_hi - q_lo)
    hits = (
        ("p_min", p_hi > p_lo and abs(p - p_lo) < tol_p),
        ("p_max", p_hi > p_lo and abs(p - p_hi) < tol_p),
        ("q_min", q_hi > q_lo and abs(q - q_lo) < tol_q),
        ("q_max", q_hi > q_lo and abs(q - q_hi) < tol_q),
    )
    return ",".join(name for name, hit in hits if hit)


def paper_loop_coefficients(
    model: OneDOF, h_e: float, alpha_e: float | None = None
) -> dict[str, float]:
    """The (p, q) that the equivalent linearisation (eq. 8) recommends for a target h_e.

    Eq. (8) is linear in (S, Q)::

        h_e     = -(1/2) [S/alpha sin(alpha T) - c + Q (1 - cos(alpha T))]
        alpha_e = alpha + (1/2) [S/alpha (cos(alpha T) - 1) + Q sin(alpha T)]

    With ``alpha_e`` (default: alpha, the frequency kept) it is solved for S, Q, and
    p = S m / k2, q = Q m / k2 (eq. 1). A larger h_e means a faster decay in the paper's
    approximation (stabilisation), a smaller one destabilisation. The paper's prediction of
    the resulting stability is an approximation: check it with :func:`contraction_rate`.

    Returns
    -------
    dict with p, q, S, Q and the condition number of the 2x2 system.
    """
    h_e = check_real("h_e", h_e)
    a, c, T = model.alpha, model.c, model.T
    alpha_e = a if alpha_e is None else check_real("alpha_e", alpha_e, gt=0.0)
    aT = a * T
    Amat = np.array(
        [
            [-math.sin(aT) / (2 * a), -(1 - math.cos(aT)) / 2],
            [(math.cos(aT) - 1) / (2 * a), math.sin(aT) / 2],
        ]
    )
    rhs = np.array([h_e - c / 2, alpha_e - a])
    cond = float(np.linalg.cond(Amat))
    if not math.isfinite(cond) or cond > 1e12:
        raise ParameterError("T", T, "alpha T is a multiple of 2 pi: eq. (8) cannot set S, Q")
    S, Q = np.linalg.solve(Amat, rhs)
    return {
        "p": S * model.m / model.k2,
        "q": Q * model.m / model.k2,
        "S": float(S),
        "Q": float(Q),
        "condition": cond,
    }


@dataclass(frozen=True)
class LoopOptimum:
    """The optimum of the loop found by :func:`design_loop` (all plain values: JSON-ready).

    Attributes
    ----------
    p, q : float
        The optimal gains [N/m], [Ns/m].
    rate, rate_error : float
        The contraction per period there and its estimated error.
    digits : int
        Decimals of ``rate`` its error supports (``summary`` prints that many).
    p_range, q_range : (float, float)
        The ranges finally searched (wider than asked when the best point was on an edge).
    extended : tuple of str
        The edges moved, in order ('q_min', 'p_max', ...); empty if none was needed.
    on_edge : str
        '' when the optimum is inside the searched ranges; else which edge it lies on after
        the allowed extensions: it is then the optimum of the range, not of the loop.
    best_grid : dict
        p, q, rate of the best point of the final chart.
    rate_without_loop, rate_without_loop_error : float
        At p = q = 0.
    model_point : dict
        p, q, rate, rate_error at the model's own gains.
    paper_point : dict or None
        The same at the paper's gains (:func:`vibroimpact.plot.paper_point`), for its cases.
    settling_time : dict or None
        From rest, per DOF (None: not settled by ``t_end``): 'optimum', 'model', 'paper'
        (when a paper point exists), with 'mu' and 't_end'.
    chart : StabilityChart
        The final chart.
    evaluations : int
        Rates evaluated by the refinement (the chart's points not counted).
    """

    p: float
    q: float
    rate: float
    rate_error: float
    digits: int
    p_range: tuple[float, float]
    q_range: tuple[float, float]
    extended: tuple[str, ...]
    on_edge: str
    best_grid: dict
    rate_without_loop: float
    rate_without_loop_error: float
    model_point: dict
    paper_point: dict | None
    settling_time: dict | None
    chart: StabilityChart
    evaluations: int = 0

    def to_dict(self) -> dict[str, Any]:
        """All fields but the chart, as plain JSON values."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.pop("chart")
        out["p_range"], out["q_range"] = list(self.p_range), list(self.q_range)
        out["extended"] = list(self.extended)
        return out

    def summary(self) -> str:
        """One line: the optimum with the digits its error supports, and where it lies."""
        d = self.digits
        where = f"; ON THE EDGE {self.on_edge} of the searched range" if self.on_edge else ""
        return (
            f"optimum p = {self.p:.4g} N/m, q = {self.q:.4g} Ns/m: rate {self.rate:.{d}f} "
            f"+- {self.rate_error:.1g} per period{where}"
        )


def _digits(err: float) -> int:
    """Decimals that an absolute error ``err`` supports (at least 1, at most 12)."""
    if not math.isfinite(err) or err <= 0.0:
        return 12
    return int(min(12, max(1, math.floor(-math.log10(2.0 * err)))))


def _edges(chart: StabilityChart, i: int, j: int) -> list[str]:
    out = []
    if chart.p.size > 1 and i == 0:
        out.append("p_min")
    if chart.p.size > 1 and i == chart.p.size - 1:
        out.append("p_max")
    if chart.q.size > 1 and j == 0:
        out.append("q_min")
    if chart.q.size > 1 and j == chart.q.size - 1:
        out.append("q_max")
    return out


def _extend(lo: float, hi: float, n: int, side: str) -> tuple[float, float, int]:
    """Move one edge out by half the span, keeping the grid spacing."""
    span = hi - lo
    step = span / max(n - 1, 1)
    add = max(1, int(round(0.5 * span / step)))
    if side == "min":
        return lo - add * step, hi, n + add
    return lo, hi + add * step, n + add


def _search_box(chart: StabilityChart, n_starts: int) -> tuple[float, float, float, float]:
    """The bounding box of the best ``n_starts`` cells of ``chart``, one cell out, in range."""
    dp = (chart.p.max() - chart.p.min()) / max(chart.p.size - 1, 1)
    dq = (chart.q.max() - chart.q.min()) / max(chart.q.size - 1, 1)
    flat = np.argsort(chart.rate, axis=None)[:n_starts]
    ii, jj = np.unravel_index(flat, chart.rate.shape)
    ps, qs = chart.p[ii], chart.q[jj]
    return (
        float(max(ps.min() - dp, chart.p.min())),
        float(min(ps.max() + dp, chart.p.max())),
        float(max(qs.min() - dq, chart.q.min())),
        float(min(qs.max() + dq, chart.q.max())),
    )


#: The differential evolution's population (popsize 15 per parameter, two parameters), the
#: final comparisons of the search's results, and the smallest evaluation budget: one
#: generation and a Nelder-Mead simplex.
_POPULATION = 30
_FINAL = 2
MIN_BUDGET = _POPULATION + 3 + _FINAL


def _refine(
    model: Model,
    chart: StabilityChart,
    N: int,
    n_iter: int,
    n_starts: int,
    seed: int,
    budget: int | None = None,
) -> tuple[float, float, float, int]:
    """Differential evolution over the best cells' neighbourhood, then Nelder-Mead.

    The rate has narrow kinked valleys (where the switching of the two pieces of the delayed
    map locks into a pattern; ~0.002 N/m wide on the paper's case) with a rough floor of
    local minima, where grid refinement and local searches stall on the first valley they
    meet. Differential evolution (a population of 30 over the bounding box of the best
    ``n_starts`` cells, one cell out, seeded with the best grid node) crosses them with no
    gradient, to an absolute spread of 1e-4 of the objective, and Nelder-Mead polishes its
    result. The objective is the rate the estimator vouches for, ``rate + rate_error`` (the
    iteration's part of the error, free with the rate): where the iteration has not converged
    (an error ~1e-2 in places of the paper's case) a low estimate must not win. Returns (p, q,
    rate, evaluations).

    ``budget`` (>= :data:`MIN_BUDGET`) caps the evaluations of the rate: the differential
    evolution runs the generations of its population of 30 that fit in it (after its first
    one), Nelder-Mead gets what they leave, less the two final comparisons.
    """
    from scipy.optimize import differential_evolution

    box = _search_box(chart, n_starts)
    p_lo, p_hi, q_lo, q_hi = box
    calls = [0]

    def rate(z):
        calls[0] += 1
        pz, qz = float(np.clip(z[0], p_lo, p_hi)), float(np.clip(z[1], q_lo, q_hi))
        orb = _orbit_with_gains(model, chart.orbit, pz, qz)
        ds = delayed_spectrum(orb, N=N, n_iter=n_iter, estimate_error=False)
        return ds.rate + ds.rate_error

    bp, bq, _ = chart.best()
    maxiter = 200 if budget is None else min(200, (budget - _FINAL) // _POPULATION - 1)
    found = differential_evolution(
        rate,
        [(p_lo, p_hi), (q_lo, q_hi)],
        x0=[bp, bq],
        popsize=_POPULATION // 2,
        maxiter=maxiter,
        tol=0.0,
        atol=1e-4,
        init="sobol",
        seed=seed,
        polish=False,
    )
    x = np.clip(found.x, [p_lo, q_lo], [p_hi, q_hi])
    h = np.array([1e-3 * (p_hi - p_lo), 1e-3 * (q_hi - q_lo)])
    res = minimize(
        rate,
        x,
        method="Nelder-Mead",
        options={
            "initial_simplex": np.array([x, x + [h[0], 0.0], x + [0.0, h[1]]]),
            "xatol": 1e-6 * h.min(),
            "fatol": 1e-7,
            "maxiter": 300,
            **({} if budget is None else {"maxfev": budget - _FINAL - calls[0]}),
        },
    )
    candidates = [
        (float(res.fun), *np.clip(res.x, [p_lo, q_lo], [p_hi, q_hi]).tolist()),
        (rate(x), float(x[0]), float(x[1])),
        (rate((bp, bq)), bp, bq),
    ]
    best = min(candidates)
    return best[1], best[2], best[0], calls[0]


def _settling_from_rest(model: Any, points: dict, t_end: float) -> dict:
    from ..simulation import simulate

    out: dict[str, Any] = {"mu": float(model.mu), "t_end": float(t_end)}
    for key, (p, q) in points.items():
        tr = simulate(model.replace(p=float(p), q=float(q)), t_end)
        out[key] = [None if v is None else float(v) for v in tr.settling_time().per_dof]
    return out


def design_loop(
    model: OneDOF | TwoDOF,
    p_range: tuple[float, float] = (-1.0, 1.0),
    q_range: tuple[float, float] = (-0.1, 0.1),
    n: int | tuple[int, int] = 15,
    *,
    extend: bool = True,
    max_extensions: int = 8,
    n_starts: int = 3,
    seed: int = 0,
    N: int = 12,
    n_iter: int = 1500,
    settling: bool = True,
    t_end: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    budget: int | None = None,
) -> LoopOptimum:
    """The optimum of the loop, not of the grid: extend the range while the best is on an edge.

    A stability chart over ``p_range`` x ``q_range`` (``n`` points per axis); while its best
    point lies on an edge of the range (and ``extend``), that edge moves out by half the span
    at the same spacing (at most ``max_extensions`` times; ``on_edge`` says so when the best
    is still there). The rate over (p, q) is kinked (the two pieces of the delayed map switch)
    with narrow valleys whose floor holds many local minima, so the neighbourhood of the best
    ``n_starts`` cells is searched globally by differential evolution and its result polished
    by Nelder-Mead (on the paper's 1-DOF case: ~2200 rate evaluations, ~34 s of CPU time).

    Parameters
    ----------
    model : OneDOF or TwoDOF
    p_range, q_range : (float, float)
        The starting ranges [N/m], [Ns/m].
    n : int or (int, int)
        Grid points per axis of the starting chart.
    extend : bool
        Move an edge out when the best point is on it.
    max_extensions : int
    n_starts : int
        The best cells of the (final) chart whose bounding box, one cell out, the global
        search covers.
    seed : int
        Of the differential evolution (the result is reproducible for a given seed).
    N, n_iter : int
        Chebyshev degree and iterations of each rate (see :func:`delayed_spectrum`).
    settling : bool
        Also simulate from rest at the optimum, the model's and the paper's gains.
    t_end : float, optional
        End of those runs (default 60 delays).
    progress : callable(done, total), optional
        Called per chart point.
    budget : int, optional
        The most rate evaluations of the global search and its polish (``evaluations``),
        >= :data:`MIN_BUDGET` (35); default: the differential evolution's 200 generations and
        Nelder-Mead's 300 iterations, unless they converge before (~2200 on the paper's case).
        A small budget gives a rougher optimum, quickly (e.g. for a first look or a test).

    Returns
    -------
    LoopOptimum
    """
    from ..plot import paper_point

    if budget is not None:
        budget = check_int("budget", budget, ge=MIN_BUDGET)
    n_p, n_q = (int(n[0]), int(n[1])) if isinstance(n, tuple) else (int(n), int(n))
    if n_p < 2 or n_q < 2:
        raise ParameterError("n", n, "must be at least 2 points per axis")
    p_lo, p_hi = (float(v) for v in p_range)
    q_lo, q_hi = (float(v) for v in q_range)
    if not (p_lo < p_hi and q_lo < q_hi):
        raise ParameterError("p_range/q_range", (p_range, q_range), "must be (low, high) pairs")
    extended: list[str] = []
    while True:
        chart = stability_chart(
            model,
            np.linspace(p_lo, p_hi, n_p),
            np.linspace(q_lo, q_hi, n_q),
            N=N,
            progress=progress,
        )
        i, j = np.unravel_index(np.argmin(chart.rate), chart.rate.shape)
        edges = _edges(chart, int(i), int(j))
        if not edges or not extend or len(extended) >= max_extensions:
            break
        for e in edges:
            if e.startswith("p"):
                p_lo, p_hi, n_p = _extend(p_lo, p_hi, n_p, e[2:])
            else:
                q_lo, q_hi, n_q = _extend(q_lo, q_hi, n_q, e[2:])
            extended.append(e)
    p_opt, q_opt, _, evaluations = _refine(model, chart, N, n_iter, n_starts, seed, budget)
    rate, err = rate_with_error(model, p_opt, q_opt, chart.orbit, N=N, n_iter=n_iter)
    on_edge = _on_edge(p_opt, q_opt, (p_lo, p_hi), (q_lo, q_hi))
    r0, e0 = rate_with_error(model, 0.0, 0.0, chart.orbit, N=N, n_iter=n_iter)
    rm, em = rate_with_error(model, model.p, model.q, chart.orbit, N=N, n_iter=n_iter)
    at = paper_point(model)
    paper = None
    if at is not None:
        rp, ep = rate_with_error(model, at[0], at[1], chart.orbit, N=N, n_iter=n_iter)
        paper = {"p": at[0], "q": at[1], "rate": rp, "rate_error": ep}
    st = None
    if settling:
        pts = {"optimum": (p_opt, q_opt), "model": (model.p, model.q)}
        if at is not None:
            pts["paper"] = at
        st = _settling_from_rest(model, pts, 60 * model.T if t_end is None else float(t_end))
    bp, bq, br = chart.best()
    return LoopOptimum(
        p=p_opt,
        q=q_opt,
        rate=rate,
        rate_error=err,
        digits=_digits(err),
        p_range=(p_lo, p_hi),
        q_range=(q_lo, q_hi),
        extended=tuple(extended),
        on_edge=on_edge,
        best_grid={"p": bp, "q": bq, "rate": br},
        rate_without_loop=r0,
        rate_without_loop_error=e0,
        model_point={"p": float(model.p), "q": float(model.q), "rate": rm, "rate_error": em},
        paper_point=paper,
        settling_time=st,
        chart=chart,
        evaluations=evaluations,
    )
