"""Section 6 of the document: the stability chart, the loop's optimum and the supervisor."""

from __future__ import annotations

from ..base import Reproduction
from ..verdicts import Verdict
from .text import Block, fmt

__all__ = ["blocks"]


def _chart(rep: Reproduction) -> str:
    v = rep.value
    s = rep.settings
    d = rep.design
    opt_note = rep.entry("design.optimum.q").note
    search = rep.entry("design.optimum.q").parameters
    moved = v("design.range_extended")
    (p0, p1), (q0, q1) = search["final_p_range"], search["final_q_range"]
    extended = (
        f"Its best point lay on the edge ({', '.join(moved)}), so `design_loop` moved the "
        f"edge out to p in [{fmt(p0)}, {fmt(p1)}] N/m, q in [{fmt(q0)}, {fmt(q1)}] Ns/m "
        f"({v('design.chart.points')} grid points). "
        if moved
        else ""
    )
    err = v("design.optimum.rate_error")
    return (
        f"The exact contraction per period of the 1-DOF orbit (`stability_chart`, "
        f"{s.chart_p[2]} x {s.chart_q[2]} grid, p in [{fmt(s.chart_p[0])}, "
        f"{fmt(s.chart_p[1])}] N/m, q in [{fmt(s.chart_q[0])}, {fmt(s.chart_q[1])}] "
        f"Ns/m). {extended}The orbit is stable (rate < 1) on "
        f"{fmt(100 * v('design.chart.stable_fraction'), 3)} % of the grid (rates "
        f"{fmt(v('design.chart.rate_min'), 4)} to {fmt(v('design.chart.rate_max'), 4)}"
        f"). The rate is kinked, with narrow valleys, so `design_loop` searches the best "
        f"cells' neighbourhood by differential evolution and polishes by Nelder-Mead "
        f"({v('design.optimum.evaluations')} rate evaluations): the optimum of the loop is "
        f"p = {fmt(d.p, 4)} N/m, q = {fmt(d.q, 4)} Ns/m"
        f"{' (' + opt_note + ')' if opt_note else ''}, rate {fmt(d.rate, 4)} +- "
        f"{err:.1g} per period, against {fmt(v('design.paper_choice.rate'), 4)} at the "
        f"paper's (p, q) and {fmt(d.rate_without_loop, 4)} without the loop."
    )


def _supervisor(rep: Reproduction, verdicts: dict[str, Verdict]) -> str:
    v = rep.value
    s = rep.settings
    spans = ", ".join(f"[{a:.2f}, {b:.2f}] s" for a, b in v("supervisor.loop_intervals"))
    return (
        f"The paper switches the loop on at a disturbance and off once the motion is "
        f"periodic. Run: q = {rep.runs['supervisor'].model.q:g}, loop='supervised' "
        f"(on when |x(t) - x(t-T)| > 10 mu, off once below mu for one T), a velocity "
        f"kick of {fmt(s.kick_dv)} m/s at t = {fmt(s.kick_t)} s, "
        f"{fmt(s.t_end_supervised)} s from rest. The loop was on during {spans}: "
        f"{verdicts['supervisor.switches'].text}."
        f" After the kick the motion settles at "
        f"{fmt(v('supervisor.settling_after_kick'), 5)} s "
        f"({fmt(v('supervisor.settling_since_kick'), 4)} s after the kick), against "
        f"{fmt(v('supervisor.settling_after_kick_no_loop'), 5)} s "
        f"({fmt(v('supervisor.settling_since_kick_no_loop'), 4)} s) for the same run "
        "with the loop off."
    )


def blocks(rep: Reproduction, verdicts: dict[str, Verdict]) -> list[Block]:
    """Return section 6: the chart, the optimum beside the paper's loop, the supervisor."""
    v = rep.value
    stopped = "".join(
        f" ({rep.entry(f'design.{k}.t_end').note})"
        for k in ("paper_choice", "optimum")
        if rep.entry(f"design.{k}.t_end").note
    )
    return [
        ("h2", "6. Beyond the paper"),
        ("h3", "The (p, q) stability chart"),
        ("p", _chart(rep)),
        (
            "figure",
            "stability_chart.png",
            "Exact contraction per period over (p, q); the "
            "white line is rate = 1 (hatched: unstable); markers: no loop, the paper's choice, "
            "the optimum.",
        ),
        ("h3", "The optimum beside the paper's choice"),
        (
            "p",
            f"From rest, {fmt(rep.settings.t_end_1dof)} s: the paper's loop settles at "
            f"{fmt(v('design.paper_choice.settling_time'), 4)} s, the optimal loop at "
            f"{fmt(v('design.optimum.settling_time'), 4)} s (no loop: "
            f"{fmt(v('1dof.settling_time.no_loop'), 4)} s)." + stopped,
        ),
        (
            "figure",
            "optimum_vs_paper.png",
            "Time history and |x(t) - x(t-T)| for the "
            "paper's loop (top) and the optimal loop (bottom).",
        ),
        ("h3", "The loop supervisor"),
        ("p", _supervisor(rep, verdicts)),
        (
            "figure",
            "supervisor.png",
            "The supervised loop: displacement (top) and "
            "|x(t) - x(t-T)| (bottom); green bands: loop on; red line: the kick.",
        ),
    ]
