"""The general-model engine's compile and run times (issue 12), by hand or from run_all.py.

    PYTHONPATH=src python benchmarks/bench_general.py [--repeat N] [--json PATH]
    PYTHONPATH=src python benchmarks/bench_general.py --markdown PATH   (the block of a JSON)

prints a Markdown block (:func:`general_section`; benchmarks/run_all.py appends it to
docs/performance.md as the section "General models") with

* the compile time of a new model's functions from an empty cache (engine/usercode.py: the
  generated module's three cfuncs), in a fresh process each time (target <= 10 s),
* the general kernel's own compile time from an empty numba cache (engine/_general_kernels.py,
  once for all models), in a fresh process,
* the run time of the paper's two models written as general models (examples/*.toml) against
  the built-in models, same process, interleaved, medians (target: within 1.5x),
  over the benchmark cases of benchmarks/run_all.py (1-DOF q = -0.01 over 150 s, 2-DOF
  q = -0.05 over 200 s).

``--json PATH`` also writes the measurements (what :func:`general_section` reads).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

MODEL_COMPILE = """
import json, sys, time
from vibroimpact.models.general import GeneralModel
from vibroimpact.engine.usercode import compile_model
# a model whose source is new to any cache: its parameters' names carry a fresh tag
tag = sys.argv[1]
m = GeneralModel.from_dict({
    "model": {"type": "general", "states": ["x", "v"],
              "parameters": {f"c{tag}": 0.02, f"k{tag}": 8.0, "s": 0.01, "R": 0.65},
              "delays": {"T": "2.2"},
              "rhs": {"x": "v",
                      "v": f"-c{tag}*v - k{tag}*x + 0.01*cos(2.8*t) - 0.01*(v - v(t - T))"},
              "events": [{"name": "hit", "surface": "x - s", "direction": 1,
                          "jump": {"v": "-R*v"},
                          "impact": {"position": "x", "velocity": "v", "stop": "s"}}]},
    "initial": {"state": {"x": 0.0, "v": 0.0}}})
t = time.perf_counter()
code = compile_model(m)
print(json.dumps({"seconds": time.perf_counter() - t}))
"""

KERNEL_COMPILE = """
import json, sys, time
import vibroimpact as vi
from vibroimpact.models.general import load_general_model
from vibroimpact.engine.general import _user_code
m = load_general_model(sys.argv[1])
_user_code(m)  # the model's functions (cached in VIBROIMPACT_CACHE_DIR) are not timed
t = time.perf_counter()
vi.simulate(m, 1.0, engine="compiled")
print(json.dumps({"seconds": time.perf_counter() - t}))
"""


def _subprocess(code: str, *args: str, env: dict) -> float:
    out = subprocess.run(
        [sys.executable, "-c", "import sys\n" + code, *args],
        env=env, capture_output=True, text=True, timeout=1800, cwd=ROOT,
    )  # fmt: skip
    if out.returncode != 0:
        raise RuntimeError(out.stderr)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["seconds"])


def model_compile_times(repeat: int) -> list[float]:
    """compile_model of a model new to an empty cache, each in a fresh process."""
    times = []
    for i in range(repeat):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, VIBROIMPACT_CACHE_DIR=cache)
            times.append(_subprocess(MODEL_COMPILE, f"b{os.getpid()}x{i}", env=env))
    return times


def kernel_compile_time() -> float:
    """The first general run in a process with an empty numba cache (the kernel's compile)."""
    with tempfile.TemporaryDirectory() as numba_cache, tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=numba_cache, VIBROIMPACT_CACHE_DIR=cache)
        toml = str(ROOT / "examples" / "paper_1dof.toml")
        return _subprocess(KERNEL_COMPILE, toml, env=env)


def run_times(repeat: int) -> list[tuple[str, float, float, int]]:
    """Median run times (general, built-in) of the paper cases, same process, interleaved."""
    import vibroimpact as vi
    from vibroimpact.models.general import load_general_model

    cases = [
        ("1-DOF, q = -0.01, 150 s", "paper_1dof.toml", "paper-1dof", {"q": -0.01}, 150.0),
        ("2-DOF, q = -0.05, 200 s", "paper_2dof.toml", "paper-2dof", {"q": -0.05}, 200.0),
    ]
    out = []
    for label, toml, preset, params, t_end in cases:
        general = load_general_model(ROOT / "examples" / toml)
        built_in = vi.preset(preset, **params)
        vi.simulate(general, t_end, engine="compiled")  # compile / load outside the timing
        vi.simulate(built_in, t_end, engine="compiled")
        tg, tb = [], []
        for _ in range(repeat):
            t = time.perf_counter()
            a = vi.simulate(general, t_end, engine="compiled")
            tg.append(time.perf_counter() - t)
            t = time.perf_counter()
            b = vi.simulate(built_in, t_end, engine="compiled")
            tb.append(time.perf_counter() - t)
        assert len(a.impacts) == len(b.impacts)
        err = float(np.max(np.abs(a.impacts.t - b.impacts.t)))
        out.append((label, float(np.median(tg)), float(np.median(tb)), len(a.impacts), err))
    return out


def measure(repeat: int, compiles: int, kernel: bool = True) -> dict:
    """All the measurements, as a JSON-able dict (``kernel`` False: no kernel compile)."""
    load_start = os.getloadavg()
    mc = model_compile_times(compiles)
    kc = kernel_compile_time() if kernel else None
    runs = run_times(repeat)
    return {
        "model_compile_s": mc,
        "kernel_compile_s": kc,
        "repeat": repeat,
        "runs": [
            {"case": c, "general_s": g, "builtin_s": b, "ratio": g / b, "impacts": n, "max_dt_s": e}
            for c, g, b, n, e in runs
        ],  # fmt: skip
        "load_average": [list(load_start), list(os.getloadavg())],
        "cpus": os.cpu_count(),
        "python": sys.version.split()[0],
        "command": "python benchmarks/bench_general.py",
    }


def general_section(data: dict) -> list[str]:
    """The Markdown lines of the measurements ``data`` (:func:`measure`)."""
    mc = data["model_compile_s"]
    kc = data["kernel_compile_s"]
    la = data["load_average"]
    L = ["", "## General models", ""]
    A = L.append
    A(
        f"`{data['command']}` (run by this command; the full account: "
        "docs/general-engine-performance.md): a user's model (`vibroimpact.GeneralModel`, "
        "issue 12) compiles its own functions once (three numba cfuncs, cached in the user's "
        "cache directory) and runs in the general kernel, compiled once for all models. The "
        "paper's two models written as general models (`examples/paper_1dof.toml`, "
        "`examples/paper_2dof.toml`) against the built-in models, same process, interleaved, "
        f"medians of {data['repeat']} runs each, `vi.simulate` end to end; load average "
        f"{la[0][0]:.1f} at the start, {la[1][0]:.1f} at the end ({data['cpus']} cores)."
    )
    A("")
    A("| what | time | target |")
    A("|---|---|---|")
    A(
        f"| a new model's functions from an empty cache (median of {len(mc)} fresh processes) "
        f"| {np.median(mc):.2f} s (min {min(mc):.2f}, max {max(mc):.2f}) | <= 10 s: "
        f"{'met' if np.median(mc) <= 10 else '**not met**'} |"
    )
    if kc is not None:
        A(
            "| the general kernel's own compile (empty numba cache; once per machine, for all "
            f"models) | {kc:.0f} s | once |"
        )
    A("")
    A("| case | general model (TOML) | built-in model | ratio | impacts | max impact-time "
      "difference |")  # fmt: skip
    A("|---|---|---|---|---|---|")
    for r in data["runs"]:
        A(
            f"| {r['case']} | {r['general_s'] * 1e3:.1f} ms | {r['builtin_s'] * 1e3:.1f} ms | "
            f"{r['ratio']:.2f}x | {r['impacts']} | {r['max_dt_s']:.1e} s |"
        )
    A("")
    A("Target (issue 12): within 1.5x of the built-in models, impacts to 1e-10 s.")
    return L


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timed runs per case")
    parser.add_argument("--compiles", type=int, default=3, help="fresh processes per compile")
    parser.add_argument("--no-kernel", action="store_true", help="skip the kernel's compile")
    parser.add_argument("--json", type=Path, default=None, help="write the measurements here")
    parser.add_argument("--markdown", type=Path, default=None,
                        help="print the block of an earlier --json file and exit")  # fmt: skip
    args = parser.parse_args()
    if args.markdown is not None:
        data = json.loads(args.markdown.read_text())
    else:
        data = measure(args.repeat, args.compiles, kernel=not args.no_kernel)
        if args.json is not None:
            args.json.write_text(json.dumps(data, indent=2))
    print("\n".join(general_section(data)))


if __name__ == "__main__":
    main()
