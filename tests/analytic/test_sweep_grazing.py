"""Sweeps mark grazing transitions (sweep.grazing_transitions), checked against the closed form.

The paper's 1-DOF case (R = 0.65, s = 0.0005) has two coexisting period-1 motions below
omega_ratio ~ 0.87: the one-impact orbit of eqs. (3)-(6), whose interior gap minimum reaches the
stop at omega_ratio = 0.826011729659 (the grazing located by the continuation tests; below it the
orbit passes through the stop, so it does not exist), and a two-impact orbit, which a run from rest
reaches everywhere below ~0.8745 (where it ends at a fold, its slowest impact still at ~40 % of the
peak speed). A sweep from rest therefore never sees the grazing; started on the closed-form
one-impact orbit of omega_ratio = 0.83, it follows that orbit down to the grazing and then jumps to
the two-impact orbit. The reference for the grazing point is the closed form's gap margin (a root
in omega_ratio), independent of the sweep.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure
from scipy.optimize import brentq

import vibroimpact as vi
from vibroimpact import plot
from vibroimpact.analysis import closest_approach, find_grazing, periodic_orbit_closed_form
from vibroimpact.sweep import SweepSettings

# the module (the package attribute `vibroimpact.sweep` is the function)
grazing_transitions = importlib.import_module("vibroimpact.sweep").grazing_transitions

# 60 periods per point, as in tests/unit/test_sweep.py; the one-impact orbit here has multipliers
# of modulus 0.633, so 52 transient periods shrink the start's offset by 0.633^52 ~ 5e-11
SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False, workers=1)
GRAZING_CONTINUATION = 0.826011729659  # tests/analytic/test_continuation.py::test_cli_continue


@pytest.fixture(scope="module")
def model():
    return vi.preset("paper-1dof")


def one_impact(model, w):
    """The closed-form one-impact orbit (the '+' root, v_minus > 0) at omega_ratio = w."""
    return periodic_orbit_closed_form(model.replace(omega_ratio=w))[0]


@pytest.fixture(scope="module")
def grazing_point(model):
    """omega_ratio where the closed-form orbit's interior gap minimum reaches the stop."""
    w = brentq(lambda w: one_impact(model, w).gap_margin, 0.82, 0.84, xtol=1e-14)
    assert w == pytest.approx(GRAZING_CONTINUATION, abs=1e-9)  # the continuation agrees
    return w


@pytest.fixture(scope="module")
def across(model):
    """A sweep across the grazing, started on the one-impact orbit of omega_ratio = 0.83."""
    start = one_impact(model, 0.83)
    t0 = -start.t_impact  # absolute t = 0 on the orbit's local clock
    values = [0.815, 0.82, 0.825, 0.83, 0.835, 0.84]
    settings = SETTINGS.replace(x0=[start.x(t0)], v0=[start.v(t0)])
    return vi.sweep(model, "omega_ratio", values, **{**FAST, "settings": settings})


# --- closest_approach ------------------------------------------------------------------------
def test_closest_approach_against_closed_forms():
    # constant force -1 (omega ~ 0), no spring: x = v0 t - t^2 / 2 turns at t = v0, x = v0^2 / 2
    sysm = vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[0.0]],
        f_cos=[-1.0],
        f_sin=[0.0],
        omega=1e-12,
        stops=(vi.Stop(0, 0.5, 1, 0.8),),
    )
    v0 = 1.0 - 1e-4
    tr = vi.simulate(sysm, 1.5, v0=[v0])
    a = closest_approach(tr)
    # the interpolant reproduces a quadratic to rounding: 1e-15 m, 1e-9 s (a root of x')
    assert a.gap == pytest.approx(0.5 - v0**2 / 2, abs=1e-15) and a.stop == 0
    assert a.t == pytest.approx(v0, abs=1e-9)
    assert closest_approach(tr, t_from=1.0) is None and closest_approach(tr, t_to=0.99) is None
    assert closest_approach(tr, t_from=0.99, t_to=1.01) == a
    # find_grazing reports the same minimum as a near graze within tol, and takes a window too
    assert [(e.kind, e.t) for e in find_grazing(tr, tol=1e-3)] == [("near-grazing", a.t)]
    assert find_grazing(tr, tol=1e-3, t_from=1.0) == ()
    assert find_grazing(tr, tol=1e-3, t_to=0.99) == ()
    # undamped harmonic motion x = A cos t below a stop at s > A: every minimum of the gap is
    # s - A (at t = 2 pi n), and the smallest found is that
    osc = vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[1.0]],
        f_cos=[0.0],
        f_sin=[0.0],
        omega=1.0,
        stops=(vi.Stop(0, 1.25, 1, 0.8),),
    )
    tr = vi.simulate(osc, 20.0, x0=[1.0], rtol=1e-11)
    a = closest_approach(tr, t_from=3.0)
    assert a.gap == pytest.approx(0.25, abs=1e-9)
    assert min(abs(a.t - 2 * math.pi), abs(a.t - 4 * math.pi)) < 1e-6
    # an impacting flight ends in the stop, not at an interior minimum: no approach
    hit = vi.simulate(sysm, 1.5, v0=[1.1])
    assert len(hit.impacts) == 1 and closest_approach(hit, t_to=float(hit.impacts.t[0])) is None


# --- the grazing of the paper's one-impact orbit ---------------------------------------------
def test_sweep_marks_the_grazing_in_its_interval(across, grazing_point):
    ds = across.sel(axis="omega_ratio")
    w = ds.omega_ratio.values
    # the jump: one impact per period on the orbit above the grazing, two below
    np.testing.assert_array_equal(ds.n_impacts_per_period.values, [2, 2, 2, 1, 1, 1])
    assert list(ds.transition.values) == [False, False, True, False, False, False]
    marked = np.nonzero(ds.grazing_transition.values)[0]
    assert marked.tolist() == [2]
    assert w[2] < grazing_point < w[3]
    # the estimate extrapolates min_gap / amplitude linearly from 0.835 and 0.83; min_gap is
    # convex in omega_ratio (second difference ~2 % of the first here), so the secant errs by a
    # few 1e-5: 2.5e-4 (5 % of the spacing) holds with margin, and misses any estimate that is
    # not the extrapolation (e.g. the midpoint is 1.5e-3 away)
    assert abs(float(ds.grazing_parameter.values[2]) - grazing_point) < 2.5e-4
    # no point of the sweep grazes at the run's tolerances (the closest passes 3.8e-5 m away)
    assert not ds.grazing.any()


def test_sweep_min_gap_is_the_closed_form_gap_margin(across, model):
    ds = across
    for i in (3, 4, 5):
        cf = one_impact(model, float(ds.omega_ratio[i]))
        # the orbit's interior gap minimum (eqs. 3-6) is the run's closest approach: the run's
        # error (atol 1e-12 m + rtol 1e-9 |x|) gives ~1e-12 m (the transient left, 5e-11 of an
        # offset < 1e-4 m, less): 1e-10 m holds with margin and is 4e-6 of the gap
        assert float(ds.min_gap[i]) == pytest.approx(cf.gap_margin, abs=1e-10)
        assert float(ds.min_v_minus[i]) == pytest.approx(cf.v_minus, rel=1e-7)
    # below the grazing the two-impact orbit's flights never turn back before the stop
    assert np.all(np.isnan(ds.min_gap.values[:3]))
    assert np.all(ds.min_v_minus.values[:3] > 0.5 * ds.peak_speed.values[:3])


def test_no_transition_away_from_the_grazing(model):
    # period-1 with one impact throughout; the approach stays > 20 % of the amplitude
    ds = vi.sweep(model, "omega_ratio", [0.9, 0.93, 0.96, 0.99], **FAST)
    assert set(ds.classification.values) == {"period-1"}
    assert not ds.transition.any() and not ds.grazing_transition.any()
    assert np.all(np.isnan(ds.grazing_parameter.values))
    assert np.all(ds.min_gap / ds.amplitude > 0.2)


def test_fold_jump_is_not_a_grazing_transition(model, grazing_point):
    # from rest: the two-impact orbit up to its fold at ~0.8745, then the one-impact orbit
    values = [0.85, 0.86, 0.87, 0.88, 0.89, 0.90]
    ds = vi.sweep(model, "omega_ratio", values, **FAST).sel(axis="omega_ratio")
    np.testing.assert_array_equal(ds.n_impacts_per_period.values, [2, 2, 2, 1, 1, 1])
    assert ds.transition.values.tolist() == [False, False, True, False, False, False]
    assert not ds.grazing_transition.any()
    # why: the one-impact side's approach extrapolates to the true grazing (closed form),
    # 0.054 = 5.4 spacings below 0.88 (the mark needs <= 2), and the two-impact side's slowest
    # impact is at 40 % of the peak speed (g_M = 0.18) and closing towards a zero ~4 spacings off
    assert 0.88 - grazing_point > 4 * 0.01
    g_m = (ds.min_v_minus / ds.peak_speed).values[:3] ** 2
    assert g_m[2] > 0.1 and g_m[2] / (g_m[1] - g_m[2]) > 3


def test_bifurcation_diagram_marks_the_grazing(across):
    ax = Figure().add_subplot()
    drawn = plot.bifurcation_diagram(across, ax=ax)
    lines = drawn[1:]
    assert len(lines) == 1 and lines[0].get_linestyle() == "--"
    np.testing.assert_allclose(lines[0].get_xdata(), [0.8275, 0.8275], rtol=1e-15)  # midway
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts.count("grazing transition") == 1


# --- the criterion on hand-built data --------------------------------------------------------
def line(p, n, gap=None, vmin=None, cls=None, amplitude=1.0, speed=1.0):
    """A hand-built 1-D sweep over ``p``: impacts per period, closest approach, slowest impact."""
    m = len(p)
    cls = ["period-1"] * m if cls is None else cls
    nan = [math.nan] * m
    data = dict(
        classification=np.array(cls, dtype=object),
        period_n=[1 if c.startswith("period") else (0 if c == "no impact" else -1) for c in cls],
        n_impacts_per_period=np.asarray(n, dtype=float),
        min_gap=nan if gap is None else gap,
        min_v_minus=nan if vmin is None else vmin,
        amplitude=[amplitude] * m,
        peak_speed=[speed] * m,
    )
    return xr.Dataset({k: ("p", v) for k, v in data.items()}, coords={"p": np.asarray(p, float)})


def _marks(ds):
    return grazing_transitions(ds).sel(axis="p")


def test_exact_power_laws_give_the_grazing_parameter():
    p_star, d = 1.2345, 0.01
    p = 1.2 + d * np.arange(8)
    n = np.where(p < p_star, 1.0, 2.0)
    # below: the orbit without the new impact, gap = 0.3 (p* - p); above: the new impact,
    # v_minus = 0.5 sqrt(p - p*), so (v / peak speed)^2 is linear: both extrapolate exactly
    gap = np.where(p < p_star, 0.3 * (p_star - p), np.nan)
    vmin = np.where(p > p_star, 0.5 * np.sqrt(np.abs(p - p_star)), np.nan)
    for use_gap, use_v in ((True, False), (False, True)):
        ds = line(p, n, gap=gap if use_gap else None, vmin=vmin if use_v else None)
        got = _marks(ds)
        assert got.transition.values.tolist() == [False, False, False, True] + [False] * 4
        assert got.grazing_transition.values.tolist() == got.transition.values.tolist()
        assert float(got.grazing_parameter[3]) == pytest.approx(p_star, abs=1e-12)
    # the same laws sampled in reverse order mark the same interval (stored at its lower point)
    rev = _marks(line(p[::-1], n[::-1], gap=gap[::-1]))
    assert rev.grazing_transition.values[::-1].tolist() == [False] * 3 + [True] + [False] * 4


def test_grid_spacing_decides_near_another_transition():
    # the paper's fold at 1.9364: the non-impacting motion beyond it approaches the stop at
    # g_F = 0.05 with slope ~1 per unit, extrapolating to a grazing 0.05 beyond the fold
    def fold(d):
        p = 1.9364 + d * np.array([-2.5, -1.5, -0.5, 0.5, 1.5, 2.5])
        n = np.where(p < 1.9364, 1.0, 0.0)
        cls = ["period-1" if x < 1.9364 else "no impact" for x in p]
        gap = np.where(p > 1.9364, 0.05 + 1.0 * (p - 1.9364), np.nan)
        vmin = np.where(p < 1.9364, 0.8, np.nan)
        return _marks(line(p, n, gap=gap, vmin=vmin, cls=cls))

    fine = fold(0.01)
    assert fine.transition.values.tolist() == [False, False, True, False, False, False]
    # 0.055 = 5.5 spacings from the point beyond the fold to the extrapolated grazing: not marked
    assert not fine.grazing_transition.any()
    # on a grid of spacing 0.04 it is 0.07 = 1.75 spacings: the grid cannot separate the fold
    # from the grazing, and marks it (a fixed threshold on g_F could not tell the grids apart)
    coarse = fold(0.04)
    assert coarse.grazing_transition.values.tolist() == [False, False, True] + [False] * 3
    assert float(coarse.grazing_parameter[2]) == pytest.approx(1.9364 - 0.05, abs=1e-12)


def test_fallback_sides_and_exclusions():
    p = [0.0, 1.0, 2.0]
    # no outer neighbour: the fixed threshold GRAZING_MEASURE = 0.01 on g_F
    for g, hit in ((0.009, True), (0.011, False)):
        got = _marks(line(p[1:], [1, 2], gap=[math.nan, g], vmin=[0.5, 0.5]))
        assert got.grazing_transition.values.tolist() == [False, False]  # 1 impact side: nan
        got = _marks(line(p[1:], [2, 1], gap=[math.nan, g], vmin=[0.5, 0.5]))
        assert got.grazing_transition.values.tolist() == [hit, False]
        assert math.isnan(float(got.grazing_parameter[0]))
    # an approach that opens towards the transition is not grazing, however small
    got = _marks(line(p, [1, 1, 2], gap=[0.001, 0.002, math.nan]))
    assert got.transition.values.tolist() == [False, True, False]
    assert not got.grazing_transition.any()
    # a chatter side's slow impacts do not make a grazing; a failed point makes no transition
    chat = line(p, [1, 1, 30], vmin=[0.5, 0.5, 1e-9], cls=["period-1", "period-1", "chatter"])
    assert _marks(chat).transition.values.tolist() == [False, True, False]
    assert not _marks(chat).grazing_transition.any()
    slow = line(p, [1, 1, 3], vmin=[0.5, 0.5, 1e-3], cls=["period-1", "period-1", "irregular"])
    assert _marks(slow).grazing_transition.values.tolist() == [False, True, False]  # fallback
    failed = line(p, [1, 1, 0], gap=[0.1, 0.1, 0.0], cls=["period-1", "period-1", "failed"])
    assert not _marks(failed).transition.any()


def test_two_axes_and_sweep_map():
    p, q = np.array([0.0, 1.0, 2.0, 3.0]), np.array([10.0, 20.0])
    n = np.array([[1, 1], [1, 1], [2, 2], [2, 2]], dtype=float)
    gap = np.array([[0.2, 0.2], [0.1, 0.1], [np.nan, np.nan], [np.nan, np.nan]])
    per_point = dict(
        classification=np.full((4, 2), "period-1", dtype=object),
        period_n=np.ones((4, 2), dtype=int),
        n_impacts_per_period=n,
        min_gap=gap,
        min_v_minus=np.full((4, 2), 0.5),
        amplitude=np.ones((4, 2)),
        peak_speed=np.ones((4, 2)),
        grazing=np.zeros((4, 2), dtype=bool),
    )
    ds = xr.Dataset({k: (("p", "q"), v) for k, v in per_point.items()}, coords={"p": p, "q": q})
    got = grazing_transitions(ds)
    assert got.grazing_transition.dims == ("p", "q", "axis")
    assert (
        got.grazing_transition.sel(axis="p").values.tolist()
        == [[False] * 2, [True] * 2] + [[False] * 2] * 2
    )
    assert not got.transition.sel(axis="q").any()
    np.testing.assert_allclose(got.grazing_parameter.sel(axis="p").values[1], [2.0, 2.0])
    full = ds.merge(got)
    drawn = plot.sweep_map(full)
    edges = drawn[2]
    np.testing.assert_allclose(
        np.array(edges.get_segments()), [[[1.5, 5.0], [1.5, 15.0]], [[1.5, 15.0], [1.5, 25.0]]]
    )


def test_a_mass_pressed_onto_the_stop_for_good_is_classified_contact():
    # closed form: resting on the stop x = s, the 1-DOF mass feels k1 (-s) + |f| cos(w t + phi)
    # towards the stop (the loop terms vanish at rest), so it stays there for good iff
    # s <= s* = -|f| / K; just above s* the force pulls it off once a period (impacts follow)
    model = vi.preset("paper-1dof")
    sysm = model.system()
    s_star = -float(np.hypot(sysm.f_cos[0], sysm.f_sin[0]) / sysm.K[0, 0])
    values = [s_star - 5e-4, s_star - 2e-5, s_star + 2e-5, s_star + 2e-4]
    ds = vi.sweep(
        model,
        "s",
        values,
        workers=1,
        settings=SweepSettings(transient_periods=40, periods_kept=4, keep=4, x0=(s_star - 6e-4,)),
        progress=False,
    )
    cls = [str(c) for c in ds.classification.values]
    assert cls[:2] == ["contact", "contact"]
    assert "contact" not in cls[2:] and all(n > 0 for n in ds.n_impacts.values[2:])
