"""Stability under the delay loop: the delayed spectrum (collocation) against the undelayed
monodromy, against mesh refinement, and against simulations started near the orbit."""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import (
    delayed_spectrum,
    find_periodic_orbit,
    floquet_multipliers,
    linearised_response,
    measured_contraction,
)


@pytest.fixture(scope="module")
def orbit0():
    return find_periodic_orbit(vi.preset("paper-1dof"))


def orbit_for(orbit0, **gains):
    return find_periodic_orbit(vi.preset("paper-1dof", **gains), guess=orbit0)


def test_zero_gain_spectrum_is_the_floquet_spectrum(orbit0):
    ds = delayed_spectrum(orbit0, N=24)
    mu = np.sort_complex(floquet_multipliers(orbit0))
    # without gains the delayed part of the spectrum is zero and the rest is the monodromy's
    np.testing.assert_allclose(np.sort_complex(ds.multipliers["A"][:2]), mu, atol=1e-10)
    assert ds.rate == pytest.approx(np.abs(mu[0]), abs=1e-5)


@pytest.mark.parametrize("gains", [{"q": -0.05}, {"p": 0.3, "q": -0.02}])
def test_spectrum_converges_under_refinement(orbit0, gains):
    orb = orbit_for(orbit0, **gains)
    errs = []
    ref = delayed_spectrum(orb, N=32, n_iter=10).multipliers
    for N in (8, 12, 16):
        m = delayed_spectrum(orb, N=N, n_iter=10).multipliers
        errs.append(max(abs(abs(m[c][0]) - abs(ref[c][0])) for c in ("A", "B")))
    # spectral convergence: each 4 more nodes gain more than a decade (observed: ~1e-4, 1e-6,
    # 1e-9), and N = 16 is converged to 1e-8
    assert errs[1] < errs[0] / 10 and errs[2] < errs[1] / 10, errs
    assert errs[2] < 1e-8
    a = delayed_spectrum(orb, N=16, n_iter=10).multipliers
    b = delayed_spectrum(orb, N=32, n_iter=10).multipliers
    for c in ("A", "B"):
        np.testing.assert_allclose(np.abs(a[c][:2]), np.abs(b[c][:2]), atol=1e-8)


@pytest.mark.parametrize(
    "gains", [{"q": -0.01}, {"q": -0.05}, {"q": 0.02}, {"p": 0.3}, {"p": 0.3, "q": -0.02}]
)
def test_linearised_map_predicts_the_simulated_impacts(orbit0, gains):
    model = vi.preset("paper-1dof", **gains)
    orb = orbit_for(orbit0, **gains)
    dv = -1e-7
    t0 = orb.t[0] + 5 * orb.period
    tr = vi.simulate(
        model,
        t0 + 16 * orb.period,
        t_start=t0,
        history=orb,
        x0=[model.s],
        v0=[orb.y_plus[0][1] + dv],
        rtol=1e-13,
        atol=1e-16,
    )
    d_sim = tr.impacts.v_minus[:15] - orb.v_minus[0]
    _, d_lin = linearised_response(orb, np.array([0.0, dv]), 15, N=16)
    # first-order theory: the relative error is O(dv / v_minus) ~ 1e-5 plus the run's error;
    # a wrong piece of the piecewise map (impulse before vs after the reset) gives >= 1e-3
    rel = np.abs(d_sim - d_lin) / np.abs(d_lin).max()
    assert rel.max() < 3e-4, rel.max()


@pytest.mark.parametrize("gains", [{"q": -0.01}, {"q": -0.05}, {"p": 0.3, "q": -0.02}])
def test_rate_agrees_with_the_contraction_a_simulation_shows(orbit0, gains):
    model = vi.preset("paper-1dof", **gains)
    orb = orbit_for(orbit0, **gains)
    t0 = orb.t[0] + 5 * orb.period
    tr = vi.simulate(
        model,
        t0 + 50 * orb.period,
        t_start=t0,
        history=orb,
        x0=[model.s],
        v0=[orb.y_plus[0][1] + 1e-6],
        rtol=1e-13,
        atol=1e-16,
    )
    measured = measured_contraction(tr, orb, stride=2)
    rate = delayed_spectrum(orb, N=16).rate
    # observed agreement ~1e-5; 2e-3 is the stated tolerance (the loop moves the rate by
    # 0.02 at q = -0.01, so the test still separates the loop from no loop)
    assert measured == pytest.approx(rate, abs=2e-3)


def test_delay_must_equal_the_period(orbit0):
    import dataclasses

    bad = dataclasses.replace(orbit0, system=vi.preset("paper-1dof", k=2, q=-0.01).system())
    with pytest.raises(vi.ParameterError, match="period"):
        delayed_spectrum(bad)


def test_two_dof_linearised_map_predicts_the_simulated_impacts():
    model = vi.preset("paper-2dof", q=-0.05)
    orb = find_periodic_orbit(model)
    t0 = orb.t[0] + 3 * orb.period
    y = orb.y_plus[0].copy()
    dv = 1e-6
    y[3] += dv
    tr = vi.simulate(
        model,
        t0 + 16 * orb.period,
        t_start=t0,
        history=orb,
        x0=y[:2],
        v0=y[2:],
        rtol=1e-13,
        atol=1e-16,
    )
    d_sim = tr.impacts.v_minus[:15] - orb.v_minus[0]
    _, d_lin = linearised_response(orb, np.array([0.0, 0.0, 0.0, dv]), 15, N=16)
    # observed 1.5e-6 relative; a wrong piece gives >= 1e-3
    assert np.abs(d_sim - d_lin).max() / np.abs(d_lin).max() < 1e-4
    ds = delayed_spectrum(orb, N=16)
    assert ds.rate < min(ds.radius["A"], ds.radius["B"])  # switching helps beyond each piece
