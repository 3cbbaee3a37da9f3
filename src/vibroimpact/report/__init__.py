"""The reproduction of Awrejcewicz & Tomczak behind ``vibroimpact reproduce``.

:func:`reproduce` runs the seven sections of the report, each a module that returns its own
data (a frozen :class:`~vibroimpact.report.base.Section`), and composes them into a frozen
:class:`Reproduction`: models, trajectories, the stability chart, the bifurcation sweep and
a flat tuple of :class:`Entry`, every number the report shows with the paper's value where
the paper gives one (from :data:`vibroimpact.paper.PUBLISHED`). Every verdict of the report
is derived from those numbers (:mod:`vibroimpact.report.verdicts`). :func:`write_report`
writes the report (:mod:`vibroimpact.report.render`). Nothing here prints: progress goes to an
optional callback.

Sections

1. the two systems (sections 3.2 and 4), their coefficients, the start state (the paper gives
   none; we start at rest at x = 0 with a resting history) and how the settling times depend
   on it (:mod:`.systems`);
2. figure 3 redone (1-DOF, p = q = 0 and the paper's q) and
3. figure 8 redone (2-DOF, both masses, q = 0 and the paper's q) (:mod:`.figures`);
4. the stability table: settling times and |gamma| (paper, the paper's formula evaluated by
   us, exact, measured), and the 2-DOF multipliers (:mod:`.stability`);
5. the corrected formulas, each with a check value computed in this run (:mod:`.corrections`);
6. beyond the paper: the exact (p, q) stability chart, the optimal loop against the paper's
   choice, and the loop supervisor switching on at a kick and off once periodic
   (:mod:`.design`);
7. a bifurcation diagram of the uncontrolled 1-DOF system over omega/alpha
   (:mod:`.bifurcation`).
"""

from .base import (
    SECTIONS,
    Correction,
    Entry,
    ProgressEvent,
    ReportSettings,
    Reproduction,
    Section,
    StartCase,
)
from .compose import reproduce
from .render import (
    FILES,
    FORMAT_NAME,
    FORMAT_VERSION,
    build_document,
    build_figures,
    check_output_dir,
    results_json,
    to_html,
    to_markdown,
    write_report,
)
from .verdicts import GAMMA_DIGITS, IDENTITY, PLOT_READING, Verdict, judge

__all__ = [
    "Entry",
    "ProgressEvent",
    "ReportSettings",
    "StartCase",
    "Correction",
    "Section",
    "Reproduction",
    "SECTIONS",
    "PLOT_READING",
    "GAMMA_DIGITS",
    "IDENTITY",
    "Verdict",
    "judge",
    "reproduce",
    "FILES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "build_document",
    "build_figures",
    "check_output_dir",
    "results_json",
    "to_html",
    "to_markdown",
    "write_report",
]
