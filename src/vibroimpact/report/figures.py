"""Sections 2 and 3: figures 3 (1-DOF) and 8 (2-DOF) redone, from rest."""

from __future__ import annotations

from typing import Any

from .base import Entry, ReportSettings, Section, model_params, published, run_note, settling
from .verdicts import settling_verdict

__all__ = ["compute"]


def compute(sysname: str, models: dict[str, Any], s: ReportSettings) -> Section:
    """Return the runs of figure 3 (``sysname='1dof'``) or 8 (``'2dof'``) and their numbers.

    The runs are ``runs['fig3.no_loop']``, ``runs['fig3.loop']`` (or ``fig8.*``); the
    entries hold the settling times with their verdicts, and each run's end and impacts.
    """
    from .. import simulate

    base = models[sysname]
    t_end = s.t_end(sysname)
    fig = "3" if sysname == "1dof" else "8"
    q_loop = published(f"{sysname}.q_loop")
    names = ("x",) if sysname == "1dof" else ("m1", "m2")
    entries: list[Entry] = []
    runs: dict[str, Any] = {}
    for case, q in (("no_loop", 0.0), ("loop", q_loop)):
        model = base.replace(q=q)
        traj = simulate(model, t_end)
        runs[f"fig{fig}.{case}"] = traj
        note = run_note(traj)
        for i, v in enumerate(settling(traj)):
            mass = "" if sysname == "1dof" else f".{names[i]}"
            key = f"{sysname}.settling_time.{case}{mass}"
            verdict = settling_verdict(key, published(key), v).text
            entries.append(
                Entry(
                    key,
                    f"settling time {sysname} {case.replace('_', ' ')}{mass.replace('.', ' ')}",
                    published(key),
                    v,
                    "simulate from rest (compiled engine, rtol 1e-10, atol 1e-12) + settling_time: "
                    "the last time |x(t) - x(t-T)| rises to mu",
                    model_params(model, t_end=t_end, start="rest"),
                    "s",
                    verdict + (f"; {note}" if note else ""),
                )
            )
        entries.append(
            Entry(
                f"{sysname}.run.{case}.t_end",
                f"end of the {sysname} {case} run",
                None,
                float(traj.t_end),
                "Trajectory.t_end (t_end asked for unless the run stopped early)",
                {"t_end_asked": t_end, "status": traj.status.value, "message": traj.message},
                "s",
                note,
            )
        )
        entries.append(
            Entry(
                f"{sysname}.run.{case}.impacts",
                f"impacts in the {sysname} {case} run",
                None,
                len(traj.impacts),
                "len(Trajectory.impacts)",
                {"t_end": float(traj.t_end)},
            )
        )
    return Section(entries=tuple(entries), runs=runs)
