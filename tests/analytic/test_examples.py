"""The three user-model examples (examples/*.toml, issue 12) against hand-derived results.

* ``duffing_impact_delay.toml``: a forced Duffing oscillator with a rigid stop and delayed
  state feedback; checked by the energy E = v^2/2 + k x^2/2 + b x^4/4 (conserved without
  forcing, damping and feedback, also through elastic impacts; with all of them, the work-energy
  balance over every free flight and the jump (R^2 - 1) v^2 / 2 at every impact).
* ``soft_stop.toml``: a piecewise-linear (soft) stop entered and left by mode switches;
  unforced and undamped both pieces are linear and every event time has a closed form.
* ``rocking_block.toml``: Housner's rocking block, a sign that flips with the corner (a mode
  parameter), a non-reversing jump omega -> e omega, a delayed torque; unforced, the landing
  times and velocities follow from the energy integral of each rocking half-cycle.

All oracle runs use :func:`~vibroimpact.engine.reference_general.reference_simulate_general`
at its defaults (DOP853, rtol 1e-11, atol 1e-13, events refined to 1e-14 s). Its event times
then carry errors of ~1e-11 s per event, growing to ~1e-10 s over the tens of events of these
runs, and its states errors of ~1e-11 relative; the bounds below (1e-9 s, 1e-9 relative) sit
a factor ~10 above that, and each is many orders below the effect of a wrong jump, sign, mode
or delay (>= 1e-3 in these cases).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

import vibroimpact as vi
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
DUFFING = EXAMPLES / "duffing_impact_delay.toml"
SOFT = EXAMPLES / "soft_stop.toml"
ROCKING = EXAMPLES / "rocking_block.toml"

#: Event times of the oracle against a closed form [s] (see the module docstring).
EVENT_TIME = 1e-9
#: States and energies of the oracle against a closed form, relative.
STATE_REL = 1e-9


def _with(model: GeneralModel, *, state=None, history=None, modes_first=None) -> GeneralModel:
    """The model with another start state / history / initial mode (the first mode listed)."""
    d = model.definition()
    d = {**d, "model": dict(d["model"]), "initial": dict(d.get("initial", {}))}
    if state is not None:
        d["initial"]["state"] = state
    if history is not None:
        d["initial"]["history"] = history
    if modes_first is not None:
        modes = dict(d["model"]["modes"])
        d["model"]["modes"] = {modes_first: modes.pop(modes_first), **modes}
    return GeneralModel.from_dict(d, source=model.source)


def _states_at(ref, model: GeneralModel, t: np.ndarray) -> np.ndarray:
    """The oracle's states at times ``t`` (right limits at events), rest before t = 0."""
    out = np.empty((t.size, model.n_states))
    hist = np.array([0.0, 0.0])  # these tests' histories: rest
    out[t < 0.0] = hist
    for t0, t1, _, fun in ref.pieces:
        inside = (t >= t0) & (t <= t1)
        if np.any(inside):
            out[inside] = np.asarray(fun(t[inside])).T
    return out


# --- (a) the Duffing impact oscillator with delayed feedback ---------------------------------
def test_the_duffing_example_parses_as_written():
    """The file's parameters, its delay (not the forcing period) and its declared stop."""
    m = load_general_model(DUFFING)
    p = m.parameters()
    assert m.states == ("x", "v")
    assert m.delay_values() == {"tau": p["td"]}
    assert not math.isclose(m.delay_values()["tau"], 2 * math.pi / p["w"], rel_tol=1e-3)
    (ev,) = m.events
    assert ev.impact is not None and ev.impact.side == 1
    assert str(ev.impact.restitution.expr) == "R"
    assert m.initial_state == (0.0, 0.3)
    assert m.history is not None and [e.text for e in m.history] == ["0", "0"]


def test_the_duffing_example_runs_in_the_oracle_and_settles_on_one_impact_per_period():
    """The default run: every impact on the stop from below (x = s, v > 0), x <= s between,
    and after the transient one impact per forcing period (the last intervals within 1e-3 of
    2 pi / w = 5.236: the transient decays slowly, oscillating, but two impacts per period or
    one every two periods would miss it by more than 1 s)."""
    m = load_general_model(DUFFING)
    p = m.parameters()
    ref = reference_simulate_general(m, 120.0)
    assert ref.terminal is None and len(ref.events) > 15
    for _t, name, *_, before, after in ref.events:
        assert name == "impact" and before[0] == pytest.approx(p["s"], abs=1e-12)
        assert before[1] > 0.0 and after[1] == -p["R"] * before[1]
    t = np.linspace(0.05, 119.95, 20_000)
    assert np.max(_states_at(ref, m, t)[:, 0]) < p["s"] + 1e-12
    times = np.array([e[0] for e in ref.events])
    assert np.max(np.abs(np.diff(times[-5:]) - 2 * math.pi / p["w"])) < 1e-3


def _energy(y: np.ndarray, p: dict) -> np.ndarray:
    return 0.5 * y[..., 1] ** 2 + 0.5 * p["k"] * y[..., 0] ** 2 + 0.25 * p["b"] * y[..., 0] ** 4


def test_the_duffing_example_keeps_its_energy_without_forcing_damping_and_feedback():
    """c = F = u = q = 0 and R = 1: E is a constant of the flight and of every impact."""
    m = load_general_model(DUFFING).replace(c=0.0, F=0.0, u=0.0, q=0.0, R=1.0)
    m = _with(m, state={"x": 0.0, "v": 1.2})
    p = m.parameters()
    ref = reference_simulate_general(m, 30.0)
    e0 = _energy(np.array([0.0, 1.2]), p)
    assert len(ref.events) > 5
    for *_, before, after in ref.events:
        assert _energy(before, p) == pytest.approx(e0, rel=STATE_REL)
        assert _energy(after, p) == pytest.approx(e0, rel=STATE_REL)
    t = np.linspace(0.01, 29.99, 3001)
    assert np.max(np.abs(_energy(_states_at(ref, m, t), p) - e0)) < STATE_REL * e0


def test_the_duffing_example_obeys_the_work_energy_balance_with_its_delayed_feedback():
    """Forcing, damping and the delayed feedback on: over every free flight (t_i+, t_i+1-)

        E(t_i+1-) - E(t_i+) = int v (-c v + F cos(w t) + u x(t - tau) + q v(t - tau)) dt,

    and at every impact E+ - E- = (R^2 - 1) v-^2 / 2. The integral is Gauss-Legendre (16 nodes)
    on pieces split at every event time and at every event time + tau (where v(t - tau) jumps)
    and at most 0.05 s long: its error is ~1e-14. The power is evaluated from the oracle's
    dense output with the test's own delayed lookup, so a wrong delay, sign or history in the
    engine's delayed term breaks the balance by >= 1e-4; the bound is 1e-8 (the oracle's
    tolerances over energies ~0.3)."""
    m = load_general_model(DUFFING)
    p = m.parameters()
    tau = m.delay_values()["tau"]
    ref = reference_simulate_general(m, 40.0)
    ev = ref.events
    assert len(ev) > 5
    nodes, weights = np.polynomial.legendre.leggauss(16)
    starts = [0.0] + [e[0] for e in ev]
    after = [np.array(m.initial_state)] + [e[5] for e in ev]
    for k in range(len(ev)):
        a, b = starts[k], ev[k][0]
        cuts = {a, b} | {t + tau for t in starts if a < t + tau < b}
        cuts = sorted(cuts)
        work = 0.0
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            n = max(1, math.ceil((hi - lo) / 0.05))
            edges = np.linspace(lo, hi, n + 1)
            for c0, c1 in zip(edges[:-1], edges[1:], strict=True):
                tt = 0.5 * (c1 - c0) * nodes + 0.5 * (c1 + c0)
                y, yd = _states_at(ref, m, tt), _states_at(ref, m, tt - tau)
                power = y[:, 1] * (
                    -p["c"] * y[:, 1]
                    + p["F"] * np.cos(p["w"] * tt)
                    + p["u"] * yd[:, 0]
                    + p["q"] * yd[:, 1]
                )
                work += 0.5 * (c1 - c0) * float(weights @ power)
        change = _energy(ev[k][4], p) - _energy(after[k], p)
        assert change == pytest.approx(work, abs=1e-8)
        jump = _energy(ev[k][5], p) - _energy(ev[k][4], p)
        assert jump == pytest.approx((p["R"] ** 2 - 1) * ev[k][4][1] ** 2 / 2, abs=1e-14)


# --- (b) the soft stop -----------------------------------------------------------------------
def test_the_soft_stop_example_parses_as_written():
    """Two modes; 'contact' replaces v' only; the events switch modes and jump nothing."""
    m = load_general_model(SOFT)
    assert m.mode_names == ("free", "contact")
    assert m.delays == () and all(ev.jump == () and ev.impact is None for ev in m.events)
    (contact_rhs,) = m.modes[1].rhs
    assert contact_rhs[0] == 1 and "kc" in contact_rhs[1].names
    assert [(ev.name, ev.modes, ev.mode) for ev in m.events] == [
        ("touch", ("free",), "contact"),
        ("leave", ("contact",), "free"),
    ]


def test_the_soft_stop_example_runs_in_the_oracle():
    """The forced, damped default: events alternate touch / leave, each at x = s, the state
    continuous through them (no jump), x > s exactly while in contact."""
    m = load_general_model(SOFT)
    s = m.parameters()["s"]
    ref = reference_simulate_general(m, 40.0)
    names = [e[1] for e in ref.events]
    assert len(names) > 10 and names == ["touch", "leave"] * (len(names) // 2) + (
        ["touch"] if len(names) % 2 else []
    )
    for _, name, before_mode, after_mode, before, after in ref.events:
        assert before[0] == pytest.approx(s, abs=1e-12) and np.array_equal(before, after)
        assert (before_mode, after_mode) == (
            ("free", "contact") if name == "touch" else ("contact", "free")
        )
    for t0, t1, mode, fun in ref.pieces:
        x = np.asarray(fun(np.linspace(t0, t1, 9)[1:-1]))[0]
        assert np.all(x > s) if mode == 1 else np.all(x < s)


@pytest.mark.parametrize("s", [0.0, 0.2])
def test_the_soft_stop_bounce_follows_the_closed_form(s):
    """Unforced, undamped, unit mass: free x'' = -k x, in contact x'' = -(k + kc) x + kc s.

    In contact the motion is a harmonic oscillation at w_c = sqrt(k + kc) about
    x* = kc s / (k + kc); entering at x = s with speed v_s, it stays above s for
    2 atan(v_s / (w_c d)) / w_c, d = s - x* = k s / (k + kc) (pi / w_c when s = 0, the
    bilinear oscillator). Free, it oscillates at sqrt(k) with amplitude
    rho = sqrt(s^2 + v_s^2 / k) and stays below s for (2 pi - 2 acos(s / rho)) / sqrt(k).
    Energy is conserved, so every contact and every flight lasts as long as the first.
    Start at x = -a, v = 0: the first touch comes after acos(-s / a) / sqrt(k).
    """
    base = load_general_model(SOFT).replace(c=0.0, F=0.0, s=s)
    k, kc = base.parameters()["k"], base.parameters()["kc"]
    a = 0.5
    m = _with(base, state={"x": -a, "v": 0.0})
    ref = reference_simulate_general(m, 30.0)
    wk, wc = math.sqrt(k), math.sqrt(k + kc)
    v_s = math.sqrt(k * (a * a - s * s))
    d = k * s / (k + kc)
    t_contact = (math.pi if s == 0.0 else 2 * math.atan(v_s / (wc * d))) / wc
    t_free = (2 * math.pi - 2 * math.acos(s / a)) / wk
    want, t = [], math.acos(-s / a) / wk
    while t < 30.0:
        want.append(t)
        t += t_contact if len(want) % 2 else t_free
    got = np.array([e[0] for e in ref.events])
    assert len(got) == len(want) > 10
    assert np.max(np.abs(got - want)) < EVENT_TIME
    speeds = np.array([abs(e[4][1]) for e in ref.events])
    assert np.max(np.abs(speeds - v_s)) < STATE_REL * v_s


# --- (c) the rocking block -------------------------------------------------------------------
def _quarter_time(theta: float, p: float, alpha: float) -> float:
    """Time to rock from rest at tilt ``theta`` down to theta = 0 (energy integral).

    omega^2 = 2 p^2 (cos(alpha - theta) - cos(alpha - phi)) on the way; written as
    4 p^2 sin(alpha - (theta + phi)/2) sin(u/2), u = theta - phi, the integrand is a smooth
    function times u^(-1/2), integrated by QUADPACK's algebraic-weight rule (error ~1e-14).
    """

    def smooth(phi: float) -> float:
        u = theta - phi
        return math.sqrt(2.0 / np.sinc(u / (2 * math.pi))) / (
            2 * p * math.sqrt(math.sin(alpha - 0.5 * (theta + phi)))
        )

    value, _ = quad(smooth, 0.0, theta, weight="alg", wvar=(0.0, -0.5), epsabs=1e-15)
    return value


def test_the_rocking_block_example_parses_as_written():
    """Three modes, the sign a mode parameter, the landings scaling omega (no reversal)."""
    m = load_general_model(ROCKING)
    assert m.mode_names == ("rest", "right", "left")
    assert [dict(md.parameters) for md in m.modes] == [{}, {"sgn": 1.0}, {"sgn": -1.0}]
    land = {ev.name: ev for ev in m.events}
    for name in ("land_left", "land_right"):
        ((i, e),) = land[name].jump
        assert i == 1 and e.text == "e*omega" and land[name].impact is None
    assert land["overturn"].terminal and m.delay_values() == {"tau": 0.05}


def test_the_rocking_block_example_runs_in_the_oracle():
    """The default run: it lifts off onto the left corner when A sin(w t) first reaches
    tan(alpha), at t = asin(tan(alpha) / A) / w (rest before it: nothing moves), then its
    landings alternate corners, each at theta = 0 with omega -> e omega (same sign), and it
    does not overturn (|theta| < alpha)."""
    m = load_general_model(ROCKING)
    p = m.parameters()
    ref = reference_simulate_general(m, 10.0)
    first = ref.events[0]
    assert first[1] == "lift_left" and (first[2], first[3]) == ("rest", "left")
    t_lift = math.asin(math.tan(p["alpha"]) / p["A"]) / p["w"]
    assert first[0] == pytest.approx(t_lift, abs=1e-12)
    assert ref.terminal is None and len(ref.events) > 10
    names = [e[1] for e in ref.events[1:]]
    expect = (
        ["land_right", "land_left"] if names[0] == "land_right" else ["land_left", "land_right"]
    )
    assert names == (expect * len(names))[: len(names)]
    for _, _, _, _, before, after in ref.events[1:]:
        assert before[0] == pytest.approx(0.0, abs=1e-12)
        assert after[1] == p["e"] * before[1] and before[1] != 0.0
    for t0, t1, _, fun in ref.pieces:
        assert np.all(np.abs(np.asarray(fun(np.linspace(t0, t1, 5)))[0]) < p["alpha"])


def test_the_rocking_block_landings_follow_the_energy_integral():
    """Unforced (A = 0) and without the feedback (kd = 0), from rest at theta0 on the right
    corner: each half-cycle keeps E = omega^2/2 + p^2 cos(alpha - |theta|), so the n-th landing
    comes at |omega-| = sqrt(2 p^2 (cos(alpha - theta_n) - cos(alpha))) (alternating sign,
    the first < 0), the next amplitude solves cos(alpha - theta_n+1) = cos(alpha) +
    e^2 (cos(alpha - theta_n) - cos(alpha)), and the landings are separated by twice the
    quarter time of the new amplitude (:func:`_quarter_time`). The mode alternates
    right -> left -> right. Times to EVENT_TIME, velocities to STATE_REL."""
    base = load_general_model(ROCKING).replace(A=0.0, kd=0.0)
    p = base.parameters()
    P, alpha, e = p["p"], p["alpha"], p["e"]
    theta0 = 0.2
    m = _with(base, state={"theta": theta0, "omega": 0.0}, modes_first="right")
    n = 6
    amps = [theta0]
    for _ in range(n):
        c = math.cos(alpha) + e**2 * (math.cos(alpha - amps[-1]) - math.cos(alpha))
        amps.append(alpha - math.acos(c))
    times = [_quarter_time(theta0, P, alpha)]
    for a in amps[1:n]:
        times.append(times[-1] + 2 * _quarter_time(a, P, alpha))
    ref = reference_simulate_general(m, times[-1] + 0.5 * _quarter_time(amps[n], P, alpha))
    assert len(ref.events) == n
    for k, (t, name, before_mode, after_mode, before, after) in enumerate(ref.events):
        right = k % 2 == 0
        assert name == ("land_left" if right else "land_right")
        assert (before_mode, after_mode) == (("right", "left") if right else ("left", "right"))
        assert t == pytest.approx(times[k], abs=EVENT_TIME)
        speed = math.sqrt(2 * P**2 * (math.cos(alpha - amps[k]) - math.cos(alpha)))
        assert before[1] == pytest.approx(-speed if right else speed, rel=STATE_REL)
        assert after[1] == e * before[1]


def test_the_rocking_block_overturns_when_the_energy_integral_says():
    """From theta = 0 on the right corner with omega0^2 > 2 p^2 (1 - cos(alpha)), unforced and
    without feedback, it reaches theta = alpha at t = int_0^alpha dtheta / omega(theta),
    omega^2 = omega0^2 - 2 p^2 (cos(alpha - theta) - cos(alpha)), and the terminal event
    'overturn' ends the run there."""
    base = load_general_model(ROCKING).replace(A=0.0, kd=0.0)
    p = base.parameters()
    P, alpha = p["p"], p["alpha"]
    w0 = 1.1 * math.sqrt(2 * P**2 * (1 - math.cos(alpha)))
    m = _with(base, state={"theta": 0.0, "omega": w0}, modes_first="right")
    want, _ = quad(
        lambda th: 1.0 / math.sqrt(w0**2 - 2 * P**2 * (math.cos(alpha - th) - math.cos(alpha))),
        0.0,
        alpha,
        epsabs=1e-15,
        epsrel=1e-13,
    )
    ref = reference_simulate_general(m, 10.0)
    assert ref.terminal == "overturn" and len(ref.events) == 1
    assert ref.t_end == pytest.approx(want, abs=EVENT_TIME)
    assert ref.events[0][4][0] == pytest.approx(alpha, abs=1e-12)


# --- the same examples through vi.simulate (the compiled engine) against the oracle ----------
#: Event times of vi.simulate (rtol 1e-12, atol 1e-14) against the oracle (rtol 1e-11) [s]:
#: each carries ~1e-11 s per event over these runs' tens of events (measured with the engine's
#: first version: 7e-12 s at most, on the soft stop); 1e-9 leaves a factor 100, and a wrong
#: jump, mode or delay moves the events by >= 1e-4 s.
ENGINE_EVENT_TIME = 1e-9
#: States just before / after each event, absolute (amplitudes <= 1.5): the event-time error
#: times the largest rate (|acceleration| <= 10 in these runs); measured 1.7e-11.
ENGINE_EVENT_STATE = 1e-8

_ENGINE_CASES = [(DUFFING, 60.0), (SOFT, 30.0), (ROCKING, 6.0)]


@pytest.mark.parametrize(("path", "t_end"), _ENGINE_CASES, ids=["duffing", "soft", "rocking"])
def test_the_examples_through_simulate_give_the_oracles_events(path, t_end):
    """vi.simulate(GeneralModel) reproduces the oracle's events: names, modes, times to
    ENGINE_EVENT_TIME, the states before and after each to ENGINE_EVENT_STATE."""
    m = load_general_model(path)
    ref = reference_simulate_general(m, t_end)
    traj = vi.simulate(m, t_end, rtol=1e-12, atol=1e-14)
    user = [ev for ev in traj.events if ev.kind == "event"]
    assert [ev.name for ev in user] == [e[1] for e in ref.events]
    assert [(ev.mode_before, ev.mode_after) for ev in user] == [(e[2], e[3]) for e in ref.events]
    got = np.array([ev.t for ev in user])
    want = np.array([e[0] for e in ref.events])
    assert np.max(np.abs(got - want)) < ENGINE_EVENT_TIME
    for ev, e in zip(user, ref.events, strict=True):
        assert np.max(np.abs(np.array(ev.y_before) - e[4])) < ENGINE_EVENT_STATE
        assert np.max(np.abs(np.array(ev.y_after) - e[5])) < ENGINE_EVENT_STATE
    assert traj.info["terminal"] == ref.terminal and traj.states == m.states
    if path == DUFFING:  # its declared stop: one impact row per impact event
        assert np.max(np.abs(traj.impacts.t - want)) < ENGINE_EVENT_TIME


def test_the_rocking_block_overturn_ends_simulate_where_the_oracle_ends():
    """The terminal event ends vi.simulate's run at the oracle's time (ENGINE_EVENT_TIME)."""
    base = load_general_model(ROCKING).replace(A=0.0, kd=0.0)
    p = base.parameters()
    w0 = 1.1 * math.sqrt(2 * p["p"] ** 2 * (1 - math.cos(p["alpha"])))
    m = _with(base, state={"theta": 0.0, "omega": w0}, modes_first="right")
    ref = reference_simulate_general(m, 10.0)
    traj = vi.simulate(m, 10.0, rtol=1e-12, atol=1e-14)
    assert traj.info["terminal"] == "overturn"
    assert traj.t_end == pytest.approx(ref.t_end, abs=ENGINE_EVENT_TIME)
