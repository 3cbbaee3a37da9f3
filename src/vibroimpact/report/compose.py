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

    def timed(section: int, compute: Callable[..., Section], *args: Any) -> Section:
        clock.start(section)
        out = compute(*args)
        clock.stop()
        return out

    start = timed(1, systems.compute, models, s, clock)
    fig3 = timed(2, figures.compute, "1dof", models, s)
    fig8 = timed(3, figures.compute, "2dof", models, s)
    stab = timed(4, stability.compute, models, s, clock)
    corr = timed(5, corrections.compute, models, stab)
    beyond = timed(6, design.compute, models, s, clock)
    bif = timed(7, bifurcation.compute, models, s, clock)
    sections = (start, fig3, fig8, stab, corr, beyond, bif)
    entries = tuple(e for sec in sections for e in sec.entries)
    keys = [e.key for e in entries]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:  # a programming error, not a user's
        raise AssertionError(f"duplicate report keys: {sorted(dup)}")
    runs = {name: tr for sec in sections for name, tr in sec.runs.items()}
    return Reproduction(
        settings=s,
        models=models,
        starts=start.data["starts"],
        runs=runs,
        corrections=corr.data["corrections"],
        chart=beyond.data["chart"],
        design=beyond.data["design"],
        bifurcation=bif.data["dataset"],
        entries=entries,
        timings=dict(clock.timings),
        version=__version__,
    )
