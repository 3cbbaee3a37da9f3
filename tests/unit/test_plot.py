"""Figure functions: they draw on the given axes, return what they drew, change no global state."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

import vibroimpact as vi  # noqa: E402
from vibroimpact import plot  # noqa: E402
from vibroimpact.errors import ParameterError  # noqa: E402


@pytest.fixture(scope="module")
def traj():
    model = vi.preset("paper-1dof", q=-0.01)
    return vi.simulate(model, t_end=20.0, loop="supervised", kicks=[vi.Kick(t=8.0, dv=0.01)])


@pytest.fixture(scope="module")
def traj2():
    return vi.simulate(vi.preset("paper-2dof"), t_end=20.0)


@pytest.fixture
def ax():
    return Figure().add_subplot()


def test_time_history_draws_on_given_axes(traj, ax):
    drawn = plot.time_history(traj, ax=ax)
    assert all(isinstance(a, Line2D) for a in drawn)
    assert all(a.axes is ax for a in drawn)
    assert len(drawn) == 2  # the curve and the stop line
    assert drawn[1].get_ydata()[0] == pytest.approx(traj.model.s)
    assert np.max(drawn[0].get_ydata()) <= traj.model.s + 1e-12


def test_time_history_dof_and_range(traj2, ax):
    drawn = plot.time_history(traj2, ax=ax, dof=1, t_range=(5.0, 12.0))
    t = drawn[0].get_xdata()
    assert t.min() == 5.0 and t.max() == 12.0
    assert np.allclose(drawn[0].get_ydata(), traj2.x(t)[:, 1])
    assert len(plot.time_history(traj2, ax=Figure().add_subplot())) == 3  # x1, x2, stop on x2


def test_new_figure_when_no_axes(traj):
    before = plt.get_fignums()
    drawn = plot.phase_plane(traj)
    assert isinstance(drawn[0].figure, Figure)
    assert plt.get_fignums() == before  # not registered with pyplot: nothing to show or leak


def test_samples_keep_impact_corners(traj):
    t, y = plot.dense_samples(traj)
    assert np.all(np.diff(t) >= 0)
    for ti in traj.impacts.t:
        at = np.nonzero(t == ti)[0]
        assert at.size == 2
        assert np.array_equal(y[at[0]], traj.state(ti, side="left"))
        assert np.array_equal(y[at[1]], traj.state(ti, side="right"))
    # the step boundaries are all in the sample
    assert np.all(np.isin(traj.t, t))


def test_phase_plane_has_vertical_jumps(traj, ax):
    drawn = plot.phase_plane(traj, ax=ax, dof=0)
    x, v = drawn[0].get_xdata(), drawn[0].get_ydata()
    vm = traj.impacts.v_minus[0]  # the stop is above (side +1): towards it is x' > 0
    vp = traj.impacts.v_plus[0]
    k = np.nonzero(np.isclose(v[:-1], vm, rtol=1e-9) & np.isclose(v[1:], vp, rtol=1e-9))[0]
    assert k.size >= 1
    # same position (to rounding): a sharp vertical segment at the stop
    assert x[k[0]] == pytest.approx(x[k[0] + 1], rel=0, abs=1e-15)
    assert drawn[1].get_xdata()[0] == pytest.approx(traj.model.s)


def test_transient_log_scale_mu_and_loop_spans(traj, ax):
    drawn = plot.transient(traj, ax=ax)
    assert ax.get_yscale() == "log"
    lines = [a for a in drawn if isinstance(a, Line2D)]
    assert len(lines) == 2  # the curve and mu
    assert lines[1].get_ydata()[0] == traj.model.mu
    spans = [a for a in drawn if not isinstance(a, Line2D)]
    assert len(spans) == len(traj.loop_intervals) >= 1
    t = lines[0].get_xdata()
    e = lines[0].get_ydata()
    ok = np.isfinite(e)
    assert np.allclose(e[ok], np.abs(traj.delay_difference(t[ok])[:, 0]))


def test_transient_mu_override_and_all_dofs(traj2, ax):
    drawn = plot.transient(traj2, ax=ax, mu=1e-5)
    lines = [a for a in drawn if isinstance(a, Line2D)]
    assert len(lines) == 3
    assert lines[-1].get_ydata()[0] == 1e-5


def test_overview_returns_figure_with_three_panels(traj, tmp_path):
    fig = plot.overview(traj)
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    out = plot.save_figure(fig, tmp_path / "o.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["o.png"]
    given = Figure()
    assert plot.overview(traj, fig=given) is given


def test_save_figure_rejects_unknown_type(traj, tmp_path):
    with pytest.raises(ParameterError):
        plot.save_figure(plot.overview(traj), tmp_path / "o.xyz")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", ["time", "phase", "transient"])
def test_trajectory_plot_delegates(traj, ax, kind):
    drawn = traj.plot(kind, ax=ax)
    assert drawn and all(a.axes is ax for a in drawn)


def test_bad_dof(traj, ax):
    with pytest.raises(ParameterError):
        plot.time_history(traj, ax=ax, dof=3)
    with pytest.raises(ParameterError):
        plot.phase_plane(traj, ax=ax, t_range=(50.0, 60.0))


def test_stability_map_draws_the_computed_chart(ax):
    """plot.stability_map draws what analysis.design.stability_chart computed: the filled
    contours span the chart's rates, q on x and p on y, the marks where they were asked."""
    from vibroimpact.analysis import design

    model = vi.preset("paper-1dof")
    chart = design.stability_chart(model, np.linspace(-0.3, 0.3, 3), np.linspace(-0.06, 0.02, 4))
    figures_before = plt.get_fignums()
    drawn = plot.stability_map(chart, ax=ax, mark=(model.p, model.q), optimum=(0.1, -0.02))
    assert plt.get_fignums() == figures_before
    filled = drawn[0]
    assert filled.levels[0] == pytest.approx(np.nanmin(chart.rate))
    assert filled.levels[-1] == pytest.approx(np.nanmax(chart.rate))
    markers = [a for a in drawn if isinstance(a, Line2D)]
    assert [tuple(np.ravel(m.get_xydata())) for m in markers] == [(model.q, model.p), (-0.02, 0.1)]
    assert ax.get_xlabel().startswith("q") and ax.get_ylabel().startswith("p")
    assert not hasattr(
        plot, "stability_chart"
    )  # the drawing and the computing function have distinct names
