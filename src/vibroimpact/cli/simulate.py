"""``vibroimpact simulate``: integrate a model from a start state and summarise the run.

``vibroimpact simulate (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
[--x0 X,...] [--v0 V,...] [--state NAME=VALUE ...] [--t-end T] [--loop on|off|supervised]
[--kick T:DOF:DV[:DX] ...] [--rtol R] [--atol A] [--breakpoints auto|adaptive|exact]
[--engine auto|compiled|python]
[--out FILE.nc|FILE.csv] [--force] [--plot FILE.png] [--json]``

A config file may hold all of these (``[run]`` and ``[output]`` tables, see ``docs/cli.md``);
options on the command line override it. ``--t-end`` defaults to 150 s for 1-DOF models and
200 s for 2-DOF (and larger) ones: the paper's figures 3 and 8 settle within these spans; a
general model has no default. ``--json`` prints exactly one JSON object (see
:func:`simulate_summary`). Exit code 1 if the run ended early (status not 'success'; the outputs
are still written).
"""

from __future__ import annotations

import argparse
from typing import Any

from .._version import __version__
from ..errors import ParameterError
from .common import (
    Command,
    CommandError,
    add_model_arguments,
    add_start_arguments,
    check_not_finished,
    check_outputs,
    config_from_args,
    is_general,
    model_source,
    parse_vector,
    print_json,
    start_hint,
)

__all__ = ["COMMAND", "simulate_summary", "default_t_end", "parse_kick"]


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


def parse_kick(text: str) -> Any:
    """Parse ``T:DOF:DV`` or ``T:DOF:DV:DX`` into a :class:`~vibroimpact.Kick`.

    At time T the velocity of DOF jumps by DV [m/s] and its displacement by DX [m] (default 0).

    Parameters
    ----------
    text : str
        The value of one ``--kick``.

    Returns
    -------
    Kick

    Examples
    --------
    >>> parse_kick("100:0:0.005")
    Kick(t=100.0, dof=0, dv=0.005, dx=0.0)
    >>> parse_kick("50:1:0:-0.01").dx
    -0.01
    """
    from ..engine.options import Kick

    valid = "must be T:DOF:DV or T:DOF:DV:DX, e.g. 100:0:0.005 (DOF an integer from 0)"
    parts = text.split(":")
    if len(parts) not in (3, 4):
        raise ParameterError("kick", text, valid)
    try:
        t, dv = float(parts[0]), float(parts[2])
        dof = int(parts[1])
        dx = float(parts[3]) if len(parts) == 4 else 0.0
    except ValueError:
        raise ParameterError("kick", text, valid) from None
    return Kick(t=t, dof=dof, dv=dv, dx=dx)


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact simulate`` to ``p``."""
    add_model_arguments(p)
    add_start_arguments(p)
    p.add_argument(
        "--state",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="start value of a general model's state (repeatable; default: its [initial])",
    )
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
        default=None,
        help="the delay loop: always on (default), off, or switched by the supervisor",
    )
    p.add_argument(
        "--kick",
        metavar="T:DOF:DV[:DX]",
        action="append",
        default=[],
        help="a disturbance at time T: v[DOF] += DV, x[DOF] += DX (repeatable)",
    )
    p.add_argument("--rtol", type=float, metavar="R", default=None, help="relative tolerance")
    p.add_argument("--atol", type=float, metavar="A", default=None, help="absolute tolerance")
    p.add_argument(
        "--breakpoints",
        choices=("auto", "adaptive", "exact"),
        default=None,
        help="the delay's breakpoints t_i + j T after an impact: adaptive (each depth j only "
        "while its jump can matter at the tolerance), exact (every j up to the depth), or auto "
        "(default: adaptive in the built-in models' engines, exact for general models)",
    )
    p.add_argument(
        "--engine",
        choices=("auto", "compiled", "python"),
        default=None,
        help="the engine (default auto: compiled where it applies, else Python)",
    )
    p.add_argument(
        "--keep",
        choices=("all", "events"),
        default=None,
        help="what the run keeps: the full dense record (all, default) or, in bounded memory "
        "for long runs, the impacts, events, settling time and a trace every --sample-dt",
    )
    p.add_argument(
        "--sample-dt",
        type=float,
        metavar="DT",
        default=None,
        help="with --keep events: the trace's sampling interval [s] (default: a 16th of the "
        "forcing period)",
    )
    p.add_argument(
        "--out", metavar="FILE", default=None, help="save the run: .nc (complete) or .csv"
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the overview figure")
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def _states(model: Any, values: Any) -> dict[str, float] | None:
    """``values`` (a state vector) as ``{state name: value}`` for a general model, else a list."""
    row = [float(v) for v in values]
    return dict(zip(model.states, row, strict=True)) if is_general(model) else None


def _breakpoints(opts: Any, general: bool) -> str | None:
    """How the run placed its breakpoints: 'adaptive' or 'exact' (None without options).

    ``adaptive_breakpoints=None`` is adaptive in the built-in models' engines and exact in the
    general engine (:class:`~vibroimpact.engine.options.SolverOptions`).
    """
    flag = getattr(opts, "adaptive_breakpoints", "missing")
    if flag == "missing":
        return None
    if flag is None:
        flag = not general
    return "adaptive" if flag else "exact"


def _event_row(ev: Any, traj: Any) -> dict[str, Any]:
    """One event as plain data: time, kind, the DOF and stop (or friction element), detail."""
    row: dict[str, Any] = {
        "t": float(ev.t),
        "kind": ev.kind.value,
        "detail": ev.detail,
        "dof": None,
        "stop": None,
    }
    word, _, rest = ev.detail.partition(" ")
    index = int(rest.split()[0]) if rest.split() and rest.split()[0].isdigit() else None
    if word == "stop" and index is not None:
        row["stop"] = index
        if traj.system is not None:
            row["dof"] = int(traj.system.stops[index].dof)
        else:
            impacts = [e.impact for e in traj.model.events if e.impact is not None]
            if index < len(impacts):
                row["dof"] = int(impacts[index].position)
    elif word == "dof" and index is not None:
        row["dof"] = index
    elif word == "friction" and index is not None:
        row["friction"] = index
    if ev.kind.value == "event":
        row["name"] = getattr(ev, "name", "") or ev.detail
        row["mode_before"] = getattr(ev, "mode_before", "")
        row["mode_after"] = getattr(ev, "mode_after", "")
        for side in ("y_before", "y_after"):
            y = getattr(ev, side, ())
            row[side] = _states(traj.model, y) if len(y) else None
    return row


def _start(traj: Any) -> dict[str, Any]:
    """The start state of the run (the right limit at t_start)."""
    y = traj.state(traj.t_start, side="right")
    if is_general(traj.model):
        return {"t": float(traj.t_start), "state": _states(traj.model, y)}
    n = traj.n_dof
    return {
        "t": float(traj.t_start),
        "x0": [float(v) for v in y[:n]],
        "v0": [float(v) for v in y[n:]],
    }


def _settling(traj: Any, settling: Any) -> dict[str, Any] | None:
    if settling is None and traj.system is None:
        # a general model: by the paper's definition when it has a delay and a parameter mu
        if not traj.model.delays or "mu" not in traj.model.parameters():
            return None
    if settling is None:
        settling = traj.settling_time()
    return {
        "mu": float(settling.mu),
        "per_dof": list(settling.per_dof),
        "names": list(settling.names),
    }


def simulate_summary(
    traj: Any, settling: Any = None, n_last: int = 5, kicks: Any = ()
) -> dict[str, Any]:
    """Return the JSON summary of a run printed by ``vibroimpact simulate --json``.

    Parameters
    ----------
    traj : Trajectory
        The run.
    settling : SettlingTime, optional
        Its settling time (default: ``traj.settling_time()``; for a general model only when it
        declares a delay and a parameter ``mu``).
    n_last : int
        How many of the last impacts to list.
    kicks : sequence of Kick
        The disturbances the run was given (echoed).

    Returns
    -------
    dict
        The schema is in ``docs/cli.md``: ``status``, ``message``, ``t_start``, ``t_end``,
        ``model``, ``parameters``, ``start``, ``loop``, ``kicks``, ``impacts`` (count and the
        last ``n_last`` rows), ``events`` (every event: ``t``, ``kind``, ``dof``, ``stop``,
        ``detail``; a general model's events also ``name``, ``mode_before``, ``mode_after``,
        ``y_before``, ``y_after``), ``event_counts``, ``regimes``, ``grazing``, ``engine``,
        ``steps``, ``tolerances``, ``settling_time``, ``loop_intervals``, ``terminal``,
        ``version``.
    """
    model = traj.model
    general = is_general(model)
    kept = hasattr(traj, "sample_t")
    params = model.parameters() if hasattr(model, "parameters") else {}
    events = [_event_row(ev, traj) for ev in traj.events]
    counts: dict[str, int] = {}
    for row in events:
        counts[row["kind"]] = counts.get(row["kind"], 0) + 1
    opts = traj.options
    info = traj.info
    out: dict[str, Any] = {
        "status": traj.status.value,
        "message": traj.message,
        "t_start": float(traj.t_start),
        "t_end": float(traj.t_end),
        "model": type(model).__name__ if model is not None else "LinearSystem",
        "parameters": params,
        "start": _start(traj),
        "loop": traj.loop_mode,
        "kicks": [{"t": k.t, "dof": k.dof, "dv": k.dv, "dx": k.dx} for k in kicks],
        "impacts": {
            "count": len(traj.impacts),
            "last": [
                {k: r[k] for k in ("t", "dof", "v_minus", "v_plus")}
                for r in traj.impacts.rows(last=n_last)
            ],
        },
        "events": events,
        "event_counts": counts,
        "regimes": [
            {"t_start": float(a), "t_end": float(b), "regime": label}
            for a, b, label in traj.regimes()
        ],
        "modes": [
            {"t_start": float(a), "t_end": float(b), "mode": mode} for a, b, mode in traj.modes()
        ],
        # a kept run (keep='events') has no dense record to search for grazing
        "grazing": None if kept else [_event_row(ev, traj) for ev in traj.grazing()],
        "engine": {
            "name": info.get("engine"),
            "reason": info.get("engine_reason", info.get("fallback")),
        },
        "steps": {
            "accepted": traj.n_steps,
            "rejected": info.get("n_rejected"),
            "function_evaluations": info.get("n_fev"),
        },
        "tolerances": {
            "rtol": getattr(opts, "rtol", None),
            "atol": getattr(opts, "atol", None),
            "breakpoints": _breakpoints(opts, general),
        },
        "settling_time": _settling(traj, settling),
        "loop_intervals": [[float(a), float(b)] for a, b in traj.loop_intervals],
        "terminal": info.get("terminal"),
        "version": __version__,
    }
    if general:
        out["states"] = list(model.states)
        out["source"] = model.source
    if kept:
        out["kept"] = {
            "what": "events",
            "sample_dt": float(traj.sample_dt),
            "samples": int(len(traj.sample_t)),
            "tail": [float(traj.tail.t_start), float(traj.tail.t_end)],
        }
    return out


def _units(traj: Any, dof: int | None) -> tuple[str, str]:
    """The time unit and the unit of the impact velocity on ``dof``, each with its space.

    The built-in models are in SI units (s, m/s); a general model's equations carry no units,
    so it prints only what its ``units`` table declares (nothing by default).
    """
    if traj.system is not None:
        return " s", " m/s"
    model = traj.model
    velocity = ""
    for ev in model.events if dof is not None else ():
        if ev.impact is not None and ev.impact.position == dof:
            velocity = model.unit(model.states[ev.impact.velocity])
            break
    t = model.unit("t")
    return (f" {t}" if t else ""), (f" {velocity}" if velocity else "")


def human_summary(traj: Any, summary: dict[str, Any], source: str) -> str:
    """Return the text ``vibroimpact simulate`` prints without ``--json``.

    Times and impact velocities carry the model's units: s and m/s for the built-in models,
    the declared ``units`` of a general model (none if it declares none).
    """
    imp = summary["impacts"]
    st = summary["settling_time"]
    names = traj.system.names if traj.system is not None else traj.model.states
    eng = summary["engine"]
    engine = f"{eng['name']} engine" + (f" ({eng['reason']})" if eng["reason"] else "")
    tu, _ = _units(traj, None)
    lines = [
        f"{source} ({summary['model']}): {summary['status']} ({summary['message']}), "
        f"t = {traj.t_start:g} .. {summary['t_end']:g}{tu}, {traj.n_steps} steps, {engine}",
        f"impacts: {imp['count']}",
    ]
    if imp["last"]:
        r = imp["last"][-1]
        vu = _units(traj, r["dof"])[1]
        lines[-1] += (
            f", last at t = {r['t']:.6g}{tu} on {names[r['dof']]} "
            f"(v- = {r['v_minus']:.6g}, v+ = {r['v_plus']:.6g}{vu})"
        )
    if summary["event_counts"]:
        counts: dict[str, int] = {}
        for e in summary["events"]:  # a general model's own events by their names
            key = f"'{e['name']}'" if e["kind"] == "event" else e["kind"]
            counts[key] = counts.get(key, 0) + 1
        lines.append("events: " + ", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
    other = [r for r in summary["regimes"] if r["regime"] != "free"]
    if other:
        total: dict[str, float] = {}
        for r in other:
            total[r["regime"]] = total.get(r["regime"], 0.0) + r["t_end"] - r["t_start"]
        lines.append(
            "regimes: " + ", ".join(f"{k} {v:.6g}{tu} in all" for k, v in sorted(total.items()))
        )
    if summary["grazing"]:
        lines.append(f"grazing: {len(summary['grazing'])} events")
    if summary["terminal"]:
        lines.append(f"ended by the terminal event {summary['terminal']!r}")
    if st is not None:
        per = ", ".join(
            f"{n} {'not settled' if v is None else f'{v:.6g}{tu}'}"
            for n, v in zip(st["names"], st["per_dof"], strict=True)
        )
        lines.append(f"settling time (mu = {st['mu']:g}): {per}")
    if summary["loop_intervals"]:
        spans = ", ".join(f"[{a:g}, {b:g}]" for a, b in summary["loop_intervals"])
        lines.append(f"loop on: {spans}")
    elif not is_general(traj.model):
        lines.append("loop on: never")
    return "\n".join(lines)


def _setting(args: argparse.Namespace, run: dict[str, Any], name: str, default: Any) -> Any:
    """The command line's value of ``name`` if given, else the config's, else ``default``."""
    value = getattr(args, name)
    if value is not None:
        return value
    return run.get(name, default)


def _resolve(args: argparse.Namespace) -> dict[str, Any]:
    """The run's model and settings: the command line over the config file over defaults."""
    from ..config import parse_set

    cfg = config_from_args(args)
    model, run, output = cfg.model, cfg.run, cfg.output
    general = is_general(model)
    t_end = _setting(args, run, "t_end", None)
    if t_end is None:
        if general:
            raise CommandError(
                f"{model.source or 'the model'}: a general model has no default end time; "
                "give --t-end T (or t_end in the config's [run] table)"
            )
        t_end = default_t_end(model)
    if general:
        for opt in ("x0", "v0"):
            if getattr(args, opt) is not None:
                raise ParameterError(
                    opt,
                    getattr(args, opt),
                    "a general model's start is given by --state NAME=VALUE",
                )
        if args.kick or run.get("kicks") or (args.loop or run.get("loop")):
            raise CommandError(
                "--kick and --loop are for the built-in models; a general model writes its "
                "disturbances and loop as events and terms of its equations"
            )
    elif args.state:
        raise ParameterError("state", args.state, "is for general models; use --x0 and --v0")
    state = parse_set(args.state) if args.state else run.get("state")
    if state is not None and general:
        unknown = [k for k in state if k not in model.states]
        if unknown:
            raise ParameterError(
                "state",
                unknown[0],
                "unknown state; the model's states are: " + ", ".join(model.states),
            )
        for k, v in state.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParameterError(f"state {k}", v, "must be a real number, e.g. --state x=0.01")
        start = dict(zip(model.states, model.initial_state, strict=True))
        state = {**start, **{k: float(v) for k, v in state.items()}}
    x0 = parse_vector(args.x0, "x0")
    v0 = parse_vector(args.v0, "v0")
    return {
        "model": model,
        "t_end": t_end,
        "x0": x0 if x0 is not None else run.get("x0"),
        "v0": v0 if v0 is not None else run.get("v0"),
        "x0_given": x0 is not None or "x0" in run,
        "state": state,
        "loop": _setting(args, run, "loop", "on"),
        "kicks": tuple(parse_kick(k) for k in args.kick) if args.kick else run.get("kicks", ()),
        "rtol": _setting(args, run, "rtol", None),
        "atol": _setting(args, run, "atol", None),
        "breakpoints": _setting(args, run, "breakpoints", "auto"),
        "engine": _setting(args, run, "engine", "auto"),
        "out": args.out if args.out is not None else output.get("out"),
        "plot": args.plot if args.plot is not None else output.get("plot"),
        "json": args.json or output.get("json", False),
        "force": args.force or output.get("force", False),
        "keep": _setting(args, run, "keep", "all"),
        "sample_dt": _setting(args, run, "sample_dt", None),
    }


def _simulate(r: dict[str, Any]) -> Any:
    """Run the simulation the resolved settings ``r`` describe."""
    from ..simulation import simulate
    from .progress import compile_notice, working

    model = r["model"]
    kw: dict[str, Any] = dict(rtol=r["rtol"], atol=r["atol"], engine=r["engine"])
    if r["breakpoints"] != "auto":
        from ..engine.options import SolverOptions

        kw["options"] = SolverOptions(adaptive_breakpoints=r["breakpoints"] == "adaptive")
    if r["keep"] == "events":
        from ..engine.longrun import KeepEvents

        kw["keep"] = KeepEvents(sample_dt=r["sample_dt"])
    elif r["sample_dt"] is not None:
        raise ParameterError("sample-dt", r["sample_dt"], "is for --keep events")
    if is_general(model):
        kw["y0"] = r["state"]
    else:
        kw.update(x0=r["x0"], v0=r["v0"], loop=r["loop"], kicks=r["kicks"])
        if not r["x0_given"]:
            try:
                model.system().check_state([0.0] * model.system().n_dof)
            except ParameterError as exc:
                raise start_hint(model, exc) from None
    with compile_notice(r["engine"], general=is_general(model)), working("simulate"):
        return simulate(model, r["t_end"], **kw)


def _write(traj: Any, r: dict[str, Any]) -> list[str]:
    """Write ``--out`` and ``--plot``; return what was written."""
    from ..io import save

    written = []
    kept = hasattr(traj, "sample_t")
    if r["out"] is not None:
        written.append(str(save(traj, r["out"])))
    if r["plot"] is not None:
        from ..plot import impact_map, overview, save_figure

        if kept:  # no dense record for the overview: the impact map of what was kept
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(6.4, 4.8))
            impact_map(traj, ax=ax)
            written.append(str(save_figure(fig, r["plot"], dpi=120)))
            plt.close(fig)
        else:
            written.append(str(save_figure(overview(traj), r["plot"], dpi=120)))
    return written


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact simulate``; return 0, or 1 if the run ended early."""
    r = _resolve(args)
    check_outputs(r["out"], r["plot"])
    if r["keep"] == "events" and r["out"] is not None and not r["out"].lower().endswith(".nc"):
        raise ParameterError("out", r["out"], "a run with --keep events is written to .nc")
    check_not_finished(r["out"], r["force"])
    traj = _simulate(r)
    summary = simulate_summary(traj, kicks=r["kicks"])
    written = _write(traj, r)
    if r["json"]:
        print_json(summary)
    else:
        print(human_summary(traj, summary, model_source(args)))
        for w in written:
            print(f"wrote {w}")
    return 0 if traj.status.ok else 1


COMMAND = Command("simulate", "integrate a model from rest and summarise the run", configure, run)
