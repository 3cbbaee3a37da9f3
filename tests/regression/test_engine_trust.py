"""Engine defects of issue 14 ("Trust"), kept from coming back.

1. A long 2-DOF run started on its orbit looped for ever: a step snapped to a breakpoint 3.7e-9
   ahead was rejected (its interior stages, within the 4e-15 |t| lookup tolerance of the jump at
   the step's end, read the far side of it), shrunk, and snapped back to the same length.
2. ``traj.v(traj.impacts.t, side="right")`` returned v_minus for some impacts: a stop closer
   than the underflow limit after an impact was taken as reached without a step, so the next
   step began up to 6e-12 s after the impact, beyond the lookup tolerance.
3. A run was not a prefix of a longer run: the underflow limit (1e-14 t_end) and the largest
   step (t_end - t_start) depended on t_end.
4. Loose tolerances stalled: with the error estimate no longer limiting the step, steps over
   half a period produced interpolants that dipped into a stop the mass lay on (a touchdown
   every microsecond), and the impact bracket of a step starting on the stop returned the
   step's start (an impact of zero length that stopped the mass).
5. An unstable loop (gains 1e12) overflowed into NaN inside a returned trajectory.

Each test fails on the code before the fix (checked by running it there).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import vibroimpact as vi

ENGINES = ["compiled", "python"]

#: the run of defect 1, as a script: it must finish (a regression hangs, so it runs in a
#: subprocess with a timeout instead of hanging the gate)
_HANG = """
import vibroimpact as vi
from vibroimpact import analysis as an
m = vi.preset("paper-2dof", q=-0.05)
orbit = an.find_periodic_orbit(m)
tr = vi.simulate(m, {t_end}, t_start={t_start}, history=orbit, engine="{engine}")
print(tr.status.name, repr(tr.t_end), tr.n_steps, tr.info["n_rejected"])
"""


def _run_with_timeout(code: str, timeout: float) -> str:
    try:
        out = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code)],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"the run did not finish within {timeout} s (the hang of issue 14)")
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("engine", ENGINES)
def test_2dof_run_on_the_orbit_far_from_zero_finishes(engine):
    """The first 150 s of the issue's run, which hold the step it looped on (t = 340141.197):
    the run takes ~1 s and about 900 steps; the old code never returned (100 s timeout)."""
    code = _HANG.format(engine=engine, t_start=340000.0, t_end=340150.0)
    status, t_end, n_steps, _ = _run_with_timeout(code, 120.0).split()
    assert status == "SUCCESS"
    assert float(t_end) == 340150.0 and int(n_steps) < 2000


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
def test_long_2dof_run_on_the_orbit_finishes(engine):
    """The reproducer of issue 14 itself (400 s from t = 340000) finishes."""
    code = _HANG.format(engine=engine, t_start=340000.0, t_end=340400.0)
    status, t_end, _, _ = _run_with_timeout(code, 300.0).split()
    assert status == "SUCCESS"
    assert float(t_end) == 340400.0


@pytest.mark.parametrize("engine", ENGINES)
def test_rejected_steps_are_bounded(engine):
    """A step that can never be accepted ends the run with a status, not a loop.

    The state grows without bound (gain 1e12 on the velocity difference: an unstable loop), so
    either the step is rejected until the step size underflows or the run stops when the state
    overflows; both are failures with a message, the count of rejections is reported, and the
    trajectory holds no NaN or inf (every step kept is a finite polynomial).
    """
    model = vi.preset("paper-1dof", q=1e12)
    tr = vi.simulate(model, 20.0, engine=engine)
    assert not tr.status.ok and tr.message
    assert tr.t_end < 1.0
    assert np.all(np.isfinite(tr.F)) and np.all(np.isfinite(tr.y0))
    assert np.all(np.isfinite(tr.state(np.linspace(0.0, tr.t_end, 50))))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(
    ("preset", "gain"),
    [("paper-1dof", "p"), ("paper-1dof", "q"), ("paper-2dof", "p1"), ("paper-2dof", "q1")],
)
def test_diverging_runs_return_no_nan(engine, preset, gain):
    """Gains of 1e12 make the loop unstable: the run stops with status DIVERGED (or
    STEP_UNDERFLOW) and nothing non-finite in the trajectory (the issue found NaN inside it)."""
    tr = vi.simulate(vi.preset(preset, **{gain: 1e12}), 20.0, engine=engine)
    assert tr.status in (vi.Status.DIVERGED, vi.Status.STEP_UNDERFLOW), tr.message
    assert np.all(np.isfinite(tr.F)) and np.all(np.isfinite(tr.y0)) and np.isfinite(tr.t_end)


# --- 2. both-sided evaluation at every impact ----------------------------------------------------
def _rested_at(tr) -> np.ndarray:
    """Impacts after which the mass rests on the stop (a plastic impact, or the impact that
    ends a chatter sequence): its right limit is 0 there, not v_plus."""
    rest = np.zeros(len(tr.impacts), dtype=bool)
    starts = [e for e in tr.events if e.kind in ("contact", "chatter")]
    for ev in starts:
        # the rest begins at the last impact at or before the event (the 'chatter' event is
        # dated at the accumulation point, after that impact)
        i = np.searchsorted(tr.impacts.t, ev.t, side="right") - 1
        if i >= 0:
            rest[i] = True
    return rest


def _check_both_sides(tr) -> None:
    """Both-sided limits at every impact: the left limit is v_minus and the right one v_plus
    (0 where the mass comes to rest).

    The right limit is the next step's start state, exact; the left limit is the interpolant of
    the step before at theta = 1, which reproduces that step's end state to rounding: 1e-12 m/s
    (the velocities are ~1e-2 m/s). The failure this catches gives v_minus for v_plus, off by
    (1 + R) v_minus, far above it.
    """
    imp = tr.impacts
    if not len(imp):
        return
    side = np.array([tr.system.stops[j].side for j in imp.stop], dtype=float)
    rows = np.arange(len(imp))
    vl = tr.v(imp.t, side="left")[rows, imp.dof] * side
    vr = tr.v(imp.t, side="right")[rows, imp.dof] * side
    expect_r = np.where(_rested_at(tr), 0.0, imp.v_plus)
    bad_r = np.nonzero(np.abs(vr - expect_r) > 1e-12)[0]
    bad_l = np.nonzero(np.abs(vl - imp.v_minus) > 1e-12)[0]
    assert bad_r.size == 0, (bad_r, vr[bad_r], expect_r[bad_r], imp.v_minus[bad_r])
    assert bad_l.size == 0, (bad_l, vl[bad_l], imp.v_minus[bad_l])


@pytest.mark.parametrize("engine", ENGINES)
def test_right_limits_at_the_impacts_of_issue_14(engine):
    """The example of the issue: impacts 32 and 34 gave v_minus as their right limit."""
    model = vi.preset(
        "paper-1dof",
        R=0.36063227418420507,
        s=0.001622485463508229,
        omega_ratio=1.3263270080372012,
        q=0.09142037366352551,
        p=0.06548728354726308,
    )
    tr = vi.simulate(model, 60.0, engine=engine)
    assert tr.status.ok and len(tr.impacts) > 34
    _check_both_sides(tr)


def _random_1dof(rng: np.random.Generator):
    return vi.preset(
        "paper-1dof",
        R=float(rng.uniform(0.2, 0.9)),
        s=float(rng.uniform(2e-4, 4e-3)),
        omega_ratio=float(rng.uniform(0.7, 2.0)),
        q=float(rng.uniform(-0.12, 0.12)),
        p=float(rng.uniform(-0.1, 0.1)),
    )


def _fuzz_both_sides(n_runs: int, seed: int) -> int:
    rng = np.random.default_rng(seed)
    n_impacts = 0
    for _ in range(n_runs):
        tr = vi.simulate(_random_1dof(rng), 60.0, engine="compiled")
        _check_both_sides(tr)
        n_impacts += len(tr.impacts)
    return n_impacts


def test_both_sides_exact_at_the_impacts_of_random_runs():
    """40 random 1-DOF runs over 60 s (a fifth of the issue's 200, where 60 had a wrong
    right limit): every impact, both sides. The count guard keeps the test from passing on
    runs without impacts."""
    assert _fuzz_both_sides(40, seed=14) > 500


@pytest.mark.slow
def test_both_sides_exact_at_the_impacts_of_many_random_runs():
    """The issue's 200 random 1-DOF runs (other seeds)."""
    assert _fuzz_both_sides(200, seed=1414) > 2500


# --- 3. a run is a prefix of a longer run ---------------------------------------------------------
def _assert_prefix(short, long) -> None:
    """The steps of the short run are the long run's, bit for bit, except the last one,
    clipped at the short run's end (it starts at the same time); the impacts too."""
    n = short.n_steps - 1
    assert long.n_steps > n + 1
    np.testing.assert_array_equal(short.t0, long.t0[: n + 1])
    np.testing.assert_array_equal(short.h[:n], long.h[:n])
    np.testing.assert_array_equal(short.y0, long.y0[: n + 1])
    np.testing.assert_array_equal(short.F[:n], long.F[:n])
    assert short.h[n] <= long.h[n]
    k = len(short.impacts)
    np.testing.assert_array_equal(short.impacts.t, long.impacts.t[:k])
    np.testing.assert_array_equal(short.impacts.v_minus, long.impacts.v_minus[:k])


@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_is_a_prefix_of_a_longer_run(engine):
    """The 2-DOF system with q = -0.05 settles on its orbit, where breakpoints t_jump + j T
    crowd near the impacts: a run to t1 = 300 and one asked to go to 1e8 (cut by max_steps a
    little after t1) take the same steps up to t1. On the old code the underflow limit
    1e-14 t_end (1e-6 s for the long run) skipped stops the short run stepped to."""
    model = vi.preset("paper-2dof", q=-0.05)
    t1 = 300.0
    short = vi.simulate(model, t1, engine=engine)
    assert short.status.ok
    opts = vi.SolverOptions(max_steps=short.n_steps + 50)
    long = vi.simulate(model, 1e8, options=opts, engine=engine)
    assert long.t_end > t1
    _assert_prefix(short, long)


# --- 4. loose tolerances ----------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("tol", [dict(atol=1e-3), dict(rtol=0.99), dict(atol=1.0, rtol=0.5)])
def test_loose_tolerances_do_not_stall(engine, tol):
    """Loose tolerances give a coarse run, not a stalled one: the issue's atol = 1e-3 took 51 s
    and stopped at the step cap at t = 12.1 with the mass held at the stop.

    The oracle is the same model at the default tolerances: the loose run finishes in at most
    a few hundred steps (steps are at most a quarter period: 37 periods / 0.25 = ~150 and
    a few per impact), has the same impacts (count, and times to 1e-2 s: a loose run is coarse
    but must not lose the motion) and never puts the mass through the stop.
    """
    model = vi.preset("paper-1dof")
    ref = vi.simulate(model, 20.0, engine=engine)
    tr = vi.simulate(model, 20.0, engine=engine, **tol)
    assert tr.status.ok, tr.message
    assert tr.n_steps < 500
    assert len(tr.impacts) == len(ref.impacts)
    np.testing.assert_allclose(tr.impacts.t, ref.impacts.t, atol=1e-2)
    s = model.system().stops[0]
    assert np.all(s.side * (s.position - tr.x(tr.sample(50))[:, 0]) >= -1e-12)
