"""Pseudo-arclength continuation of periodic impact orbits (analysis/continuation/).

Checked against independent computations: the fixed-parameter Newton shooting
(find_periodic_orbit + floquet_multipliers), the closed-form orbit of eqs. (3)-(6) (its gap
function and its discriminant), and brute-force simulation from rest.

The cases (from a scan of the 1-DOF model, reported with the feature):
* the paper's case (R = 0.65, s = 0.0005) in omega_ratio through 0.99: grazing of an interior gap
  minimum at ~0.8260, a fold at ~1.9364, then (on the unstable upper branch) a zero-velocity
  grazing at ~1.8708; no period doubling (the real multiplier only reaches -0.95 near 1.07);
* R = 0.8, otherwise the paper's case: period doublings at ~1.0140 and ~1.1214; the one at 1.1214
  is supercritical (stable period-2 orbit for omega_ratio below it, down to a grazing at ~1.0867).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import plot
from vibroimpact.analysis import (
    BranchStatus,
    ContinuationOptions,
    continue_orbit,
    continue_period_doubled,
    continue_special_point,
    find_periodic_orbit,
    floquet_multipliers,
    load_branch,
    load_curve,
    measured_contraction,
    periodic_orbit_closed_form,
)
from vibroimpact.errors import NoOrbitError, ParameterError


@pytest.fixture(scope="module")
def paper():
    model = vi.preset("paper-1dof")
    orbit = find_periodic_orbit(model)
    down = continue_orbit(model, "omega_ratio", 0.7, orbit=orbit)
    up = continue_orbit(model, "omega_ratio", 2.0, orbit=orbit)
    return model, down, up


@pytest.fixture(scope="module")
def doubling():
    model = vi.preset("paper-1dof", R=0.8)
    single = continue_orbit(model, "omega_ratio", 1.2)
    pd = next(p for p in single.special_points("period_doubling") if p.parameter > 1.1)
    doubled = continue_period_doubled(single, pd, to=1.0)
    return model, single, pd, doubled


def nearest(branch, value):
    return int(np.argmin(np.abs(branch.values - value)))


def cf_nearest(model, v_minus):
    """The closed-form branch of ``model`` whose v_minus is closest to ``v_minus``."""
    return min(periodic_orbit_closed_form(model), key=lambda c: abs(c.v_minus - v_minus))


# --- the paper's branch ----------------------------------------------------------------------
def test_paper_branch_ends_and_special_points(paper):
    _, down, up = paper
    assert down.values[0] == up.values[0] == 0.99
    assert down.status is BranchStatus.GRAZING and up.status is BranchStatus.GRAZING
    assert [s.kind for s in down.special] == ["grazing"]
    assert [s.kind for s in up.special] == ["fold", "grazing"]
    assert down.special[0].info["type"] == "interior"
    assert up.special[1].info["type"] == "v_minus"
    # no period doubling or Neimark-Sacker on the paper's case; stable up to the fold
    fold = up.special[0]
    before = up.values[: fold.index]
    assert np.all(up.stable[: fold.index]) and np.all(np.diff(before) > 0)
    assert np.all(~up.stable[fold.index + 1 :])
    assert np.all(down.stable)


@pytest.mark.slow
def test_paper_branch_multipliers_match_fixed_parameter_shooting(paper):
    model, down, up = paper
    checked = 0
    for br in (down, up):
        for i in range(len(br)):
            mu_b = br.multipliers[i]
            # skip where find_periodic_orbit's fixed-parameter Newton is ill-conditioned (next to
            # the fold, a multiplier near +1) or the saltation matrix blows up (v_minus -> 0)
            if np.min(np.abs(mu_b - 1)) < 1e-3 or br.v_minus[i, 0] < 1e-4:
                continue
            orb = find_periodic_orbit(br.model_at(i), guess=br.orbit(i))
            mu = np.sort_complex(floquet_multipliers(orb))
            scale = max(1.0, float(np.max(np.abs(mu))))
            # both solve the same exact equations to ~1e-13: 1e-9 is the requirement
            assert np.max(np.abs(mu - np.sort_complex(mu_b))) < 1e-9 * scale, (br.values[i], mu)
            assert orb.v_minus[0] == pytest.approx(br.v_minus[i, 0], rel=1e-9)
            checked += 1
    assert checked >= len(down) + len(up) - 8


@pytest.mark.parametrize("w", [0.89, 0.99, 1.1, 1.3, 1.6, 1.8, 1.9])
def test_stable_parts_match_simulation(paper, w):
    _, down, up = paper
    br = down if w < 0.99 else up
    # the lower (stable) side of the fold: the points before it
    n = len(br) if br is down else up.special[0].index
    i = int(np.argmin(np.abs(br.values[:n] - w)))
    assert br.stable[i] and abs(br.values[i] - w) < 0.03
    model = br.model_at(i)
    tr = vi.simulate(model, 300 * 2 * math.pi / model.omega, loop="off")
    # 300 periods at |mu| <= 0.9 leave < 1e-13 of the transient; the integrator's default
    # tolerance gives ~1e-10 relative: 1e-8 holds with margin and fails on any other orbit
    assert tr.impacts.v_minus[-1] == pytest.approx(br.v_minus[i, 0], rel=1e-8)
    dt = np.diff(tr.impacts.t[-5:])
    np.testing.assert_allclose(dt, 2 * math.pi / model.omega, rtol=1e-8)


def test_fold_is_the_closed_form_saddle_node(paper):
    model, _, up = paper
    fold = up.special[0]
    # a turning point: the branch's maximum of the parameter, with a multiplier at +1
    assert fold.parameter == pytest.approx(np.max(up.values), abs=1e-14)
    assert np.min(np.abs(fold.multipliers - 1)) < 1e-9
    # the two closed-form branches of eq. (5) merge there (zero discriminant): no orbit 1e-10
    # above, two below, splitting like the square root of the distance
    with pytest.raises(NoOrbitError, match="discriminant"):
        periodic_orbit_closed_form(model.replace(omega_ratio=fold.parameter + 1e-10))
    near = periodic_orbit_closed_form(model.replace(omega_ratio=fold.parameter - 1e-10))
    far = periodic_orbit_closed_form(model.replace(omega_ratio=fold.parameter - 1e-8))
    split = [abs(o[0].v_minus - o[1].v_minus) for o in (near, far)]
    assert split[1] / split[0] == pytest.approx(10.0, rel=1e-2)
    mean = 0.5 * (near[0].v_minus + near[1].v_minus)
    assert fold.orbit.v_minus[0] == pytest.approx(mean, rel=1e-4)


def test_grazing_located_against_closed_form_gap(paper):
    model, down, _ = paper
    g = down.special_points("grazing")[0]
    assert g.index == len(down) - 1
    v = g.orbit.v_minus[0]
    at = cf_nearest(model.replace(omega_ratio=g.parameter), v)
    lo = cf_nearest(model.replace(omega_ratio=g.parameter - 1e-8), v)
    hi = cf_nearest(model.replace(omega_ratio=g.parameter + 1e-8), v)
    # d margin / d omega_ratio ~ 1e-2 m, so a point 1e-8 off has |margin| ~ 1e-10 m; the margin
    # is computed to ~1e-18 m: opposite signs at +-1e-8 locate the grazing to better than 1e-8
    assert lo.gap_margin < 0 < hi.gap_margin
    assert abs(at.gap_margin) < 1e-13
    assert not lo.admissible and hi.admissible
    assert g.orbit.margin == pytest.approx(0.0, abs=1e-13)


def test_zero_velocity_grazing_against_closed_form(paper):
    model, _, up = paper
    g = up.special_points("grazing")[0]
    assert abs(g.orbit.v_minus[0]) < 1e-14
    # closed-form branch 2 ("-" root) changes the sign of v_minus there
    lo = periodic_orbit_closed_form(model.replace(omega_ratio=g.parameter - 1e-8))[1]
    hi = periodic_orbit_closed_form(model.replace(omega_ratio=g.parameter + 1e-8))[1]
    assert lo.v_minus < 0 < hi.v_minus


# --- period doubling -------------------------------------------------------------------------
def test_period_doubling_located(doubling):
    model, single, pd, _ = doubling
    assert single.status is BranchStatus.TO_REACHED
    kinds = [(s.kind, round(s.parameter, 3)) for s in single.special]
    assert kinds == [("period_doubling", 1.014), ("period_doubling", 1.121)]
    assert np.min(np.abs(pd.multipliers + 1)) < 1e-9

    def real_min(w):
        mu = floquet_multipliers(find_periodic_orbit(model.replace(omega_ratio=w), guess=pd.orbit))
        return float(np.min(mu[np.abs(mu.imag) < 1e-12].real))

    # d mu / d omega_ratio ~ 5 here, so +-1e-6 moves the multiplier by ~5e-6 across -1
    assert real_min(pd.parameter - 1e-6) < -1 < real_min(pd.parameter + 1e-6)


def test_doubled_branch_starts_at_the_period_doubling(doubling):
    _, single, pd, doubled = doubling
    assert doubled.k == 2 and doubled.stops == (0, 0)
    assert doubled.values[0] == pd.parameter
    assert doubled.special[0].kind == "branch_point" and doubled.special[0].index == 0
    np.testing.assert_allclose(doubled.v_minus[0], pd.orbit.v_minus[0], rtol=1e-12)
    # it exists below the doubling (supercritical), where the period-1 orbit is unstable
    assert np.all(doubled.values[1:] < pd.parameter)
    split = np.abs(doubled.v_minus[:, 0] - doubled.v_minus[:, 1])
    assert np.all(np.diff(split[:6]) > 0)
    assert np.all(doubled.stable[:-1])
    assert doubled.status is BranchStatus.GRAZING
    # each doubled point is an orbit of the fixed-parameter solver with k = 2
    for i in (1, len(doubled) // 2):
        orb = find_periodic_orbit(doubled.model_at(i), k=2, guess=doubled.orbit(i))
        np.testing.assert_allclose(np.sort(orb.v_minus), np.sort(doubled.v_minus[i]), rtol=1e-9)
        mu = np.sort_complex(floquet_multipliers(orb))
        np.testing.assert_allclose(mu, np.sort_complex(doubled.multipliers[i]), atol=1e-9)


def test_simulation_either_side_of_the_period_doubling(doubling):
    _, single, pd, doubled = doubling
    # below: period 2, the doubled branch's two velocities
    i2 = nearest(doubled, pd.parameter - 0.015)
    j = nearest(single, doubled.values[i2])
    assert not single.stable[j] or abs(single.values[j] - doubled.values[i2]) > 1e-3
    m2 = doubled.model_at(i2)
    tr = vi.simulate(m2, 300 * 2 * math.pi / m2.omega, loop="off")
    last = np.sort(tr.impacts.v_minus[-2:])
    np.testing.assert_allclose(last, np.sort(doubled.v_minus[i2]), rtol=1e-6)
    assert abs(last[1] - last[0]) > 0.1 * last[0]
    # above: period 1, the single branch
    i1 = nearest(single, pd.parameter + 0.01)
    assert single.stable[i1] and single.values[i1] > pd.parameter
    m1 = single.model_at(i1)
    tr = vi.simulate(m1, 300 * 2 * math.pi / m1.omega, loop="off")
    np.testing.assert_allclose(tr.impacts.v_minus[-4:], single.v_minus[i1, 0], rtol=1e-6)


def test_neimark_sacker_on_the_two_dof_case():
    # one DOF cannot have it (det M = R^2 exp(-c P) < 1); the 2-DOF case with s = 0.2 has a
    # complex pair leaving the unit circle at omega ~ 1.135 and returning at ~ 1.217
    model = vi.preset("paper-2dof", s=0.2)
    br = continue_orbit(model, "omega", 1.25)
    assert [s.kind for s in br.special] == ["neimark_sacker", "neimark_sacker"]
    first, second = br.special
    assert first.parameter == pytest.approx(1.1349685, abs=1e-6)
    assert second.parameter == pytest.approx(1.2174115, abs=1e-6)
    for sp, sign in ((first, 1), (second, -1)):
        pair = sp.multipliers[np.abs(sp.multipliers.imag) > 1e-6]
        assert np.min(np.abs(np.abs(pair) - 1)) < 1e-9

        def excess(w, sp=sp):
            mu = floquet_multipliers(find_periodic_orbit(model.replace(omega=w), guess=sp.orbit))
            return float(np.max(np.abs(mu)) - 1)

        # d|mu|/d omega ~ 4: 1e-6 either side puts |mu| ~ 4e-6 on either side of 1
        assert sign * excess(sp.parameter - 1e-6) < 0 < sign * excess(sp.parameter + 1e-6)
    inside = (br.values > first.parameter) & (br.values < second.parameter)
    assert np.all(~br.stable[inside]) and np.all(br.stable[~inside & (br.values < 1.13)])


# --- two-parameter continuation --------------------------------------------------------------
def test_grazing_curve_in_omega_ratio_and_s(paper):
    model, down, _ = paper
    g = down.special_points("grazing")[0]
    curve = continue_special_point(model, "grazing", "omega_ratio", "s", 0.001, point=g)
    assert curve.status is BranchStatus.TO_REACHED
    assert curve.values2[0] == 0.0005 and curve.values2[-1] == pytest.approx(0.001, abs=1e-15)
    assert curve.values1[0] == pytest.approx(g.parameter, abs=1e-12)
    for i in range(0, len(curve), 4):
        cf = cf_nearest(curve.model_at(i), curve.v_minus[i, 0])
        assert abs(cf.gap_margin) < 1e-13, (curve.values1[i], curve.values2[i])
    # the end of the curve is the grazing point of a one-parameter branch at s = 0.001
    far = vi.preset("paper-1dof", s=0.001)
    br = continue_orbit(far, "omega_ratio", 0.6, delayed=False)
    assert br.special[-1].kind == "grazing"
    assert br.special[-1].parameter == pytest.approx(curve.values1[-1], abs=1e-9)


def test_period_doubling_curve_in_omega_ratio_and_s(doubling):
    model, _, pd, _ = doubling
    curve = continue_special_point(model, "period_doubling", "omega_ratio", "s", 0.0, point=pd)
    assert curve.status is BranchStatus.TO_REACHED and len(curve) > 5
    for i in (0, len(curve) // 2, len(curve) - 1):
        orb = find_periodic_orbit(curve.model_at(i), guess=curve.orbit(i))
        assert np.min(np.abs(floquet_multipliers(orb) + 1)) < 1e-8


# --- delayed spectrum along a branch -----------------------------------------------------------
def measured_rate(branch, i, dv):
    """The contraction per period a disturbed simulation shows at branch point i.

    The run starts on the orbit's impact, with the orbit as its history before the start and
    the velocity after the impact disturbed by ``dv``; the integrator (rtol 1e-13) and a Prony
    fit of the impact velocities (:func:`measured_contraction`) are independent of the delayed
    spectrum's Chebyshev collocation.
    """
    model, orb = branch.model_at(i), branch.orbit(i)
    t0 = orb.t[0] + 5 * orb.period
    tr = vi.simulate(
        model,
        t0 + 50 * orb.period,
        t_start=t0,
        history=orb,
        x0=[model.s],
        v0=[orb.y_plus[0][1] + dv],
        rtol=1e-13,
        atol=1e-16,
    )
    return measured_contraction(tr, orb, stride=2)


#: |measured - rate| bound: the delayed rate is accurate to ~1e-4 (its iteration), the measured
#: one to ~5e-5 (observed on these branches); 1e-3 is 10x that and still 18x smaller than the
#: loop's effect on the rate (0.6175 with q = -0.01 against 0.6356 without the loop at 0.99).
RATE_TOL = 1e-3


def test_delayed_rate_along_a_branch_with_the_loop():
    model = vi.preset("paper-1dof", q=-0.01)
    br = continue_orbit(model, "omega_ratio", 1.02, N=16)
    assert np.all(np.isfinite(br.rate))
    for i in (0, len(br) // 2, len(br) - 1):
        orb = br.orbit(i)
        assert orb.system.delay == pytest.approx(orb.period, rel=1e-12)
        measured = measured_rate(br, i, 1e-6)
        assert measured == pytest.approx(br.rate[i], abs=RATE_TOL), br.values[i]
        # the loop's rate, not the loop-free multiplier
        assert abs(measured - br.max_abs_multiplier[i]) > 10 * RATE_TOL
        assert br.stable[i] == (measured < 1.0)
    off = continue_orbit(model, "omega_ratio", 1.02, delayed=False)
    assert np.all(np.isnan(off.rate))


def test_delayed_stability_changes_are_reported():
    # a destabilising loop (q > 0): the rate crosses 1 twice near resonance while the loop-free
    # multipliers stay inside the unit circle
    br = continue_orbit(vi.preset("paper-1dof", q=0.04), "omega_ratio", 1.2)
    pts = br.special_points("delayed_stability")
    assert len(pts) == 2
    for sp in pts:
        i = sp.index
        assert (br.rate[i - 1] - 1) * (br.rate[i + 1] - 1) < 0
    assert np.all(br.max_abs_multiplier < 1)
    assert not np.all(br.stable) and br.stable[0]
    # the flags against simulations: a disturbance decays at the start and grows between the
    # two changes (at the largest rate, ~1.027: its distance to 1 is 27 x RATE_TOL)
    inside = pts[0].index + int(np.argmax(br.rate[pts[0].index : pts[1].index + 1]))
    for i, dv in ((0, 1e-6), (inside, 1e-9)):
        measured = measured_rate(br, i, dv)
        assert measured == pytest.approx(br.rate[i], abs=RATE_TOL), br.values[i]
        assert br.stable[i] == (measured < 1.0)
    assert not br.stable[inside]


# --- data, files, plot, CLI ----------------------------------------------------------------
def test_dataset_save_and_load(doubling, tmp_path):
    _, single, _, _ = doubling
    ds = single.to_dataset()
    assert ds.sizes["point"] == len(single) and ds.sizes["special"] == 2
    np.testing.assert_array_equal(ds["omega_ratio"].values, single.values)
    path = single.save(tmp_path / "branch.nc")
    assert [p.name for p in tmp_path.iterdir()] == ["branch.nc"]
    back = load_branch(path)
    np.testing.assert_array_equal(back.values, single.values)
    np.testing.assert_array_equal(back.multipliers, single.multipliers)
    np.testing.assert_array_equal(back.stable, single.stable)
    assert [(s.kind, s.parameter, s.index) for s in back.special] == [
        (s.kind, s.parameter, s.index) for s in single.special
    ]
    assert back.status is single.status and back.model == single.model
    with pytest.raises(ParameterError):
        single.save(tmp_path / "branch.csv")


def assert_same(a, b, where="result"):
    """Every field of two results equal (arrays bit for bit, NaN == NaN; dicts under the JSON
    policy, which writes NaN as null)."""
    import dataclasses

    from vibroimpact.serialize import to_json

    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            if f.name == "system":
                assert a.system == b.system, where
            elif f.name == "model":
                assert a.model == b.model, where
            else:
                assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype.kind == np.asarray(b).dtype.kind, where
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, (tuple, list)) and a and not isinstance(a[0], (int, float, str)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert to_json(a) == b, where
    else:
        assert a == b, where


def test_branch_file_keeps_every_field(doubling, tmp_path):
    _, single, _, doubled = doubling
    for br in (single, doubled):
        assert br.special  # the special points' orbits are compared too
        back = load_branch(br.save(tmp_path / "branch.nc"))
        assert_same(br, back, "branch")


def test_branch_file_of_the_older_format_name(doubling, tmp_path):
    _, single, _, _ = doubling
    ds = single.to_dataset()
    ds = ds.drop_vars([v for v in ds.variables if str(v).startswith("special_orbit_")])
    ds.attrs["format"] = "vibroimpact-branch"
    path = tmp_path / "old.nc"
    enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
    ds.to_netcdf(path, engine="h5netcdf", encoding=enc)
    back = load_branch(path)
    np.testing.assert_array_equal(back.values, single.values)
    # without the stored orbits the special points' orbits are rebuilt from the branch's rows
    for sp, orig in zip(back.special, single.special, strict=True):
        np.testing.assert_allclose(sp.orbit.y_minus, orig.orbit.y_minus, rtol=1e-12)


def test_special_curve_file_keeps_every_field(paper, tmp_path):
    model, down, _ = paper
    g = down.special_points("grazing")[0]
    curve = continue_special_point(model, "grazing", "omega_ratio", "s", 0.0006, point=g)
    assert len(curve) >= 2
    back = load_curve(curve.save(tmp_path / "curve.nc"))
    assert_same(curve, back, "curve")
    assert_same(curve, vi.load(tmp_path / "curve.nc"), "curve by vi.load")
    with pytest.raises(ParameterError):
        load_branch(tmp_path / "curve.nc")


def test_plot_branch_over_a_bifurcation_diagram(doubling):
    _, single, _, doubled = doubling
    drawn = plot.branch(single)
    ax = drawn[0].axes
    styles = {ln.get_linestyle() for ln in drawn[: -len(single.special)]}
    assert styles == {"-", "--"}
    assert len(drawn) - len(single.special) >= 3  # stable, unstable, stable again
    more = plot.branch(doubled, ax=ax, color="C2")
    assert more[0].axes is ax and ax.get_xlabel() == plot.parameter_label("omega_ratio")
    n_lines = sum(1 for ln in more if ln.get_marker() in ("None", None, ""))
    assert n_lines >= 2  # one curve per impact of the doubled orbit
    with pytest.raises(ParameterError):
        plot.branch(single, var="nope")


def test_cli_continue(tmp_path, capsys):
    from vibroimpact.cli import main

    out = tmp_path / "b.nc"
    rc = main(
        [
            "continue",
            "--preset",
            "paper-1dof",
            "--param",
            "omega_ratio",
            "--to",
            "0.7",
            "--json",
            "--out",
            str(out),
            "--plot",
            str(tmp_path / "b.png"),
        ]
    )
    got = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert got["status"] == "grazing" and got["special"][0]["kind"] == "grazing"
    assert got["special"][0]["parameter"] == pytest.approx(0.826011729659, abs=1e-9)
    assert out.is_file() and (tmp_path / "b.png").is_file()
    rc = main(["continue", "--preset", "paper-1dof", "--param", "nope", "--to", "1"])
    assert rc == 2


def test_bad_arguments():
    model = vi.preset("paper-1dof")
    with pytest.raises(ParameterError):
        continue_orbit(model, "k", 2)
    with pytest.raises(ParameterError):
        continue_orbit(model, "omega_ratio", 0.99)
    with pytest.raises(ParameterError):
        continue_special_point(model, "cusp", "omega_ratio", "s", 0.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(ds=-0.1), "ds"),
        (dict(ds_min=float("nan")), "ds_min"),
        (dict(ds_max="0.1"), "ds_max"),
        (dict(max_steps=0), "max_steps"),
        (dict(max_steps=2.5), "max_steps"),
        (dict(ds=0.1, ds_max=0.01), "ds"),
        (dict(ds_min=0.2, ds=0.1), "ds"),
    ],
)
def test_continuation_options_are_validated(kwargs, name):
    with pytest.raises(ParameterError) as err:
        ContinuationOptions(**kwargs)
    assert err.value.name == name


def test_continuation_options_are_used():
    model = vi.preset("paper-1dof")
    with pytest.raises(ParameterError, match="options"):
        continue_orbit(model, "omega_ratio", 0.95, options={"ds": 0.01})
    # the defaults span / 50 and 400 steps would reach 0.95; 3 steps of 0.001 cannot
    br = continue_orbit(
        model, "omega_ratio", 0.95, options=ContinuationOptions(ds=1e-3, ds_max=1e-3, max_steps=3)
    )
    assert br.status is BranchStatus.MAX_STEPS and len(br) == 4
    # each arclength step of 1e-3 moves the parameter by at most 1e-3 (the scaled state moves
    # too); here the branch is nearly flat in the state, so nearly by 1e-3
    assert 0.99 - 3e-3 - 1e-12 <= br.values[-1] < 0.99 - 2.5e-3
    # ds larger than the default ds_max raises the largest step with it
    with pytest.raises(ParameterError, match="ds_min <= ds <= ds_max"):
        continue_orbit(model, "omega_ratio", 0.95, options=ContinuationOptions(ds_min=0.1))
