"""The compiled kernel alone: ``_kernels.run`` with the arguments ``simulate`` passes it.

Usage: ``PYTHONPATH=src python benchmarks/bench_kernel.py CASE [ROUNDS] [CALLS] [RTOL]`` with
CASE ``1dof`` (``preset("paper-1dof", q=-0.01)``, 150 s) or ``2dof`` (``preset("paper-2dof",
q=-0.05)``, 200 s); RTOL (default: the default options) sets rtol and atol = 1e-3 rtol, as
``run_all.py`` does. The arguments are captured from one ``vi.simulate`` call; then ROUNDS
rounds of CALLS calls each are timed with ``time.process_time``, and the least disturbed round
is printed: ``CASE ms_per_call steps``. Compare versions by running each in its own copy of the
sources with its own ``NUMBA_CACHE_DIR``, the processes interleaved
(benchmarks/kernel_structure.md).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import vibroimpact as vi
from vibroimpact.engine import _kernels as K

CASES = {"1dof": ("paper-1dof", -0.01, 150.0), "2dof": ("paper-2dof", -0.05, 200.0)}


def captured_arguments(case: str, rtol: float | None = None) -> tuple:
    """The arguments of the kernel call made by ``vi.simulate`` for ``case`` (and ``rtol``)."""
    name, q, t_end = CASES[case]
    seen = []
    original = K.run

    def capture(*args):
        seen.append(args)
        return original(*args)

    K.run = capture
    try:
        tol = {} if rtol is None else dict(rtol=rtol, atol=1e-3 * rtol)
        vi.simulate(vi.preset(name, q=q), t_end, **tol)
    finally:
        K.run = original
    return seen[0]


def main(argv: list[str]) -> None:
    """Time the kernel for the case named in ``argv`` and print the best round."""
    case = argv[1]
    rounds = int(argv[2]) if len(argv) > 2 else 15
    calls = int(argv[3]) if len(argv) > 3 else 10
    args = captured_arguments(case, float(argv[4]) if len(argv) > 4 else None)
    out = K.run(*args)
    best = np.inf
    for _ in range(rounds):
        t0 = time.process_time()
        for _ in range(calls):
            K.run(*args)
        best = min(best, (time.process_time() - t0) / calls)
    print(case, f"{best * 1e3:.4f}", out[4])


if __name__ == "__main__":
    main(sys.argv)
