"""Writing the reproduction report: figures (PNG), ``report.md``, ``report.html``, ``results.json``.

:func:`write_report` takes a :class:`~vibroimpact.report.Reproduction` (the computations, see
:mod:`vibroimpact.report`) and writes, into a new directory that replaces ``out`` only once
complete:

* ``report.md`` and ``report.html`` with the same content (built once as a list of blocks); the
  Markdown references the PNG files, the HTML embeds them as ``data:image/png;base64`` URIs, so
  it is self-contained;
* one PNG per figure;
* ``results.json``: every number of the report as ``{"key", "label", "paper", "ours",
  "method", "parameters", "unit", "note"}`` entries, with the settings and timings.

Every file is written through :func:`vibroimpact.io.atomic_path` into a fresh sibling directory
of ``out``, which is then renamed to ``out``; an existing ``out`` is replaced only if it is empty
or holds an earlier report. Nothing is printed; progress goes to an optional callback.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import re
import secrets
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError
from .report import PLOT_READING, SECTIONS, Reproduction

__all__ = [
    "FORMAT_NAME",
    "FILES",
    "check_output_dir",
    "build_figures",
    "build_document",
    "to_markdown",
    "to_html",
    "results_json",
    "write_report",
]

FORMAT_NAME = "vibroimpact-reproduction"
FORMAT_VERSION = 1

#: The figures of the report (file name -> section), in order.
FILES: dict[str, int] = {
    "figure3.png": 2,
    "figure8.png": 3,
    "stability_chart.png": 6,
    "optimum_vs_paper.png": 6,
    "supervisor.png": 6,
    "bifurcation.png": 7,
}

_DPI = 100


# --- formatting --------------------------------------------------------------------------------
def fmt(v: Any, digits: int = 4, unit: str = "") -> str:
    """A number for the text: ``digits`` significant digits; None -> 'n/a'."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, np.integer)):
        out = str(int(v))
    elif isinstance(v, (complex, np.complexfloating)):
        re_, im = float(v.real), float(v.imag)
        sign = "+" if im >= 0 else "-"
        out = f"{re_:.{digits}g} {sign} {abs(im):.{digits}g}i"
    elif isinstance(v, (float, np.floating)):
        x = float(v)
        if not math.isfinite(x):
            return "n/a"
        out = f"{x:.{digits}g}"
    else:
        out = str(v)
    return f"{out} {unit}" if unit else out


def _pairs(values: Sequence[complex], digits: int = 4) -> str:
    """Complex multipliers, conjugate pairs written once as a +- b i."""
    vals = [complex(v) for v in values]
    out, used = [], [False] * len(vals)
    for i, a in enumerate(vals):
        if used[i]:
            continue
        used[i] = True
        j = next(
            (
                k
                for k in range(i + 1, len(vals))
                if not used[k] and abs(vals[k] - a.conjugate()) <= 1e-9 * max(1, abs(a))
            ),
            None,
        )
        if j is not None and a.imag != 0:
            used[j] = True
            out.append(f"{a.real:.{digits}g} ± {abs(a.imag):.{digits}g}i")
        else:
            out.append(fmt(a, digits))
    return ", ".join(out)


# --- figures -----------------------------------------------------------------------------------
def _figure(w: float, h: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), layout="constrained")


def _transient(traj, ax, mu=None, shade: bool = False, settled: Sequence[float | None] = ()):
    from .plot import transient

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


def _phase(traj, ax, dof: int):
    """The phase plane of the whole run, with its last delay T drawn over it (the orbit)."""
    from .plot import phase_plane

    line = phase_plane(traj, ax=ax, dof=dof)[0]
    line.set_label("from rest")
    line.set_linewidth(0.8)
    last = phase_plane(traj, ax=ax, dof=dof, t_range=(traj.t_end - traj.T, traj.t_end))[0]
    last.set_color("tab:red")
    last.set_linewidth(2.0)
    last.set_label("last period")
    ax.legend(handles=[line, last], fontsize=8, loc="lower left")


def _settled(rep: Reproduction, keys: Sequence[str]) -> list[float | None]:
    return [rep.value(k) for k in keys]


def build_figures(rep: Reproduction) -> dict[str, Any]:
    """The report's figures as matplotlib Figures (not registered with pyplot), by file name."""
    from .plot import bifurcation_diagram, time_history

    figs: dict[str, Any] = {}
    m1 = rep.models["1dof"]
    m2 = rep.models["2dof"]

    # figure 3: transients and phase planes, 1-DOF
    fig = _figure(12, 8)
    axs = fig.subplots(2, 2, width_ratios=[1.7, 1])
    for row, case in enumerate(("no_loop", "loop")):
        tr = rep.runs[f"fig3.{case}"]
        q = tr.model.q
        _transient(tr, axs[row, 0], settled=_settled(rep, [f"1dof.settling_time.{case}"]))
        _phase(tr, axs[row, 1], 0)
        tag = "a" if row == 0 else "b"
        axs[row, 0].set_title(f"({tag}) p = {tr.model.p:g}, q = {q:g}: |x(t) - x(t-T)|")
        axs[row, 1].set_title(f"({tag}) phase plane, p = {tr.model.p:g}, q = {q:g}")
    fig.suptitle("Figure 3 redone: 1-DOF system of section 3.2, from rest")
    figs["figure3.png"] = fig

    # figure 8: 2-DOF, both masses
    fig = _figure(15, 8)
    axs = fig.subplots(2, 3, width_ratios=[1.6, 1, 1])
    for row, case in enumerate(("no_loop", "loop")):
        tr = rep.runs[f"fig8.{case}"]
        keys = [f"2dof.settling_time.{case}.m1", f"2dof.settling_time.{case}.m2"]
        _transient(tr, axs[row, 0], settled=_settled(rep, keys))
        for d in (0, 1):
            _phase(tr, axs[row, 1 + d], d)
        tag = "a" if row == 0 else "b"
        axs[row, 0].set_title(
            f"({tag}) p = {tr.model.p:g}, q = {tr.model.q:g}: |x_i(t) - x_i(t-T)|"
        )
        for d in (0, 1):
            axs[row, 1 + d].set_title(f"({tag}) phase plane of mass {d + 1}")
    fig.suptitle("Figure 8 redone: 2-DOF system of section 4 (loop on mass 2), from rest")
    figs["figure8.png"] = fig

    # stability chart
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
    ax.plot(
        0.0,
        0.0,
        "x",
        color="k",
        markersize=9,
        label=f"no loop: {rep.value('design.no_loop.rate'):.4f}",
    )
    ax.plot(
        m1.p,
        rep.runs["design.paper"].model.q,
        "o",
        color="tab:red",
        markersize=8,
        label=f"paper (p, q) = ({m1.p:g}, {rep.runs['design.paper'].model.q:g}): "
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
    figs["stability_chart.png"] = fig

    # optimum vs the paper's choice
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
    fig.suptitle("1-DOF from rest: the paper's loop against the optimal loop of the chart")
    figs["optimum_vs_paper.png"] = fig

    # supervisor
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
    ax1.legend(fontsize=8, loc="upper right")
    h, lab = ax2.get_legend_handles_labels()
    ax2.legend(h, lab, fontsize=8, loc="upper right")
    ax1.set_title(
        f"supervised loop (q = {tr.model.q:g}): on at |x(t)-x(t-T)| > 10 mu, "
        "off once below mu for one T"
    )
    fig.suptitle("1-DOF: the loop supervisor switching on at a disturbance and off once periodic")
    figs["supervisor.png"] = fig

    # bifurcation
    ds = rep.bifurcation
    fig = _figure(10, 5.5)
    ax = fig.subplots()
    bifurcation_diagram(ds, ax=ax, var="v_minus", mark=rep.value("bifurcation.mark"))
    ax.set_xlabel("omega / alpha")
    ax.set_ylabel("v- of the last impacts [m/s]")
    ax.set_title(
        f"1-DOF without the loop: {ds['v_minus'].sizes['impact']} last impacts after "
        f"{rep.settings.bifurcation_transient_periods} periods, "
        f"{int(ds['omega_ratio'].size)} values of omega/alpha"
    )
    ax.legend(fontsize=8)
    figs["bifurcation.png"] = fig
    del m2
    return figs


# --- the document ------------------------------------------------------------------------------
Block = tuple  # ("h1"|"h2"|"h3"|"p"|"list"|"table"|"figure"|"code", ...)

_UNITS_1DOF = {
    "m": "kg",
    "c1": "Ns/m",
    "k1": "N/m",
    "k2": "N/m",
    "y0": "m",
    "omega": "rad/s",
    "omega_ratio": "",
    "R": "",
    "s": "m",
    "p": "N/m",
    "q": "Ns/m",
    "k": "",
    "mu": "m",
    "c": "1/s",
    "alpha": "rad/s",
    "P0": "m/s^2",
    "S": "1/s^2",
    "Q": "1/s",
    "T": "s",
}
_UNITS_2DOF = {
    "m1": "kg",
    "m2": "kg",
    "c1": "Ns/m",
    "c2": "Ns/m",
    "f": "N",
    "k1": "N/m",
    "k2": "N/m",
    "P0": "N",
    "omega": "rad/s",
    "R": "",
    "s": "m",
    "p": "N/m",
    "q": "Ns/m",
    "p1": "N/m",
    "q1": "Ns/m",
    "k": "",
    "mu": "m",
    "b1": "1/s",
    "b2": "1/s",
    "F1": "m/s^2",
    "F2": "m/s^2",
    "alpha11_sq": "1/s^2",
    "alpha12_sq": "1/s^2",
    "alpha22_sq": "1/s^2",
    "P": "m/s^2",
    "S": "1/s^2",
    "Q": "1/s",
    "S1": "1/s^2",
    "Q1": "1/s",
    "T": "s",
}


def _system_table(rep: Reproduction, sysname: str) -> Block:
    """Parameters (left) beside the derived coefficients (right), one table."""
    units = _UNITS_1DOF if sysname == "1dof" else _UNITS_2DOF
    cols: dict[str, list[list[str]]] = {"parameter": [], "coefficient": []}
    params = {
        e.key.split(".")[-1] for e in rep.entries if e.key.startswith(f"{sysname}.parameter.")
    }
    eq = ""
    for e in rep.entries:
        for kind in ("parameter", "coefficient"):
            prefix = f"{sysname}.{kind}."
            if e.key.startswith(prefix):
                name = e.key[len(prefix) :]
                if kind == "coefficient":
                    eq = e.method.split("(")[-1].rstrip(")")
                    if name in params:
                        continue  # R, s, omega: the parameter itself
                cols[kind].append([f"`{name}`", fmt(e.ours, 7), units.get(name, "")])
    n = max(len(c) for c in cols.values())
    rows = []
    for i in range(n):
        left = cols["parameter"][i] if i < len(cols["parameter"]) else ["", "", ""]
        right = cols["coefficient"][i] if i < len(cols["coefficient"]) else ["", "", ""]
        rows.append(left + right)
    header = ["parameter (preset)", "value", "unit", f"coefficient ({eq})", "value", "unit"]
    return ("table", header, rows)


def _verdict(paper, ours, tol) -> str:
    if ours is None:
        return "not settled"
    return "reproduces" if abs(ours - paper) <= tol else "does **not** reproduce"


_CASE_COLUMNS = (
    ("1dof.no_loop", 0, "1-DOF, no loop"),
    ("1dof.loop", 0, "1-DOF, loop"),
    ("2dof.no_loop", 0, "m1, no loop"),
    ("2dof.no_loop", 1, "m2, no loop"),
    ("2dof.loop", 0, "m1, loop"),
    ("2dof.loop", 1, "m2, loop"),
)


def _case_key(case: str, i: int) -> str:
    sysname, loop = case.split(".")
    return f"{sysname}.settling_time.{loop}" + ("" if sysname == "1dof" else f".m{i + 1}")


def build_document(rep: Reproduction) -> list[Block]:
    """The report as blocks, rendered by :func:`to_markdown` and :func:`to_html`."""
    from .paper import PUBLISHED

    v = rep.value
    s = rep.settings
    m1, m2 = rep.models["1dof"], rep.models["2dof"]
    q1, q2 = PUBLISHED["1dof.q_loop"]["value"], PUBLISHED["2dof.q_loop"]["value"]
    pub = {k: d["value"] for k, d in PUBLISHED.items()}
    B: list[Block] = []
    mode = "quick" if s.quick else "full"
    B.append(
        (
            "h1",
            'Reproduction of Awrejcewicz & Tomczak, "One- and two-degree-of-freedom '
            'vibro-impact dynamics control"',
        )
    )
    B.append(
        (
            "p",
            f"Generated by `vibroimpact reproduce` (vibroimpact {rep.version}, {mode} "
            "mode). Every number below was computed in this run; the column *paper* holds "
            "the values printed in the paper (`vibroimpact.PUBLISHED`). All numbers are "
            "also in `results.json` (one entry per number, with the method and the "
            "parameters).",
        )
    )

    # key numbers
    rows = []
    for case, i, label in _CASE_COLUMNS:
        k = _case_key(case, i)
        rows.append(
            [
                f"settling time, {label} [s]",
                fmt(pub[k], 4),
                fmt(v(k), 4),
                _verdict(pub[k], v(k), PLOT_READING),
            ]
        )
    g0, gq = pub["1dof.abs_gamma.no_loop"], pub["1dof.abs_gamma.loop"]
    rows.append(
        [
            "|gamma|, 1-DOF, no loop (exact)",
            fmt(g0),
            fmt(v("1dof.abs_gamma.no_loop.floquet"), 6),
            _verdict(g0, v("1dof.abs_gamma.no_loop.floquet"), 1e-3),
        ]
    )
    rows.append(
        [
            "|gamma|, 1-DOF, loop: paper's formula (corrected)",
            fmt(gq),
            fmt(v("1dof.abs_gamma.loop.paper_formula"), 6),
            _verdict(gq, v("1dof.abs_gamma.loop.paper_formula"), 1e-3),
        ]
    )
    rows.append(
        [
            "|gamma|, 1-DOF, loop: exact (delayed spectrum)",
            fmt(gq),
            fmt(v("1dof.abs_gamma.loop.delayed_spectrum"), 6),
            _verdict(gq, v("1dof.abs_gamma.loop.delayed_spectrum"), 1e-3),
        ]
    )
    B.append(("h2", "Key numbers"))
    B.append(("table", ["quantity", "paper", "ours", "verdict"], rows))
    B.append(
        (
            "p",
            f"A settling time reproduces when it is within {PLOT_READING} s of the "
            "paper's (its times are read off plots); |gamma| within 1e-3 (the paper "
            "prints 3 digits).",
        )
    )

    # 1. systems and start
    B.append(("h2", "1. The two systems and the start state"))
    B.append(
        (
            "p",
            "**1-DOF system** (section 3.2, eq. 1, preset `paper-1dof`): a mass on a "
            "spring k1 to the ground and k2 to a kinematic exciter y0 cos(omega t), a "
            "rigid stop at x = s with restitution R; the delay loop S[x - x(t-T)] + "
            "Q[x' - x'(t-T)], T = 2 pi k / omega.",
        )
    )
    B.append(_system_table(rep, "1dof"))
    B.append(
        (
            "p",
            "**2-DOF system** (section 4, eqs. 18-19, preset `paper-2dof`): mass 1 on "
            "k1 carries the force P0 cos(omega t), mass 2 is coupled by k2 and hits the "
            "stop x2 = s; the loop acts on mass 2.",
        )
    )
    B.append(_system_table(rep, "2dof"))
    B.append(("h3", "Start state"))
    B.append(
        (
            "p",
            "The paper gives no start state. We start **at rest at x = 0 at t = 0, with "
            "the history x(t) = 0, x'(t) = 0 for t < 0** (rest), for every run of "
            "sections 2, 3 and 6. The settling time (the time after which |x(t) - x(t-T)| "
            "< mu for good, mu = "
            f"{fmt(m1.mu)} m for the 1-DOF and {fmt(m2.mu)} m for the 2-DOF system) "
            "depends on the start; the table gives it from a few other starts, counted "
            "from the start.",
        )
    )
    header = ["start"] + [c[2] for c in _CASE_COLUMNS] + ["published times reproduced"]
    rows = [["**paper**"] + [fmt(pub[_case_key(c, i)], 4) for c, i, _ in _CASE_COLUMNS] + [""]]
    for sc in rep.starts:
        cells = []
        for c, i, _ in _CASE_COLUMNS:
            val = sc.settling[c][i]
            ok = val is not None and abs(val - pub[_case_key(c, i)]) <= PLOT_READING
            cells.append(fmt(val, 4) + (" ✓" if ok else ""))
        n_ok = v(f"start.{sc.key}.n_reproduced")
        rows.append([sc.label] + cells + [f"{n_ok} of {len(_CASE_COLUMNS)}"])
    B.append(("table", header, rows))
    B.append(
        (
            "p",
            f"(✓: within {PLOT_READING} s of the paper; 'loop': q = {q1:g} (1-DOF), "
            f"q = {q2:g} (2-DOF), p = 0.) The starts:",
        )
    )
    B.append(
        (
            "list",
            [
                f"**{sc.label}**: 1-DOF: {sc.description['1dof']}; 2-DOF: {sc.description['2dof']}."
                for sc in rep.starts
            ],
        )
    )
    best = max(rep.starts, key=lambda sc: v(f"start.{sc.key}.n_reproduced"))
    misses = [
        label
        for c, i, label in _CASE_COLUMNS
        if not (
            best.settling[c][i] is not None
            and abs(best.settling[c][i] - pub[_case_key(c, i)]) <= PLOT_READING
        )
    ]
    spread = []
    for c, i, label in _CASE_COLUMNS:
        vals = [sc.settling[c][i] for sc in rep.starts if sc.settling[c][i] is not None]
        if vals:
            spread.append(f"{label} {min(vals):.1f}-{max(vals):.1f} s")
    text = (
        f"The start **{best.label}** reproduces {v(f'start.{best.key}.n_reproduced')} of "
        f"the {len(_CASE_COLUMNS)} published settling times"
    )
    if misses:
        bad = []
        for c, i, label in _CASE_COLUMNS:
            if label in misses:
                bad.append(
                    f"{label}: {fmt(best.settling[c][i], 4)} s against "
                    f"{fmt(pub[_case_key(c, i)], 4)} s"
                )
        text += "; it does **not** reproduce " + "; ".join(bad)
        others = [sc for sc in rep.starts if sc is not best]
        fixes = [
            sc.label
            for sc in others
            for c, i, label in _CASE_COLUMNS
            if label in misses
            and sc.settling[c][i] is not None
            and abs(sc.settling[c][i] - pub[_case_key(c, i)]) <= PLOT_READING
        ]
        text += (
            ", and neither does any other start tried here"
            if not fixes
            else f" (reproduced from: {', '.join(sorted(set(fixes)))})"
        )
    widest = max(
        (
            max(vals) - min(vals)
            for vals in (
                [sc.settling[c][i] for sc in rep.starts if sc.settling[c][i] is not None]
                for c, i, _ in _CASE_COLUMNS
            )
            if vals
        ),
        default=0.0,
    )
    text += (
        ". Over the starts tried the times range over: " + "; ".join(spread) + f". So the "
        f"times move by up to {widest:.1f} s with the start"
    )
    text += (
        ", and the default start (rest) is the one that matches the paper best."
        if best.key == "rest"
        else f"; the start that matches the paper best is {best.label}, not the default."
    )
    B.append(("p", text))

    # 2. figure 3
    B.append(("h2", "2. Figure 3 redone (1-DOF)"))
    B.append(
        (
            "p",
            f"From rest, {fmt(s.t_end_1dof)} s, without the loop (p = q = 0) and with it "
            f"(p = 0, q = {q1:g}). Left: |x(t) - x(t-T)| on a log scale with the "
            f"threshold mu = {fmt(m1.mu)} m (dotted) and the settling time (dashed); "
            "right: the phase plane (x, x') with the stop x = s (dashed).",
        )
    )
    B.append(
        (
            "figure",
            "figure3.png",
            f"Figure 3 redone. Settling times: (a) {fmt(v('1dof.settling_time.no_loop'), 4)} s "
            f"(paper {fmt(pub['1dof.settling_time.no_loop'])} s), (b) "
            f"{fmt(v('1dof.settling_time.loop'), 4)} s (paper "
            f"{fmt(pub['1dof.settling_time.loop'])} s)." + _run_notes(rep, "1dof"),
        )
    )

    # 3. figure 8
    B.append(("h2", "3. Figure 8 redone (2-DOF)"))
    B.append(
        (
            "p",
            f"From rest, {fmt(s.t_end_2dof)} s, without the loop and with p = 0, "
            f"q = {q2:g} on mass 2. Left: |x_i(t) - x_i(t-T)| of both masses with mu = "
            f"{fmt(m2.mu)} m; middle and right: the phase planes of mass 1 and mass 2 (the "
            "stop acts on mass 2).",
        )
    )
    B.append(
        (
            "figure",
            "figure8.png",
            "Figure 8 redone. Settling times (m1, m2): (a) "
            f"{fmt(v('2dof.settling_time.no_loop.m1'), 4)} s, "
            f"{fmt(v('2dof.settling_time.no_loop.m2'), 4)} s (paper "
            f"{fmt(pub['2dof.settling_time.no_loop.m1'])} s, "
            f"{fmt(pub['2dof.settling_time.no_loop.m2'])} s); (b) "
            f"{fmt(v('2dof.settling_time.loop.m1'), 4)} s, "
            f"{fmt(v('2dof.settling_time.loop.m2'), 4)} s (paper "
            f"{fmt(pub['2dof.settling_time.loop.m1'])} s, "
            f"{fmt(pub['2dof.settling_time.loop.m2'])} s)." + _run_notes(rep, "2dof"),
        )
    )

    # 4. table
    B.append(("h2", "4. Settling times and stability"))
    B.extend(_stability_blocks(rep, pub))

    # 5. corrections
    B.append(("h2", "5. The corrected formulas"))
    B.append(
        (
            "p",
            "The paper's 1-DOF analysis (eqs. 3-16) re-derived; docs/corrections.md has "
            "the derivations. Each item gives the check value computed in this run "
            "(paper's case, p = q = 0 unless stated).",
        )
    )
    items = []
    for c in rep.corrections:
        checks = "; ".join(
            f"{rep.entry(k).label} = {fmt(rep.entry(k).ours, 7, rep.entry(k).unit)}"
            for k in c.checks
        )
        item = f"**Eq. {c.equation}**: {c.verdict}. Printed: `{c.printed}`."
        if c.corrected not in ("unchanged",):
            item += f" Corrected: `{c.corrected}`."
        item += f" Check: {checks}."
        items.append(item)
    B.append(("list", items))

    # 6. beyond
    B.extend(_design_blocks(rep, pub))

    # 7. bifurcation
    B.append(("h2", "7. Bifurcation diagram (1-DOF, no loop)"))
    counts = v("bifurcation.classification")
    B.append(
        (
            "p",
            f"`vibroimpact.sweep` over omega/alpha in [{fmt(s.bifurcation[0])}, "
            f"{fmt(s.bifurcation[1])}] ({v('bifurcation.points')} values), each from rest "
            f"without the loop for {s.bifurcation_transient_periods} excitation periods, "
            f"then the v- of the last {s.bifurcation_keep} impacts. Classification of the "
            "points: "
            + ", ".join(f"{k}: {n}" for k, n in counts.items())
            + "; impacts per excitation period in the kept window: "
            + ", ".join(f"{k}: {n} points" for k, n in v("bifurcation.impacts_per_period").items())
            + f". The dashed line marks the paper's operating point omega/alpha = "
            f"{fmt(v('bifurcation.mark'))}.",
        )
    )
    B.append(
        (
            "figure",
            "bifurcation.png",
            "Bifurcation diagram: v- of the last impacts against "
            "omega/alpha (the uncontrolled 1-DOF system).",
        )
    )

    # run information
    B.append(("h2", "Run information"))
    rows = [[f"{i + 1}. {name}", fmt(rep.timings.get(name), 3)] for i, name in enumerate(SECTIONS)]
    if "writing the report" in rep.timings:
        rows.append(["writing the report (figures)", fmt(rep.timings["writing the report"], 3)])
    rows.append(["total", fmt(sum(rep.timings.values()), 3)])
    B.append(("table", ["section", "time [s]"], rows))
    engines = sorted({str(tr.info.get("engine", "")) for tr in rep.runs.values()})
    B.append(
        (
            "p",
            f"Mode: {mode}. Engines used: {', '.join(engines)}. Settings: "
            + ", ".join(f"{k} = {val}" for k, val in rep.settings.to_json().items())
            + ".",
        )
    )
    return B


def _run_notes(rep: Reproduction, sysname: str) -> str:
    notes = []
    for case in ("no_loop", "loop"):
        e = rep.entry(f"{sysname}.run.{case}.t_end")
        if e.note:
            notes.append(f" ({case.replace('_', ' ')}: {e.note})")
    return "".join(notes)


def _stability_blocks(rep: Reproduction, pub: dict[str, Any]) -> list[Block]:
    v = rep.value
    s = rep.settings
    m1 = rep.models["1dof"]
    B: list[Block] = []
    header = [
        "quantity",
        "paper",
        "paper's formula (ours)",
        "exact / simulated (ours)",
        "measured (ours)",
        "note",
    ]
    rows = []
    for case, i, label in _CASE_COLUMNS:
        k = _case_key(case, i)
        note = rep.entry(k).note
        if k == "2dof.settling_time.loop.m1" and "NOT" in note:
            note += (
                ": every other 2-DOF time reproduces from the same start, and no start "
                "tried in section 1 gives it, so the start is not the cause; the paper's "
                "value may be a misreading of its fig. 8b"
            )
        rows.append(
            [
                f"settling time, {label} [s]",
                fmt(pub[k], 4),
                "—",
                fmt(v(k), 4) + " (simulation)",
                "—",
                note,
            ]
        )
    g0, gq = pub["1dof.abs_gamma.no_loop"], pub["1dof.abs_gamma.loop"]
    rows.append(
        [
            "|gamma|, 1-DOF, p = q = 0",
            fmt(g0),
            fmt(v("1dof.abs_gamma.no_loop.paper_formula"), 6) + " (eq. 15 corrected)",
            fmt(v("1dof.abs_gamma.no_loop.floquet"), 6)
            + " (Floquet: "
            + _pairs(v("1dof.multipliers.no_loop.floquet"))
            + ")",
            fmt(v("1dof.abs_gamma.no_loop.measured"), 6),
            f"reproduces (the paper truncates); = R e^(-beta c) = "
            f"{fmt(v('1dof.abs_gamma.no_loop.closed_form'), 6)}; eq. (15) read literally gives "
            f"{fmt(v('1dof.abs_gamma.no_loop.printed_eq15'), 4)}",
        ]
    )
    rows.append(
        [
            f"|gamma|, 1-DOF, p = 0, q = {rep.runs['fig3.loop'].model.q:g}",
            fmt(gq),
            fmt(v("1dof.abs_gamma.loop.paper_formula"), 6) + " (eq. 15 corrected, h_e of eq. 8)",
            fmt(v("1dof.abs_gamma.loop.delayed_spectrum"), 6) + " (delayed spectrum rate; pieces A "
            f"{fmt(v('1dof.abs_gamma.loop.radius_A'), 5)}, B "
            f"{fmt(v('1dof.abs_gamma.loop.radius_B'), 5)})",
            fmt(v("1dof.abs_gamma.loop.measured"), 6),
            "does **not** reproduce, see below",
        ]
    )
    B.append(("table", header, rows))
    B.append(
        (
            "p",
            "Methods. *Paper's formula*: `analysis.paper_characteristic`, eqs. (15)-(16) "
            "with the b1 -> b2 typo corrected, evaluated on the orbit (9) of the "
            "equivalent linear system (8). *Exact* without the loop: the Floquet "
            "multipliers of the periodic orbit found by Newton shooting on the exact "
            "flow (`find_periodic_orbit`, `floquet_multipliers`). *Exact* with the loop: "
            "the asymptotic contraction per period of the linearised delayed hybrid "
            f"system (`delayed_spectrum`, Chebyshev degree {s.spectrum_N}); its map is "
            "piecewise linear (piece A: the impact comes before the delayed velocity "
            "jump, B: after). *Measured*: `measured_contraction`, a stride-2 Prony fit "
            "to the v- of the impacts of a run started on the orbit with a velocity kick "
            f"of {fmt(s.measure_dv)} m/s ({s.measure_periods} periods, rtol 1e-13).",
        )
    )
    B.append(
        (
            "p",
            f"**Why {fmt(gq)} cannot come from the paper's own formula.** The coefficients "
            "(16) satisfy b2 = -lambda v-/omega and b0 = R lambda e^(-4 beta h_e) v+/omega, "
            "so gamma1 gamma2 = R^2 e^(-4 beta h_e) and a complex pair has |gamma| = "
            "R e^(-2 beta h_e): the loop enters eq. (15) only through h_e (and alpha_e). "
            f"|gamma| = {fmt(gq)} would need h_e = {fmt(v('1dof.h_e.needed_for_paper'), 4)}"
            f", but eq. (8) with p = 0 gives h_e = {fmt(v('1dof.h_e.loop.eq8'), 6)}, and "
            f"no delay T can push it past c/2 + |Q| = {fmt(v('1dof.h_e.max_with_loop'), 4)}"
            ". With the exact DDE root instead of eq. (8) the formula gives "
            f"{fmt(v('1dof.abs_gamma.loop.paper_formula_dde'), 6)}; eq. (15) read "
            f"literally gives {fmt(v('1dof.abs_gamma.loop.printed_eq15'), 4)} (and "
            f"{fmt(v('1dof.abs_gamma.no_loop.printed_eq15'), 4)} without the loop, so the "
            "typo does not explain the pair either). The loop does speed up the "
            f"convergence: the exact rate is {fmt(v('1dof.abs_gamma.loop.delayed_spectrum'), 4)}"
            f" against {fmt(v('1dof.abs_gamma.no_loop.floquet'), 4)} without it, "
            f"confirmed by the simulation, but by less than the paper's {fmt(gq)} "
            "and by more than eq. (8) predicts (the equivalent linearisation averages over "
            "a slowly varying oscillation; an impact perturbation changes sign every "
            "period).",
        )
    )
    B.append(("h3", "2-DOF multipliers (the paper gives none)"))
    rows = [
        [
            "p = q = 0",
            _pairs(v("2dof.multipliers.no_loop.floquet")),
            fmt(v("2dof.abs_gamma.no_loop.floquet"), 6),
            "Floquet multipliers (exact)",
        ],
        [
            f"p = 0, q = {rep.runs['fig8.loop'].model.q:g}, piece A",
            _pairs(v("2dof.multipliers.loop.A")),
            fmt(v("2dof.abs_gamma.loop.radius_A"), 6),
            "delayed spectrum, dominant multipliers",
        ],
        [
            f"p = 0, q = {rep.runs['fig8.loop'].model.q:g}, piece B",
            _pairs(v("2dof.multipliers.loop.B")),
            fmt(v("2dof.abs_gamma.loop.radius_B"), 6),
            "delayed spectrum, dominant multipliers",
        ],
        [
            f"p = 0, q = {rep.runs['fig8.loop'].model.q:g}, piecewise map",
            "—",
            fmt(v("2dof.abs_gamma.loop.delayed_spectrum"), 6),
            "asymptotic contraction per period (rate)",
        ],
    ]
    B.append(("table", ["case", "multipliers", "max modulus / rate", "method"], rows))
    del m1
    return B


def _design_blocks(rep: Reproduction, pub: dict[str, Any]) -> list[Block]:
    v = rep.value
    s = rep.settings
    d = rep.design
    B: list[Block] = [("h2", "6. Beyond the paper")]
    B.append(("h3", "The (p, q) stability chart"))
    opt_note = rep.entry("design.optimum.q").note
    B.append(
        (
            "p",
            f"The exact contraction per period of the 1-DOF orbit (`stability_chart`, "
            f"{s.chart_p[2]} x {s.chart_q[2]} grid, p in [{fmt(s.chart_p[0])}, "
            f"{fmt(s.chart_p[1])}] N/m, q in [{fmt(s.chart_q[0])}, {fmt(s.chart_q[1])}] "
            f"Ns/m). The orbit is stable (rate < 1) on "
            f"{fmt(100 * v('design.chart.stable_fraction'), 3)} % of the grid (rates "
            f"{fmt(v('design.chart.rate_min'), 4)} to {fmt(v('design.chart.rate_max'), 4)}"
            f"). `optimal_loop` refines the best grid point: p = {fmt(d.p, 4)} N/m, q = "
            f"{fmt(d.q, 4)} Ns/m{' (' + opt_note + ')' if opt_note else ''}, rate "
            f"{fmt(d.rate, 4)}, against {fmt(v('design.paper_choice.rate'), 4)} at the "
            f"paper's (p, q) and {fmt(d.rate_without_loop, 4)} without the loop.",
        )
    )
    B.append(
        (
            "figure",
            "stability_chart.png",
            "Exact contraction per period over (p, q); the "
            "white line is rate = 1 (hatched: unstable); markers: no loop, the paper's choice, "
            "the optimum.",
        )
    )
    B.append(("h3", "The optimum beside the paper's choice"))
    B.append(
        (
            "p",
            f"From rest, {fmt(s.t_end_1dof)} s: the paper's loop settles at "
            f"{fmt(v('design.paper_choice.settling_time'), 4)} s, the optimal loop at "
            f"{fmt(v('design.optimum.settling_time'), 4)} s (no loop: "
            f"{fmt(v('1dof.settling_time.no_loop'), 4)} s)."
            + "".join(
                f" ({rep.entry(f'design.{k}.t_end').note})"
                for k in ("paper_choice", "optimum")
                if rep.entry(f"design.{k}.t_end").note
            ),
        )
    )
    B.append(
        (
            "figure",
            "optimum_vs_paper.png",
            "Time history and |x(t) - x(t-T)| for the "
            "paper's loop (top) and the optimal loop (bottom).",
        )
    )
    B.append(("h3", "The loop supervisor"))
    iv = v("supervisor.loop_intervals")
    spans = ", ".join(f"[{a:.2f}, {b:.2f}] s" for a, b in iv)
    B.append(
        (
            "p",
            f"The paper switches the loop on at a disturbance and off once the motion is "
            f"periodic. Run: q = {rep.runs['supervisor'].model.q:g}, loop='supervised' "
            f"(on when |x(t) - x(t-T)| > 10 mu, off once below mu for one T), a velocity "
            f"kick of {fmt(s.kick_dv)} m/s at t = {fmt(s.kick_t)} s, "
            f"{fmt(s.t_end_supervised)} s from rest. The loop was on during {spans}: on at "
            "the start (the transient from rest is a disturbance), off once settled, on "
            f"again at the kick and off at {fmt(v('supervisor.loop_off_after_kick'), 5)} s."
            f" After the kick the motion settles at "
            f"{fmt(v('supervisor.settling_after_kick'), 5)} s "
            f"({fmt(v('supervisor.settling_since_kick'), 4)} s after the kick), against "
            f"{fmt(v('supervisor.settling_after_kick_no_loop'), 5)} s "
            f"({fmt(v('supervisor.settling_since_kick_no_loop'), 4)} s) for the same run "
            "with the loop off.",
        )
    )
    B.append(
        (
            "figure",
            "supervisor.png",
            "The supervised loop: displacement (top) and "
            "|x(t) - x(t-T)| (bottom); green bands: loop on; red line: the kick.",
        )
    )
    return B


# --- renderers ----------------------------------------------------------------------------------
def _inline_html(text: str) -> str:
    t = html.escape(text, quote=False)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    t = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)
    t = re.sub(r"(?<![\w*])\*([^*\s][^*]*)\*(?![\w*])", r"<em>\1</em>", t)
    return t


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def to_markdown(blocks: list[Block]) -> str:
    """Markdown; figures reference the PNG files next to it."""
    out: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + b[1])
        elif kind == "p":
            out.append(b[1])
        elif kind == "list":
            out.append("\n".join(f"- {item}" for item in b[1]))
        elif kind == "table":
            header, rows = b[1], b[2]
            lines = [
                "| " + " | ".join(_md_cell(h) for h in header) + " |",
                "|" + "|".join(" --- " for _ in header) + "|",
            ]
            lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
            out.append("\n".join(lines))
        elif kind == "figure":
            out.append(f"![{b[2]}]({b[1]})\n\n*{b[2]}*")
        elif kind == "code":
            out.append("```\n" + b[1] + "\n```")
        else:  # pragma: no cover
            raise ValueError(kind)
    return "\n\n".join(out) + "\n"


_CSS = """
body { font-family: system-ui, -apple-system, Segoe UI, Helvetica, Arial, sans-serif;
       max-width: 1150px; margin: 2em auto; padding: 0 1em; line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; text-align: left; }
th { background: #eee; }
code { background: #f3f3f3; padding: 0 0.2em; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-style: italic; font-size: 0.92em; }
"""


def to_html(blocks: list[Block], images: dict[str, bytes]) -> str:
    """Self-contained HTML: the PNGs embedded as data:image/png;base64 URIs."""
    title = next((b[1] for b in blocks if b[0] == "h1"), "vibroimpact report")
    out = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        f"<style>{_CSS}</style>",
        "</head>",
        "<body>",
    ]
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2", "h3"):
            out.append(f"<{kind}>{_inline_html(b[1])}</{kind}>")
        elif kind == "p":
            out.append(f"<p>{_inline_html(b[1])}</p>")
        elif kind == "list":
            out.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in b[1]) + "</ul>")
        elif kind == "table":
            head = "".join(f"<th>{_inline_html(str(h))}</th>" for h in b[1])
            body = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(str(c))}</td>" for c in r) + "</tr>"
                for r in b[2]
            )
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif kind == "figure":
            data = base64.b64encode(images[b[1]]).decode("ascii")
            out.append(
                f'<figure><img alt="{html.escape(b[1])}" src="data:image/png;base64,{data}">'
                f"<figcaption>{_inline_html(b[2])}</figcaption></figure>"
            )
        elif kind == "code":
            out.append(f"<pre>{html.escape(b[1])}</pre>")
        else:  # pragma: no cover
            raise ValueError(kind)
    out += ["</body>", "</html>"]
    return "\n".join(out) + "\n"


def results_json(rep: Reproduction, files: Sequence[str] = ()) -> dict[str, Any]:
    """The machine-readable results: settings, timings and every entry."""
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "vibroimpact_version": rep.version,
        "mode": "quick" if rep.settings.quick else "full",
        "settings": rep.settings.to_json(),
        "timings_s": {k: float(t) for k, t in rep.timings.items()},
        "files": list(files),
        "entries": [e.to_json() for e in rep.entries],
    }


# --- the output directory -----------------------------------------------------------------------
def check_output_dir(out: str | os.PathLike) -> Path:
    """``out`` as a Path if a report may be written there (new, empty, or an earlier report).

    Raises
    ------
    ParameterError
        ``out`` exists and is a file, or a directory that holds something else.
    """
    out = Path(out)
    if out.exists() or out.is_symlink():
        if not out.is_dir() or out.is_symlink():
            raise ParameterError("out", str(out), "exists and is not a directory")
        entries = list(out.iterdir())
        if entries:
            marker = out / "results.json"
            ok = False
            if marker.is_file():
                try:
                    ok = json.loads(marker.read_text(encoding="utf-8")).get("format") == FORMAT_NAME
                except (OSError, ValueError, AttributeError):
                    ok = False
            if not ok:
                raise ParameterError(
                    "out",
                    str(out),
                    "exists and is not a vibroimpact report (it would be replaced); "
                    "choose a new or empty directory",
                )
    return out


def _new_sibling_dir(out: Path, tag: str) -> Path:
    parent = out.absolute().parent
    for _ in range(100):
        p = parent / f".{out.name}.{secrets.token_hex(4)}.{tag}"
        try:
            os.mkdir(p, 0o777)  # the umask applies, as for a directory made by mkdir
        except FileExistsError:
            continue
        return p
    raise FileExistsError(f"could not create a temporary directory next to {out}")


def write_report(
    rep: Reproduction,
    out: str | os.PathLike,
    progress: Callable[[str], Any] | None = None,
) -> dict[str, Path]:
    """Write the report into ``out`` (replacing an earlier report there) and return the paths.

    The files are written into a fresh sibling directory which is renamed to ``out`` at the end,
    so ``out`` is either absent/the old report or the complete new one.
    """
    from .io import atomic_path
    from .plot import save_figure

    t0 = time.perf_counter()
    out = check_output_dir(out)
    out.absolute().parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_sibling_dir(out, "tmp")
    try:
        figs = build_figures(rep)
        images: dict[str, bytes] = {}
        for i, (name, fig) in enumerate(figs.items()):
            if progress is not None:
                progress(f"figure {i + 1}/{len(figs)}: {name}")
            save_figure(fig, tmp / name, dpi=_DPI)
            images[name] = (tmp / name).read_bytes()
        if progress is not None:
            progress("report.md, report.html, results.json")
        timings = dict(rep.timings)
        timings["writing the report"] = time.perf_counter() - t0
        import dataclasses

        rep_t = dataclasses.replace(rep, timings=timings)
        blocks = build_document(rep_t)
        with atomic_path(tmp / "report.md") as p:
            p.write_text(to_markdown(blocks), encoding="utf-8")
        with atomic_path(tmp / "report.html") as p:
            p.write_text(to_html(blocks, images), encoding="utf-8")
        files = ["report.html", "report.md", "results.json", *figs]
        with atomic_path(tmp / "results.json") as p:
            p.write_text(
                json.dumps(results_json(rep_t, files), indent=1, allow_nan=False), encoding="utf-8"
            )
        old = None
        if out.exists():
            old = _new_sibling_dir(out, "old")
            os.rmdir(old)
            os.rename(out, old)
        os.rename(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {name: out / name for name in files}
