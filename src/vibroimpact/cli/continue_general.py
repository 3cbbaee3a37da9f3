"""``vibroimpact continue --config MODEL.toml --param NAME --to VALUE``: a general model's branch.

The orbit of :mod:`vibroimpact.cli.orbit_general` (shooting, from a run of the model or from
``--guess T:Y1,..,Yn[:EVENT[:MODE]] ...`` as for ``orbit``; delays that are not multiples of
the period cannot be continued) followed in any of the model's parameters by
:func:`~vibroimpact.analysis.general.continue_general_orbit`, with its fold, period-doubling,
Neimark-Sacker and grazing detections and, when the model has delays, the delayed rate at
every point and its crossings of 1 (unless ``--no-delayed``). ``--out FILE.nc`` writes the
branch (``vi.load`` reads it, the model included), ``FILE.csv`` one row per point;
``--plot FILE.png`` draws it and its stability (:func:`vibroimpact.plot.general_branch_figure`).

JSON: ``{"parameter", "start", "to", "status", "message", "points", "stable_points",
"model", "source", "states", "period", "branch": {"values", "events", "modes", "t_event",
"speed", "y_minus", "multipliers", "max_abs_multiplier", "rate", "stable", "margin"},
"special": [{"kind", "parameter", "index", "t_event", "speed", "multipliers", "info"}],
"out", "plot", "version"}`` (schema in ``docs/cli.md``). Exit code 1 if the branch stopped
early ('max_steps', 'failed').
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import ParameterError, VibroimpactError
from .common import CommandError, check_not_finished, check_outputs, print_json
from .orbit_general import (
    ANALYSIS_ERRORS,
    analysis_error,
    general_orbit,
    parse_general_guess,
    period_argument,
)

__all__ = ["run_general_continue", "general_branch_data", "general_special_points"]


def _complex(values: Any) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def general_branch_data(br: Any) -> dict[str, Any]:
    """Return a general branch as plain data: one entry per point in every list.

    Parameters
    ----------
    br : GeneralBranch

    Returns
    -------
    dict
        ``values`` (the parameter), ``events`` and ``modes`` (the event sequence, the same at
        every point), ``t_event``, ``speed`` (per point, per event; for a rigid stop the
        impact velocity), ``y_minus`` (per point, per event, the state before it, by name),
        ``multipliers`` (per point, ``[re, im]`` by decreasing modulus, delays frozen),
        ``max_abs_multiplier``, ``rate`` (the delayed contraction per period, null where not
        computed), ``stable`` and ``margin`` (null: no surface inside the flights).
    """
    orbits = br.orbits
    states = orbits[0].model.states
    rates = br.rates if br.rates is not None else np.full(len(orbits), np.nan)
    return {
        "values": np.asarray(br.values, float).tolist(),
        "events": list(orbits[0].events),
        "modes": list(orbits[0].modes),
        "t_event": [o.t.tolist() for o in orbits],
        "speed": [o.speeds.tolist() for o in orbits],
        "y_minus": [
            [{s: float(v) for s, v in zip(states, y, strict=True)} for y in o.y_minus]
            for o in orbits
        ],
        "multipliers": [_complex(o.multipliers) for o in orbits],
        "max_abs_multiplier": [float(np.max(np.abs(o.multipliers))) for o in orbits],
        "rate": [_finite(r) for r in np.asarray(rates, float)],
        "stable": [bool(s) for s in br.stable],
        "margin": [_finite(o.margin) for o in orbits],
    }


def general_special_points(br: Any) -> list[dict[str, Any]]:
    """Return the special points of a general branch as plain data.

    Parameters
    ----------
    br : GeneralBranch

    Returns
    -------
    list of dict
        ``kind``, ``parameter`` (the located value), ``index`` (the branch point it is, for
        the grazing that ends a branch; null for a point located between two), ``t_event``,
        ``speed``, ``multipliers`` (null entries where the monodromy does not exist: a
        tangential event) and ``info`` (for a grazing its type, event and time).
    """
    out = []
    for sp in br.special:
        index = next((i for i, o in enumerate(br.orbits) if o is sp.orbit), None)
        out.append(
            {
                "kind": sp.kind,
                "parameter": float(sp.value),
                "index": index,
                "t_event": sp.orbit.t.tolist(),
                "speed": sp.orbit.speeds.tolist(),
                "multipliers": _complex(sp.orbit.multipliers),
                "info": sp.info,
            }
        )
    return out


def _continue(args: argparse.Namespace, model: Any) -> tuple[Any, Any]:
    from ..analysis.general import DDEOrbit, continue_general_orbit

    period, k = period_argument(args.period), 1 if args.k is None else args.k
    guess = parse_general_guess(getattr(args, "guess", None) or [], model, period, k)
    orbit = general_orbit(model, period, k, args.transient_periods, guess)
    if isinstance(orbit, DDEOrbit):
        delays = ", ".join(f"{n} = {v:.6g}" for n, v in model.delay_values().items())
        raise VibroimpactError(
            f"its delays ({delays}) are not all multiples of the period {orbit.period:.6g}: "
            "the orbit is the collocated orbit of the delay equation, which is not continued "
            "('vibroimpact orbit' analyses it at one parameter value)"
        )
    params = model.parameters()
    step = (
        0.02 if args.ds is None else abs(args.ds) / max(abs(args.to - params[args.param]), 1e-300)
    )
    delayed = bool(orbit.delay_multiples) and not args.no_delayed
    br = continue_general_orbit(
        orbit, args.param, args.to, step=step, max_steps=args.max_steps, delayed=delayed,
        N=args.N if args.N is not None else 16,
    )  # fmt: skip
    return orbit, br


def run_general_continue(args: argparse.Namespace, model: Any) -> int:
    """Run ``vibroimpact continue`` on a general model; return 0, or 1 if it stopped early.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``continue``.
    model : GeneralModel
        The model (``--set`` applied).

    Returns
    -------
    int
    """
    from .progress import compile_notice, working

    names = model.parameter_names()
    if args.param not in names:
        raise CommandError(
            f"{model.source or 'the config'}: --param {args.param!r} is not a parameter of the "
            "model; its parameters are: " + ", ".join(names)
        )
    if args.out is not None and not args.out.lower().endswith((".nc", ".csv")):
        raise ParameterError("out", args.out, "unsupported file type: must end in .nc or .csv")
    check_outputs(args.out, args.plot)
    check_not_finished(args.out, args.force)
    try:
        with compile_notice(general=True), working("continuation"):
            orbit, br = _continue(args, model)
    except ANALYSIS_ERRORS as exc:  # no orbit, a refused model or delay, a failed guess run
        raise analysis_error(model, "continue", exc) from None
    if args.out is not None:
        br.save(args.out)
    if args.plot is not None:
        from ..plot import general_branch_figure, save_figure

        save_figure(general_branch_figure(br), args.plot, dpi=120)
    special = general_special_points(br)
    summary = {
        "parameter": args.param,
        "start": float(model.parameters()[args.param]),
        "to": float(args.to),
        "status": br.status,
        "message": br.message,
        "points": len(br.values),
        "stable_points": int(np.sum(br.stable)),
        "model": type(model).__name__,
        "source": str(model.source),
        "states": list(model.states),
        "period": orbit.period,
        "branch": general_branch_data(br),
        "special": special,
        "out": args.out,
        "plot": args.plot,
        "version": __version__,
    }
    if args.json:
        print_json(summary)
    else:
        print(
            f"{model.source or 'model'}: continued {args.param} from {summary['start']!r}: "
            f"{len(br.values)} points, {br.status}{f' ({br.message})' if br.message else ''}"
        )
        for sp in special:
            print(f"  {sp['kind']} at {args.param} = {sp['parameter']:.12g}")
        for w in (args.out, args.plot):
            if w is not None:
                print(f"wrote {w}")
    return 0 if br.status in ("reached", "grazing") else 1
