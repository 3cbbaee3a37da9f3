"""Figures of a general model's periodic orbit and continued branch.

The curves are checked against the orbit and the branch themselves, by properties the
drawing could get wrong: one period from the first event (the time axis runs over [0, P]),
a closed curve in the phase plane (the end of the last flight is the state before the first
event, to the flow's tolerance), the events drawn at their states before and after, the
branch's curve at its points' speeds and the special points at their located parameters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vibroimpact import analysis as an
from vibroimpact import plot
from vibroimpact.analysis.general import continue_general_orbit
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def soft_orbit():
    return an.find_general_orbit(load_general_model(EXAMPLES / "soft_stop.toml"))


def _curve(ax):
    """The drawn lines with more than 2 points (the flights), concatenated."""
    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
    return (
        lines,
        np.concatenate([ln.get_xdata() for ln in lines]),
        np.concatenate([ln.get_ydata() for ln in lines]),
    )


def test_the_orbit_figure_draws_one_closed_period_with_its_events(soft_orbit):
    """soft_stop: two flights (one per mode, a colour each), t - t_1 over [0, P]; the phase
    curve closes (end of the last flight = the state before the first event, 1e-9: DOP853's
    dense output at rtol 1e-12); the markers sit at the events' states."""
    orbit = soft_orbit
    fig = plot.general_orbit(orbit)
    ax_t, ax_p = fig.axes[:2]
    lines, t, x = _curve(ax_t)
    assert len(lines) == 2 and lines[0].get_color() != lines[1].get_color()
    assert t.min() == 0.0 and t.max() == pytest.approx(orbit.period, rel=1e-14)
    plines, px, pv = _curve(ax_p)
    np.testing.assert_allclose([px[-1], pv[-1]], orbit.y_minus[0], atol=1e-9)
    np.testing.assert_allclose([px[0], pv[0]], orbit.y_plus[0], atol=0)
    marks = {(float(ln.get_xdata()[0]), float(ln.get_ydata()[0]))
             for ln in ax_p.get_lines() if ln.get_marker() not in ("None", "")}  # fmt: skip
    for ym in orbit.y_minus:
        assert (float(ym[0]), float(ym[1])) in marks
    assert "P = 4.48799" in fig.get_suptitle() and "(stable)" in fig.get_suptitle()
    assert ax_p.get_xlabel() == "$x$" and ax_p.get_ylabel() == "$v$"


def test_the_orbit_figure_names_the_delayed_rate_when_given():
    """paper_1dof (delay T = P): with its delayed spectrum the title gives the rate under the
    delays, not the frozen-delay multipliers; the stop is the declared one, s."""
    model = load_general_model(EXAMPLES / "paper_1dof.toml")
    orbit = an.find_general_orbit(model)
    spec = an.general_delayed_spectrum(orbit)
    fig = plot.general_orbit(orbit, spectrum=spec)
    assert f"{spec.rate:.4g}" in fig.get_suptitle() and "under the delays" in fig.get_suptitle()
    stops = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "stop"]
    assert len(stops) == 1 and stops[0].get_ydata()[0] == model.parameters()["s"]


def test_the_branch_figure_draws_the_points_and_the_special_points(soft_orbit):
    """soft_stop followed in F: one curve per event at the points' speeds, the parameter's
    symbol on the x axis; the stability panel at the multipliers' moduli with the boundary 1.
    A special point (made here: the detection itself is tested in analysis) is drawn at its
    parameter value."""
    br = continue_general_orbit(soft_orbit, "F", 0.25, step=0.25)
    fig = plot.general_branch_figure(br)
    top, bottom = fig.axes[:2]
    assert top.get_xlabel() == "" and bottom.get_xlabel() == "$F$"
    curves = [ln for ln in top.get_lines() if ln.get_linestyle() in ("-", "--")]
    drawn = np.concatenate([ln.get_ydata() for ln in curves])
    speeds = np.concatenate([[o.speeds[j] for o in br.orbits] for j in range(2)])
    np.testing.assert_array_equal(np.sort(drawn), np.sort(speeds))
    branch_lines = [ln for ln in bottom.get_lines() if ln.get_label() != "stability boundary"]
    moduli = np.concatenate([ln.get_ydata() for ln in branch_lines])
    np.testing.assert_allclose(moduli, [np.max(np.abs(o.multipliers)) for o in br.orbits])
    (boundary,) = [ln for ln in bottom.get_lines() if ln.get_label() == "stability boundary"]
    assert np.all(np.asarray(boundary.get_ydata()) == 1.0)
    from dataclasses import replace

    from vibroimpact.analysis.general import GeneralSpecialPoint

    sp = GeneralSpecialPoint("fold", float(br.values[1]), br.orbits[1])
    marked = plot.general_branch(replace(br, special=(sp,)))
    (mk,) = [a for a in marked if a.get_marker() == "s"]
    np.testing.assert_array_equal(mk.get_xdata(), [br.values[1]] * 2)
    np.testing.assert_array_equal(mk.get_ydata(), br.orbits[1].speeds)
    assert "fold at $F$" in mk.get_label()


def test_general_symbols():
    """Greek names become letters, trailing numbers and underscore parts subscripts."""
    assert plot.general_symbol("theta") == r"$\theta$"
    assert plot.general_symbol("P0") == "$P_{0}$"
    assert plot.general_symbol("kd") == r"$\mathrm{kd}$"
    assert plot.general_symbol("omega_n") == r"$\omega_{n}$"
