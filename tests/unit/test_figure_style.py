"""The figures' structure: true class colours, legends, labels, non-overlapping ticks, the
impact map (each figure is also rendered to PNG and looked at by hand when it changes)."""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import vibroimpact as vi  # noqa: E402
from vibroimpact import plot  # noqa: E402
from vibroimpact.analysis import find_periodic_orbit  # noqa: E402
from vibroimpact.sweep import CLASSIFICATIONS  # noqa: E402


def class_grid(classes, period_n):
    """A hand-built 2-D sweep (2 x 3) with the given classes and period_n."""
    cls = np.array(classes, dtype=object).reshape(2, 3)
    return xr.Dataset(
        {
            "classification": (("a", "b"), cls),
            "period_n": (("a", "b"), np.asarray(period_n).reshape(2, 3)),
        },
        coords={"a": [0.0, 1.0], "b": [10.0, 20.0, 30.0]},
        attrs={"model_class": "OneDOF"},
    )


def cell_colours(mesh, shape):
    """The RGBA of each cell (x index first), as drawn."""
    rgba = mesh.to_rgba(np.asarray(mesh.get_array()).reshape(shape[::-1]))
    return np.transpose(rgba, (1, 0, 2))


def test_sweep_map_draws_each_points_true_class_in_its_fixed_colour():
    # chatter and stick-slip points whose impacts repeat (period_n = 1) and an irregular one
    # (period_n = -1): each keeps its class's colour, never period-1's or 'none'
    classes = ["period-1", "chatter", "stick-slip", "irregular", "period-2", "no impact"]
    ds = class_grid(classes, [1, 1, 1, -1, 2, 0])
    mesh, cbar = plot.sweep_map(ds)[:2]
    got = cell_colours(mesh, (2, 3))
    for k, name in enumerate(classes):
        i, j = divmod(k, 3)
        assert tuple(got[i, j]) == pytest.approx(to_rgba(plot.class_colour(name))), name
    labels = [t.get_text() for t in cbar.ax.get_yticklabels()]
    assert sorted(labels) == sorted(classes)
    # the same class has the same colour in another figure with other classes present
    other = class_grid(["chatter"] * 3 + ["period-3"] * 3, [1] * 3 + [3] * 3)
    mesh2 = plot.sweep_map(other)[0]
    assert tuple(cell_colours(mesh2, (2, 3))[0, 0]) == pytest.approx(tuple(got[0, 1]))
    # the colours of distinct classes differ
    colours = {to_rgba(plot.class_colour(c)) for c in CLASSIFICATIONS if c != "period-n"}
    assert len(colours) == len(CLASSIFICATIONS) - 1
    ax = mesh.axes
    assert ax.get_title() and ax.get_xlabel() == "a" and ax.get_ylabel() == "b"


def test_sweep_map_of_period_n_names_no_repeat_and_uses_class_colours():
    ds = class_grid(["period-1"] * 6, [1, 1, 2, -1, 0, 1])
    mesh, cbar = plot.sweep_map(ds, var="period_n")[:2]
    labels = [t.get_text() for t in cbar.ax.get_yticklabels()]
    assert labels == ["no impact", "period-1", "period-2", "no repeat"]
    got = cell_colours(mesh, (2, 3))
    assert tuple(got[0, 0]) == pytest.approx(to_rgba(plot.class_colour("period-1")))
    assert tuple(got[1, 0]) == pytest.approx(to_rgba(plot.class_colour("irregular")))


def test_stability_map_marks_the_papers_gains_where_they_are():
    from vibroimpact.analysis import design

    model = vi.preset("paper-1dof")
    chart = design.stability_chart(model, [-0.2, 0.2], [-0.04, 0.0])
    ax = Figure().add_subplot()
    drawn = plot.stability_map(chart, ax=ax, mark=(model.p, model.q))
    (paper,) = [a for a in drawn if label_of(a).startswith("paper")]
    # the paper's section 3.2 loop: p = 0, q = -0.01 Ns/m (q on x, p on y)
    np.testing.assert_array_equal(paper.get_offsets(), [[-0.01, 0.0]])
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("model (p, q) = (0, 0)") for t in texts)
    assert any(t.startswith("paper (p, q) = (0, -0.01)") for t in texts)
    assert ax.get_xlabel() == "q [Ns/m]" and ax.get_ylabel() == "p [N/m]" and ax.get_title()
    # another model is not the paper's case: no paper mark
    other = design.stability_chart(model.replace(R=0.7), [-0.1, 0.1], [-0.01, 0.0])
    assert not [a for a in plot.stability_map(other) if label_of(a).startswith("paper")]


def test_branch_legend_explains_stability_and_every_special_point():
    br = SimpleNamespace(
        values=np.linspace(0.9, 1.1, 5),
        v_minus=np.array([1.0, 1.1, 1.2, 1.3, 1.4]),
        stable=np.array([True, True, False, False, True]),
        special=[
            SimpleNamespace(kind="period_doubling", index=2, parameter=1.0),
            SimpleNamespace(kind="fold", index=4, parameter=1.1),
        ],
        parameter="omega_ratio",
        model=vi.preset("paper-1dof"),
    )
    ax = Figure().add_subplot()
    plot.branch(br, ax=ax)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["branch (stable)", "branch (unstable)", "period doubling", "fold"]
    assert ax.get_xlabel() == r"$\omega/\alpha$ [-]" and "[m/s]" in ax.get_ylabel()
    assert "1-DOF" in ax.get_title()


def test_bifurcation_diagram_labels_the_models_value():
    ds = xr.Dataset(
        {"v_minus": (("omega_ratio", "impact"), np.ones((3, 2)))},
        coords={"omega_ratio": [0.9, 1.0, 1.1]},
        attrs={"model_class": "OneDOF"},
    )
    ax = Figure().add_subplot()
    plot.bifurcation_diagram(ds, ax=ax, mark=0.99)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[1] == r"model's value $\omega/\alpha$ = 0.99"
    assert ax.get_title().startswith("1-DOF")


def label_of(artist):
    return getattr(artist, "get_label", lambda: "")()


def overlaps(labels, renderer):
    boxes = [t.get_window_extent(renderer) for t in labels if t.get_visible() and t.get_text()]
    return [(a, b) for a, b in itertools.combinations(boxes, 2) if a.overlaps(b)]


@pytest.fixture(scope="module")
def runs():
    one = vi.simulate(vi.preset("paper-1dof", q=-0.01), t_end=60.0)
    two = vi.simulate(vi.preset("paper-2dof", f=0.1), t_end=80.0)
    return one, two


def test_overview_ticks_do_not_overlap_and_it_shows_regimes_and_settling(runs):
    one, two = runs
    for traj, n_axes in ((one, 3), (two, 4)):
        fig = plot.overview(traj)
        FigureCanvasAgg(fig)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert len(fig.axes) == n_axes
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                assert not overlaps(axis.get_ticklabels(), renderer), (ax.get_title(), axis)
            assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title()
        assert fig.get_suptitle().startswith("1-DOF" if n_axes == 3 else "2-DOF")
        legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
        settled = vi.settling_time(traj).per_dof
        for name, ts in zip(traj.system.names, settled, strict=True):
            if ts is not None:
                assert f"{name} settled: {ts:.1f} s" in legend
    # the 2-DOF run: both masses' phase planes, and its stick phases shaded
    fig = plot.overview(two)
    assert [ax.get_xlabel() for ax in fig.axes[1:3]] == ["x1 [m]", "x2 [m]"]
    assert "friction sticks" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_impact_map_of_a_settled_run_is_the_orbits_fixed_point(runs):
    one, _ = runs
    orbit = find_periodic_orbit(one.model)
    drawn = plot.impact_map(one, t_from=40.0)
    pts = drawn[0].get_offsets()
    assert len(pts) == int(np.sum(one.impacts.t >= 40.0)) > 5
    # settled to 1e-6 m in x(t) - x(t-T) by t = 38 s (settling time): the impacts sit on the
    # orbit's (phase, v_minus) to well within 1e-3 rad and 1e-5 m/s
    # the phase window [o, o + 2 pi) starts at a multiple of pi/2 away from the settled
    # impacts (this orbit's phase is 0.006 rad below 2 pi: the window [0, 2 pi) would put the
    # transient's impacts that converge to it at both edges)
    ax = drawn[0].axes
    lo, hi = ax.get_xlim()
    assert hi - lo == pytest.approx(2 * math.pi) and (lo / (math.pi / 2)) == pytest.approx(
        round(lo / (math.pi / 2))
    )
    phase = lo + (one.system.omega * orbit.t[0] - lo) % (2 * math.pi)
    assert lo + math.pi / 8 < phase < hi - math.pi / 8
    np.testing.assert_allclose(pts[:, 0], phase, atol=1e-3)
    np.testing.assert_allclose(pts[:, 1], orbit.v_minus[0], atol=1e-5)
    assert ax.get_title()


def test_impact_map_of_a_sweep_draws_every_kept_impact():
    ds = xr.Dataset(
        {
            "v_minus": (("q", "impact"), [[1.0, 2.0], [3.0, np.nan]]),
            "phase": (("q", "impact"), [[0.5, 1.0], [2.0, np.nan]]),
            "impact_stop": (("q", "impact"), [[0, 0], [0, -1]]),
        },
        coords={"q": [-0.01, 0.0]},
    )
    sc, cbar = plot.impact_map(ds)
    np.testing.assert_array_equal(sc.get_offsets(), [[0.5, 1.0], [1.0, 2.0], [2.0, 3.0]])
    np.testing.assert_array_equal(sc.get_array(), [-0.01, -0.01, 0.0])
    assert cbar.ax.get_ylabel() == "q [Ns/m]"
    with pytest.raises(vi.ParameterError):
        plot.impact_map(object())


def test_bifurcation_diagram_colours_each_point_by_its_class():
    ds = xr.Dataset(
        {
            "v_minus": (("f", "impact"), [[1.0, np.nan], [2.0, 2.5], [3.0, np.nan]]),
            "classification": ("f", np.array(["period-1", "stick-slip", "chatter"], object)),
        },
        coords={"f": [0.0, 0.05, 0.1]},
    )
    ax = Figure().add_subplot()
    (sc,) = plot.bifurcation_diagram(ds, ax=ax)
    want = [to_rgba(plot.class_colour(c)) for c in ("period-1", "stick-slip", "stick-slip")]
    want.append(to_rgba(plot.class_colour("chatter")))
    np.testing.assert_allclose(sc.get_facecolors(), want)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["period-1", "chatter", "stick-slip"]
    assert ax.get_xlabel() == "f [N]"
