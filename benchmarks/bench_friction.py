"""The friction and supervised cases (issue 15): the Python engine against the compiled one.

    PYTHONPATH=src python benchmarks/bench_friction.py [--repeat N] [--json PATH]
    PYTHONPATH=src python benchmarks/bench_friction.py --markdown PATH   (the block of a JSON)

prints a Markdown block (:func:`friction_section`, for docs/performance.md as the section
"Friction and supervised cases") with, for each case, the wall time of the Python engine and
of the compiled one (same process, interleaved, medians; the compiled kernels loaded from the
cache first), the ratio, the steps, rejected steps and right-hand sides of the run, which engine
``vi.simulate`` picks (engine='auto') and whether the two runs are the same to the bit:

* the paper's 2-DOF system with Coulomb friction f = 0.05 N between the masses, q = -0.05,
  200 s from rest (slips and refused sticks; the case issue 15 names),
* the same with f = 0.1 N (a stick phase every period),
* the paper's supervisor scenario: 1-DOF, q = -0.01, ``loop='supervised'``, a kick of
  0.005 m/s at t = 100 s, 200 s (on during the transient, off once periodic, on after the kick,
  off again).

``--json PATH`` also writes the measurements (what :func:`friction_section` reads).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

import vibroimpact as vi

#: (label, preset, parameters, t_end, simulate keywords)
CASES = (
    ("2-DOF, f = 0.05 N, q = -0.05, 200 s", "paper-2dof", {"f": 0.05, "q": -0.05}, 200.0, {}),
    ("2-DOF, f = 0.1 N, q = -0.05, 200 s", "paper-2dof", {"f": 0.1, "q": -0.05}, 200.0, {}),
    (
        "1-DOF supervised, q = -0.01, kick at 100 s, 200 s",
        "paper-1dof",
        {"q": -0.01},
        200.0,
        {"loop": "supervised", "kicks": (vi.Kick(t=100.0, dv=0.005),)},
    ),
)


def _same(a: vi.Trajectory, b: vi.Trajectory) -> bool:
    """Whether two runs are the same to the bit (steps, interpolants, impacts, events)."""
    arrays = ("t0", "h", "y0", "F", "loop_intervals")
    return (
        a.events == b.events
        and all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays)
        and np.array_equal(a.impacts.t, b.impacts.t)
        and np.array_equal(a.impacts.v_minus, b.impacts.v_minus)
        and a.info["n_fev"] == b.info["n_fev"]
        and a.info["n_rejected"] == b.info["n_rejected"]
    )


def measure(repeat: int) -> dict:
    """All the measurements, as a JSON-able dict."""
    load_start = os.getloadavg()
    rows = []
    for label, preset, params, t_end, kw in CASES:
        model = vi.preset(preset, **params)
        auto = vi.simulate(model, t_end, **kw)  # loads (or compiles) the kernels
        times = {"python": [], "compiled": []}
        runs = {}
        for _ in range(repeat):
            for engine in ("python", "compiled"):
                t0 = time.perf_counter()
                runs[engine] = vi.simulate(model, t_end, engine=engine, **kw)
                times[engine].append(time.perf_counter() - t0)
        py, co = runs["python"], runs["compiled"]
        rows.append(
            {
                "case": label,
                "python_s": statistics.median(times["python"]),
                "compiled_s": statistics.median(times["compiled"]),
                "steps": int(co.n_steps),
                "rejected": int(co.info["n_rejected"]),
                "fev": int(co.info["n_fev"]),
                "impacts": len(co.impacts),
                "events": {k: sum(e.kind.value == k for e in co.events) for k in _KINDS},
                "auto_engine": auto.info["engine"],
                "fallback": auto.info.get("fallback"),
                "identical": _same(py, co),
            }
        )
    return {
        "repeat": repeat,
        "rows": rows,
        "load_average": [load_start, os.getloadavg()],
        "command": "PYTHONPATH=src python benchmarks/bench_friction.py",
    }


_KINDS = ("stick", "slip", "loop_on", "loop_off")


def friction_section(data: dict) -> list[str]:
    """The Markdown lines of the measurements ``data`` (:func:`measure`)."""
    la = data["load_average"]
    L = ["", "## Friction and supervised cases", ""]
    L.append(
        f"`{data['command']}` (medians of {data['repeat']} interleaved runs per engine, one "
        f"process; load average {la[0][0]:.1f} at the start, {la[1][0]:.1f} at the end): runs "
        "with friction elements and the supervised loop are compiled (issue 15; before, both "
        "fell back to the Python engine). `auto` is the engine `vi.simulate` picks; "
        "'bitwise' says whether the compiled run is the Python run to the bit."
    )
    L += [
        "",
        "| case | Python engine | compiled | ratio | steps (rejected) | right-hand sides "
        "| stick / slip / on / off | auto | bitwise |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        ev = " / ".join(str(r["events"][k]) for k in _KINDS)
        L.append(
            f"| {r['case']} | {r['python_s']:.2f} s | {r['compiled_s'] * 1e3:.1f} ms "
            f"| {r['python_s'] / r['compiled_s']:.0f}x | {r['steps']} ({r['rejected']}) "
            f"| {r['fev']} | {ev} | {r['auto_engine']} | {'yes' if r['identical'] else 'NO'} |"
        )
    fb = [r for r in data["rows"] if r["fallback"]]
    for r in fb:
        L.append(f"\n{r['case']}: falls back ({r['fallback']}).")
    L.append("")
    return L


def friction_block(quick: bool = False) -> list[str]:
    """Measure and return the Markdown lines (run_all.py: one repeat with ``--quick``, else 5)."""
    return friction_section(measure(1 if quick else 5))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed runs per case and engine")
    parser.add_argument("--json", type=Path, default=None, help="write the measurements here")
    parser.add_argument("--markdown", type=Path, default=None,
                        help="print the block of an earlier --json file and exit")  # fmt: skip
    args = parser.parse_args()
    if args.markdown is not None:
        data = json.loads(args.markdown.read_text())
    else:
        data = measure(args.repeat)
        if args.json is not None:
            args.json.write_text(json.dumps(data, indent=2))
    print("\n".join(friction_section(data)))


if __name__ == "__main__":
    main()
