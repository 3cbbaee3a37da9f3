"""Sections 2 and 3 of the document: figures 3 and 8 redone."""

from __future__ import annotations

from ..base import Reproduction, published
from .text import Block, fmt

__all__ = ["run_notes", "figure3_blocks", "figure8_blocks"]


def run_notes(rep: Reproduction, sysname: str) -> str:
    """Return the notes on runs of ``sysname`` that stopped early ('' if none did)."""
    notes = []
    for case in ("no_loop", "loop"):
        e = rep.entry(f"{sysname}.run.{case}.t_end")
        if e.note:
            notes.append(f" ({case.replace('_', ' ')}: {e.note})")
    return "".join(notes)


def figure3_blocks(rep: Reproduction) -> list[Block]:
    """Return section 2: figure 3 redone (1-DOF)."""
    v = rep.value
    m1 = rep.models["1dof"]
    return [
        ("h2", "2. Figure 3 redone (1-DOF)"),
        (
            "p",
            f"From rest, {fmt(rep.settings.t_end_1dof)} s, without the loop (p = q = 0) and "
            f"with it (p = 0, q = {published('1dof.q_loop'):g}). Left: |x(t) - x(t-T)| on a log "
            f"scale with the threshold mu = {fmt(m1.mu)} m (dotted) and the settling time "
            "(dashed); right: the phase plane (x, x') with the stop x = s (dashed).",
        ),
        (
            "figure",
            "figure3.png",
            f"Figure 3 redone. Settling times: (a) {fmt(v('1dof.settling_time.no_loop'), 4)} s "
            f"(paper {fmt(published('1dof.settling_time.no_loop'))} s), (b) "
            f"{fmt(v('1dof.settling_time.loop'), 4)} s (paper "
            f"{fmt(published('1dof.settling_time.loop'))} s)." + run_notes(rep, "1dof"),
        ),
    ]


def figure8_blocks(rep: Reproduction) -> list[Block]:
    """Return section 3: figure 8 redone (2-DOF)."""
    v = rep.value
    m2 = rep.models["2dof"]

    def ours(case: str) -> str:
        return (
            f"{fmt(v(f'2dof.settling_time.{case}.m1'), 4)} s, "
            f"{fmt(v(f'2dof.settling_time.{case}.m2'), 4)} s"
        )

    def paper(case: str) -> str:
        return (
            f"{fmt(published(f'2dof.settling_time.{case}.m1'))} s, "
            f"{fmt(published(f'2dof.settling_time.{case}.m2'))} s"
        )

    return [
        ("h2", "3. Figure 8 redone (2-DOF)"),
        (
            "p",
            f"From rest, {fmt(rep.settings.t_end_2dof)} s, without the loop and with p = 0, "
            f"q = {published('2dof.q_loop'):g} on mass 2. Left: |x_i(t) - x_i(t-T)| of both "
            f"masses with mu = {fmt(m2.mu)} m; middle and right: the phase planes of mass 1 "
            "and mass 2 (the stop acts on mass 2).",
        ),
        (
            "figure",
            "figure8.png",
            f"Figure 8 redone. Settling times (m1, m2): (a) {ours('no_loop')} (paper "
            f"{paper('no_loop')}); (b) {ours('loop')} (paper {paper('loop')})."
            + run_notes(rep, "2dof"),
        ),
    ]
