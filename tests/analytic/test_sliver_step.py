"""The sliver step: a Bogacki-Shampine 3(2) step for the short steps clipped to a breakpoint.

On the paper's T-periodic orbits an impact at t_i falls next to the breakpoint t_(i-1) + T of
the impact one delay before (1e-9 .. 1e-5 s away, the orbit's drift), and each such sliver
cost a DOP853 step with its dense output (15 right-hand sides) for a length where a
third-order step is exact to rounding. ``integrator.SLIVER_FRACTION`` and ``SLIVER_ERROR``
decide when it is taken (both twins; the twins' identity is tests/unit/test_compiled_engine.py's
and the fuzz's business). Checked here against DOP853 itself (an independent method of order 8,
whose own error at these lengths is below the differences measured) and against the tight
reference run.
"""

from __future__ import annotations

import numpy as np

import vibroimpact as vi
from vibroimpact.engine import _kernels
from vibroimpact.engine import integrator as integ
from vibroimpact.engine.history import dense_eval


def _start(rtol=1e-8, atol=1e-11):
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(rtol=rtol, atol=atol)
    sim = integ._Integrator(model.system(), opts, "on", None, (), 0.0)
    x0, v0 = np.zeros(1), np.array([0.1])
    y, f0, _ = sim.start(10.0, x0, v0, np.concatenate([x0, v0]))
    return sim, opts, y, f0


def test_the_sliver_step_is_third_order_and_its_estimate_bounds_its_error():
    """The end state's error against a DOP853 step of the same length falls by 2^4 = 16 per
    halving of h (a third-order step: local error O(h^4); a wrong coefficient of the tableau
    makes it O(h^3) or O(h^2), ratios 8 or 4), the cubic Hermite interpolant's at theta = 1/2
    too, and the embedded estimate (of the second-order solution) is at least the RMS error of
    the kept third-order one on the same scale. h = 4e-2 .. 5e-3 s on the 1-DOF paper model
    from (x, v) = (0, 0.1): DOP853's own local error there is ~C h^9 ~ 1e-19 m, far below the
    differences (1e-7 .. 1e-10 m); ratios between 12 and 20 allow the next term of the
    expansion (measured 15.8 .. 16.1)."""
    sim, opts, y, f0 = _start()
    errs, mids = [], []
    for h in (4e-2, 2e-2, 1e-2, 5e-3):
        y_ref, K, _ = sim.rk_step(0.0, y, f0, h)
        F_ref = sim.dense(0.0, y, y_ref, K, h)
        y_new, _, F, est = sim.sliver_step(0.0, y, f0, h)
        scale = opts.atol + opts.rtol * np.maximum(np.abs(y), np.abs(y_new))
        assert est >= np.sqrt(np.mean(((y_new - y_ref) / scale) ** 2))
        errs.append(np.max(np.abs(y_new - y_ref)))
        mids.append(np.max(np.abs(dense_eval(0.5, y, F) - dense_eval(0.5, y, F_ref))))
    for e in (errs, mids):
        ratios = np.array(e[:-1]) / np.array(e[1:])
        assert np.all((ratios > 12.0) & (ratios < 20.0)), ratios


def test_slivers_leave_the_impact_times_within_a_percent_of_their_error():
    """The 1-DOF paper run (40 s, rtol 1e-8, the Python twin) with and without sliver steps
    (SLIVER_FRACTION 0: every step DOP853): the impact times differ by less than 1 % of the
    run's own impact-time error against the tight reference (rtol 1e-13, every breakpoint
    exact: 1.4e-10 s; the slivers' estimates are held below SLIVER_ERROR = 1 % of the
    tolerance, measured difference 1.4e-14 s), with fewer right-hand sides."""
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(rtol=1e-8, atol=1e-11)
    with_slivers = vi.simulate(model, 40.0, engine="python", options=opts)
    saved = integ.SLIVER_FRACTION
    try:
        integ.SLIVER_FRACTION = 0.0
        without = vi.simulate(model, 40.0, engine="python", options=opts)
    finally:
        integ.SLIVER_FRACTION = saved
    tight = vi.simulate(
        model,
        40.0,
        engine="compiled",
        options=vi.SolverOptions(rtol=1e-13, atol=1e-16, adaptive_breakpoints=False),
    )
    assert len(with_slivers.impacts) == len(without.impacts) == len(tight.impacts) > 10
    err = np.max(np.abs(without.impacts.t - tight.impacts.t))
    diff = np.max(np.abs(with_slivers.impacts.t - without.impacts.t))
    assert diff < 0.01 * err, (diff, err)
    assert with_slivers.info["n_fev"] < without.info["n_fev"]


def test_both_twins_use_the_same_sliver_constants():
    """The kernel's copies of the constants are the twin's (numba freezes module globals)."""
    assert _kernels._SLIVER_FRACTION == integ.SLIVER_FRACTION
    assert _kernels._SLIVER_ERROR == integ.SLIVER_ERROR
