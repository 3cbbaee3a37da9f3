"""The ``orbit`` and ``design`` subcommands (registered into :mod:`vibroimpact.cli`).

orbit
    ``vibroimpact orbit (--preset|--config) [--set ...] [--N N] [--json]``: the periodic impact
    orbit, its closed-form branches (1-DOF), and its multipliers three ways: the paper's
    characteristic equation (15)-(16) (1-DOF), the exact impact map (saltation monodromy), and
    the delayed spectrum when the loop is on.
design
    ``vibroimpact design (--preset|--config) [--set ...] [--p-range a:b:n] [--q-range a:b:n]
    [--chart FILE.png] [--json]``: the exact stability chart over (p, q), its optimum and the
    settling time it gives beside the model's own (p, q).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from .cli import add_model_arguments, model_from_args, print_json, register
from .errors import NoOrbitError, ParameterError

__all__: list[str] = []


def _complex_list(values) -> list[list[float]]:
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def _configure_orbit(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    p.add_argument("--N", type=int, default=24, help="Chebyshev degree of the delayed spectrum")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def orbit_summary(model, N: int = 24) -> dict[str, Any]:
    """Everything `vibroimpact orbit` reports, as plain data."""
    from . import analysis as an
    from .models import OneDOF

    out: dict[str, Any] = {
        "model": type(model).__name__,
        "parameters": model.parameters(),
        "branches": [],
        "orbit": None,
        "multipliers": {"paper_formula": None, "impact_map": None},
        "delayed": None,
    }
    guess = None
    if isinstance(model, OneDOF):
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


def _run_orbit(args: argparse.Namespace) -> int:
    model = model_from_args(args)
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


def _parse_grid(text: str, option: str) -> np.ndarray:
    try:
        a, b, n = text.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError as exc:
        raise ParameterError(option, text, "must be START:STOP:NUM, e.g. -0.1:0.1:15") from exc
    if n < 1 or n > 10_000:
        raise ParameterError(option, text, "NUM must be between 1 and 10000")
    return np.linspace(a, b, n)


def _configure_design(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    p.add_argument(
        "--p-range",
        default="-1:1:15",
        help="START:STOP:NUM for p [N/m]; write --p-range=-1:1:15 when START < 0",
    )
    p.add_argument(
        "--q-range",
        default="-0.1:0.1:15",
        help="START:STOP:NUM for q [Ns/m]; write --q-range=-0.1:0.1:15 when START < 0",
    )
    p.add_argument("--chart", default=None, help="write the stability chart PNG here")
    p.add_argument("--no-settling", action="store_true", help="skip the settling-time runs")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _run_design(args: argparse.Namespace) -> int:
    from .analysis import design
    from .simulation import simulate

    model = model_from_args(args)
    pv = _parse_grid(args.p_range, "--p-range")
    qv = _parse_grid(args.q_range, "--q-range")
    if args.chart is not None and not args.chart.lower().endswith(".png"):
        raise ParameterError("chart", args.chart, "must be a .png file")
    chart = design.stability_chart(model, pv, qv)
    opt = design.optimal_loop(model, chart)
    rate_model = design.contraction_rate(model, model.p, model.q, chart.orbit)
    out: dict[str, Any] = {
        "grid": {
            "p": [float(pv[0]), float(pv[-1]), int(pv.size)],
            "q": [float(qv[0]), float(qv[-1]), int(qv.size)],
        },
        "best_grid": dict(zip(("p", "q", "rate"), chart.best(), strict=True)),
        "optimum": {"p": opt.p, "q": opt.q, "rate": opt.rate},
        "rate_without_loop": opt.rate_without_loop,
        "model_point": {"p": model.p, "q": model.q, "rate": rate_model},
        "stable_fraction": float(np.mean(chart.rate < 1.0)),
    }
    if not args.no_settling:
        t_end = 60 * model.T if hasattr(model, "T") else 150.0
        st_opt = simulate(model.replace(p=opt.p, q=opt.q), t_end).settling_time().per_dof
        st_mod = simulate(model, t_end).settling_time().per_dof
        out["settling_time"] = {
            "optimum": list(st_opt),
            "model": list(st_mod),
            "mu": model.mu,
            "t_end": t_end,
        }
    if args.chart:
        from matplotlib.figure import Figure

        from .plot import save_figure, stability_chart

        fig = Figure(figsize=(7, 5.5))
        ax = fig.add_subplot()
        stability_chart(chart, ax=ax, mark=(model.p, model.q), optimum=(opt.p, opt.q))
        ax.set_title("exact contraction per period of the delayed impact orbit")
        save_figure(fig, args.chart)
        out["chart"] = args.chart
    if args.json:
        print_json(out)
    else:
        print(
            f"optimum p = {opt.p:.6g}, q = {opt.q:.6g}: rate {opt.rate:.6g} per period "
            f"(without loop {opt.rate_without_loop:.6g}; at the model's (p, q) {rate_model:.6g})"
        )
        if "settling_time" in out:
            print(
                f"settling time: optimum {out['settling_time']['optimum']}, model "
                f"{out['settling_time']['model']}"
            )
    return 0


register(
    "orbit", "periodic impact orbit, its branches and multipliers", _configure_orbit, _run_orbit
)
register(
    "design",
    "exact stability chart over the loop gains (p, q) and its optimum",
    _configure_design,
    _run_design,
)
