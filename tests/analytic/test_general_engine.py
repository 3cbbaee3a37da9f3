"""The general-model engine (issue 12) against the built-in engine, closed forms and the oracle.

Each test compares a run of a :class:`~vibroimpact.models.general.GeneralModel` with an
independent result: the built-in engine on the same physical system (another code path: the
system's mass-normalised matrices instead of the user's expressions), a closed form, or the
solve_ivp oracle :func:`vibroimpact.engine.reference_general.reference_simulate_general`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from general_models import BALL, FLIGHT, MODE_SWITCH, model
from vibroimpact.engine.codes import EventKind
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel as GeneralModelCls
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: the issue's target for the paper's models written as general models
PAPER_IMPACT_TIME = 1e-10


@pytest.mark.parametrize(
    "toml, preset, params",
    [
        ("paper_1dof.toml", "paper-1dof", {"q": -0.01}),
        ("paper_2dof.toml", "paper-2dof", {"q": -0.05}),
    ],
)
def test_paper_models_as_general_models_give_the_built_in_impacts(toml, preset, params):
    """The TOMLs through the compiled general engine: the built-in impacts to 1e-10 s over 150 s.

    Both engines run the same algorithm (DOP853 steps, the same step caps: a quarter of the
    delay, which is the excitation period here, breakpoints, Newton on the real step at each
    impact) at the same rtol/atol; they differ only in how the right-hand side is evaluated
    (the user's expressions against the system's matrices), i.e. by rounding. The rounding is
    carried by a contracting orbit, so the impact times agree to ~1e-12 s; 1e-10 is the issue's
    target. An error in the delayed lookups, a breakpoint or the impact law moves them by 1e-6
    or more. Velocities: to 1e-10 m/s for the same reason.
    """
    general = vi.simulate(load_general_model(EXAMPLES / toml), 150.0, engine="compiled")
    built_in = vi.simulate(vi.preset(preset, **params), 150.0, engine="compiled")
    assert general.info["engine"] == "compiled" and general.status.ok
    assert len(general.impacts) == len(built_in.impacts) > 10
    np.testing.assert_allclose(
        general.impacts.t, built_in.impacts.t, rtol=0, atol=PAPER_IMPACT_TIME
    )
    np.testing.assert_allclose(
        general.impacts.v_minus, built_in.impacts.v_minus, rtol=0, atol=PAPER_IMPACT_TIME
    )
    stop_state = general.model.states.index("x" if preset == "paper-1dof" else "x2")
    assert set(general.impacts.dof) == {stop_state}
    # the impacts are user events too, with the state before and after the jump
    fired = [e for e in general.events if e.kind == EventKind.USER]
    assert len(fired) == len(general.impacts)
    v = general.model.states.index("v" if preset == "paper-1dof" else "v2")
    R = general.model.parameters()["R"]
    assert fired[0].y_after[v] == pytest.approx(-R * fired[0].y_before[v], rel=1e-15)


def test_linear_impact_oscillator_without_delay_against_the_built_in_loop_off():
    """The paper's 1-DOF oscillator without the loop: general (no delay) vs built-in loop='off'.

    The general model has no delay, so its step cap is ``max_step``; set to a quarter of the
    excitation period it is the built-in engine's cap, and the two runs take the same steps:
    impact times to 1e-10 s as above. A missed impact or a wrong restitution shows as an impact
    count or times off by 1e-3 s and more.
    """
    d = load_general_model(EXAMPLES / "paper_1dof.toml").definition()
    d["model"].pop("delays")
    d["model"]["rhs"]["v"] = "-c*v - a2*x + P0*cos(w*t)"
    d["model"]["parameters"]["s"] = 0.002
    general_model = vi.models.general.GeneralModel.from_dict(d)
    w = general_model.parameters()["w"]
    opts = vi.SolverOptions(max_step=(2 * math.pi / w) / 4)
    general = vi.simulate(general_model, 200.0, options=opts, engine="compiled")
    built_in = vi.simulate(vi.preset("paper-1dof", s=0.002), 200.0, loop="off", engine="compiled")
    assert len(general.impacts) == len(built_in.impacts) > 10
    np.testing.assert_allclose(
        general.impacts.t, built_in.impacts.t, rtol=0, atol=PAPER_IMPACT_TIME
    )


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_terminal_event_ends_the_run_where_the_flight_reaches_the_surface(engine):
    """x'' = -g from (0, v0): x = H first at t = (v0 - sqrt(v0^2 - 2 g H)) / g.

    The flight is a quadratic, integrated exactly by DOP853 (order 8), and the event time is
    refined on the real step to rounding: 1e-13 s. Not stopping, or stopping at a sample
    point, gives errors of the step length (0.1 s and more).
    """
    m = model(FLIGHT)
    traj = vi.simulate(m, 10.0, engine=engine)
    g, H, v0 = 9.81, 2.0, 10.0
    t_hit = (v0 - math.sqrt(v0 * v0 - 2 * g * H)) / g
    assert traj.info["terminal"] == "top" and traj.status.ok
    assert traj.t_end == pytest.approx(t_hit, abs=1e-13)
    (ev,) = traj.events
    assert ev.kind == EventKind.USER and ev.name == "top" and ev.detail == "top"
    assert ev.y_before[0] == pytest.approx(H, abs=1e-13)
    assert ev.y_before[1] == pytest.approx(math.sqrt(v0 * v0 - 2 * g * H), abs=1e-12)
    assert traj.state(traj.t_end, side="left")[0] == pytest.approx(H, abs=1e-13)


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_bouncing_ball_accumulates_at_the_closed_form_time_and_rests(engine):
    """A ball dropped from h0 onto a table: t_inf = t1 + 2 v1 R / (g (1 - R)), then at rest.

    t1 = sqrt(2 h0 / g), v1 = sqrt(2 g h0). Each flight is a parabola, integrated exactly, and
    each impact is located on the real step to rounding; the engine jumps to the
    accumulation point once the sequence is geometric (engine/chatter.py), with the formula of
    this closed form. So the 'chatter' event is at t_inf to rounding accumulated over ~40
    impacts: 1e-12 s. After it the ball lies on the table (x = v = 0 exactly), and the impacts'
    speeds shrink by R.
    """
    m = model(BALL)
    g, R, h0 = 9.81, 0.5, 1.0
    traj = vi.simulate(m, 3.0, engine=engine)
    t1, v1 = math.sqrt(2 * h0 / g), math.sqrt(2 * g * h0)
    t_inf = t1 + 2 * v1 * R / (g * (1 - R))
    assert traj.impacts.t[0] == pytest.approx(t1, abs=1e-13)
    assert traj.impacts.v_minus[0] == pytest.approx(v1, rel=1e-13)
    k = np.arange(len(traj.impacts))
    np.testing.assert_allclose(traj.impacts.v_minus, v1 * R**k, rtol=1e-12, atol=1e-12)
    chatter = [e for e in traj.events if e.kind == EventKind.CHATTER]
    assert len(chatter) == 1 and chatter[0].detail == "stop 0"
    assert chatter[0].t == pytest.approx(t_inf, abs=1e-12)
    assert traj.impacts.t[-1] < t_inf
    after = np.linspace(t_inf, 3.0, 50)
    np.testing.assert_array_equal(traj.state(after), 0.0)
    assert traj.regimes()[-1] == (chatter[0].t, 3.0, "contact")
    assert traj.stops == (vi.Stop(0, 0.0, -1, 0.5),)


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_forced_ball_on_the_table_is_released_where_the_forcing_lifts_it(engine):
    """x'' = -g + A sin(w t), at rest on the table from t = 0: released at asin(g / A) / w.

    The ball rests while the free acceleration presses it onto the table (-g + A sin(w t) <= 0)
    and leaves where it changes sign; the release is located by Brent's method on the sampled
    acceleration (exact here: it depends on t only) to xtol 1e-15 of a step: 1e-12 s. A ball
    not put at rest (or released on the wrong sign) would leave at t = 0.
    """
    g, A, w = 9.81, 2 * 9.81, 3.0
    m = model(BALL, A=A, w=w)
    opts = vi.SolverOptions(max_step=0.05)
    traj = vi.simulate(m, 1.0, y0={"x": 0.0, "v": 0.0}, options=opts, engine=engine)
    kinds = [(e.kind, e.detail) for e in traj.events if e.kind != EventKind.USER]
    assert kinds[:2] == [(EventKind.CONTACT, "stop 0"), (EventKind.RELEASE, "stop 0")]
    release = [e.t for e in traj.events if e.kind == EventKind.RELEASE][0]
    assert release == pytest.approx(math.asin(g / A) / w, abs=1e-12)
    np.testing.assert_array_equal(traj.state(np.linspace(0.0, release, 20)), 0.0)
    assert traj.state(release + 0.1)[0] > 0.0


def test_mode_switching_with_a_non_reversing_jump_and_a_delay_against_the_oracle():
    """Events, modes and states of the mode-switching model against the solve_ivp oracle.

    Both at rtol 1e-11 (atol 1e-13): each keeps its local error below rtol |y| per step;
    over the 25 events and ~440 steps of 60 s with a velocity jump (e = 0.8) at half of the
    events, the event times agree to 2.3e-9 s, which is the oracle's own spread between rtol
    1e-11 and 1e-12 (2.2e-9 s). 2e-8 s (2000 rtol) leaves a margin of nine; a wrong side of a
    jump in the delayed history, a missed breakpoint or the jump applied as a reversal gives
    1e-5 s and more. The states after the jumps (measured 6e-9) and on a grid (9e-9): 1e-7.
    """
    m = model(MODE_SWITCH)
    rtol, atol = 1e-11, 1e-13
    traj = vi.simulate(m, 60.0, rtol=rtol, atol=atol, engine="compiled")
    ref = reference_simulate_general(m, 60.0, rtol=rtol, atol=atol)
    fired = [e for e in traj.events if e.kind == EventKind.USER]
    assert len(fired) == len(ref.events) > 20
    for e, (t, name, mb, ma, _yb, ya) in zip(fired, ref.events, strict=True):
        assert (e.name, e.mode_before, e.mode_after) == (name, mb, ma)
        assert e.t == pytest.approx(t, abs=2000 * rtol)
        np.testing.assert_allclose(e.y_after, ya, rtol=0, atol=1e-7)
    rises = [e for e in fired if e.name == "rise"]
    assert all(e.y_after[1] == pytest.approx(0.8 * e.y_before[1], rel=1e-15) for e in rises)
    assert traj.info["mode"] == fired[-1].mode_after
    ts = np.linspace(0.0, 60.0, 301)
    np.testing.assert_allclose(
        traj.state(ts), np.array([ref.state(t) for t in ts]), rtol=0, atol=1e-7
    )


LOB = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"s": 0.5, "R": 0.8},
        "rhs": {"x": "v", "v": "-1"},
        "events": [
            {
                "name": "stop",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            }
        ],
    },
    "initial": {"state": {"x": 0.0, "v": 1.0}},
}


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_grazing_marks_of_a_general_run_are_the_closed_form_ones(engine):
    """x'' = -1 from (0, v0) under a stop at s = 0.5: the apex v0^2 / 2 at t = v0.

    v0 = 1 + 1e-9: the apex lies 1e-9 beyond the stop, the impact speed is sqrt(2e-9) =
    4.5e-5 (a grazing impact below velocity 1e-4); v0 = 1 - 1e-9: the flight turns 1e-9 short
    of it at t = v0 (a near-grazing flight within tol 1e-8). Times to 1e-6 s: the grazing
    impact is at v0 - sqrt(2e-9) (4.5e-5 from the apex), the near graze at the apex itself (the
    flight is a parabola, exact in the interpolant). The same calls as for a built-in run
    (analysis.find_grazing through traj.grazing(), the stops declared by the model).
    """
    m = model(LOB)
    hit = vi.simulate(m, 1.5, y0=[0.0, 1.0 + 1e-9], engine=engine)
    (ev,) = hit.grazing(velocity=1e-4)
    assert (str(ev.kind), ev.detail) == ("grazing", "stop 0")
    assert ev.t == pytest.approx(1.0 + 1e-9 - math.sqrt(2e-9), abs=1e-6)
    assert hit.impacts.v_minus[0] == pytest.approx(math.sqrt(2e-9 + 1e-18), rel=1e-5)
    miss = vi.simulate(m, 1.5, y0=[0.0, 1.0 - 1e-9], engine=engine)
    assert len(miss.impacts) == 0
    (near,) = miss.grazing(tol=1e-8)
    assert str(near.kind) == "near-grazing" and near.t == pytest.approx(1.0 - 1e-9, abs=1e-6)
    # the analysis reads the stops from the trajectory, so a direct call sees the same
    assert vi.analysis.find_grazing(miss, tol=1e-8) == (near,)


@pytest.mark.parametrize("direction, first", [(0, 0), (1, 1), (-1, 0)])
def test_event_directions_on_a_harmonic_oscillator(direction, first):
    """x'' = -4 x from (1, 0): x = cos 2t crosses zero at t_j = pi/4 + j pi/2, downwards at even j.

    direction 0 fires at every t_j, +1 at the odd ones, -1 at the even ones. The event is refined
    on the real step, so its time carries the solution's error: |x error| / |x'| ~ 1e-10 / 2
    over 10 s at rtol 1e-10; 1e-9 s leaves a margin of ten. A wrong direction test fires at the
    other half of the t_j (pi/2 away).
    """
    m = vi.models.general.GeneralModel.from_dict(
        {
            "model": {
                "type": "general",
                "states": ["x", "v"],
                "parameters": {"k": 4.0},
                "rhs": {"x": "v", "v": "-k*x"},
                "events": [{"name": "zero", "surface": "x", "direction": direction}],
            },
            "initial": {"state": {"x": 1.0, "v": 0.0}},
        }
    )
    traj = vi.simulate(m, 10.0, options=vi.SolverOptions(max_step=0.5))
    step = 1 if direction == 0 else 2
    want = [math.pi / 4 + j * math.pi / 2 for j in range(first, 6, step)]  # the t_j < 10
    got = [e.t for e in traj.events]
    assert len(got) == len(want)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_a_sign_model_compiles_and_gives_the_coulomb_closed_form():
    """``sign`` in a string model, compiled: x'' + x + mu sign(x') = 0 from (1, 0).

    The closed form of dry friction on a unit oscillator: each half-cycle lasts pi and the turning
    points lose 2 mu of amplitude, x(pi) = -(1 - 2 mu), x(2 pi) = 1 - 4 mu (while the amplitude
    exceeds mu, no sticking). The right-hand side jumps where v crosses zero (at the turning
    points), which an error-controlled step passes with O(tol) local error: 1e-7 at rtol 1e-10 is
    three orders above what the kink costs and four below the friction's effect. The compiled
    and Python twins agree to the bit (the same printed expression; a sign printed as
    ``float(bool)`` did not compile at all).
    """
    mu = 0.1
    m = GeneralModelCls.from_dict(
        {
            "model": {
                "type": "general",
                "states": ["x", "v"],
                "parameters": {"mu": mu},
                "rhs": {"x": "v", "v": "-x - mu*sign(v)"},
            },
            "initial": {"state": {"x": 1.0, "v": 0.0}},
        },
        source="test",
    )
    t_end = 2 * math.pi
    a = vi.simulate(m, t_end, engine="compiled", rtol=1e-10, atol=1e-12)
    b = vi.simulate(m, t_end, engine="python", rtol=1e-10, atol=1e-12)
    assert a.info["engine"] == "compiled"
    x = a.state(np.array([math.pi, t_end]))[:, 0]
    np.testing.assert_allclose(x, [-(1 - 2 * mu), 1 - 4 * mu], rtol=0, atol=1e-7)
    ts = np.linspace(0.0, t_end, 31)
    assert np.array_equal(a.state(ts), b.state(ts))
