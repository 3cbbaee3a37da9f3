"""Speed and accuracy of vibroimpact against its peers: the one command.

    /work/venv/bin/python benchmarks/run_all.py          (from the repository root)

writes

* ``benchmarks/results/<case>.json``  every measured point of every tool,
* ``benchmarks/results/machine.json`` the machine and the versions,
* ``benchmarks/results/general.json`` general models: compile time and speed (bench_general.py),
* ``docs/performance_work_precision.png``  wall time vs max impact-time error (log-log),
* ``docs/performance.md``  the tables, the ratios at impact-time error 1e-9 and the discussion.

Run by hand, never in the test gate (it takes a few minutes). ``--quick`` runs a reduced sweep
into a scratch directory (for checking the script itself; it does not touch docs/).

Cases: the paper's 1-DOF system with q = -0.01 over 150 s and the 2-DOF system with q = -0.05
over 200 s, both from rest with the rest history. Tools: our engine (compiled and Python),
``solve_ivp`` restarted at impacts as a user writes it (benchmarks/competitors/scipy_restart.py,
DOP853 and LSODA), the package's scipy-based test oracle ``reference_simulate``, and JiTCDDE
restarted at impacts (benchmarks/competitors/jitcdde_restart.py), if it is installed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "competitors"))

from scipy_restart import simulate_scipy  # noqa: E402

sys.path.insert(0, str(HERE))
from bench_friction import friction_block  # noqa: E402
from bench_general import general_section  # noqa: E402
from step_budget import budget as step_budget  # noqa: E402
from step_budget import lines as step_budget_lines  # noqa: E402

import vibroimpact as vi  # noqa: E402
from vibroimpact.engine.options import SolverOptions  # noqa: E402
from vibroimpact.engine.reference import reference_simulate  # noqa: E402

TARGET_ERR = 1e-9
#: the "Kernel structure" section of docs/performance.md: hand-measured A/B comparisons of kernel
#: versions, appended to the page as written (a rerun of this script keeps it)
KERNEL_STRUCTURE = HERE / "kernel_structure.md"
ATOL_FACTOR = 1e-3  # atol = 1e-3 rtol for every tool (displacements are ~1e-3 .. 1e-1)
REF_RTOL, REF_ATOL = 1e-13, 1e-16
CROSS_RTOL, CROSS_ATOL = 1e-12, 1e-15

WARM_RUNS = 60

CASES = {
    "1dof": dict(
        preset="paper-1dof",
        q=-0.01,
        t_end=150.0,
        title="1-DOF, q = -0.01, 150 s (paper section 3.2)",
    ),
    "2dof": dict(
        preset="paper-2dof", q=-0.05, t_end=200.0, title="2-DOF, q = -0.05, 200 s (paper section 4)"
    ),
}


# --------------------------------------------------------------------------------------------
# problem in plain arrays (what the competitor scripts take)
def plain_problem(model):
    s = model.system()
    Mi = np.linalg.inv(s.M)
    return dict(
        MC=Mi @ s.C,
        MK=Mi @ s.K,
        MGx=Mi @ s.G_x,
        MGv=Mi @ s.G_v,
        fc=Mi @ s.f_cos,
        fs=Mi @ s.f_sin,
        omega=s.omega,
        T=s.delay,
        stops=[(st.dof, st.position, st.side, st.R) for st in s.stops],
    )


# --------------------------------------------------------------------------------------------
# one run of each tool: returns dict(impacts, x_end, ok, note, extra)
def run_ours(model, t_end, rtol, engine, depth=None, adaptive=None):
    kw = dict(rtol=rtol, atol=rtol * ATOL_FACTOR)
    if depth is not None:
        kw["breakpoint_depth"] = depth
    if adaptive is not None:  # None: the default (adaptive where the engine bounds the windows)
        kw["adaptive_breakpoints"] = adaptive
    tr = vi.simulate(model, t_end, engine=engine, options=SolverOptions(**kw))
    ok = tr.status.ok
    return dict(
        impacts=np.asarray(tr.impacts.t),
        x_end=np.asarray(tr.x(tr.t_end)),
        ok=ok,
        note="" if ok else f"{tr.status.name} at t = {tr.t_end:.6g}",
        extra=dict(
            n_steps=tr.n_steps,
            n_fev=tr.info.get("n_fev"),
            n_rejected=tr.info.get("n_rejected"),
            engine=tr.info.get("engine"),
        ),
    )


def run_scipy(prob, t_end, rtol, method):
    r = simulate_scipy(prob, t_end, method=method, rtol=rtol, atol=rtol * ATOL_FACTOR)
    n = len(prob["fc"])
    return dict(
        impacts=r["impact_times"],
        x_end=r["y_end"][:n],
        ok=True,
        note="",
        extra=dict(n_fev=r["n_fev"], n_calls=r["n_calls"], n_steps=r["n_steps"]),
    )


def run_reference(model, t_end, rtol, atol=None):
    atol = rtol * ATOL_FACTOR if atol is None else atol
    r = reference_simulate(model.system(), t_end, rtol=rtol, atol=atol)
    return dict(
        impacts=np.asarray(r.impact_times),
        x_end=r.evaluate(t_end)[0][0],
        ok=True,
        note="",
        extra={},
    )


def run_jitcdde(dde, prob, t_end, rtol, width):
    import jitcdde_restart

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = jitcdde_restart.simulate_jitcdde(
            dde, prob, t_end, rtol=rtol, atol=rtol * ATOL_FACTOR, width=width
        )
    n = len(prob["fc"])
    msgs = sorted({str(w.message)[:80] for w in caught})
    return dict(
        impacts=r["impact_times"],
        x_end=r["y_end"][:n],
        ok=True,
        note=("warnings: " + "; ".join(msgs)) if msgs else "",
        extra=dict(n_samples=r["n_samples"], n_warnings=len(caught)),
    )


# --------------------------------------------------------------------------------------------
def timed(fn, repeats_fast=5, repeats_slow=3, slow=1.0, very_slow=20.0, repeats_tiny=15):
    """Wall times of repeated runs (15 if a run takes < 0.1 s, 5 if < ``slow`` s, else 3; 1 if
    the first run takes more than ``very_slow`` s) and the result of the first run."""
    t0 = time.perf_counter()
    res = fn()
    times = [time.perf_counter() - t0]
    if times[0] > very_slow:
        n = 1
    elif times[0] < 0.1:
        n = max(repeats_tiny, repeats_fast)
    else:
        n = repeats_fast if times[0] < slow else repeats_slow
    for _ in range(n - 1):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return res, times


#: rounds of the interleaved timing: every cell whose run takes under 1 s is timed once a round
ROUNDS = 9


def timed_interleaved(cells, rounds=ROUNDS, seed=20261217, log=print):
    """Wall times of every (tool, rtol) cell, interleaved over rounds.

    ``cells``: ``(name, rtol, fn)`` with ``fn(rtol)`` one run. A first pass runs every cell once
    (its result is the cell's result; a cell that raises is measured no further, the exception
    is its result) and sorts it by that time: a run under 1 s is timed once in each of
    ``rounds`` rounds (under 0.1 s after one untimed run in the same round, so that the caches
    and the allocator are as the cell itself leaves them, not as the tool before it did); a run
    under 20 s once in the first two rounds beside the first pass's time; a slower one only by
    the first pass. Each round visits the cells in a new shuffled order (fixed seed), so a slow
    stretch of the machine spreads over every tool's cells instead of landing on one tool's
    series, as it did when each tool's series was timed in one block; and the times of one
    round, taken within seconds of each other, can be compared round by round
    (:func:`paired_ratio`).

    Returns ``{(name, rtol): (result or exception, [seconds, ...], per_round)}``; ``per_round``:
    the k-th time is round k's.
    """
    import random

    out, plan = {}, {}
    for name, rt, fn in cells:
        t0 = time.perf_counter()
        try:
            res = fn(rt)
        except Exception as exc:  # noqa: BLE001
            out[name, rt] = (exc, [], False)
            continue
        first = time.perf_counter() - t0
        if first < 0.1:
            plan[name, rt] = ("tiny", [])
        elif first < 1.0:
            plan[name, rt] = ("round", [])
        elif first < 20.0:
            plan[name, rt] = ("slow", [first])
        else:
            plan[name, rt] = ("once", [first])
        kind = plan[name, rt][0]
        out[name, rt] = (res, plan[name, rt][1], kind in ("tiny", "round"))
    fns = {(name, rt): fn for name, rt, fn in cells}
    rng = random.Random(seed)
    for k in range(rounds):
        order = [c for c, (kind, _) in plan.items() if kind != "once"]
        if k >= 2:
            order = [c for c in order if plan[c][0] != "slow"]
        rng.shuffle(order)
        t_round = time.perf_counter()
        for c in order:
            kind, times = plan[c]
            fn, rt = fns[c], c[1]
            if kind == "tiny":
                fn(rt)
            t0 = time.perf_counter()
            fn(rt)
            times.append(time.perf_counter() - t0)
        log(
            f"timing round {k + 1}/{rounds}: {len(order)} cells, "
            f"{time.perf_counter() - t_round:.0f} s"
        )
    return out


def paired_ratio(res, ours, other):
    """The speed-up at the target error computed round by round, or None.

    For each round k of :func:`timed_interleaved`, both series' times at the target error
    (:func:`time_at_target` on that round's times of every setting) and their quotient; the
    median, min and max over the rounds. Defined where every setting of both series was timed
    once a round. A slow stretch of the machine longer than a round slows both series of that
    round alike, so the quotient per round is steadier than the quotient of the medians.
    """
    series = []
    for name in (ours, other):
        rows = [r for r in res[name]["rows"] if r["ok"] and r["err_impact"] is not None]
        if not rows or not all(r.get("per_round") for r in rows):
            return None
        series.append(rows)
    n = min(len(r["times"]) for rows in series for r in rows)
    quotients = []
    for k in range(n):
        t = [
            time_at_target([(r["rtol"], r["times"][k], r["err_impact"]) for r in rows])[0]
            for rows in series
        ]
        if t[0] is None or t[1] is None:
            return None
        quotients.append(t[1] / t[0])
    if not quotients:
        return None
    return dict(
        median=float(np.median(quotients)),
        min=min(quotients),
        max=max(quotients),
        rounds=len(quotients),
    )


def errors(res, ref):
    """Max impact-time error over all impacts and max |x(t_end) error| against ``ref``."""
    ti = res["impacts"]
    n_ref = ref["impacts"].size
    if ti.size == n_ref and n_ref:
        e_imp = float(np.max(np.abs(ti - ref["impacts"])))
    else:
        e_imp = math.nan
    e_x = float(np.max(np.abs(np.asarray(res["x_end"]) - ref["x_end"])))
    return e_imp, e_x


def time_at_target(points, target=TARGET_ERR):
    """Wall time at impact-time error ``target`` from a work-precision curve.

    ``points``: (rtol, time, err) of the successful runs, in order of decreasing rtol.
    Returns (interpolated, cheapest, how): ``interpolated`` is the log-log interpolation between
    the last setting above the target and the first one at or below it; ``cheapest`` is the
    smallest wall time among settings with err <= target. None where not reached.
    """
    pts = [(r, t, e) for r, t, e in points if math.isfinite(e)]
    ok = [t for _, t, e in pts if e <= target]
    cheapest = min(ok) if ok else None
    for k, (_, t, e) in enumerate(pts):
        if e <= target:
            if k == 0:
                return t, cheapest, "loosest setting already below the target (upper bound)"
            _, t0, e0 = pts[k - 1]
            if e0 <= e or e0 <= 0 or e <= 0:
                return t, cheapest, "first setting below the target"
            w = (math.log(target) - math.log(e0)) / (math.log(e) - math.log(e0))
            return (
                math.exp(math.log(t0) + w * (math.log(t) - math.log(t0))),
                cheapest,
                "log-log interpolation",
            )
    return None, None, "target not reached"


# --------------------------------------------------------------------------------------------
def machine_facts():
    cpu, cores_phys = "unknown", None
    try:
        txt = Path("/proc/cpuinfo").read_text()
        for line in txt.splitlines():
            if line.startswith("model name") and cpu == "unknown":
                cpu = line.split(":", 1)[1].strip()
            if line.startswith("cpu cores") and cores_phys is None:
                cores_phys = int(line.split(":", 1)[1])
    except OSError:
        pass
    versions = {}
    for mod in ("numpy", "scipy", "numba", "llvmlite", "jitcdde", "symengine", "matplotlib"):
        try:
            m = __import__(mod)
            versions[mod] = getattr(m, "__version__", "?")
        except Exception as exc:  # noqa: BLE001
            versions[mod] = f"not available ({type(exc).__name__})"
    try:
        from importlib.metadata import version

        versions["vibroimpact"] = version("vibroimpact")
    except Exception:  # noqa: BLE001
        versions["vibroimpact"] = "?"
    try:
        gcc = subprocess.run(
            ["gcc", "--version"], capture_output=True, text=True, timeout=10
        ).stdout.splitlines()[0]
    except Exception:  # noqa: BLE001
        gcc = "not available"
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = None
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return dict(
        load_average=load,
        cpu=cpu,
        logical_cpus=os.cpu_count(),
        usable_cpus=affinity,
        cores_per_socket=cores_phys,
        python=platform.python_version(),
        platform=platform.platform(),
        gcc=gcc,
        versions=versions,
        date=time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    )


_COMPILE_PROBE = r"""
import json, time
t0 = time.perf_counter()
import vibroimpact as vi
t1 = time.perf_counter()
m = vi.preset("paper-1dof", q=-0.01)
t2 = time.perf_counter(); vi.simulate(m, 150.0, engine="compiled", rtol=1e-6, atol=1e-9)
t3 = time.perf_counter(); vi.simulate(m, 150.0, engine="compiled", rtol=1e-6, atol=1e-9)
t4 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_call": t3 - t2, "second_call": t4 - t3}))
"""


def numba_compile_times(cold_repeats: int = 3):
    """First-call cost of the compiled engine in a fresh process: with an empty numba cache
    (a real compile, the split compile a user gets: ``engine.precompile``, ``cold_repeats``
    fresh caches, the median run kept with every run's figure) and with the normal on-disk
    cache (loading the cached kernels). The 1-minute load average is taken before each."""

    def probe(cache):
        env = dict(os.environ)
        if cache is not None:
            env["NUMBA_CACHE_DIR"] = cache
            env["VIBROIMPACT_CACHE_DIR"] = cache  # the generated code's cache empty too
        load = os.getloadavg()[0]
        p = subprocess.run(
            [sys.executable, "-c", _COMPILE_PROBE],
            capture_output=True,
            text=True,
            env=env,
            timeout=900,
        )
        if p.returncode != 0:
            return {"error": p.stderr[-500:]}
        d = json.loads(p.stdout.strip().splitlines()[-1])
        d["compile_or_load"] = d["first_call"] - d["second_call"]
        d["load_before"] = load
        return d

    out = {}
    colds = []
    for _ in range(cold_repeats):
        cache = tempfile.mkdtemp(prefix="vi-numba-")
        try:
            colds.append(probe(cache))
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    ok = sorted((d for d in colds if "error" not in d), key=lambda d: d["compile_or_load"])
    if ok:
        out["cold"] = dict(
            ok[len(ok) // 2], runs=[d["compile_or_load"] for d in colds if "error" not in d]
        )
        out["cold"]["loads"] = [d["load_before"] for d in colds if "error" not in d]
    else:
        out["cold"] = colds[0]
    probe(None)  # primes the user cache (it may hold an earlier version's kernels)
    out["warm"] = probe(None)
    return out


def run_case(key, spec, quick=False, log=print):
    model = vi.preset(spec["preset"], q=spec["q"])
    t_end = spec["t_end"]
    prob = plain_problem(model)
    n_dof = model.system().n_dof

    # warm the compiled engine: numba loads its cache on the first call, and in a development
    # run a process's first ~50 full runs of a case took up to 30 % longer than the later ones
    # (2-DOF rtol 1e-8: 0.88-0.99 ms against 0.75 ms; the memory allocator's state, not the
    # collector, which was checked); 60 full runs before any tool is timed
    for _ in range(WARM_RUNS):
        vi.simulate(model, t_end, engine="compiled", rtol=1e-8, atol=1e-8 * ATOL_FACTOR)

    # --- the tight reference ---------------------------------------------------------------
    ref_note = "our compiled engine, every breakpoint exact (adaptive_breakpoints=False)"
    r_atol = REF_ATOL
    tr = vi.simulate(
        model,
        t_end,
        engine="compiled",
        options=SolverOptions(rtol=REF_RTOL, atol=REF_ATOL, adaptive_breakpoints=False),
    )
    if not tr.status.ok:
        ref_note = (
            f"our compiled engine with breakpoint_depth=0 (with the default options the "
            f"run ends early: {tr.status.name} at t = {tr.t_end:.6g})"
        )
        tr = vi.simulate(
            model,
            t_end,
            engine="compiled",
            options=SolverOptions(rtol=REF_RTOL, atol=REF_ATOL, breakpoint_depth=0),
        )
        if not tr.status.ok:
            raise RuntimeError(f"no tight reference for {key}: {tr.message}")
    ref = dict(impacts=np.asarray(tr.impacts.t), x_end=np.asarray(tr.x(t_end)))
    log(f"[{key}] reference: {len(ref['impacts'])} impacts, x(t_end) = {ref['x_end']}")
    t0 = time.perf_counter()
    cross = run_reference(model, t_end, CROSS_RTOL, CROSS_ATOL)
    t_cross = time.perf_counter() - t0
    c_imp, c_x = errors(cross, ref)
    cross_info = dict(
        rtol=CROSS_RTOL,
        atol=CROSS_ATOL,
        max_impact_diff=c_imp,
        x_end_diff=c_x,
        n_impacts=int(cross["impacts"].size),
        seconds=t_cross,
    )
    if math.isfinite(c_imp):
        d = np.abs(cross["impacts"] - ref["impacts"])
        i = int(np.argmax(d))
        cross_info.update(
            argmax_impact=i,
            argmax_time=float(ref["impacts"][i]),
            first_half_max=float(d[: d.size // 2].max()) if d.size > 1 else c_imp,
        )
        if d.size >= 8:
            # spacing of the last impacts minus T: a T-periodic orbit has 0; a solver that
            # snaps impacts to breakpoints t_i + T gets 0 to rounding, one that does not
            # scatters at its error level
            T = model.system().delay
            cross_info.update(
                late_spacing_dev_cross=float(np.max(np.abs(np.diff(cross["impacts"][-6:]) - T))),
                late_spacing_dev_ref=float(np.max(np.abs(np.diff(ref["impacts"][-6:]) - T))),
            )
    # the tighter reference, again with the other option set, as a self-consistency check
    tr2 = vi.simulate(
        model,
        t_end,
        engine="compiled",
        options=SolverOptions(
            rtol=REF_RTOL / 10,
            atol=r_atol / 10,
            breakpoint_depth=tr.options.breakpoint_depth,
            adaptive_breakpoints=False,
        ),
    )
    if tr2.status.ok:
        self_imp, self_x = errors(
            dict(impacts=np.asarray(tr2.impacts.t), x_end=np.asarray(tr2.x(t_end))), ref
        )
    else:
        self_imp = self_x = math.nan
    ref_info = dict(
        note=ref_note,
        rtol=REF_RTOL,
        atol=REF_ATOL,
        breakpoint_depth=tr.options.breakpoint_depth,
        n_impacts=int(ref["impacts"].size),
        x_end=ref["x_end"].tolist(),
        cross_check=cross_info,
        self_check=dict(
            rtol=REF_RTOL / 10, atol=REF_ATOL / 10, max_impact_diff=self_imp, x_end_diff=self_x
        ),
    )
    log(
        f"[{key}] cross-check reference_simulate: impacts {c_imp:.2e}, x {c_x:.2e}; "
        f"self-check 1e-14: {self_imp:.2e}"
    )

    # --- the tools -------------------------------------------------------------------------
    full = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12]
    rtols_main = [1e-6, 1e-8, 1e-10] if quick else full
    rtols_jit = [1e-6, 1e-8] if quick else full[:-1]  # 1e-12 takes ~25 s a run
    rtols_py = [1e-6, 1e-10] if quick else [1e-6, 1e-8, 1e-10, 1e-12]  # 0.3 .. 4 s a run
    tools = []  # (name, label, family, rtols, fn(rtol))
    tools.append(
        (
            "ours_compiled",
            "vibroimpact compiled (default options)",
            "ours",
            rtols_main,
            lambda rt: run_ours(model, t_end, rt, "compiled"),
        )
    )
    tools.append(
        (
            "ours_compiled_exact",
            "vibroimpact compiled (adaptive_breakpoints=False: every breakpoint exact)",
            "ours",
            rtols_main,
            lambda rt: run_ours(model, t_end, rt, "compiled", adaptive=False),
        )
    )
    tools.append(
        (
            "ours_compiled_bp0",
            "vibroimpact compiled (breakpoint_depth=0)",
            "ours",
            rtols_main,
            lambda rt: run_ours(model, t_end, rt, "compiled", depth=0),
        )
    )
    tools.append(
        (
            "ours_python",
            "vibroimpact python (default options)",
            "ours",
            rtols_py,
            lambda rt: run_ours(model, t_end, rt, "python"),
        )
    )
    tools.append(
        (
            "scipy_dop853",
            "solve_ivp DOP853 + restarts (user script)",
            "scipy",
            rtols_main,
            lambda rt: run_scipy(prob, t_end, rt, "DOP853"),
        )
    )
    tools.append(
        (
            "scipy_lsoda",
            "solve_ivp LSODA + restarts (user script)",
            "scipy",
            rtols_main,
            lambda rt: run_scipy(prob, t_end, rt, "LSODA"),
        )
    )
    tools.append(
        (
            "reference_simulate",
            "vibroimpact reference_simulate (solve_ivp DOP853)",
            "scipy",
            rtols_main,
            lambda rt: run_reference(model, t_end, rt),
        )
    )
    jit_info = {}
    try:
        import jitcdde_restart

        width = 1e-10
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dde, t_compile = jitcdde_restart.build(prob)
        jit_info = dict(available=True, compile_seconds=t_compile, width=width, dt="period / 20")
        log(f"[{key}] JiTCDDE compiled in {t_compile:.2f} s")
        tools.append(
            (
                "jitcdde",
                "JiTCDDE + restarts (user script)",
                "jitcdde",
                rtols_jit,
                lambda rt: run_jitcdde(dde, prob, t_end, rt, width),
            )
        )
    except Exception as exc:  # noqa: BLE001
        jit_info = dict(available=False, reason=f"{type(exc).__name__}: {exc}")
        log(f"[{key}] JiTCDDE not available: {jit_info['reason']}")

    # fixed cost of one simulate() call (argument checks, kernel call, Trajectory)
    tiny = []
    for _ in range(20):
        t0 = time.perf_counter()
        vi.simulate(model, 1e-3, engine="compiled")
        tiny.append(time.perf_counter() - t0)
    overhead = float(np.median(tiny))

    cells = [(name, rt, fn) for name, _, _, rtols, fn in tools for rt in rtols]
    measured = timed_interleaved(cells, log=lambda m: log(f"[{key}] {m}"))
    results = {}
    for name, label, family, rtols, _fn in tools:
        rows = []
        for rt in rtols:
            res, times, per_round = measured[name, rt]
            if isinstance(res, Exception):
                rows.append(
                    dict(
                        rtol=rt,
                        atol=rt * ATOL_FACTOR,
                        ok=False,
                        time=None,
                        times=[],
                        n_impacts=None,
                        err_impact=None,
                        err_x=None,
                        note=f"raised {type(res).__name__}: {str(res)[:200]}",
                        extra={},
                    )
                )
                log(f"[{key}] {name:20s} rtol={rt:.0e}  FAILED: {res}")
                continue
            e_imp, e_x = errors(res, ref)
            note = res["note"]
            if res["ok"] and not math.isfinite(e_imp):
                note = (note + "; " if note else "") + (
                    f"{res['impacts'].size} impacts instead of {ref['impacts'].size}"
                )
            rows.append(
                dict(
                    rtol=rt,
                    atol=rt * ATOL_FACTOR,
                    ok=bool(res["ok"]),
                    time=float(np.median(times)),
                    times=[float(x) for x in times],
                    per_round=per_round,
                    n_impacts=int(res["impacts"].size),
                    err_impact=e_imp if math.isfinite(e_imp) else None,
                    err_x=e_x if res["ok"] else None,
                    note=note,
                    extra=res["extra"],
                )
            )
            log(
                f"[{key}] {name:20s} rtol={rt:.0e}  {np.median(times) * 1e3:9.2f} ms  "
                f"err_imp={e_imp:.2e}  err_x={e_x:.2e}  {note}"
            )
        pts = [
            (r["rtol"], r["time"], r["err_impact"])
            for r in rows
            if r["ok"] and r["err_impact"] is not None
        ]
        t_interp, t_cheap, how = time_at_target(pts)
        results[name] = dict(
            label=label,
            family=family,
            rows=rows,
            at_target=dict(interpolated=t_interp, cheapest=t_cheap, how=how),
        )
    if jit_info.get("available") and not quick:
        # one run with JiTCDDE's default jump width, to show what the smeared jump costs
        w_rt = 1e-10
        t0 = time.perf_counter()
        res = run_jitcdde(dde, prob, t_end, w_rt, 1e-5)
        e_imp, e_x = errors(res, ref)
        jit_info["width_check"] = dict(
            width=1e-5, rtol=w_rt, seconds=time.perf_counter() - t0, err_impact=e_imp, err_x=e_x
        )
        log(f"[{key}] JiTCDDE with width 1e-5 at rtol {w_rt:g}: err_imp={e_imp:.2e}")
        # the other restart: new past by purge_past + add_past_points (integrator re-initialised)
        import jitcdde_restart

        p_rt = 1e-8
        for mode in ("past",):  # 'jump' is the main series

            def one(mode=mode):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    r = jitcdde_restart.simulate_jitcdde(
                        dde,
                        prob,
                        t_end,
                        rtol=p_rt,
                        atol=p_rt * ATOL_FACTOR,
                        width=width,
                        restart=mode,
                    )
                return dict(impacts=r["impact_times"], x_end=r["y_end"][:n_dof])

            res, times = timed(one, repeats_fast=3, repeats_slow=3)
            e_imp, e_x = errors(res, ref)
            jit_info[f"restart_{mode}"] = dict(
                rtol=p_rt, seconds=float(np.median(times)), err_impact=e_imp, err_x=e_x
            )
            log(
                f"[{key}] JiTCDDE restart={mode} at rtol {p_rt:g}: {np.median(times):.2f} s "
                f"err_imp={e_imp:.2e}"
            )
    return dict(
        case=key,
        title=spec["title"],
        preset=spec["preset"],
        q=spec["q"],
        t_end=t_end,
        n_dof=n_dof,
        reference=ref_info,
        jitcdde=jit_info,
        overhead_seconds=overhead,
        results=results,
    )


# --------------------------------------------------------------------------------------------
def ratios(case):
    """Speed-up of our compiled engine at impact-time error 1e-9 against each competitor."""
    res = case["results"]
    out = {}
    for ours in ("ours_compiled", "ours_compiled_exact", "ours_compiled_bp0"):
        if ours not in res:
            continue
        t_ours = res[ours]["at_target"]["interpolated"]
        for other in (
            "scipy_dop853",
            "scipy_lsoda",
            "reference_simulate",
            "jitcdde",
            "ours_python",
        ):
            if other not in res:
                continue
            t_other = res[other]["at_target"]["interpolated"]
            if t_ours is None:
                val, kind = None, f"{ours} does not reach {TARGET_ERR:g}"
            elif t_other is None:
                ok = [r["time"] for r in res[other]["rows"] if r["ok"] and r["time"]]
                val = (max(ok) / t_ours) if ok else None
                kind = f"{other} does not reach {TARGET_ERR:g}: lower bound from its slowest run"
            else:
                val, kind = t_other / t_ours, "interpolated times"
            c_o, c_c = res[ours]["at_target"]["cheapest"], res[other]["at_target"]["cheapest"]
            cheap = (c_c / c_o) if (c_o and c_c) else None
            out[f"{ours}/{other}"] = dict(
                ratio=val,
                kind=kind,
                ratio_cheapest=cheap,
                paired=paired_ratio(res, ours, other),
            )
    return out


def plot(cases, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {
        "ours_compiled": dict(color="C0", marker="o", ls="-"),
        "ours_compiled_exact": dict(color="C4", marker="o", ls="-."),
        "ours_compiled_bp0": dict(color="C0", marker="s", ls="--"),
        "ours_python": dict(color="C9", marker="o", ls="-"),
        "scipy_dop853": dict(color="C3", marker="^", ls="-"),
        "scipy_lsoda": dict(color="C1", marker="v", ls="-"),
        "reference_simulate": dict(color="C5", marker="D", ls=":"),
        "jitcdde": dict(color="C2", marker="P", ls="-"),
    }
    fig, axes = plt.subplots(1, len(cases), figsize=(6.4 * len(cases), 6.4), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        for name, r in case["results"].items():
            pts = [
                (row["err_impact"], row["time"])
                for row in r["rows"]
                if row["ok"] and row["err_impact"] is not None
            ]
            failed = [row for row in r["rows"] if not row["ok"]]
            label = r["label"] + (f"  [{len(failed)} runs failed]" if failed else "")
            if pts:
                e, t = zip(*pts, strict=True)
                ax.loglog(e, t, label=label, ms=5, **styles.get(name, {}))
            else:
                ax.plot([], [], label=label, **styles.get(name, {}))
        ax.axvline(TARGET_ERR, color="k", lw=0.8, ls=":")
        ax.set_xlabel("max impact-time error over all impacts [s]")
        ax.set_ylabel("wall time (median) [s]")
        ax.set_title(case["title"], fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        # one column under each panel: two columns of these labels overran the panels
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


# --------------------------------------------------------------------------------------------
def fmt_t(t):
    if t is None:
        return "-"
    return f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s"


def fmt_e(e):
    return "-" if e is None or not math.isfinite(e) else f"{e:.1e}"


def fmt_r(r):
    return "-" if r is None else f"{r:.3g}x"


def write_doc(path, cases, machine, compile_info, command, total_seconds, png_name):
    L = []
    A = L.append
    A("# Performance")
    A("")
    A("Speed and accuracy of the engine against its peers on the paper's two case studies, all")
    A("measured in one run of one command (run by hand, never in the test gate):")
    A("")
    A("```")
    A(command)
    A("```")
    A("")
    A(f"It wrote this page, `benchmarks/results/*.json` (every point) and `docs/{png_name}`;")
    A(f"the whole run took {total_seconds / 60:.1f} min on the machine below. Every table, ratio")
    A(
        "and the plot come from that run (the two remarks marked 'development run' do not): "
        "rerun the command to refresh them."
    )
    A("")
    A("## Machine")
    A("")
    v = machine["versions"]
    A(
        f"- CPU: {machine['cpu']} ({machine['logical_cpus']} logical CPUs, "
        f"{machine['usable_cpus']} usable by this process; every run is single-threaded)"
    )
    A(f"- {machine['platform']}")
    A(
        f"- Python {machine['python']}, numpy {v['numpy']}, scipy {v['scipy']}, numba {v['numba']} "
        f"(llvmlite {v['llvmlite']}), jitcdde {v['jitcdde']} (symengine {v['symengine']}), "
        f"vibroimpact {v['vibroimpact']}"
    )
    A(f"- C compiler (JiTCDDE): {machine['gcc']}")
    A(f"- date: {machine['date']}")
    la0, la1 = machine.get("load_average_start"), machine.get("load_average_end")
    if la0 and la1:
        A(
            f"- load average (1, 5, 15 min) at the start: {la0[0]:.2f}, {la0[1]:.2f}, "
            f"{la0[2]:.2f}; at the end: {la1[0]:.2f}, {la1[1]:.2f}, {la1[2]:.2f}. A load above "
            f"the number of CPUs means other processes shared the machine during the run: the "
            f"absolute times are then inflated and noisier; all tools ran interleaved in the "
            f"same run, so the ratios are less affected than the times."
        )
    A("")
    A("## What is measured")
    A("")
    A(
        "- **Problem**: from rest at x = 0 with the history at rest, the loop on throughout. "
        "1-DOF: `preset('paper-1dof', q=-0.01)`, 150 s; 2-DOF: `preset('paper-2dof', q=-0.05)`, "
        "200 s."
    )
    A(
        "- **Tolerances**: rtol = 1e-6 ... 1e-12 with atol = 1e-3 rtol for every tool "
        "(JiTCDDE up to 1e-11: its runs at 1e-12 take tens of seconds each, development run)."
    )
    A(
        "- **Wall time**: median of 9 runs (3 if a run takes more than 1 s, 1 above 20 s), in "
        "one process, after a warm-up of the compiled engine (60 full runs of the case). The "
        "runs of all tools and tolerances of a case are interleaved: nine rounds, each timing "
        "every (tool, rtol) cell once in a new shuffled order (a run under 0.1 s after one "
        "untimed run of its own), so a slow stretch of a shared machine spreads over all the "
        "series instead of moving one of them. The target ratios are also given round by "
        "round (each round's interpolated times, the median quotient over the rounds), which "
        "a slow stretch longer than a round moves less. Compilation is measured apart "
        "(below) and is not in the times."
    )
    A(
        "- **Accuracy** against a tight reference: the largest |t_i - t_i,ref| over *all* impacts "
        "(a run with a different number of impacts has no impact error and is marked) and "
        "max |x(t_end) - x_ref(t_end)| over the DOFs."
    )
    A("- **Tools**")
    A(
        "  - *vibroimpact compiled / python*: `simulate(model, t_end, options=SolverOptions(rtol, "
        "atol[, breakpoint_depth]), engine=...)`."
    )
    A(
        "  - *solve_ivp + restarts (user script)*: `benchmarks/competitors/scipy_restart.py`, "
        "written as a competent user would: terminal event at the stop, restart with v+ = -R v-, "
        "delayed terms from the stored dense outputs (method of steps, calls no longer than T), "
        "breakpoints t_i + T, one-sided history lookup inside a call, max_step = period/10. "
        "DOP853 and LSODA."
    )
    A(
        "  - *reference_simulate*: the package's own scipy oracle "
        "(`vibroimpact.engine.reference`), DOP853 with breakpoints to depth 3."
    )
    A(
        "  - *JiTCDDE + restarts (user script)*: `benchmarks/competitors/jitcdde_restart.py` "
        "(details and limitations below)."
    )
    A("")
    A("## Compilation, measured apart")
    A("")
    cold, warm = compile_info.get("cold", {}), compile_info.get("warm", {})
    if "compile_or_load" in cold:
        A(
            f"- vibroimpact compiled engine, fresh process, **empty numba cache**: first call "
            f"{cold['first_call']:.2f} s, of which **{cold['compile_or_load']:.1f} s compiling** "
            f"(first call minus a second identical call; the median of "
            f"{len(cold.get('runs', [1]))} fresh caches: "
            + ", ".join(f"{x:.1f}" for x in cold.get("runs", []))
            + " s, load before each "
            + ", ".join(f"{x:.1f}" for x in cold.get("loads", []))
            + f"); `import vibroimpact` {cold['import']:.2f} s. Target (issue 15): <= 20 s."
        )
    else:
        A(f"- cold numba compile: failed ({cold.get('error', '?')})")
    if "compile_or_load" in warm:
        A(
            f"- the same with numba's **on-disk cache** (every later process): "
            f"{warm['compile_or_load']:.2f} s to load the kernels."
        )
    for case in cases:
        j = case["jitcdde"]
        if j.get("available"):
            A(
                f"- JiTCDDE, {case['case']}: symbolic setup + C compile "
                f"**{j['compile_seconds']:.2f} s** (once per system; the tolerances are set "
                f"without recompiling)."
            )
        else:
            A(f"- JiTCDDE, {case['case']}: not available ({j.get('reason')}).")
    A("")

    for case in cases:
        A(f"## {case['title']}")
        A("")
        ref = case["reference"]
        cc = ref["cross_check"]
        sc = ref["self_check"]
        A(
            f"**Reference**: {ref['note']}, rtol = {ref['rtol']:g}, atol = {ref['atol']:g}: "
            f"{ref['n_impacts']} impacts, x(t_end) = "
            + ", ".join(f"{x:.12g}" for x in ref["x_end"])
            + "."
        )
        A(
            f"Self-check (same engine at rtol = {sc['rtol']:g}, atol = {sc['atol']:g}): "
            f"impact times agree to {fmt_e(sc['max_impact_diff'])} s, "
            f"x(t_end) to {fmt_e(sc['x_end_diff'])}. "
            f"Cross-check against `reference_simulate` (rtol = {cc['rtol']:g}, atol = "
            f"{cc['atol']:g}): {cc['n_impacts']} impacts, impact times agree to "
            f"{fmt_e(cc['max_impact_diff'])} s (largest at impact {cc.get('argmax_impact', '?')}, "
            f"t = {cc.get('argmax_time', float('nan')):.4g} s; first half of the impacts: "
            f"{fmt_e(cc.get('first_half_max'))} s), x(t_end) to {fmt_e(cc['x_end_diff'])}."
        )
        A("")
        A(
            "| tool | rtol | wall time | max impact-time error [s] | abs x(t_end) error | "
            "impacts | work | note |"
        )
        A("|---|---|---|---|---|---|---|---|")
        for r in case["results"].values():
            for row in r["rows"]:
                ex = row["extra"] or {}
                work = []
                if ex.get("n_steps") is not None:
                    work.append(f"{ex['n_steps']} steps")
                if ex.get("n_fev") is not None:
                    work.append(f"{ex['n_fev']} fev")
                if ex.get("n_samples") is not None:
                    work.append(f"{ex['n_samples']} samples")
                note = row["note"] if row["ok"] else ("**FAILED**: " + row["note"])
                A(
                    f"| {r['label']} | {row['rtol']:.0e} | {fmt_t(row['time'])} | "
                    f"{fmt_e(row['err_impact'])} | {fmt_e(row['err_x'])} | "
                    f"{row['n_impacts'] if row['n_impacts'] is not None else '-'} | "
                    f"{', '.join(work)} | {note} |"
                )
        A("")
        A(
            f"Time to reach a max impact-time error of {TARGET_ERR:g} s (log-log interpolation on "
            "each curve; in brackets the cheapest measured setting that achieves it):"
        )
        A("")
        A("| tool | time at 1e-9 | cheapest setting <= 1e-9 | how |")
        A("|---|---|---|---|")
        for r in case["results"].values():
            at = r["at_target"]
            A(
                f"| {r['label']} | {fmt_t(at['interpolated'])} | {fmt_t(at['cheapest'])} | "
                f"{at['how']} |"
            )
        A("")
        A(
            f"Cost per step and per right-hand side at matched accuracy: each tool's cheapest "
            f"measured setting with max impact-time error <= {TARGET_ERR:g} s (steps: accepted "
            "steps; solve_ivp's counted over all its restarted calls):"
        )
        A("")
        A("| tool | rtol | wall time | steps | fev | us per step | us per fev |")
        A("|---|---|---|---|---|---|---|")
        for r in case["results"].values():
            A(cost_row(r))
        A("")
        A("Speed-up of our compiled engine at impact-time error 1e-9:")
        A("")
        A("| ours | against | ratio (interpolated) | ratio (cheapest settings) | basis |")
        A("|---|---|---|---|---|")
        for k, v in case["ratios"].items():
            ours, other = k.split("/")
            A(
                f"| {case['results'][ours]['label']} | {case['results'][other]['label']} | "
                f"{fmt_r(v['ratio'])} | {fmt_r(v['ratio_cheapest'])} | {v['kind']} |"
            )
        A("")

    A("## Work-precision plot")
    A("")
    A(f"![wall time vs max impact-time error]({png_name})")
    A("")
    A(
        "Lower left is better. The dotted vertical line is the 1e-9 s target. Failed runs are not "
        "drawn (the legend counts them)."
    )
    A("")
    L.extend(verdict_lines(cases))
    L.extend(discussion_lines(cases, compile_info))
    Path(path).write_text("\n".join(L) + "\n")


def cost_row(r):
    """The cost table's row of one tool: its cheapest setting reaching the target."""
    ok = [row for row in r["rows"] if row["ok"] and row["time"] and row["err_impact"] is not None]
    ok = [row for row in ok if math.isfinite(row["err_impact"]) and row["err_impact"] <= TARGET_ERR]
    if not ok:
        return f"| {r['label']} | - | not reached | - | - | - | - |"
    row = min(ok, key=lambda x: x["time"])
    ex = row["extra"] or {}
    steps, fev = ex.get("n_steps"), ex.get("n_fev")
    per = [f"{row['time'] / n * 1e6:.3g}" if n else "-" for n in (steps, fev)]
    return (
        f"| {r['label']} | {row['rtol']:.0e} | {fmt_t(row['time'])} | "
        f"{steps if steps is not None else '-'} | {fev if fev is not None else '-'} | "
        f"{per[0]} | {per[1]} |"
    )


def _best_ours(case):
    """The compiled series used for the verdict: the default options if they reach the target,
    else the breakpoint_depth=0 workaround."""
    res = case["results"]
    if res["ours_compiled"]["at_target"]["interpolated"] is not None:
        return "ours_compiled"
    return "ours_compiled_bp0"


def verdict_lines(cases):
    L = ["## Targets", ""]
    A = L.append
    A(
        'Targets (issue "Speed II"): at max impact-time error <= 1e-9 s our compiled engine is '
        "at least **300x** faster than `solve_ivp` LSODA (the best library peer) on both cases. "
        "DOP853 and JiTCDDE beside it (the earlier targets: 100x and 30x)."
    )
    A("")
    A(
        "| case | series used | vs solve_ivp LSODA (target >= 300x) | vs solve_ivp DOP853 "
        "(>= 100x) | vs JiTCDDE (>= 30x) |"
    )
    A("|---|---|---|---|---|")
    for case in cases:
        ours = _best_ours(case)
        cells = []
        for other, target in (("scipy_lsoda", 300.0), ("scipy_dop853", 100.0), ("jitcdde", 30.0)):
            v = case["ratios"].get(f"{ours}/{other}")
            if v is None or v["ratio"] is None:
                cells.append("not measured" if v is None else f"not measurable ({v['kind']})")
                continue
            met = "met" if v["ratio"] >= target else "**not met**"
            bound = " (lower bound)" if "lower bound" in v["kind"] else ""
            pr = v.get("paired")
            paired = (
                f" (round by round: median {pr['median']:.3g}x, {pr['min']:.3g}-{pr['max']:.3g}x "
                f"over {pr['rounds']} rounds)"
                if pr
                else ""
            )
            cells.append(f"{v['ratio']:.3g}x{bound}: {met}{paired}")
        A(f"| {case['case']} | {case['results'][ours]['label']} | " + " | ".join(cells) + " |")
    A("")
    A(
        "The ratios are quotients of medians measured in the same run, but on a shared machine "
        "(see the load average above) they still move by tens of percent from one run to the "
        "next; the cost per function evaluation in the discussion is the steadier comparison."
    )
    A("")
    for case in cases:
        if _best_ours(case) == "ours_compiled_bp0":
            A(
                f"In the {case['case']} case the compiled engine with its **default options does "
                "not reach 1e-9**: its runs at tight tolerances end early with STEP_UNDERFLOW "
                "(see the table and the discussion), so the ratios there use the "
                "`breakpoint_depth=0` workaround, which is slower than the default options "
                "would be once the bug is fixed."
            )
            A("")
    return L


def discussion_lines(cases, compile_info):
    L = ["## Discussion", ""]
    A = L.append
    by = {c["case"]: c for c in cases}
    for case in cases:
        res = case["results"]
        ours = _best_ours(case)
        oc = [r for r in res[ours]["rows"] if r["ok"] and r["extra"].get("n_fev")]
        sd = [r for r in res["scipy_dop853"]["rows"] if r["ok"] and r["extra"].get("n_fev")]
        common = sorted({r["rtol"] for r in oc} & {r["rtol"] for r in sd})
        if common:
            rt = common[0]
            r0 = next(r for r in oc if r["rtol"] == rt)
            s0 = next(r for r in sd if r["rtol"] == rt)
            us_o = r0["time"] / r0["extra"]["n_fev"] * 1e6
            us_s = s0["time"] / s0["extra"]["n_fev"] * 1e6
            A(
                f"- **{case['case']}, cost per right-hand-side evaluation at rtol {rt:.0e}**: "
                f"{res[ours]['label']} {us_o:.2g} us/fev ({r0['extra']['n_fev']} fev, "
                f"{r0['extra']['n_steps']} accepted steps, {r0['extra']['n_rejected']} rejected); "
                f"solve_ivp DOP853 user script {us_s:.3g} us/fev ({s0['extra']['n_fev']} fev, "
                f"{s0['extra']['n_calls']} solve_ivp calls). A `simulate` call that does "
                f"almost nothing (t_end = 1e-3 s) costs {case['overhead_seconds'] * 1e3:.2g} ms."
            )
    A(
        "- **What dominates our time.** The compiled engine spends its time in the DOP853 steps "
        "themselves (12 stages plus the 3 extra stages of the 7th-order dense output, each "
        "with a history lookup for y(t - T)), in the impact search on each step's interpolant "
        "and in the Newton refinement of the impact step. The Python wrapper (argument checks, "
        "building the frozen `Trajectory`) is the fixed cost quoted above. Compilation (numba, "
        "above) is paid once per machine thanks to numba's disk cache; a fresh process pays "
        "only the cache load. With `breakpoint_depth=0` the engine makes many more function "
        "evaluations per accepted step (rejected steps at the propagated jumps t_i + jT), "
        "which is why that series is slower than the default options where both work."
    )
    A(
        "- **Where solve_ivp loses.** Every right-hand-side call is a Python function call that "
        "also looks the delayed state up in the stored dense outputs (bisect + an OdeSolution "
        "evaluation); solve_ivp's per-step bookkeeping and event checks are Python too. Each "
        "impact and each breakpoint restarts `solve_ivp` (new solver object, new initial step "
        "estimate); LSODA restarts at order 1 each time but still needs fewer evaluations than "
        "DOP853 here. The gap to our engine is mostly the cost per evaluation "
        "(interpretation), not the algorithm. The package's own `reference_simulate` is slower "
        "still: it is built to be obvious (brentq re-location of every impact, breakpoints to "
        "depth 3, smaller max_step), not fast."
    )
    jit_lines = []
    jit_width = next((c["jitcdde"]["width"] for c in cases if c["jitcdde"].get("width")), None)
    for case in cases:
        j = case["jitcdde"]
        wc = j.get("width_check")
        if wc:
            jr = [
                r for r in case["results"]["jitcdde"]["rows"] if r["ok"] and r["rtol"] == wc["rtol"]
            ]
            with_w = fmt_e(jr[0]["err_impact"]) if jr else "-"
            jit_lines.append(
                f"{case['case']}: {fmt_e(wc['err_impact'])} s with w = 1e-5 "
                f"against {with_w} s with w = {j['width']:g}, both at rtol "
                f"{wc['rtol']:g}"
            )
    A(
        "- **Where JiTCDDE loses.** Its C core is fast per step, but (i) its method is the "
        "3rd-order Bogacki-Shampine pair, so an error of 1e-9 needs far more steps than an "
        "8th-order method (its time grows steeply as the tolerance shrinks, see the table); "
        "(ii) the adaptive step loop of `integrate` runs in Python; (iii) impacts are not "
        "native: the script samples the gap every period/20 (max_step is capped to that), "
        "locates the crossing on JiTCDDE's cubic Hermite interpolant and restarts with "
        "`jump` (truncate the past at the impact, append an anchor with the post-impact "
        "state); (iv) the velocity jump in the past is a smooth ramp of width w "
        f"(here w = {jit_width:g} s): anchors must have distinct times, so JiTCDDE cannot "
        "hold a left and a right limit, and when t - T crosses the ramp the integrator must "
        "step through it with steps of about w. The width matters for accuracy: "
        + ("; ".join(jit_lines) if jit_lines else "(not measured in this run)")
        + ". "
        "The impact time is the root of a cubic Hermite interpolant of a 3rd-order method, "
        "which bounds how well it can be located."
    )
    rs = []
    for case in cases:
        j = case["jitcdde"]
        p = j.get("restart_past")
        if p:
            jr = [
                r for r in case["results"]["jitcdde"]["rows"] if r["ok"] and r["rtol"] == p["rtol"]
            ]
            if jr:
                rs.append(
                    f"{case['case']}: {fmt_t(p['seconds'])} (error {fmt_e(p['err_impact'])} s) "
                    f"against {fmt_t(jr[0]['time'])} (error {fmt_e(jr[0]['err_impact'])} s) "
                    f"with `jump`, at rtol {p['rtol']:g}"
                )
    if rs:
        A(
            "- **Two ways to restart JiTCDDE.** The main series uses `jump` (truncate the past "
            "at the impact, append the post-impact anchor, keep the integrator). Building the "
            "new past explicitly from the recorded anchors and handing it over with "
            "`purge_past` + `add_past_points` (which re-initialises the C integrator at every "
            "impact) gives the same accuracy and is slower: " + "; ".join(rs) + "."
        )
    A(
        "- **A pitfall a JiTCDDE user meets** (development run): `integrate` "
        "forgets anchors older than t - max_delay. Going back to an impact inside the last "
        "sampling interval then needs past that is already forgotten, and the history is "
        "silently extrapolated (state errors of order 1e-7 after the second impact in a "
        "development run). The script sets max_delay = T + period."
    )
    A("")
    # the engine failure, if this run saw it
    fails = []
    for case in cases:
        for name in ("ours_compiled", "ours_python"):
            for row in case["results"][name]["rows"]:
                if not row["ok"]:
                    fails.append((case["case"], name, row["rtol"], row["note"]))
    A("### Engine failures seen in this run")
    A("")
    if not fails:
        A("None: every run of the engine with its default options reached t_end.")
        A("")
    else:
        A("These runs of the engine ended before t_end:")
        A("")
        for c, name, rt, note in fails:
            A(f"- {c}, {by[c]['results'][name]['label']}, rtol {rt:.0e}: {note}")
        A("")
    # the reference cross-check
    A("### About the cross-check of the reference")
    A("")
    for case in cases:
        cc = case["reference"]["cross_check"]
        lsoda = [r for r in case["results"]["scipy_lsoda"]["rows"] if r["ok"]]
        tight = lsoda[-1] if lsoda else None
        A(
            f"- {case['case']}: `reference_simulate` at rtol {cc['rtol']:g} agrees with our "
            f"reference to {fmt_e(cc['max_impact_diff'])} s over all impacts "
            f"({fmt_e(cc.get('first_half_max'))} s over the first half); the independent "
            f"user-script solve_ivp LSODA run at rtol {tight['rtol']:.0e} agrees to "
            f"{fmt_e(tight['err_impact'])} s."
            if tight
            else ""
        )
    A("")
    for case in cases:
        cc = case["reference"]["cross_check"]
        lsoda = [r for r in case["results"]["scipy_lsoda"]["rows"] if r["ok"] and r["err_impact"]]
        if not lsoda or cc["max_impact_diff"] is None or not math.isfinite(cc["max_impact_diff"]):
            continue
        if cc["max_impact_diff"] > 10 * lsoda[-1]["err_impact"] and "late_spacing_dev_ref" in cc:
            A(
                f"In the {case['case']} case the first number is much larger than the second, "
                "and the difference is in `reference_simulate`: when an impact falls within "
                "1e-12 t of a breakpoint t_j + T (on the settled T-periodic orbit every impact "
                "does) it applies the impact at the breakpoint (`t_imp - t <= _time_tol(t)` in "
                "`engine/reference.py`), which freezes the phase of its orbit. Over the last "
                "six impacts its impact spacing differs from T by at most "
                f"{fmt_e(cc['late_spacing_dev_cross'])} s (snapped to the breakpoints), ours by "
                f"{fmt_e(cc['late_spacing_dev_ref'])} s (the integration error). Either way "
                "the reference uncertainty is far below the 1e-9 s target."
            )
            A("")
    return L


# --------------------------------------------------------------------------------------------
def budget_section(budgets: list[dict]) -> list[str]:
    """The per-step budget of the compiled kernel (benchmarks/step_budget.py), both cases."""
    L = ["", "## Where a step's time goes (compiled engine, default options)", ""]
    A = L.append
    A(
        "Measured by `benchmarks/step_budget.py` in this run (the method is in its docstring): "
        "the run's own accepted steps replayed in compiled loops, each part alone; the kernel "
        "and `simulate` timed whole (least disturbed of 7 rounds, CPU time). Microseconds per "
        "accepted step; 'stages' are all the run's right-hand sides (the event steps' Newton "
        "iterations and the rejected steps included) with their history lookups; "
        "'bookkeeping' is the kernel's time less stages and event search (the step loop, the "
        "breakpoint heap, storing the steps, the events and their records)."
    )
    A("")
    A(
        "| case | steps | rhs per step | simulate | kernel | stages | of which history "
        "lookups | rhs without lookup [ns] | event search | bookkeeping | wrapper |"
    )
    A("|---|---|---|---|---|---|---|---|---|---|---|")
    for b in budgets:
        k = b["kernel_us"]
        A(
            f"| {b['case']} | {b['n_steps']} | {b['fev_per_step']:.1f} | "
            f"{b['simulate_us']:.2f} | {k:.2f} | {b['stages_us']:.2f} "
            f"({100 * b['stages_us'] / k:.0f} %) | {b['lookups_us']:.2f} | "
            f"{b['rhs_us'] * 1e3:.0f} | {b['event_search_us']:.2f} "
            f"({100 * b['event_search_us'] / k:.0f} %) | {b['bookkeeping_us']:.2f} "
            f"({100 * b['bookkeeping_us'] / k:.0f} %) | {b['wrapper_us']:.2f} |"
        )
    A("")
    return L


def run_sweep_benchmark(res_dir: Path, quick: bool) -> list[dict]:
    """benchmarks/bench_sweep.py in fresh processes (own worker pools): the sweep target over
    omega/alpha, and a sweep across the stop position through chatter and contact."""
    rows = []
    specs = [
        ("sweep.json", ["--n", "40" if quick else "1000", "--repeat", "3" if quick else "9"]),
        (
            "sweep_chatter.json",
            [
                "--param",
                "s",
                "--lo",
                "-0.002",
                "--hi",
                "0.0005",
                "--x0",
                "-0.002",
                "--n",
                "20" if quick else "200",
                "--repeat",
                "1",
            ],
        ),
    ]
    for name, extra in specs:
        out = res_dir / name
        cmd = [sys.executable, str(HERE / "bench_sweep.py"), *extra, "--json", str(out)]
        print("sweep:", " ".join(cmd[1:]))
        subprocess.run(cmd, check=True, cwd=ROOT)
        rows.append(json.loads(out.read_text()))
    return rows


def sweep_section(rows: list[dict], quick: bool) -> list[str]:
    L = ["", "## Sweep", ""]
    A = L.append
    A(
        "`python benchmarks/bench_sweep.py` (run by this command): `vi.sweep(preset('paper-1dof'), "
        "NAME, linspace(LO, HI, N))`, 300 forcing periods per point (268 transient, 32 kept), "
        "local worker processes, everything a user waits for (pool start, runs, per-point "
        "summaries: settling time, period detection, grazing measures; the dataset). Target "
        '(issue "Speed"): 1000 values of omega/alpha in under 20 s on 2 cores. The second row '
        "sweeps the stop position s across chatter, resting on the stop and period-n motion "
        "(start x0 = -0.002 below every stop), which the compiled engine runs too."
    )
    A("")
    A(
        "| sweep | points | workers | load at the end | wall [s] | CPU [s] | CPU per point: "
        "simulate / summary [ms] | classes | engines | target |"
    )
    A("|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        is_target = row.get("param", "omega_ratio") == "omega_ratio"
        if not is_target:
            met = "(no target)"
        elif quick:
            met = "not measured (--quick)"
        else:
            ok = row["wall_s"] < row["target_s"] and row["n"] >= 1000
            met = "< 20 s: met" if ok else "< 20 s: **not met**"
        cls = ", ".join(f"{k} {v}" for k, v in sorted(row["classes"].items()))
        eng = ", ".join(f"{k} {v}" for k, v in sorted(row["engines"].items()))
        what = f"{row.get('param', 'omega_ratio')} {row['lo']:g} .. {row['hi']:g}"
        if row.get("x0") is not None:
            what += f", x0 = {row['x0']:g}"
        A(
            f"| {what} | {row['n']} | {row['workers']} | {row['load']:.1f} | {row['wall_s']:.1f} | "
            f"{row['cpu_s']:.1f} | {row['simulate_ms_per_point']:.1f} / "
            f"{row['summary_ms_per_point']:.1f} | {cls} | {eng} | {met} |"
        )
    A("")
    A(
        "Per-point summaries against the point's simulation (CPU, three serial passes over a "
        "sample of the points, each point's median; the worst point is the largest ratio of a "
        "point's medians; target <= 10 %) and the parallel efficiency on 2 local workers (the sum "
        "of the points' single-process times over workers x the sweep's wall time, everything "
        "a user waits for; the median of interleaved pairs; target >= 90 %). Beside it: the "
        "bound the pool's chunks allow for these point times (the imbalance at the end), the "
        "pool's start and the parent's checks of every point (inside the wall time), the CPU "
        "ratio (serial pass over the parallel sweep's CPU, which the wall-clock efficiency "
        "cannot exceed), split into the points' own CPU (the serial pass's CPU over the same "
        "points' CPU inside the workers, as each worker measured its chunks: below 100 % when "
        "two computing at once slow each other, the machine's part) and the software's part (the "
        "CPU ratio if the points took their serial CPU in the workers: forks, pipes, pickling, "
        "the parent's checks and dataset, the workers' exits), and the load:"
    )
    A("")
    A(
        "| sweep | summary / simulate | worst point | efficiency (runs) | schedule bound | "
        "pool start [s] | checks [s] | CPU ratio | points' own CPU | software's part | "
        "load before / after |"
    )
    A("|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        what = f"{row.get('param', 'omega_ratio')} {row['lo']:g} .. {row['hi']:g}"
        share = row.get("summary_share")
        share_s = "-" if share is None else f"{100 * share:.1f} %"
        if share is not None:
            share_s += (
                " (met)" if share <= row.get("summary_share_target", 0.10) else " (**not met**)"
            )
        worst = row.get("summary_share_worst")
        worst_s = "-" if worst is None else f"{100 * worst:.1f} %"
        eff = row.get("efficiency") or {}
        if eff:
            runs = ", ".join(f"{100 * r:.0f}" for r in eff.get("runs", []))
            ok = eff["efficiency"] >= eff.get("target", 0.90)
            eff_s = f"{100 * eff['efficiency']:.1f} % ({runs}) {'(met)' if ok else '(**not met**)'}"
            nan = float("nan")
            g = {k: eff.get(k, nan) for k in ("balance_bound", "start_s", "checks_s")}
            g.update({k: eff.get(k, nan) for k in ("cpu_efficiency", "load_before", "load_after")})
            g.update({k: eff.get(k, nan) for k in ("kernel_ratio", "software_bound")})
            rest = (
                f"{100 * g['balance_bound']:.1f} % | {g['start_s']:.3f} | {g['checks_s']:.3f} | "
                f"{100 * g['cpu_efficiency']:.1f} % | {100 * g['kernel_ratio']:.1f} % | "
                f"{100 * g['software_bound']:.1f} % | "
                f"{g['load_before']:.1f} / {g['load_after']:.1f}"
            )
        else:
            eff_s, rest = "not measured", "- | - | - | - | - | - | -"
        A(f"| {what} | {share_s} | {worst_s} | {eff_s} | {rest} |")
    A("")
    return L


def run_general_benchmark(res_dir: Path, quick: bool) -> dict:
    """benchmarks/bench_general.py in a fresh process: a new general model's compile time and
    the paper's models written as general models against the built-in ones (issue 12)."""
    out = res_dir / "general.json"
    extra = ["--repeat", "3", "--compiles", "1", "--no-kernel"] if quick else []
    cmd = [sys.executable, str(HERE / "bench_general.py"), *extra, "--json", str(out)]
    print("general:", " ".join(cmd[1:]))
    subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="reduced sweep into a scratch directory (docs/ is not touched)",
    )
    ap.add_argument("--out", type=Path, default=None, help="output directory for --quick")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    if args.quick:
        out = args.out or Path(tempfile.mkdtemp(prefix="vi-bench-"))
        res_dir, doc_path, png_path = (
            out / "results",
            out / "performance.md",
            out / "performance_work_precision.png",
        )
    else:
        res_dir = HERE / "results"
        doc_path = ROOT / "docs" / "performance.md"
        png_path = ROOT / "docs" / "performance_work_precision.png"
    res_dir.mkdir(parents=True, exist_ok=True)
    command = f"{sys.executable} benchmarks/run_all.py" + (" --quick" if args.quick else "")

    machine = machine_facts()
    print("machine:", machine["cpu"], machine["versions"])
    compile_info = numba_compile_times()
    print("numba compile:", compile_info)
    machine["compile"] = compile_info
    machine["load_average_start"] = machine.pop("load_average")
    (res_dir / "machine.json").write_text(json.dumps(machine, indent=2))

    cases = []
    for key, spec in CASES.items():
        case = run_case(key, spec, quick=args.quick)
        case["ratios"] = ratios(case)
        (res_dir / f"{key}.json").write_text(json.dumps(case, indent=2, default=float))
        cases.append(case)
    plot(cases, png_path)
    budgets = []
    for key in CASES:
        b = step_budget(key)
        print("\n".join(step_budget_lines(b)))
        budgets.append(b)
    (res_dir / "step_budget.json").write_text(json.dumps(budgets, indent=2))
    sweep_row = run_sweep_benchmark(res_dir, quick=args.quick)
    general = run_general_benchmark(res_dir, quick=args.quick)
    total = time.perf_counter() - t_start
    try:
        machine["load_average_end"] = os.getloadavg()
    except OSError:
        machine["load_average_end"] = None
    (res_dir / "machine.json").write_text(json.dumps(machine, indent=2))
    write_doc(doc_path, cases, machine, compile_info, command, total, png_path.name)
    with open(doc_path, "a", encoding="utf-8") as fh:
        fh.write("\n".join(budget_section(budgets)) + "\n")
        fh.write("\n".join(sweep_section(sweep_row, quick=args.quick)) + "\n")
        fh.write("\n".join(general_section(general)) + "\n")
        fh.write("\n".join(friction_block(args.quick)) + "\n")
        # measured by hand (A/B of kernel versions), not by this script: kept in its own file
        fh.write("\n" + KERNEL_STRUCTURE.read_text(encoding="utf-8"))
    print(f"wrote {doc_path}, {png_path}, {res_dir}/*.json in {total:.0f} s")
    for case in cases:
        for k, v in case["ratios"].items():
            print(case["case"], k, fmt_r(v["ratio"]), v["kind"])


if __name__ == "__main__":
    main()
