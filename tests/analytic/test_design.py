"""Loop design (analysis/design.py) against independent computations.

* :func:`contraction_rate` against the contraction a disturbed simulation shows;
* :func:`optimal_loop` against a brute-force grid of the same objective around its optimum
  (coarse in the gate, fine under ``-m slow``);
* :func:`paper_loop_coefficients` against eq. (8) evaluated by hand from the paper's symbols;
* the chart's file round trip (:meth:`StabilityChart.save`, :func:`load_chart`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import (
    contraction_rate,
    find_periodic_orbit,
    load_chart,
    measured_contraction,
    optimal_loop,
    paper_loop_coefficients,
    stability_chart,
)

#: |contraction_rate - measured| bound: the rate is accurate to ~1e-4 (its iteration), the
#: measured one agrees to <= 4e-4 on these gains; 2e-3 is the tolerance of the delayed spectrum's
#: own check and is 10x smaller than the loop's effect (0.6356 without the loop).
RATE_TOL = 2e-3
#: Objective noise allowed in the brute-force check of the optimum: the rate's stated accuracy
#: at n_iter = 1500 (~1e-4); the optimiser's own tolerance (fatol 1e-6) is far below.
OPT_TOL = 1e-4


@pytest.fixture(scope="module")
def paper_design():
    model = vi.preset("paper-1dof")
    chart = stability_chart(model, np.linspace(-0.2, 0.2, 3), np.linspace(-0.05, 0.0, 3))
    return model, chart, optimal_loop(model, chart)


def simulated_rate(model, orbit):
    t0 = orbit.t[0] + 5 * orbit.period
    tr = vi.simulate(
        model,
        t0 + 50 * orbit.period,
        t_start=t0,
        history=orbit,
        x0=[model.s],
        v0=[orbit.y_plus[0][1] + 1e-6],
        rtol=1e-13,
        atol=1e-16,
    )
    return measured_contraction(tr, orbit, stride=2)


@pytest.mark.parametrize(("p", "q"), [(0.0, -0.05), (0.3, -0.02), (-0.1, 0.01)])
def test_contraction_rate_against_a_simulation(p, q):
    # contraction_rate reuses the loop-free orbit with the gains put in; the simulation runs the
    # model with the gains from its own orbit's history
    model = vi.preset("paper-1dof")
    rate = contraction_rate(model, p, q)
    gained = model.replace(p=p, q=q)
    measured = simulated_rate(gained, find_periodic_orbit(gained))
    assert measured == pytest.approx(rate, abs=RATE_TOL)
    assert abs(rate - 0.6356) > 10 * RATE_TOL  # the loop acts: not the loop-free multiplier


def brute_force_minimum(model, chart, opt, n, dp, dq):
    """Smallest rate on an n x n grid of spacing (dp, dq) centred on the optimum, clipped to the
    chart's range (the optimiser's domain)."""
    offsets = np.arange(n) - n // 2
    P = np.clip(opt.p + dp * offsets, chart.p.min(), chart.p.max())
    Q = np.clip(opt.q + dq * offsets, chart.q.min(), chart.q.max())
    return min(
        contraction_rate(model, float(pi), float(qj), chart.orbit, N=12, n_iter=1500)
        for pi in np.unique(P)
        for qj in np.unique(Q)
    )


def test_optimal_loop_is_a_local_minimum_coarse(paper_design):
    model, chart, opt = paper_design
    # the optimiser moved off its start (the best grid point) and improved on it
    assert opt.rate < chart.best()[2] - 10 * OPT_TOL
    # no point of a 5 x 5 grid around it (a twentieth of the chart's cells) is lower
    dp = (chart.p.max() - chart.p.min()) / 40
    dq = (chart.q.max() - chart.q.min()) / 40
    assert brute_force_minimum(model, chart, opt, 5, dp, dq) >= opt.rate - OPT_TOL
    assert opt.rate_without_loop == pytest.approx(0.6356, abs=1e-3)


@pytest.mark.slow
def test_optimal_loop_is_a_local_minimum_fine(paper_design):
    # 21 x 21 points a four-hundredth of the chart's range apart (~231 inside it: 5-8 s)
    model, chart, opt = paper_design
    dp = (chart.p.max() - chart.p.min()) / 400
    dq = (chart.q.max() - chart.q.min()) / 400
    assert brute_force_minimum(model, chart, opt, 21, dp, dq) >= opt.rate - OPT_TOL


def eq8_by_hand(m, k2, k1, c1, omega_ratio, k, p, q):
    """Eq. (8) from the paper's symbols (eq. 1): c = c1/m, alpha^2 = (k1 + k2)/m, S = k2 p/m,
    Q = k2 q/m, T = 2 pi k / omega; h_e and alpha_e with the sign of the corrected eq. (8)."""
    alpha = math.sqrt((k1 + k2) / m)
    c, S, Q = c1 / m, k2 * p / m, k2 * q / m
    T = 2 * math.pi * k / (omega_ratio * alpha)
    h_e = -0.5 * (S / alpha * math.sin(alpha * T) - c + Q * (1 - math.cos(alpha * T)))
    alpha_e = alpha + 0.5 * (S / alpha * (math.cos(alpha * T) - 1) + Q * math.sin(alpha * T))
    return h_e, alpha_e, alpha


@pytest.mark.parametrize(
    ("params", "h_e", "alpha_e"),
    [
        (dict(omega_ratio=0.99), 0.02, None),
        (dict(omega_ratio=0.9, m=2.0, k2=1.5), 0.004, None),
        (dict(omega_ratio=1.2, k=2), 0.05, 2.9),
    ],
)
def test_paper_loop_coefficients_solve_eq8(params, h_e, alpha_e):
    model = vi.OneDOF(**params)
    got = paper_loop_coefficients(model, h_e, alpha_e)
    he, ae, alpha = eq8_by_hand(
        model.m, model.k2, model.k1, model.c1, model.omega_ratio, model.k, got["p"], got["q"]
    )
    # a 2x2 linear solve: rounding times the condition number (reported, < 1e3 here)
    assert got["condition"] < 1e3
    assert he == pytest.approx(h_e, rel=1e-10)
    assert ae == pytest.approx(alpha if alpha_e is None else alpha_e, rel=1e-12)
    assert got["S"] == pytest.approx(model.k2 * got["p"] / model.m, rel=1e-15)


def test_chart_file_round_trip(paper_design, tmp_path):
    _, chart, _ = paper_design
    back = load_chart(chart.save(tmp_path / "chart.nc"))
    for name in ("p", "q", "rate", "radius_A", "radius_B"):
        np.testing.assert_array_equal(getattr(back, name), getattr(chart, name))
    assert back.model == chart.model and back.best() == chart.best()
    for name in ("t", "y_minus", "y_plus", "durations", "v_minus"):
        np.testing.assert_array_equal(getattr(back.orbit, name), getattr(chart.orbit, name))
    for name in ("period", "k", "stops", "margin", "residual", "info"):
        assert getattr(back.orbit, name) == getattr(chart.orbit, name), name
    assert back.orbit.system == chart.orbit.system
    assert [p.name for p in tmp_path.iterdir()] == ["chart.nc"]
    # vi.load dispatches on the file's format attribute
    again = vi.load(tmp_path / "chart.nc")
    assert type(again) is type(chart)
    np.testing.assert_array_equal(again.rate, chart.rate)
    with pytest.raises(vi.ParameterError):
        chart.save(tmp_path / "chart.csv")


# --- the true optimum (design_loop) ----------------------------------------------------------
from vibroimpact.analysis import design_loop, rate_with_error  # noqa: E402


@pytest.mark.slow  # the optimum search: ~2000 rate evaluations
def test_design_loop_leaves_the_default_range_when_the_best_is_on_its_edge():
    # the paper's 1-DOF loop: the best of the default q range -0.1..0.1 is its edge q = -0.1
    model = vi.preset("paper-1dof")
    loud = design_loop(model, n=5, extend=False, n_starts=1, settling=False, n_iter=800)
    assert loud.on_edge == "q_min" and loud.q == pytest.approx(-0.1)
    # optimal_loop, kept inside its chart, says so too
    assert optimal_loop(model, loud.chart).on_edge == "q_min"
    found = design_loop(model, n=5, n_starts=2, settling=False, n_iter=800)
    assert "q_min" in found.extended and found.on_edge == ""
    assert found.q_range[0] < found.q < -0.1
    # inside the wider range the loop does better than at the old edge (0.4456 there)
    assert found.rate < loud.rate - 0.1
    assert found.rate_error < 1e-3 and found.digits >= 3


@pytest.mark.slow
def test_design_loop_optimum_against_a_brute_force_fine_grid():
    """The optimum of the paper's 1-DOF loop against a brute-force grid.

    Grid: p in [-0.5, 0.5] step 0.025 N/m, q in [-0.4, 0.0] step 0.01 Ns/m (41 x 41), then a
    21 x 21 grid at a tenth of that spacing (0.0025, 0.001) around its best node. design_loop
    must find the loop's optimum, not a local one: its rate is not above the fine grid's best
    (0.2608 at p = 0.0075, q = -0.15) by more than both rates' stated errors (the surface has
    kinked valleys ~0.002 N/m wide with a rough floor, and a search that stops in the first
    valley it meets stays above it: a local refinement found 0.2624). Its gains lie within
    two coarse spacings of the grid's best node, inside the searched range.
    """
    model = vi.preset("paper-1dof")
    opt = design_loop(model, settling=False)
    orbit = opt.chart.orbit

    def rate(p, q):
        return rate_with_error(model, float(p), float(q), orbit, n_iter=1500)

    P, Q = np.arange(-0.5, 0.5001, 0.025), np.arange(-0.4, 0.0001, 0.01)
    coarse = min(rate(p, q) + (p, q) for p in P for q in Q)
    _, _, p0, q0 = coarse
    fp, fq = p0 + 0.0025 * np.arange(-10, 11), q0 + 0.001 * np.arange(-10, 11)
    R = np.array([[rate(p, q)[0] for q in fq] for p in fp])
    i, j = np.unravel_index(np.argmin(R), R.shape)
    err = rate(fp[i], fq[j])[1]
    assert opt.rate <= coarse[0] + coarse[1] + opt.rate_error
    assert opt.rate <= R[i, j] + err + opt.rate_error
    assert abs(opt.p - p0) <= 2 * 0.025 and abs(opt.q - q0) <= 2 * 0.01
    assert opt.on_edge == ""
