"""``vibroimpact sweep``: simulate a model over one or two parameter ranges, classify the motion.

``vibroimpact sweep (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
--param NAME=START:STOP:NUM [--param2 NAME=START:STOP:NUM] [--x0 X,...] [--v0 V,...]
[--transient-periods N] [--keep N] [--periods-kept N] [--loop on|off|supervised]
[--workers N | --scheduler ADDRESS] [--out FILE.nc] [--plot FILE.png] [--json]``

JSON summary: ``{"parameters": {name: {"start", "stop", "num"}}, "points": int,
"counts": {classification: int}, "transitions": int, "grazing_transitions": int,
"grazing_points": int, "out": str | null, "plot": str | null, "version": str}``
(transitions counted between neighbours along every axis). Exit code 1 if any point failed.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import ParameterError
from .common import (
    Command,
    add_model_arguments,
    add_start_arguments,
    check_netcdf_out,
    check_outputs,
    model_from_args,
    model_source,
    parse_vector,
    print_json,
)

__all__ = ["COMMAND", "parse_range"]


def parse_range(text: str, option: str) -> tuple[str, np.ndarray]:
    """Parse ``NAME=START:STOP:NUM`` into ``(NAME, numpy.linspace(START, STOP, NUM))``.

    Parameters
    ----------
    text : str
        The option's value.
    option : str
        The option's name, for the error.

    Returns
    -------
    (str, ndarray)
    """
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


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact sweep`` to ``p``."""
    add_model_arguments(p)
    add_start_arguments(p)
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


def _draw(ds: Any, model: Any, axes: list[tuple[str, np.ndarray]], path: str) -> None:
    from ..plot import bifurcation_diagram, save_figure, sweep_map

    if len(axes) == 1:
        base = getattr(model, axes[0][0], None)
        mark = float(base) if isinstance(base, (int, float)) else None
        drawn = bifurcation_diagram(ds, mark=mark)
    else:
        drawn = sweep_map(ds)
    save_figure(drawn[0].figure, path, dpi=120)


def _print_human(summary: dict[str, Any], axes: list[tuple[str, np.ndarray]], source: str) -> None:
    grid = " x ".join(f"{n} ({v.size} values)" for n, v in axes)
    print(f"{source}: swept {grid}, {summary['points']} points")
    for c, n in summary["counts"].items():
        print(f"  {c}: {n}")
    print(
        f"  transitions between neighbours: {summary['transitions']}, grazing transitions: "
        f"{summary['grazing_transitions']}, grazing points: {summary['grazing_points']}"
    )
    for w in (summary["out"], summary["plot"]):
        if w is not None:
            print(f"wrote {w}")


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact sweep``; return 0, or 1 if any point failed."""
    from ..sweep import SweepSettings, sweep, sweep2d

    model = model_from_args(args)
    axes = [parse_range(args.param, "param")]
    if args.param2 is not None:
        axes.append(parse_range(args.param2, "param2"))
    check_netcdf_out(args.out)
    check_outputs(args.out, args.plot)
    settings = SweepSettings(
        transient_periods=args.transient_periods,
        keep=args.keep,
        periods_kept=args.periods_kept,
        loop=args.loop,
        x0=parse_vector(args.x0, "x0"),
        v0=parse_vector(args.v0, "v0"),
    )
    kw = dict(
        settings=settings,
        workers=args.workers,
        scheduler=args.scheduler,
        out=args.out,
        progress=sys.stderr.isatty(),
    )
    if len(axes) == 1:
        ds = sweep(model, axes[0][0], axes[0][1], **kw)
    else:
        ds = sweep2d(model, axes[0][0], axes[0][1], axes[1][0], axes[1][1], **kw)
    counts = Counter(str(c) for c in ds["classification"].values.ravel())
    if args.plot is not None:
        _draw(ds, model, axes, args.plot)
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
        _print_human(summary, axes, model_source(args))
    return 1 if counts.get("failed") else 0


COMMAND = Command(
    "sweep",
    "simulate a model over a range of one or two parameters and classify the motion",
    configure,
    run,
)
