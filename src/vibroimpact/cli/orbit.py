"""``vibroimpact orbit``: the periodic impact orbit, its branches and its multipliers.

``vibroimpact orbit (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...] [--N N]
[--guess T:V|T:X1,..,V1,..[:STOP] ...] [--json]``: the periodic impact orbit, its closed-form
branches (1-DOF), and its multipliers three ways: the paper's characteristic equation
(15)-(16) (1-DOF), the exact impact map (saltation monodromy), and the delayed spectrum when
the loop is on.

The Newton shooting starts from the admissible closed-form branch (1-DOF), else from the last
impacts of a simulation from rest, else from ``--guess`` (one per impact of the period: the
impact time T in [0, P), and the velocity V just before it, or the whole state before it).
When no orbit is found the error says why (the closed form's reason, e.g. the forced
amplitude below the stop) and how to give a guess.

A general model (``--config`` with a ``[model]`` table of type "general") goes to
:mod:`vibroimpact.cli.orbit_general`, which also takes ``[--period P|EXPR] [--k K]
[--transient-periods N] [--out FILE.nc] [--force] [--plot FILE.png]``.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..errors import NoOrbitError, ParameterError
from .common import (
    Command,
    add_model_arguments,
    complex_list,
    delayed_data,
    is_general,
    model_from_args,
    print_json,
    require_analysable,
)

__all__ = ["COMMAND", "orbit_summary", "parse_guess", "general_arguments"]


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact orbit`` to ``p``."""
    add_model_arguments(p)
    p.add_argument("--N", type=int, default=24, help="Chebyshev degree of the delayed spectrum")
    p.add_argument(
        "--guess",
        metavar="T:V|T:X1,..,V1,..[:STOP]",
        action="append",
        default=[],
        help="start the shooting here: an impact at time T [s] in [0, P) with velocity V "
        "[m/s] just before it (1-DOF), or the whole state before it; repeat once per impact. "
        "A general model (--config with type = 'general'): T:Y1,..,Yn[:EVENT[:MODE]], the "
        "whole state just before each event of the period (a model without events: its "
        "state at t = 0, Y1,..,Yn)",
    )
    general_arguments(p)
    p.add_argument(
        "--out",
        metavar="FILE.nc",
        default=None,
        help="save a general model's orbit (vi.load reads it back, the model included)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw a general model's orbit")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def general_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``orbit`` and ``continue`` that only general models take."""
    p.add_argument(
        "--period",
        metavar="P|EXPR",
        default=None,
        help="a general model's forcing period: a number or an expression of its parameters "
        "and delays, e.g. 2*pi/w (default: read from its harmonic terms; for an autonomous "
        "model the estimate of the unknown period)",
    )
    p.add_argument(
        "--k", type=int, default=None, metavar="K", help="forcing periods per orbit period"
    )
    p.add_argument(
        "--transient-periods",
        type=int,
        default=None,
        metavar="N",
        help="periods a general model is run for the shooting's guess (default 100; 200 "
        "for delays that are not multiples of the period)",
    )


def _closed_form(model: Any, out: dict[str, Any]) -> Any:
    """Fill ``out['branches']`` (and the paper's multipliers); return a guess for the shooting."""
    from .. import analysis as an

    guess = None
    try:
        branches = an.periodic_orbit_closed_form(model)
    except NoOrbitError as exc:
        branches = ()
        out["closed_form_error"] = str(exc)
    for b in branches:
        row = {
            "branch": b.branch,
            "v_minus": b.v_minus,
            "theta": b.theta,
            "impact_phase": b.impact_phase,
            "admissible": b.admissible,
            "gap_margin": None if math.isinf(b.gap_margin) else b.gap_margin,
        }
        try:
            ps = an.paper_characteristic(model, branch=b.branch)
            row["paper_abs_gamma"] = ps.abs_gamma
            row["stable_paper_formula"] = ps.stable
        except NoOrbitError:
            row["paper_abs_gamma"] = None
        out["branches"].append(row)
        if b.admissible and guess is None:
            guess = ([b.t_impact], [[model.s, b.v_minus]], (0,))
            try:
                out["multipliers"]["paper_formula"] = complex_list(
                    an.paper_characteristic(model, branch=b.branch).gamma
                )
            except (NoOrbitError, AttributeError):
                pass
    return guess


def parse_guess(items: list[str], model: Any) -> Any:
    """Parse ``--guess`` values into the ``(t, y_minus, stops)`` guess of the shooting.

    Parameters
    ----------
    items : list of str
        ``T:V`` (1-DOF: the mass is on the stop, so the state is (s, V)) or
        ``T:X1,..,Xn,V1,..,Vn``, each optionally ``:STOP`` (the stop's index, default 0).
    model : OneDOF or TwoDOF

    Returns
    -------
    tuple or None
        None when ``items`` is empty.
    """
    if not items:
        return None
    system = model.system()
    n = system.n_dof
    valid = "must be T:V (1-DOF) or T:X1,..,V1,.. with 2 n_dof state values, optionally :STOP"
    tt, ys, stops = [], [], []
    for item in items:
        parts = item.split(":")
        if len(parts) not in (2, 3):
            raise ParameterError("guess", item, valid)
        try:
            t = float(parts[0])
            y = [float(v) for v in parts[1].split(",")]
            stop = int(parts[2]) if len(parts) == 3 else 0
        except ValueError:
            raise ParameterError("guess", item, valid) from None
        if not 0 <= stop < len(system.stops):
            raise ParameterError("guess", item, f"STOP must be 0 .. {len(system.stops) - 1}")
        if len(y) == 1 and n == 1:
            y = [float(system.stops[stop].position), y[0]]
        if len(y) != 2 * n:
            raise ParameterError("guess", item, valid)
        tt.append(t)
        ys.append(y)
        stops.append(stop)
    return tt, ys, tuple(stops)


def _no_orbit(exc: NoOrbitError, out: dict[str, Any], model: Any) -> NoOrbitError:
    """The shooting's failure, with the closed form's reason and how to give a guess."""
    from .. import analysis as an
    from ..models import OneDOF

    why = [f"no periodic impact orbit found: {exc}"]
    if isinstance(model, OneDOF):
        co = an.OscillatorCoefficients.from_model(model)
        try:
            F1 = abs(co.forced_response)
        except NoOrbitError:  # resonance without damping: no finite amplitude to compare
            F1 = math.inf
        if F1 < abs(co.s):
            why.append(
                f"the forced response without impacts has amplitude F1 = P0 / |alpha^2 - "
                f"omega^2 + i c omega| = {F1:.6g} m, below the stop at s = {co.s:g} m: the "
                "motion from rest does not reach the stop"
            )
    if "closed_form_error" in out:
        why.append(f"closed form (eq. 5): {out['closed_form_error']}")
    elif out["branches"] and not any(b["admissible"] for b in out["branches"]):
        why.append("the closed-form orbits are not admissible (their flights cross the stop)")
    period = 2 * math.pi * int(getattr(model, "k", 1)) / model.system().omega
    why.append(
        f"to start the shooting elsewhere give --guess T:V (impact time T in [0, {period:.6g}) s "
        "and the velocity V just before it; e.g. from the last impacts of 'vibroimpact "
        "simulate --json'), or change the parameters so that the motion reaches the stop"
    )
    return NoOrbitError("; ".join(why))


def orbit_summary(model: Any, N: int = 24, guess: Any = None) -> dict[str, Any]:
    """Return everything ``vibroimpact orbit`` reports, as plain data.

    Parameters
    ----------
    model : OneDOF or TwoDOF
    N : int
        Chebyshev degree of the delayed spectrum.
    guess : tuple, optional
        ``(t, y_minus, stops)`` to start the shooting (default: the closed form, else a
        simulation from rest).

    Returns
    -------
    dict
        Keys ``model``, ``parameters``, ``branches`` (closed form, 1-DOF), ``orbit``,
        ``period``, ``multipliers`` (``paper_formula``, ``impact_map``,
        ``impact_map_abs_max``), ``stable_without_loop``, ``delayed`` (None without a loop)
        and, if the closed form has no orbit, ``closed_form_error``.
    """
    from .. import analysis as an
    from ..models import OneDOF

    out: dict[str, Any] = {
        "model": type(model).__name__,
        "parameters": model.parameters(),
        "branches": [],
        "orbit": None,
        "multipliers": {"paper_formula": None, "impact_map": None},
        "delayed": None,
    }
    closed = _closed_form(model, out) if isinstance(model, OneDOF) else None
    try:
        if guess is not None:
            orbit = an.find_periodic_orbit(model, guess=guess)
        else:
            orbit = an.find_periodic_orbit(model, guess=closed)
    except NoOrbitError as exc:
        raise _no_orbit(exc, out, model) from None
    mu = an.floquet_multipliers(orbit)
    out["period"] = orbit.period
    out["orbit"] = {
        "t": orbit.t.tolist(),
        "impact_phase": orbit.impact_phase.tolist(),
        "v_minus": orbit.v_minus.tolist(),
        "stops": list(orbit.stops),
        "admissible": orbit.admissible,
        "margin": None if math.isinf(orbit.margin) else orbit.margin,
    }
    out["multipliers"]["impact_map"] = complex_list(mu)
    out["multipliers"]["impact_map_abs_max"] = float(np.abs(mu).max())
    out["stable_without_loop"] = bool(np.abs(mu).max() < 1)
    if orbit.system.has_loop:
        ds = an.delayed_spectrum(orbit, N=N)
        out["delayed"] = delayed_data(ds)
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact orbit``; return 0."""
    model = model_from_args(args)
    if is_general(model):
        from .orbit_general import run_general_orbit

        return run_general_orbit(args, model)
    from .orbit_general import refuse_general_only_options

    extra = (("out", "--out"), ("plot", "--plot"), ("force", "--force"))
    refuse_general_only_options(args, "orbit", extra)
    require_analysable(model, "orbit")
    from .progress import compile_notice, working

    guess = parse_guess(args.guess, model)
    with compile_notice(), working("orbit"):
        out = orbit_summary(model, N=args.N, guess=guess)
    if args.json:
        print_json(out)
        return 0
    print(f"{out['model']}: period P = {out['period']:.10g} s")
    for b in out["branches"]:
        print(
            f"  closed-form branch {b['branch']}: v_minus = {b['v_minus']:.10g}, theta = "
            f"{b['theta']:.6g}, admissible = {b['admissible']}, paper |gamma| = "
            f"{b.get('paper_abs_gamma')}"
        )
    o = out["orbit"]
    print(
        f"  orbit: impact phases {o['impact_phase']}, v_minus {o['v_minus']}, admissible "
        f"{o['admissible']}"
    )
    print(f"  impact-map multipliers: |mu|max = {out['multipliers']['impact_map_abs_max']:.6g}")
    if out["delayed"]:
        d = out["delayed"]
        print(
            f"  delayed spectrum: rate per period {d['rate']:.6g} (pieces A {d['radius_A']:.6g},"
            f" B {d['radius_B']:.6g}, pattern {d['pattern']})"
        )
    return 0


COMMAND = Command("orbit", "periodic impact orbit, its branches and multipliers", configure, run)
