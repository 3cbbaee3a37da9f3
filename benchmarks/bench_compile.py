"""The first run's compile: a cold start with and without the split compile.

Usage: ``PYTHONPATH=src python benchmarks/bench_compile.py [REPS] [METHOD ...]``.

Each repetition starts, for each method in turn (interleaved, so that both see the same
load), a fresh process with an empty ``NUMBA_CACHE_DIR`` that runs
``vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0)`` and reports the time from its start
to the end of that call (the imports included). Methods: ``serial`` (one process, numba's own
order: ``VIBROIMPACT_COMPILE_WORKERS=1``) and ``split`` (:mod:`vibroimpact.engine.precompile`,
two processes); ``KEY=VALUE`` after a method's name (``serial:NUMBA_OPT=2``) adds an
environment variable. Printed: the machine, the load before and after, each run's wall and CPU
seconds (the process and its children), and the medians with the ratio to the first method.
On a loaded machine the absolute times are a multiple of the idle ones: compare the ratios.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import tempfile

CODE = (
    "import time, resource as r; t0 = time.perf_counter(); import vibroimpact as vi; "
    "tr = vi.simulate(vi.preset('paper-1dof', q=-0.01), 150.0); "
    "s, c = r.getrusage(r.RUSAGE_SELF), r.getrusage(r.RUSAGE_CHILDREN); "
    "print(time.perf_counter() - t0, tr.info.get('engine'), len(tr.impacts), "
    "s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime)"
)

METHODS = {
    "serial": {"VIBROIMPACT_COMPILE_WORKERS": "1"},
    "split": {"VIBROIMPACT_COMPILE_WORKERS": "2"},
}


def machine() -> str:
    """The CPU model, the cores this process may use and the Python/numba versions."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    import numba

    return f"{model}, {cores} cores, Python {platform.python_version()}, numba {numba.__version__}"


def environment(method: str) -> dict:
    """The environment of a cold start by ``method`` (``name[:KEY=VALUE...]``)."""
    name, *extra = method.split(":")
    env = dict(os.environ, **METHODS[name])
    for kv in extra:
        key, value = kv.split("=", 1)
        env[key] = value
    return env


def cold_start(method: str, keep: str | None = None) -> tuple[float, float, float, str]:
    """One cold start: (seconds to the end of the run, CPU seconds of the process and of its
    compile child, the run's engine). ``keep``: a directory for the cache, kept."""
    with tempfile.TemporaryDirectory() as tmp:
        env = environment(method)
        env["NUMBA_CACHE_DIR"] = keep or tmp
        out = subprocess.run(
            [sys.executable, "-c", CODE], env=env, capture_output=True, text=True, check=True
        )
    seconds, engine, _, own, child = out.stdout.split()
    return float(seconds), float(own), float(child), engine


def main(argv: list[str]) -> None:
    """Run the interleaved cold starts and print the table."""
    reps = int(argv[1]) if len(argv) > 1 else 3
    methods = argv[2:] or ["serial", "split"]
    print("machine:", machine())
    print("load before: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    wall: dict[str, list[float]] = {m: [] for m in methods}
    cpu: dict[str, list[float]] = {m: [] for m in methods}
    for rep in range(reps):
        for m in methods:
            keep = None
            if os.environ.get("BENCH_COMPILE_KEEP"):
                keep = os.path.join(os.environ["BENCH_COMPILE_KEEP"], f"{m}-{rep}")
            t, own, child, engine = cold_start(m, keep)
            wall[m].append(t)
            cpu[m].append(own)
            load = os.getloadavg()[0]
            print(
                f"rep {rep + 1} {m:<28} {t:6.1f} s wall, cpu {own:5.1f} s + child {child:5.1f} s,"
                f" engine={engine}, load {load:.1f}"
            )
            sys.stdout.flush()
    print("load after: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    base = statistics.median(wall[methods[0]])
    for m in methods:
        w = statistics.median(wall[m])
        print(
            f"{m:<24} median {w:7.1f} s wall ({w / base:.2f} x {methods[0]}), "
            f"cpu of the process {statistics.median(cpu[m]):6.1f} s"
        )


if __name__ == "__main__":
    main(sys.argv)
