"""Every rate carries its estimator's accuracy, and two rates of the same point agree within it.

Without gains the delayed map is the impact map, whose exact contraction is the spectral radius
of the exact (saltation) monodromy (:func:`floquet_multipliers`, = eq. 15 corrected: 0.635577);
with gains the reference is the same estimator run 25x longer at a finer collocation (N = 16).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import (
    delayed_spectrum,
    find_periodic_orbit,
    floquet_multipliers,
    rate_with_error,
)


@pytest.fixture(scope="module")
def model_orbit():
    model = vi.preset("paper-1dof")
    return model, find_periodic_orbit(model)


def test_rate_without_loop_is_the_exact_radius_within_its_error(model_orbit):
    model, orbit = model_orbit
    exact = float(np.max(np.abs(floquet_multipliers(orbit))))
    # the numbers `design` printed for the same point (n_iter 1500 and 800) differed by 5e-5
    r1500, e1500 = rate_with_error(model, 0.0, 0.0, orbit, n_iter=1500)
    r800, e800 = rate_with_error(model, 0.0, 0.0, orbit, n_iter=800)
    assert abs(r1500 - exact) <= e1500 and abs(r800 - exact) <= e800
    assert abs(r1500 - r800) <= max(e1500, e800)
    assert e800 < 1e-6  # the error is small enough to print 0.63558 (and it is stated)


@pytest.mark.parametrize(("p", "q"), [(0.0, -0.01), (0.0, -0.05), (0.3, -0.02), (0.04, -0.1)])
def test_rate_error_bounds_the_true_error(model_orbit, p, q):
    model, orbit = model_orbit
    ref, ref_err = rate_with_error(model, p, q, orbit, N=16, n_iter=20_000)
    for n_iter in (800, 1500):
        rate, err = rate_with_error(model, p, q, orbit, n_iter=n_iter)
        assert abs(rate - ref) <= err + ref_err, (n_iter, rate, ref, err)
        assert err < 1e-3  # and useful: the loop moves the rate by 0.02 to 0.2 at these gains
    # the two estimates of one point agree within their stated errors
    a = delayed_spectrum(orbit_with(model, orbit, p, q), N=12, n_iter=800)
    b = delayed_spectrum(orbit_with(model, orbit, p, q), N=12, n_iter=1500)
    assert abs(a.rate - b.rate) <= a.rate_error + b.rate_error


def orbit_with(model, orbit, p, q):
    import dataclasses

    return dataclasses.replace(orbit, system=model.replace(p=p, q=q).system())


@pytest.mark.parametrize("gains", [{}, {"q": -0.01}, {"q": -0.05}, {"p": 0.3, "q": -0.02}])
def test_measured_rate_error_bounds_its_distance_to_the_exact_rate(model_orbit, gains):
    """A run started 1e-6 m/s off the orbit (rtol 1e-13): the rate its impacts show, with the
    spread of its two interleaved fits as the error, against the delayed spectrum (N = 16,
    whose own error is below 2e-6 here)."""
    from vibroimpact.analysis import measured_rate

    model0, orbit0 = model_orbit
    model = model0.replace(**gains)
    orb = find_periodic_orbit(model, guess=orbit0)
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
    rate, err = measured_rate(tr, orb, stride=2)
    exact = delayed_spectrum(orb, N=16)
    assert abs(rate - exact.rate) <= err + exact.rate_error
    assert err < 2e-3  # below the loop's effect (0.02 at q = -0.01)
