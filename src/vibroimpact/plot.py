"""Figures of a finished run. Compute, then plot: nothing here integrates or analyses.

Each figure function takes ``ax=None`` and returns what it drew (a list of artists). With
``ax=None`` a new :class:`matplotlib.figure.Figure` is made that is not registered with pyplot,
so nothing is shown and no global state changes (get it from ``artists[0].figure``). Works
with any backend, including Agg; no style is changed.

The curves are sampled on a uniform grid (``n_per_period`` points per excitation period) plus
every step boundary, and at each impact on both sides (the left and the right limit), so the
velocity's jumps are drawn as sharp vertical corners, not smeared over a sample spacing.

One style across the package's figures (the report's are the model): each figure says which
model it shows and what varies in its title, its axes carry the symbol and the unit
(:func:`parameter_label`), the sweep classes have one fixed colour each in every figure
(:data:`CLASS_COLOURS`, :func:`class_colour`), and the tick labels are thinned so that they do
not overlap.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "shade_regimes",
    "shade_modes",
    "mark_settling",
    "model_title",
    "tidy_ticks",
    "time_history",
    "phase_plane",
    "transient",
    "overview",
    "save_figure",
    "impact_map",
    "parameter_label",
    "class_colour",
    "CLASS_COLOURS",
    "PARAMETER_LABELS",
]

#: Axis labels of the models' parameters: the paper's symbol (mathtext) and the unit.
PARAMETER_LABELS: dict[str, str] = {
    "omega_ratio": r"$\omega/\alpha$ [-]",
    "omega": r"$\omega$ [rad/s]",
    "p": "p [N/m]",
    "q": "q [Ns/m]",
    "p1": r"$p_1$ [N/m]",
    "q1": r"$q_1$ [Ns/m]",
    "R": "R [-]",
    "s": "s [m]",
    "m": "m [kg]",
    "m1": r"$m_1$ [kg]",
    "m2": r"$m_2$ [kg]",
    "c1": r"$c_1$ [Ns/m]",
    "c2": r"$c_2$ [Ns/m]",
    "k1": r"$k_1$ [N/m]",
    "k2": r"$k_2$ [N/m]",
    "y0": r"$y_0$ [m]",
    "P0": r"$P_0$ [N]",
    "f": "f [N]",
    "k": "k [-]",
    "mu": r"$\mu$ [m]",
}

#: One colour per sweep class, the same in every figure ('period-n' beyond the table cycles
#: through :data:`_PERIOD_COLOURS`).
CLASS_COLOURS: dict[str, str] = {
    "no impact": "0.88",
    "contact": "0.55",
    "period-1": "tab:blue",
    "period-2": "tab:orange",
    "period-3": "tab:green",
    "period-4": "tab:purple",
    "chatter": "tab:pink",
    "stick-slip": "#e6ab02",
    "irregular": "0.15",
    "failed": "white",
}
_PERIOD_COLOURS = ("tab:brown", "tab:olive", "tab:cyan", "navy", "darkred", "teal")


def parameter_label(name: str) -> str:
    """The axis label of parameter ``name``: its symbol and unit (the name itself if unknown).

    Examples
    --------
    >>> parameter_label("q")
    'q [Ns/m]'
    >>> parameter_label("custom")
    'custom'
    """
    return PARAMETER_LABELS.get(str(name), str(name))


def class_colour(name: str) -> str:
    """The fixed colour of sweep class ``name`` ('period-7' and beyond cycle a palette).

    Examples
    --------
    >>> class_colour("chatter"), class_colour("period-1")
    ('tab:pink', 'tab:blue')
    """
    name = str(name)
    if name in CLASS_COLOURS:
        return CLASS_COLOURS[name]
    if name.startswith("period-") and name[7:].isdigit():
        return _PERIOD_COLOURS[(int(name[7:]) - 5) % len(_PERIOD_COLOURS)]
    return "tab:gray"


def _class_order(name: str) -> tuple[int, int, str]:
    """Sort key of class names: the order of :data:`CLASS_COLOURS`, period-n by n."""
    keys = list(CLASS_COLOURS)
    if name.startswith("period-") and name[7:].isdigit():
        return (keys.index("period-1"), int(name[7:]), name)
    return (keys.index(name) if name in keys else len(keys), 0, name)


def _symbol(name: str) -> str:
    """The parameter's symbol without its unit."""
    return parameter_label(name).split(" [")[0]


def model_title(model: Any) -> str:
    """A short name of a model for titles: '1-DOF (p = 0, q = -0.01)', '2-DOF (...)', ...

    Examples
    --------
    >>> import vibroimpact as vi
    >>> model_title(vi.preset("paper-1dof", q=-0.01))
    '1-DOF (p = 0, q = -0.01)'
    """
    if model is None:
        return "system"
    if type(model).__name__ == "GeneralModel":
        src = str(getattr(model, "source", "") or "")
        return f"model {Path(src).stem}" if src else "general model"
    name = {"OneDOF": "1-DOF", "TwoDOF": "2-DOF"}.get(type(model).__name__, type(model).__name__)
    gains = [f"{g} = {getattr(model, g):.3g}" for g in ("p", "q") if hasattr(model, g)]
    return f"{name} ({', '.join(gains)})" if gains else name


def _dataset_model(ds: Any) -> str:
    """The model's short name from a sweep's provenance attributes."""
    cls = str(ds.attrs.get("model_class", ""))
    return {"OneDOF": "1-DOF", "TwoDOF": "2-DOF"}.get(cls, cls or "system")


def tidy_ticks(ax: Any, nbins: int = 5) -> None:
    """Thin the major ticks to at most ``nbins`` intervals on linear axes (no overlapping)."""
    from matplotlib.ticker import MaxNLocator

    for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
        if scale == "linear":
            axis.set_major_locator(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]))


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
    """Times and states for drawing: shapes (m,) and (m, n_states) (2 n_dof for a built-in model).

    The uniform grid of ``traj.sample(n_per_period)`` (for a general model without a delay,
    ``n_per_period`` points per tenth of the run) and the step boundaries within ``t_range``,
    with each jump time twice: first its left limit, then its right limit. The jumps are the
    impacts, and for a general model also its events whose jump map changed the state.
    """
    a, b = _window(traj, t_range)
    if traj.system is None and not traj.model.delays:
        grid = np.linspace(traj.t_start, traj.t_end, 10 * n_per_period + 1)
    else:
        grid = traj.sample(n_per_period)
    bounds = traj.t
    imp = np.asarray(traj.impacts.t, dtype=float)
    if traj.system is None:
        jumps = [e.t for e in traj.events if e.kind == "event" and e.y_before != e.y_after]
        imp = np.concatenate([imp, np.asarray(jumps, dtype=float)])
    imp = imp[(imp >= a) & (imp <= b)]
    t = np.concatenate([grid, bounds, [a, b]])
    t = t[(t >= a) & (t <= b)]
    t = np.unique(t)
    # drop the points that coincide with an impact; they come back as left/right pairs
    if imp.size:
        t = t[~np.isin(t, imp)]
    n2 = int(traj.y0.shape[1])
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
    states: Sequence[str] | str | None = None,
) -> list[Any]:
    """Displacements x_i(t) against t, with the stop positions as dashed lines.

    For a general model's run, the states named by ``states`` (default all) against t.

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
    if traj.system is None:
        return _general_time_history(traj, ax, states, t_range, n_per_period)
    ax = _new_axes(ax)
    dofs = _dofs(traj, dof)
    t, y = dense_samples(traj, t_range, n_per_period)
    names = traj.system.names
    drawn = []
    for d in dofs:
        (line,) = ax.plot(t, y[:, d], label=names[d])
        drawn.append(line)
    stop_label = "stop"
    for d, line in zip(dofs, list(drawn), strict=True):
        for s in _stop_positions(traj, d):
            drawn.append(
                ax.axhline(
                    s, linestyle="--", linewidth=0.8, color=line.get_color(), label=stop_label
                )
            )
            stop_label = "_nolegend_"
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m]" if len(dofs) > 1 else f"{names[dofs[0]]} [m]")
    if not ax.get_title():
        ax.set_title(f"{model_title(traj.model)}: displacement")
    tidy_ticks(ax)
    ax.legend(handles=drawn[: len(dofs) + (len(drawn) > len(dofs))], fontsize="small")
    return drawn


def phase_plane(
    traj: Any,
    ax: Any = None,
    dof: int = 0,
    t_range: Sequence[float] | None = None,
    n_per_period: int = 200,
    states: Sequence[str] | None = None,
) -> list[Any]:
    """The velocity x_i'(t) against x_i(t) for one DOF, with the stop as a dashed line.

    For a general model's run, the pair of states named by ``states``, else pair ``dof`` of
    its declared stops' (position, velocity) pairs (the first two states if it declares none).

    At each impact the velocity jumps from v- to v+ at the stop: the jump is drawn as a straight
    vertical segment.

    Returns
    -------
    list of Line2D
        The curve, then the stop lines.
    """
    if traj.system is None:
        return _general_phase_plane(
            traj, ax, dof if states is None else states, t_range, n_per_period
        )
    ax = _new_axes(ax)
    (d,) = _dofs(traj, dof)
    n = traj.n_dof
    _, y = dense_samples(traj, t_range, n_per_period)
    name = traj.system.names[d]
    (line,) = ax.plot(y[:, d], y[:, n + d], label=name)
    drawn = [line]
    for s in _stop_positions(traj, d):
        drawn.append(
            ax.axvline(
                s,
                linestyle="--",
                linewidth=0.8,
                color="0.4",
                label="stop" if len(drawn) == 1 else "_nolegend_",
            )
        )
    ax.set_xlabel(f"{name} [m]")
    ax.set_ylabel(f"{name}' [m/s]")
    if not ax.get_title():
        ax.set_title(f"{model_title(traj.model)}: phase plane of {name}")
    # positions near a stop have long tick labels: four intervals keep them apart
    tidy_ticks(ax, nbins=4)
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
    sysm = traj.system
    # a loop with zero gains does nothing: its on-intervals are not shaded
    has_gains = bool(np.any(np.asarray(sysm.G_x)) or np.any(np.asarray(sysm.G_v)))
    intervals = traj.loop_intervals if has_gains else ()
    for lo, hi in np.asarray(intervals, dtype=float).reshape(-1, 2):
        lo, hi = max(lo, a), min(hi, b)
        if hi > lo:
            span = ax.axvspan(lo, hi, color="tab:green", alpha=0.12, linewidth=0, label=label)
            drawn.append(span)
            label = "_nolegend_"
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|x(t) - x(t-T)| [m]")
    if not ax.get_title():
        ax.set_title(f"{model_title(traj.model)}: distance from T-periodic")
    ax.legend(
        handles=[h for h in drawn if h.get_label() and not h.get_label().startswith("_")],
        fontsize="small",
    )
    return drawn


def shade_regimes(traj: Any, ax: Any, t_range: Sequence[float] | None = None) -> list[Any]:
    """Shade the run's contact (grey) and stick (gold) intervals on ``ax``; return the spans.

    The intervals are :meth:`vibroimpact.Trajectory.regimes`; each kind is labelled once.
    """
    a, b = _window(traj, t_range)
    colours = {"contact": CLASS_COLOURS["contact"], "stick": CLASS_COLOURS["stick-slip"]}
    labels = {"contact": "resting on a stop", "stick": "friction sticks"}
    drawn: list[Any] = []
    seen: set[str] = set()
    for lo, hi, kind in traj.regimes():
        lo, hi = max(lo, a), min(hi, b)
        if kind not in colours or not hi > lo:
            continue
        label = labels[kind] if kind not in seen else "_nolegend_"
        seen.add(kind)
        drawn.append(ax.axvspan(lo, hi, color=colours[kind], alpha=0.3, linewidth=0, label=label))
    return drawn


def shade_modes(traj: Any, ax: Any, t_range: Sequence[float] | None = None) -> list[Any]:
    """Shade a general model's run by mode (the starting mode unshaded); return the spans.

    The intervals are :meth:`vibroimpact.Trajectory.modes`; each mode has one colour and is
    labelled once.
    """
    a, b = _window(traj, t_range)
    intervals = traj.modes()
    names: list[str] = []
    for _, _, mode in intervals:
        if mode not in names:
            names.append(mode)
    palette = ["#9ecae1", "#fdae6b", "#a1d99b", "#bcbddc", "#fc9272", "#d9d9d9"]
    drawn: list[Any] = []
    seen: set[str] = set()
    for lo, hi, mode in intervals:
        lo, hi = max(lo, a), min(hi, b)
        if mode == names[0] or not hi > lo:
            continue
        colour = palette[(names.index(mode) - 1) % len(palette)]
        label = f"mode {mode}" if mode not in seen else "_nolegend_"
        seen.add(mode)
        drawn.append(ax.axvspan(lo, hi, color=colour, alpha=0.35, linewidth=0, label=label))
    if drawn:
        ax.legend(fontsize="small")
    return drawn


def mark_settling(traj: Any, ax: Any, mu: float | None = None) -> list[Any]:
    """Vertical dashed lines at the settling time of each DOF that settles; return them."""
    from .analysis.settling import settling_time

    if mu is None:
        mu = getattr(traj.model, "mu", None)
    if mu is None:
        return []
    names = traj.system.names
    drawn = []
    for d, ts in enumerate(settling_time(traj, float(mu)).per_dof):
        if ts is not None:
            drawn.append(
                ax.axvline(
                    float(ts),
                    color=f"C{d}",
                    linestyle="--",
                    linewidth=0.9,
                    label=f"{names[d]} settled: {float(ts):.1f} s",
                )
            )
    return drawn


def overview(traj: Any, fig: Any = None, n_per_period: int = 200) -> Any:
    """The run at a glance: time history, the phase plane of every DOF, the transient.

    The time history and the transient shade the contact and stick intervals
    (:func:`shade_regimes`) and mark the settling time of each DOF (:func:`mark_settling`).
    A 1-DOF run has three panels, an n-DOF run n + 2.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if traj.system is None:
        return _general_overview(traj, fig, n_per_period)
    n = traj.n_dof
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.2 * (n + 2), 4.0), layout="constrained")
    axs = fig.subplots(1, n + 2)
    time_history(traj, ax=axs[0], n_per_period=n_per_period)
    for d in range(n):
        phase_plane(traj, ax=axs[1 + d], dof=d, n_per_period=n_per_period)
        axs[1 + d].set_title(f"phase plane of {traj.system.names[d]}")
    transient(traj, ax=axs[-1], n_per_period=n_per_period)
    for ax in (axs[0], axs[-1]):
        shade_regimes(traj, ax)
        mark_settling(traj, ax)
        # below the panel: the curves fill the axes, a legend inside would hide them
        ax.legend(
            fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False
        )
    axs[0].set_title("displacement")
    axs[-1].set_title("distance from T-periodic")
    fig.suptitle(f"{model_title(traj.model)}, from t = {traj.t_start:g} s to {traj.t_end:g} s")
    return fig


def _general_states(traj: Any, states: Any) -> list[int]:
    from .errors import ParameterError

    names = list(traj.states)
    chosen = names if states is None else ([states] if isinstance(states, str) else list(states))
    out = []
    for name in chosen:
        if name not in names:
            raise ParameterError("states", states, f"must name states of the model: {names}")
        out.append(names.index(name))
    return out


def _general_pairs(traj: Any) -> list[tuple[int, int]]:
    """The (position, velocity) pairs of a general run: its declared stops', else the first two."""
    pairs: list[tuple[int, int]] = []
    for ev in traj.model.events:
        if ev.impact is not None and (ev.impact.position, ev.impact.velocity) not in pairs:
            pairs.append((ev.impact.position, ev.impact.velocity))
    if not pairs and len(traj.states) >= 2:
        pairs.append((0, 1))
    return pairs


def _general_time_history(traj, ax, states, t_range, n_per_period) -> list[Any]:
    ax = _new_axes(ax)
    idx = _general_states(traj, states)
    t, y = dense_samples(traj, t_range, n_per_period)
    drawn = []
    for i in idx:
        (line,) = ax.plot(t, y[:, i], label=traj.states[i])
        drawn.append(line)
    stop_label = "stop"
    for line, i in zip(list(drawn), idx, strict=True):
        for st in traj.stops:
            if st.dof == i:
                drawn.append(
                    ax.axhline(
                        st.position,
                        linestyle="--",
                        linewidth=0.8,
                        color=line.get_color(),
                        label=stop_label,
                    )
                )
                stop_label = "_nolegend_"
    ax.set_xlabel("t")
    ax.set_ylabel(", ".join(traj.states[i] for i in idx))
    if not ax.get_title():
        ax.set_title(f"{model_title(traj.model)}: states")
    tidy_ticks(ax)
    ax.legend(fontsize="small")
    return drawn


def _general_phase_plane(traj, ax, pair, t_range, n_per_period) -> list[Any]:
    from .errors import ParameterError

    ax = _new_axes(ax)
    if pair is None or isinstance(pair, (int, np.integer)):
        pairs = _general_pairs(traj)
        k = 0 if pair is None else int(pair)
        if not 0 <= k < len(pairs):
            raise ParameterError(
                "dof", pair, f"must be a pair of state names or 0 .. {len(pairs) - 1}"
            )
        i, j = pairs[k]
    else:
        i, j = _general_states(traj, pair)
    _, y = dense_samples(traj, t_range, n_per_period)
    xname, vname = traj.states[i], traj.states[j]
    (line,) = ax.plot(y[:, i], y[:, j], label=f"({xname}, {vname})")
    drawn = [line]
    for st in traj.stops:
        if st.dof == i:
            drawn.append(
                ax.axvline(
                    st.position,
                    linestyle="--",
                    linewidth=0.8,
                    color="0.4",
                    label="stop" if len(drawn) == 1 else "_nolegend_",
                )
            )
    ax.set_xlabel(xname)
    ax.set_ylabel(vname)
    if not ax.get_title():
        ax.set_title(f"{model_title(traj.model)}: phase plane ({xname}, {vname})")
    tidy_ticks(ax, nbins=4)
    return drawn


def _general_overview(traj: Any, fig: Any, n_per_period: int) -> Any:
    pairs = _general_pairs(traj)
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.2 * (1 + len(pairs)), 4.0), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, 1 + len(pairs)))
    # positions only when the model pairs them with velocities: a shared axis for both would
    # squeeze one of them flat
    shown = [traj.states[i] for i, _ in pairs] if pairs else None
    _general_time_history(traj, axs[0], shown, None, n_per_period)
    shade_regimes(traj, axs[0])
    shade_modes(traj, axs[0])
    axs[0].set_title("states")
    for k in range(len(pairs)):
        _general_phase_plane(traj, axs[1 + k], k, None, n_per_period)
        axs[1 + k].set_title(
            f"phase plane ({traj.states[pairs[k][0]]}, {traj.states[pairs[k][1]]})"
        )
    fig.suptitle(f"{model_title(traj.model)}, from t = {traj.t_start:g} to {traj.t_end:g}")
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
_SWEEP_LABELS = {
    "v_minus": r"$v_-$ [m/s]",
    "phase": r"impact phase $\omega t$ mod $2\pi$ [rad]",
}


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
        A parameter value drawn as a vertical dashed line (e.g. the paper's operating point),
        labelled with its value in the legend.

    Each point's impacts are drawn in the colour of its class (:func:`class_colour`, as in
    :func:`sweep_map`), the classes named in the legend. The sweep's grazing transitions
    (``grazing_transition``, see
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
    present: list[str] = []
    colours: Any = "C0"
    if "classification" in ds.data_vars:
        # each point's impacts in its class's colour, as in sweep_map
        cls = np.asarray(ds["classification"].transpose(name).values).astype(str)
        per_impact = np.broadcast_to(cls[:, None], y.shape)[ok]
        colours = [class_colour(c) for c in per_impact]
        present = sorted(set(per_impact.tolist()), key=_class_order)
    drawn: list[Any] = [
        ax.scatter(x[ok], y[ok], s=4, c=colours, linewidths=0, label="kept impacts of each point")
    ]
    if mark is not None:
        drawn.append(
            ax.axvline(
                float(mark),
                color="k",
                linestyle="--",
                linewidth=0.8,
                label=f"model's value {_symbol(name)} = {float(mark):g}",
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
    if present:
        from matplotlib.lines import Line2D

        proxies = [
            Line2D([], [], marker="o", linestyle="none", color=class_colour(c), label=c)
            for c in present
        ]
        others = [a for a in drawn[1:] if not a.get_label().startswith("_")]
        ax.legend(handles=proxies + others, loc="best", fontsize="small")
    elif midpoints or mark is not None:
        ax.legend(loc="best", fontsize="small")
    ax.set_xlabel(parameter_label(name))
    ax.set_ylabel(_SWEEP_LABELS.get(var, var))
    if not ax.get_title():
        ax.set_title(f"{_dataset_model(ds)}: bifurcation diagram in {_symbol(name)}")
    tidy_ticks(ax)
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


def sweep_map(ds: Any, ax: Any = None, var: str = "classification") -> list[Any]:
    """A 2-D map of a sweep's ``classification`` (default) or ``period_n``, one cell per point.

    The first swept parameter is on the x axis, the second on the y axis. Each cell is drawn in
    the fixed colour of its class (:func:`class_colour`, the same in every figure): 'chatter',
    'stick-slip', 'irregular', ... each keep their own. With ``var='period_n'`` the value n is
    drawn as 'period-n', 0 as 'no impact' and -1 as 'no repeat' (the irregular colour). The
    colour bar names the classes present (it is the legend). The sweep's grazing transitions
    are drawn as red edges between the two cells (midway between the points, across the cell),
    points flagged ``grazing`` with a red 'x', both in a legend below the map.

    Returns
    -------
    list
        The cells (QuadMesh) and the colour bar, then the grazing edges (LineCollection) and
        the grazing points (PathCollection) if there are any.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from .errors import ParameterError

    if var not in ("classification", "period_n"):
        raise ParameterError("var", var, "must be 'classification' or 'period_n'")
    ax = _new_axes(ax)
    name1, name2 = _sweep_dims(ds, var, 2, per_impact=False)
    data = ds[var].transpose(name1, name2).values
    if var == "period_n":
        names = {-1: "no repeat", 0: "no impact"}
        items = [names.get(int(v), f"period-{int(v)}") for v in data.ravel()]
        colour = {"no repeat": class_colour("irregular")}
    else:
        items = [str(v) for v in data.ravel()]
        colour = {}
    labels = sorted(set(items), key=_class_order)
    codes = np.array([labels.index(v) for v in items], dtype=int).reshape(data.shape)
    colors = [colour.get(lab) or class_colour(lab) for lab in labels]
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(len(labels) + 1) - 0.5, len(labels))
    x = np.asarray(ds[name1].values, dtype=float)
    y = np.asarray(ds[name2].values, dtype=float)
    mesh = ax.pcolormesh(x, y, codes.T, cmap=cmap, norm=norm, shading="nearest", edgecolors="face")
    cbar = ax.figure.colorbar(mesh, ax=ax, ticks=np.arange(len(labels)))
    cbar.ax.set_yticklabels(labels)
    cbar.ax.tick_params(length=0)
    cbar.outline.set_linewidth(0.5)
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
    if len(drawn) > 2:
        ax.legend(
            handles=drawn[2:],
            loc="upper center",
            bbox_to_anchor=(0.5, -0.14),
            ncol=2,
            fontsize="small",
            frameon=False,
        )
    ax.set_xlabel(parameter_label(name1))
    ax.set_ylabel(parameter_label(name2))
    if not ax.get_title():
        what = "sweep classes" if var == "classification" else "period of the impacts"
        ax.set_title(f"{_dataset_model(ds)}: {what} over ({_symbol(name1)}, {_symbol(name2)})")
    tidy_ticks(ax)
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


__all__ += ["bifurcation_diagram", "sweep_map", "stability_map", "paper_point"]


def paper_point(model: Any) -> tuple[float, float] | None:
    """The paper's loop gains (p, q) when ``model`` is one of the paper's cases, else None.

    The paper's 1-DOF case (section 3.2) takes q = -0.01 Ns/m, its 2-DOF case (section 4)
    q = -0.05 Ns/m, both with p = 0; a model is the paper's case when it equals the preset
    up to its gains.
    """
    from .paper import PUBLISHED, preset

    for name, key in (("paper-1dof", "1dof.q_loop"), ("paper-2dof", "2dof.q_loop")):
        base = preset(name)
        if type(model) is type(base) and model.replace(p=base.p, q=base.q) == base:
            return float(base.p), float(PUBLISHED[key]["value"])
    return None


def stability_map(
    chart: Any,
    ax: Any = None,
    mark: Sequence[float] | None = None,
    optimum: Sequence[float] | None = None,
    paper: bool = True,
) -> list[Any]:
    """Draw a stability chart: filled contours of the exact contraction per period over (p, q).

    ``chart`` is computed by :func:`vibroimpact.analysis.design.stability_chart`; this only
    draws it, q on the x axis and p on the y axis. The stable region (rate < 1) is outlined;
    ``mark`` (p, q) marks the model's own gains, ``optimum`` (p, q) the optimum (each a
    Line2D, in that order, labelled with its value). With ``paper`` (default) and a chart of
    one of the paper's cases, the paper's (p, q) (:func:`paper_point`: q = -0.01 for the 1-DOF
    case) is marked too, as a red circle (a PathCollection). Returns what it drew.
    """
    ax = _new_axes(ax)
    Q, P = np.meshgrid(chart.q, chart.p)
    drawn: list[Any] = []
    levels = np.linspace(float(np.nanmin(chart.rate)), float(np.nanmax(chart.rate)), 21)
    cs = ax.contourf(Q, P, chart.rate, levels=levels, cmap="viridis")
    drawn.append(cs)
    drawn.append(ax.figure.colorbar(cs, ax=ax, label="contraction per period (exact rate)"))
    if np.nanmin(chart.rate) < 1.0 < np.nanmax(chart.rate):
        drawn.append(ax.contour(Q, P, chart.rate, levels=[1.0], colors="w", linewidths=2))
        ax.plot([], [], color="w", linewidth=2, label="rate = 1 (stable: rate < 1)")
    if mark is not None:
        drawn += ax.plot(
            mark[1],
            mark[0],
            "x",
            color="k",
            ms=9,
            mew=2,
            label=f"model (p, q) = ({mark[0]:.3g}, {mark[1]:.3g})",
        )
    if optimum is not None:
        drawn += ax.plot(
            optimum[1],
            optimum[0],
            "*",
            color="tab:orange",
            markeredgecolor="k",
            ms=14,
            clip_on=False,
            label=f"optimum (p, q) = ({optimum[0]:.3g}, {optimum[1]:.3g})",
        )
    at = paper_point(chart.model) if paper and chart.model is not None else None
    if at is not None:
        drawn.append(
            ax.scatter(
                [at[1]],
                [at[0]],
                s=60,
                facecolors="none",
                edgecolors="tab:red",
                linewidths=2,
                zorder=3,
                label=f"paper (p, q) = ({at[0]:.3g}, {at[1]:.3g})",
            )
        )
    ax.set_xlabel(parameter_label("q"))
    ax.set_ylabel(parameter_label("p"))
    if not ax.get_title():
        ax.set_title(f"{model_title(chart.model).split(' (')[0]}: exact rate over (p, q)")
    tidy_ticks(ax)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small", framealpha=0.9)
    return drawn


# --- continuation (:func:`vibroimpact.analysis.continue_orbit`) ------------------------------
_BRANCH_LABELS = {
    "v_minus": r"$v_-$ [m/s]",
    "impact_phase": "impact phase [rad]",
    "t": "impact time in the period [s]",
    "margin": "gap margin [m]",
    "max_abs_multiplier": r"max |multiplier| [-]",
    "rate": "contraction per period [-]",
}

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
        ax.set_xlabel(parameter_label(br.parameter))
    if not ax.get_ylabel():
        ax.set_ylabel(_BRANCH_LABELS.get(var, var))
    if not ax.get_title():
        model = getattr(br, "model", None)
        who = model_title(model).split(" (")[0] if model is not None else "orbit"
        ax.set_title(f"{who}: branch continued in {_symbol(br.parameter)}")
    tidy_ticks(ax)
    ax.legend(loc="best", fontsize="small")
    return drawn


__all__ += ["branch"]


# --- the impact map (Poincare section at the impacts) -----------------------------------------
_HALF_PI_LABELS = ("0", r"$\pi/2$", r"$\pi$", r"$3\pi/2$", r"$2\pi$", r"$5\pi/2$", r"$3\pi$",
                   r"$7\pi/2$")  # fmt: skip


def _phase_axis(ax: Any, origin: float = 0.0) -> None:
    """Ticks of an impact-phase axis at multiples of pi/2 on [origin, origin + 2 pi]."""
    k0 = int(round(origin / (np.pi / 2)))
    ax.set_xlim(origin, origin + 2.0 * np.pi)
    ax.set_xticks((k0 + np.arange(5)) * np.pi / 2)
    ax.set_xticklabels([_HALF_PI_LABELS[k0 + k] for k in range(5)])


def _phase_origin(phase: np.ndarray) -> float:
    """Where the phase window [o, o + 2 pi) starts so that it cuts no cluster of ``phase``.

    0 (the usual window) unless a phase lies within pi/8 of its edge; then the multiple of pi/2
    farthest from every phase. A period-1 orbit whose impacts fall just below 2 pi is then one
    point, not two half-clusters at the window's two edges.
    """
    if phase.size == 0:
        return 0.0
    origins = np.arange(4) * np.pi / 2
    gap = np.abs(np.angle(np.exp(1j * (phase[None, :] - origins[:, None])))).min(axis=1)
    if gap[0] >= np.pi / 8:
        return 0.0
    return float(origins[int(np.argmax(gap))])


def impact_map(
    source: Any,
    ax: Any = None,
    t_from: float | None = None,
    stop: int | None = None,
) -> list[Any]:
    """The impact map: each impact's phase omega t mod 2 pi against its v_minus.

    The Poincare section at the impacts, as the field draws it: a period-1 orbit is one
    point, a period-n orbit n points, a chaotic motion a curve-like cloud.

    Parameters
    ----------
    source : Trajectory or xarray.Dataset
        A run (its impacts, coloured by time: the transient light, the settled motion dark)
        or a sweep from :func:`vibroimpact.sweep` / :func:`vibroimpact.sweep2d` (its kept
        impacts, coloured by the first swept parameter).
    ax : matplotlib Axes, optional
    t_from : float, optional
        For a run: only the impacts at t >= t_from (default all).
    stop : int, optional
        Only the impacts at this stop (default all stops).

    Returns
    -------
    list
        The scatter (PathCollection), then its colour bar.
    """
    from .errors import ParameterError

    ax = _new_axes(ax)
    if hasattr(source, "impacts"):
        imp = source.impacts
        keep = np.ones(imp.t.size, dtype=bool)
        if t_from is not None:
            keep &= imp.t >= float(t_from)
        if stop is not None:
            keep &= imp.stop == int(stop)
        omega = float(source.system.omega)
        phase = np.mod(omega * imp.t[keep], 2.0 * np.pi)
        # the window from the settled motion's phases (the run's second half)
        t_mid = 0.5 * (float(source.t_start) + float(source.t_end))
        origin = _phase_origin(phase[imp.t[keep] >= t_mid])
        phase = origin + np.mod(phase - origin, 2.0 * np.pi)
        vm = np.asarray(imp.v_minus[keep], dtype=float)
        colour = np.asarray(imp.t[keep], dtype=float)
        clabel = "impact time t [s]"
        title = f"{model_title(source.model)}: impact map of the run"
        cmap = "viridis_r"
    elif hasattr(source, "data_vars") and "phase" in source.data_vars:
        dims = [d for d in source["phase"].dims if d != "impact"]
        name = dims[0]
        ph = source["phase"].transpose(*dims, "impact").values
        v = source["v_minus"].transpose(*dims, "impact").values
        par = np.broadcast_to(
            np.asarray(source[name].values, dtype=float).reshape((-1,) + (1,) * (ph.ndim - 1)),
            ph.shape,
        )
        ok = np.isfinite(ph) & np.isfinite(v)
        if stop is not None:
            ok &= source["impact_stop"].transpose(*dims, "impact").values == int(stop)
        phase, vm, colour = ph[ok], v[ok], par[ok]
        origin = 0.0
        clabel = parameter_label(name)
        swept = ", ".join(_symbol(d) for d in dims)
        title = f"{_dataset_model(source)}: impact map of the sweep in {swept}"
        cmap = "plasma"
    else:
        raise ParameterError(
            "source", type(source).__name__, "must be a Trajectory or a sweep's Dataset"
        )
    size = 12 if hasattr(source, "impacts") else 6
    sc = ax.scatter(phase, vm, c=colour, s=size, cmap=cmap, linewidths=0, label="impacts")
    cbar = ax.figure.colorbar(sc, ax=ax, label=clabel)
    _phase_axis(ax, origin)
    ax.set_xlabel(
        _SWEEP_LABELS["phase"]
        + ("" if origin == 0.0 else f", shown from {_HALF_PI_LABELS[round(origin / (np.pi / 2))]}")
    )
    ax.set_ylabel(_SWEEP_LABELS["v_minus"])
    if not ax.get_title():
        ax.set_title(title)
    return [sc, cbar]


# --- a general model's orbits and branches (:mod:`vibroimpact.analysis.general`) ------------
_GREEK = (
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
    "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega",
)  # fmt: skip


def general_symbol(name: str) -> str:
    r"""The mathtext symbol of a general model's parameter or state: its own name, typeset.

    A Greek letter's name becomes the letter, a trailing number or an underscore part a
    subscript; a general model declares no units, so none is added.

    Examples
    --------
    >>> general_symbol("omega"), general_symbol("P0"), general_symbol("k_d"), general_symbol("A")
    ('$\\omega$', '$P_{0}$', '$k_{d}$', '$A$')
    """
    import re

    name = str(name)
    base, sub = name, ""
    if "_" in name:
        base, sub = name.split("_", 1)
    else:
        m = re.fullmatch(r"([A-Za-z]+?)(\d+)", name)
        if m:
            base, sub = m.group(1), m.group(2)

    def typeset(part: str) -> str:
        if part in _GREEK:
            return "\\" + part
        return part if len(part) == 1 else r"\mathrm{" + part + "}"

    if not re.fullmatch(r"[A-Za-z]+", base) or (sub and not re.fullmatch(r"\w+", sub)):
        return name
    return (
        f"${typeset(base)}"
        + (f"_{{{typeset(sub) if sub.isalpha() else sub}}}" if sub else "")
        + "$"
    )


def _orbit_positions(model: Any) -> list[tuple[int, int | None, float | None]]:
    """(position, velocity, stop position) of each declared stop, else the first state."""
    values = model.parameters()
    out: list[tuple[int, int | None, float | None]] = []
    for ev in model.events:
        imp = ev.impact
        if imp is None or any(imp.position == o[0] for o in out):
            continue
        expr = imp.stop.expr
        stop = float(expr.xreplace({s: values[s.name] for s in expr.free_symbols}))
        out.append((imp.position, imp.velocity, stop))
    if not out:
        out.append((0, 1 if len(model.states) > 1 else None, None))
    return out


def _orbit_flights(orbit: Any, n: int) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """Times and states of each flight of one period, ``n`` samples per period in all.

    A flight runs from just after an event (right limit) to just before the next (left limit);
    each comes with the mode it flies in.
    """
    P = float(orbit.period)
    bounds: list[tuple[float, float, int | None]]
    if orbit.n_events == 0:
        t0 = float(orbit.start[0])
        bounds = [(t0, t0 + P, None)]
    else:
        t = np.asarray(orbit.t, dtype=float)
        ends = np.append(t[1:], t[0] + P)
        bounds = [(float(a), float(b), j) for j, (a, b) in enumerate(zip(t, ends, strict=True))]
    flights = []
    dense = getattr(orbit, "shooting", None) is not None and hasattr(orbit, "monodromy")
    for a, b, j in bounds:
        k = max(8, int(np.ceil(n * (b - a) / P)))
        ts = np.linspace(a, b, k)
        if dense:
            fl = orbit.shooting.flow
            if j is None:
                mode, y0 = int(orbit.start[2]), orbit.start[1]
            else:
                mode, y0 = orbit.model.mode_names.index(orbit.modes[j]), orbit.y_plus[j]
            _, _, sol = fl.propagate(mode, a, y0, b, variational=False)
            ys = np.array([y0, *sol(ts[1:]).T[:, : len(y0)]]) if sol is not None else None
            if ys is None:
                ys = np.array([orbit.state(s) for s in ts])
        else:
            sides = ["right"] + ["right"] * (k - 2) + ["left"]
            ys = np.array([orbit.state(s, side) for s, side in zip(ts, sides, strict=True)])
        mode = orbit.model.mode_names[int(orbit.start[2])] if j is None else orbit.modes[j]
        flights.append((ts, ys, mode))
    return flights


def _event_markers() -> list[str]:
    return ["o", "s", "^", "D", "v", "P", "X", "*"]


def general_orbit(orbit: Any, fig: Any = None, n: int = 400, spectrum: Any = None) -> Any:
    """A general model's periodic orbit: its positions over one period and its phase plane.

    Left: the time history over one period, from the first event, of each declared stop's
    position (else the first state), the stop as a dashed line, each event marked (one marker
    per event name). Right, for each (position, velocity) pair: the closed orbit in the phase
    plane, every event marked before (filled) and after (open) it, a jump drawn as a dotted
    line between the two. Time runs from the first event, t - t_1. The title gives the period
    and the stability: the delayed ``spectrum``'s rate when given, else the Floquet
    multipliers (with the delays frozen, if the model has any).

    Parameters
    ----------
    orbit : GeneralOrbit or DDEOrbit
        From :func:`~vibroimpact.analysis.general.find_general_orbit` or
        :func:`~vibroimpact.analysis.general.find_dde_orbit`.
    fig : matplotlib Figure, optional
    n : int
        Samples per period.
    spectrum : DelayedSpectrum, optional
        The orbit's stability under its delays
        (:func:`~vibroimpact.analysis.general.general_delayed_spectrum`), for the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    model = orbit.model
    pos = _orbit_positions(model)
    pairs = [(i, j, s) for i, j, s in pos if j is not None]
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.6 * (1 + len(pairs)), 4.0), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, 1 + len(pairs)))
    flights = _orbit_flights(orbit, n)
    t1 = flights[0][0][0]
    # one position and several modes: a colour per mode (the contact of a soft stop shows)
    by_mode = len(pos) == 1 and len(model.mode_names) > 1
    mode_colour = {md: f"C{k}" for k, md in enumerate(model.mode_names)}
    names = list(dict.fromkeys(orbit.events))
    marker = dict(zip(names, _event_markers() * 4, strict=False))
    ax = axs[0]
    for c, (i, _, stop) in enumerate(pos):
        colour = f"C{c}"
        labelled: set[str] = set()
        for ts, ys, mode in flights:
            key = mode if by_mode else ""
            lab = None
            if key not in labelled:
                lab = general_symbol(model.states[i]) + (f" (mode {mode})" if by_mode else "")
                labelled.add(key)
            ax.plot(ts - t1, ys[:, i], color=mode_colour[mode] if by_mode else colour, lw=1.3,
                    label=lab)  # fmt: skip
        if stop is not None:
            ax.axhline(stop, ls="--", lw=0.8, color="0.4", label="stop" if c == 0 else None)
    seen: set[str] = set()
    for j, name in enumerate(orbit.events):
        for i, _, _ in pos:
            lab = name.replace("_", " ") if name not in seen else None
            ax.plot(orbit.t[j] - t1, orbit.y_minus[j][i], marker=marker[name], ls="none", color="k",
                    ms=6, label=lab)  # fmt: skip
            seen.add(name)
    ax.set_xlabel(f"$t - t_1$ ($t_1$ = {t1:.6g})" if orbit.n_events else "t")
    ax.set_ylabel(", ".join(general_symbol(model.states[i]) for i, _, _ in pos))
    ax.set_title("one period from the first event" if orbit.n_events else "one period")
    tidy_ticks(ax)
    ax.legend(fontsize="small", loc="best")
    for k, (i, v, stop) in enumerate(pairs):
        ax = axs[1 + k]
        for _, ys, mode in flights:
            ax.plot(ys[:, i], ys[:, v], color=mode_colour[mode] if by_mode else "C0", lw=1.3)
        if stop is not None:
            ax.axvline(stop, ls="--", lw=0.8, color="0.4", label="stop")
        seen = set()
        for j, name in enumerate(orbit.events):
            a, b = orbit.y_minus[j], orbit.y_plus[j]
            lab = name.replace("_", " ") if name not in seen else None
            seen.add(name)
            if np.any(a != b):
                ax.plot([a[i], b[i]], [a[v], b[v]], ls=":", lw=0.9, color="0.3")
            ax.plot(a[i], a[v], marker=marker[name], color="k", ls="none", ms=6, label=lab)
            if np.any(a != b):  # no jump: before and after are the same point
                ax.plot(b[i], b[v], marker=marker[name], mfc="white", mec="k", ls="none", ms=6)
        ax.set_xlabel(general_symbol(model.states[i]))
        ax.set_ylabel(general_symbol(model.states[v]))
        ax.set_title(
            f"phase plane ({general_symbol(model.states[i])}, {general_symbol(model.states[v])})"
        )
        tidy_ticks(ax, nbins=4)
        jumps = any(np.any(a != b) for a, b in zip(orbit.y_minus, orbit.y_plus, strict=True))
        if orbit.n_events and not jumps:
            ax.legend(fontsize="small", loc="best")
        elif orbit.n_events:
            ax.legend(fontsize="small", loc="best", title="filled: before, open: after",
                      title_fontsize="x-small")  # fmt: skip
    # two lines: the verdict alone is as wide as a two-panel figure
    fig.suptitle(f"{model_title(model)}: periodic orbit\n{_orbit_verdict(orbit, spectrum)}")
    return fig


def _orbit_verdict(orbit: Any, spectrum: Any = None) -> str:
    """'P = ..., max |multiplier| = ... (stable)' or the delayed rate, for the title."""
    P = f"P = {float(orbit.period):.6g}"
    if spectrum is not None:
        verdict = "stable" if spectrum.stable else "unstable"
        return f"{P}, contraction per period under the delays {spectrum.rate:.4g} ({verdict})"
    mu = getattr(orbit, "multipliers", None)
    if mu is None or not np.all(np.isfinite(mu)):
        return P
    delays = " with the delays frozen" if getattr(orbit, "delay_multiples", ()) else ""
    verdict = "stable" if orbit.stable else "unstable"
    mu_max = float(np.max(np.abs(orbit.nontrivial_multipliers)))
    return f"{P}, max |multiplier| = {mu_max:.4g} ({verdict}{delays})"


def _general_branch_values(orbits: Any, rates: Any, var: str) -> tuple[np.ndarray, str]:
    """The (n_points, columns) values of ``var`` on a branch's orbits and its axis label."""
    from .errors import ParameterError

    model = orbits[0].model
    imp = [ev for ev in model.events if ev.impact is not None]
    if var == "speed":
        y = np.array([o.speeds for o in orbits], dtype=float)
        if imp and set(orbits[0].events) <= {ev.name for ev in imp}:
            v = general_symbol(model.states[imp[0].impact.velocity]).strip("$")
            return y, f"impact velocity ${v}_-$ (into the stop)"
        return y, "event speed dg/dt"
    if var == "t":
        return np.array([o.t for o in orbits], dtype=float), "event time t"
    if var == "margin":
        return np.array([o.margin for o in orbits], dtype=float)[
            :, None
        ], "margin (closest approach)"
    if var == "max_abs_multiplier":
        mu = np.array([np.max(np.abs(o.multipliers)) for o in orbits], dtype=float)
        frozen = " (delays frozen)" if model.delays else ""
        return mu[:, None], f"max |multiplier|{frozen}"
    if var == "rate":
        rates = np.full(len(orbits), np.nan) if rates is None else rates
        return np.asarray(rates, dtype=float)[:, None], "contraction per period (delays)"
    if var in model.states:
        i = model.states.index(var)
        return np.array(
            [o.y_minus[:, i] for o in orbits], dtype=float
        ), f"{general_symbol(var)} before each event"
    raise ParameterError(
        "var", var, "must be speed, t, margin, max_abs_multiplier, rate or a state's name"
    )


def general_branch(br: Any, ax: Any = None, var: str = "speed", special: bool = True) -> list[Any]:
    """A general model's continued branch: stable parts solid, unstable dashed, special points.

    One curve per event of the orbit's sequence (a colour each, labelled with the event's
    name when the sequence has several), against the continued parameter named with its
    symbol (:func:`general_symbol`). The special points (folds, period doublings,
    Neimark-Sacker points, grazings, changes of the delayed stability) are marked with the
    markers of :func:`branch` at their located parameter values.

    Parameters
    ----------
    br : GeneralBranch
        From :func:`~vibroimpact.analysis.general.continue_general_orbit`.
    ax : matplotlib Axes, optional
    var : str
        'speed' (default: each event's crossing speed dg/dt, for a rigid stop the impact
        velocity), 't' (event times), a state's name (its value before each event), or
        'margin', 'max_abs_multiplier', 'rate' (one curve).
    special : bool
        Mark the special points.

    Returns
    -------
    list of Line2D
        The curve segments, then one marker set per special point.
    """
    ax = _new_axes(ax)
    x = np.asarray(br.values, dtype=float)
    y, ylabel = _general_branch_values(br.orbits, br.rates, var)
    y = y.reshape(x.size, -1)
    stable = np.asarray(br.stable, dtype=bool)
    events = br.orbits[0].events
    several = y.shape[1] > 1 and var in ("speed", "t") or var in br.orbits[0].model.states
    cuts = [0] + [i for i in range(1, x.size) if stable[i] != stable[i - 1]] + [x.size]
    drawn: list[Any] = []
    seen: set[tuple[int, bool]] = set()
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        st = bool(stable[a])
        hi = min(b + 1, x.size)
        for col in range(y.shape[1]):
            colour = f"C{col % 10}" if several else "C3"
            lab = None
            if (col if several else 0, st) not in seen and (several or col == 0):
                who = events[col].replace("_", " ") if several and col < len(events) else "branch"
                lab = f"{who} ({'stable' if st else 'unstable'})"
                seen.add((col if several else 0, st))
            (line,) = ax.plot(x[a:hi], y[a:hi, col], color=colour,
                              linestyle="-" if st else "--", lw=1.2, label=lab)  # fmt: skip
            drawn.append(line)
    values: dict[str, list[str]] = {}
    for sp in br.special if special else ():
        values.setdefault(sp.kind, []).append(f"{sp.value:.6g}")
    for sp in br.special if special else ():
        yy = _general_branch_values((sp.orbit,), None, var)[0].ravel()
        lab = None
        if sp.kind in values:  # the first of its kind names every value of its kind
            shown = values.pop(sp.kind)
            more = ", ..." if len(shown) > 3 else ""
            lab = (f"{sp.kind.replace('_', ' ')} at {general_symbol(br.parameter)} = "
                   f"{', '.join(shown[:3])}{more}")  # fmt: skip
        (mk,) = ax.plot(np.full(yy.size, float(sp.value)), yy,
                        marker=_BRANCH_MARKERS.get(sp.kind, "*"), linestyle="none",
                        color="k", markersize=7, label=lab)  # fmt: skip
        drawn.append(mk)
    if not ax.get_xlabel():
        ax.set_xlabel(general_symbol(br.parameter))
    if not ax.get_ylabel():
        ax.set_ylabel(ylabel)
    if not ax.get_title():
        ax.set_title(
            f"{model_title(br.orbits[0].model)}: branch continued in {general_symbol(br.parameter)}"
        )
    tidy_ticks(ax)
    ax.legend(loc="best", fontsize="small")
    return drawn


def general_branch_figure(br: Any, var: str = "speed", fig: Any = None) -> Any:
    """A general branch and its stability: :func:`general_branch` above, the stability below.

    The lower panel shares the parameter axis: the delayed rate (the contraction per period
    under the delays) where the branch computed it, else the largest Floquet multiplier's
    modulus, with the stability boundary 1 and the special points' parameter values as
    dotted lines.

    Parameters
    ----------
    br : GeneralBranch
    var : str
        The upper panel's quantity (see :func:`general_branch`).
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    general_branch(br, ax=top, var=var)
    rates = None if br.rates is None else np.asarray(br.rates, dtype=float)
    which = "rate" if rates is not None and np.any(np.isfinite(rates)) else "max_abs_multiplier"
    general_branch(br, ax=bottom, var=which, special=False)
    y = _general_branch_values(br.orbits, br.rates, which)[0]
    y = y[np.isfinite(y) & (y > 0)]
    # near a grazing the multipliers grow without bound (the saltation's 1 / speed): log scale
    if y.size and np.max(y) > 20.0 * np.min(y):
        bottom.set_yscale("log")
    bottom.axhline(1.0, color="0.3", lw=0.8, label="stability boundary")
    for sp in br.special:
        bottom.axvline(float(sp.value), color="0.5", ls=":", lw=0.9)
    bottom.set_title("")
    bottom.legend(loc="best", fontsize="small")
    top.set_xlabel("")
    return fig


__all__ += ["general_orbit", "general_branch", "general_branch_figure", "general_symbol"]
