"""Where the steps go at breakpoints: round-off merging and ``adaptive_breakpoints``.

An impact at t_i schedules breakpoints t_i + j T; on the paper's settled T-periodic orbits they
fall next to later impacts and next to each other (the orbit's drift from period to period:
1e-14 .. 1e-9 s), and each one used to cost a step of its own, down to femtoseconds.

* An impact less than t_min = 1e-14 max(1, |t|) after a breakpoint the run has stopped at is
  at the breakpoint (always on): the breakpoint is the impact's instant to the rounding of t.
* ``SolverOptions(adaptive_breakpoints=True)``: an impact schedules j only while the jump in
  the j-th derivative it marks can exceed atol / 100 in a step, and a step boundary may miss a
  breakpoint j >= 2 by the width where its non-smooth part stays below atol / 100
  (``integrator.breakpoint_tables``).

The checks are against the solve_ivp reference engine (an independent implementation with
breakpoints of its own), with the tolerances of test_engine_vs_reference.py
(``tests/tolerances.py``), and between the two twins of the engine, to the bit.
"""

from __future__ import annotations

import numpy as np
import pytest

import tolerances as tol
import vibroimpact as vi
from vibroimpact.engine.integrator import breakpoint_tables, largest_step, window_width
from vibroimpact.engine.reference import reference_simulate

RTOL, ATOL = tol.REFERENCE_RTOL, tol.REFERENCE_ATOL
ADAPTIVE = vi.SolverOptions(adaptive_breakpoints=True)
EXACT = vi.SolverOptions(adaptive_breakpoints=False)


def _short_steps_to_impacts_off_breakpoints(tr, delay, depth) -> int:
    """Steps shorter than t_min = 1e-14 max(1, |t|) that end at an impact that is not at a
    breakpoint t_i + j T (computed as the engine does: the start or an impact, plus j T)."""
    t0 = np.asarray(tr.t0)
    h = np.asarray(tr.h)
    ti = np.asarray(tr.impacts.t)
    breaks = {float(t + j * delay) for t in [0.0, *ti.tolist()] for j in range(1, depth + 1)}
    impacts = set(ti.tolist())
    short = np.nonzero(h < 1e-14 * np.maximum(1.0, np.abs(t0)))[0]
    return sum(1 for i in short if t0[i] + h[i] in impacts and t0[i] + h[i] not in breaks)


def test_impacts_within_round_off_of_a_breakpoint_take_no_step_of_their_own():
    """1-DOF paper runs, default options: an impact less than t_min after the breakpoint the
    run stopped at is at the breakpoint, so no step shorter than t_min leads from a breakpoint
    to an impact off it. Before: 10 such steps at q = -0.01, 18 at q = -0.05 (and 51 and 37
    steps shorter than t_min in all, now 17 and 15: the breakpoints j T after such an impact
    fall on those of the breakpoint)."""
    for q in (-0.01, -0.05):
        model = vi.preset("paper-1dof", q=q)
        tr = vi.simulate(model, 150.0)
        assert tr.status.ok and len(tr.impacts) > 50
        depth = tr.options.breakpoint_depth
        assert _short_steps_to_impacts_off_breakpoints(tr, model.system().delay, depth) == 0


def test_adaptive_breakpoints_cut_the_steps_shorter_than_a_nanosecond():
    """1-DOF paper run (q = -0.01, 150 s): 193 of 2026 steps were shorter than 1e-9 s with the
    full depth; with adaptive_breakpoints far fewer (56 of 1733 measured), and fewer steps."""
    model = vi.preset("paper-1dof", q=-0.01)
    full = vi.simulate(model, 150.0, options=EXACT)
    adaptive = vi.simulate(model, 150.0, options=ADAPTIVE)
    assert adaptive.status.ok
    assert np.sum(np.asarray(adaptive.h) < 1e-9) < 0.5 * np.sum(np.asarray(full.h) < 1e-9)
    assert adaptive.n_steps < 0.9 * full.n_steps


@pytest.mark.parametrize(
    ("name", "overrides", "t_end"),
    [
        ("paper-1dof", {"q": -0.01}, 60.0),
        ("paper-1dof", {"q": -0.05, "p": 0.3}, 60.0),
        ("paper-2dof", {"q": -0.05}, 120.0),
    ],
)
def test_adaptive_breakpoints_agree_with_the_reference(name, overrides, t_end):
    """Impacts and dense states against the solve_ivp reference, the bounds of
    test_engine_vs_reference.py (IMPACT_TIME rtol s, STATE_X rtol, STATE_V rtol): a skipped
    breakpoint that mattered (a jump in y' or y'' at t_i + T, 2 T) moves the impact times by
    1e-4 s or more."""
    model = vi.preset(name, **overrides)
    opts = vi.SolverOptions(rtol=RTOL, atol=ATOL, adaptive_breakpoints=True)
    tr = vi.simulate(model, t_end, options=opts)
    ref = reference_simulate(model.system(), t_end, rtol=RTOL, atol=ATOL)
    assert len(tr.impacts) == ref.n_impacts
    np.testing.assert_allclose(tr.impacts.t, ref.impact_times, rtol=0, atol=tol.IMPACT_TIME * RTOL)
    t = np.linspace(0.0, t_end, 301)
    x_ref, v_ref = ref.evaluate(t)
    np.testing.assert_allclose(tr.x(t), x_ref, rtol=0, atol=tol.STATE_X * RTOL)
    np.testing.assert_allclose(tr.v(t), v_ref, rtol=0, atol=tol.STATE_V * RTOL)


@pytest.mark.parametrize(
    ("name", "overrides", "t_end", "kicks", "x0"),
    [
        ("paper-1dof", {"q": -0.01}, 150.0, (), None),
        ("paper-1dof", {"q": -0.05, "p": 0.3, "R": 0.8}, 60.0, (vi.Kick(t=20.0, dv=0.05),), None),
        # chatter onto the stop, rest and release every period (the accumulation jump)
        ("paper-1dof", {"q": -0.01, "s": -0.001}, 22.0, (), [-0.001]),
        ("paper-2dof", {"q": -0.05}, 200.0, (), None),
    ],
)
def test_both_twins_make_the_same_breakpoint_decisions(name, overrides, t_end, kicks, x0):
    """The compiled engine and the Python engine with adaptive_breakpoints: the same steps,
    impacts and interpolants, to the bit (the windows are built from the same tables with
    correctly rounded operations and the libm ``pow`` both twins also take the step factor
    with)."""
    model = vi.preset(name, **overrides)
    kw = dict(options=ADAPTIVE, kicks=kicks, x0=x0)
    fast = vi.simulate(model, t_end, engine="compiled", **kw)
    ref = vi.simulate(model, t_end, engine="python", **kw)
    assert fast.info["engine"] == "compiled"
    assert fast.n_steps == ref.n_steps and fast.info["n_fev"] == ref.info["n_fev"]
    for attr in ("t0", "h", "y0", "F"):
        np.testing.assert_array_equal(getattr(fast, attr), getattr(ref, attr))
    np.testing.assert_array_equal(fast.impacts.t, ref.impacts.t)
    assert fast.events == ref.events


def _window_bound(h, dy, g, a, j, w):
    """The error bound of a step boundary w from a breakpoint j (integrator.breakpoint_tables):
    h Lambda dy g^j e^(a w) (1 + a w / j) w^(j - 1) / (j - 1)!."""
    import math

    from vibroimpact.engine.integrator import _WEIGHT_BOUND

    growth = math.exp(a * w) * (1.0 + a * w / j)
    return h * _WEIGHT_BOUND * dy * g**j * growth * w ** (j - 1) / math.factorial(j - 1)


def _norms(system):
    from vibroimpact.engine.dynamics import Dynamics, pack_model

    MD = pack_model(Dynamics(system))
    n = system.n_dof
    g = max(np.abs(MD[i, 2 * n : 4 * n]).sum() for i in range(n))
    a = max(1.0, max(np.abs(MD[i, : 2 * n]).sum() for i in range(n)))
    return MD, g, a


def test_the_tables_follow_the_error_bound():
    """The thresholds against the bound they implement, for the 1-DOF paper system: j is
    scheduled for a jump dy iff dy (g h)^j e^(a h) / j! > atol / 100, and a width w of j >= 2
    keeps h Lambda dy g^j e^(a w) (1 + a w / j) w^(j - 1) / (j - 1)! <= atol / 100 (the
    non-smooth part of y' lives on the w between the boundary and the breakpoint only, so
    e^(a w), not e^(a h)).
    Off: every j, no width."""
    import math

    system = vi.preset("paper-1dof", q=-0.01).system()
    MD, g, a = _norms(system)
    h = largest_step(system, ADAPTIVE, True)
    tables = breakpoint_tables(MD, h, ADAPTIVE)
    tol_ = 0.01 * ADAPTIVE.atol
    for dy in (1e-4, 1e-2, 1.0):
        for j in range(1, ADAPTIVE.breakpoint_depth + 1):
            bound = dy * (g * h) ** j * math.exp(a * h) / math.factorial(j)
            if abs(bound / tol_ - 1.0) > 1e-9:  # not on the edge of the rounding
                assert (dy > tables[0, j - 1]) == (bound > tol_)
            w = window_width(j, dy, tables, h)
            if j == 1:
                assert w == 0.0
            else:
                assert _window_bound(h, dy, g, a, j, w) <= tol_ * (1 + 1e-9)
    off = breakpoint_tables(MD, h, EXACT)
    assert np.all(off[0] == -np.inf) and np.all(off[1] == 0.0)


def test_the_windows_are_as_wide_as_the_bound_allows():
    """The width w of j >= 2 is within a factor e^(3 a w) of the largest the bound of
    test_the_tables_follow_the_error_bound allows: the bound at w e^(3 a w) (1 + 1e-9) exceeds
    atol / 100 (window_width takes w0 e^(-a w0) / (1 + a w0) of the largest w0 with
    w0^(j - 1) <= P / dy),
    unless w is capped at h_max / 2, the bound's root is beyond 1 s, or a w > 0.1. The 2-DOF
    paper system, where every j up to the depth is scheduled (its coupling is stronger: the
    thresholds are ~1e-14 .. 1e-7). On the code whose bound took e^(a h_max) (~90 .. 2e3) and
    the rows of D one by one (Lambda 1363 instead of 20.9) it fails at j = 2: its widths were
    ~6e3 (2-DOF: ~1e5) times below this bound's; on the code that took the square root for
    every j >= 3 it fails at j = 4 too."""
    system = vi.preset("paper-2dof", q=-0.05).system()
    MD, g, a = _norms(system)
    h = largest_step(system, ADAPTIVE, True)
    tables = breakpoint_tables(MD, h, ADAPTIVE)
    tol_ = 0.01 * ADAPTIVE.atol
    checked = 0
    for dy in (1e-4, 1e-2, 1.0):
        for j in range(2, ADAPTIVE.breakpoint_depth + 1):
            w = window_width(j, dy, tables, h)
            if w >= 0.5 * h or w >= 1.0 or a * w > 0.1:
                continue
            wider = w * np.exp(3.0 * a * w) * (1.0 + 1e-9)
            assert _window_bound(h, dy, g, a, j, wider) > tol_, (j, dy, w)
            checked += 1
    assert checked >= 12


def test_the_weight_bound_bounds_the_interpolant():
    """_WEIGHT_BOUND (Lambda) against the interpolant as the engine builds and evaluates it:
    a perturbation e of the stages' K (|e| <= 1, random signs and sizes) moves the dense
    output of a step of length h by at most h Lambda |e| at any theta (the windows rest on
    it). F is built as _Integrator.dense builds it and evaluated by history.dense_eval. The
    bound is tight: the largest change seen is above 0.9 h Lambda for the worst sign pattern
    at the worst theta (a bound 65 times too large, the rows of D one by one, fails that)."""
    from vibroimpact.engine import tableau as tb
    from vibroimpact.engine.history import dense_eval
    from vibroimpact.engine.integrator import _WEIGHT_BOUND

    h = 0.37
    rng = np.random.default_rng(5)
    th = np.linspace(0.0, 1.0, 2001)
    b = np.zeros(tb.N_STAGES_EXTENDED)
    b[: tb.N_STAGES] = tb.B

    def interpolant(K):
        dy = h * (b @ K)
        F = np.empty((tb.DENSE_POWER, K.shape[1]))
        F[0] = dy
        F[1] = h * K[0] - dy
        F[2] = 2.0 * dy - h * (K[tb.N_STAGES] + K[0])
        F[3:] = h * (tb.D @ K)
        return np.array([dense_eval(x, np.zeros(K.shape[1]), F) for x in th])

    worst = 0.0
    for trial in range(40):
        e = rng.uniform(-1.0, 1.0, (tb.N_STAGES_EXTENDED, 1))
        if trial == 0:  # the sign pattern of the interpolant's weights at theta ~ 0.78
            k = np.eye(tb.N_STAGES_EXTENDED)
            ref = np.array([interpolant(k[:, [s]])[1559, 0] for s in range(k.shape[0])])
            e = np.sign(ref)[:, None]
        change = np.max(np.abs(interpolant(e)))
        assert change <= h * _WEIGHT_BOUND * np.max(np.abs(e)) * (1 + 1e-12)
        worst = max(worst, change)
    assert worst > 0.9 * h * _WEIGHT_BOUND


def test_the_2dof_run_stops_at_few_breakpoints_next_to_its_impacts():
    """2-DOF paper run (q = -0.05, 200 s, default options): steps shorter than 1e-3 s (the
    median step is ~0.2 s) that end at no impact, after the first impact, at most 3 per
    impact. Reason: the breakpoints t_k + j T of the earlier impacts fall 1e-7 .. 1e-4 s from
    each impact (the orbit's drift from period to period); j = 1 has no window, j = 2 and
    j = 3 have windows narrower than that drift (below 1e-14 s and ~5e-8 s at the default
    atol), so each may cost a short step of its own; the windows of j >= 4, as wide as the
    bound allows (1e-5 s and wider), are served by those stops. Measured 49 for 25 impacts
    (2.0 an impact); the old code, whose windows of j >= 4 were a square root of the bound's
    ratio (up to ~100 times narrower), 87 (3.5 an impact), with 961 steps instead of 911."""
    model = vi.preset("paper-2dof", q=-0.05)
    tr = vi.simulate(model, 200.0)
    assert tr.status.ok
    h, t0, ti = np.asarray(tr.h), np.asarray(tr.t0), np.asarray(tr.impacts.t)
    assert ti.size >= 20
    short = (h < 1e-3) & (t0 >= ti[0]) & ~np.isin(t0 + h, ti)
    assert int(short.sum()) <= 3 * ti.size


def _stops(tr, delay: float, depth: int) -> np.ndarray:
    """The times a run must stop at: its impacts, the breakpoints t_i + j T of the start and
    of the impacts (computed as the engine does), and t_end."""
    ti = np.asarray(tr.impacts.t).tolist()
    breaks = [t + j * delay for t in [0.0, *ti] for j in range(1, depth + 1)]
    return np.unique(np.array(ti + breaks + [float(tr.t_end)]))


def _short_steps_off_the_stops(tr, delay: float, depth: int) -> int:
    """Accepted steps after the first impact shorter than 1e-3 of the median step that end
    within 4e-15 max(1, |t|) (the engine's snapping tolerance) of no stop (:func:`_stops`)."""
    t0, h = np.asarray(tr.t0), np.asarray(tr.h)
    stops = _stops(tr, delay, depth)
    end = t0 + h
    k = np.clip(np.searchsorted(stops, end), 1, stops.size - 1)
    near = np.minimum(np.abs(stops[k] - end), np.abs(stops[k - 1] - end))
    short = (h < 1e-3 * np.median(h)) & (t0 >= tr.impacts.t[0])
    return int(np.sum(short & (near > 4e-15 * np.maximum(1.0, np.abs(end)))))


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_no_ramp_of_short_steps_after_a_clipped_step(engine):
    """1-DOF paper run (q = -0.01, 150 s, rtol 1e-8, atol 1e-11, every breakpoint exact).

    On the settled orbit the breakpoints t_i + j T fall within ~1e-11 s of the next impact,
    so steps are clipped to ~1e-11 s there. Between stops the solution is smooth, and a
    DOP853 step's error scales as h^8: a step 1000 times shorter than the median has ~1e-24
    of its error, so the controller never asks for one; a step that short must end at a stop
    (an impact, a breakpoint, t_end) the run had to reach. A next step grown from the clipped
    length by the maximum factor 10 (1e-10, 1e-9, .. s) ends at none: on the old code 206
    such steps after the first impact (about 3 per impact); the controller's own proposal
    after a clip (integrator.next_step) leaves none. Steps before the first impact are left
    out: the start from rest takes a short first step by the initial-step estimate.
    """
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(rtol=1e-8, atol=1e-11, adaptive_breakpoints=False)
    tr = vi.simulate(model, 150.0, options=opts, engine=engine)
    assert tr.status.ok and len(tr.impacts) > 60
    assert _short_steps_off_the_stops(tr, model.system().delay, opts.breakpoint_depth) == 0


@pytest.mark.parametrize("adaptive", [False, True])
def test_steps_per_period_of_the_settled_orbit(adaptive):
    """Steps per period of the settled 1-DOF paper orbit (q = -0.01, rtol 1e-8, atol 1e-11,
    the last 20 periods of 150 s) against the same system without impacts (the stop at 10 m,
    the same forcing and loop: breakpoints only from the start, all long gone): N_free = 11
    steps per period, the smooth solution's cost at this tolerance.

    The bound N_free + depth + 2: each period has one impact, which splits one step in two
    (+1), and the breakpoints t_{k-j} + j T, j = 1 .. depth (8), that fall next to it, each a
    step clipped to it at most (+8; fewer where they coincide within rounding or adaptive
    windows serve several); +1 for the impacting orbit's larger higher derivatives (13 free
    steps instead of 11 measured). Measured: 18.6 (exact) and 15.5 (adaptive); on the old
    code, growing from each clipped step by the maximum factor: 29.3 and 23.4.
    """
    opts = vi.SolverOptions(rtol=1e-8, atol=1e-11, adaptive_breakpoints=adaptive)
    period = 2.0 * np.pi / vi.preset("paper-1dof").omega
    t_end, n = 150.0, 20

    def per_period(model):
        tr = vi.simulate(model, t_end, options=opts)
        assert tr.status.ok
        return tr, np.sum(np.asarray(tr.t0) >= t_end - n * period) / n

    free, n_free = per_period(vi.preset("paper-1dof", q=-0.01, s=10.0))
    assert len(free.impacts) == 0
    tr, n_imp = per_period(vi.preset("paper-1dof", q=-0.01))
    assert len(tr.impacts) > 60
    assert n_imp <= n_free + opts.breakpoint_depth + 2


def test_the_general_engine_refuses_adaptive_breakpoints():
    """The general-model engine schedules every breakpoint exactly: adaptive_breakpoints=True
    is a clear error naming the option (not silently ignored), in both general twins."""
    from pathlib import Path

    from vibroimpact.errors import ParameterError
    from vibroimpact.models.general import load_general_model

    model = load_general_model(Path(__file__).resolve().parents[2] / "examples" / "paper_1dof.toml")
    for engine in ("compiled", "python"):
        with pytest.raises(ParameterError, match="adaptive_breakpoints.*general-model engine"):
            vi.simulate(model, 10.0, options=ADAPTIVE, engine=engine)


def test_the_default_is_adaptive_where_the_engine_can_bound_the_windows(tmp_path):
    """``SolverOptions().adaptive_breakpoints`` is None: the built-in engines run as with True
    (the same steps, to the bit, in both twins), the general-model engine as with False (the
    same steps as the explicit False, no error), and None survives a file's options attribute.
    A None read as False in the built-in engines, or as True in the general one (an error),
    fails here; the accuracy of the default is the reference tests' (test_engine_vs_reference.py
    runs the default options)."""
    from pathlib import Path

    from vibroimpact.io import load_trajectory
    from vibroimpact.models.general import load_general_model

    assert vi.SolverOptions().adaptive_breakpoints is None
    model = vi.preset("paper-1dof", q=-0.01)
    for engine in ("compiled", "python"):
        default = vi.simulate(model, 40.0, engine=engine)
        on = vi.simulate(model, 40.0, engine=engine, options=ADAPTIVE)
        off = vi.simulate(model, 40.0, engine=engine, options=EXACT)
        assert np.array_equal(default.h, on.h) and not np.array_equal(default.h, off.h)
    general = load_general_model(
        Path(__file__).resolve().parents[2] / "examples" / "paper_1dof.toml"
    )
    default = vi.simulate(general, 10.0)
    off = vi.simulate(general, 10.0, options=EXACT)
    assert np.array_equal(default.h, off.h)
    for value in (None, True, False):
        tr = vi.simulate(model, 5.0, options=vi.SolverOptions(adaptive_breakpoints=value))
        back = load_trajectory(vi.save(tr, tmp_path / f"run_{value}.nc"))
        assert back.options.adaptive_breakpoints is value


@pytest.mark.parametrize("value", ["yes", 1, 0.0])
def test_adaptive_breakpoints_must_be_true_false_or_none(value):
    """Anything but True, False, None (or a numpy bool) is a ParameterError naming the option."""
    from vibroimpact.errors import ParameterError

    with pytest.raises(ParameterError, match="adaptive_breakpoints.*True, False or None"):
        vi.SolverOptions(adaptive_breakpoints=value)
    assert vi.SolverOptions(adaptive_breakpoints=np.bool_(True)).adaptive_breakpoints is True


def test_stick_and_reversal_schedule_breakpoints_so_friction_runs_reject_few_steps():
    """2-DOF paper model with friction (f = 0.05, q = -0.05, 200 s, rtol 1e-8, atol 1e-11).

    A friction element that sticks or reverses its slip makes the friction force, so y',
    jump; the delayed terms are then non-smooth at t_ev + j T. A step across such a point
    that is not a stop is rejected until it is short: its error estimate falls only as h^3
    there (~0.67 per rejection instead of 1/h^8). On the old code 1084 rejected steps for
    1081 accepted (~14 per transition); with j = 1 .. depth - 1 scheduled at each stick or
    reversal, 75 for 1081, the controller's ordinary rejections (error estimates 1.3 .. 3.3,
    three per delay). Bound: 15 % of the accepted steps. Accuracy: the impact times agree
    with a run at rtol 1e-12, atol 1e-15 to 1e-6 s (8.0e-8 measured, 5.9e-8 on the old code:
    the friction runs' impact times are limited by more than the steps, 1.3e-9 at rtol 1e-11
    either way), and both twins take the same steps to the bit.
    """
    model = vi.preset("paper-2dof", q=-0.05, f=0.05)
    opts = vi.SolverOptions(rtol=1e-8, atol=1e-11)
    tr = vi.simulate(model, 200.0, options=opts, engine="compiled")
    assert tr.status.ok and tr.info["engine"] == "compiled"
    assert any(str(ev.kind) == "slip" for ev in tr.events)
    assert tr.info["n_rejected"] <= 0.15 * tr.n_steps
    tight = vi.simulate(model, 200.0, options=vi.SolverOptions(rtol=1e-12, atol=1e-15))
    assert len(tight.impacts) == len(tr.impacts) > 10
    np.testing.assert_allclose(tr.impacts.t, tight.impacts.t, rtol=0, atol=1e-6)
    py = vi.simulate(model, 200.0, options=opts, engine="python")
    assert py.n_steps == tr.n_steps and py.info["n_rejected"] == tr.info["n_rejected"]
    np.testing.assert_array_equal(py.h, tr.h)
    np.testing.assert_array_equal(py.impacts.t, tr.impacts.t)


def test_a_breakpoint_dropped_as_reached_is_on_the_history_boundary_for_the_lookup():
    """A breakpoint b = t_k + T that next_stop drops as reached at t (its start within
    integrator.reached_tolerance(t, T) ahead of t, both twins) must be one the first stage's
    lookup at t - T (side +1) finds on the history's boundary t_k, i.e. takes the right limit
    of the jump at t_k: otherwise the step after t reads the delayed state from before the
    jump, an O(h g dy) error its error estimate sees (on the 1-DOF paper run at rtol 1e-9 with
    the windows of breakpoint_tables: 19 rejected steps after an impact 4.4e-13 s before such
    a breakpoint, and impact-time errors of 2e-10 s instead of 1e-11 s). Checked on the
    History the Python twin reads (the kernels' _segment is its twin) for t_k, T over
    1e-3 .. 1e5 with T <= 4 max(1, t_k) (a larger T loses t_k in the rounding of t_k + T - T
    itself, at no distance: a limit of the lookup's tolerance, not of next_stop's) and every
    distance from 0 to the tolerance; the tolerance taken from |t| (4e-15 max(1, |t|)) fails
    here."""
    from vibroimpact.engine.history import History
    from vibroimpact.engine.integrator import reached_tolerance

    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(3000):
        t_k = 10.0 ** rng.uniform(-3.0, 5.0)
        T = 10.0 ** rng.uniform(-3.0, 5.0)
        if T > 4.0 * max(1.0, t_k):
            continue
        b = t_k + T
        eps = reached_tolerance(b, T)
        t = b - rng.uniform(0.0, 1.0) * eps
        if not b <= t + reached_tolerance(t, T):
            continue  # next_stop keeps it: the run steps to b
        hist = History(1, t_k - 1.0, np.zeros(1))
        F = np.zeros((7, 1))
        hist.append(t_k - 1.0, t_k - (t_k - 1.0), np.zeros(1), F)  # before the jump: 0
        hist.append(t_k, 1.0, np.ones(1), F)  # after it: 1
        assert hist.evaluate(t - T, side=1)[0] == 1.0, (t_k, T, b - t)
        checked += 1
    assert checked > 1000


def test_the_general_kernels_drop_only_breakpoints_the_lookups_find_on_the_boundary():
    """The general kernel's next_stop_points (both of its twins run this source) drops a
    breakpoint b = t_k + tau_d as reached at t only where every delay's first-stage lookup at
    t - tau_d (side +1, tolerance 4e-15 max(1, |t - tau_d|), as ``History.evaluate`` and the
    kernels' ``_segment``) takes the right limit of the jump at t_k: the delay b came from
    is not known there, so the tolerance is the built-in engine's (integrator.
    reached_tolerance) taken over the smallest |t - tau_d|. Checked for two delays tau_1,
    tau_2 over 1e-3 .. 1e5 (tau <= 4 max(1, t_k), as the built-in test: a larger delay loses
    t_k in the rounding of t_k + tau - tau itself) and distances from 0 to 4e-15 max(1, |b|):
    with the tolerance taken from |t| alone (4e-15 max(1, |t|)) a breakpoint 1e-13 s ahead of
    t ~ 100 with tau ~ 99.9 is dropped and the lookup reads the state from before the jump."""
    from vibroimpact.engine import _kernels as k
    from vibroimpact.engine.history import History

    next_stop = k.next_stop_points.py_func
    rng = np.random.default_rng(12)
    no_kicks = np.zeros(0)
    checked = 0
    for _ in range(3000):
        t_k = 10.0 ** rng.uniform(-3.0, 5.0)
        tau = 10.0 ** rng.uniform(-3.0, 5.0, size=2)
        d = int(rng.integers(2))
        if tau[d] > 4.0 * max(1.0, t_k):
            continue
        b = t_k + tau[d]
        t = b - rng.uniform(0.0, 1.0) * 4e-15 * max(1.0, abs(b))
        heap = np.array([b, np.inf])
        nbh = np.ones(1, np.int64)
        next_stop(t, np.inf, heap, nbh, no_kicks, np.int64(0), tau)
        if nbh[0] == 1:
            continue  # kept: the run steps to b
        hist = History(1, t_k - 1.0, np.zeros(1))
        F = np.zeros((7, 1))
        hist.append(t_k - 1.0, t_k - (t_k - 1.0), np.zeros(1), F)  # before the jump: 0
        hist.append(t_k, 1.0, np.ones(1), F)  # after it: 1
        assert hist.evaluate(t - tau[d], side=1)[0] == 1.0, (t_k, tau, d, b - t)
        checked += 1
    assert checked > 500


def test_a_start_drops_only_breakpoints_the_first_lookup_finds_on_the_boundary():
    """history.initial_breakpoints (both twins' start from an initial history with jumps) leaves
    out a breakpoint b = t_k + T only where the first stage's lookup at t_start - T (side +1,
    tolerance 4e-15 max(1, |t_start - T|), ``History.evaluate`` and ``_kernels._segment``) takes
    the right limit of the jump at t_k, as next_stop's reached tolerance does during the run:
    otherwise the first step reads the delayed state from before the jump. Checked for t_k, T
    over 1e-3 .. 1e5 (T <= 4 max(1, t_k), as the test above: a larger T loses t_k in the
    rounding of t_k + T - T itself) and starts from 0 to 4e-15 max(1, |b|) before b; the
    tolerance taken from |t_start| alone (4e-15 max(1, |t_start|)) drops a breakpoint
    1e-12 s ahead of t_start ~ 1e3 with T ~ t_start, which the lookup at t_start - T ~ 1 misses.
    """
    from types import SimpleNamespace

    from vibroimpact.engine.history import History, initial_breakpoints

    rng = np.random.default_rng(13)
    checked = 0
    for _ in range(3000):
        t_k = 10.0 ** rng.uniform(-3.0, 5.0)
        T = 10.0 ** rng.uniform(-3.0, 5.0)
        if T > 4.0 * max(1.0, t_k):
            continue
        b = t_k + T
        t_start = b - rng.uniform(0.0, 1.0) * 4e-15 * max(1.0, abs(b))
        kept = initial_breakpoints(SimpleNamespace(jumps=(t_k,)), t_start, T, 1, True)
        if kept:
            assert kept == [b]
            continue  # the run steps to b
        hist = History(1, t_k - 1.0, np.zeros(1))
        F = np.zeros((7, 1))
        hist.append(t_k - 1.0, t_k - (t_k - 1.0), np.zeros(1), F)  # before the jump: 0
        hist.append(t_k, 1.0, np.ones(1), F)  # after it: 1
        assert hist.evaluate(t_start - T, side=1)[0] == 1.0, (t_k, T, b - t_start)
        checked += 1
    assert checked > 500
