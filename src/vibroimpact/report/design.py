"""Section 6, beyond the paper: the (p, q) stability chart, the optimal loop, the supervisor."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import (
    Clock,
    Entry,
    ReportSettings,
    Section,
    model_params,
    published,
    run_note,
    settling,
    since,
)

__all__ = ["compute"]


def _chart_entries(
    m1: Any, s: ReportSettings, chart: Any, design: Any, rate_paper: float
) -> list[Entry]:
    q_vals = np.linspace(*s.chart_q[:2], s.chart_q[2])
    cp = {
        "preset": "paper-1dof",
        "p_range": list(s.chart_p),
        "q_range": list(s.chart_q),
        "N": s.chart_N,
    }
    bp, bq, _ = chart.best()
    on_boundary = design.q in (q_vals.min(), q_vals.max())
    E = Entry
    return [
        E(
            "design.chart.points",
            "grid points of the stability chart",
            None,
            s.chart_p[2] * s.chart_q[2],
            "stability_chart (delayed_spectrum per point)",
            cp,
        ),
        E(
            "design.chart.stable_fraction",
            "fraction of the grid with rate < 1",
            None,
            float(np.mean(chart.rate < 1.0)),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.rate_min",
            "smallest rate on the grid",
            None,
            float(chart.rate.min()),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.rate_max",
            "largest rate on the grid",
            None,
            float(chart.rate.max()),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.best_p",
            "p of the best grid point",
            None,
            bp,
            "StabilityChart.best",
            cp,
            "N/m",
        ),
        E(
            "design.chart.best_q",
            "q of the best grid point",
            None,
            bq,
            "StabilityChart.best",
            cp,
            "Ns/m",
        ),
        E(
            "design.optimum.p",
            "optimal p",
            None,
            design.p,
            "optimal_loop (Nelder-Mead on the exact rate, kept inside the chart's ranges)",
            cp,
            "N/m",
        ),
        E(
            "design.optimum.q",
            "optimal q",
            None,
            design.q,
            "optimal_loop",
            cp,
            "Ns/m",
            "on the boundary of the searched range" if on_boundary else "",
        ),
        E(
            "design.optimum.rate",
            "contraction per period at the optimum",
            None,
            design.rate,
            "contraction_rate (delayed_spectrum, n_iter 1500)",
            cp,
        ),
        E(
            "design.no_loop.rate",
            "contraction per period without the loop",
            None,
            design.rate_without_loop,
            "contraction_rate at p = q = 0",
            cp,
        ),
        E(
            "design.paper_choice.rate",
            "contraction per period at the paper's (p, q)",
            None,
            rate_paper,
            "contraction_rate at the paper's p, q",
            {**cp, "p": m1.p, "q": published("1dof.q_loop")},
        ),
    ]


def _run_entries(runs: dict[str, Any], models: dict[str, Any], t_end: float) -> list[Entry]:
    out = []
    for key, name in (("paper_choice", "design.paper"), ("optimum", "design.optimum")):
        tr = runs[name]
        out.append(
            Entry(
                f"design.{key}.settling_time",
                f"settling time from rest, {key.replace('_', ' ')}",
                published("1dof.settling_time.loop") if key == "paper_choice" else None,
                settling(tr)[0],
                "simulate from rest + settling_time",
                model_params(models[name], t_end=t_end),
                "s",
                run_note(tr),
            )
        )
        out.append(
            Entry(
                f"design.{key}.t_end",
                f"end of the run, {key.replace('_', ' ')}",
                None,
                float(tr.t_end),
                "Trajectory.t_end",
                {"t_end_asked": t_end, "status": tr.status.value},
                "s",
                run_note(tr),
            )
        )
    return out


def _supervisor_entries(
    m1: Any, paper_model: Any, s: ReportSettings, runs: dict[str, Any]
) -> list[Entry]:
    tr_sup, tr_off = runs["supervisor"], runs["supervisor.off"]
    iv = np.asarray(tr_sup.loop_intervals, dtype=float).reshape(-1, 2)
    sup_par = model_params(
        paper_model,
        loop="supervised",
        kick_t=s.kick_t,
        kick_dv=s.kick_dv,
        t_end=s.t_end_supervised,
        on_threshold=10 * m1.mu,
        off_threshold=m1.mu,
    )
    off_par = {**sup_par, "loop": "off"}
    after = [b for a, b in iv if a >= s.kick_t]
    st_sup, st_off = settling(tr_sup)[0], settling(tr_off)[0]
    E = Entry
    return [
        E(
            "supervisor.loop_intervals",
            "intervals with the loop on",
            None,
            iv.tolist(),
            "Trajectory.loop_intervals of the supervised run",
            sup_par,
            "s",
        ),
        E(
            "supervisor.loop_off_after_kick",
            "loop switched off after the kick at",
            None,
            after[0] if after else None,
            "end of the loop interval that starts at the kick",
            sup_par,
            "s",
        ),
        E(
            "supervisor.settling_after_kick",
            "settling time after the kick, supervised loop",
            None,
            st_sup,
            "settling_time of the supervised run",
            sup_par,
            "s",
            run_note(tr_sup),
        ),
        E(
            "supervisor.settling_after_kick_no_loop",
            "settling time after the kick, loop off",
            None,
            st_off,
            "settling_time of the same run with loop='off'",
            off_par,
            "s",
            run_note(tr_off),
        ),
        E(
            "supervisor.settling_since_kick",
            "time from the kick to settling, supervised loop",
            None,
            since(st_sup, s.kick_t),
            "settling time - kick time",
            sup_par,
            "s",
        ),
        E(
            "supervisor.settling_since_kick_no_loop",
            "time from the kick to settling, loop off",
            None,
            since(st_off, s.kick_t),
            "settling time - kick time",
            off_par,
            "s",
        ),
    ]


def compute(models: dict[str, Any], s: ReportSettings, clock: Clock) -> Section:
    """Return section 6: the chart, the optimal loop, and the runs that compare them.

    ``data`` holds ``chart`` (a StabilityChart) and ``design`` (the optimal loop); ``runs``
    the runs from rest at the paper's and the optimal loop (``design.paper``,
    ``design.optimum``) and the supervised run with a kick and its loop-off twin
    (``supervisor``, ``supervisor.off``).
    """
    from .. import Kick, simulate
    from ..analysis.design import contraction_rate, optimal_loop, stability_chart

    m1 = models["1dof"]
    p_vals = np.linspace(*s.chart_p[:2], s.chart_p[2])
    q_vals = np.linspace(*s.chart_q[:2], s.chart_q[2])

    def tick(done: int, total: int) -> None:
        clock.tell("stability chart", done, total)

    chart = stability_chart(m1, p_vals, q_vals, N=s.chart_N, progress=tick)
    clock.tell("optimal loop (Nelder-Mead from the best grid point)")
    design = optimal_loop(m1, chart, N=s.chart_N)
    q1 = published("1dof.q_loop")
    rate_paper = contraction_rate(m1, m1.p, q1, chart.orbit, N=s.chart_N, n_iter=1500)
    clock.tell("runs: paper's choice, optimum, supervisor")
    paper_model = m1.replace(q=q1)
    opt_model = m1.replace(p=design.p, q=design.q)
    kick = Kick(t=s.kick_t, dv=s.kick_dv)
    runs = {
        "design.paper": simulate(paper_model, s.t_end_1dof),
        "design.optimum": simulate(opt_model, s.t_end_1dof),
        "supervisor": simulate(paper_model, s.t_end_supervised, loop="supervised", kicks=[kick]),
        "supervisor.off": simulate(paper_model, s.t_end_supervised, loop="off", kicks=[kick]),
    }
    entries = (
        _chart_entries(m1, s, chart, design, rate_paper)
        + _run_entries(
            runs, {"design.paper": paper_model, "design.optimum": opt_model}, s.t_end_1dof
        )
        + _supervisor_entries(m1, paper_model, s, runs)
    )
    return Section(entries=tuple(entries), runs=runs, data={"chart": chart, "design": design})
