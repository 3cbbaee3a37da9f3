"""``vibroimpact orbit``: the periodic impact orbit, its branches and its multipliers.

``vibroimpact orbit (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...] [--N N]
[--json]``: the periodic impact orbit, its closed-form branches (1-DOF), and its multipliers
three ways: the paper's characteristic equation (15)-(16) (1-DOF), the exact impact map
(saltation monodromy), and the delayed spectrum when the loop is on.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..errors import NoOrbitError
from .common import Command, add_model_arguments, model_from_args, print_json, require_analysable

__all__ = ["COMMAND", "orbit_summary"]


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact orbit`` to ``p``."""
    add_model_arguments(p)
    p.add_argument("--N", type=int, default=24, help="Chebyshev degree of the delayed spectrum")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _complex_list(values: Any) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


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
                out["multipliers"]["paper_formula"] = _complex_list(
                    an.paper_characteristic(model, branch=b.branch).gamma
                )
            except (NoOrbitError, AttributeError):
                pass
    return guess


def orbit_summary(model: Any, N: int = 24) -> dict[str, Any]:
    """Return everything ``vibroimpact orbit`` reports, as plain data.

    Parameters
    ----------
    model : OneDOF or TwoDOF
    N : int
        Chebyshev degree of the delayed spectrum.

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
    guess = _closed_form(model, out) if isinstance(model, OneDOF) else None
    orbit = an.find_periodic_orbit(model, guess=guess)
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
    out["multipliers"]["impact_map"] = _complex_list(mu)
    out["multipliers"]["impact_map_abs_max"] = float(np.abs(mu).max())
    out["stable_without_loop"] = bool(np.abs(mu).max() < 1)
    if orbit.system.has_loop:
        ds = an.delayed_spectrum(orbit, N=N)
        out["delayed"] = {
            "rate": ds.rate,
            "radius_A": ds.radius["A"],
            "radius_B": ds.radius["B"],
            "pattern": ds.pattern,
            "multipliers_A": _complex_list(ds.multipliers["A"][:4]),
            "multipliers_B": _complex_list(ds.multipliers["B"][:4]),
            "N": ds.N,
            "stable": ds.stable,
        }
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact orbit``; return 0."""
    model = model_from_args(args)
    require_analysable(model, "orbit")
    out = orbit_summary(model, N=args.N)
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
