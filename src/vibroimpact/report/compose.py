"""The whole reproduction: :func:`reproduce` runs the seven sections and composes them."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from . import bifurcation, corrections, design, figures, stability, systems
from .base import Clock, ProgressEvent, ReportSettings, Reproduction, Section

__all__ = ["reproduce"]


def reproduce(
    settings: ReportSettings | None = None,
    *,
    quick: bool = False,
    progress: Callable[[ProgressEvent], Any] | None = None,
) -> Reproduction:
    """Compute every number and run of the reproduction report (no files, no output).

    Parameters
    ----------
    settings : ReportSettings, optional
        Default :meth:`ReportSettings.full` (or :meth:`ReportSettings.quick_settings` with
        ``quick=True``).
    quick : bool
        A coarser stability chart and bifurcation sweep (used when ``settings`` is None).
    progress : callable(ProgressEvent), optional
        Called at the start of each section and during the long ones.

    Returns
    -------
    Reproduction
        The seven sections' entries, runs and results, composed.
    """
    from .._version import __version__
    from ..paper import preset

    if settings is None:
        settings = ReportSettings.quick_settings() if quick else ReportSettings.full()
    s = settings
    clock = Clock(progress)
    models = {"1dof": preset("paper-1dof"), "2dof": preset("paper-2dof")}
    steps: list[Callable[[list[Section]], Section]] = [
        lambda done: systems.compute(models, s, clock),
        lambda done: figures.compute("1dof", models, s),
        lambda done: figures.compute("2dof", models, s),
        lambda done: stability.compute(models, s, clock),
        lambda done: corrections.compute(models, done[3]),
        lambda done: design.compute(models, s, clock),
        lambda done: bifurcation.compute(models, s, clock),
    ]
    sections: list[Section] = []
    for i, step in enumerate(steps):
        clock.start(i + 1)
        sections.append(step(sections))
        clock.stop()
    entries = tuple(e for sec in sections for e in sec.entries)
    keys = [e.key for e in entries]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:  # a programming error, not a user's
        raise AssertionError(f"duplicate report keys: {sorted(dup)}")
    runs = {name: tr for sec in sections for name, tr in sec.runs.items()}
    return Reproduction(
        settings=s,
        models=models,
        starts=sections[0].data["starts"],
        runs=runs,
        corrections=sections[4].data["corrections"],
        chart=sections[5].data["chart"],
        design=sections[5].data["design"],
        bifurcation=sections[6].data["dataset"],
        entries=entries,
        timings=dict(clock.timings),
        version=__version__,
    )
