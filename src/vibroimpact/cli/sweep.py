"""``vibroimpact sweep``: simulate a model over one or two parameter ranges, classify the motion.

``vibroimpact sweep (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
--param NAME=START:STOP:NUM [--param2 NAME=START:STOP:NUM] [--x0 X,...] [--v0 V,...]
[--transient-periods N] [--keep N] [--periods-kept N] [--loop on|off|supervised]
[--workers N | --scheduler ADDRESS] [--out FILE.nc|FILE.csv] [--force] [--plot FILE.png]
[--json]``

JSON summary (the schema is in ``docs/cli.md``): the grid, the counts of each class, the
transitions between neighbours along every axis (their number and, in ``transition_list``, where
each is: the two points, their classes, whether a grazing explains it and the grazing's
estimated parameter value), the grazing points, the outputs and the version. A finished
``--out FILE.nc`` of the same sweep is read, not computed again (``--force`` recomputes it); an
interrupted one is resumed. Exit code 1 if any point failed.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import ParameterError
from ..serialize import to_json
from .common import (
    PROG,
    Command,
    CommandError,
    add_model_arguments,
    add_start_arguments,
    check_outputs,
    model_from_args,
    model_source,
    parse_vector,
    print_json,
    start_hint,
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
        metavar="FILE.nc|FILE.csv",
        default=None,
        help="write the sweep: .nc (resumable: re-run the same command after a stop; a finished"
        " one is read back) or .csv (one row per point)",
    )
    p.add_argument("--force", action="store_true", help="recompute and overwrite a finished --out")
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


def _point(ds: Any, dims: list[str], index: tuple[int, ...]) -> dict[str, float]:
    return {d: float(ds[d].values[i]) for d, i in zip(dims, index, strict=True)}


def transition_list(ds: Any) -> list[dict[str, Any]]:
    """Return where the sweep's transitions are, along every axis, in C order of the grid.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep (:func:`vibroimpact.sweep.sweep` or :func:`~vibroimpact.sweep.sweep2d`).

    Returns
    -------
    list of dict
        ``{"axis", "from": {name: value}, "to": {name: value}, "classification": [from, to],
        "grazing": bool, "grazing_parameter": float | None}``: the transition lies between the
        two neighbouring points ``from`` and ``to`` (the next larger value along ``axis``);
        ``grazing_parameter`` is the estimated value of ``axis`` where the grazing happens.
    """
    cls = ds["classification"]
    dims = list(cls.dims)
    out = []
    for axis in ds["axis"].values:
        trans = ds["transition"].sel(axis=axis).transpose(*dims).values
        graz = ds["grazing_transition"].sel(axis=axis).transpose(*dims).values
        gpar = ds["grazing_parameter"].sel(axis=axis).transpose(*dims).values
        d = dims.index(str(axis))
        for index in zip(*np.nonzero(trans), strict=True):
            index = tuple(int(i) for i in index)
            nxt = tuple(i + 1 if k == d else i for k, i in enumerate(index))
            out.append(
                {
                    "axis": str(axis),
                    "from": _point(ds, dims, index),
                    "to": _point(ds, dims, nxt),
                    "classification": [str(cls.values[index]), str(cls.values[nxt])],
                    "grazing": bool(graz[index]),
                    "grazing_parameter": float(gpar[index]),
                }
            )
    return out


def grazing_point_list(ds: Any) -> list[dict[str, float]]:
    """Return the points whose kept window grazes, as ``{name: value}``, in C order."""
    dims = list(ds["classification"].dims)
    graz = ds["grazing"].transpose(*dims).values
    return [
        _point(ds, dims, tuple(int(i) for i in ix)) for ix in zip(*np.nonzero(graz), strict=True)
    ]


def _finished(
    out: str | None, force: bool, model: Any, axes: list[tuple[str, np.ndarray]], settings: Any
) -> Any:
    """A finished ``--out`` of this very sweep, read back; None if there is none to read.

    Raises CommandError if the file holds another sweep (``--force`` overwrites it).
    """
    if out is None or force or not Path(out).exists():
        return None
    if Path(out).suffix.lower() == ".csv":
        raise CommandError(
            f"{out} exists; pass --force to compute the sweep again and overwrite it"
        )
    if Path(str(out) + ".partial").exists():
        return None  # an interrupted sweep: resumed by the run
    from ..sweep import load_sweep

    ds = load_sweep(out)
    a = ds.attrs
    as_json = {
        "model_parameters": model.parameters(),
        "parameters": [n for n, _ in axes],
        "x0": settings.x0,
        "v0": settings.v0,
    }
    plain = {
        "model_class": type(model).__name__,
        "transient_periods": settings.transient_periods,
        "periods_kept": settings.window,
        "keep": settings.keep,
        "loop": settings.loop,
    }
    same = (
        all(k in a and json.loads(str(a[k])) == to_json(v) for k, v in as_json.items())
        and all(k in a and a[k] == v for k, v in plain.items())
        and all(n in ds.coords and np.array_equal(ds[n].values, v) for n, v in axes)
    )
    if not same:
        raise CommandError(
            f"{out} holds another sweep (other model, parameters or settings); pass --force to "
            "overwrite it, or choose another --out"
        )
    return ds


def _print_human(summary: dict[str, Any], axes: list[tuple[str, np.ndarray]], source: str) -> None:
    grid = " x ".join(f"{n} ({v.size} values)" for n, v in axes)
    print(f"{source}: swept {grid}, {summary['points']} points")
    for c, n in summary["counts"].items():
        print(f"  {c}: {n}")
    print(
        f"  transitions between neighbours: {summary['transitions']}, grazing transitions: "
        f"{summary['grazing_transitions']}, grazing points: {summary['grazing_points']}"
    )
    for t in summary["transition_list"]:
        a = t["axis"]
        where = f"{a} {t['from'][a]:.12g} -> {t['to'][a]:.12g}"
        others = ", ".join(f"{k} = {v:.12g}" for k, v in t["from"].items() if k != a)
        graz = ""
        if t["grazing"]:
            gp = t["grazing_parameter"]
            graz = " (grazing" + (f" at {a} = {gp:.6g})" if gp == gp else ")")
        print(
            f"    {where}{' at ' + others if others else ''}: "
            f"{t['classification'][0]} -> {t['classification'][1]}{graz}"
        )
    if summary["out"] is not None:
        print(f"{'read' if summary['out_reused'] else 'wrote'} {summary['out']}")
    if summary["plot"] is not None:
        print(f"wrote {summary['plot']}")


def _compute(args: argparse.Namespace, model: Any, axes: list, settings: Any) -> Any:
    """Run the sweep (into ``--out`` if it is a .nc file: resumable)."""
    from ..sweep import sweep, sweep2d
    from .progress import compile_notice, progress_bar

    nc = args.out if args.out is not None and Path(args.out).suffix.lower() == ".nc" else None
    if nc is not None and args.force:
        import shutil

        # --force computes every point again: neither the file nor a stopped run's store stays
        Path(nc).unlink(missing_ok=True)
        shutil.rmtree(str(nc) + ".partial", ignore_errors=True)
    with compile_notice(), progress_bar("sweep") as bar:
        kw = dict(
            settings=settings,
            workers=args.workers,
            scheduler=args.scheduler,
            out=nc,
            progress=bar if bar is not None else False,
        )
        if len(axes) == 1:
            return sweep(model, axes[0][0], axes[0][1], **kw)
        return sweep2d(model, axes[0][0], axes[0][1], axes[1][0], axes[1][1], **kw)


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact sweep``; return 0, or 1 if any point failed."""
    import sys

    from ..sweep import SweepSettings

    model = model_from_args(args)
    axes = [parse_range(args.param, "param")]
    if args.param2 is not None:
        axes.append(parse_range(args.param2, "param2"))
    check_outputs(args.out, args.plot)
    if args.x0 is None and hasattr(model, "system"):
        try:
            model.system().check_state([0.0] * model.system().n_dof)
        except ParameterError as exc:
            raise start_hint(model, exc) from None
    settings = SweepSettings(
        transient_periods=args.transient_periods,
        keep=args.keep,
        periods_kept=args.periods_kept,
        loop=args.loop,
        x0=parse_vector(args.x0, "x0"),
        v0=parse_vector(args.v0, "v0"),
    )
    ds = _finished(args.out, args.force, model, axes, settings)
    reused = ds is not None
    if reused:
        sys.stderr.write(
            f"{PROG}: {args.out} is complete: read, not computed again (--force recomputes it)\n"
        )
    else:
        ds = _compute(args, model, axes, settings)
        if args.out is not None and Path(args.out).suffix.lower() == ".csv":
            from .tables import write_dataset_csv

            write_dataset_csv(ds, args.out, tuple(ds["classification"].dims))
    from ..sweep import CLASSIFICATIONS

    counts = Counter(str(c) for c in ds["classification"].values.ravel())
    for c in CLASSIFICATIONS:  # every fixed class, 0 when absent ('period-n' is a pattern)
        if c != "period-n":
            counts.setdefault(c, 0)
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
        "transition_list": transition_list(ds),
        "grazing_point_list": grazing_point_list(ds),
        "out": args.out,
        "out_reused": reused,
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
