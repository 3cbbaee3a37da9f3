"""The sweep's 'stick-slip' class against the closed-form stick condition of a friction element.

The paper's 2-DOF system (eq. 18) with the stop out of reach (s = 10 m) and the loop off: while
the friction element between the masses sticks, x1 = x2 = x and the pair is one linear
oscillator, (m1 + m2) x'' + (c1 + c2) x' + k1 x = P0 cos(omega t), and the force the element
carries is what mass 2 needs to follow, F = m2 x'' + c2 x' (the spring k2 between the masses is
unstretched). The element sticks as long as |F| <= f, so

* from rest, if f exceeds max |F(t)| of the stuck motion from rest over the whole run, the
  element never slips: the kept window is all sticking (``stick_fraction`` = 1);
* if f is below the amplitude F_ss = X omega sqrt((m2 omega)^2 + c2^2) of the force in the
  stuck steady state (X = P0 / |k1 - (m1 + m2) omega^2 + i (c1 + c2) omega|), the element
  cannot stay stuck for a whole window once the stuck transient has died (it is ~e^-6 after
  the 20 transient periods), so it slips inside the window (``stick_fraction`` < 1);

and in both cases it sticks at some time, so the point is 'stick-slip', never 'chatter' (there
is no stop in reach). Without friction the same point is 'no impact'.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import CHATTER_IMPACTS_PER_PERIOD, CLASSIFICATIONS, SweepSettings

SETTINGS = SweepSettings(transient_periods=20, periods_kept=10, keep=4)


def stuck_force_from_rest(model, t):
    """F(t) = m2 x'' + c2 x' of the stuck pair from rest at x = 0 (closed form)."""
    M, c, k, P0, w = model.m1 + model.m2, model.c1 + model.c2, model.k1, model.P0, model.omega
    d = (k - M * w * w) ** 2 + (c * w) ** 2
    A, B = P0 * (k - M * w * w) / d, P0 * c * w / d  # x_p = A cos wt + B sin wt
    sig = c / (2 * M)
    wd = math.sqrt(k / M - sig * sig)
    C = -A
    D = (sig * C - w * B) / wd  # x(0) = 0, x'(0) = 0
    e = np.exp(-sig * t)
    x = A * np.cos(w * t) + B * np.sin(w * t) + e * (C * np.cos(wd * t) + D * np.sin(wd * t))
    v = w * (B * np.cos(w * t) - A * np.sin(w * t)) + e * (
        (wd * D - sig * C) * np.cos(wd * t) - (wd * C + sig * D) * np.sin(wd * t)
    )
    a = (P0 * np.cos(w * t) - c * v - k * x) / M
    return model.m2 * a + model.c2 * v


def steady_force_amplitude(model):
    M, c, w = model.m1 + model.m2, model.c1 + model.c2, model.omega
    X = model.P0 / math.hypot(model.k1 - M * w * w, c * w)
    return X * w * math.hypot(model.m2 * w, model.c2)


@pytest.fixture(scope="module")
def base():
    return vi.preset("paper-2dof", s=10.0, f=0.0)


def test_stick_slip_class_follows_the_closed_form_stick_condition(base):
    t_end = (SETTINGS.transient_periods + SETTINGS.window) * base.T
    t = np.linspace(0.0, t_end, 200_001)
    f_never_slips = 1.02 * float(np.max(np.abs(stuck_force_from_rest(base, t))))
    f_ss = steady_force_amplitude(base)
    # the margins (2 % above the bound, 10 % below the amplitude) are far above the event
    # location's error (~1e-9 s, the friction law held to rtol 1e-12 in test_friction.py)
    values = [0.0, 0.9 * f_ss, f_never_slips]
    ds = vi.sweep(base, "f", values, settings=SETTINGS, progress=False)
    cls = [str(c) for c in ds["classification"].values]
    frac = ds["stick_fraction"].values
    assert cls == ["no impact", "stick-slip", "stick-slip"]
    assert frac[0] == 0.0
    assert 0.0 < frac[1] < 1.0
    assert frac[2] == 1.0
    # and the run at f above the bound indeed never slips (the condition, not only the class)
    tr = vi.simulate(base.replace(f=f_never_slips), t_end)
    assert [e.kind for e in tr.events] == ["stick"]


def test_friction_sticking_with_impacts_is_not_chatter():
    # the paper's 2-DOF case with friction f = 0.1 N: one impact on the stop per period and a
    # stick phase in each (the friction law is held in tests/analytic/test_friction.py); the
    # point sticks, it does not chatter (fewer than CHATTER_IMPACTS_PER_PERIOD impacts per
    # period, no rest on the stop)
    model = vi.preset("paper-2dof")
    ds = vi.sweep(model, "f", [0.1], settings=SETTINGS, progress=False)
    assert str(ds["classification"].values[0]) == "stick-slip"
    assert float(ds["n_impacts_per_period"].values[0]) < CHATTER_IMPACTS_PER_PERIOD
    assert 0.0 < float(ds["stick_fraction"].values[0]) <= 1.0
    assert "stick-slip" in CLASSIFICATIONS
