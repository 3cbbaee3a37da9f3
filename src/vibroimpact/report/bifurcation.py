"""Section 7: a bifurcation diagram of the uncontrolled 1-DOF system over omega/alpha."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from .base import Clock, Entry, ReportSettings, Section

__all__ = ["compute"]


def compute(models: dict[str, Any], s: ReportSettings, clock: Clock) -> Section:
    """Return section 7: the sweep (``data['dataset']``) and its counts.

    The 1-DOF system without the loop is swept over ``omega_ratio`` from rest
    (:func:`vibroimpact.sweep`), keeping the v- of the last impacts of each point.
    """
    from ..sweep import SweepSettings, sweep

    m1 = models["1dof"]
    values = np.linspace(*s.bifurcation[:2], s.bifurcation[2])

    def tick(done: int, total: int) -> None:
        clock.tell("sweep over omega/alpha", done, total)

    ds = sweep(
        m1,
        "omega_ratio",
        values,
        settings=SweepSettings(
            transient_periods=s.bifurcation_transient_periods, keep=s.bifurcation_keep, loop="off"
        ),
        workers=s.workers,
        progress=tick,
    )
    counts = Counter(str(c) for c in ds["classification"].values)
    per = Counter(
        f"{float(n):g}" for n in np.round(np.asarray(ds["n_impacts_per_period"].values), 3)
    )
    mark = float(m1.omega_ratio)
    i = int(np.argmin(np.abs(values - mark)))
    vm = np.asarray(ds["v_minus"].values[i], dtype=float)
    par = {
        "preset": "paper-1dof",
        "parameter": "omega_ratio",
        "range": list(s.bifurcation),
        "transient_periods": s.bifurcation_transient_periods,
        "keep": s.bifurcation_keep,
        "loop": "off",
    }
    entries = (
        Entry("bifurcation.points", "points of the sweep", None, int(values.size), "sweep", par),
        Entry(
            "bifurcation.classification",
            "points per classification",
            None,
            dict(sorted(counts.items())),
            "sweep classification (period-n, chatter, ...)",
            par,
        ),
        Entry(
            "bifurcation.impacts_per_period",
            "points per number of impacts per period",
            None,
            dict(sorted(per.items())),
            "sweep n_impacts_per_period (kept window)",
            par,
        ),
        Entry(
            "bifurcation.mark",
            "the paper's operating point omega/alpha",
            None,
            mark,
            "preset omega_ratio",
            {"preset": "paper-1dof"},
        ),
        Entry(
            "bifurcation.v_minus_near_mark",
            "v- of the kept impacts at the point nearest the operating point",
            None,
            float(np.nanmean(vm)) if np.any(np.isfinite(vm)) else None,
            f"mean of the kept v- at omega/alpha = {values[i]:.4g}",
            par,
            "m/s",
        ),
    )
    return Section(entries=entries, data={"dataset": ds})
