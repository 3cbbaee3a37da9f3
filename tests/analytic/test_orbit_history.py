"""A periodic orbit as the initial history: the tabulated interpolants against the exact flow.

The orbit's flow before t_start is tabulated as degree-7 interpolants through the exact state
at Chebyshev-Lobatto points, on steps of at most period/64 that end at the orbit's impacts
(:func:`vibroimpact.engine.history.tabulate_orbit`). For the paper's orbits the interpolation
error is ~1e-14 relative (a sinusoid of omega P / 64 ~ 0.1 rad per step: (0.05)^8 / 8! / 2^7
~ 1e-17 in the smooth part; the velocity near an impact is the worst); the bound 1e-12 leaves
room for that and fails for any wrong node, basis or side (errors of 1e-3 and more).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis.orbits import find_periodic_orbit
from vibroimpact.engine.history import OrbitHistory, tabulate_orbit

CASES = [("paper-1dof", {"q": -0.01}), ("paper-2dof", {"q": -0.05}), ("paper-1dof", {"k": 2})]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def orbit_case(request):
    name, kw = request.param
    model = vi.preset(name, **kw)
    return model, find_periodic_orbit(model)


def test_tabulated_orbit_matches_the_exact_flow(orbit_case):
    model, orbit = orbit_case
    T = model.system().delay
    hist = OrbitHistory(orbit, 0.0, 8, T)
    rng = np.random.default_rng(1)
    ts = np.concatenate([rng.uniform(-T, 0.0, 500), np.linspace(-T, 0.0, 301)])
    got = np.array([hist.evaluate(float(t), 1) for t in ts])
    exact = orbit.state(ts)
    scale = np.max(np.abs(exact), axis=0)
    assert np.max(np.abs(got - exact) / scale) < 1e-12


def test_tabulated_orbit_has_both_limits_at_its_impacts(orbit_case):
    model, orbit = orbit_case
    T = model.system().delay
    hist = OrbitHistory(orbit, 0.0, 8, T)
    P = orbit.period
    scale = np.max(np.abs(orbit.state(np.linspace(0, P, 50))), axis=0)
    n_checked = 0
    for tj in orbit.t:
        for r in range(-int(np.ceil(T / P)) - 1, 1):
            t = float(tj + r * P)
            if not -T < t < 0.0:
                continue
            left, right = hist.evaluate(t, -1), hist.evaluate(t, 1)
            tol = 1e-12 * scale.max()
            np.testing.assert_allclose(left, orbit.state(t, side="left")[0], rtol=0, atol=tol)
            np.testing.assert_allclose(right, orbit.state(t, side="right")[0], rtol=0, atol=tol)
            # the jump itself: the velocity reverses at the stop (not smoothed over)
            assert abs(left[model.system().n_dof :] - right[model.system().n_dof :]).max() > 1e-4
            n_checked += 1
    assert n_checked >= 1


def test_tabulation_steps_end_at_the_impacts():
    model = vi.preset("paper-1dof", q=-0.01)
    orbit = find_periodic_orbit(model)
    t0, h, y0, F = tabulate_orbit(orbit, -5.0, 0.0)
    ends = t0 + h
    assert t0[0] == -5.0 and ends[-1] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(t0[1:], ends[:-1], rtol=0, atol=1e-15)
    assert np.all(h <= orbit.period / 64 * (1 + 1e-9))
    P = orbit.period
    for r in range(-3, 1):
        t = orbit.t[0] + r * P
        if -5.0 < t < 0.0:
            assert np.min(np.abs(t0 - t)) < 1e-14


@pytest.mark.parametrize("engine", ["python", "compiled"])
@pytest.mark.parametrize(("preset", "params"), CASES[:2])
def test_a_run_started_on_the_orbit_stays_on_it(preset, params, engine):
    # on the orbit the loop terms vanish, so the run must follow the exact flow; the bound is
    # the integration error over 40 s at rtol 1e-10 (observed 3e-12 for the 1-DOF orbit, 7e-11
    # for the 2-DOF one over 50 s), far below the orbit's size (1e-3 .. 1e-1). (The k = 2 orbit
    # of CASES is not admissible: it crosses the stop between impacts, so no run follows it.)
    model = vi.preset(preset, **params)
    orbit = find_periodic_orbit(model)
    assert orbit.admissible
    traj = vi.simulate(model, 40.0, history=orbit, engine=engine)
    assert traj.info["engine"] == engine
    ts = np.linspace(0.0, 40.0, 400)
    scale = np.max(np.abs(orbit.state(ts)), axis=0)
    assert np.max(np.abs(traj.state(ts) - orbit.state(ts)) / scale) < 1e-8
    assert len(traj.impacts) >= int(40.0 / orbit.period) * orbit.n_impacts - 1
