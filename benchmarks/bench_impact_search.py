"""How often the impact search needs the eigenvalues, and what the kernel costs per tolerance.

Usage::

    PYTHONPATH=src python benchmarks/bench_impact_search.py count [CASE ...]   (also general-CASE)
    PYTHONPATH=src python benchmarks/bench_impact_search.py time CASE RTOL [ROUNDS] [CALLS]

``count`` runs the Python twin (the same steps as the compiled kernel, to the bit) on CASE
(``1dof``: ``preset("paper-1dof", q=-0.01)``, 150 s; ``2dof``: ``preset("paper-2dof",
q=-0.05)``, 200 s) at rtol 1e-6 .. 1e-12 (atol = 1e-3 rtol), records the gap polynomial of
every stop at every call of the impact search, and prints per tolerance: the steps, the
searches (calls times free stops), and how many of them take the eigenvalue route under the
triangle bound the kernel used before (``old``, reimplemented below) and under the kernel's
``_search_route`` (``new``), with the new route's split into clear / monotone. ``general-1dof`` and
``general-2dof`` run the same cases written as general models (``examples/paper_*.toml``) in the
general engine's Python twin, whose impact search is the same kernel function.

``time`` times the compiled kernel on CASE at RTOL (``time.process_time``, the least disturbed
of ROUNDS rounds of CALLS calls) and prints ``CASE RTOL ms_per_call steps``. Compare two
versions by running each from its own copy of the sources, interleaved (``farm-bench --vs``).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import vibroimpact as vi
from vibroimpact.engine import _kernels as K
from vibroimpact.engine import integrator as I
from vibroimpact.engine.history import power_coefficients

CASES = {"1dof": ("paper-1dof", -0.01, 150.0), "2dof": ("paper-2dof", -0.05, 200.0)}
RTOLS = (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


def _options(rtol: float) -> vi.SolverOptions:
    return vi.SolverOptions(rtol=rtol, atol=1e-3 * rtol)


def _old_route(c: np.ndarray, y0: np.ndarray, F: np.ndarray, d: int) -> int:
    """The triangle bound the kernel used before _search_route (0 eig, 1 clear, 2 monotone)."""
    mag = 0.0 + abs(y0[d])
    for q in range(F.shape[0]):
        mag += abs(F[q, d])
    s1 = 0.0
    for r in range(1, 8):
        s1 += abs(c[r])
    if c[0] - s1 > 1e-12 * (abs(c[0]) + s1 + mag):
        return 1
    d0 = abs(c[1])
    sd1 = 0.0
    for r in range(2, 8):
        sd1 += r * abs(c[r])
    return 2 if d0 - sd1 > 1e-6 * (d0 + sd1) + 1e-300 else 0


def searches(case: str, rtol: float) -> tuple[int, list]:
    """(steps, [(c, y0, F, dof), ...]) for every free stop at every impact search of the run."""
    name, q, t_end = CASES[case]
    seen = []
    original = I._Integrator.first_impact

    def record(self, y0, F):
        coef = power_coefficients(y0, F)
        for j, st in enumerate(self.sys.stops):
            if j in self.mode.contact:
                continue
            c = -st.side * coef[:, st.dof]
            c[0] = st.side * (st.position - y0[st.dof])
            seen.append((c, y0.copy(), F.copy(), st.dof))
        return original(self, y0, F)

    I._Integrator.first_impact = record
    try:
        traj = vi.simulate(vi.preset(name, q=q), t_end, options=_options(rtol), engine="python")
    finally:
        I._Integrator.first_impact = original
    return traj.n_steps, seen


def general_searches(case: str, rtol: float) -> tuple[int, list]:
    """:func:`searches` for the case written as a general model (examples/paper_*.toml).

    The general kernels' Python twin calls the built-in kernel's impact search
    (``_kernels.first_impact``); its gap coefficients are formed here as that search forms them.
    """
    from pathlib import Path

    from vibroimpact.engine import general as G
    from vibroimpact.models.general import load_general_model

    name, _, t_end = CASES[case]
    path = Path(__file__).resolve().parent.parent / "examples" / f"{name.replace('-', '_')}.toml"
    model = load_general_model(path)
    twin = G.python_kernels()
    original = twin._first_impact
    seen = []

    def record(y0, F, dof, pos, side, P, shortcut, mask, grounded):
        for j in range(dof.shape[0]):
            if j < 62 and (mask >> j) & 1:
                continue
            d, sd = dof[j], side[j]
            c = np.empty(8)
            for r in range(1, 8):
                acc = P[r, 0] * y0[d]
                for i in range(1, 8):
                    acc = acc + P[r, i] * F[i - 1, d]
                c[r] = -sd * acc
            c[0] = sd * (pos[j] - y0[d])
            seen.append((c, y0.copy(), F.copy(), d))
        return original(y0, F, dof, pos, side, P, shortcut, mask, grounded)

    twin._first_impact = record
    try:
        traj = vi.simulate(model, t_end, options=_options(rtol), engine="python")
    finally:
        twin._first_impact = original
    return traj.n_steps, seen


def count(cases: list[str]) -> None:
    """Print the eigenvalue routes per tolerance for each case."""
    s = np.empty(40)
    dc = np.empty(7)
    print("case rtol steps searches eig_old eig_new clear_new monotone_new")
    for case in cases:
        for rtol in RTOLS:
            general = case.startswith("general-")
            steps, seen = (general_searches if general else searches)(case[8 * general :], rtol)
            old = np.zeros(3, int)
            new = np.zeros(3, int)
            for c, y0, F, d in seen:
                old[_old_route(c, y0, F, d)] += 1
                for k in range(7):
                    dc[6 - k] = (k + 1) * c[k + 1]
                new[K._search_route(c, dc, s)] += 1
            print(case, rtol, steps, len(seen), old[0], new[0], new[1], new[2], flush=True)


def timing(case: str, rtol: float, rounds: int, calls: int) -> None:
    """Print the least disturbed round's kernel time per call."""
    name, q, t_end = CASES[case]
    seen = []
    original = K.run

    def capture(*args):
        seen.append(args)
        return original(*args)

    K.run = capture
    try:
        vi.simulate(vi.preset(name, q=q), t_end, options=_options(rtol), engine="compiled")
    finally:
        K.run = original
    args = seen[0]
    out = K.run(*args)
    best = np.inf
    for _ in range(rounds):
        t0 = time.process_time()
        for _ in range(calls):
            K.run(*args)
        best = min(best, (time.process_time() - t0) / calls)
    print(case, rtol, f"{best * 1e3:.4f}", out[4])


def main(argv: list[str]) -> None:
    """Dispatch ``count`` or ``time`` (module docstring)."""
    if argv[1] == "count":
        count(argv[2:] or list(CASES))
    else:
        rounds = int(argv[4]) if len(argv) > 4 else 15
        calls = int(argv[5]) if len(argv) > 5 else 10
        timing(argv[2], float(argv[3]), rounds, calls)


if __name__ == "__main__":
    main(sys.argv)
