"""Section 5 of the document: the corrected formulas with their check values."""

from __future__ import annotations

from ..base import Reproduction
from ..verdicts import Verdict
from .text import Block, fmt

__all__ = ["blocks"]


def blocks(rep: Reproduction, verdicts: dict[str, Verdict]) -> list[Block]:
    """Return section 5: one item per printed formula, its verdict and its checks."""
    items = []
    for c in rep.corrections:
        checks = "; ".join(
            f"{rep.entry(k).label} = {fmt(rep.entry(k).ours, 7, rep.entry(k).unit)}"
            for k in c.checks
        )
        verdict = verdicts[f"correction.{c.key}"].text
        item = f"**Eq. {c.equation}**: {verdict}. Printed: `{c.printed}`."
        if c.corrected != "unchanged":
            item += f" Corrected: `{c.corrected}`."
        item += f" Check: {checks}."
        items.append(item)
    return [
        ("h2", "5. The corrected formulas"),
        (
            "p",
            "The paper's 1-DOF analysis (eqs. 3-16) re-derived; docs/corrections.md has "
            "the derivations. Each item gives the check value computed in this run "
            "(paper's case, p = q = 0 unless stated).",
        ),
        ("list", items),
    ]
