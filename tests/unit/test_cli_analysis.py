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
    ref = design.stability_chart(model, np.linspace(-0.2, 0.2, 3), np.linspace(-0.05, 0.0, 3))
    assert out["best_grid"]["rate"] == pytest.approx(ref.best()[2], rel=1e-12)
    assert out["optimum"]["rate"] <= out["best_grid"]["rate"] + 1e-4
    assert out["rate_without_loop"] == pytest.approx(0.6356, abs=1e-3)


def test_design_bad_range_is_one_line_error(capsys):
    assert main(["design", "--preset", "paper-1dof", "--p-range=1:2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--p-range" in err[0]
