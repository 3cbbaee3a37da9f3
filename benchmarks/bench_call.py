"""The fixed cost of one ``vi.simulate`` call: everything around the compiled kernel.

For each case (the 1-DOF and 2-DOF paper presets, and the general model
``examples/duffing_impact_delay.toml``) and each run length (0.5 s, 5 s and the full run:
150 s, 200 s, 100 s), the kernel's arguments are captured from one ``vi.simulate`` call (as
``benchmarks/bench_kernel.py`` does) and then, in interleaved rounds, the whole call and the
kernel alone on those arguments are timed with ``time.process_time``; the medians over the
rounds are printed, and **wrapper = simulate - kernel** (argument building, validation, the
Trajectory). **alone**: the same call with the kernel replaced by a function returning its
captured result, the wrapper measured directly (without the noise of a difference; the
kernel's own allocation of its result is then not counted).

Two kinds of call are timed:

* **same**: the same model object every call (a study that reruns one model: caches hit);
* **new**: a model with another parameter value every call (a sweep's points: the model's
  system and tables are built afresh), ``q`` (built-in) or ``u`` (general) scaled by
  1 + 1e-12 k, so the runs are the same up to rounding.

``--after-lsoda``: run_all's regime instead of a tight loop. Before every timed call one
solve_ivp LSODA run of the case (``run_all.run_scipy`` on ``run_all.plain_problem``, rtol
1e-9, as run_all interleaves them), so each call starts with the caches, TLBs and branch
predictors another program's work left: the wrapper costs some three times its tight-loop
time there (``alone`` ~250-300 us against ~90 us on the 2-DOF run, 2 cores, load 4-5).
Each round then times one call of each kind (``--calls`` is ignored); the general case has
no LSODA twin there and is skipped.

Usage: ``PYTHONPATH=src python benchmarks/bench_call.py [--rounds N] [--calls N]
[--cases 1dof,2dof,general] [--after-lsoda] [--profile]``. ``--profile`` adds cProfile's top
entries (by own time) of 200 calls of each case's short run. Prints the load average: on a
shared machine compare versions interleaved in one session, not across sessions.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys
import time
import warnings
from pathlib import Path

import vibroimpact as vi
from vibroimpact.engine import _general_kernels as GK
from vibroimpact.engine import _kernels as K
from vibroimpact.engine.options import SolverOptions

ROOT = Path(__file__).resolve().parent.parent
OPTIONS = SolverOptions(rtol=1e-8, atol=1e-11)


def _general_model(u: float | None = None):
    from vibroimpact.models.general import load_general_model

    model = load_general_model(ROOT / "examples" / "duffing_impact_delay.toml")
    return model if u is None else model.replace(u=u)


#: case -> (builder of the model with a scale factor on one parameter, full run's t_end)
CASES = {
    "1dof": (lambda f=1.0: vi.preset("paper-1dof", q=-0.01 * f), 150.0),
    "2dof": (lambda f=1.0: vi.preset("paper-2dof", q=-0.05 * f), 200.0),
    "general": (lambda f=1.0: _general_model(-0.1 * f), 100.0),
}


def _kernel_module(case: str):
    return GK if case == "general" else K


def captured_kernel(case: str, model, t_end: float):
    """The kernel alone on the arguments ``simulate`` passed it, and the result it returned."""
    mod = _kernel_module(case)
    seen = []
    original = mod.run

    def capture(*args):
        seen.append(args)
        return original(*args)

    mod.run = capture
    try:
        vi.simulate(model, t_end, options=OPTIONS)
    finally:
        mod.run = original
    args = seen[0]

    def kernel():
        with warnings.catch_warnings():  # as simulate_general: numba's notice on cfuncs
            warnings.filterwarnings("ignore", message="First-class function type")
            return original(*args)

    return kernel, kernel()


def stubbed(case: str, result, fn, calls: int) -> float:
    """Seconds per call of ``fn`` with the kernel replaced by a function returning ``result``."""
    mod = _kernel_module(case)
    original = mod.run
    mod.run = lambda *args: result
    try:
        return _per_call(fn, calls)
    finally:
        mod.run = original


#: a function run before every timed call (``--after-lsoda``: a LSODA run), or None
_BEFORE: list = [None]


def _per_call(fn, calls: int) -> float:
    before = _BEFORE[0]
    if before is not None:  # one call after the other program's work, timed alone
        total = 0.0
        for _ in range(calls):
            before()
            t = time.perf_counter()
            fn()
            total += time.perf_counter() - t
        return total / calls
    t = time.process_time()
    for _ in range(calls):
        fn()
    return (time.process_time() - t) / calls


def _lsoda(model, t_end: float):
    """One solve_ivp LSODA run of ``model`` as run_all times it (its Python-heavy work)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run_all import plain_problem, run_scipy

    prob = plain_problem(model)
    return lambda: run_scipy(prob, t_end, 1e-9, "LSODA")


def measure(case: str, t_end: float, rounds: int, calls: int) -> dict:
    """Medians (ms per call) of simulate (same and new model), the kernel and their differences."""
    build, _ = CASES[case]
    model = build()
    kernel, result = captured_kernel(case, model, t_end)
    fresh = iter([build(1.0 + 1e-12 * (i + 1)) for i in range(rounds * calls + calls)])

    def same():
        vi.simulate(model, t_end, options=OPTIONS)

    def new():
        vi.simulate(next(fresh), t_end, options=OPTIONS)

    for f in (same, kernel, new):  # load, warm
        f()
    if _BEFORE[0] is not None:
        calls = 1
        _BEFORE[0] = _lsoda(model, CASES[case][1])
    ts, tk, tn, tw = [], [], [], []
    for _ in range(rounds):  # interleaved, so a slow spell of the machine hits all four
        ts.append(_per_call(same, calls))
        tk.append(_per_call(kernel, calls))
        tn.append(_per_call(new, calls))
        tw.append(stubbed(case, result, same, calls if _BEFORE[0] is not None else 10 * calls))
    sim, ker, sim_new, alone = (1e3 * statistics.median(x) for x in (ts, tk, tn, tw))
    return dict(
        case=case,
        t_end=t_end,
        simulate_ms=sim,
        kernel_ms=ker,
        wrapper_ms=sim - ker,
        simulate_new_ms=sim_new,
        wrapper_new_ms=sim_new - ker,
        wrapper_alone_ms=alone,
    )


def profile(case: str, t_end: float, calls: int = 200, top: int = 25) -> str:
    """cProfile's top entries (own time) of ``calls`` calls of the case's run of ``t_end``."""
    model = CASES[case][0]()
    vi.simulate(model, t_end, options=OPTIONS)
    pr = cProfile.Profile()
    pr.enable()
    for _ in range(calls):
        vi.simulate(model, t_end, options=OPTIONS)
    pr.disable()
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(top)
    return s.getvalue()


def main(argv: list[str]) -> None:
    """Print the fixed cost of a call for the cases and run lengths asked for."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--calls", type=int, default=20, help="calls a round (short runs)")
    ap.add_argument("--cases", default="1dof,2dof,general")
    ap.add_argument("--lengths", default="0.5,5,full")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--after-lsoda", action="store_true", help="run_all's regime (docstring)")
    a = ap.parse_args(argv)
    if a.after_lsoda:
        _BEFORE[0] = True  # the case's LSODA run is set up by measure()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (start)")
    print(
        f"{'case':8s} {'t_end':>6s} {'simulate':>9s} {'kernel':>9s} {'wrapper':>9s} "
        f"{'sim(new)':>9s} {'wrap(new)':>9s} {'alone':>9s}   [ms, medians of {a.rounds} rounds]"
    )
    for case in a.cases.split(","):
        if a.after_lsoda and case == "general":
            continue
        full = CASES[case][1]
        for length in a.lengths.split(","):
            t_end = full if length == "full" else float(length)
            calls = max(1, a.calls if t_end <= 5 else a.calls // 10)
            m = measure(case, t_end, a.rounds, calls)
            print(
                f"{case:8s} {t_end:6g} {m['simulate_ms']:9.4f} {m['kernel_ms']:9.4f} "
                f"{m['wrapper_ms']:9.4f} {m['simulate_new_ms']:9.4f} {m['wrapper_new_ms']:9.4f} "
                f"{m['wrapper_alone_ms']:9.4f}"
            )
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (end)")
    if a.profile:
        for case in a.cases.split(","):
            print(f"--- cProfile, 200 calls of {case}, t_end = 0.5 (own time) ---")
            print(profile(case, 0.5))


if __name__ == "__main__":
    main(sys.argv[1:])
