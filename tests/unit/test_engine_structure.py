"""The engine's shared pieces: the interpolant twins, the kernels' cache guard, the codes, the
one validation of a run's arguments.

The interpolant tests demand bit equality: the Python evaluation (``history.dense_eval``) and the
kernels' numba twin perform the same operations in the same order (no FMA, no reassociation), so
any difference at all means one of them changed, which would break the engines' bit identity.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine import codes
from vibroimpact.engine import tableau as tb
from vibroimpact.engine.codes import EventKind
from vibroimpact.engine.history import dense_eval
from vibroimpact.engine.integrator import integrate
from vibroimpact.engine.options import check_run_arguments
from vibroimpact.errors import check_state_vector


def _random_steps(rng, m, dim):
    """Random dense-output steps with coefficients over many decades (both signs)."""
    y0 = rng.standard_normal((m, dim)) * 10.0 ** rng.integers(-12, 3, (m, dim))
    F = rng.standard_normal((m, tb.DENSE_POWER, dim)) * 10.0 ** rng.integers(
        -15, 1, (m, tb.DENSE_POWER, dim)
    )
    theta = rng.random(m)
    theta[:3] = (0.0, 1.0, 0.5)
    return theta, y0, F


def test_the_vectorised_interpolant_is_the_scalar_one_point_by_point():
    """dense_eval over many steps at once (Trajectory's form) gives the scalar call's bits."""
    rng = np.random.default_rng(11)
    theta, y0, F = _random_steps(rng, 400, 4)
    many = dense_eval(theta, y0, F)
    one = np.array([dense_eval(float(theta[i]), y0[i], F[i]) for i in range(theta.size)])
    np.testing.assert_array_equal(many, one)
    # many points on one step (History.evaluate_many's form)
    on_one = dense_eval(theta, y0[0], F[0])
    np.testing.assert_array_equal(on_one[5], dense_eval(float(theta[5]), y0[0], F[0]))
    # the ends: y0 at theta = 0 exactly
    np.testing.assert_array_equal(dense_eval(0.0, y0[7], F[7]), y0[7])


def test_the_kernel_interpolant_is_the_python_one_to_the_bit():
    """The numba twin (_kernels.dense_eval) against history.dense_eval on random steps."""
    k = pytest.importorskip("vibroimpact.engine._kernels")
    rng = np.random.default_rng(12)
    theta, y0, F = _random_steps(rng, 300, 6)
    out = np.empty(6)
    for i in range(theta.size):
        k.dense_eval(out, float(theta[i]), y0[i], F[i])
        np.testing.assert_array_equal(out, dense_eval(float(theta[i]), y0[i], F[i]))


def test_the_trajectory_evaluates_the_engine_interpolant():
    """Trajectory.state at step interior points is history.dense_eval of that step, bitwise."""
    traj = vi.simulate(vi.preset("paper-1dof", q=-0.01), 20.0, engine="python")
    i = np.arange(0, traj.n_steps, 7)
    theta = np.full(i.size, 0.375)
    t = traj.t0[i] + theta * traj.h[i]
    theta = (t - traj.t0[i]) / traj.h[i]
    np.testing.assert_array_equal(traj.state(t), dense_eval(theta, traj.y0[i], traj.F[i]))


def test_the_kernels_cache_key_covers_what_they_compile_in():
    """numba keys its cache on _kernels.py alone: the hash of chatter.py and codes.py written
    there must be theirs, else a change in them would leave stale kernels in the cache."""
    k = pytest.importorskip("vibroimpact.engine._kernels")
    assert set(k.DEPENDENCIES) >= {"chatter.py", "codes.py"}
    assert k.dependency_hash() == k.DEPENDENCY_HASH, (
        "chatter.py or codes.py changed: set _kernels.DEPENDENCY_HASH to "
        f"{k.dependency_hash()!r} (this also invalidates numba's cache of the kernels)"
    )


def test_the_kernels_stage_counts_are_the_tableau():
    """The kernels' hard-coded array sizes match the tableau they are given."""
    k = pytest.importorskip("vibroimpact.engine._kernels")
    assert (k._NS, k._NX, k._NP) == (tb.N_STAGES, tb.N_STAGES_EXTENDED, tb.DENSE_POWER)


def test_the_kernels_last_stage_is_the_first_same_as_last_stage_of_the_tableau():
    """The kernel's rk_step runs the last stage as stage 12 of _stages: its input y + h
    lincomb(A[12, :12], K) is y_new = y + h lincomb(B, K) to the bit only if A[12, :12] is B,
    at t + C[12] h = t + h from the left (SIDE[12] = -1), as the Python twin evaluates it."""
    assert np.array_equal(tb.A[tb.N_STAGES, : tb.N_STAGES], tb.B)
    assert tb.C[tb.N_STAGES] == 1.0 and tb.STAGE_SIDE[tb.N_STAGES] == -1


def test_event_kinds_are_one_enum_that_compares_as_strings():
    assert EventKind.CONTACT == "contact" and f"{EventKind.NEAR_GRAZING}" == "near-grazing"
    ev = vi.Event(1.0, "release", "stop 0")
    assert ev.kind is EventKind.RELEASE
    with pytest.raises(ValueError):
        vi.Event(1.0, "bounce")
    assert [codes.RECORDED_EVENTS[c] for c in (codes.EV_KICK, codes.EV_RELEASE)] == [
        "kick",
        "release",
    ]


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_both_engines_record_event_kinds(engine):
    """A plastic impact, rest, release: every recorded kind is an EventKind member."""
    pytest.importorskip("numba")
    model = vi.preset("paper-1dof", q=-0.01, R=0.0)
    traj = vi.simulate(model, 30.0, engine=engine)
    kinds = {e.kind for e in traj.events}
    assert kinds and all(isinstance(k, EventKind) for k in kinds)
    assert EventKind.CONTACT in kinds


def test_run_arguments_are_checked_once_the_same_way():
    """simulate and both engines reject a bad loop and a kick on a missing DOF alike."""
    system = vi.preset("paper-1dof").system()
    base = dict(
        x0=np.zeros(1),
        v0=np.zeros(1),
        y_hist=np.zeros(2),
        options=vi.SolverOptions(),
    )
    messages = set()
    for call in (
        lambda: vi.simulate(vi.preset("paper-1dof"), 1.0, loop="sometimes"),
        lambda: integrate(system, 1.0, loop_mode="sometimes", **base),
        lambda: check_run_arguments("sometimes"),
    ):
        with pytest.raises(vi.ParameterError, match="loop") as info:
            call()
        messages.add(str(info.value))
    assert len(messages) == 1
    kick = (vi.Kick(t=0.5, dof=1),)
    with pytest.raises(vi.ParameterError, match="kick.dof"):
        vi.simulate(vi.preset("paper-1dof"), 1.0, kicks=kick)
    with pytest.raises(vi.ParameterError, match="kick.dof"):
        integrate(system, 1.0, kicks=kick, **base)
    with pytest.raises(vi.ParameterError, match="engine"):
        check_run_arguments("on", "fast")
    with pytest.raises(vi.ParameterError, match=r"kick.t"):
        check_run_arguments("on", kicks=(vi.Kick(t=5.0),), t_start=0.0, t_end=2.0)
    mode, sup, _ = check_run_arguments("supervised", mu=1e-4)
    assert mode == "supervised" and (sup.on_threshold, sup.off_threshold) == (1e-3, 1e-4)


def test_state_vectors_are_checked_with_the_parameter_named():
    np.testing.assert_array_equal(check_state_vector("x0", None, 2), np.zeros(2))
    np.testing.assert_array_equal(check_state_vector("x0", 0.5, 1), [0.5])
    for bad in ([1.0], [1.0, np.nan], "a", [1.0, 2.0, 3.0]):
        with pytest.raises(vi.ParameterError, match="x0"):
            check_state_vector("x0", bad, 2)
