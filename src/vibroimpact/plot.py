"""Figures of a finished run. Compute, then plot: nothing here integrates or analyses.

Each figure function takes ``ax=None`` and returns what it drew (a list of artists). With
``ax=None`` a new :class:`matplotlib.figure.Figure` is made that is not registered with pyplot,
so nothing is shown and no global state changes (get it from ``artists[0].figure``). Works
with any backend, including Agg; no style is changed.

The curves are sampled on a uniform grid (``n_per_period`` points per excitation period) plus
every step boundary, and at each impact on both sides (the left and the right limit), so the
velocity's jumps are drawn as sharp vertical corners, not smeared over a sample spacing.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["time_history", "phase_plane", "transient", "overview", "save_figure"]


def _new_axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure().add_subplot()


def _window(traj, t_range: Sequence[float] | None) -> tuple[float, float]:
    if t_range is None:
        return float(traj.t_start), float(traj.t_end)
    from .errors import ParameterError

    try:
        a, b = (float(v) for v in t_range)
    except (TypeError, ValueError) as exc:
        raise ParameterError("t_range", t_range, "must be a pair (t_from, t_to)") from exc
    a, b = max(a, float(traj.t_start)), min(b, float(traj.t_end))
    if not a < b:
        raise ParameterError(
            "t_range", t_range, f"must overlap the run [{traj.t_start:g}, {traj.t_end:g}]"
        )
    return a, b


def dense_samples(
    traj: Any, t_range: Sequence[float] | None = None, n_per_period: int = 200
) -> tuple[np.ndarray, np.ndarray]:
    """Times and states for drawing: shapes (m,) and (m, 2 n_dof).

    The uniform grid of ``traj.sample(n_per_period)`` and the step boundaries within
    ``t_range``, with each impact time twice: first its left limit, then its right limit.
    """
    a, b = _window(traj, t_range)
    grid = traj.sample(n_per_period)
    bounds = traj.t
    imp = np.asarray(traj.impacts.t, dtype=float)
    imp = imp[(imp >= a) & (imp <= b)]
    t = np.concatenate([grid, bounds, [a, b]])
    t = t[(t >= a) & (t <= b)]
    t = np.unique(t)
    # drop the points that coincide with an impact; they come back as left/right pairs
    if imp.size:
        t = t[~np.isin(t, imp)]
    n2 = 2 * traj.n_dof
    y = np.atleast_2d(traj.state(t)).reshape(-1, n2) if t.size else np.empty((0, n2))
    if not imp.size:
        return t, y
    imp = np.unique(imp)
    yl = np.atleast_2d(traj.state(imp, side="left")).reshape(-1, n2)
    yr = np.atleast_2d(traj.state(imp, side="right")).reshape(-1, n2)
    t_all = np.concatenate([t, imp, imp])
    y_all = np.concatenate([y, yl, yr])
    # at equal times the left limit comes first (key 0), then the right one (key 1)
    key = np.concatenate([np.zeros(t.size), np.zeros(imp.size), np.ones(imp.size)])
    order = np.lexsort((key, t_all))
    return t_all[order], y_all[order]


def _dofs(traj, dof) -> list[int]:
    from .errors import ParameterError

    n = traj.n_dof
    dofs = list(range(n)) if dof is None else ([dof] if np.ndim(dof) == 0 else list(dof))
    for d in dofs:
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 0 <= d < n:
            raise ParameterError("dof", dof, f"must be an index 0 .. {n - 1} (or None for all)")
    return [int(d) for d in dofs]


def _stop_positions(traj, d: int) -> list[float]:
    return [float(s.position) for s in traj.system.stops if s.dof == d]


def time_history(
    traj: Any,
    ax: Any = None,
    dof: int | Sequence[int] | None = None,
    t_range: Sequence[float] | None = None,
    n_per_period: int = 200,
) -> list[Any]:
    """Displacements x_i(t) against t, with the stop positions as dashed lines.

    Parameters
    ----------
    traj : Trajectory
    ax : matplotlib Axes, optional
    dof : int or sequence of int, optional
        Which DOFs (default all).
    t_range : (float, float), optional
        The time window (default the whole run).

    Returns
    -------
    list of Line2D
        The curves, then the stop lines.
    """
    ax = _new_axes(ax)
    dofs = _dofs(traj, dof)
    t, y = dense_samples(traj, t_range, n_per_period)
    names = traj.system.names
    drawn = []
    for d in dofs:
        (line,) = ax.plot(t, y[:, d], label=names[d])
        drawn.append(line)
    for d, line in zip(dofs, list(drawn), strict=True):
        for s in _stop_positions(traj, d):
            drawn.append(
                ax.axhline(s, linestyle="--", linewidth=0.8, color=line.get_color(), label=None)
            )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m]")
    if len(dofs) > 1:
        ax.legend(handles=drawn[: len(dofs)])
    return drawn


def phase_plane(
    traj: Any,
    ax: Any = None,
    dof: int = 0,
    t_range: Sequence[float] | None = None,
    n_per_period: int = 200,
) -> list[Any]:
    """The velocity x_i'(t) against x_i(t) for one DOF, with the stop as a dashed line.

    At each impact the velocity jumps from v- to v+ at the stop: the jump is drawn as a straight
    vertical segment.

    Returns
    -------
    list of Line2D
        The curve, then the stop lines.
    """
    ax = _new_axes(ax)
    (d,) = _dofs(traj, dof)
    n = traj.n_dof
    _, y = dense_samples(traj, t_range, n_per_period)
    name = traj.system.names[d]
    (line,) = ax.plot(y[:, d], y[:, n + d], label=name)
    drawn = [line]
    for s in _stop_positions(traj, d):
        drawn.append(ax.axvline(s, linestyle="--", linewidth=0.8, color="0.4"))
    ax.set_xlabel(f"{name} [m]")
    ax.set_ylabel(f"{name}' [m/s]")
    return drawn


def transient(
    traj: Any,
    ax: Any = None,
    dof: int | Sequence[int] | None = None,
    mu: float | None = None,
    t_range: Sequence[float] | None = None,
    n_per_period: int = 200,
) -> list[Any]:
    """|x_i(t) - x_i(t - T)| on a log scale, the settling threshold mu, the loop's on-intervals.

    This is the paper's measure of how far the motion is from T-periodic (figs. 3 and 8): the
    settling time is when it falls below mu for good.

    Parameters
    ----------
    mu : float, optional
        Threshold drawn as a horizontal line (default the model's ``mu``; none if the run has no
        model and no ``mu`` is given).

    Returns
    -------
    list of Artist
        The curves (Line2D), the mu line (Line2D) and the shaded loop intervals (patches).
    """
    ax = _new_axes(ax)
    dofs = _dofs(traj, dof)
    a, b = _window(traj, t_range)
    t, _ = dense_samples(traj, (a, b), n_per_period)
    t = np.unique(t)
    e = np.abs(np.atleast_2d(traj.delay_difference(t)).reshape(t.size, traj.n_dof))
    e = np.where(e > 0, e, np.nan)  # log scale: exact zeros (e.g. before the first motion)
    names = traj.system.names
    drawn: list[Any] = []
    for d in dofs:
        (line,) = ax.plot(t, e[:, d], label=f"|{names[d]}(t) - {names[d]}(t-T)|")
        drawn.append(line)
    ax.set_yscale("log")
    if mu is None:
        mu = getattr(traj.model, "mu", None)
    if mu is not None:
        drawn.append(
            ax.axhline(float(mu), color="k", linestyle=":", linewidth=1.0, label=f"mu = {mu:g}")
        )
    label = "loop on"
    for lo, hi in np.asarray(traj.loop_intervals, dtype=float).reshape(-1, 2):
        lo, hi = max(lo, a), min(hi, b)
        if hi > lo:
            span = ax.axvspan(lo, hi, color="tab:green", alpha=0.12, linewidth=0, label=label)
            drawn.append(span)
            label = "_nolegend_"
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|x(t) - x(t-T)| [m]")
    ax.legend(handles=[h for h in drawn if h.get_label() and not h.get_label().startswith("_")])
    return drawn


def overview(traj: Any, fig: Any = None, n_per_period: int = 200) -> Any:
    """A 3-panel figure: time history, phase plane (of the DOF with a stop), transient.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(12, 3.8), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3)
    time_history(traj, ax=ax1, n_per_period=n_per_period)
    stop_dofs = [s.dof for s in traj.system.stops]
    phase_plane(traj, ax=ax2, dof=stop_dofs[0] if stop_dofs else 0, n_per_period=n_per_period)
    transient(traj, ax=ax3, n_per_period=n_per_period)
    ax1.set_title("time history")
    ax2.set_title("phase plane")
    ax3.set_title("distance from T-periodic")
    return fig


def save_figure(fig: Any, path: str | os.PathLike, **kwargs: Any) -> Path:
    """Write ``fig`` to ``path`` atomically (format from the suffix); returns the path."""
    from matplotlib.backend_bases import FigureCanvasBase

    from .errors import ParameterError
    from .files import atomic_path

    path = Path(path)
    fmt = kwargs.pop("format", None) or path.suffix[1:].lower()
    supported = FigureCanvasBase.get_supported_filetypes()
    if fmt not in supported:
        raise ParameterError(
            "plot",
            str(path),
            "unsupported figure type; use one of: " + ", ".join(sorted(supported)),
        )
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return path


# --- sweeps (:func:`vibroimpact.sweep`, :func:`vibroimpact.sweep2d`) -------------------------
_SWEEP_LABELS = {"v_minus": "v- [m/s]", "phase": "impact phase [rad]"}


def _sweep_dims(ds, var: str, n_dims: int, per_impact: bool) -> list[str]:
    from .errors import ParameterError

    if var not in ds.data_vars:
        raise ParameterError("var", var, "must be a variable of the sweep: " + ", ".join(ds))
    dims = [d for d in ds[var].dims if d != "impact"]
    if per_impact and "impact" not in ds[var].dims:
        raise ParameterError("var", var, "must be a per-impact variable (v_minus, phase, ...)")
    if len(dims) != n_dims:
        what = "a 1-D sweep (sweep)" if n_dims == 1 else "a 2-D sweep (sweep2d)"
        raise ParameterError("ds", tuple(dims), f"must be {what} for this figure")
    return dims


def bifurcation_diagram(
    ds: Any, ax: Any = None, var: str = "v_minus", mark: float | None = None
) -> list[Any]:
    """The kept impacts' ``var`` against the swept parameter: a bifurcation diagram.

    Parameters
    ----------
    ds : xarray.Dataset
        A 1-D sweep from :func:`vibroimpact.sweep`.
    ax : matplotlib Axes, optional
    var : str
        A per-impact variable: 'v_minus' (default) or 'phase'.
    mark : float, optional
        A parameter value drawn as a vertical dashed line (e.g. the paper's operating point).

    The sweep's grazing transitions (``grazing_transition``, see
    :func:`vibroimpact.sweep.grazing_transitions`) are drawn as red dashed vertical lines
    midway between the two neighbouring points, labelled once ('grazing transition'), with a
    legend.

    Returns
    -------
    list of Artist
        The scatter (PathCollection), then the mark line (Line2D) if any, then one line
        (Line2D) per grazing transition.
    """
    ax = _new_axes(ax)
    (name,) = _sweep_dims(ds, var, 1, per_impact=True)
    y = np.asarray(ds[var].transpose(name, "impact").values, dtype=float)
    x = np.broadcast_to(np.asarray(ds[name].values, dtype=float)[:, None], y.shape)
    ok = np.isfinite(y)
    drawn: list[Any] = [ax.scatter(x[ok], y[ok], s=4, c="C0", linewidths=0, label=var)]
    if mark is not None:
        drawn.append(
            ax.axvline(
                float(mark),
                color="k",
                linestyle="--",
                linewidth=0.8,
                label=f"{name} = {float(mark):g}",
            )
        )
    midpoints = _grazing_midpoints(ds, name)
    for k, xm in enumerate(midpoints):
        drawn.append(
            ax.axvline(
                xm,
                color="tab:red",
                linestyle="--",
                linewidth=0.8,
                label="grazing transition" if k == 0 else "_nolegend_",
            )
        )
    if midpoints:
        ax.legend(loc="best", fontsize="small")
    ax.set_xlabel(name)
    ax.set_ylabel(_SWEEP_LABELS.get(var, var))
    return drawn


def _next_larger(values: np.ndarray) -> np.ndarray:
    """For each value, the index of the next larger one (itself for the largest)."""
    order = np.argsort(values, kind="stable")
    nxt = np.arange(values.size)
    nxt[order[:-1]] = order[1:]
    return nxt


def _grazing_midpoints(ds, name: str) -> list[float]:
    """Midpoints of the grazing transitions of a 1-D sweep along ``name`` (none if absent)."""
    if "grazing_transition" not in ds.data_vars:
        return []
    marks = ds["grazing_transition"]
    if "axis" in marks.dims:
        marks = marks.sel(axis=name)
    x = np.asarray(ds[name].values, dtype=float)
    nxt = _next_larger(x)
    hit = np.nonzero(np.asarray(marks.transpose(name).values, dtype=bool))[0]
    return [0.5 * (x[i] + x[nxt[i]]) for i in hit]


def sweep_map(ds: Any, ax: Any = None, var: str = "period_n") -> list[Any]:
    """A 2-D map of a sweep's ``period_n`` (default) or ``classification``, one cell per point.

    The first swept parameter is on the x axis, the second on the y axis; each distinct value
    gets its own colour, named on the colour bar (period_n: 'no impact' for 0, 'none' for -1).
    The sweep's grazing transitions are drawn as red edges between the two cells (midway
    between the points, across the cell), points flagged ``grazing`` with a red 'x'.

    Returns
    -------
    list
        The cells (QuadMesh) and the colour bar, then the grazing edges (LineCollection) and
        the grazing points (PathCollection) if there are any.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = _new_axes(ax)
    name1, name2 = _sweep_dims(ds, var, 2, per_impact=False)
    data = ds[var].transpose(name1, name2).values
    if var == "period_n":
        values = sorted({int(v) for v in data.ravel()})
        names = {-1: "none", 0: "no impact"}
        labels = [names.get(v, f"period-{v}") for v in values]
        codes = np.vectorize(values.index, otypes=[int])(data.astype(int))
    else:
        items = [str(v) for v in data.ravel()]
        labels = sorted(set(items))
        codes = np.array([labels.index(v) for v in items], dtype=int).reshape(data.shape)
    palette = [
        "0.85",
        "tab:blue",
        "tab:orange",
        "tab:green",
        "tab:red",
        "tab:purple",
        "tab:brown",
        "tab:pink",
        "tab:olive",
        "tab:cyan",
        "0.4",
    ]
    colors = [palette[i % len(palette)] for i in range(len(labels))]
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(len(labels) + 1) - 0.5, len(labels))
    x = np.asarray(ds[name1].values, dtype=float)
    y = np.asarray(ds[name2].values, dtype=float)
    mesh = ax.pcolormesh(x, y, codes.T, cmap=cmap, norm=norm, shading="nearest")
    cbar = ax.figure.colorbar(mesh, ax=ax, ticks=np.arange(len(labels)))
    cbar.ax.set_yticklabels(labels)
    drawn: list[Any] = [mesh, cbar]
    segments = _grazing_edges(ds, name1, name2, x, y)
    if segments:
        from matplotlib.collections import LineCollection

        drawn.append(
            ax.add_collection(
                LineCollection(
                    segments, colors="tab:red", linewidths=1.5, label="grazing transition"
                )
            )
        )
    if "grazing" in ds.data_vars:
        g = np.asarray(ds["grazing"].transpose(name1, name2).values, dtype=bool)
        i, j = np.nonzero(g)
        if i.size:
            drawn.append(ax.scatter(x[i], y[j], marker="x", c="tab:red", s=16, label="grazing"))
    ax.set_xlabel(name1)
    ax.set_ylabel(name2)
    return drawn


def _cell_edges(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper cell edge of each value: midway to its neighbours (+-0.5 if alone)."""
    order = np.argsort(v, kind="stable")
    srt = v[order]
    if srt.size == 1:
        return v - 0.5, v + 0.5
    mids = 0.5 * (srt[1:] + srt[:-1])
    lo = np.concatenate([[2.0 * srt[0] - mids[0]], mids])
    hi = np.concatenate([mids, [2.0 * srt[-1] - mids[-1]]])
    out_lo, out_hi = np.empty_like(v), np.empty_like(v)
    out_lo[order], out_hi[order] = lo, hi
    return out_lo, out_hi


def _grazing_edges(ds, name1: str, name2: str, x: np.ndarray, y: np.ndarray) -> list:
    """Line segments between the cells of a 2-D sweep's grazing transitions."""
    if "grazing_transition" not in ds.data_vars or "axis" not in ds["grazing_transition"].dims:
        return []
    marks = ds["grazing_transition"]
    segments = []
    x_lo, x_hi = _cell_edges(x)
    y_lo, y_hi = _cell_edges(y)
    nx, ny = _next_larger(x), _next_larger(y)
    along1 = np.asarray(marks.sel(axis=name1).transpose(name1, name2).values, dtype=bool)
    for i, j in zip(*np.nonzero(along1), strict=True):
        xm = 0.5 * (x[i] + x[nx[i]])
        segments.append([(xm, y_lo[j]), (xm, y_hi[j])])
    along2 = np.asarray(marks.sel(axis=name2).transpose(name1, name2).values, dtype=bool)
    for i, j in zip(*np.nonzero(along2), strict=True):
        ym = 0.5 * (y[j] + y[ny[j]])
        segments.append([(x_lo[i], ym), (x_hi[i], ym)])
    return segments


__all__ += ["bifurcation_diagram", "sweep_map", "stability_map"]


def stability_map(
    chart: Any,
    ax: Any = None,
    mark: Sequence[float] | None = None,
    optimum: Sequence[float] | None = None,
) -> list[Any]:
    """Draw a stability chart: filled contours of the exact contraction per period over (p, q).

    ``chart`` is computed by :func:`vibroimpact.analysis.design.stability_chart`; this only
    draws it. The stable region (rate < 1) is outlined; ``mark`` (p, q) marks a chosen point
    (e.g. the paper's), ``optimum`` (p, q) the optimum. Returns what it drew.
    """
    ax = _new_axes(ax)
    Q, P = np.meshgrid(chart.q, chart.p)
    drawn: list[Any] = []
    levels = np.linspace(float(np.nanmin(chart.rate)), float(np.nanmax(chart.rate)), 21)
    cs = ax.contourf(Q, P, chart.rate, levels=levels, cmap="viridis")
    drawn.append(cs)
    drawn.append(ax.figure.colorbar(cs, ax=ax, label="contraction per period"))
    if np.nanmin(chart.rate) < 1.0 < np.nanmax(chart.rate):
        drawn.append(ax.contour(Q, P, chart.rate, levels=[1.0], colors="w", linewidths=2))
    if mark is not None:
        drawn += ax.plot(mark[1], mark[0], "o", color="tab:red", label="paper (p, q)")
    if optimum is not None:
        drawn += ax.plot(optimum[1], optimum[0], "*", color="tab:orange", ms=14, label="optimum")
    ax.set_xlabel("q [Ns/m]")
    ax.set_ylabel("p [N/m]")
    if mark is not None or optimum is not None:
        ax.legend(loc="best")
    return drawn


# --- continuation (:func:`vibroimpact.analysis.continue_orbit`) ------------------------------
_BRANCH_MARKERS = {
    "fold": "s",
    "branch_point": "^",
    "period_doubling": "D",
    "neimark_sacker": "o",
    "grazing": "X",
    "delayed_stability": "v",
}


def branch(
    br: Any, ax: Any = None, var: str = "v_minus", color: Any = "C3", label: str | None = None
) -> list[Any]:
    """A continued branch: stable parts solid, unstable dashed, special points marked.

    Draws on the same axes as :func:`bifurcation_diagram` (x: the branch's parameter), so a
    branch can be laid over a sweep of the same parameter.

    Parameters
    ----------
    br : Branch
        From :func:`vibroimpact.analysis.continue_orbit` (or ``continue_period_doubled``).
    ax : matplotlib Axes, optional
    var : str
        'v_minus' (default), 'impact_phase' or 't' (one curve per impact of the orbit), or
        'margin', 'max_abs_multiplier', 'rate' (one curve).
    color : matplotlib colour
    label : str, optional
        Legend label of the stable part (default 'branch').

    Returns
    -------
    list of Line2D
        The curve segments (solid then dashed, in branch order), then one marker set per
        special point.
    """
    from .errors import ParameterError

    allowed = ("v_minus", "impact_phase", "t", "margin", "max_abs_multiplier", "rate")
    if var not in allowed:
        raise ParameterError("var", var, "must be one of " + ", ".join(allowed))
    ax = _new_axes(ax)
    x = np.asarray(br.values, dtype=float)
    y = np.asarray(getattr(br, var), dtype=float)
    y = y.reshape(x.size, -1)
    stable = np.asarray(br.stable, dtype=bool)
    label = "branch" if label is None else label
    drawn: list[Any] = []
    # runs of equal stability, each extended to the next point so the curve has no gaps
    cuts = [0] + [i for i in range(1, x.size) if stable[i] != stable[i - 1]] + [x.size]
    seen: set[bool] = set()
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        st = bool(stable[a])
        hi = min(b + 1, x.size)
        for col in range(y.shape[1]):
            lab = None
            if st not in seen and col == 0:
                lab = f"{label} ({'stable' if st else 'unstable'})"
                seen.add(st)
            (line,) = ax.plot(
                x[a:hi],
                y[a:hi, col],
                color=color,
                linestyle="-" if st else "--",
                linewidth=1.2,
                label=lab,
            )
            drawn.append(line)
    kinds_seen: set[str] = set()
    for sp in br.special:
        yy = y[sp.index]
        lab = None if sp.kind in kinds_seen else sp.kind.replace("_", " ")
        kinds_seen.add(sp.kind)
        (mk,) = ax.plot(
            np.full(yy.size, float(sp.parameter)),
            yy,
            marker=_BRANCH_MARKERS.get(sp.kind, "*"),
            linestyle="none",
            color="k",
            markersize=6,
            label=lab,
        )
        drawn.append(mk)
    if not ax.get_xlabel():
        ax.set_xlabel(br.parameter)
    if not ax.get_ylabel():
        ax.set_ylabel(_SWEEP_LABELS.get(var, var))
    return drawn


__all__ += ["branch"]
