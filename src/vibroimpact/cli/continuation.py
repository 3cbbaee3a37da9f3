"""``vibroimpact continue``: continue a periodic impact orbit in one parameter.

``vibroimpact continue (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
--param NAME --to VALUE [--ds DS] [--max-steps N] [--no-delayed] [--out FILE.nc|FILE.csv]
[--force] [--plot FILE.png] [--json]``

JSON summary (the schema is in ``docs/cli.md``): ``{"parameter": str, "start": float,
"to": float, "status": str, "message": str, "points": int, "stable_points": int,
"branch": {"values", "v_minus", "impact_phase", "t_impact", "multipliers",
"max_abs_multiplier", "rate", "stable", "margin"}, "special": [{"kind", "parameter", "index",
"v_minus": [...], "multipliers": [[re, im], ...], "info"}], "out": str | null,
"plot": str | null, "version": str}``. ``start`` and ``to`` echo the values as given (the
model's parameter and ``--to``), not the branch's arithmetic. Exit code 1 if the continuation
stopped early (max steps, no convergence).

A general model (``--config`` with a ``[model]`` table of type "general") goes to
:mod:`vibroimpact.cli.continue_general`, which also takes ``[--period P|EXPR] [--k K]
[--transient-periods N] [--N N] [--guess T:Y1,..,Yn[:EVENT[:MODE]] ...]``.
"""

from __future__ import annotations

import argparse
from typing import Any

from .._version import __version__
from ..errors import ParameterError
from .common import (
    Command,
    add_model_arguments,
    check_not_finished,
    check_outputs,
    is_general,
    model_from_args,
    model_source,
    print_json,
    require_analysable,
)

__all__ = ["COMMAND"]


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact continue`` to ``p``."""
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
    p.add_argument(
        "--out",
        metavar="FILE.nc|FILE.csv",
        default=None,
        help="save the branch: .nc (complete) or .csv (one row per point)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw the branch (v-)")
    p.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    from .orbit import general_arguments

    general_arguments(p)
    p.add_argument(
        "--guess",
        metavar="T:Y1,..,Yn[:EVENT[:MODE]]",
        action="append",
        default=[],
        help="a general model's start of the shooting (as for 'orbit'): an event at time T "
        "with the whole state Y just before it; repeat once per event of the period",
    )
    p.add_argument(
        "--N",
        type=int,
        default=None,
        metavar="N",
        help="a general model's Chebyshev degree of the delayed spectrum (default 16)",
    )


def _special_points(br: Any) -> list[dict[str, Any]]:
    return [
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


def _complex(values: Any) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def branch_data(br: Any) -> dict[str, Any]:
    """Return the branch itself as plain data: one entry per point in every list.

    Parameters
    ----------
    br : Branch
        A continued branch.

    Returns
    -------
    dict
        ``values`` (the parameter), ``t_impact``, ``v_minus`` and ``impact_phase`` (one list
        per point, one value per impact), ``multipliers`` (per point, ``[re, im]`` pairs by
        decreasing modulus, without the loop), ``max_abs_multiplier``, ``rate`` (the delayed
        contraction per period, null where not computed), ``stable`` and ``margin`` (null:
        no interior minimum of a gap).
    """
    return {
        "values": br.values.tolist(),
        "t_impact": br.t.tolist(),
        "v_minus": br.v_minus.tolist(),
        "impact_phase": br.impact_phase.tolist(),
        "multipliers": [_complex(row) for row in br.multipliers],
        "max_abs_multiplier": br.max_abs_multiplier.tolist(),
        "rate": br.rate.tolist(),
        "stable": [bool(s) for s in br.stable],
        "margin": br.margin.tolist(),
    }


def _start_value(model: Any, name: str, br: Any) -> float:
    """The continued parameter's value as the user gave it (the model's), else the branch's."""
    value = getattr(model, name, None)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return float(br.values[0])


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact continue``; return 0, or 1 if the continuation stopped early."""
    from ..analysis import ContinuationOptions, continue_orbit

    model = model_from_args(args)
    if is_general(model):
        from .continue_general import run_general_continue

        return run_general_continue(args, model)
    from .orbit_general import refuse_general_only_options

    refuse_general_only_options(args, "continue", (("N", "--N"), ("guess", "--guess")))
    require_analysable(model, "continue")
    if args.out is not None and not args.out.lower().endswith((".nc", ".csv")):
        raise ParameterError("out", args.out, "unsupported file type: must end in .nc or .csv")
    check_outputs(args.out, args.plot)
    check_not_finished(args.out, args.force)
    from .progress import compile_notice, working

    with compile_notice(), working("continuation"):
        br = continue_orbit(
            model,
            args.param,
            args.to,
            options=ContinuationOptions(ds=args.ds, max_steps=args.max_steps),
            delayed=not args.no_delayed,
        )
    if args.out is not None and args.out.lower().endswith(".csv"):
        from .tables import write_dataset_csv

        write_dataset_csv(br.to_dataset(), args.out, ("point",))
    elif args.out is not None:
        br.save(args.out)
    if args.plot is not None:
        from ..plot import branch, save_figure

        save_figure(branch(br)[0].figure, args.plot, dpi=120)
    special = _special_points(br)
    summary = {
        "parameter": args.param,
        "start": _start_value(model, args.param, br),
        "to": float(args.to),
        "status": br.status.value,
        "message": br.message,
        "points": len(br),
        "stable_points": int(br.stable.sum()),
        "branch": branch_data(br),
        "special": special,
        "out": args.out,
        "plot": args.plot,
        "version": __version__,
    }
    if args.json:
        print_json(summary)
    else:
        print(
            f"{model_source(args)}: continued {args.param} from {summary['start']!r}: "
            f"{len(br)} points, {br.status.value} ({br.message})"
        )
        for sp in special:
            print(f"  {sp['kind']} at {args.param} = {sp['parameter']:.12g}")
        for w in (args.out, args.plot):
            if w is not None:
                print(f"wrote {w}")
    return 0 if br.status.ok else 1


COMMAND = Command(
    "continue",
    "continue a periodic impact orbit in one parameter: stability, bifurcations, grazing",
    configure,
    run,
)
