"""The sweep's fast summary (vibroimpact.sweep.summary) against the analysis functions.

The sweep computes each point's settling time, closest approach, grazing verdict and sampled
states with :mod:`vibroimpact.sweep.summary` instead of :func:`vibroimpact.settling_time`,
:func:`vibroimpact.analysis.closest_approach`, :func:`vibroimpact.analysis.find_grazing` and
:meth:`vibroimpact.Trajectory.state`; it claims the same numbers to the last bit (the same
operations in the same order), so every comparison here is exact equality, on runs of every
kind the sweep meets: period-1 and period-n motion, chatter and rest on the stop, near-grazing
flights, the 2-DOF model, a run started on a periodic orbit (a tabulated history), general
models with declared impacts, with user events only, and with a history given by expressions.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import closest_approach, find_grazing
from vibroimpact.models.general import GeneralModel, load_general_model
from vibroimpact.sweep import DEFAULT_OPTIONS, summary

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _builtin(name, periods, x0=None, **params):
    model = vi.preset(name, **params)
    period = model.system().period
    traj = vi.simulate(model, periods * period, x0=x0, options=DEFAULT_OPTIONS)
    return traj, model.mu, None, (periods - 16) * period


def _on_orbit():
    """The paper's 1-DOF run started on its periodic orbit, disturbed (a tabulated history)."""
    model = vi.preset("paper-1dof")
    orbit = vi.analysis.find_periodic_orbit(model)
    t0 = orbit.t[0] + 2 * orbit.period
    traj = vi.simulate(
        model,
        t0 + 30 * orbit.period,
        t_start=t0,
        history=orbit,
        x0=[model.s],
        v0=[orbit.y_plus[0][1] + 1e-4],
        options=DEFAULT_OPTIONS,
    )
    assert traj.history is not None
    return traj, 1e-9, None, t0 + 10 * orbit.period


def _near_graze():
    """A free flight under gravity whose apex stays 1e-10 m short of the stop (within the
    run's tolerance 5e-10 m at the stop: a near-grazing flight for find_grazing)."""
    sysm = vi.LinearSystem(
        M=[[1.0]], C=[[0.0]], K=[[0.0]], f_cos=[-1.0], f_sin=[0.0], omega=1e-12,
        stops=(vi.Stop(0, 0.5, 1, 0.8),),
    )  # fmt: skip
    traj = vi.simulate(sysm, 1.5, v0=[math.sqrt(1.0 - 2e-10)], options=DEFAULT_OPTIONS)
    return traj, 1e-6, 0.5, 0.0


def _general(path, periods, mu, edit=None, **params):
    if edit is None:
        model = load_general_model(EXAMPLES / path).replace(**params)
    else:
        data = tomllib.loads((EXAMPLES / path).read_text())
        edit(data)
        model = GeneralModel.from_dict(data).replace(**params)
    period = 2 * math.pi / model.parameters()["w"]
    traj = vi.simulate(model, periods * period, options=DEFAULT_OPTIONS)
    return traj, mu, period, (periods - 8) * period


def _swinging_history(data):
    data["initial"]["history"] = {"x": "0.2*sin(t)", "v": "0.2*cos(t)"}


RUNS = {
    "1dof period-1": lambda: _builtin("paper-1dof", 120),
    "1dof low omega": lambda: _builtin("paper-1dof", 120, omega_ratio=0.5),
    "1dof grazing range": lambda: _builtin("paper-1dof", 120, omega_ratio=0.83),
    "1dof chatter": lambda: _builtin("paper-1dof", 60, x0=[-0.002], s=-0.0015),
    "1dof rest on the stop": lambda: _builtin("paper-1dof", 60, x0=[-0.002], s=-0.002),
    "1dof with the loop": lambda: _builtin("paper-1dof", 80, q=-0.01),
    "free flight, near graze": _near_graze,
    "2dof": lambda: _builtin("paper-2dof", 60),
    "2dof other omega": lambda: _builtin("paper-2dof", 60, omega=1.1),
    "1dof on its orbit": _on_orbit,
    "duffing": lambda: _general("duffing_impact_delay.toml", 40, 1e-6, F=0.8),
    "duffing swinging history": lambda: _general(
        "duffing_impact_delay.toml", 40, 1e-3, _swinging_history
    ),
    "soft stop": lambda: _general("soft_stop.toml", 40, 1e-3),
}


@pytest.fixture(scope="module", params=sorted(RUNS))
def run(request):
    return RUNS[request.param]()


def test_the_settling_time_is_vi_settling_time(run):
    """Every per-column time (or None) and the names are vi.settling_time's, exactly."""
    traj, mu, period, _ = run
    want = vi.settling_time(traj, mu, period=period)
    got = summary.settling_time(traj, mu, period=period)
    assert got.per_dof == want.per_dof and got.names == want.names and got.mu == want.mu


def test_the_closeness_is_closest_approach_and_find_grazing(run):
    """min_gap is closest_approach's gap (NaN for None), grazing find_grazing's verdict."""
    traj, _, _, t_window = run
    for t_from in (t_window, traj.t_start):
        approach = closest_approach(traj, t_from=t_from)
        gap, grazing = summary.closeness(traj, t_from)
        if approach is None:
            assert math.isnan(gap)
        else:
            assert gap == approach.gap
        assert grazing == bool(find_grazing(traj, t_from=t_from))


def test_the_sampled_states_are_trajectory_state(run):
    """On a grid through the history, every step boundary, times just before the boundaries
    (inside and outside Trajectory.state's 4e-15 relative snap to the next step) and the end:
    Trajectory.state's."""
    traj, _, _, _ = run
    t0 = traj.t0[traj.t0 != 0.0]
    near = [np.nextafter(t0, -np.inf), t0 - 2e-15 * np.abs(t0), t0 - 1e-14 * np.abs(t0)]
    grid = np.linspace(traj.t_start - 3.0, traj.t_end, 4001)
    t = np.concatenate([grid, traj.t0, *near, [traj.t_end]])
    cols = list(range(traj.y0.shape[1]))
    assert np.array_equal(summary.states(traj, t, cols), traj.state(t)[:, cols])
    assert np.array_equal(summary.states(traj, t[::-1], cols[::-1]), traj.state(t[::-1])[:, ::-1])


def test_amplitude_and_speed_are_the_extremes_of_the_sampled_states(run):
    """Peak-to-peak positions and the largest speed over the window's samples and step starts,
    with the impacts' v_minus: numpy's max / min of Trajectory.state's values, exactly."""
    traj, _, _, t_window = run
    n = traj.y0.shape[1] // 2
    xcols, vcols = list(range(n)), list(range(n, 2 * n))
    t = np.linspace(t_window, traj.t_end, 2049)
    vm = traj.impacts.v_minus[traj.impacts.t >= t_window]
    y = np.vstack([traj.state(t), traj.y0[traj.t0 >= t_window]])
    x = y[:, xcols]
    want = (
        float(np.max(np.max(x, axis=0) - np.min(x, axis=0))),
        float(max(np.max(np.abs(y[:, vcols])), np.max(vm, initial=0.0))),
    )
    assert summary.amplitude_and_speed(traj, t, xcols, vcols, t_window, vm) == want


def test_the_runs_cover_what_the_summary_distinguishes():
    """Not vacuous: among the runs some settle and some do not, some have a closest approach,
    some graze by a slow impact and some by a near-grazing flight, some rest on a stop, and
    some start from a history that is not constant."""
    kinds = set()
    for make in RUNS.values():
        traj, mu, period, t_window = make()
        st = vi.settling_time(traj, mu, period=period).per_dof
        kinds |= {"settled" if v is not None else "not settled" for v in st}
        if closest_approach(traj, t_from=t_window) is not None:
            kinds.add("approach")
        kinds |= {str(e.kind) for e in find_grazing(traj, t_from=traj.t_start)}
        kinds |= {"rest" for e in traj.events if e.kind == "contact"}
        kinds |= {"history"} if traj.history is not None else set()
    want = {"settled", "not settled", "approach", "grazing", "near-grazing", "rest", "history"}
    assert want <= kinds


def test_settling_root_is_scipy_brentq_on_many_brackets():
    """sweep._kernels.settling_root (scipy's brentq iteration in numba) against
    scipy.optimize.brentq itself on |x(t) - x(t - T)| - mu over 400 brackets of a 1-DOF run
    whose transient crosses mu many times (brackets one to three settling samples wide, all
    over the run, mu between the signal's extremes): the same root to the bit, and a sign
    error exactly where brentq raises one."""
    from scipy.optimize import brentq

    from vibroimpact.sweep import _kernels as k

    model = vi.preset("paper-1dof")
    traj = vi.simulate(model, 60 * model.system().period, options=DEFAULT_OPTIONS)
    T = traj.T
    rng = np.random.default_rng(15)
    t_lo = traj.t0[np.searchsorted(traj.t0, traj.t_start + T + 1.0)]
    roots = errors = 0
    for _ in range(400):
        a = rng.uniform(t_lo, traj.t_end - 1.0)
        b = a + rng.uniform(1.0, 3.0) * float(np.median(traj.h)) / 8
        x = traj.state(np.array([a, b, a - T, b - T]))[:, 0]
        d = np.abs(x[:2] - x[2:])
        mu = float(rng.uniform(min(d), max(d))) if rng.random() < 0.8 else float(max(d)) * 2

        def g(tt, mu=mu):
            ok, v = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, 0, tt)
            ok2, w = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, 0, tt - T)
            assert ok and ok2
            return float(abs(v - w) - mu)

        status, got = k.settling_root(
            traj.t0, traj.h, traj.y0, traj.F, 0, T, mu, a, b, 1e-12, 4 * np.finfo(float).eps, 100
        )
        try:
            want = brentq(g, a, b, xtol=1e-12)
        except ValueError:
            assert status == 1
            errors += 1
        else:
            assert status == 0 and got == want
            roots += 1
    assert roots > 100 and errors > 20  # both outcomes covered


def test_settling_root_keeps_scipy_brentq_guards():
    """settling_root against scipy.optimize.brentq where brentq stops early: with maxiter
    1..6 on 60 brackets of a 1-DOF run, status 3 exactly where brentq raises RuntimeError (not
    converged), else the same root to the bit; a bracket without a sign change is status 1
    where brentq raises ValueError; an endpoint root (the signal minus its own value there)
    is returned as brentq returns it."""
    from scipy.optimize import brentq

    from vibroimpact.sweep import _kernels as k

    model = vi.preset("paper-1dof")
    traj = vi.simulate(model, 60 * model.system().period, options=DEFAULT_OPTIONS)
    T = traj.T
    rng = np.random.default_rng(7)
    t_lo = traj.t0[np.searchsorted(traj.t0, traj.t_start + T + 1.0)]
    eps4 = 4 * np.finfo(float).eps

    def signal(tt):
        ok, v = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, 0, tt)
        ok2, w = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, 0, tt - T)
        assert ok and ok2
        return abs(v - w)

    def root(mu, a, b, maxiter):
        return k.settling_root(
            traj.t0, traj.h, traj.y0, traj.F, 0, T, mu, a, b, 1e-12, eps4, maxiter
        )

    outcomes = set()
    for _ in range(60):
        a = rng.uniform(t_lo, traj.t_end - 1.0)
        b = a + rng.uniform(1.0, 3.0) * float(np.median(traj.h)) / 8
        mu = float(rng.uniform(min(signal(a), signal(b)), max(signal(a), signal(b))))
        for maxiter in range(1, 7):
            status, got = root(mu, a, b, maxiter)
            try:
                want = brentq(lambda tt, mu=mu: signal(tt) - mu, a, b, xtol=1e-12, maxiter=maxiter)
            except RuntimeError:
                assert status == 3
                outcomes.add("not converged")
            else:
                assert status == 0 and got == want
                outcomes.add("converged")
        mu_out = 2 * max(signal(a), signal(b))
        with pytest.raises(ValueError):
            brentq(lambda tt, mu=mu_out: signal(tt) - mu, a, b, xtol=1e-12)
        assert root(mu_out, a, b, 100)[0] == 1
        assert (
            root(signal(a), a, b, 100)
            == (0, a)
            == (0, brentq(lambda tt, a=a: signal(tt) - signal(a), a, b))
        )
    assert outcomes == {"converged", "not converged"}


def test_settling_root_inlines_the_engine_brent_iteration_it_hashes():
    """The engine's brent_iteration (inlined into settling_root, cached by numba with this
    module's file only) has the source sweep._kernels.BRENT_SOURCE_HASH records: a change
    there must touch sweep/_kernels.py, so numba recompiles settling_root."""
    from vibroimpact.sweep import _kernels as k

    assert k.brent_source_hash() == k.BRENT_SOURCE_HASH
