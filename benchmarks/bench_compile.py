"""The first run's compile: a cold start with and without the split compile.

Usage: ``PYTHONPATH=src python benchmarks/bench_compile.py [REPS] [METHOD ...]``, or
``PYTHONPATH=src python benchmarks/bench_compile.py --profile [1dof|2dof|general]`` for the
per-function table (:func:`profile`).

Each repetition starts, for each method in turn (interleaved, so that both see the same
load), a fresh process with an empty ``NUMBA_CACHE_DIR`` that runs
``vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0)`` and reports the time from its start
to the end of that call (the imports included). Methods: ``serial`` (one process, numba's own
order: ``VIBROIMPACT_COMPILE_WORKERS=1``) and ``split`` (:mod:`vibroimpact.engine.precompile`,
two processes); ``KEY=VALUE`` after a method's name (``serial:NUMBA_OPT=2``) adds an
environment variable; ``BENCH_COMPILE_CASE=2dof`` (``paper-2dof``, q = -0.05, 200 s) or
``general`` (examples/paper_1dof.toml as a general model, 150 s) runs another first call.
Printed: the machine, the load before and after, each run's wall and CPU
seconds (the process and its children), and the medians with the ratio to the first method.
On a loaded machine the absolute times are a multiple of the idle ones: compare the ratios.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

CODE = (
    "import os, time, resource as r; t0 = time.perf_counter(); import vibroimpact as vi; "
    "case = os.environ.get('BENCH_COMPILE_CASE', '1dof'); "
    "from vibroimpact.models.general import load_general_model as load; "
    "m, te = {'1dof': (lambda: vi.preset('paper-1dof', q=-0.01), 150.0), "
    "'2dof': (lambda: vi.preset('paper-2dof', q=-0.05), 200.0), "
    "'general': (lambda: load('examples/paper_1dof.toml'), 150.0)}[case]; "
    "tr = vi.simulate(m(), te); "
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
        env["VIBROIMPACT_CACHE_DIR"] = os.path.join(keep or tmp, "vi")  # the model code too
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        out = subprocess.run(
            [sys.executable, "-c", CODE],
            env=env, capture_output=True, text=True, check=True, cwd=root,
        )  # fmt: skip
    seconds, engine, _, own, child = out.stdout.split()
    return float(seconds), float(own), float(child), engine


#: The per-function compile profile, run in a fresh process with an empty cache and one
#: worker: numba's compile events give each dispatcher's compile time without its callees'
#: (own), and timers around numba's lowering and code library methods split it into numba's
#: lowering to LLVM IR (in Python), LLVM's function passes, module passes, machine code and
#: the cache write; the rest is numba's front end (bytecode, type inference, inlining). The
#: times are the process's CPU seconds (``time.process_time``), which a loaded machine
#: inflates far less than wall times.
PROFILE = r"""
import json, sys, time
from collections import defaultdict
t00 = time.perf_counter()
clock = time.process_time
from numba.core import caching, codegen, event as ev, lowering
stack, rows = [], {}
def wrap(cls, meth, label):
    orig = getattr(cls, meth)
    def timed(self, *a, **k):
        t = clock()
        try:
            return orig(self, *a, **k)
        finally:
            if stack:
                stack[-1][3][label] += clock() - t
    setattr(cls, meth, timed)
wrap(lowering.Lower, "lower", "lower")
wrap(codegen.CPUCodeLibrary, "_optimize_functions", "fpm")
wrap(codegen.CPUCodeLibrary, "_optimize_final_module", "mpm")
wrap(codegen.JITCodeLibrary, "_finalize_specific", "obj")
wrap(caching.Cache, "save_overload", "save")
class Timer(ev.Listener):
    def on_start(self, e):
        stack.append([e.data["dispatcher"], clock(), 0.0, defaultdict(float)])
    def on_end(self, e):
        d, st, inner, ph = stack.pop()
        took = clock() - st
        key = d.py_func.__module__.split(".")[-1] + "." + d.py_func.__name__
        n = 0
        while key + (f"#{n}" if n else "") in rows:
            n += 1
        rows[key + (f"#{n}" if n else "")] = dict(own=took - inner, **ph)
        if stack:
            stack[-1][2] += took
import vibroimpact as vi
imported = time.perf_counter() - t00
with ev.install_listener("numba:compile", Timer()):
    t0, c0 = time.perf_counter(), clock()
    if sys.argv[1] == "general":
        from vibroimpact.models.general import load_general_model
        vi.simulate(load_general_model(sys.argv[2]), 1.0, engine="compiled")
    elif sys.argv[1] == "2dof":
        vi.simulate(vi.preset("paper-2dof", q=-0.05), 200.0, engine="compiled")
    else:
        vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0, engine="compiled")
call, cpu = time.perf_counter() - t0, clock() - c0
print(json.dumps(dict(imported=imported, call=call, cpu=cpu, rows=rows)))
"""


def profile(case: str = "1dof", top: int = 24) -> None:
    """Print the per-function compile table of ``case`` from an empty cache (one process)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    args = [os.path.join(root, "examples", "paper_1dof.toml")] if case == "general" else []
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, VIBROIMPACT_COMPILE_WORKERS="1", NUMBA_CACHE_DIR=tmp)
        env["VIBROIMPACT_CACHE_DIR"] = os.path.join(tmp, "vi")
        out = subprocess.run(
            [sys.executable, "-c", PROFILE, case, *args],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    data = json.loads(out.stdout.strip().splitlines()[-1])
    print("machine:", machine(), " load after: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    print(
        f"case {case}: import {data['imported']:.1f} s, first call {data['call']:.1f} s wall,"
        f" {data['cpu']:.1f} s CPU (the table's seconds: CPU)"
    )
    cols = ("lower", "fpm", "mpm", "obj", "save")
    print("| function | own s | numba front end | numba lowering | LLVM function passes "
          "| LLVM module passes | machine code | cache write |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    items = sorted(data["rows"].items(), key=lambda kv: -kv[1]["own"])

    def line(name: str, r: dict) -> str:
        front = r["own"] - sum(r.get(c, 0.0) for c in cols)
        rest = " | ".join(f"{r.get(c, 0.0):.2f}" for c in cols)
        return f"| {name} | {r['own']:.2f} | {front:.2f} | {rest} |"

    for name, r in items[:top]:
        print(line(name, r))
    for label, part in ((f"{len(items[top:])} others", items[top:]), ("**total**", items)):
        print(line(label, {c: sum(r.get(c, 0.0) for _, r in part) for c in ("own", *cols)}))


def main(argv: list[str]) -> None:
    """Run the interleaved cold starts and print the table."""
    if argv[1:2] == ["--profile"]:
        profile(argv[2] if len(argv) > 2 else "1dof")
        return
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
