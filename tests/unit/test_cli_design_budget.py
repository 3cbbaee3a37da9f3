"""``vibroimpact design --budget N``: the fast gate test of the design command.

The full optimum search of ``design`` takes ~2200 rate evaluations (~34 s): its other CLI tests
are marked slow. With a budget of 40 evaluations the command runs in about a second, so the
gate checks the CLI's JSON against :func:`vibroimpact.analysis.design_loop` at the same budget.
"""

from __future__ import annotations

import json

import pytest

import vibroimpact as vi
from vibroimpact.analysis import design
from vibroimpact.cli.main import main

GRID = ["--p-range=-0.2:0.2:3", "--q-range=-0.05:0:3", "--no-extend", "--no-settling"]


def test_design_with_a_budget_reports_the_api_optimum_at_that_budget(capsys):
    """The JSON carries design_loop(budget=40)'s LoopOptimum.to_dict() (seeded: equal to the
    last bit), its search used exactly the 40 evaluations (a CLI that drops the option runs
    ~2200 and differs), and the optimum is no worse than the best grid node it starts from
    (to the rate's stated error)."""
    assert main(["design", "--preset", "paper-1dof", *GRID, "--budget", "40", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    model = vi.preset("paper-1dof")
    api = design.design_loop(
        model, (-0.2, 0.2), (-0.05, 0.0), (3, 3), extend=False, settling=False, budget=40
    )
    want = json.loads(json.dumps(api.to_dict()))
    assert {k: out[k] for k in want} == want
    assert out["evaluations"] == 40
    assert out["optimum"] == {k: want[k] for k in ("p", "q", "rate", "rate_error")}
    assert out["rate"] <= out["best_grid"]["rate"] + out["rate_error"]


@pytest.mark.parametrize("budget", ["10", "x"])
def test_a_bad_budget_is_one_line_error(capsys, budget):
    """A budget below 35 (one generation of the population of 30, a Nelder-Mead simplex and the
    final comparisons) or not an integer: one line on stderr, exit code 2."""
    assert main(["design", "--preset", "paper-1dof", *GRID, "--budget", budget]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "budget" in err[0]


def test_design_loop_rejects_a_budget_below_its_minimum():
    with pytest.raises(vi.ParameterError, match="budget"):
        design.design_loop(vi.preset("paper-1dof"), budget=design.MIN_BUDGET - 1)
