"""The ``vibroimpact`` command line (also ``python -m vibroimpact``). Thin: public calls only.

Subcommands
-----------
simulate
    ``vibroimpact simulate (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
    [--t-end T] [--loop on|off|supervised] [--rtol R] [--atol A] [--out FILE.nc|FILE.csv]
    [--plot FILE.png] [--json]``

    Runs :func:`vibroimpact.simulate` from rest. ``--t-end`` defaults to 150 s for 1-DOF
    models and 200 s for 2-DOF (and larger) ones: the paper's figures 3 and 8 settle within
    these spans. ``--json`` prints exactly one JSON object (see :func:`simulate_summary`).

Exit codes: 0 done; 1 the run ended early (its status is not 'success'; outputs are still
written); 2 an error (bad arguments or parameters, missing or invalid files), reported as one
line ``vibroimpact: error: <message>`` on stderr.

Adding a subcommand
-------------------
Write ``configure(parser)`` and ``run(args) -> int`` functions and register them with
:func:`register` (or the :func:`command` decorator) here; shared options come from
:func:`add_model_arguments` and :func:`model_from_args`, and JSON goes out with
:func:`print_json`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tomllib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import load_config, parse_set
from .errors import ParameterError, VibroimpactError
from .paper import PRESETS, preset

__all__ = [
    "main",
    "Command",
    "COMMANDS",
    "register",
    "command",
    "add_model_arguments",
    "model_from_args",
    "jsonable",
    "print_json",
    "simulate_summary",
    "default_t_end",
]

PROG = "vibroimpact"


# --- registry -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Command:
    """A subcommand: its name, one-line help, how to add its options, and what it runs."""

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: The subcommands, in the order they are listed by ``vibroimpact --help``.
COMMANDS: dict[str, Command] = {}


def register(
    name: str,
    help: str,
    configure: Callable[[argparse.ArgumentParser], None],
    run: Callable[[argparse.Namespace], int],
) -> Command:
    """Add a subcommand (a name may be registered once)."""
    if name in COMMANDS:
        raise ValueError(f"subcommand {name!r} is already registered")
    cmd = Command(name, help, configure, run)
    COMMANDS[name] = cmd
    return cmd


def command(name: str, help: str, configure: Callable[[argparse.ArgumentParser], None]):
    """Decorator form of :func:`register` for the ``run`` function."""

    def deco(run: Callable[[argparse.Namespace], int]):
        register(name, help, configure, run)
        return run

    return deco


# --- argument parsing that reports in one line ----------------------------------------------
class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D401 - argparse's hook
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Vibro-impact dynamics under delayed-feedback control.",
        epilog="Exit codes: 0 done, 1 the run ended early (status not 'success'), 2 error.",
    )
    from ._version import __version__

    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.configure(p)
        p.set_defaults(_run=cmd.run)
    return parser


# --- shared helpers for subcommands ---------------------------------------------------------
def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """``--preset NAME | --config FILE.toml`` (one required), ``--set NAME=VALUE`` (repeatable)."""
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--preset", metavar="NAME", help="a preset model: " + ", ".join(sorted(PRESETS))
    )
    src.add_argument(
        "--config", metavar="FILE.toml", help="a TOML file with preset or model and [parameters]"
    )
    parser.add_argument(
        "--set",
        dest="set",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="override a model parameter (repeatable), e.g. --set q=-0.01",
    )


def model_from_args(args: argparse.Namespace):
    """The model named by ``--preset``/``--config``, with the ``--set`` overrides applied."""
    overrides = parse_set(args.set)
    if args.config is not None:
        model = load_config(args.config)
        return model.replace(**overrides) if overrides else model
    return preset(args.preset, **overrides)


def default_t_end(model) -> float:
    """150 s for a 1-DOF model, 200 s for 2 or more DOFs (see the module docstring)."""
    return 150.0 if model.system().n_dof == 1 else 200.0


def jsonable(value: Any) -> Any:
    """Plain JSON values; NaN and infinities become null (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return jsonable(value.tolist())
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    return v if math.isfinite(v) else None


def print_json(obj: Any) -> None:
    """Write ``obj`` as one line of strict JSON to stdout."""
    sys.stdout.write(json.dumps(jsonable(obj), allow_nan=False) + "\n")


# --- simulate -------------------------------------------------------------------------------
def _add_start_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--x0",
        metavar="X[,X2,...]",
        default=None,
        help="start displacements [m], one per DOF, comma-separated (default: rest at 0)",
    )
    p.add_argument(
        "--v0",
        metavar="V[,V2,...]",
        default=None,
        help="start velocities [m/s], one per DOF, comma-separated (default 0)",
    )


def _parse_vector(text: str | None, option: str) -> tuple[float, ...] | None:
    """``'0.1,-0.2'`` -> (0.1, -0.2); None stays None. The length is checked by the API."""
    if text is None:
        return None
    try:
        return tuple(float(part) for part in text.split(","))
    except ValueError as exc:
        raise ParameterError(
            option, text, "must be comma-separated real numbers, one per DOF, e.g. 0.01,0"
        ) from exc


def _configure_simulate(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    _add_start_arguments(p)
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


def simulate_summary(traj, settling=None, n_last: int = 5) -> dict[str, Any]:
    """The JSON summary of a run printed by ``vibroimpact simulate --json``::

        {"status": str, "message": str, "t_end": float,
         "model": str,                       # the model's class name
         "impacts": {"count": int,
                     "last": [{"t": float, "dof": int, "v_minus": float, "v_plus": float}]},
         "settling_time": {"mu": float, "per_dof": [float | null, ...]},
         "loop_intervals": [[float, float], ...],
         "parameters": {name: value, ...},
         "version": str}

    ``impacts.last`` holds at most ``n_last`` rows, oldest first; a ``per_dof`` entry is null
    where the run has not settled.
    """
    from ._version import __version__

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


def _human_summary(traj, summary: dict[str, Any], source: str) -> str:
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


def _check_outputs(out: str | None, plot: str | None) -> None:
    """Fail on a bad output name before a run, not after it."""
    if out is not None and Path(out).suffix.lower() not in (".nc", ".csv"):
        raise ParameterError("out", out, "unsupported file type: must end in .nc or .csv")
    if plot is not None:
        from matplotlib.backend_bases import FigureCanvasBase

        supported = FigureCanvasBase.get_supported_filetypes()
        if Path(plot).suffix[1:].lower() not in supported:
            raise ParameterError(
                "plot", plot, "unsupported figure type; use one of: " + ", ".join(sorted(supported))
            )
    for name in (out, plot):
        if name is not None and not Path(name).absolute().parent.is_dir():
            raise FileNotFoundError(2, "No such directory", str(Path(name).absolute().parent))


def _run_simulate(args: argparse.Namespace) -> int:
    from .io import save
    from .simulation import simulate

    model = model_from_args(args)
    t_end = default_t_end(model) if args.t_end is None else args.t_end
    _check_outputs(args.out, args.plot)
    traj = simulate(
        model,
        t_end,
        x0=_parse_vector(args.x0, "x0"),
        v0=_parse_vector(args.v0, "v0"),
        loop=args.loop,
        rtol=args.rtol,
        atol=args.atol,
    )
    summary = simulate_summary(traj)
    written = []
    if args.out is not None:
        written.append(str(save(traj, args.out)))
    if args.plot is not None:
        from .plot import overview, save_figure

        written.append(str(save_figure(overview(traj), args.plot, dpi=120)))
    if args.json:
        print_json(summary)
    else:
        source = args.preset if args.preset is not None else args.config
        print(_human_summary(traj, summary, source))
        for w in written:
            print(f"wrote {w}")
    return 0 if traj.status.ok else 1


register(
    "simulate",
    "integrate a model from rest and summarise the run",
    _configure_simulate,
    _run_simulate,
)


# --- entry point ----------------------------------------------------------------------------
def _error(message: str) -> int:
    sys.stderr.write(f"{PROG}: error: {' '.join(str(message).split())}\n")
    return 2


def _os_error_message(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.strerror}: {exc.filename}"
    return str(exc)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(f"{PROG}: warning: {' '.join(str(message).split())}\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except _UsageError as exc:
        return _error(str(exc))
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else _error(exc.code)
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            return int(args._run(args))
        except VibroimpactError as exc:
            return _error(str(exc))
        except tomllib.TOMLDecodeError as exc:
            where = getattr(args, "config", None)
            return _error(f"invalid TOML in {where}: {exc}" if where else f"invalid TOML: {exc}")
        except OSError as exc:
            return _error(_os_error_message(exc))
        except KeyboardInterrupt:
            sys.stderr.write(f"{PROG}: interrupted\n")
            return 130


# --- sweep ----------------------------------------------------------------------------------
def _parse_range(text: str, option: str):
    """``NAME=START:STOP:NUM`` -> (NAME, numpy.linspace(START, STOP, NUM))."""
    import numpy as np

    valid = "must be NAME=START:STOP:NUM, e.g. omega_ratio=0.9:1.1:21"
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise ParameterError(option, text, valid)
    try:
        start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError as exc:
        raise ParameterError(option, text, valid + " (NUM an integer)") from exc
    if num < 1:
        raise ParameterError(option, text, "NUM must be >= 1")
    return name.strip(), np.linspace(start, stop, num)


def _configure_sweep(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    _add_start_arguments(p)
    p.add_argument(
        "--param",
        required=True,
        metavar="NAME=START:STOP:NUM",
        help="the swept parameter and its NUM values, e.g. omega_ratio=0.9:1.1:21",
    )
    p.add_argument(
        "--param2",
        metavar="NAME=START:STOP:NUM",
        default=None,
        help="a second swept parameter (a 2-D grid)",
    )
    p.add_argument(
        "--transient-periods",
        type=int,
        default=200,
        metavar="N",
        help="excitation periods before the kept window (default 200)",
    )
    p.add_argument(
        "--keep", type=int, default=32, metavar="N", help="impacts recorded per point (default 32)"
    )
    p.add_argument(
        "--periods-kept",
        type=int,
        default=None,
        metavar="N",
        help="length of the kept window in periods (default max(keep, 2))",
    )
    p.add_argument(
        "--loop",
        choices=("on", "off", "supervised"),
        default="on",
        help="the delay loop (default on)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: all cores; 1: in-process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on this Dask scheduler (needs the dask extra)",
    )
    p.add_argument(
        "--out",
        metavar="FILE.nc",
        default=None,
        help="write the sweep (resumable: re-run the same command after a stop)",
    )
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="bifurcation diagram (1-D) or period map (2-D)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def _run_sweep(args: argparse.Namespace) -> int:
    """``vibroimpact sweep``. JSON summary: {"parameters": {name: {"start", "stop", "num"}},
    "points": int, "counts": {classification: int}, "transitions": int,
    "grazing_transitions": int, "grazing_points": int, "out": str | null, "plot": str | null,
    "version": str} (transitions counted between neighbours along every axis). Exit code 1 if
    any point failed."""
    from collections import Counter

    from ._version import __version__
    from .sweep import sweep, sweep2d

    model = model_from_args(args)
    axes = [_parse_range(args.param, "param")]
    if args.param2 is not None:
        axes.append(_parse_range(args.param2, "param2"))
    if args.out is not None and Path(args.out).suffix.lower() != ".nc":
        raise ParameterError("out", args.out, "unsupported file type: must end in .nc")
    _check_outputs(args.out, args.plot)
    kw = dict(
        transient_periods=args.transient_periods,
        keep=args.keep,
        periods_kept=args.periods_kept,
        workers=args.workers,
        scheduler=args.scheduler,
        out=args.out,
        loop=args.loop,
        x0=_parse_vector(args.x0, "x0"),
        v0=_parse_vector(args.v0, "v0"),
        progress=sys.stderr.isatty(),
    )
    if len(axes) == 1:
        ds = sweep(model, axes[0][0], axes[0][1], **kw)
    else:
        ds = sweep2d(model, axes[0][0], axes[0][1], axes[1][0], axes[1][1], **kw)
    counts = Counter(str(c) for c in ds["classification"].values.ravel())
    if args.plot is not None:
        from .plot import bifurcation_diagram, save_figure, sweep_map

        if len(axes) == 1:
            base = getattr(model, axes[0][0], None)
            mark = float(base) if isinstance(base, (int, float)) else None
            drawn = bifurcation_diagram(ds, mark=mark)
        else:
            drawn = sweep_map(ds)
        save_figure(drawn[0].figure, args.plot, dpi=120)
    summary = {
        "parameters": {
            name: {"start": float(v[0]), "stop": float(v[-1]), "num": int(v.size)}
            for name, v in axes
        },
        "points": int(ds["classification"].size),
        "counts": dict(sorted(counts.items())),
        "transitions": int(ds["transition"].values.sum()),
        "grazing_transitions": int(ds["grazing_transition"].values.sum()),
        "grazing_points": int(ds["grazing"].values.sum()),
        "out": args.out,
        "plot": args.plot,
        "version": __version__,
    }
    if args.json:
        print_json(summary)
    else:
        source = args.preset if args.preset is not None else args.config
        grid = " x ".join(f"{n} ({v.size} values)" for n, v in axes)
        print(f"{source}: swept {grid}, {summary['points']} points")
        for c, n in summary["counts"].items():
            print(f"  {c}: {n}")
        print(
            f"  transitions between neighbours: {summary['transitions']}, grazing transitions: "
            f"{summary['grazing_transitions']}, grazing points: {summary['grazing_points']}"
        )
        for w in (args.out, args.plot):
            if w is not None:
                print(f"wrote {w}")
    return 1 if counts.get("failed") else 0


register(
    "sweep",
    "simulate a model over a range of one or two parameters and classify the motion",
    _configure_sweep,
    _run_sweep,
)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())


# subcommands that live in their own modules register themselves on import
from . import cli_analysis as _cli_analysis  # noqa: E402,F401


# --- reproduce ------------------------------------------------------------------------------
def _configure_reproduce(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out",
        metavar="DIR",
        default="vibroimpact-report",
        help="output directory (default ./vibroimpact-report); an existing one is replaced "
        "only if it is empty or holds an earlier report",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a coarser stability chart and bifurcation sweep (for tests; ~20 s)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes for the bifurcation sweep (default: all cores)",
    )


def _run_reproduce(args: argparse.Namespace) -> int:
    """``vibroimpact reproduce``: the paper's results recomputed, written as a report
    (report.html, report.md, the figures as PNG, results.json); progress on stderr."""
    import time

    from .errors import check_int
    from .report import ReportSettings, reproduce
    from .report_render import check_output_dir, write_report

    out = check_output_dir(args.out)
    workers = None if args.workers is None else check_int("workers", args.workers, ge=1)
    settings = (
        ReportSettings.quick_settings(workers) if args.quick else ReportSettings.full(workers)
    )
    tty = sys.stderr.isatty()
    t0 = time.perf_counter()
    state = {"section": 0, "partial": False, "detail": ""}

    def end_partial() -> None:
        if state["partial"]:
            sys.stderr.write("\n")
            state["partial"] = False

    def on_event(ev) -> None:
        if ev.section != state["section"]:
            end_partial()
            state["section"] = ev.section
            note = " (the first run compiles the engine once)" if ev.section == 1 else ""
            sys.stderr.write(
                f"[{ev.section}/{ev.n_sections}] {ev.title} ...{note}  "
                f"[{time.perf_counter() - t0:.1f} s]\n"
            )
        if not ev.detail:
            return
        count = f" {ev.done}/{ev.total}" if ev.done is not None and ev.total else ""
        if tty:
            sys.stderr.write(f"\r      {ev.detail}{count}\033[K")
            state["partial"] = True
        elif ev.detail != state["detail"]:
            sys.stderr.write(f"      {ev.detail}\n")
        state["detail"] = ev.detail
        sys.stderr.flush()

    rep = reproduce(settings, progress=on_event)
    end_partial()
    sys.stderr.write(f"[write] report into {out}/ ...  [{time.perf_counter() - t0:.1f} s]\n")
    paths = write_report(rep, out, progress=lambda msg: sys.stderr.write(f"      {msg}\n"))
    sys.stderr.write(f"done in {time.perf_counter() - t0:.1f} s\n")
    print(f"wrote {out}/: " + ", ".join(sorted(p.name for p in paths.values())))
    return 0


register(
    "reproduce",
    "recompute the paper's results and write a report (html, md, png, json)",
    _configure_reproduce,
    _run_reproduce,
)


# --- continue -------------------------------------------------------------------------------
def _configure_continue(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    p.add_argument(
        "--param",
        required=True,
        metavar="NAME",
        help="the continued parameter, e.g. omega_ratio, omega, R, s, q",
    )
    p.add_argument(
        "--to",
        required=True,
        type=float,
        metavar="VALUE",
        help="where to continue to (the branch may stop earlier at a grazing)",
    )
    p.add_argument(
        "--ds",
        type=float,
        default=None,
        metavar="DS",
        help="first arclength step in units of the parameter (default span/50)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=400,
        metavar="N",
        help="most continuation steps (default 400)",
    )
    p.add_argument(
        "--no-delayed",
        action="store_true",
        help="skip the delayed spectrum (rate, radii) along a branch with a loop",
    )
    p.add_argument("--out", metavar="FILE.nc", default=None, help="save the branch (NetCDF)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw the branch (v-)")
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def _run_continue(args: argparse.Namespace) -> int:
    """``vibroimpact continue``. JSON summary: {"parameter": str, "start": float, "to": float,
    "status": str, "message": str, "points": int, "stable_points": int,
    "special": [{"kind", "parameter", "index", "v_minus": [...], "multipliers": [[re, im], ...],
    "info"}], "out": str | null, "plot": str | null, "version": str}. Exit code 1 if the
    continuation stopped early (max steps, no convergence)."""
    from ._version import __version__
    from .analysis import ContinuationOptions, continue_orbit

    model = model_from_args(args)
    if args.out is not None and Path(args.out).suffix.lower() != ".nc":
        raise ParameterError("out", args.out, "unsupported file type: must end in .nc")
    _check_outputs(args.out, args.plot)
    br = continue_orbit(
        model,
        args.param,
        args.to,
        options=ContinuationOptions(ds=args.ds, max_steps=args.max_steps),
        delayed=not args.no_delayed,
    )
    if args.out is not None:
        br.save(args.out)
    if args.plot is not None:
        from .plot import branch, save_figure

        save_figure(branch(br)[0].figure, args.plot, dpi=120)
    special = [
        {
            "kind": sp.kind,
            "parameter": float(sp.parameter),
            "index": int(sp.index),
            "v_minus": [float(v) for v in sp.orbit.v_minus],
            "multipliers": [[float(mu.real), float(mu.imag)] for mu in sp.multipliers],
            "info": sp.info,
        }
        for sp in br.special
    ]
    summary = {
        "parameter": args.param,
        "start": float(br.values[0]),
        "to": float(args.to),
        "status": br.status.value,
        "message": br.message,
        "points": len(br),
        "stable_points": int(br.stable.sum()),
        "special": special,
        "out": args.out,
        "plot": args.plot,
        "version": __version__,
    }
    if args.json:
        print_json(summary)
    else:
        source = args.preset if args.preset is not None else args.config
        print(
            f"{source}: continued {args.param} from {br.values[0]:.12g}: {len(br)} points, "
            f"{br.status.value} ({br.message})"
        )
        for sp in special:
            print(f"  {sp['kind']} at {args.param} = {sp['parameter']:.12g}")
        for w in (args.out, args.plot):
            if w is not None:
                print(f"wrote {w}")
    return 0 if br.status.ok else 1


register(
    "continue",
    "continue a periodic impact orbit in one parameter: stability, bifurcations, grazing",
    _configure_continue,
    _run_continue,
)
