"""``--breakpoints`` / ``run.breakpoints``: how a run places the breakpoints, from the shell.

Checked against the API's runs with ``SolverOptions(adaptive_breakpoints=...)`` of the same
model (the option the CLI claims to set), on a controlled case where the two placements take
different steps (paper 1-DOF with the loop on, q = -0.01: 1081 against 1359 accepted steps at
rtol 1e-8), so a CLI that ignored the option would fail one of the two comparisons.
"""

from __future__ import annotations

import json

import pytest

import vibroimpact as vi
from vibroimpact import ParameterError, SolverOptions
from vibroimpact.cli import main
from vibroimpact.config import run_config_from_dict


def _json(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 0, err
    return json.loads(out)


@pytest.mark.parametrize("choice, flag", [("exact", False), ("adaptive", True), ("auto", None)])
def test_breakpoints_option_is_the_apis_adaptive_breakpoints(capsys, choice, flag):
    """Same accepted/rejected steps and impacts as the API run with the option the choice names;
    the JSON says the placement the run used ('auto' is adaptive for a built-in model)."""
    model = vi.preset("paper-1dof", q=-0.01)
    opts = SolverOptions(rtol=1e-8, atol=1e-11, adaptive_breakpoints=flag)
    api = vi.simulate(model, 150.0, options=opts)
    other = vi.simulate(
        model,
        150.0,
        options=SolverOptions(rtol=1e-8, atol=1e-11, adaptive_breakpoints=flag is False),
    )
    assert api.n_steps != other.n_steps  # the case separates the two placements
    d = _json(
        capsys,
        "simulate", "--preset", "paper-1dof", "--set", "q=-0.01", "--rtol", "1e-8",
        "--atol", "1e-11", "--breakpoints", choice, "--json",
    )  # fmt: skip
    assert d["steps"]["accepted"] == api.n_steps
    assert d["steps"]["rejected"] == api.info["n_rejected"]
    assert d["impacts"]["count"] == len(api.impacts)
    assert d["tolerances"]["breakpoints"] == ("exact" if flag is False else "adaptive")


def test_run_breakpoints_key_is_checked():
    """A config's ``run.breakpoints`` takes the three choices; anything else names the key and
    the valid values."""
    cfg = run_config_from_dict({"preset": "paper-1dof", "run": {"breakpoints": "exact"}})
    assert cfg.run["breakpoints"] == "exact"
    with pytest.raises(ParameterError, match=r"run\.breakpoints.*auto, adaptive, exact"):
        run_config_from_dict({"preset": "paper-1dof", "run": {"breakpoints": "on"}})


def test_general_model_refuses_adaptive_by_name(capsys, tmp_path):
    """The general engine runs every breakpoint exactly; asking for 'adaptive' there is the
    engine's ParameterError naming the option (not a silent exact run)."""
    cfg = tmp_path / "m.toml"
    cfg.write_text(
        '[model]\ntype = "general"\nstates = ["x", "v"]\nparameters = { k = 1.0 }\n'
        '[model.rhs]\nx = "v"\nv = "-k*x"\n[initial]\nstate = { x = 1.0, v = 0.0 }\n'
        "[run]\nt_end = 1.0\n"
    )
    rc = main(["simulate", "--config", str(cfg), "--breakpoints", "adaptive"])
    out, err = capsys.readouterr()
    assert rc != 0
    assert "adaptive_breakpoints" in err
    d = _json(capsys, "simulate", "--config", str(cfg), "--json")
    assert d["tolerances"]["breakpoints"] == "exact"
