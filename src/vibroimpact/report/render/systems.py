"""Section 1 of the document: the two systems and the start state."""

from __future__ import annotations

from ..base import Reproduction, published
from ..verdicts import PLOT_READING, SETTLING_KEYS, Verdict, within
from .text import Block, fmt, system_table

__all__ = ["blocks"]


def _start_table(rep: Reproduction) -> Block:
    header = ["start"] + [r[3] for r in SETTLING_KEYS] + ["published times reproduced"]
    rows = [["**paper**"] + [fmt(published(k), 4) for k, *_ in SETTLING_KEYS] + [""]]
    for sc in rep.starts:
        cells = []
        for k, case, i, _ in SETTLING_KEYS:
            val = sc.settling[case][i]
            cells.append(fmt(val, 4) + (" ✓" if within(published(k), val, PLOT_READING) else ""))
        n_ok = rep.value(f"start.{sc.key}.n_reproduced")
        rows.append([sc.label] + cells + [f"{n_ok} of {len(SETTLING_KEYS)}"])
    return ("table", header, rows)


def blocks(rep: Reproduction, verdicts: dict[str, Verdict]) -> list[Block]:
    """Return section 1: the systems' tables, the start states and what they change."""
    m1, m2 = rep.models["1dof"], rep.models["2dof"]
    q1, q2 = published("1dof.q_loop"), published("2dof.q_loop")
    return [
        ("h2", "1. The two systems and the start state"),
        (
            "p",
            "**1-DOF system** (section 3.2, eq. 1, preset `paper-1dof`): a mass on a "
            "spring k1 to the ground and k2 to a kinematic exciter y0 cos(omega t), a "
            "rigid stop at x = s with restitution R; the delay loop S[x - x(t-T)] + "
            "Q[x' - x'(t-T)], T = 2 pi k / omega.",
        ),
        system_table(rep, "1dof"),
        (
            "p",
            "**2-DOF system** (section 4, eqs. 18-19, preset `paper-2dof`): mass 1 on "
            "k1 carries the force P0 cos(omega t), mass 2 is coupled by k2 and hits the "
            "stop x2 = s; the loop acts on mass 2.",
        ),
        system_table(rep, "2dof"),
        ("h3", "Start state"),
        (
            "p",
            "The paper gives no start state. We start **at rest at x = 0 at t = 0, with "
            "the history x(t) = 0, x'(t) = 0 for t < 0** (rest), for every run of "
            "sections 2, 3 and 6. The settling time (the time after which |x(t) - x(t-T)| "
            "< mu for good, mu = "
            f"{fmt(m1.mu)} m for the 1-DOF and {fmt(m2.mu)} m for the 2-DOF system) "
            "depends on the start; the table gives it from a few other starts, counted "
            "from the start.",
        ),
        _start_table(rep),
        (
            "p",
            f"(✓: within {PLOT_READING} s of the paper; 'loop': q = {q1:g} (1-DOF), "
            f"q = {q2:g} (2-DOF), p = 0.) The starts:",
        ),
        (
            "list",
            [
                f"**{sc.label}**: 1-DOF: {sc.description['1dof']}; 2-DOF: {sc.description['2dof']}."
                for sc in rep.starts
            ],
        ),
        ("p", verdicts["starts.default_matches_best"].text),
    ]
