"""The general-model engine's compile and run times (issue 12), run by hand.

    PYTHONPATH=src python benchmarks/bench_general.py [--repeat N]

prints a Markdown block with

* the compile time of a new model's functions from an empty cache (engine/usercode.py: the
  generated module's three cfuncs), in a fresh process each time (target <= 10 s),
* the general kernel's own compile time from an empty numba cache (engine/_general_kernels.py,
  once for all models), in a fresh process,
* the run time of the paper's two models written as general models (examples/*.toml) against
  the built-in models, same process, interleaved, medians (target: within 1.5x),
  over the benchmark cases of benchmarks/run_all.py (1-DOF q = -0.01 over 150 s, 2-DOF
  q = -0.05 over 200 s).

Nothing is written; copy the block into docs/general-engine-performance.md.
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
import json, time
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timed runs per case")
    parser.add_argument("--compiles", type=int, default=3, help="fresh processes per compile")
    args = parser.parse_args()
    mc = model_compile_times(args.compiles)
    kc = kernel_compile_time()
    runs = run_times(args.repeat)
    print("| what | time | target |")
    print("|---|---|---|")
    print(
        f"| a new model's functions from an empty cache (median of {len(mc)} processes) "
        f"| {np.median(mc):.2f} s (min {min(mc):.2f}, max {max(mc):.2f}) | <= 10 s |"
    )
    print(f"| the general kernel's own compile (empty numba cache, once for all models) "
          f"| {kc:.1f} s | once |")  # fmt: skip
    print()
    print("| case | general (TOML) | built-in | ratio | impacts | max impact-time difference |")
    print("|---|---|---|---|---|---|")
    for label, tg, tb, n, err in runs:
        row = f"{tg * 1e3:.1f} ms | {tb * 1e3:.1f} ms | {tg / tb:.2f}x | {n} | {err:.1e} s"
        print(f"| {label} | {row} |")
    print(f"\n(medians of {args.repeat} interleaved runs each, same process; compiled engines)")


if __name__ == "__main__":
    main()
