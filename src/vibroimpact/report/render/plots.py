"""The report's figures as matplotlib Figures (not registered with pyplot), one function each."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..base import Reproduction

__all__ = ["FILES", "build_figures"]

#: The figures of the report (file name -> section), in order.
FILES: dict[str, int] = {
    "figure3.png": 2,
    "figure8.png": 3,
    "stability_chart.png": 6,
    "optimum_vs_paper.png": 6,
    "supervisor.png": 6,
    "bifurcation.png": 7,
}


def _figure(w: float, h: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), layout="constrained")


def _transient(
    traj: Any,
    ax: Any,
    mu: float | None = None,
    shade: bool = False,
    settled: Sequence[float | None] = (),
) -> Any:
    from ...plot import transient

    drawn = transient(traj, ax=ax, mu=mu)
    if not shade:
        for a in drawn:
            if a.get_label() in ("loop on", "_nolegend_") and not hasattr(a, "get_xdata"):
                a.remove()
    colors = [a.get_color() for a in drawn if hasattr(a, "get_xdata")]
    for i, ts in enumerate(settled):
        if ts is not None:
            ax.axvline(
                ts,
                color=colors[i] if i < len(colors) else "k",
                linestyle="--",
                linewidth=0.8,
                label=f"settled: {ts:.1f} s",
            )
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, fontsize=8, loc="upper right")
    return drawn


def _phase(traj: Any, ax: Any, dof: int) -> None:
    """Draw the phase plane of the whole run, with its last delay T over it (the orbit)."""
    from ...plot import phase_plane

    line = phase_plane(traj, ax=ax, dof=dof)[0]
    line.set_label("from rest")
    line.set_linewidth(0.8)
    last = phase_plane(traj, ax=ax, dof=dof, t_range=(traj.t_end - traj.T, traj.t_end))[0]
    last.set_color("tab:red")
    last.set_linewidth(2.0)
    last.set_label("last period")
    ax.legend(handles=[line, last], fontsize=8, loc="lower left")


def figure3(rep: Reproduction) -> Any:
    """Return figure 3 redone: transients and phase planes of the 1-DOF system."""
    fig = _figure(12, 8)
    axs = fig.subplots(2, 2, width_ratios=[1.7, 1])
    for row, case in enumerate(("no_loop", "loop")):
        tr = rep.runs[f"fig3.{case}"]
        q = tr.model.q
        _transient(tr, axs[row, 0], settled=[rep.value(f"1dof.settling_time.{case}")])
        _phase(tr, axs[row, 1], 0)
        tag = "a" if row == 0 else "b"
        axs[row, 0].set_title(f"({tag}) p = {tr.model.p:g}, q = {q:g}: |x(t) - x(t-T)|")
        axs[row, 1].set_title(f"({tag}) phase plane, p = {tr.model.p:g}, q = {q:g}")
    fig.suptitle("Figure 3 redone: 1-DOF system of section 3.2, from rest")
    return fig


def figure8(rep: Reproduction) -> Any:
    """Return figure 8 redone: the 2-DOF system, both masses."""
    fig = _figure(15, 8)
    axs = fig.subplots(2, 3, width_ratios=[1.6, 1, 1])
    for row, case in enumerate(("no_loop", "loop")):
        tr = rep.runs[f"fig8.{case}"]
        keys = [f"2dof.settling_time.{case}.m1", f"2dof.settling_time.{case}.m2"]
        _transient(tr, axs[row, 0], settled=[rep.value(k) for k in keys])
        for d in (0, 1):
            _phase(tr, axs[row, 1 + d], d)
        tag = "a" if row == 0 else "b"
        axs[row, 0].set_title(
            f"({tag}) p = {tr.model.p:g}, q = {tr.model.q:g}: |x_i(t) - x_i(t-T)|"
        )
        for d in (0, 1):
            axs[row, 1 + d].set_title(f"({tag}) phase plane of mass {d + 1}")
    fig.suptitle("Figure 8 redone: 2-DOF system of section 4 (loop on mass 2), from rest")
    return fig


def stability_chart(rep: Reproduction) -> Any:
    """Return the (p, q) stability chart with the no-loop, paper and optimum points."""
    m1 = rep.models["1dof"]
    ch = rep.chart
    fig = _figure(8, 6)
    ax = fig.subplots()
    P, Q = np.meshgrid(ch.p, ch.q, indexing="ij")
    rate = np.asarray(ch.rate, dtype=float)
    levels = np.linspace(float(np.nanmin(rate)), float(np.nanmax(rate)), 21)
    cs = ax.contourf(P, Q, rate, levels=levels, cmap="viridis")
    cbar = fig.colorbar(cs, ax=ax)
    cbar.set_label("contraction per period (exact rate)")
    if np.nanmin(rate) < 1.0 < np.nanmax(rate):
        ax.contour(P, Q, rate, levels=[1.0], colors="w", linewidths=2.0)
        ax.contourf(P, Q, rate, levels=[1.0, np.inf], colors="none", hatches=["//"])
    ax.plot([], [], color="w", linewidth=2.0, label="rate = 1 (stable inside: rate < 1)")
    no_loop = rep.value("design.no_loop.rate")
    ax.plot(0.0, 0.0, "x", color="k", markersize=9, label=f"no loop: {no_loop:.4f}")
    q_paper = rep.runs["design.paper"].model.q
    ax.plot(
        m1.p,
        q_paper,
        "o",
        color="tab:red",
        markersize=8,
        label=f"paper (p, q) = ({m1.p:g}, {q_paper:g}): "
        f"{rep.value('design.paper_choice.rate'):.4f}",
    )
    ax.plot(
        rep.design.p,
        rep.design.q,
        "*",
        color="tab:orange",
        markersize=14,
        markeredgecolor="k",
        clip_on=False,
        label=f"optimum ({rep.design.p:.3g}, {rep.design.q:.3g}): {rep.design.rate:.4f}",
    )
    ax.set_xlabel("p [N/m]")
    ax.set_ylabel("q [Ns/m]")
    ax.set_title(f"1-DOF: exact contraction per period over (p, q), {ch.p.size} x {ch.q.size} grid")
    ax.legend(fontsize=8, loc="upper right", framealpha=0.9)
    return fig


def optimum_vs_paper(rep: Reproduction) -> Any:
    """Return the runs from rest at the paper's loop and at the optimal loop."""
    from ...plot import time_history

    fig = _figure(13, 7.5)
    axs = fig.subplots(2, 2, width_ratios=[1, 1.3])
    for row, key in enumerate(("paper", "optimum")):
        tr = rep.runs[f"design.{key}"]
        ekey = "paper_choice" if key == "paper" else key
        time_history(tr, ax=axs[row, 0])
        _transient(tr, axs[row, 1], settled=[rep.value(f"design.{ekey}.settling_time")])
        name = "paper's choice" if key == "paper" else "optimum"
        axs[row, 0].set_title(f"{name}: p = {tr.model.p:.3g}, q = {tr.model.q:.3g}")
        axs[row, 1].set_title(
            f"{name}: |x(t) - x(t-T)|, rate {rep.value(f'design.{ekey}.rate'):.4f} per period"
        )
    fig.suptitle("1-DOF from rest: the paper's loop against the optimal loop")
    return fig


def supervisor(rep: Reproduction) -> Any:
    """Return the supervised run: the loop switching on at a kick and off once periodic."""
    from ...plot import time_history

    tr = rep.runs["supervisor"]
    kick_t = rep.settings.kick_t
    fig = _figure(12, 7)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    time_history(tr, ax=ax1)
    label = "loop on"
    for a, b in np.asarray(tr.loop_intervals, dtype=float).reshape(-1, 2):
        ax1.axvspan(a, b, color="tab:green", alpha=0.15, linewidth=0, label=label)
        label = "_nolegend_"
    _transient(tr, ax2, shade=True, settled=[rep.value("supervisor.settling_after_kick")])
    for ax in (ax1, ax2):
        ax.axvline(
            kick_t, color="tab:red", linewidth=1.0, label=f"kick dv = {rep.settings.kick_dv:g} m/s"
        )
    ax1.set_xlabel("")  # the time axis is shared: its label is on the lower panel
    ax1.legend(fontsize=8, loc="lower right", framealpha=0.9)
    ax2.set_title("distance from T-periodic, |x(t) - x(t-T)|")
    h, lab = ax2.get_legend_handles_labels()
    ax2.legend(h, lab, fontsize=8, loc="upper right")
    ax1.set_title(
        f"supervised loop (q = {tr.model.q:g}): on at |x(t)-x(t-T)| > 10 mu, "
        "off once below mu for one T"
    )
    fig.suptitle("1-DOF: the loop supervisor switching on at a disturbance and off once periodic")
    return fig


def bifurcation(rep: Reproduction) -> Any:
    """Return the bifurcation diagram of the uncontrolled 1-DOF system."""
    from ...plot import bifurcation_diagram, parameter_label

    ds = rep.bifurcation
    fig = _figure(10, 5.5)
    ax = fig.subplots()
    bifurcation_diagram(ds, ax=ax, var="v_minus", mark=rep.value("bifurcation.mark"))
    ax.set_xlabel(parameter_label("omega_ratio"))
    ax.set_ylabel(r"$v_-$ of the last impacts [m/s]")
    ax.set_title(
        f"1-DOF without the loop: {ds['v_minus'].sizes['impact']} last impacts after "
        f"{rep.settings.bifurcation_transient_periods} periods, "
        f"{int(ds['omega_ratio'].size)} values of "
        r"$\omega/\alpha$"
    )
    ax.legend(fontsize=8)
    return fig


_BUILDERS: dict[str, Callable[[Reproduction], Any]] = {
    "figure3.png": figure3,
    "figure8.png": figure8,
    "stability_chart.png": stability_chart,
    "optimum_vs_paper.png": optimum_vs_paper,
    "supervisor.png": supervisor,
    "bifurcation.png": bifurcation,
}


def build_figures(rep: Reproduction) -> dict[str, Any]:
    """Return the report's figures as matplotlib Figures, by file name (see :data:`FILES`)."""
    return {name: _BUILDERS[name](rep) for name in FILES}
