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


@pytest.mark.slow  # the optimum search: ~2000 rate evaluations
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
            "--no-extend",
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


@pytest.mark.slow
def test_design_reports_the_api_loop_optimum_and_its_extension(capsys):
    """``design --json`` carries design_loop's LoopOptimum.to_dict() for the same arguments.

    The starting q range -0.05..0 holds the best point on its edge q_min: the CLI must extend
    it as the API does (``extended``, ``on_edge``, ``q_range``, the final grid) and report the
    same optimum (the search is seeded: equal to the last bit). The text output prints the
    rate with the digits its error supports and the settling-time line.
    """
    argv = ["design", "--preset", "paper-1dof", "--p-range=-0.2:0.2:3", "--q-range=-0.05:0:3"]
    out = run_json(capsys, [*argv, "--no-settling", "--json"])
    model = vi.preset("paper-1dof")
    api = design.design_loop(model, (-0.2, 0.2), (-0.05, 0.0), (3, 3), settling=False)
    want = json.loads(json.dumps(api.to_dict()))
    assert {k: out[k] for k in want} == want
    assert out["extended"] and out["extended"][0] == "q_min" and out["q_range"][0] < -0.05
    assert out["final_grid"]["q"][:2] == [float(api.chart.q[0]), float(api.chart.q[-1])]
    assert out["optimum"] == {k: want[k] for k in ("p", "q", "rate", "rate_error")}
    # the grid point the loop starts from is beaten, and the paper's q = -0.01 by far
    assert out["rate"] <= out["best_grid"]["rate"] + out["rate_error"]
    assert out["rate"] < out["paper_point"]["rate"] - 0.1


@pytest.mark.slow  # the optimum search: ~2000 rate evaluations
def test_design_text_summary_has_digits_and_settling_lines():
    """The text lines from a LoopOptimum: its summary, rates with its digits, settling times."""
    from vibroimpact.cli.design import _summary_lines

    model = vi.preset("paper-1dof")
    opt = design.design_loop(
        model, (-0.2, 0.2), (-0.05, 0.0), (3, 3), extend=False, settling=True, t_end=5.0
    )
    lines = _summary_lines(opt)
    assert lines[0] == opt.summary()
    assert f"{opt.rate_without_loop:.{opt.digits}f}" in lines[1]
    assert "paper's" in lines[1] and lines[-1].startswith("settling time from rest")
    assert "paper's choice" in lines[-1]
