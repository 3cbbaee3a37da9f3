"""Section 1: the two systems (parameters, coefficients) and the start states."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import Clock, Entry, ReportSettings, Section, StartCase, published, settling
from .verdicts import PLOT_READING, SETTLING_KEYS, within

__all__ = ["CASES", "compute_starts", "compute"]

#: The four runs of each start state: (system, loop).
CASES: tuple[str, ...] = ("1dof.no_loop", "1dof.loop", "2dof.no_loop", "2dof.loop")

_START_LABELS = {
    "rest": "rest (default)",
    "small_x": "small displacement",
    "small_v": "small velocity",
    "linear": "linear steady state",
}


def _start_state(key: str, model: Any, s: ReportSettings) -> tuple[Any, Any, float, str]:
    """Return (x0, v0, t0, description) of the start ``key`` for ``model``."""
    from ..analysis import LinearFlow

    system = model.system()
    n = system.n_dof
    stop = system.stops[0]
    d = stop.dof
    name = system.names[d]
    x0, v0 = np.zeros(n), np.zeros(n)
    t0 = 0.0
    if key == "rest":
        desc = "at rest at x = 0 at t = 0, history x(t < 0) = 0 (rest)"
    elif key == "small_x":
        x0[d] = s.start_fraction * stop.position
        desc = (
            f"{name}(0) = {s.start_fraction:g} * s = {x0[d]:.4g} m (s: the stop), at "
            "rest, history = start"
        )
    elif key == "small_v":
        v0[d] = s.start_fraction * stop.position * system.omega
        desc = (
            f"{name}'(0) = {s.start_fraction:g} * s * omega = {v0[d]:.4g} m/s at x = 0, "
            "history = start"
        )
    else:
        flow = LinearFlow(system)
        grid = np.linspace(0.0, system.period, 2001)[:-1]
        yp = flow.particular(grid)
        j = int(np.argmin(stop.side * yp[:, d]))
        t0 = float(grid[j])
        x0, v0 = yp[j, :n], yp[j, n:]
        desc = (
            f"on the steady state of the system without the stop, at t0 = {t0:.4g} s "
            f"where {name} is lowest ({name} = {x0[d]:.4g} m); history = that state; "
            "times counted from t0"
        )
    return x0, v0, t0, desc


def compute_starts(models: dict[str, Any], s: ReportSettings, clock: Clock) -> list[StartCase]:
    """Return the settling times from a few start states.

    The starts: rest (the default), a small displacement, a small velocity of the impacting
    mass, and the linear steady state (no stop).
    """
    from .. import simulate

    out = []
    for i, key in enumerate(_START_LABELS):
        clock.tell(f"start state '{key}'", i, len(_START_LABELS))
        desc, t_starts, times = {}, {}, {}
        for sysname in ("1dof", "2dof"):
            base = models[sysname]
            x0, v0, t0, desc[sysname] = _start_state(key, base, s)
            q_loop = published(f"{sysname}.q_loop")
            for case, q in (("no_loop", 0.0), ("loop", q_loop)):
                traj = simulate(base.replace(q=q), t0 + s.t_end(sysname), t_start=t0, x0=x0, v0=v0)
                times[f"{sysname}.{case}"] = settling(traj, t0)
            t_starts[sysname] = t0
        out.append(StartCase(key, _START_LABELS[key], desc, t_starts, times))
    return out


def _system_entries(models: dict[str, Any]) -> list[Entry]:
    out = []
    for sysname, preset_name in (("1dof", "paper-1dof"), ("2dof", "paper-2dof")):
        model = models[sysname]
        where = "section 3.2" if sysname == "1dof" else "section 4"
        for name, value in model.parameters().items():
            if value is None:
                continue
            out.append(
                Entry(
                    f"{sysname}.parameter.{name}",
                    f"{sysname} parameter {name}",
                    value,
                    value,
                    f"preset '{preset_name}' ({where} of the paper)",
                    {"preset": preset_name},
                )
            )
        for name, value in model.coefficients().items():
            out.append(
                Entry(
                    f"{sysname}.coefficient.{name}",
                    f"{sysname} coefficient {name}",
                    None,
                    float(value),
                    f"{type(model).__name__}.coefficients() (eq. "
                    f"{'1' if sysname == '1dof' else '18'})",
                    {"preset": preset_name},
                )
            )
    return out


def _start_entries(sc: StartCase, models: dict[str, Any], s: ReportSettings) -> list[Entry]:
    out = []
    names = {"1dof": ("x",), "2dof": ("m1", "m2")}
    for case in CASES:
        sysname = case.split(".")[0]
        for i, v in enumerate(sc.settling[case]):
            mass = "" if sysname == "1dof" else f".{names[sysname][i]}"
            pkey = f"{sysname}.settling_time.{case.split('.')[1]}{mass}"
            out.append(
                Entry(
                    f"start.{sc.key}.{case}{mass}",
                    f"settling time, {case}{mass}, start: {sc.label}",
                    published(pkey),
                    v,
                    "simulate (compiled engine, rtol 1e-10) from this start + settling_time "
                    "(last upward crossing of mu by |x(t) - x(t-T)|), counted from the start",
                    {
                        "start": sc.description[sysname],
                        "q": published(f"{sysname}.q_loop") if case.endswith(".loop") else 0.0,
                        "mu": models[sysname].mu,
                        "t_end": s.t_end(sysname),
                    },
                    "s",
                )
            )
    n_ok = sum(
        within(published(k), sc.settling[case][i], PLOT_READING) for k, case, i, _ in SETTLING_KEYS
    )
    out.append(
        Entry(
            f"start.{sc.key}.n_reproduced",
            f"published settling times reproduced, start: {sc.label}",
            None,
            n_ok,
            f"count of the 6 published settling times matched within {PLOT_READING} s",
            {"tolerance_s": PLOT_READING},
        )
    )
    return out


def compute(models: dict[str, Any], s: ReportSettings, clock: Clock) -> Section:
    """Return section 1: the systems' parameters and coefficients, and the start states.

    ``data['starts']`` is the tuple of :class:`StartCase`.
    """
    entries = _system_entries(models)
    starts = compute_starts(models, s, clock)
    for sc in starts:
        entries += _start_entries(sc, models, s)
    return Section(entries=tuple(entries), data={"starts": tuple(starts)})
