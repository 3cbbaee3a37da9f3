"""The compiled kernel's record arrays growing many times in one run, against the Python twin.

``_kernels.run`` stores the steps, impacts and events in arrays it allocates small (256 steps,
64 impacts, 16 events, 16 breakpoint windows) and grows by doubling between passes of its step
loop, which never reassigns them (benchmarks/kernel_structure.md, "Per-step cost III"). A step,
impact or event written into an array the loop no longer holds, or a pass ended or resumed at
the wrong point, changes the recorded run or its step grid; the Python engine, the same
algorithm in plain Python with lists, must then differ from it. So every comparison is exact.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vibroimpact as vi
from same_run import assert_same_run  # tests/unit/same_run.py
from vibroimpact.engine.compiled import integrate_compiled
from vibroimpact.engine.integrator import integrate


@pytest.mark.parametrize(
    ("loop", "periods"), [("on", 40), pytest.param("off", 200, marks=pytest.mark.slow)]
)
def test_a_long_chattering_run_grows_every_record_and_agrees_to_the_bit(loop, periods):
    # s = -0.001: every period the mass chatters down onto the stop (some 20 impacts), rests and
    # is released, so the run's steps, impacts and events all outgrow their first arrays
    system = vi.preset("paper-1dof", s=-0.001, q=-0.01).system()
    # every breakpoint exact: the step count this run was sized for (2008 steps with the
    # adaptive default, below the 8 * 256 the growth check needs)
    options = dataclasses.replace(vi.SolverOptions(), rtol=1e-10, adaptive_breakpoints=False)
    args = dict(
        x0=np.array([-0.001]),
        v0=np.zeros(1),
        y_hist=np.array([-0.001, 0.0]),
        t_start=0.0,
        options=options,
        loop_mode=loop,
        kicks=(),
    )
    t_end = periods * system.period
    ref = integrate(system, t_end, **args)
    fast = integrate_compiled(system, t_end, **args)
    assert fast.info["engine"] == "compiled"
    # each record grows at least three times (doubling from 256 steps, 64 impacts, 16 events)
    assert ref.n_steps > 8 * 256 and len(ref.impacts) > 8 * 64 and len(ref.events) > 4 * 16
    assert_same_run(ref, fast)
