"""Benchmark: a 1000-point sweep of omega/alpha x 300 forcing periods, paper's 1-DOF case.

Target: under 20 s on 2 cores. Run by hand (never in the test gate)::

    python benchmarks/bench_sweep.py [--n 1000] [--workers 2] [--lo 0.5] [--hi 1.5]
    python benchmarks/bench_sweep.py --param s --lo -0.002 --hi 0.0005 --n 200 --x0 -0.002
    python benchmarks/bench_sweep.py --preset paper-2dof --param omega --lo 0.64 --hi 0.96 --n 200

(the second: across the stop position, through chatter, resting on the stop and period-n
motion, from a start below every stop.)

The numba kernels are compiled (or loaded from numba's disk cache) before the clock starts;
the timed call includes everything a user waits for: starting the worker processes, the runs,
the summaries (settling time, period detection) and assembling the dataset; each timed call
is one ``vi.sweep`` call as a user makes it (nothing kept across calls), from its start to its
return. The sweep returns without waiting for its workers' exits (the kernel's teardown of each
worker's memory, after its last result): the wall clock stops at the return, and the workers
are joined right after, before the CPU is read and the next measurement starts. The CPU time
of this process and of its (joined) worker processes is reported as well, their exits
included: on a shared, loaded machine the wall time says little, while CPU / workers is what
the sweep needs on idle cores.

Serial passes over a sample of the points (``--sample``; three, each point's median) split the
CPU time per point into the simulation (``simulate``) and the whole summary the sweep computes
from it (``vibroimpact.sweep.point.summarise``: settling time, closest approach and grazing,
amplitude, peak speed, stick fraction, period detection, classification); the summary's share
of the simulation is the target of issue 15 (<= 10 %).

The parallel efficiency (``--efficiency-n`` points (200), every (n / efficiency-n)-th value):
the sum of the points' single-process times (``compute_point`` one after the other in this
process, wall clock) over ``workers`` x the wall time of the same sweep on ``workers`` local
processes (everything a user waits for: pool start, the parent's checks of every point, runs,
dataset). A warm-up parallel sweep (not timed) comes first; then ``--repeat`` (5) pairs of the
serial pass and the parallel sweep, interleaved (the serial pass first in every other pair), and
the median pair is printed. On idle cores it is the fraction of the cores the sweep keeps busy
(issue 15's target: >= 90 % on 2 workers). Printed beside it: the bound the point times and the
backend's chunks allow (the pool's schedule of the measured single-process times, no overhead:
the imbalance at the end), and, reported apart though inside the sweep's wall, the pool's start
with each worker's first point (a sweep of one point per worker less its longest point), the
parent's checks of every point (``run._point_models``; in a pooled sweep they run while the
workers compute the first checked points) and what follows the last result
(:func:`after_last_result`: the dataset's completion and the workers' join, which run alone on
idle cores). On a shared machine other processes take cores from the parallel sweep more than
from the serial pass, so the figure is pessimistic: the 1-minute load average is printed beside
it. Rerun idle for the figure that counts. Printed as well, and less sensitive to the load: the
CPU time of the serial pass over the CPU time of the parallel sweep (this process and its joined
workers), the part of the sweep's CPU spent on the points themselves, with the parent's share of
the sweep's CPU apart, in the median pair and in each pair with their median; the wall-clock
efficiency on idle cores cannot exceed it.

The hardware's ceiling, in each of the ``--repeat`` rounds after the pair: every other point of
the same sample computed by one process alone, then by ``workers`` independent processes at
once (forked from this one, no pool, no pickling, no sweep machinery, the same points in each).
Two processes computing at once can each run slower than one alone (on a VM's vCPUs that share a
host core, its caches or its memory bandwidth); the ratio of the walls is the most any sweep can
reach here, and the efficiency is printed against it as well (median of the rounds).

The machine's bound, after the rounds (:func:`machine_bound`): two (``--workers``) independent
processes started by ``subprocess`` (not forked: no page shared with a parent), each loading the
kernels first, compute every other point of the sample, one alone and both at once, in
``--repeat`` interleaved rounds. Two busy vCPUs of a VM can each spend more CPU on the same
point than one; the CPU per point alone over at once is the CPU ratio a sweep on two processes
can reach on this machine at that load (printed with the load and the page faults per point).

The machine in short blocks, after the bound (:func:`machine_blocks`): ``--workers`` forked
processes kept for the whole measurement compute the same 10 points, one alone and all at once,
in 40 interleaved pairs of blocks ~0.1 s apart: the CPU per point alone over at once, where the
host's drift over seconds (tens of percent on this VM) mostly cancels.

Beside the efficiency: the points' own CPU inside the workers (each chunk's CPU, as its worker
sends it with the results) against the same points' CPU in the serial pass (the machine's part:
the points running slower when the cores all compute), the sweep's CPU outside the points (the
workers' and the parent's: the software's part), and the others' CPU during each pass (cores,
from ``/proc/stat``: the load average says little about a 1-s pass), with the medians of the
quiet rounds.

Prints a markdown table header and one row, then the efficiency line.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import os
import platform
import resource
import time

import numpy as np


def _parser() -> argparse.ArgumentParser:
    """The command line's arguments."""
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
    parser.add_argument(
        "--repeat",
        type=int,
        default=5,
        help="serial pass + parallel sweep pairs of the efficiency (interleaved; median)",
    )
    parser.add_argument("--preset", default="paper-1dof", help="the model (vi.preset name)")
    parser.add_argument("--json", default=None, help="also write the row as JSON to this file")
    return parser


def main() -> None:
    """Run the benchmark from the command line and print its markdown row."""
    args = _parser().parse_args()

    import vibroimpact as vi
    from vibroimpact.sweep import SweepSettings

    model = vi.preset(args.preset)
    values = np.linspace(args.lo, args.hi, args.n)
    x0 = None if args.x0 is None else [args.x0]
    settings = SweepSettings(transient_periods=268, periods_kept=32, keep=32, x0=x0)
    kw = dict(settings=settings, progress=False)

    # warm-up: compile (or load) the kernels in this process; not timed
    vi.sweep(model, args.param, values[:2], workers=1, **kw)

    c0, t0 = cpu_all(), time.perf_counter()
    ds = vi.sweep(model, args.param, values, workers=args.workers, **kw)
    wall = time.perf_counter() - t0
    join_workers()  # the workers still exiting: their CPU in cpu_s, not in the wall
    cpu_s = cpu_all() - c0
    load = load_average()

    per_sim, per_sum, worst, parts = split_cpu(model, args.param, values, args.sample, settings, x0)
    eff = None
    if args.efficiency_n > 0:
        eff = efficiency(
            model,
            args.param,
            values,
            args.efficiency_n,
            args.workers,
            settings,
            args.repeat,
            preset=args.preset,
        )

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
            summary_parts_ms_per_point=parts,
            summary_share_target=0.10,
            efficiency=eff,
            machine=machine(),
            classes=dict(counts),
            engines=dict(engines),
            lo=args.lo,
            hi=args.hi,
            param=args.param,
            x0=args.x0,
            preset=args.preset,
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
    print(
        "\nsummary per point, its parts timed apart [ms]: "
        + ", ".join(f"{k} {t:.3f}" for k, t in parts.items())
        + f" (sum {sum(parts.values()):.3f}; the summary {per_sum:.3f}, simulate {per_sim:.3f})"
    )
    if eff is not None:
        print(
            f"\nparallel efficiency: {100 * eff['efficiency']:.1f} % on {eff['workers']} workers "
            f"(median of {eff['repeat']}: {', '.join(f'{100 * e:.1f}' for e in eff['runs'])} %; "
            f"{eff['n']} points: single-process sum {eff['serial_sum_s']:.2f} s, sweep wall "
            f"{eff['parallel_wall_s']:.2f} s; target >= 90 %); at most "
            f"{100 * eff['balance_bound']:.1f} % with these point times and chunks (the pool's "
            f"schedule, no overhead); reported apart: pool start and first points "
            f"{1e3 * eff['start_s']:.0f} ms, the parent's checks of the points "
            f"{1e3 * eff['checks_s']:.0f} ms (both inside the sweep wall, the checks while the "
            f"workers compute the first points), after the last result "
            f"{1e3 * eff['tail_s']:.1f} ms (the parent's CPU {1e3 * eff['tail_cpu_s']:.1f} ms: "
            f"the dataset completed); 1-min load "
            f"{eff['load_before']:.1f} before, {eff['load_after']:.1f} after, {os.cpu_count()} "
            f"cores ({machine()}); CPU: single-process {eff['serial_cpu_s']:.2f} s, sweep "
            f"{eff['parallel_cpu_s']:.2f} s (pool, pickling, dataset included; the parent's "
            f"share {1e3 * eff['parent_cpu_s']:.0f} ms): {100 * eff['cpu_efficiency']:.1f} %; "
            f"the CPU ratio by round {', '.join(f'{100 * r:.1f}' for r in eff['cpu_runs'])} % "
            f"(median {100 * eff['cpu_efficiency_median']:.1f} %)"
        )
        fs, fw, qr = eff["foreign_serial"], eff["foreign_sweep"], eff["quiet"]
        print(
            "\nother processes' CPU during each round's serial pass / sweep [cores]: "
            + ", ".join(f"{a:.2f} / {b:.2f}" for a, b in zip(fs, fw, strict=True))
            + (
                f"; the {len(qr['rounds'])} quiet rounds (< {QUIET_CORES} cores both): "
                f"efficiency {100 * qr['efficiency']:.1f} %, CPU ratio "
                f"{100 * qr['cpu_ratio']:.1f} %, the points' own CPU "
                f"{100 * qr['kernel_ratio']:.1f} %"
                if qr["rounds"]
                else "; no round was quiet"
            )
        )
        q = eff["chunk_ratio_quartiles"]
        print(
            f"\nthe points' own CPU: single-process {eff['serial_cpu_s']:.3f} s, inside the "
            f"workers {eff['worker_point_cpu_s']:.3f} s (the same points, each chunk's CPU as its "
            f"worker measured it): {100 * eff['kernel_ratio']:.1f} % (by round "
            f"{', '.join(f'{100 * r:.1f}' for r in eff['kernel_runs'])} %, median "
            f"{100 * eff['kernel_ratio_median']:.1f} %; per chunk, quartiles "
            f"{', '.join(f'{100 * x:.1f}' for x in q)} %): the machine's part, the points running "
            f"slower with {eff['workers']} computing; outside the points: the workers' "
            f"{1e3 * eff['workers_outside_cpu_s']:.0f} ms (after the fork, pipes, exit; by round "
            f"{', '.join(f'{1e3 * x:.0f}' for x in eff['workers_outside_runs'])}), the parent's "
            f"{1e3 * eff['parent_cpu_s']:.0f} ms (forks, checks, pickling, dataset; by round "
            f"{', '.join(f'{1e3 * x:.0f}' for x in eff['parent_cpu_runs'])}): the software's "
            f"part, a CPU ratio of {100 * eff['software_bound']:.1f} % if the points took their "
            f"single-process CPU"
        )
        hw = eff["ceiling"]
        if hw is not None:
            print(
                f"\nhardware ceiling: {eff['workers']} processes computing {hw['points']} points "
                f"each at once (forked, no sweep machinery) take {100 * hw['wall']:.1f} % of the "
                f"speed of one alone (wall; median of {len(hw['runs'])}: "
                f"{', '.join(f'{100 * r:.1f}' for r in hw['runs'])} %; CPU per point "
                f"{100 * hw['cpu']:.1f} %: {', '.join(f'{100 * r:.1f}' for r in hw['cpu_runs'])}"
                f" %); the parallel efficiency against this ceiling: "
                f"{100 * eff['against_ceiling']:.1f} %"
            )
        bl = eff["blocks"]
        if bl is not None:
            quiet = (
                f"; the {bl['quiet_pairs']} quiet pairs (< {QUIET_CORES} cores): "
                f"{100 * bl['quiet_cpu']:.1f} %"
                if bl["quiet_pairs"]
                else "; no pair was quiet"
            )
            print(
                f"\nthe machine in short blocks: {eff['workers']} forked processes (kept, warm) "
                f"computing the same {bl['points']} points at once spend "
                f"{100 * bl['cpu']:.1f} % of the CPU per point of one alone (median of "
                f"{bl['pairs']} interleaved pairs of blocks, quartiles "
                f"{', '.join(f'{100 * q:.1f}' for q in bl['cpu_quartiles'])} %; wall "
                f"{100 * bl['wall']:.1f} %; others' CPU {bl['foreign']:.2f} cores, median{quiet})"
                f": what two computing at once cost each other within ~0.1 s (caches, memory, "
                f"a shared core); the passes of ~1 s (the ceiling, the bound, the sweep's points "
                f"{100 * eff['kernel_ratio_median']:.1f} %) see the host's slower changes too"
            )
        mb = eff["machine"]
        if mb is not None:
            print(
                f"\nmachine bound: {mb['processes']} concurrent serial processes (independent, "
                f"not forked; {mb['points']} points each, median of {len(mb['cpu_runs'])} "
                f"interleaved rounds) spend {100 * mb['cpu']:.1f} % of the CPU per point of one "
                f"alone ({', '.join(f'{100 * r:.1f}' for r in mb['cpu_runs'])} %; wall "
                f"{100 * mb['wall']:.1f} %: {', '.join(f'{100 * r:.1f}' for r in mb['wall_runs'])}"
                f" %); minor page faults per point alone / at once "
                f"{', '.join(f'{a:.1f} / {b:.1f}' for a, b in mb['faults_per_point'])}; 1-min "
                f"load {mb['load']:.1f}: the CPU ratio a sweep on {mb['processes']} processes "
                f"can reach on this machine at this load (the sweep's: "
                f"{100 * eff['cpu_efficiency']:.1f} %)"
            )


def machine() -> str:
    """The processor and Python of this run."""
    return f"{platform.processor() or platform.machine()}, Python {platform.python_version()}"


def join_workers() -> None:
    """Wait for the exits of the workers of the pools that have returned.

    A sweep returns without waiting for its workers' exits (``backends.reap_workers``): the
    user does not wait for them, and the wall clock stops at the return. They are joined
    before the CPU is read, so that their CPU (``RUSAGE_CHILDREN`` counts a process once it is
    joined) is in the sweep's, and before the next measurement starts.
    """
    from vibroimpact.sweep import backends

    backends.join_workers()


def cpu_all() -> float:
    """CPU seconds of this process and of its joined children (the pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def load_average() -> float:
    """The 1-minute load average (NaN where the platform has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def split_cpu(
    model, param, values, n_sample, settings, x0, rounds: int = 3
) -> tuple[float, float, float, dict]:
    """CPU ms per point of the simulation and of the sweep's summary of it, on a sample.

    Returns (simulate ms, summary ms, the largest summary / simulate ratio of a point, the
    summary's parts in ms per point), timed on ``rounds`` passes over the sample after a first,
    untimed one (it loads every kernel the points reach). Each point's simulation and summary
    are its medians over the passes: the shares are sums of these, and the worst point is the
    largest ratio of a point's two medians (one pass's largest ratio of single ~0.4 ms timings
    measures the machine's noise as much as the point). The parts are timed apart after the
    summary in the last pass, on the same run (its arrays in the cache as the summary leaves
    them): the settling time, the closest approach and grazing verdict, the amplitude and peak
    speed (with the window's sample times), and the classification with the stick fraction.
    """
    import math

    from vibroimpact.simulation import simulate
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep import point as pt
    from vibroimpact.sweep import summary as sm

    sample = values[:: max(1, values.size // n_sample)]
    # an untimed pass first: a kernel's first call in a process loads it from numba's cache
    # (~1-4 ms), which would land on whichever point first takes its path
    for v in sample:
        m = model.replace(**{param: float(v)})
        system = m.system()
        t_end = (settings.transient_periods + settings.window) * system.period
        traj = simulate(m, t_end, options=DEFAULT_OPTIONS, x0=x0)
        pt.summarise({"index": 0, "settling_time": []}, traj, m, settings, system)
    sims = np.zeros((rounds, sample.size))
    sums = np.zeros((rounds, sample.size))
    for r in range(rounds - 1):
        for i, v in enumerate(sample):
            sims[r, i], sums[r, i] = _timed_point(model.replace(**{param: float(v)}), settings, x0)
    parts = dict.fromkeys(("settling", "closeness", "amplitude", "classification"), 0.0)
    for i, v in enumerate(sample):
        m = model.replace(**{param: float(v)})
        sims[-1, i], sums[-1, i], traj, system = _timed_point(m, settings, x0, keep=True)
        t_window = settings.transient_periods * system.period
        mu = float(m.mu if settings.mu is None else settings.mu)
        sel = np.nonzero(traj.impacts.t >= t_window)[0]
        dofs = sorted({st.dof for st in system.stops})
        vm = traj.impacts.v_minus[sel]

        def amplitude(traj=traj, t_window=t_window, dofs=dofs, vm=vm, system=system):
            if dofs and traj.n_steps and traj.t_end > t_window:
                vcols = [system.n_dof + d for d in dofs]
                if sm.window_extremes(traj, 64, dofs, vcols, t_window) is None:
                    ts = traj.sample(64, t_from=t_window)
                    sm.amplitude_and_speed(traj, ts[ts <= traj.t_end], dofs, vcols, t_window, vm)

        def classification(traj=traj, sel=sel, t_window=t_window, system=system):
            stick = pt.stick_fraction(traj, t_window)
            pt._classify(traj, sel, settings, system.period, t_window, stick)

        for name, part in (
            ("settling", lambda traj=traj, mu=mu: pt.settling_times(traj, mu)),
            ("closeness", lambda traj=traj, t_window=t_window: sm.closeness(traj, t_window)),
            ("amplitude", amplitude),
            ("classification", classification),
        ):
            d = time.process_time()
            part()
            parts[name] += time.process_time() - d
    n = sample.size
    parts = {k: (1e3 * t / n if n else math.nan) for k, t in parts.items()}
    sim, summ = np.median(sims, axis=0), np.median(sums, axis=0)
    worst = float(np.max(summ / np.maximum(sim, 1e-9))) if n else math.nan
    return 1e3 * float(sim.sum()) / n, 1e3 * float(summ.sum()) / n, worst, parts


def _timed_point(m, settings, x0, keep: bool = False) -> tuple:
    """A point's CPU seconds of its simulation and of its summary (and its run, if ``keep``).

    As ``compute_point``: the system, the run, then its summary.
    """
    from vibroimpact.simulation import simulate
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep import point as pt

    a = time.process_time()
    system = m.system()
    t_end = (settings.transient_periods + settings.window) * system.period
    traj = simulate(m, t_end, options=DEFAULT_OPTIONS, x0=x0)
    b = time.process_time()
    pt.summarise({"index": 0, "settling_time": []}, traj, m, settings, system)
    c = time.process_time()
    return (b - a, c - b, traj, system) if keep else (b - a, c - b)


def efficiency(model, param, values, n_points, workers, settings, repeat=3, preset=None) -> dict:
    """The sweep's parallel efficiency on ``workers`` local processes (module docstring).

    With ``preset`` (the model's preset name) the machine's bound is measured as well
    (:func:`machine_bound`, every other point, after the pairs).
    """
    import statistics

    import vibroimpact as vi
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep.point import compute_point
    from vibroimpact.sweep.run import _point_models

    chosen = values[:: max(1, values.size // n_points)]
    models = [model.replace(**{param: float(v)}) for v in chosen]
    kw = dict(settings=settings, progress=False)
    # warm-up, not timed: the first parallel sweep of this process (threadpoolctl's import and
    # scan in the parent, the pool's machinery)
    vi.sweep(model, param, chosen[:workers], workers=workers, **kw)
    load_before = load_average()
    runs, serial_sums, walls, serial_cpus, parallel_cpus, point_times = [], [], [], [], [], []
    ceilings, parent_cpus, worker_point_cpus, chunk_ratios = [], [], [], []
    foreign = {"serial": [], "sweep": []}  # other processes' CPU during each pass [cores]
    for r in range(max(1, repeat)):  # serial pass, parallel sweep and ceiling interleaved
        times, cpus, chunks = [], [], []
        serial_cpu = 0.0
        # the order alternates (serial first in even rounds): a drift of the machine's speed
        # during a round then favours each side in half the rounds
        for part in ("serial", "sweep") if r % 2 == 0 else ("sweep", "serial"):
            others = Others()
            if part == "sweep":
                c, own = cpu_all(), time.process_time()
                a = time.perf_counter()
                with worker_chunks(chunks):
                    vi.sweep(model, param, chosen, workers=workers, **kw)
                wall = time.perf_counter() - a
                join_workers()  # the workers' exits: in the CPU, not in the wall (see above)
                parallel_cpus.append(cpu_all() - c)
                parent_cpus.append(time.process_time() - own)
                foreign["sweep"].append(others.cores())
                continue
            for i, m in enumerate(models):
                a, c = time.perf_counter(), time.process_time()
                compute_point(i, m, settings, DEFAULT_OPTIONS)
                times.append(time.perf_counter() - a)
                cpus.append(time.process_time() - c)
                serial_cpu += cpus[-1]
            foreign["serial"].append(others.cores())
        # the points' CPU inside the workers (each chunk's, as its worker measured it) against
        # the same points' CPU in the serial pass
        worker_point_cpus.append(sum(sec for _, sec in chunks))
        chunk_ratios += [sum(cpus[i] for i in idx) / sec for idx, sec in chunks if sec > 0]
        serial_sums.append(sum(times))
        serial_cpus.append(serial_cpu)
        walls.append(wall)
        runs.append(sum(times) / (workers * wall))
        point_times.append(times)
        pair = ceiling(models[::2], settings, workers)
        if pair is not None:
            ceilings.append(pair)
    k = runs.index(statistics.median_low(runs))
    cpu_runs = [a / b for a, b in zip(serial_cpus, parallel_cpus, strict=True)]
    kernel_runs = [a / b for a, b in zip(serial_cpus, worker_point_cpus, strict=True)]
    # the sweep's CPU outside its points: the workers' (start after the fork, pipes, exit) and
    # the parent's (forks, checks, pickling, dataset)
    outside = [
        p - w - o for p, w, o in zip(parallel_cpus, worker_point_cpus, parent_cpus, strict=True)
    ]
    # reported apart: a sweep of one point per worker (pool start, the first point of each
    # worker) less its longest point, and the parent's checks of every point before any runs
    a = time.perf_counter()
    vi.sweep(model, param, chosen[:workers], workers=workers, **kw)
    start = time.perf_counter() - a - max(point_times[k][:workers])
    join_workers()
    a = time.perf_counter()
    _point_models(model, [(param, chosen)], settings.x0, settings.period)
    checks = time.perf_counter() - a
    tail = after_last_result(model, param, chosen, workers, settings)
    bound = None
    if preset is not None and workers > 1:
        bound = machine_bound(preset, param, chosen[::2], settings, workers, repeat)
    blocks = machine_blocks(models, settings, workers) if workers > 1 else None
    hw = None
    if ceilings:
        walls_ratio = [c["alone_wall_s"] / c["together_wall_s"] for c in ceilings]
        cpus_ratio = [c["alone_cpu_s"] / c["together_cpu_s"] for c in ceilings]
        j = walls_ratio.index(statistics.median_low(walls_ratio))
        hw = dict(
            points=len(models[::2]),
            runs=walls_ratio,
            wall=walls_ratio[j],
            cpu=cpus_ratio[j],
            cpu_runs=cpus_ratio,
            **ceilings[j],
        )
    return dict(
        n=int(chosen.size),
        workers=workers,
        repeat=len(runs),
        ceiling=hw,
        machine=bound,
        blocks=blocks,
        against_ceiling=None if hw is None else runs[k] / hw["wall"],
        runs=runs,
        serial_sum_s=serial_sums[k],
        parallel_wall_s=walls[k],
        efficiency=runs[k],
        balance_bound=balance_bound(point_times[k], workers),
        start_s=start,
        checks_s=checks,
        tail_s=tail[0],
        tail_cpu_s=tail[1],
        serial_cpu_s=serial_cpus[k],
        parallel_cpu_s=parallel_cpus[k],
        parent_cpu_s=parent_cpus[k],
        cpu_efficiency=serial_cpus[k] / parallel_cpus[k],
        cpu_runs=cpu_runs,
        cpu_efficiency_median=statistics.median(cpu_runs),
        worker_point_cpu_s=worker_point_cpus[k],
        kernel_ratio=kernel_runs[k],
        kernel_runs=kernel_runs,
        kernel_ratio_median=statistics.median(kernel_runs),
        chunk_ratio_quartiles=(
            [float(q) for q in np.percentile(chunk_ratios, [25, 50, 75])] if chunk_ratios else []
        ),
        workers_outside_cpu_s=outside[k],
        workers_outside_runs=outside,
        parent_cpu_runs=parent_cpus,
        software_bound=serial_cpus[k] / (serial_cpus[k] + outside[k] + parent_cpus[k]),
        target=0.90,
        load_before=load_before,
        load_between=load_before,
        load_after=load_average(),
        cores=os.cpu_count(),
        foreign_serial=foreign["serial"],
        foreign_sweep=foreign["sweep"],
        quiet=quiet_rounds(runs, cpu_runs, kernel_runs, foreign),
    )


@contextlib.contextmanager
def worker_chunks(into: list):
    """While the body runs a pooled sweep, note each chunk's points and its worker's CPU.

    A worker sends each chunk's results with the CPU seconds its points took
    (``backends._worker_main``: ``time.process_time`` around the chunk's ``compute_point``
    calls, in the worker); the parent's reads of these messages are wrapped here, in this
    process only (a worker forked meanwhile inherits the wrapper and passes its reads
    through): ``into`` gets ``(indices, seconds)`` per chunk. Nothing sent changes.
    """
    from vibroimpact.sweep import backends

    parent, recv = os.getpid(), backends._recv

    def noted(conn):
        msg = recv(conn)
        if os.getpid() == parent and isinstance(msg, tuple) and msg and msg[0] == "ok":
            into.append(([res["index"] for res in msg[1]], msg[2]))
        return msg

    backends._recv = noted
    try:
        yield
    finally:
        backends._recv = recv


class Others:
    """The CPU that other processes take from the machine, from now to :meth:`cores`.

    Linux only (``/proc/stat``): the machine's busy time less this process's and its joined
    children's CPU (the pool's workers, once joined), over the wall time, in cores (0: the
    machine was ours; 1: another process kept one core busy). NaN elsewhere.
    """

    def __init__(self) -> None:
        self.busy, self.ours, self.t = _busy(), cpu_all(), time.perf_counter()

    def cores(self, unjoined: float = 0.0) -> float:
        """Other processes' CPU seconds per second since this was made.

        ``unjoined``: the CPU seconds of this process's children not yet joined (they are
        ours, but not yet in ``RUSAGE_CHILDREN``).
        """
        busy, ours, t = _busy(), cpu_all(), time.perf_counter()
        return (busy - self.busy - (ours - self.ours) - unjoined) / max(t - self.t, 1e-9)


def _busy() -> float:
    """The machine's busy CPU seconds since boot (all cores; NaN without /proc/stat)."""
    try:
        with open("/proc/stat", encoding="ascii") as fh:
            fields = [int(x) for x in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return float("nan")
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


#: A round counts as quiet when other processes took less than this many cores during both
#: its serial pass and its sweep (:func:`quiet_rounds`).
QUIET_CORES = 0.1


def quiet_rounds(runs, cpu_runs, kernel_runs, foreign) -> dict:
    """The medians of the rounds in which other processes took < :data:`QUIET_CORES` cores.

    On a shared machine the median of all rounds mixes rounds in which another process ran
    beside the sweep (it takes cores from the parallel sweep more than from the serial pass)
    with rounds on a quiet machine: these are the rounds of the second kind (an empty list
    where none was quiet).
    """
    import statistics

    keep = [
        i
        for i, (a, b) in enumerate(zip(foreign["serial"], foreign["sweep"], strict=True))
        if max(a, b) < QUIET_CORES
    ]
    if not keep:
        return dict(rounds=[])
    return dict(
        rounds=keep,
        efficiency=statistics.median(runs[i] for i in keep),
        cpu_ratio=statistics.median(cpu_runs[i] for i in keep),
        kernel_ratio=statistics.median(kernel_runs[i] for i in keep),
    )


def after_last_result(model, param, values, workers, settings, rounds: int = 3) -> tuple:
    """What a pooled sweep does after its last point's result: (wall, the parent's CPU) seconds.

    From the progress callback's last call (the last result stored and counted) to the return
    of ``vi.sweep`` (the dataset completed; the workers' exits not waited for), the medians of
    ``rounds``
    sweeps of ``values`` on ``workers`` processes. On idle cores this part runs alone: it
    counts fully in the sweep's wall.
    """
    import statistics

    import vibroimpact as vi

    walls, cpus = [], []
    for _ in range(rounds):
        last = [0.0, 0.0]

        def seen(done, total, last=last):
            if done == total:
                last[:] = [time.perf_counter(), time.thread_time()]

        vi.sweep(model, param, values, workers=workers, settings=settings, progress=seen)
        walls.append(time.perf_counter() - last[0])
        cpus.append(time.thread_time() - last[1])
        join_workers()
    return statistics.median(walls), statistics.median(cpus)


def ceiling(models, settings, workers: int) -> dict | None:
    """One pair of the hardware's ceiling: the points by one process alone, then by ``workers``.

    Each process is forked from this one (the kernels loaded, as a pool's workers are) and
    computes every point of ``models`` with ``compute_point``, one after the other: no pool, no
    pickling, no sweep machinery, the same work in each. First one such process alone, then
    ``workers`` of them at once. Returns the wall and CPU seconds of the one alone and the mean
    wall and CPU seconds of those at once (None where os.fork is missing). On idle cores the
    wall ratio is the most that ``workers`` processes computing at once can give: the ceiling
    of the parallel efficiency on this machine.
    """
    import json

    if not hasattr(os, "fork"):
        return None
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep.point import compute_point

    def together(n: int) -> list[tuple[float, float]]:
        read, write = os.pipe()
        pids = []
        for _ in range(n):
            pid = os.fork()
            if pid == 0:  # the child: the points, then its times through the pipe
                try:
                    os.close(read)
                    a, c = time.perf_counter(), time.process_time()
                    for i, m in enumerate(models):
                        compute_point(i, m, settings, DEFAULT_OPTIONS)
                    line = json.dumps([time.perf_counter() - a, time.process_time() - c])
                    os.write(write, (line + "\n").encode())
                finally:
                    os._exit(0)
            pids.append(pid)
        os.close(write)
        with os.fdopen(read) as fh:
            lines = fh.read().splitlines()
        for pid in pids:
            os.waitpid(pid, 0)
        return [tuple(json.loads(x)) for x in lines]

    alone = together(1)[0]
    both = together(workers)
    return dict(
        alone_wall_s=alone[0],
        alone_cpu_s=alone[1],
        together_wall_s=sum(w for w, _ in both) / len(both),
        together_cpu_s=sum(c for _, c in both) / len(both),
    )


#: Points per block of :func:`machine_blocks`, and the pairs of blocks it times.
BLOCK_POINTS, BLOCK_PAIRS = 10, 40


def machine_blocks(models, settings, workers: int, points=BLOCK_POINTS, pairs=BLOCK_PAIRS):
    """The machine's part in short blocks: the same points, one process alone against all at once.

    ``workers`` processes are forked from this one (the kernels loaded, as a pool's workers)
    and kept for the whole measurement; each computes every block once first (its copy-on-write
    faults, its memory), untimed. Then ``pairs`` pairs of blocks of ``points`` consecutive
    points (~65 ms each on this machine): the block by one of them alone (the one alternating)
    and by all of them at once, the order alternating too. Each block's CPU per point alone
    over at once is a ratio of the same work ~0.1 s apart, so the host's drift (the speed of a
    VM's vCPUs moves by tens of percent over seconds) mostly cancels, where the ceiling's and
    the bound's passes of 100 points are seconds apart. It sees what acts within a block
    (shared caches, memory bandwidth, a shared physical core), not what the host changes more
    slowly when both vCPUs stay busy (at idle here: ~98 % in blocks against ~84-92 % in the
    passes). Returns the median and quartiles of the
    ratios (CPU and wall), the others' CPU during the blocks (:class:`Others`) and the median
    of the quiet pairs (< :data:`QUIET_CORES` both); None where os.fork is missing.
    """
    import json
    import statistics

    if not hasattr(os, "fork") or len(models) < points:
        return None
    from vibroimpact.sweep import DEFAULT_OPTIONS
    from vibroimpact.sweep.point import compute_point

    kids = []
    try:
        for _ in range(workers):
            to_kid, from_parent = os.pipe()
            to_parent, from_kid = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: a block for each start it reads, its CPU and wall back
                try:
                    os.close(from_parent)
                    os.close(to_parent)
                    for _, order, answer in kids:  # the earlier children's ends: not ours
                        order.close()
                        answer.close()
                    with os.fdopen(to_kid) as orders:
                        for line in orders:
                            start = int(line)
                            a, c = time.perf_counter(), time.process_time()
                            for i, m in enumerate(models[start : start + points]):
                                compute_point(start + i, m, settings, DEFAULT_OPTIONS)
                            out = json.dumps([time.process_time() - c, time.perf_counter() - a])
                            os.write(from_kid, (out + "\n").encode())
                finally:
                    os._exit(0)
            os.close(to_kid)
            os.close(from_kid)
            kids.append((pid, os.fdopen(from_parent, "w"), os.fdopen(to_parent)))

        def block(which, start):
            others = Others()
            for _, order, _ in which:
                order.write(f"{start}\n")
                order.flush()
            got = [json.loads(answer.readline()) for _, _, answer in which]
            return got, others.cores(unjoined=sum(cpu for cpu, _ in got))

        starts = list(range(0, len(models) - points + 1, points))
        for start in starts:  # untimed: every block once in every process
            block(kids, start)
        cpu, wall, foreign = [], [], []
        for r in range(pairs):
            start = starts[r % len(starts)]
            got = {}
            for kind in ("alone", "together") if r % 2 == 0 else ("together", "alone"):
                got[kind] = block([kids[r % workers]] if kind == "alone" else kids, start)
            (alone,), f_alone = got["alone"]
            together, f_together = got["together"]
            cpu.append(alone[0] / statistics.mean(x[0] for x in together))
            wall.append(alone[1] / statistics.mean(x[1] for x in together))
            foreign.append(max(f_alone, f_together))
    except (OSError, ValueError):
        return None
    finally:
        for _, order, _ in kids:  # every child reads its end of file, then exits
            with contextlib.suppress(OSError):
                order.close()
        for pid, _, answer in kids:
            answer.close()
            os.waitpid(pid, 0)
    quiet = [c for c, f in zip(cpu, foreign, strict=True) if f < QUIET_CORES]
    return dict(
        points=points,
        pairs=pairs,
        cpu=statistics.median(cpu),
        cpu_quartiles=[float(q) for q in np.percentile(cpu, [25, 75])],
        wall=statistics.median(wall),
        foreign=statistics.median(foreign),
        quiet_pairs=len(quiet),
        quiet_cpu=statistics.median(quiet) if quiet else None,
    )


_MACHINE_CHILD = r"""
import json, resource, sys, time
import numpy as np
import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
from vibroimpact.sweep.point import compute_point

spec = json.loads(sys.argv[1])
model = vi.preset(spec["preset"])
settings = SweepSettings(**spec["settings"])
models = [model.replace(**{spec["param"]: v}) for v in spec["values"]]
for i, m in enumerate(models[::10]):  # warm: the kernels loaded, not timed
    compute_point(i, m, settings, DEFAULT_OPTIONS)
print("ready", flush=True)
for line in sys.stdin:
    if line.strip() != "go":
        break
    r0 = resource.getrusage(resource.RUSAGE_SELF)
    a, c = time.perf_counter(), time.process_time()
    for i, m in enumerate(models):
        compute_point(i, m, settings, DEFAULT_OPTIONS)
    wall, cpu = time.perf_counter() - a, time.process_time() - c
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0.ru_minflt
    print(json.dumps([wall, cpu, faults]), flush=True)
"""


def machine_bound(preset, param, values, settings, workers, repeat) -> dict | None:
    """The machine's bound: ``workers`` independent serial processes at once against one alone.

    ``workers`` Python processes are started (subprocess: not forked from this one, so no
    page shared with a parent, no pool, no pickling, no sweep machinery), each loads the
    kernels on a tenth of the points (not timed) and then, when told, computes every point of
    ``values`` with ``compute_point``, one after the other. In each of ``repeat`` rounds one of
    them computes alone and all of them compute at once, the order alternating. Returns the
    median CPU per point alone over at once (the share of a point's CPU that two computing at
    once cost each other: shared host cores, caches, memory bandwidth; a sweep on ``workers``
    processes cannot do better on CPU), the same for the wall, each round's ratios and the
    minor page faults per point (None without ``subprocess`` support or where a child fails).
    """
    import json
    import statistics
    import subprocess
    import sys

    keep = ("transient_periods", "periods_kept", "keep", "x0")
    spec = dict(
        preset=preset,
        param=param,
        values=[float(v) for v in values],
        settings={k: getattr(settings, k) for k in keep},
    )
    spec["settings"]["x0"] = None if settings.x0 is None else list(settings.x0)
    try:
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", _MACHINE_CHILD, json.dumps(spec)],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            for _ in range(workers)
        ]
    except OSError:
        return None
    try:
        if any(p.stdout.readline().strip() != "ready" for p in procs):
            return None

        def run(ps):
            for p in ps:
                p.stdin.write("go\n")
                p.stdin.flush()
            return [json.loads(p.stdout.readline()) for p in ps]

        cpu_runs, wall_runs, faults = [], [], []
        for r in range(max(1, repeat)):
            got = {}
            for kind in ("alone", "together") if r % 2 == 0 else ("together", "alone"):
                got[kind] = run([procs[r % workers]] if kind == "alone" else procs)
            alone, together = got["alone"][0], got["together"]
            cpu_runs.append(alone[1] / statistics.mean(x[1] for x in together))
            wall_runs.append(alone[0] / statistics.mean(x[0] for x in together))
            faults.append((alone[2], statistics.mean(x[2] for x in together)))
    except (OSError, ValueError):
        return None
    finally:
        for p in procs:
            with __import__("contextlib").suppress(OSError):
                p.stdin.write("stop\n")
                p.stdin.flush()
            p.wait()
    n = len(spec["values"])
    return dict(
        points=n,
        processes=workers,
        cpu=statistics.median(cpu_runs),
        wall=statistics.median(wall_runs),
        cpu_runs=cpu_runs,
        wall_runs=wall_runs,
        faults_per_point=[(a / n, b / n) for a, b in faults],
        load=load_average(),
    )


def balance_bound(times: list[float], workers: int) -> float:
    """Sum of ``times`` over ``workers`` x the makespan of the pool's schedule of them.

    The local backend's chunks (``backends._Chunks``, sized by the times of the chunks finished
    before), in order: each worker first gets one chunk, then each is kept at ``backends.AHEAD``
    chunks, topped up when it finishes one: the efficiency the point times and the chunking
    allow without any overhead.
    """
    from vibroimpact.sweep.backends import AHEAD, _Chunks

    chunks = _Chunks(list(range(len(times))), workers)
    clock = [0.0] * workers
    held: list[list[list[int]]] = [[] for _ in range(workers)]

    def top_up(j: int, ahead: int) -> None:
        while len(held[j]) < ahead:
            chunk = next(chunks, None)
            if chunk is None:
                return
            held[j].append(chunk)

    for ahead in (1, AHEAD):
        for j in range(workers):
            top_up(j, ahead)
    while any(held):
        j = min(
            (j for j in range(workers) if held[j]),
            key=lambda j: clock[j] + sum(times[i] for i in held[j][0]),
        )
        chunk = held[j].pop(0)
        spent = sum(times[i] for i in chunk)
        clock[j] += spent
        chunks.observe(len(chunk), spent)
        top_up(j, AHEAD)
    return sum(times) / (workers * max(clock))


if __name__ == "__main__":
    main()
