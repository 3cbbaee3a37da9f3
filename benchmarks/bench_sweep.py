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

A second, serial pass over a sample of the points (``--sample``) splits the CPU time per point
into the simulation (``simulate``) and the whole summary the sweep computes from it
(``vibroimpact.sweep.point.summarise``: settling time, closest approach and grazing, amplitude,
peak speed, stick fraction, period detection, classification); the summary's share of the
simulation is the target of issue 15 (<= 10 %).

The parallel efficiency (``--efficiency-n`` points (200), every (n / efficiency-n)-th value): the
sum of the points' single-process times (``compute_point`` one after the other in this
process, wall clock) over ``workers`` x the wall time of the same sweep on ``workers`` local
processes (everything a user waits for: pool start, runs, dataset). On idle cores it is the
fraction of the cores the sweep keeps busy (issue 15's target: >= 90 % on 2 workers). On a
shared machine other processes take cores from the parallel sweep more than from the serial
pass, so the figure is pessimistic: the 1-minute load average before and after each part is
printed beside it. Rerun idle for the figure that counts. Printed beside it, and less
sensitive to the load: the CPU time of the serial pass over the CPU time of the parallel sweep
(this process and its joined workers), the part of the sweep's CPU spent on the points
themselves; the wall-clock efficiency on idle cores cannot exceed it (nor the balance of the
points over the workers).

Prints a markdown table header and one row, then the efficiency line.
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
    parser.add_argument(
        "--efficiency-n",
        type=int,
        default=200,
        help="points of the parallel-efficiency sweep (0: skip it)",
    )
    parser.add_argument("--json", default=None, help="also write the row as JSON to this file")
    args = parser.parse_args()

    import vibroimpact as vi
    from vibroimpact.sweep import SweepSettings

    model = vi.preset("paper-1dof")
    values = np.linspace(args.lo, args.hi, args.n)
    x0 = None if args.x0 is None else [args.x0]
    settings = SweepSettings(transient_periods=268, periods_kept=32, keep=32, x0=x0)
    kw = dict(settings=settings, progress=False)

    # warm-up: compile (or load) the kernels in this process; not timed
    vi.sweep(model, args.param, values[:2], workers=1, **kw)

    c0, t0 = cpu_all(), time.perf_counter()
    ds = vi.sweep(model, args.param, values, workers=args.workers, **kw)
    wall = time.perf_counter() - t0
    cpu_s = cpu_all() - c0
    load = load_average()

    per_sim, per_sum, worst = split_cpu(model, args.param, values, args.sample, settings, x0)
    eff = None
    if args.efficiency_n > 0:
        eff = efficiency(model, args.param, values, args.efficiency_n, args.workers, settings)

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
            summary_share=per_sum / per_sim,
            summary_share_worst=worst,
            summary_share_target=0.10,
            efficiency=eff,
            machine=machine(),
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
        f"| 20 | {per_sim:.1f} / {per_sum:.1f} ({100 * per_sum / per_sim:.1f} %, worst point "
        f"{100 * worst:.1f} %) | {cls} | {eng} | {machine()} |"
    )
    if eff is not None:
        print(
            f"\nparallel efficiency: {100 * eff['efficiency']:.1f} % on {eff['workers']} workers "
            f"({eff['n']} points: single-process sum {eff['serial_sum_s']:.2f} s, sweep wall "
            f"{eff['parallel_wall_s']:.2f} s; target >= 90 %); 1-min load {eff['load_before']:.1f} "
            f"before, {eff['load_between']:.1f} between, {eff['load_after']:.1f} after, "
            f"{os.cpu_count()} cores ({machine()}); CPU: single-process "
            f"{eff['serial_cpu_s']:.2f} s, sweep {eff['parallel_cpu_s']:.2f} s (pool, pickling, "
            f"dataset included): {100 * eff['cpu_efficiency']:.1f} %"
        )


def machine() -> str:
    """The processor and Python of this run."""
    return f"{platform.processor() or platform.machine()}, Python {platform.python_version()}"


def cpu_all() -> float:
    """CPU seconds of this process and of its joined children (the pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def load_average() -> float:
    """The 1-minute load average (NaN where the platform has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def split_cpu(model, param, values, n_sample, settings, x0) -> tuple[float, float, float]:
    """CPU ms per point of the simulation and of the sweep's summary of it, on a sample.

    Returns (simulate ms, summary ms, the largest summary / simulate ratio of a point).
    """
    from vibroimpact.simulation import simulate
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep.point import summarise

    sample = values[:: max(1, values.size // n_sample)]
    t_sim = t_sum = 0.0
    worst = 0.0
    for v in sample:
        m = model.replace(**{param: float(v)})
        a = time.process_time()  # as compute_point: the system, the run, then its summary
        system = m.system()
        t_end = (settings.transient_periods + settings.window) * system.period
        traj = simulate(m, t_end, options=DEFAULT_OPTIONS, x0=x0)
        b = time.process_time()
        summarise({"index": 0, "settling_time": []}, traj, m, settings, system)
        c = time.process_time()
        t_sim += b - a
        t_sum += c - b
        worst = max(worst, (c - b) / max(b - a, 1e-9))
    return 1e3 * t_sim / sample.size, 1e3 * t_sum / sample.size, worst


def efficiency(model, param, values, n_points, workers, settings) -> dict:
    """The sweep's parallel efficiency on ``workers`` local processes (module docstring)."""
    import vibroimpact as vi
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep.point import compute_point

    chosen = values[:: max(1, values.size // n_points)]
    load_before = load_average()
    serial = serial_cpu = 0.0
    for i, v in enumerate(chosen):
        m = model.replace(**{param: float(v)})
        a, c = time.perf_counter(), time.process_time()
        compute_point(i, m, settings, DEFAULT_OPTIONS)
        serial += time.perf_counter() - a
        serial_cpu += time.process_time() - c
    load_between = load_average()
    c = cpu_all()
    a = time.perf_counter()
    vi.sweep(model, param, chosen, workers=workers, settings=settings, progress=False)
    wall = time.perf_counter() - a
    parallel_cpu = cpu_all() - c
    return dict(
        n=int(chosen.size),
        workers=workers,
        serial_sum_s=serial,
        parallel_wall_s=wall,
        efficiency=serial / (workers * wall),
        serial_cpu_s=serial_cpu,
        parallel_cpu_s=parallel_cpu,
        cpu_efficiency=serial_cpu / parallel_cpu,
        target=0.90,
        load_before=load_before,
        load_between=load_between,
        load_after=load_average(),
        cores=os.cpu_count(),
    )


if __name__ == "__main__":
    main()
