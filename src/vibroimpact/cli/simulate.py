"""``vibroimpact simulate``: integrate a model from a start state and summarise the run.

``vibroimpact simulate (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
[--x0 X,...] [--v0 V,...] [--t-end T] [--loop on|off|supervised] [--rtol R] [--atol A]
[--out FILE.nc|FILE.csv] [--plot FILE.png] [--json]``

``--t-end`` defaults to 150 s for 1-DOF models and 200 s for 2-DOF (and larger) ones: the
paper's figures 3 and 8 settle within these spans. ``--json`` prints exactly one JSON object
(see :func:`simulate_summary`). Exit code 1 if the run ended early (status not 'success'; the
outputs are still written).
"""

from __future__ import annotations

import argparse
from typing import Any

from .._version import __version__
from .common import (
    Command,
    add_model_arguments,
    add_start_arguments,
    check_outputs,
    model_from_args,
    model_source,
    parse_vector,
    print_json,
)

__all__ = ["COMMAND", "simulate_summary", "default_t_end"]


def default_t_end(model: Any) -> float:
    """Return 150 s for a 1-DOF model, 200 s for 2 or more DOFs (see the module docstring).

    Parameters
    ----------
    model : OneDOF, TwoDOF or LinearSystem

    Returns
    -------
    float
    """
    return 150.0 if model.system().n_dof == 1 else 200.0


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact simulate`` to ``p``."""
    add_model_arguments(p)
    add_start_arguments(p)
    p.add_argument(
        "--t-end",
        type=float,
        metavar="T",
        default=None,
        help="end of the run [s] (default 150 for 1-DOF models, 200 for 2-DOF)",
    )
    p.add_argument(
        "--loop",
        choices=("on", "off", "supervised"),
        default="on",
        help="the delay loop: always on (default), off, or switched by the supervisor",
    )
    p.add_argument("--rtol", type=float, metavar="R", default=None, help="relative tolerance")
    p.add_argument("--atol", type=float, metavar="A", default=None, help="absolute tolerance")
    p.add_argument(
        "--out", metavar="FILE", default=None, help="save the run: .nc (complete) or .csv"
    )
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the overview figure")
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def simulate_summary(traj: Any, settling: Any = None, n_last: int = 5) -> dict[str, Any]:
    """Return the JSON summary of a run printed by ``vibroimpact simulate --json``.

    Parameters
    ----------
    traj : Trajectory
        The run.
    settling : SettlingTime, optional
        Its settling time (default: ``traj.settling_time()``).
    n_last : int
        How many of the last impacts to list.

    Returns
    -------
    dict
        ``{"status": str, "message": str, "t_end": float, "model": str (the model's class
        name), "impacts": {"count": int, "last": [{"t", "dof", "v_minus", "v_plus"}, ...]},
        "settling_time": {"mu": float, "per_dof": [float | null, ...]},
        "loop_intervals": [[float, float], ...], "parameters": {name: value},
        "version": str}``. ``impacts.last`` holds at most ``n_last`` rows, oldest first; a
        ``per_dof`` entry is null where the run has not settled.
    """
    if settling is None:
        settling = traj.settling_time()
    model = traj.model
    params = model.parameters() if hasattr(model, "parameters") else {}
    return {
        "status": traj.status.value,
        "message": traj.message,
        "t_end": float(traj.t_end),
        "model": type(model).__name__ if model is not None else "LinearSystem",
        "impacts": {
            "count": len(traj.impacts),
            "last": [
                {k: r[k] for k in ("t", "dof", "v_minus", "v_plus")}
                for r in traj.impacts.rows(last=n_last)
            ],
        },
        "settling_time": {"mu": float(settling.mu), "per_dof": list(settling.per_dof)},
        "loop_intervals": [[float(a), float(b)] for a, b in traj.loop_intervals],
        "parameters": params,
        "version": __version__,
    }


def human_summary(traj: Any, summary: dict[str, Any], source: str) -> str:
    """Return the text ``vibroimpact simulate`` prints without ``--json``."""
    imp = summary["impacts"]
    st = summary["settling_time"]
    names = traj.system.names
    lines = [
        f"{source} ({summary['model']}): {summary['status']} ({summary['message']}), "
        f"t = {traj.t_start:g} .. {summary['t_end']:g} s, {traj.n_steps} steps",
        f"impacts: {imp['count']}",
    ]
    if imp["last"]:
        r = imp["last"][-1]
        lines[-1] += (
            f", last at t = {r['t']:.6g} s on {names[r['dof']]} "
            f"(v- = {r['v_minus']:.6g}, v+ = {r['v_plus']:.6g} m/s)"
        )
    per = ", ".join(
        f"{n} {'not settled' if v is None else f'{v:.6g} s'}"
        for n, v in zip(names, st["per_dof"], strict=True)
    )
    lines.append(f"settling time (mu = {st['mu']:g}): {per}")
    if summary["loop_intervals"]:
        spans = ", ".join(f"[{a:g}, {b:g}]" for a, b in summary["loop_intervals"])
        lines.append(f"loop on: {spans}")
    else:
        lines.append("loop on: never")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact simulate``; return 0, or 1 if the run ended early."""
    from ..io import save
    from ..simulation import simulate

    model = model_from_args(args)
    t_end = default_t_end(model) if args.t_end is None else args.t_end
    check_outputs(args.out, args.plot)
    traj = simulate(
        model,
        t_end,
        x0=parse_vector(args.x0, "x0"),
        v0=parse_vector(args.v0, "v0"),
        loop=args.loop,
        rtol=args.rtol,
        atol=args.atol,
    )
    summary = simulate_summary(traj)
    written = []
    if args.out is not None:
        written.append(str(save(traj, args.out)))
    if args.plot is not None:
        from ..plot import overview, save_figure

        written.append(str(save_figure(overview(traj), args.plot, dpi=120)))
    if args.json:
        print_json(summary)
    else:
        print(human_summary(traj, summary, model_source(args)))
        for w in written:
            print(f"wrote {w}")
    return 0 if traj.status.ok else 1


COMMAND = Command("simulate", "integrate a model from rest and summarise the run", configure, run)
