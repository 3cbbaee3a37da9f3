"""The report as a list of blocks, composed from one builder per section."""

from __future__ import annotations

from ..base import Reproduction
from ..verdicts import judge
from . import bifurcation, corrections, design, figures, stability, summary, systems
from .text import Block

__all__ = ["build_document"]


def build_document(rep: Reproduction) -> list[Block]:
    """Return the report as blocks, rendered by ``to_markdown`` and ``to_html``.

    Every verdict in the text comes from :func:`vibroimpact.report.verdicts.judge` applied
    to ``rep.entries``.
    """
    verdicts = {vd.key: vd for vd in judge(rep.entries)}
    return [
        *summary.head(rep, verdicts),
        *systems.blocks(rep, verdicts),
        *figures.figure3_blocks(rep),
        *figures.figure8_blocks(rep),
        *stability.blocks(rep, verdicts),
        *corrections.blocks(rep, verdicts),
        *design.blocks(rep, verdicts),
        *bifurcation.blocks(rep),
        *summary.run_information(rep),
    ]
