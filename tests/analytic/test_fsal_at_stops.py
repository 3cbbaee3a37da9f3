"""The last stage of a step that ends at a scheduled stop, reused as the next step's first.

DOP853's last stage f(t + h, y_new) is the next step's first (first same as last), but at a
stop it looked the delayed state up from the left at t + h - T and the next step needs it from
the right. ``integrator._Integrator.fsal_serves`` (and ``_kernels._fsal_serves``, the twin's
decision in the kernel; the twins' identity is tests/unit/test_compiled_engine.py's business)
keeps the stage where both lookups find the same step of the history and nothing else acts at
the stop. Checked here against the right-hand side recomputed from the right at every stop
where the stage is kept, on runs with impacts (whose breakpoints t_i + T put the lookup on the
history's jump) and with kicks.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine import integrator as integ
from vibroimpact.engine.options import Kick


def _check_stops(monkeypatch, model, t_end, options, kicks=()):
    """(kept, recomputed, worst): stops whose last stage was kept or recomputed, and the
    largest relative difference between a kept stage and f(t, y) looked up from the right."""
    last = {}
    rk, sliver = integ._Integrator.rk_step, integ._Integrator.sliver_step
    serves = integ._Integrator.fsal_serves

    def rk_step(self, t, y, f0, h):
        out = rk(self, t, y, f0, h)
        last["y"], last["k"] = out[0].copy(), out[1][integ._NS].copy()
        return out

    def sliver_step(self, t, y, f0, h):
        out = sliver(self, t, y, f0, h)
        last["y"], last["k"] = out[0].copy(), out[1][integ._NS].copy()
        return out

    counts = {"kept": 0, "recomputed": 0, "worst": 0.0}

    def fsal_serves(self, t):
        ok = serves(self, t)
        if ok:
            f_right = self.f(t, last["y"], 1)
            d = np.max(np.abs(f_right - last["k"])) / np.max(np.abs(f_right))
            counts["worst"] = max(counts["worst"], d)
            counts["kept"] += 1
        else:
            counts["recomputed"] += 1
        return ok

    monkeypatch.setattr(integ._Integrator, "rk_step", rk_step)
    monkeypatch.setattr(integ._Integrator, "sliver_step", sliver_step)
    monkeypatch.setattr(integ._Integrator, "fsal_serves", fsal_serves)
    vi.simulate(model, t_end, options=options, engine="python", kicks=kicks)
    return counts


@pytest.mark.parametrize(
    ("name", "q", "t_end", "rtol"),
    [("paper-1dof", -0.01, 40.0, 1e-7), ("paper-2dof", -0.05, 80.0, 1e-8)],
)
def test_a_kept_last_stage_is_the_first_stage_from_the_right(monkeypatch, name, q, t_end, rtol):
    """Where the stage is kept it equals f(t, y) recomputed with the right lookup at t - T to
    1e-13 relative (the two differ only in the forcing's rounding: the stage takes cos and sin
    from the step's angle-addition polynomials, the recomputation from libm; a lookup on the
    wrong side of an impact's jump differs by ~|G dv| / |f|: 0.019 (1-DOF) and 0.37 (2-DOF)
    here with the lookups' comparison left out of fsal_serves; 4e-15 and 1.5e-15 measured with
    it). Both kinds of stop occur: the breakpoints t_i + T, on the history's jump, are
    recomputed."""
    c = _check_stops(monkeypatch, vi.preset(name, q=q), t_end, vi.SolverOptions(rtol=rtol))
    assert c["worst"] <= 1e-13, c
    assert c["kept"] > 5 and c["recomputed"] > 5, c


def test_a_stop_with_a_kick_recomputes_the_first_stage(monkeypatch):
    """A kick at a stop changes the state: the stage is never kept there (the runs agree with
    the recomputation at the stops it keeps, as above)."""
    model = vi.preset("paper-1dof", q=-0.01)
    kicks = [Kick(t=3.3, dof=0, dv=0.002), Kick(t=7.1, dof=0, dx=0.0, dv=-0.001)]
    seen = []
    serves = integ._Integrator.fsal_serves

    def fsal_serves(self, t):
        ok = serves(self, t)
        if any(abs(t - k.t) <= 1e-12 for k in kicks):
            seen.append(ok)
        return ok

    monkeypatch.setattr(integ._Integrator, "fsal_serves", fsal_serves)
    vi.simulate(model, 12.0, options=vi.SolverOptions(rtol=1e-7), engine="python", kicks=kicks)
    assert seen == [False, False]
