"""Settling times and classes of a general model's sweep against the built-in model's (issue 12).

examples/paper_1dof.toml is the paper's 1-DOF system written as a general model: its loop gain
Q = k2 q / m is the built-in model's q (k2 = m = 1), its delay T = 2 pi / w the forcing
period. A general sweep over Q and the built-in sweep over q at the same values, with the same
window and mu = 1e-6 (the built-in model's), must give the same classes and settling times.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.models.general import load_general_model
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
GAINS = [-0.1, -0.01, 0.0, 0.1, 0.3]
WINDOW = dict(transient_periods=60, periods_kept=8, keep=16)


@pytest.fixture(scope="module")
def both():
    general = load_general_model(EXAMPLES / "paper_1dof.toml")
    builtin = vi.preset("paper-1dof")
    assert builtin.mu == 1e-6
    g = vi.sweep(
        general,
        "Q",
        GAINS,
        workers=1,
        progress=False,
        settings=SweepSettings(**WINDOW, mu=builtin.mu, period="T"),
    )
    b = vi.sweep(builtin, "q", GAINS, workers=1, progress=False, settings=SweepSettings(**WINDOW))
    return g, b


def test_a_general_sweep_over_the_loop_gain_settles_as_the_built_in_model(both):
    """The settling time of x agrees with the built-in model's to 5e-7 s at every gain.

    Why 5e-7 s: the two engines' impacts agree to ~1e-12 s, so their displacements agree to
    ~1e-13 m (|v| < 0.03 m/s). The settling time is the last root of
    |x(t) - x(t - T)| = mu = 1e-6 m, where that difference oscillates at the forcing frequency
    (w ~ 2.8 rad/s) with an amplitude of order mu: its slope there is of order w mu ~ 3e-6 m/s,
    and a change of 2e-13 m in the difference (x at t and at t - T) moves the root by
    ~7e-8 s; 5e-7 s leaves a margin for a smaller slope. The velocity state has no settling time
    (NaN), the unsettled points (irregular motion) are NaN in both.
    """
    g, b = both
    tg = g.settling_time.sel(dof="x").values
    tb = b.settling_time.isel(dof=0).values
    assert np.array_equal(np.isnan(tg), np.isnan(tb))
    settled = ~np.isnan(tb)
    assert settled.sum() >= 3 and (~settled).sum() >= 1  # both cases are tested
    assert len(set(np.round(tb[settled], 3))) == settled.sum()  # the gain changes the time
    np.testing.assert_allclose(tg[settled], tb[settled], rtol=0.0, atol=5e-7)
    assert np.all(np.isnan(g.settling_time.sel(dof="v").values))


def test_a_general_sweep_over_the_loop_gain_has_the_built_in_classes(both):
    """Class, period and impact count per point are the built-in sweep's (period-1, irregular)."""
    g, b = both
    assert [str(c) for c in g.classification.values] == [str(c) for c in b.classification.values]
    assert {str(c) for c in b.classification.values} == {"period-1", "irregular"}
    assert np.array_equal(g.period_n.values, b.period_n.values)
    assert np.array_equal(g.n_impacts.values, b.n_impacts.values)


def test_a_general_sweep_without_mu_has_no_settling_time():
    """No SweepSettings.mu and no parameter named mu: the settling time is NaN, not a guess."""
    general = load_general_model(EXAMPLES / "paper_1dof.toml")
    s = SweepSettings(transient_periods=20, periods_kept=2, keep=2)
    ds = vi.sweep(general, "Q", [-0.01], workers=1, progress=False, settings=s)
    assert np.all(np.isnan(ds.settling_time.values))
    assert str(ds.classification.values[0]) != "failed"


def test_a_model_without_a_delay_settles_over_the_sweep_period():
    """examples/soft_stop.toml has no delay and no declared stop: every state's settling time
    is vi.settling_time's over the forcing period 2 pi / w of a direct run (the same run: equal
    to round-off of the root search, 1e-9 s)."""
    soft = load_general_model(EXAMPLES / "soft_stop.toml").replace(w=1.8)
    assert not soft.delay_values()
    s = SweepSettings(transient_periods=146, periods_kept=4, keep=4, mu=1e-6)
    forces = [0.1, 0.3]  # 0.3: a few contacts early on, then free decay to the forced motion
    ds = vi.sweep(soft, "F", forces, workers=1, progress=False, settings=s)
    period = 2 * math.pi / 1.8
    for i, f in enumerate(forces):
        m = soft.replace(F=f)
        traj = vi.simulate(m, 150 * period, options=DEFAULT_OPTIONS)
        want = vi.settling_time(traj, 1e-6, period=period)
        assert want.names == tuple(m.states)
        assert all(v is not None for v in want.per_dof)
        np.testing.assert_allclose(ds.settling_time[i].values, want.per_dof, rtol=0, atol=1e-9)
