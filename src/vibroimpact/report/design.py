"""Section 6, beyond the paper: the (p, q) stability chart, the loop's optimum, the supervisor."""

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
    cp = {
        "preset": "paper-1dof",
        "p_range": list(s.chart_p),
        "q_range": list(s.chart_q),
        "N": s.chart_N,
    }
    bp, bq, _ = chart.best()
    search = {**cp, "method": "design_loop", "final_p_range": list(design.p_range)}
    search["final_q_range"] = list(design.q_range)
    edge = f"on the edge {design.on_edge} of the searched range" if design.on_edge else ""
    E = Entry
    return [
        E(
            "design.chart.points",
            "grid points of the (final) stability chart",
            None,
            int(chart.p.size * chart.q.size),
            "stability_chart (delayed_spectrum per point), extended by design_loop",
            search,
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
            "design.range_extended",
            "edges of the range moved out by design_loop",
            None,
            list(design.extended),
            "design_loop (an edge moves out while the best grid point lies on it)",
            search,
        ),
        E(
            "design.optimum.p",
            "optimal p",
            None,
            design.p,
            "design_loop (differential evolution on the exact rate, Nelder-Mead polish)",
            search,
            "N/m",
            edge,
        ),
        E(
            "design.optimum.q",
            "optimal q",
            None,
            design.q,
            "design_loop",
            search,
            "Ns/m",
            edge,
        ),
        E(
            "design.optimum.rate",
            "contraction per period at the optimum",
            None,
            design.rate,
            "design_loop (delayed_spectrum, n_iter 1500)",
            search,
        ),
        E(
            "design.optimum.rate_error",
            "estimated error of the optimum's rate",
            None,
            design.rate_error,
            "DelayedSpectrum.rate_error",
            search,
        ),
        E(
            "design.optimum.evaluations",
            "rates evaluated by the optimum search",
            None,
            int(design.evaluations),
            "design_loop (besides the chart's points)",
            search,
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

    ``data`` holds ``chart`` (design_loop's final StabilityChart, over the range extended
    while its best point lay on an edge) and ``design`` (the LoopOptimum); ``runs``
    the runs from rest at the paper's and the optimal loop (``design.paper``,
    ``design.optimum``) and the supervised run with a kick and its loop-off twin
    (``supervisor``, ``supervisor.off``).
    """
    from .. import Kick, simulate
    from ..analysis.design import contraction_rate, design_loop

    m1 = models["1dof"]

    def tick(done: int, total: int) -> None:
        clock.tell("stability chart", done, total)
        if done == total:
            clock.tell("optimum search (range extension, differential evolution)")

    design = design_loop(
        m1,
        s.chart_p[:2],
        s.chart_q[:2],
        (s.chart_p[2], s.chart_q[2]),
        N=s.chart_N,
        settling=False,
        progress=tick,
    )
    chart = design.chart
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
