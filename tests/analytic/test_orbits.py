"""Periodic orbits by Newton shooting against the closed form (eqs. 3-6, corrected), and their
Floquet multipliers (saltation monodromy) against finite differences of the exact impact map."""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import (
    find_periodic_orbit,
    floquet_multipliers,
    impact_map_multipliers_closed_form,
    periodic_orbit_closed_form,
    section_map_jacobian,
)

CASES_1DOF = [
    {},
    {"omega_ratio": 0.9},
    {"R": 0.8, "s": 0.002},
    {"omega_ratio": 1.05, "s": 0.001},
    {"omega_ratio": 2.2, "k": 2, "s": 0.0005},
]


def physical_closed_form(model):
    return next(o for o in periodic_orbit_closed_form(model) if o.admissible)


@pytest.mark.parametrize("overrides", CASES_1DOF)
def test_shooting_matches_closed_form(overrides):
    model = vi.preset("paper-1dof", **overrides)
    cf = physical_closed_form(model)
    guess = ([cf.t_impact], [[model.s, cf.v_minus]], (0,))
    orb = find_periodic_orbit(model, guess=guess)
    # two exact solutions of the same equations (closed form vs Newton on matrix exponentials):
    # they agree to rounding, 1e-10 relative is the requirement
    assert orb.v_minus[0] == pytest.approx(cf.v_minus, rel=1e-10)
    phase_cf = np.mod(cf.impact_phase, 2 * np.pi)
    assert orb.impact_phase[0] == pytest.approx(phase_cf, rel=1e-10)
    assert orb.admissible
    assert orb.margin == pytest.approx(cf.gap_margin, rel=1e-6) or (
        np.isinf(orb.margin) and np.isinf(cf.gap_margin)
    )


@pytest.mark.parametrize("overrides", CASES_1DOF[:3])
def test_multipliers_three_ways(overrides):
    model = vi.preset("paper-1dof", **overrides)
    orb = find_periodic_orbit(
        model, guess=([physical_closed_form(model).t_impact], [[model.s, 0.01]], (0,))
    )
    mu = np.sort_complex(floquet_multipliers(orb))
    fd = np.sort_complex(np.linalg.eigvals(section_map_jacobian(orb)))
    cf = np.sort_complex(np.array(impact_map_multipliers_closed_form(model).multipliers))
    # central differences with eps = 1e-7: truncation ~eps^2, rounding ~1e-16/eps: 1e-6 covers it
    np.testing.assert_allclose(mu, fd, atol=1e-6)
    np.testing.assert_allclose(mu, cf, atol=1e-9)


def test_simulation_converges_to_the_orbit_at_the_multiplier_rate():
    model = vi.preset("paper-1dof")
    orb = find_periodic_orbit(model)
    tr = vi.simulate(model, 120.0, loop="off", rtol=1e-12, atol=1e-15)
    assert tr.impacts.v_minus[-1] == pytest.approx(orb.v_minus[0], rel=1e-9)
    rate = vi.analysis.measured_contraction(tr, orb, stride=1)
    assert rate == pytest.approx(np.abs(floquet_multipliers(orb)[0]), abs=1e-3)


def test_two_dof_orbit_and_multipliers():
    model = vi.preset("paper-2dof")
    orb = find_periodic_orbit(model)
    assert orb.admissible and orb.n_impacts == 1
    tr = vi.simulate(model, 400.0, loop="off", rtol=1e-12)
    # the run from rest settles on it: impact time modulo the period and velocity
    dt = np.mod(tr.impacts.t[-1] - orb.t[0] + orb.period / 2, orb.period) - orb.period / 2
    assert abs(dt) < 1e-8
    assert tr.impacts.v_minus[-1] == pytest.approx(orb.v_minus[0], rel=1e-8)
    mu = np.sort_complex(floquet_multipliers(orb))
    fd = np.sort_complex(np.linalg.eigvals(section_map_jacobian(orb)))
    np.testing.assert_allclose(mu, fd, atol=1e-6)
    assert np.abs(mu).max() < 1.0


def test_orbit_state_is_periodic_and_touches_the_stop_at_impacts():
    model = vi.preset("paper-1dof")
    orb = find_periodic_orbit(model)
    t = np.linspace(0, orb.period, 50)
    np.testing.assert_allclose(orb.state(t), orb.state(t + 3 * orb.period), atol=1e-12)
    assert orb.state(orb.t[0], side="left")[0][1] == pytest.approx(orb.v_minus[0], rel=1e-12)
    assert orb.state(orb.t[0], side="right")[0][1] == pytest.approx(-model.R * orb.v_minus[0])


def test_no_orbit_without_a_stop_in_reach():
    with pytest.raises(vi.NoOrbitError):
        find_periodic_orbit(vi.preset("paper-1dof", s=1.0), transient_periods=20)


def test_orbit_with_four_impacts_in_two_periods():
    # R = 0.95 at omega/alpha = 0.7: the run from rest settles on a motion with four impacts
    # per two excitation periods; the multiple shooting finds it and its multipliers
    model = vi.preset("paper-1dof", R=0.95, omega_ratio=0.7)
    orb = find_periodic_orbit(model, k=2, n_impacts=4)
    assert orb.n_impacts == 4 and orb.admissible
    assert orb.period == pytest.approx(2 * 2 * np.pi / model.omega)
    tr = vi.simulate(model, 150 * orb.period, loop="off", rtol=1e-12)
    np.testing.assert_allclose(np.sort(tr.impacts.v_minus[-4:]), np.sort(orb.v_minus), rtol=1e-8)
    mu = np.sort_complex(floquet_multipliers(orb))
    fd = np.sort_complex(np.linalg.eigvals(section_map_jacobian(orb)))
    np.testing.assert_allclose(mu, fd, atol=1e-6)
