"""The report's data types, its settings and the helpers shared by the sections.

Every number of the report is an :class:`Entry`; each section returns a frozen
:class:`Section` (its entries, its runs, and what the later sections or the renderers need);
:class:`Reproduction` is the composition of the seven sections.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..serialize import to_json

__all__ = [
    "SECTIONS",
    "Entry",
    "ProgressEvent",
    "ReportSettings",
    "StartCase",
    "Correction",
    "Section",
    "Reproduction",
    "Clock",
    "published",
    "settling",
    "since",
    "run_note",
    "model_params",
]

#: Titles of the report's sections, in order.
SECTIONS: tuple[str, ...] = (
    "systems and start states",
    "figure 3 (1-DOF)",
    "figure 8 (2-DOF)",
    "stability table",
    "corrected formulas",
    "beyond the paper: loop design and supervisor",
    "bifurcation diagram",
)


@dataclass(frozen=True)
class Entry:
    """One number of the report.

    Attributes
    ----------
    key : str
        Unique name of the number (e.g. ``"1dof.settling_time.loop"``).
    label : str
        What the number is, in words.
    paper : object
        The paper's value (None where it gives none).
    ours : object
        The value computed in this run.
    method : str
        How ``ours`` was computed.
    parameters : dict
        The parameters it was computed with.
    unit : str
        Its unit ('' if none).
    note : str
        The verdict or a remark ('' if none).
    """

    key: str
    label: str
    paper: Any
    ours: Any
    method: str
    parameters: dict[str, Any] = field(default_factory=dict)
    unit: str = ""
    note: str = ""

    def to_json(self) -> dict[str, Any]:
        """Return the entry as plain JSON values (complex numbers as ``[re, im]``)."""
        return to_json(
            {
                "key": self.key,
                "label": self.label,
                "paper": self.paper,
                "ours": self.ours,
                "method": self.method,
                "parameters": self.parameters,
                "unit": self.unit,
                "note": self.note,
            }
        )


@dataclass(frozen=True)
class ProgressEvent:
    """What :func:`~vibroimpact.report.reproduce` is doing.

    Attributes
    ----------
    section, n_sections : int
        Section ``section`` (1-based) of ``n_sections``.
    title : str
        The section's title.
    detail : str
        The step within the section.
    done, total : int or None
        Steps done of ``total`` (None when not counted).
    """

    section: int
    n_sections: int
    title: str
    detail: str = ""
    done: int | None = None
    total: int | None = None


@dataclass(frozen=True)
class ReportSettings:
    """Everything the report's numbers depend on besides the presets.

    Use :meth:`full` or :meth:`quick_settings`; the quick settings only coarsen the stability
    chart and the bifurcation sweep (every other number is computed exactly as in the full
    report).
    """

    quick: bool = False
    t_end_1dof: float = 150.0
    t_end_2dof: float = 200.0
    chart_p: tuple[float, float, int] = (-1.0, 1.0, 15)
    chart_q: tuple[float, float, int] = (-0.1, 0.1, 15)
    chart_N: int = 12
    bifurcation: tuple[float, float, int] = (0.6, 1.4, 200)
    bifurcation_transient_periods: int = 200
    bifurcation_keep: int = 16
    kick_t: float = 100.0
    kick_dv: float = 0.005
    t_end_supervised: float = 200.0
    measure_periods: int = 50
    measure_dv: float = 1e-6
    spectrum_N: int = 16
    start_fraction: float = 0.1
    workers: int | None = None

    @classmethod
    def full(cls, workers: int | None = None) -> ReportSettings:
        """Return the settings of the full report."""
        return cls(quick=False, workers=workers)

    @classmethod
    def quick_settings(cls, workers: int | None = None) -> ReportSettings:
        """Return the settings of the quick report (coarser chart and sweep)."""
        return cls(
            quick=True,
            chart_p=(-1.0, 1.0, 5),
            chart_q=(-0.1, 0.1, 5),
            bifurcation=(0.6, 1.4, 30),
            workers=workers,
        )

    def to_json(self) -> dict[str, Any]:
        """Return the settings as plain JSON values."""
        return to_json(self)

    def t_end(self, sysname: str) -> float:
        """Return the length of the runs from rest of ``sysname`` ('1dof' or '2dof')."""
        return self.t_end_1dof if sysname == "1dof" else self.t_end_2dof


@dataclass(frozen=True)
class StartCase:
    """One start state of the sensitivity study of section 1.

    ``settling`` maps a case ('1dof.no_loop', '1dof.loop', '2dof.no_loop', '2dof.loop') to the
    settling times per DOF, counted from ``t_start`` of that system's run (None: not settled).
    """

    key: str
    label: str
    description: dict[str, str]
    t_start: dict[str, float]
    settling: dict[str, tuple[float | None, ...]]


@dataclass(frozen=True)
class Correction:
    """One correction to the paper's formulas, with the check values computed in this run.

    ``verdict`` is derived from the check values (see :mod:`vibroimpact.report.verdicts`);
    ``checks`` are the keys of the entries holding them.
    """

    key: str
    equation: str
    verdict: str
    printed: str
    corrected: str
    checks: tuple[str, ...]


@dataclass(frozen=True)
class Section:
    """What one section computed: its entries, its runs and its other results.

    Attributes
    ----------
    entries : tuple of Entry
        The section's numbers, in the report's order.
    runs : mapping
        Its trajectories by name (for the figures).
    data : mapping
        Its other results (orbits, the chart, the sweep, ...) by name.
    """

    entries: tuple[Entry, ...] = ()
    runs: Mapping[str, Any] = field(default_factory=dict)
    data: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Reproduction:
    """The result of :func:`~vibroimpact.report.reproduce`: plain data for the renderers."""

    settings: ReportSettings
    models: dict[str, Any]
    starts: tuple[StartCase, ...]
    runs: dict[str, Any]
    corrections: tuple[Correction, ...]
    chart: Any
    design: Any
    bifurcation: Any
    entries: tuple[Entry, ...]
    timings: dict[str, float]
    version: str

    def entry(self, key: str) -> Entry:
        """Return the entry named ``key`` (KeyError if there is none)."""
        for e in self.entries:
            if e.key == key:
                return e
        raise KeyError(key)

    def value(self, key: str) -> Any:
        """Return our value of the entry named ``key``."""
        return self.entry(key).ours


class Clock:
    """Section timings and progress events for :func:`~vibroimpact.report.reproduce`."""

    def __init__(self, progress: Callable[[ProgressEvent], Any] | None) -> None:
        self.progress = progress
        self.timings: dict[str, float] = {}
        self.section = 0
        self._t = time.perf_counter()

    def start(self, section: int) -> None:
        """Start timing section ``section`` (1-based) and say so."""
        self.section = section
        self._t = time.perf_counter()
        self.tell()

    def stop(self) -> None:
        """Record the time of the current section."""
        self.timings[SECTIONS[self.section - 1]] = time.perf_counter() - self._t

    def tell(self, detail: str = "", done: int | None = None, total: int | None = None) -> None:
        """Send a progress event for the current section."""
        if self.progress is not None:
            self.progress(
                ProgressEvent(
                    self.section, len(SECTIONS), SECTIONS[self.section - 1], detail, done, total
                )
            )


def published(key: str) -> float:
    """Return the paper's published value ``key`` (:data:`vibroimpact.paper.PUBLISHED`)."""
    from ..paper import PUBLISHED

    return PUBLISHED[key]["value"]


def settling(traj: Any, t_start: float = 0.0) -> tuple[float | None, ...]:
    """Return the settling times of ``traj`` per DOF, counted from ``t_start``."""
    from ..analysis import settling_time

    return tuple(None if v is None else float(v) - t_start for v in settling_time(traj).per_dof)


def since(t: float | None, t0: float) -> float | None:
    """Return ``t - t0`` (None for None)."""
    return None if t is None else t - t0


def run_note(traj: Any) -> str:
    """Return '' for a complete run, else why and where it stopped."""
    if traj.status.ok:
        return ""
    return f"the run stopped at t = {traj.t_end:.2f} s ({traj.message})"


def model_params(model: Any, **extra: Any) -> dict[str, Any]:
    """Return the model's parameters (those set) with ``extra`` added."""
    params = {k: v for k, v in model.parameters().items() if v is not None}
    params.update(extra)
    return params
