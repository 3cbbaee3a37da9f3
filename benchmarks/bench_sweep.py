"""Benchmark: a 1000-point sweep of omega/alpha x 300 forcing periods, paper's 1-DOF case.

Target: under 20 s on 2 cores. Run by hand (never in the test gate)::

    python benchmarks/bench_sweep.py [--n 1000] [--workers 2] [--lo 0.5] [--hi 1.5]
    python benchmarks/bench_sweep.py --param s --lo -0.002 --hi 0.0005 --n 200 --x0 -0.002

(the second: across the stop position, through chatter, resting on the stop and period-n
motion, from a start below every stop.)

The numba kernels are compiled (or loaded from numba's disk cache) before the clock starts;
the timed call includes everything a user waits for: starting the worker processes, the runs,
the summaries (settling time, period detection) and assembling the dataset. The CPU time of
this process and of its (joined) worker processes is reported as well: on a shared, loaded
machine the wall time says little, while CPU / workers is what the sweep needs on idle cores.
A second, serial pass over a sample of the points splits the CPU time per point into the
simulation and the summary.

Prints a markdown table header and one row.
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import resource
import time

import numpy as np


def main() -> None:
    """Run the benchmark from the command line and print its markdown row."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--param", default="omega_ratio", help="the swept parameter")
    parser.add_argument("--x0", type=float, default=None, help="start displacement (default rest)")
    parser.add_argument("--n", type=int, default=1000, help="number of values")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument("--lo", type=float, default=0.5, help="first value")
    parser.add_argument("--hi", type=float, default=1.5, help="last value")
    parser.add_argument("--sample", type=int, default=50, help="points timed serially")
    parser.add_argument("--json", default=None, help="also write the row as JSON to this file")
    args = parser.parse_args()

    import vibroimpact as vi
    from vibroimpact.simulation import simulate
    from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
    from vibroimpact.sweep.point import settling_times

    model = vi.preset("paper-1dof")
    values = np.linspace(args.lo, args.hi, args.n)
    x0 = None if args.x0 is None else [args.x0]
    settings = SweepSettings(transient_periods=268, periods_kept=32, keep=32, x0=x0)
    kw = dict(settings=settings, progress=False)

    # warm-up: compile (or load) the kernels in this process; not timed
    vi.sweep(model, args.param, values[:2], workers=1, **kw)

    def cpu() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime

    c0, t0 = cpu(), time.perf_counter()
    ds = vi.sweep(model, args.param, values, workers=args.workers, **kw)
    wall = time.perf_counter() - t0
    cpu_s = cpu() - c0
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")

    # where the time goes, serially on a sample of the points
    sample = values[:: max(1, args.n // args.sample)]
    t_sim = t_sum = 0.0
    for v in sample:
        m = model.replace(**{args.param: float(v)})
        t_end = 300 * m.system().period
        a = time.process_time()
        traj = simulate(m, t_end, options=DEFAULT_OPTIONS, x0=x0)
        b = time.process_time()
        settling_times(traj, m.mu)
        t_sim += b - a
        t_sum += time.process_time() - b
    per_sim = 1e3 * t_sim / sample.size
    per_sum = 1e3 * t_sum / sample.size

    counts = collections.Counter(str(c) for c in ds.classification.values)
    engines = collections.Counter(str(e) for e in ds.engine.values)
    cls = ", ".join(f"{k} {n}" for k, n in sorted(counts.items()))
    eng = ", ".join(f"{k} {n}" for k, n in sorted(engines.items()))
    if args.json:
        import json

        row = dict(
            n=args.n,
            periods=300,
            workers=args.workers,
            cores=os.cpu_count(),
            load=load,
            wall_s=wall,
            cpu_s=cpu_s,
            cpu_per_worker_s=cpu_s / args.workers,
            target_s=20.0,
            simulate_ms_per_point=per_sim,
            summary_ms_per_point=per_sum,
            classes=dict(counts),
            engines=dict(engines),
            lo=args.lo,
            hi=args.hi,
            param=args.param,
            x0=args.x0,
        )
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(row, fh, indent=2)
    print(
        "| points x periods | workers | cores | load | wall [s] | CPU [s] | CPU / workers [s] "
        "| target [s] | CPU per point: simulate / summary [ms] | classes | engines | machine |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print(
        f"| {args.n} x 300 ({args.param} {args.lo:g}..{args.hi:g}) | {args.workers} | "
        f"{os.cpu_count()} | {load:.1f} | {wall:.1f} | {cpu_s:.1f} | {cpu_s / args.workers:.1f} "
        f"| 20 | {per_sim:.1f} / {per_sum:.1f} | {cls} | {eng} | "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()} |"
    )


if __name__ == "__main__":
    main()
