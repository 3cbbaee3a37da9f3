"""``continue``, ``sweep``, ``design`` and ``orbit`` from the shell: the JSON carries the result
itself (branch, where the transitions are), CSV outputs hold the API's numbers, finished outputs
are not recomputed silently, a missing orbit says why and how to give a guess."""

from __future__ import annotations

import io
import json
import math
import sys

import numpy as np
import pandas as pd
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.cli import main
from vibroimpact.sweep import SweepSettings


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(err: str) -> str:
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vibroimpact: error: ")
    assert "Traceback" not in err
    return lines[0]


def read_csv(path):
    return pd.read_csv(io.StringIO(path.read_text()), comment="#")


# --- continue --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def branch():
    """The API's branch of the paper's 1-DOF orbit in q from -0.01 to -0.05."""
    return an.continue_orbit(vi.preset("paper-1dof", q=-0.01), "q", -0.05)


def test_continue_json_carries_the_branch(capsys, tmp_path, branch):
    """The branch's arrays are the API's; independently, every point's v_minus is the closed
    form's admissible branch (the loop does not move the orbit: q only enters through
    v - v(t - T), which vanishes on it), to 1e-9 m/s (Newton's tolerance 1e-13 relative, with
    margin); 'stable' agrees with the delayed rate < 1."""
    path = tmp_path / "b.csv"
    rc, out, _ = run(
        capsys,
        "continue",
        "--preset",
        "paper-1dof",
        "--set",
        "q=-0.01",
        "--param",
        "q",
        "--to=-0.05",
        "--out",
        str(path),
        "--json",
    )
    assert rc == 0
    got = json.loads(out)
    b = got["branch"]
    assert got["start"] == -0.01 and got["to"] == -0.05  # as typed, no float noise
    assert b["values"] == branch.values.tolist()
    assert b["v_minus"] == branch.v_minus.tolist()
    assert b["impact_phase"] == branch.impact_phase.tolist()
    assert b["max_abs_multiplier"] == branch.max_abs_multiplier.tolist()
    assert b["stable"] == branch.stable.tolist()
    assert b["multipliers"][0] == [[m.real, m.imag] for m in branch.multipliers[0]]
    assert len(b["rate"]) == len(b["values"]) == got["points"]
    closed = [o for o in an.periodic_orbit_closed_form(vi.preset("paper-1dof")) if o.admissible]
    assert np.all(np.abs(np.array(b["v_minus"])[:, 0] - closed[0].v_minus) < 1e-9)
    rate = np.array([np.nan if r is None else r for r in b["rate"]])
    known = np.isfinite(rate)
    assert known.any() and np.array_equal(np.array(b["stable"])[known], rate[known] < 1)
    table = read_csv(path)
    assert len(table) == len(branch)
    np.testing.assert_array_equal(table["v_minus_0"].to_numpy(), branch.v_minus[:, 0])
    np.testing.assert_array_equal(table["max_abs_multiplier"], branch.max_abs_multiplier)


def test_continue_out_exists_needs_force(capsys, tmp_path):
    path = tmp_path / "b.nc"
    path.write_bytes(b"x")
    rc, _, err = run(
        capsys, "continue", "--preset", "paper-1dof", "--param", "q", "--to=-0.02", "--out",
        str(path),
    )  # fmt: skip
    assert rc == 2 and "--force" in one_error_line(err) and path.read_bytes() == b"x"


# --- sweep -----------------------------------------------------------------------------------
SWEEP = ["--transient-periods", "30", "--keep", "8", "--workers", "1"]


@pytest.fixture(scope="module")
def swept():
    return vi.sweep(
        vi.preset("paper-1dof"),
        "omega_ratio",
        np.linspace(0.8, 1.0, 9),
        settings=SweepSettings(transient_periods=30, keep=8),
        workers=1,
        progress=False,
    )


def test_sweep_json_says_where_the_transitions_are(capsys, tmp_path, swept):
    """Each listed transition is between two neighbours whose classes or impact counts differ
    (checked on the API's dataset, not on its transition flags) and matches the flag there."""
    path = tmp_path / "s.csv"
    rc, out, _ = run(
        capsys, "sweep", "--preset", "paper-1dof", "--param", "omega_ratio=0.8:1.0:9", *SWEEP,
        "--out", str(path), "--json",
    )  # fmt: skip
    assert rc == 0
    got = json.loads(out)
    w = swept["omega_ratio"].values
    flags = swept["transition"].sel(axis="omega_ratio").values
    assert len(got["transition_list"]) == got["transitions"] == int(flags.sum()) > 0
    cls = swept["classification"].values
    for t in got["transition_list"]:
        i = int(np.flatnonzero(w == t["from"]["omega_ratio"])[0])
        assert t["to"]["omega_ratio"] == w[i + 1] and flags[i]
        assert t["classification"] == [cls[i], cls[i + 1]]
        npp = swept["n_impacts_per_period"].values
        assert (
            cls[i] != cls[i + 1]
            or npp[i] != npp[i + 1]
            or swept["period_n"][i] != swept["period_n"][i + 1]
            or t["grazing"]
        )
    table = read_csv(path)
    np.testing.assert_array_equal(table["omega_ratio"], w)
    np.testing.assert_array_equal(table["v_minus_0"], swept["v_minus"].values[:, 0])
    assert list(table["classification"]) == list(cls)


def test_sweep_finished_out_is_read_not_recomputed(capsys, tmp_path, monkeypatch):
    """A second identical command reads the finished file (no point is run: the runner is
    replaced by one that fails) and says so; other settings are refused naming --force."""
    path = tmp_path / "s.nc"
    argv = ["sweep", "--preset", "paper-1dof", "--param", "omega_ratio=0.9:1.0:3", *SWEEP]
    rc, first, _ = run(capsys, *argv, "--out", str(path), "--json")
    assert rc == 0
    mtime = path.stat().st_mtime_ns

    def no_run(*a, **k):
        raise AssertionError("recomputed")

    monkeypatch.setattr(sys.modules["vibroimpact.sweep"], "sweep", no_run)
    rc, again, err = run(capsys, *argv, "--out", str(path), "--json")
    assert rc == 0 and "complete" in err and path.stat().st_mtime_ns == mtime
    a, b = json.loads(first), json.loads(again)
    assert b.pop("out_reused") is True and a.pop("out_reused") is False
    assert a == b
    other = [a if a != "30" else "31" for a in argv]  # another transient length
    rc, _, err = run(capsys, *other, "--out", str(path))
    assert rc == 2 and "--force" in one_error_line(err)
    monkeypatch.undo()
    rc, _, _ = run(capsys, *other, "--out", str(path), "--force")
    assert rc == 0 and path.stat().st_mtime_ns != mtime


# --- design ------------------------------------------------------------------------------------
@pytest.mark.slow  # the optimum search: ~2000 rate evaluations
def test_design_chart_data_csv_and_nc(capsys, tmp_path):
    """The chart's numbers in CSV are the API's chart; the .nc reloads to the same chart."""
    grid = ["--p-range=-0.5:0.5:3", "--q-range=-0.05:0.0:2", "--no-extend", "--no-settling"]
    grid.append("--json")
    rc, out, _ = run(
        capsys, "design", "--preset", "paper-1dof", *grid, "--chart-data", str(tmp_path / "c.csv")
    )
    assert rc == 0 and json.loads(out)["chart_data"].endswith("c.csv")
    chart = an.design.stability_chart(
        vi.preset("paper-1dof"), np.linspace(-0.5, 0.5, 3), np.linspace(-0.05, 0.0, 2)
    )
    table = read_csv(tmp_path / "c.csv")
    np.testing.assert_array_equal(table["rate"].to_numpy(), chart.rate.ravel())
    np.testing.assert_array_equal(table["p"].to_numpy(), np.repeat(chart.p, 2))
    np.testing.assert_array_equal(table["q"].to_numpy(), np.tile(chart.q, 3))
    rc, _, _ = run(
        capsys, "design", "--preset", "paper-1dof", *grid, "--chart-data", str(tmp_path / "c.nc")
    )
    assert rc == 0
    back = an.design.load_chart(tmp_path / "c.nc")
    np.testing.assert_array_equal(back.rate, chart.rate)
    rc, _, err = run(
        capsys, "design", "--preset", "paper-1dof", *grid, "--chart-data", str(tmp_path / "c.nc")
    )
    assert rc == 2 and "--force" in one_error_line(err)


# --- orbit -------------------------------------------------------------------------------------
def test_orbit_that_does_not_exist_says_why_and_how_to_guess(capsys):
    """With the stop at s = 0.08 m beyond the forced amplitude F1 = |P0 / (alpha^2 - omega^2 +
    i c omega)| (computed here from the model's coefficients), the error gives F1 and --guess."""
    model = vi.preset("paper-1dof", s=0.08)
    F1 = model.P0 / abs(complex(model.alpha**2 - model.omega**2, model.c * model.omega))
    assert F1 < 0.08
    rc, out, err = run(capsys, "orbit", "--preset", "paper-1dof", "--set", "s=0.08")
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert f"F1 = P0 / |alpha^2 - omega^2 + i c omega| = {F1:.6g} m" in line
    assert "--guess T:V" in line and f"{2 * math.pi / model.omega:.6g}" in line


def test_orbit_guess_reaches_the_apis_orbit(capsys):
    """A rough --guess T:V converges to the orbit the API finds from the closed form (impact
    time to 1e-12 s, v_minus to 1e-12 m/s: both are Newton's fixed point at tol 1e-13)."""
    model = vi.preset("paper-1dof")
    want = an.find_periodic_orbit(model)
    rc, out, _ = run(
        capsys, "orbit", "--preset", "paper-1dof", "--guess",
        f"{float(want.t[0]) * 1.05}:{float(want.v_minus[0]) * 0.9}", "--json",
    )  # fmt: skip
    assert rc == 0
    got = json.loads(out)["orbit"]
    assert abs(got["t"][0] - float(want.t[0])) < 1e-12
    assert abs(got["v_minus"][0] - float(want.v_minus[0])) < 1e-12


@pytest.mark.parametrize("guess", ["1", "1:a", "1:0.1:5", "1:0.1,0.2,0.3"])
def test_bad_guess_is_one_line(capsys, guess):
    rc, _, err = run(capsys, "orbit", "--preset", "paper-1dof", "--guess", guess)
    assert rc == 2 and "'guess'" in one_error_line(err)
