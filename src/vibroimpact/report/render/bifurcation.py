"""Section 7 of the document: the bifurcation diagram."""

from __future__ import annotations

from ..base import Reproduction
from .text import Block, fmt

__all__ = ["blocks"]


def blocks(rep: Reproduction) -> list[Block]:
    """Return section 7: the sweep's settings, its classification and the figure."""
    v = rep.value
    s = rep.settings
    counts = v("bifurcation.classification")
    per = v("bifurcation.impacts_per_period")
    return [
        ("h2", "7. Bifurcation diagram (1-DOF, no loop)"),
        (
            "p",
            f"`vibroimpact.sweep` over omega/alpha in [{fmt(s.bifurcation[0])}, "
            f"{fmt(s.bifurcation[1])}] ({v('bifurcation.points')} values), each from rest "
            f"without the loop for {s.bifurcation_transient_periods} excitation periods, "
            f"then the v- of the last {s.bifurcation_keep} impacts. Classification of the "
            "points: "
            + ", ".join(f"{k}: {n}" for k, n in counts.items())
            + "; impacts per excitation period in the kept window: "
            + ", ".join(f"{k}: {n} points" for k, n in per.items())
            + f". The dashed line marks the paper's operating point omega/alpha = "
            f"{fmt(v('bifurcation.mark'))}.",
        ),
        (
            "figure",
            "bifurcation.png",
            "Bifurcation diagram: v- of the last impacts against "
            "omega/alpha (the uncontrolled 1-DOF system).",
        ),
    ]
