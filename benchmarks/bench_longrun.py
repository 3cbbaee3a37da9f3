"""Benchmark: long runs, run time and peak memory against t_end, full record and kept.

The controlled 1-DOF paper run (``vi.preset("paper-1dof", q=-0.01)``, from rest, default
tolerances) to t_end = 1e3, 1e4, 1e5 s, once with the full dense record (``keep='all'``) and
twice kept as impacts, events and a trace (``keep='events'``: segments of 512 periods, one
sample every period / 16, with the settling time computed on the way, and ``KeepEvents(settling=
False)`` without it). Run by hand (never in the test gate)::

    python benchmarks/bench_longrun.py [--t-end 1e3 1e4 1e5] [--repeat 1]

The kernels are loaded before the clock starts. Each case is timed without tracemalloc (wall and
CPU time of this process, best of ``--repeat``) and run once more under tracemalloc for the peak
of the memory Python and numba allocate during the call (numba's arrays go through Python's
allocator, so the kernels' arrays are counted). Prints a markdown table.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import tracemalloc


def _case(model, t_end: float, name: str, repeat: int) -> dict:
    import vibroimpact as vi
    from vibroimpact.engine.longrun import KeepEvents

    keep = {"all": "all", "events": "events", "events, no settling": KeepEvents(settling=False)}[
        name
    ]

    best_wall = best_cpu = float("inf")
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        run = vi.simulate(model, t_end=t_end, keep=keep)
        best_wall = min(best_wall, time.perf_counter() - w)
        best_cpu = min(best_cpu, time.process_time() - c)
        n_impacts, n_steps = len(run.impacts), run.n_steps
        info = run.info
        del run
    tracemalloc.start()
    run = vi.simulate(model, t_end=t_end, keep=keep)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    del run
    return {
        "t_end": t_end,
        "keep": name,
        "wall": best_wall,
        "cpu": best_cpu,
        "peak": peak,
        "impacts": n_impacts,
        "steps": n_steps,
        "segments": info.get("segments", 1),
        "mismatches": len(info.get("restart_mismatches", [])),
    }


def main() -> None:
    """Run the benchmark from the command line and print its markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, nargs="+", default=[1e3, 1e4, 1e5])
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    import vibroimpact as vi

    model = vi.preset("paper-1dof", q=-0.01)
    vi.simulate(model, t_end=10.0)  # load (or compile) the kernels
    load = os.getloadavg()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}, "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the start"
    )
    print()
    print(
        "| t_end [s] | keep | steps | impacts | segments | wall [s] | CPU [s] | "
        "CPU per 1e3 s [s] | peak memory [MB] | restarts not bitwise |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for t_end in args.t_end:
        for name in ("all", "events", "events, no settling"):
            r = _case(model, t_end, name, args.repeat)
            print(
                f"| {t_end:.0e} | {name} | {r['steps']:,} | {r['impacts']:,} | "
                f"{r['segments']} | {r['wall']:.2f} | {r['cpu']:.2f} | "
                f"{1e3 * r['cpu'] / t_end:.3f} | {r['peak'] / 1e6:.1f} | {r['mismatches']} |",
                flush=True,
            )
    load = os.getloadavg()
    print()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end")


if __name__ == "__main__":
    main()
