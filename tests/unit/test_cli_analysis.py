"""`vibroimpact orbit` and `vibroimpact design` against the API calls they compose."""

from __future__ import annotations

import json

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import design, find_periodic_orbit, periodic_orbit_closed_form
from vibroimpact.cli import main


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_orbit_json_matches_the_api(capsys):
    out = run_json(capsys, ["orbit", "--preset", "paper-1dof", "--set", "q=-0.01", "--json"])
    model = vi.preset("paper-1dof", q=-0.01)
    cf = periodic_orbit_closed_form(model)
    assert [b["branch"] for b in out["branches"]] == [o.branch for o in cf]
    assert out["branches"][0]["v_minus"] == pytest.approx(cf[0].v_minus, rel=1e-12)
    assert out["orbit"]["v_minus"][0] == pytest.approx(cf[0].v_minus, rel=1e-10)
    # the paper's formula, the impact map and the delayed spectrum all reported
    assert out["multipliers"]["impact_map_abs_max"] == pytest.approx(0.6356, abs=1e-3)
    assert out["branches"][0]["paper_abs_gamma"] == pytest.approx(0.6356, abs=1e-3)
    assert out["delayed"]["rate"] < out["multipliers"]["impact_map_abs_max"]  # q < 0 helps


def test_orbit_two_dof_without_closed_form(capsys):
    out = run_json(capsys, ["orbit", "--preset", "paper-2dof", "--json"])
    orb = find_periodic_orbit(vi.preset("paper-2dof"))
    assert out["branches"] == [] and out["delayed"] is None
    assert out["orbit"]["v_minus"][0] == pytest.approx(orb.v_minus[0], rel=1e-10)


def test_design_json_and_chart(capsys, tmp_path):
    chart = tmp_path / "chart.png"
    out = run_json(
        capsys,
        [
            "design",
            "--preset",
            "paper-1dof",
            "--p-range=-0.2:0.2:3",
            "--q-range=-0.05:0.0:3",
            "--no-settling",
            "--chart",
            str(chart),
            "--json",
        ],
    )
    assert chart.stat().st_size > 0
    model = vi.preset("paper-1dof")
    orbit = find_periodic_orbit(model)
    best, opt = out["best_grid"], out["optimum"]
    # the best grid point's rate against the contraction of a disturbed simulation there (the
    # delayed rate is accurate to ~1e-4, the measured one agrees to ~4e-4 here: 2e-3)
    gained = model.replace(p=best["p"], q=best["q"])
    assert simulated_rate(gained, find_periodic_orbit(gained)) == pytest.approx(
        best["rate"], abs=2e-3
    )
    # the optimiser moved off the best grid point (its start) and no point of a 5 x 5 grid
    # around its optimum (1/40 of the ranges apart, clipped to them) is lower by more than the
    # rate's ~1e-4 accuracy: an optimiser that returns its start fails both
    assert opt["rate"] < best["rate"] - 1e-3
    around = [
        design.contraction_rate(model, float(p), float(q), orbit, N=12, n_iter=1500)
        for p in np.unique(np.clip(opt["p"] + 0.01 * np.arange(-2, 3), -0.2, 0.2))
        for q in np.unique(np.clip(opt["q"] + 0.00125 * np.arange(-2, 3), -0.05, 0.0))
    ]
    assert min(around) >= opt["rate"] - 1e-4
    assert out["rate_without_loop"] == pytest.approx(0.6356, abs=1e-3)


def simulated_rate(model, orbit):
    """Contraction per period of a run disturbed by 1e-6 off ``orbit`` (Prony fit)."""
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
    return vi.analysis.measured_contraction(tr, orbit, stride=2)


def test_design_bad_range_is_one_line_error(capsys):
    assert main(["design", "--preset", "paper-1dof", "--p-range=1:2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--p-range" in err[0]
