"""Convergence of the engine: the error falls at the method's order, impacts included.

Oracle: the same engine at rtol = 1e-13 (its own error is ~1e-14, below every level tested).
"""

from __future__ import annotations

import numpy as np
import pytest

import tolerances as tol
import vibroimpact as vi


@pytest.fixture(scope="module")
def case():
    """The paper's 1-DOF model with a loop, and its run at rtol = 1e-13 (the oracle)."""
    model = vi.preset("paper-1dof", q=-0.01, p=0.2)
    ref = vi.simulate(model, 20.0, rtol=1e-13, atol=1e-16)
    return model, ref


def errors(tr, ref):
    """Largest errors of the impact times and of v_minus of ``tr`` against ``ref``."""
    n = len(ref.impacts)
    assert len(tr.impacts) == n
    return (
        np.max(np.abs(tr.impacts.t - ref.impacts.t)),
        np.max(np.abs(tr.impacts.v_minus - ref.impacts.v_minus)),
    )


def test_fixed_step_error_falls_at_eighth_order(case):
    """Fixed step error falls at eighth order."""
    # tolerances so loose that the controller never shortens a step: every step is max_step
    # (except where an event cuts it), so the error is C h^8 and halving h divides it by 256.
    # Every breakpoint exact: adaptive ones skip the j whose jump can matter less than
    # atol / 100 (1e-4 here, far above this error), which then falls slower (ratio 27)
    model, ref = case
    errs = []
    for n_per_delay in (6, 12):
        opts = vi.SolverOptions(
            rtol=1e-2, atol=1e-2, max_step=model.T / n_per_delay, adaptive_breakpoints=False
        )
        errs.append(errors(vi.simulate(model, 20.0, options=opts), ref))
    ratio_t = errs[0][0] / errs[1][0]
    ratio_v = errs[0][1] / errs[1][1]
    # observed ~2^8; 2^7 allows for the pre-asymptotic range, and order <= 6 would fail
    assert ratio_t > 2**7, ratio_t
    assert ratio_v > 2**7, ratio_v


def test_error_follows_the_tolerance(case):
    """Error follows the tolerance."""
    model, ref = case
    rtols = (1e-6, 1e-9)
    errs = [errors(vi.simulate(model, 20.0, rtol=r, atol=r * 1e-3), ref)[0] for r in rtols]
    # tolerance proportionality: three decades of rtol give about three decades of error;
    # we ask for at least two, and for the error at rtol = 1e-9 to be below 1e-9
    assert errs[0] / errs[1] > 1e2
    assert errs[1] < tol.IMPACT_TIME_PER_RTOL * rtols[1]
