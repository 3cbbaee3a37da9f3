"""The hard cases against closed forms.

Grazing, near grazing, resting, release, kicks on a resting mass, sticking, and the stop below
the static equilibrium.

Provenance: exact solutions of a mass under a constant or harmonic force (parabolas and
sinusoids), the bouncing ball's geometric series, and the Coulomb oscillator.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import find_grazing


def mass_under(force, omega=1e-12, s=0.0, R=0.5, friction=()):
    """A unit mass pushed by force * cos(omega t) (omega tiny: a constant force), stop above s."""
    return vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[0.0]],
        f_cos=[force],
        f_sin=[0.0],
        omega=omega,
        stops=(vi.Stop(0, s, 1, R),),
        friction=friction,
    )


def assert_resting_where_labelled(tr, n=7):
    """Inside every 'contact' interval the stopped DOF sits exactly on the stop."""
    st = tr.system.stops[0]
    for a, b, label in tr.regimes():
        if label != "contact" or b - a < 1e-9:
            continue
        t = np.linspace(a, b, n + 2)[1:-1]
        np.testing.assert_array_equal(tr.x(t)[:, st.dof], st.position)
        np.testing.assert_array_equal(tr.v(t)[:, st.dof], 0.0)


# --- grazing ---------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["auto", "python"])
@pytest.mark.parametrize("delta", [1e-6, 1e-9, 1e-13])
def test_grazing_impact_is_found_with_its_closed_form(engine, delta):
    """Grazing impact is found with its closed form."""
    # thrown up against a unit force from x = 0, the apex s + delta lies just beyond the stop:
    # the impact comes at t = (v0 - sqrt(2 delta)) / a with v_minus = sqrt(2 delta)
    a, s = 1.0, 0.5
    v0 = math.sqrt(2 * a * (s + delta))
    tr = vi.simulate(mass_under(-a, s=s), 2.0, v0=[v0], rtol=1e-12, atol=1e-15, engine=engine)
    vm = math.sqrt((v0 - 1.0) * (v0 + 1.0))  # sqrt(v0^2 - 2 a s) for the rounded v0
    assert len(tr.impacts) == 1
    # Parabolas are integrated exactly up to rounding, but a graze is ill-conditioned: a
    # rounding error eps_x of the position (a few ulps of s) moves the crossing by eps_x / vm
    # in time and by a eps_x / vm in velocity (0.3 % at delta = 1e-13).
    eps_x = 16 * np.spacing(s)
    dt = 1e-12 + eps_x / vm
    assert abs(tr.impacts.t[0] - (v0 - vm) / a) < dt
    assert abs(tr.impacts.v_minus[0] - vm) < a * dt
    assert tr.impacts.v_plus[0] == -0.5 * tr.impacts.v_minus[0]
    grazing = [e for e in find_grazing(tr) if e.kind == "grazing"]
    # default threshold: options.grazing_velocity = 1e-6
    assert len(grazing) == (1 if vm < 1e-6 else 0)
    if grazing:
        assert grazing[0].t == tr.impacts.t[0] and grazing[0].detail == "stop 0"
    assert [e.kind for e in tr.grazing(velocity=1.0)] == ["grazing"]


def test_grazing_threshold_is_an_option_that_changes_no_numerics():
    """Grazing threshold is an option that changes no numerics."""
    sysm = mass_under(-1.0, s=0.5)
    v0 = math.sqrt(2 * (0.5 + 1e-9))
    base = vi.simulate(sysm, 2.0, v0=[v0])
    wide = vi.simulate(sysm, 2.0, v0=[v0], options=vi.SolverOptions(grazing_velocity=1e-3))
    assert np.array_equal(base.t0, wide.t0) and np.array_equal(base.F, wide.F)
    assert base.events == wide.events
    assert len(find_grazing(base)) == 0  # v_minus = 4.5e-5 > 1e-6
    assert [e.kind for e in find_grazing(wide)] == ["grazing"]
    with pytest.raises(vi.ParameterError) as err:
        vi.SolverOptions(grazing_velocity=-1e-6)
    assert err.value.name == "grazing_velocity"


@pytest.mark.parametrize("engine", ["auto", "python"])
def test_near_grazing_flight_is_reported_at_its_closest_approach(engine):
    """Near grazing flight is reported at its closest approach."""
    # the apex s - delta stays short of the stop: no impact, closest approach at t = v0 / a
    a, s, delta = 1.0, 0.5, 1e-11
    v0 = math.sqrt(2 * a * (s - delta))
    tr = vi.simulate(mass_under(-a, s=s), 2.0, v0=[v0], rtol=1e-12, atol=1e-15, engine=engine)
    assert len(tr.impacts) == 0
    near = find_grazing(tr, tol=2 * delta)
    assert [(e.kind, e.detail) for e in near] == [("near-grazing", "stop 0")]
    assert abs(near[0].t - v0 / a) < 1e-9
    assert find_grazing(tr, tol=delta / 2) == ()
    # default tol: atol + rtol |s| = 1e-15 + 5e-13 < delta
    assert find_grazing(tr) == ()


def test_find_grazing_validates_its_arguments():
    """Find grazing validates its arguments."""
    tr = vi.simulate(mass_under(-1.0, s=0.5), 1.0)
    for kw, name in (({"tol": -1.0}, "tol"), ({"velocity": float("nan")}, "velocity")):
        with pytest.raises(vi.ParameterError) as err:
            find_grazing(tr, **kw)
        assert err.value.name == name


# --- resting, release, chatter -------------------------------------------------------------------
def test_mass_pressed_by_a_harmonic_force_rests_then_leaves_on_the_closed_form():
    """Mass pressed by a harmonic force rests then leaves on the closed form."""
    # x'' = a cos(w t) + contact force, starting at rest on the stop x = 0: it is pressed there
    # until cos changes sign at t_r = pi / (2 w), then x(t) = -(a/w^2) cos(w t) - (a/w)(t - t_r)
    a, w = 1.0, 1.0
    tr = vi.simulate(mass_under(a, omega=w), 6.0, rtol=1e-12, atol=1e-15)
    t_r = math.pi / (2 * w)
    assert tr.status.ok
    assert [e.kind for e in tr.events] == ["contact", "release"]
    # event location on the interpolant, then one real step: 1e-9 in time
    assert abs(tr.events[1].t - t_r) < 1e-9
    # no impacts: the noise-level dips right after the release are not impacts
    assert len(tr.impacts) == 0
    (a0, b0, l0), (a1, b1, l1) = tr.regimes()
    assert (a0, l0, l1, b1) == (0.0, "contact", "free", 6.0) and b0 == a1 == tr.events[1].t
    t = np.linspace(t_r + 0.01, 6.0, 40)
    exact_x = -(a / w**2) * np.cos(w * t) - (a / w) * (t - t_r)
    exact_v = (a / w) * (np.sin(w * t) - 1.0)
    np.testing.assert_allclose(tr.x(t)[:, 0], exact_x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.v(t)[:, 0], exact_v, rtol=0, atol=1e-9)
    assert_resting_where_labelled(tr)


def test_plastic_impact_rests_until_the_force_reverses():
    """Plastic impact rests until the force reverses."""
    # from x = -d at rest: x(t) = -d + (a/w^2)(1 - cos w t) reaches 0 at cos(w t_i) = 1 - d w^2/a
    # with v_minus = (a/w) sin(w t_i); R = 0 holds it there until t_r = pi / (2 w)
    a, w, d = 1.0, 1.0, 0.2
    tr = vi.simulate(mass_under(a, omega=w, R=0.0), 4.0, x0=[-d], rtol=1e-12, atol=1e-15)
    t_i = math.acos(1 - d * w**2 / a) / w
    assert len(tr.impacts) == 1
    assert abs(tr.impacts.t[0] - t_i) < 1e-10
    assert abs(tr.impacts.v_minus[0] - (a / w) * math.sin(w * t_i)) < 1e-10
    assert tr.impacts.v_plus[0] == 0.0
    assert [e.kind for e in tr.events] == ["contact", "release"]
    assert abs(tr.events[1].t - math.pi / (2 * w)) < 1e-9
    assert [r[2] for r in tr.regimes()] == ["free", "contact", "free"]
    assert tr.regimes()[1][:2] == (tr.events[0].t, tr.events[1].t)
    assert_resting_where_labelled(tr)


def test_chatter_regimes_follow_the_geometric_limit():
    """Chatter regimes follow the geometric limit."""
    a, R, d = 1.0, 0.5, 0.05
    tr = vi.simulate(mass_under(a, R=R), 3.0, x0=[-d], rtol=1e-12, atol=1e-15)
    t1 = math.sqrt(2 * d / a)
    t_inf = t1 + 2 * R * (a * t1) / (a * (1 - R))
    (a0, b0, l0), (a1, b1, l1) = tr.regimes()
    assert (a0, l0, l1, b1) == (0.0, "free", "contact", 3.0)
    assert b0 == a1 and abs(b0 - t_inf) < 1e-8  # as in test_engine_closed_forms
    assert_resting_where_labelled(tr)
    # the chatter sequence's last impacts are slow: reported as grazing
    slow = [e for e in find_grazing(tr) if e.kind == "grazing"]
    assert slow and all(e.t < t_inf for e in slow)
    assert len(slow) == int(np.sum(tr.impacts.v_minus < 1e-6))


# --- the jump to the accumulation point (options.accumulation) -----------------------------------
def thrown_ball(g, R, d, u):
    """Closed form of a unit mass thrown away from a stop under a constant force towards it.

    The force g pushes towards the stop x <= 0; the mass is thrown from x = -d away from it with
    speed u: impact k (k = 1, 2, ...) at t_k with v_minus v_k. The first impact comes at
    t_1 = (u + v_1) / g with v_1 = sqrt(u^2 + 2 g d); then v_{k+1} = R v_k,
    t_{k+1} = t_k + 2 R v_k / g, accumulating at t_1 + 2 R v_1 / (g (1 - R)).
    """
    v1 = math.sqrt(u * u + 2 * g * d)
    t1 = (v1 + u) / g
    t_inf = t1 + 2 * R * v1 / (g * (1 - R))

    def speed(k):
        return v1 * R ** (k - 1)

    return t_inf, speed


def first_index(pred, start=1):
    """The first k >= start with pred(k)."""
    k = start
    while not pred(k):
        k += 1
    return k


@pytest.mark.parametrize("R", [0.5, 0.8, 0.95])
def test_chatter_jumps_to_the_closed_form_accumulation_point(R):
    """Chatter jumps to the closed form accumulation point."""
    g, d, u = 2.0, 0.05, 0.3
    t_inf, speed = thrown_ball(g, R, d, u)
    sysm = mass_under(g, R=R)
    runs = {}
    for acc in (True, False):
        opts = vi.SolverOptions(accumulation=acc)
        runs[acc] = vi.simulate(sysm, t_inf + 1.0, x0=[-d], v0=[-u], options=opts)
    on, off = runs[True], runs[False]
    for tr in (on, off):
        assert tr.status is vi.Status.SUCCESS and tr.info["engine"] == "compiled"
        assert [e.kind for e in tr.events] == ["chatter"]
        assert [r[2] for r in tr.regimes()] == ["free", "contact"]
        assert tr.regimes()[0][1] == tr.events[0].t
        assert_resting_where_labelled(tr)
    # on: the event is the geometric sum from the last resolved flight; the impact times carry
    # only rounding (parabolas are integrated exactly), so what is left is ~1e-12 .. 1e-10 (R =
    # 0.95: 244 impacts; observed 1.7e-13, 1.7e-12, 3.2e-11). off: the sequence is cut at
    # v_minus <= 1e-9, which dates the event 2 R v / (g (1 - R)) early: 5e-10, 3.3e-9, 1.9e-8.
    err_on = abs(on.events[0].t - t_inf)
    assert err_on < 1e-9, err_on
    assert abs(off.events[0].t - t_inf) > 100 * err_on
    # the impacts resolved: on, up to the first k >= 3 whose next bounce, R^2 v_k^2 / (2 g),
    # is at most atol + rtol |s| = 1e-12; off, up to the first v_k <= chatter_velocity
    tol = on.options.atol
    n_on = first_index(lambda k: R**2 * speed(k) ** 2 / (2 * g) <= tol, start=3)
    n_off = first_index(lambda k: speed(k) <= 1e-9)
    assert (len(on.impacts), len(off.impacts)) == (n_on, n_off)
    # off is early by exactly the flights after its last impact
    assert off.events[0].t == pytest.approx(t_inf - 2 * R * speed(n_off) / (g * (1 - R)), abs=1e-9)
    # observed (on, off): 19, 31; 57, 92; 244, 393 impacts and 3 more steps each
    assert len(on.impacts) < 0.7 * len(off.impacts)
    assert on.n_steps < 0.7 * off.n_steps
    # the resolved impacts are the same in both runs (the jump changes nothing before it)
    np.testing.assert_array_equal(on.impacts.t, off.impacts.t[:n_on])
    # the mass rests on the stop from the jump on
    t = np.linspace(on.impacts.t[-1], on.t_end, 50)[1:]
    np.testing.assert_array_equal(on.x(t)[:, 0], 0.0)
    np.testing.assert_array_equal(on.v(t)[:, 0], 0.0)


def test_chatter_jump_agrees_with_resolving_the_sequence_under_harmonic_forcing():
    """Chatter jump agrees with resolving the sequence under harmonic forcing."""
    # the stop below the static equilibrium, the loop on: each period the mass chatters down
    # onto the stop, rests, and is pulled off when the contact force (the delayed terms
    # included) changes sign. The second method is the same run without the jump (sequences
    # resolved down to v_minus <= 1e-9).
    model = vi.preset("paper-1dof", s=-0.001, q=-0.01)
    t_end = 15.0  # 6.7 forcing periods
    runs = {}
    for acc in (True, False):
        opts = vi.SolverOptions(accumulation=acc, max_steps=50_000)
        runs[acc] = vi.simulate(model, t_end, x0=[-0.001], options=opts, engine="python")
    on, off = runs[True], runs[False]
    assert on.status is vi.Status.SUCCESS and off.status is vi.Status.SUCCESS
    chat_on = [e.t for e in on.events if e.kind == "chatter"]
    chat_off = [e.t for e in off.events if e.kind == "chatter"]
    rel_on = [e.t for e in on.events if e.kind == "release"]
    rel_off = [e.t for e in off.events if e.kind == "release"]
    assert len(chat_on) == len(chat_off) >= 5 and len(rel_on) == len(rel_off) >= 5
    # the bounces skipped rise at most atol + rtol |s| = 1.1e-12 (observed: the two runs agree
    # to 1e-15 in x, 1e-14 in x'); 1e-10, the rtol, bounds the difference with a margin
    t = np.linspace(0.0, t_end, 4001)
    np.testing.assert_allclose(on.state(t), off.state(t), rtol=0, atol=1e-10)
    np.testing.assert_allclose(rel_on, rel_off, rtol=0, atol=1e-9)
    # the cut at 1e-9 comes before the accumulation point, the jump at it (~2e-7 later here)
    gaps = np.array(chat_on) - np.array(chat_off)
    assert np.all(gaps > 0.0) and np.all(gaps < 1e-6)
    # cheaper: under 0.7 of the impacts and 0.8 of the steps (observed 132 / 210 = 0.63 and
    # 812 / 1131 = 0.72)
    assert len(on.impacts) < 0.7 * len(off.impacts)
    assert on.n_steps < 0.8 * off.n_steps
    reg = on.regimes()
    assert reg[0][0] == 0.0 and reg[-1][1] == t_end
    for (a0, b0, l0), (a1, _, l1) in zip(reg, reg[1:], strict=False):
        assert b0 == a1 and a0 < b0 and l0 != l1
    # it starts resting on the stop; each later contact interval starts at a 'chatter' event
    assert [r[0] for r in reg if r[2] == "contact"] == [0.0, *chat_on]
    assert_resting_where_labelled(on)


@pytest.mark.parametrize("accumulation", [True, False])
def test_compiled_engine_runs_the_chatter_jump_like_the_python_engine(accumulation):
    """Compiled engine runs the chatter jump like the python engine."""
    # the compiled twin has the contact mode: the jump (or the cut at chatter_velocity), the
    # rest and the release give the Python engine's run to the bit
    opts = vi.SolverOptions(accumulation=accumulation)
    cases = (
        (mass_under(2.0, R=0.8), 3.0, [-0.05], [-0.3]),
        (vi.preset("paper-1dof", s=-0.001, q=-0.01).system(), 4.0, [-0.002], [0.0]),
    )
    for system, t_end, x0, v0 in cases:
        ref = vi.simulate(system, t_end, x0=x0, v0=v0, options=opts, engine="python")
        auto = vi.simulate(system, t_end, x0=x0, v0=v0, options=opts, engine="auto")
        assert auto.info["engine"] == "compiled" and "fallback" not in auto.info
        assert "chatter" in [e.kind for e in ref.events]
        assert auto.events == ref.events
        assert auto.info["n_fev"] == ref.info["n_fev"]
        np.testing.assert_array_equal(auto.impacts.t, ref.impacts.t)
        np.testing.assert_array_equal(auto.impacts.v_plus, ref.impacts.v_plus)
        np.testing.assert_array_equal(auto.t0, ref.t0)
        np.testing.assert_array_equal(auto.F, ref.F)


def test_kick_on_a_resting_mass_releases_it_on_the_closed_form():
    """Kick on a resting mass releases it on the closed form."""
    # resting on the stop (plastic impact), kicked away with speed u at t_k: the parabola
    # x = -u (t - t_k) + a (t - t_k)^2 / 2 brings it back at t_k + 2 u / a with v_minus = u
    a, u, t_k = 1.0, 0.3, 2.0
    tr = vi.simulate(
        mass_under(a, R=0.0),
        4.0,
        x0=[-0.02],
        kicks=[vi.Kick(t=t_k, dv=-u)],
        rtol=1e-12,
        atol=1e-15,
    )
    assert [e.kind for e in tr.events] == ["contact", "kick", "release", "contact"]
    assert tr.events[2].t == t_k
    assert len(tr.impacts) == 2
    assert abs(tr.impacts.t[1] - (t_k + 2 * u / a)) < 1e-12
    assert abs(tr.impacts.v_minus[1] - u) < 1e-12
    t = np.linspace(t_k, t_k + 2 * u / a, 11)
    np.testing.assert_allclose(tr.x(t)[:, 0], -u * (t - t_k) + a * (t - t_k) ** 2 / 2, atol=1e-13)
    assert [r[2] for r in tr.regimes()] == ["free", "contact", "free", "contact"]
    assert_resting_where_labelled(tr)


def test_kick_on_a_sticking_friction_element_sets_it_slipping():
    """Kick on a sticking friction element sets it slipping."""
    # a mass stuck by ground friction f > |k x| is kicked: it slips at once, then sticks again
    sysm = vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[4.0]],
        f_cos=[0.0],
        f_sin=[0.0],
        omega=1.0,
        friction=(vi.Friction(0, None, 0.3),),
    )
    tr = vi.simulate(sysm, 6.0, x0=[0.05], kicks=[vi.Kick(t=1.0, dv=0.5)], rtol=1e-12)
    kinds = [e.kind for e in tr.events]
    assert kinds[:3] == ["stick", "kick", "slip"] and kinds[-1] == "stick"
    assert tr.events[2].t == 1.0
    labels = [r[2] for r in tr.regimes()]
    assert labels == ["stick", "free", "stick"]
    a, b, _ = tr.regimes()[1]
    assert a == 1.0 and b > 1.0
    assert abs(tr.v(1.0 + 1e-9)[0] - 0.5) < 1e-8


def test_coulomb_oscillator_regimes():
    """Coulomb oscillator regimes."""
    m, k, f, x0 = 1.0, 4.0, 0.3, 1.0
    sysm = vi.LinearSystem(
        M=[[m]],
        C=[[0.0]],
        K=[[k]],
        f_cos=[0.0],
        f_sin=[0.0],
        omega=1.0,
        friction=(vi.Friction(0, None, f),),
    )
    tr = vi.simulate(sysm, 14.0, x0=[x0], rtol=1e-12, atol=1e-14)
    amp, n = x0, 0
    while k * amp > f:
        amp, n = amp - 2 * f / k, n + 1
    (a0, b0, l0), (a1, b1, l1) = tr.regimes()
    assert (a0, l0, l1, b1) == (0.0, "free", "stick", 14.0)
    assert abs(b0 - n * math.pi / math.sqrt(k / m)) < 1e-9
    np.testing.assert_allclose(tr.v(np.linspace(b0, 14.0, 9)), 0.0, atol=1e-12)


# --- the stop below the static equilibrium (runs that used to stall) ---------------------------
def test_1dof_stop_below_equilibrium_with_the_loop_finishes():
    """1-DOF stop below equilibrium with the loop finishes."""
    # s < 0: the spring presses the mass on the stop for part of each period; it rests, leaves
    # when the contact force changes sign, and chatters back. This run used to loop forever at a
    # release (rest and release alternating at one instant); now it takes ~5e3 steps.
    model = vi.preset("paper-1dof", s=-0.001, q=-0.01)
    t0 = time.perf_counter()
    tr = vi.simulate(model, 30.0, x0=[-0.001], options=vi.SolverOptions(max_steps=50_000))
    elapsed = time.perf_counter() - t0
    assert tr.status is vi.Status.SUCCESS and tr.t_end == 30.0
    assert tr.n_steps < 20_000, (tr.n_steps, elapsed)
    kinds = {e.kind for e in tr.events}
    assert {"chatter", "release"} <= kinds
    assert np.all(tr.impacts.v_minus > 0.0)  # every recorded impact approaches the stop
    assert np.all(np.abs(tr.impacts.v_plus) <= model.R * tr.impacts.v_minus)
    labels = [r[2] for r in tr.regimes()]
    assert labels.count("contact") >= 10
    assert_resting_where_labelled(tr)
    t = np.linspace(0.0, 30.0, 20001)
    assert np.all(tr.x(t)[:, 0] <= model.s + 1e-10)


def test_2dof_starting_on_the_stop_without_force_finishes():
    """2-DOF starting on the stop without force finishes."""
    # x1 = x2 = s: no force on mass 2 at t = 0, but mass 1 pulls it into the stop at once. The
    # contact force starts at zero; the run used to repeat a zero-length impact at t = 0.
    model = vi.preset("paper-2dof", omega=0.4, s=-0.1)
    tr = vi.simulate(model, 30.0, x0=[-0.1, -0.1], options=vi.SolverOptions(max_steps=20_000))
    assert tr.status is vi.Status.SUCCESS
    assert tr.events[0].kind == "contact" and tr.events[0].t < 0.01
    assert tr.regimes()[0][2] in ("free", "contact")
    assert "contact" in [r[2] for r in tr.regimes()]
    assert_resting_where_labelled(tr)
    t = np.linspace(0.0, 30.0, 6001)
    assert np.all(tr.x(t)[:, 1] <= model.s + 1e-10)


def test_regimes_cover_the_run_without_gaps():
    """Regimes cover the run without gaps."""
    tr = vi.simulate(vi.preset("paper-2dof", f=0.02), 60.0)
    reg = tr.regimes()
    assert reg[0][0] == tr.t_start and reg[-1][1] == tr.t_end
    for (a0, b0, l0), (a1, _, l1) in zip(reg, reg[1:], strict=False):
        assert b0 == a1 and a0 < b0 and l0 != l1
    assert {r[2] for r in reg} <= {"free", "contact", "stick"}
    assert "stick" in {r[2] for r in reg}
    free = vi.simulate(vi.preset("paper-1dof"), 10.0)
    assert free.regimes() == ((0.0, 10.0, "free"),)


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_a_resting_mass_is_released_every_period_where_the_force_pulls(engine):
    """A resting mass is released every period where the force pulls."""
    # closed form: resting on the stop x = s (loop off, so nothing delayed), the paper's 1-DOF
    # mass feels K(-s) + f cos(w t) towards the stop; for s just above s* = -f / K it pulls
    # only in a short window per period, starting at cos(w t) = K s / f. The release must come
    # in every period in which the mass rests (a step spanning the window missed it before the
    # steps in contact were capped at period / 32), at that time (Brent on the contact force)
    model = vi.preset("paper-1dof")
    sysm = model.system()
    f, K = float(sysm.f_cos[0]), float(sysm.K[0, 0])
    s = -f / K + 2e-5
    m = model.replace(s=s)
    P = m.system().period
    traj = vi.simulate(m, 30 * P, x0=[s - 6e-4], loop="off", engine=engine)
    assert traj.info["engine"] == engine
    rel = np.array([e.t for e in traj.events if e.kind == "release"])
    w = 2 * np.pi / P
    phase = np.arccos(K * s / f)  # the force starts to pull at w t = phase (mod 2 pi)
    n = np.round((w * rel - phase) / (2 * np.pi))
    np.testing.assert_allclose(rel, (phase + 2 * np.pi * n) / w, rtol=0, atol=1e-9)
    # every period after the first rest has its release
    assert np.array_equal(np.diff(n), np.ones(len(n) - 1)) and len(n) >= 25
