"""``vibroimpact design``: the exact stability chart over the loop gains (p, q) and its optimum.

``vibroimpact design (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
[--p-range START:STOP:NUM] [--q-range START:STOP:NUM] [--chart FILE.png]
[--chart-data FILE.nc|FILE.csv] [--force] [--no-settling] [--json]``: the exact stability chart
over (p, q), its optimum and the settling time it gives beside the model's own (p, q). On a
terminal, a progress bar counts the chart's grid points.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..errors import ParameterError
from .common import (
    Command,
    add_model_arguments,
    check_not_finished,
    check_writable,
    model_from_args,
    print_json,
    require_analysable,
)

__all__ = ["COMMAND", "parse_grid"]


def parse_grid(text: str, option: str) -> np.ndarray:
    """Parse ``START:STOP:NUM`` into ``numpy.linspace(START, STOP, NUM)`` (1 <= NUM <= 10000).

    Parameters
    ----------
    text : str
        The option's value.
    option : str
        The option's name, for the error.

    Returns
    -------
    ndarray
    """
    try:
        start, stop, num = text.split(":")
        a, b, n = float(start), float(stop), int(num)
    except ValueError as exc:
        raise ParameterError(option, text, "must be START:STOP:NUM, e.g. -0.1:0.1:15") from exc
    if n < 1 or n > 10_000:
        raise ParameterError(option, text, "NUM must be between 1 and 10000")
    return np.linspace(a, b, n)


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``vibroimpact design`` to ``p``."""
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
    p.add_argument(
        "--chart-data",
        metavar="FILE.nc|FILE.csv",
        default=None,
        help="write the chart's numbers: .nc (reloadable with load_chart) or .csv (one row per"
        " grid point)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --chart-data")
    p.add_argument("--no-settling", action="store_true", help="skip the settling-time runs")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _draw_chart(chart: Any, model: Any, opt: Any, path: str) -> None:
    from matplotlib.figure import Figure

    from ..plot import save_figure, stability_map

    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot()
    stability_map(chart, ax=ax, mark=(model.p, model.q), optimum=(opt.p, opt.q))
    ax.set_title("exact contraction per period of the delayed impact orbit")
    save_figure(fig, path)


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact design``; return 0."""
    from ..analysis import design
    from ..simulation import simulate
    from .progress import progress_bar

    model = model_from_args(args)
    require_analysable(model, "design")
    pv = parse_grid(args.p_range, "--p-range")
    qv = parse_grid(args.q_range, "--q-range")
    if args.chart is not None and not args.chart.lower().endswith(".png"):
        raise ParameterError("chart", args.chart, "must be a .png file")
    data = args.chart_data
    if data is not None and not data.lower().endswith((".nc", ".csv")):
        raise ParameterError("chart_data", data, "must be a .nc or a .csv file")
    check_writable(args.chart, option="chart")
    check_writable(data, option="chart_data")
    check_not_finished(data, args.force, option="chart_data")
    with progress_bar("stability chart", unit="point") as bar:
        chart = design.stability_chart(model, pv, qv, progress=bar)
    if data is not None and data.lower().endswith(".csv"):
        from .tables import write_dataset_csv

        write_dataset_csv(chart.to_dataset(), data, ("p", "q"))
    elif data is not None:
        chart.save(data)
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
        from .progress import working

        with working("settling-time runs"):
            st_opt = simulate(model.replace(p=opt.p, q=opt.q), t_end).settling_time().per_dof
            st_mod = simulate(model, t_end).settling_time().per_dof
        out["settling_time"] = {
            "optimum": list(st_opt),
            "model": list(st_mod),
            "mu": model.mu,
            "t_end": t_end,
        }
    if args.chart:
        _draw_chart(chart, model, opt, args.chart)
        out["chart"] = args.chart
    if data is not None:
        out["chart_data"] = data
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


COMMAND = Command(
    "design", "exact stability chart over the loop gains (p, q) and its optimum", configure, run
)
