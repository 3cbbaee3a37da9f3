"""``vibroimpact design``: the exact stability chart over the loop gains (p, q) and its optimum.

``vibroimpact design (--preset NAME | --config FILE.toml) [--set NAME=VALUE ...]
[--p-range START:STOP:NUM] [--q-range START:STOP:NUM] [--chart FILE.png]
[--chart-data FILE.nc|FILE.csv] [--force] [--no-extend] [--no-settling] [--budget N]
[--json]``: the
optimum of the delay loop by :func:`~vibroimpact.analysis.design_loop` (the stability chart over
(p, q), extended while its best point is on an edge, then a global search), printed with the
digits its estimator supports and the settling time from rest it buys beside the paper's and
the model's (p, q). ``--json`` carries ``LoopOptimum.to_dict()`` (``extended``, ``on_edge``,
``evaluations``, ...) and ``--chart-data`` the final chart. On a terminal, a progress bar counts
the charts' grid points. ``--budget N`` caps the rate evaluations of the optimum search
(``design_loop(budget=N)``, N >= 35): a rougher optimum in a second instead of ~30 s.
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
    p.add_argument(
        "--no-extend",
        action="store_true",
        help="keep to the given ranges even when the best point is on their edge (then"
        " 'on_edge' says so)",
    )
    p.add_argument("--no-settling", action="store_true", help="skip the settling-time runs")
    p.add_argument(
        "--budget",
        type=int,
        default=None,
        metavar="N",
        help="at most N rate evaluations in the optimum search (N >= 35; default: until it"
        " converges, ~2200 on the paper's case)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _draw_chart(chart: Any, model: Any, opt: Any, path: str) -> None:
    from matplotlib.figure import Figure

    from ..plot import save_figure, stability_map

    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot()
    stability_map(chart, ax=ax, mark=(model.p, model.q), optimum=(opt.p, opt.q))
    ax.set_title("exact contraction per period of the delayed impact orbit")
    save_figure(fig, path)


def _cumulative(bar: Any) -> Any:
    """A chart-point callback that keeps counting across the charts of the range extensions."""
    if bar is None:
        return None
    state = {"offset": 0, "last": 0}

    def update(done: int, total: int) -> None:
        if done < state["last"]:  # a new chart: the range was extended
            state["offset"] += state["last"]
        state["last"] = done
        bar(state["offset"] + done, state["offset"] + total)

    return update


def _summary_lines(opt: Any) -> list[str]:
    """The optimum (digits its error supports), the rates beside it, the settling times."""
    d = opt.digits
    lines = [opt.summary()]
    rates = [f"without loop {opt.rate_without_loop:.{d}f}"]
    if opt.paper_point is not None:
        pp = opt.paper_point
        rates.append(f"at the paper's p = {pp['p']:.4g}, q = {pp['q']:.4g}: {pp['rate']:.{d}f}")
    mp = opt.model_point
    rates.append(f"at the model's p = {mp['p']:.4g}, q = {mp['q']:.4g}: {mp['rate']:.{d}f}")
    lines.append("rate " + "; ".join(rates))
    if opt.extended:
        lines.append(
            f"range extended ({', '.join(opt.extended)}): p {opt.p_range[0]:.4g}.."
            f"{opt.p_range[1]:.4g}, q {opt.q_range[0]:.4g}..{opt.q_range[1]:.4g}"
        )
    st = opt.settling_time
    if st is not None:

        def fmt(v: list) -> str:
            return ", ".join("not settled" if x is None else f"{x:.1f} s" for x in v)

        parts = [f"optimum {fmt(st['optimum'])}"]
        if "paper" in st:
            parts.append(f"paper's choice {fmt(st['paper'])}")
        parts.append(f"model's (p, q) {fmt(st['model'])}")
        lines.append(f"settling time from rest (t_end {st['t_end']:.4g} s): " + "; ".join(parts))
    return lines


def run(args: argparse.Namespace) -> int:
    """Run ``vibroimpact design``; return 0."""
    from ..analysis import design
    from .progress import progress_bar, working

    model = model_from_args(args)
    require_analysable(model, "design")
    pv = parse_grid(args.p_range, "--p-range")
    qv = parse_grid(args.q_range, "--q-range")
    for name, v in (("--p-range", pv), ("--q-range", qv)):
        if v.size < 2 or not v[0] < v[-1]:
            raise ParameterError(name, v.tolist(), "needs START < STOP and NUM >= 2")
    if args.chart is not None and not args.chart.lower().endswith(".png"):
        raise ParameterError("chart", args.chart, "must be a .png file")
    data = args.chart_data
    if data is not None and not data.lower().endswith((".nc", ".csv")):
        raise ParameterError("chart_data", data, "must be a .nc or a .csv file")
    check_writable(args.chart, option="chart")
    check_writable(data, option="chart_data")
    check_not_finished(data, args.force, option="chart_data")
    with progress_bar("stability chart", unit="point") as bar, working("optimum search"):
        opt = design.design_loop(
            model,
            (float(pv[0]), float(pv[-1])),
            (float(qv[0]), float(qv[-1])),
            (int(pv.size), int(qv.size)),
            extend=not args.no_extend,
            settling=not args.no_settling,
            progress=_cumulative(bar),
            budget=args.budget,
        )
    chart = opt.chart
    if data is not None and data.lower().endswith(".csv"):
        from .tables import write_dataset_csv

        write_dataset_csv(chart.to_dataset(), data, ("p", "q"))
    elif data is not None:
        chart.save(data)
    out: dict[str, Any] = {
        "grid": {
            "p": [float(pv[0]), float(pv[-1]), int(pv.size)],
            "q": [float(qv[0]), float(qv[-1]), int(qv.size)],
        },
        "final_grid": {
            "p": [float(chart.p[0]), float(chart.p[-1]), int(chart.p.size)],
            "q": [float(chart.q[0]), float(chart.q[-1]), int(chart.q.size)],
        },
        "optimum": {"p": opt.p, "q": opt.q, "rate": opt.rate, "rate_error": opt.rate_error},
        **opt.to_dict(),
        "stable_fraction": float(np.mean(chart.rate < 1.0)),
    }
    if args.chart:
        _draw_chart(chart, model, opt, args.chart)
        out["chart"] = args.chart
    if data is not None:
        out["chart_data"] = data
    if args.json:
        print_json(out)
    else:
        print("\n".join(_summary_lines(opt)))
    return 0


COMMAND = Command(
    "design", "exact stability chart over the loop gains (p, q) and its optimum", configure, run
)
