"""Loose ends of what a user sees: ``orbit --json`` carries the delayed rate's error, ``sweep
--json`` counts every class (the friction 'stick-slip' too), ``Trajectory.plot`` draws the
impact map."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.cli import main
from vibroimpact.sweep import CLASSIFICATIONS, SweepSettings

matplotlib.use("Agg")


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_orbit_json_carries_the_delayed_rate_error(capsys):
    """The delayed block's rate_error is the API's DelayedSpectrum.rate_error (same N)."""
    out = run_json(capsys, ["orbit", "--preset", "paper-1dof", "--set", "q=-0.01", "--json"])
    model = vi.preset("paper-1dof", q=-0.01)
    ds = an.delayed_spectrum(an.find_periodic_orbit(model), N=24)
    assert out["delayed"]["rate"] == pytest.approx(ds.rate, rel=1e-12)
    assert out["delayed"]["rate_error"] == pytest.approx(ds.rate_error, rel=1e-6)
    assert 0.0 < out["delayed"]["rate_error"] < 1e-3


def test_sweep_json_counts_stick_slip_and_every_class(capsys):
    """The paper's 2-DOF case at f = 0 (no friction) and f = 0.1 N (a stick phase each period,
    tests/analytic/test_sweep_classes.py): the counts are the API's classes, one 'stick-slip',
    and every fixed class is listed (0 when absent)."""
    argv = ["sweep", "--preset", "paper-2dof", "--param", "f=0:0.1:2", "--transient-periods"]
    out = run_json(capsys, [*argv, "20", "--keep", "4", "--workers", "1", "--json"])
    ds = vi.sweep(
        vi.preset("paper-2dof"),
        "f",
        [0.0, 0.1],
        settings=SweepSettings(transient_periods=20, keep=4),
        workers=1,
        progress=False,
    )
    classes = [str(c) for c in ds["classification"].values]
    assert classes[1] == "stick-slip" and out["counts"]["stick-slip"] == 1
    for c in CLASSIFICATIONS:
        if c != "period-n":
            assert out["counts"][c] == classes.count(c)
    assert sum(out["counts"].values()) == out["points"] == 2


def test_trajectory_plot_draws_the_impact_map():
    """kind='impact_map': one point per impact at (omega t mod 2 pi, v_minus) of the run, the
    phase in the figure's window of length 2 pi."""
    model = vi.preset("paper-1dof")
    tr = vi.simulate(model, 20 * model.T)
    art = tr.plot(kind="impact_map")
    xy = np.asarray(art[0].get_offsets())
    imp = tr.impacts
    lo = art[0].axes.get_xlim()[0]  # the phase window [lo, lo + 2 pi) (plot._phase_origin)
    np.testing.assert_allclose(
        xy[:, 0], lo + np.mod(model.omega * imp.t - lo, 2 * np.pi), rtol=1e-12
    )
    np.testing.assert_allclose(xy[:, 1], imp.v_minus, rtol=1e-12)
    with pytest.raises(ValueError, match="impact_map"):
        tr.plot(kind="poincare")
