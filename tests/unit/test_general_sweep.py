"""Sweeps over a general model's parameters (issue 12): checks, classification, resume, workers.

The points of a sweep of examples/duffing_impact_delay.toml (declared impacts) and of
examples/soft_stop.toml (no declared impact: classified by its user events) are compared with
direct simulations of the same models: the kept impacts / events are the direct run's last ones
(bitwise: the same engine with the same options), and the classification agrees with a
repetition test written here independently of the sweep's code (the window's event times
shifted by m events equal the times plus one period to 1e-6 s, m = events per period, and the
states agree to 1e-6 relative).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.errors import ParameterError
from vibroimpact.models.general import GeneralModel, load_general_model
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
from vibroimpact.sweep.general import classify_events, point_period

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SETTINGS = SweepSettings(transient_periods=60, periods_kept=8, keep=16, period="2*pi/w")
FAST = dict(settings=SETTINGS, progress=False)


@pytest.fixture(scope="module")
def duffing():
    return load_general_model(EXAMPLES / "duffing_impact_delay.toml").replace(F=0.8)


@pytest.fixture(scope="module")
def soft():
    return load_general_model(EXAMPLES / "soft_stop.toml")


# --- the checks before any point runs -------------------------------------------------------
def test_a_general_sweep_needs_its_period(duffing):
    """No period and no harmonic forcing to read it from, a bad one, or one not positive at
    some point: ParameterError naming it."""
    free = GeneralModel.from_dict(
        {"model": {"type": "general", "states": ["x", "v"], "parameters": {"k": 1.0},
                   "rhs": {"x": "v", "v": "-k*x"}},
         "initial": {"state": {"x": 1.0}}}
    )  # fmt: skip
    with pytest.raises(ParameterError, match="'period' = None .*autonomous"):
        vi.sweep(free, "k", [1.0], settings=SweepSettings(), progress=False)
    with pytest.raises(ParameterError, match="unknown name 'omega'"):
        vi.sweep(duffing, "w", [1.0], settings=SETTINGS.replace(period="2*pi/omega"))
    with pytest.raises(ParameterError, match="parameter 'w' = -1.0"):
        vi.sweep(duffing, "w", [1.0, -1.0], settings=SETTINGS, progress=False)
    with pytest.raises(ParameterError, match="'period' = -2.0"):
        SweepSettings(period=-2.0)


def test_a_general_sweep_checks_its_names_and_start(duffing):
    """Unknown parameter (the model's names listed), x0 / v0, a loop switch: ParameterError."""
    with pytest.raises(ParameterError, match="valid names are: c, k, b, F, w"):
        vi.sweep(duffing, "omega", [1.0], **FAST)
    with pytest.raises(ParameterError, match="'x0'"):
        vi.sweep(duffing, "w", [1.0], settings=SETTINGS.replace(x0=(0.1,)), progress=False)
    with pytest.raises(ParameterError, match="'loop'"):
        vi.sweep(duffing, "w", [1.0], settings=SETTINGS.replace(loop="off"), progress=False)
    with pytest.raises(ParameterError, match="general models only"):
        vi.sweep(vi.preset("paper-1dof"), "q", [0.0], settings=SETTINGS, progress=False)


def test_a_parameter_value_that_breaks_the_model_is_named_before_any_point_runs(duffing):
    """td = -1 makes the delay negative: the sweep names the value, nothing is simulated."""
    with pytest.raises(ParameterError, match=r"parameter 'td' = -1.0 .*delays.tau: must be > 0"):
        vi.sweep(duffing, "td", [0.4, -1.0], **FAST)


def test_a_point_the_engine_refuses_is_failed_with_the_reason(duffing):
    """R = 1.5 parses but does not run: that point is 'failed', its message names it."""
    ds = vi.sweep(duffing, "R", [0.8, 1.5], workers=1, **FAST)
    assert [str(c) for c in ds.classification.values] == ["period-1", "failed"]
    assert "restitution" in str(ds.message[1].values)


def test_without_a_period_the_forcing_period_is_read_from_the_equations(duffing):
    """SweepSettings() sweeps the Duffing example over w with period 2 pi / w, from its
    cos(w*t): the same points as period='2*pi/w'."""
    ws = [0.8, 1.5]
    plain = vi.sweep(duffing, "w", ws, workers=1, settings=SETTINGS.replace(period=None))
    given = vi.sweep(duffing, "w", ws, workers=1, **FAST)
    for name in ("v_minus", "phase", "n_impacts", "classification", "period_n", "min_gap"):
        xr.testing.assert_equal(plain[name], given[name])
    assert point_period(duffing.replace(w=2.0), None) == point_period(
        duffing.replace(w=2.0), "2*pi/w"
    )


def test_the_period_is_evaluated_at_each_point(duffing):
    """'2*pi/w' follows w; a number stays."""
    assert point_period(duffing.replace(w=2.0), "2*pi/w") == pytest.approx(math.pi, rel=1e-15)
    assert point_period(duffing, 3.5) == 3.5
    paper = load_general_model(EXAMPLES / "paper_1dof.toml")  # its delay T = 2*pi/w, by name
    assert point_period(paper.replace(w=2.0), "T") == point_period(paper.replace(w=2.0), "2*pi/w")


def test_classify_events_against_hand_made_sequences():
    """A period-3 pattern of two event kinds, with a drift that breaks it past tol."""
    t = np.arange(18) * 0.5  # 2 events per period 1.0
    kind = np.tile([0, 1], 9)
    y = np.column_stack([np.tile([1.0, 2.0, 3.0, 1.0, 2.0, 3.0], 3), np.ones(18)])
    assert classify_events(t, y, kind, 1.0, 4, 1e-6) == 3
    assert classify_events(t, y[:, [1]], kind, 1.0, 4, 1e-6) == 1
    drift = y.copy()
    drift[:, 1] += 1e-3 * np.arange(18)
    assert classify_events(t, drift, kind, 1.0, 4, 1e-6) == -1
    other = kind.copy()
    other[-1] = 0
    assert classify_events(t, y[:, [1]], other, 1.0, 4, 1e-6) == -1


# --- sweeps against direct simulations ------------------------------------------------------
def _direct(model, settings):
    period = point_period(model, settings.period)
    t_window = settings.transient_periods * period
    t_end = (settings.transient_periods + settings.window) * period
    return vi.simulate(model, t_end, options=DEFAULT_OPTIONS), period, t_window


def _repeats_every_period(t, y, period):
    """The independent repetition test: m events per period, shifted copies agree."""
    m = int(round(t.size * period / (t[-1] - t[0] + period)))
    if m < 1 or t.size < 2 * m:
        return False
    scale = np.max(np.abs(y), axis=0)
    return bool(
        np.all(np.abs(t[m:] - t[:-m] - period) < 1e-6)
        and np.all(np.abs(y[m:] - y[:-m]) <= 1e-6 * scale)
    )


def test_a_duffing_sweep_over_w_matches_direct_simulations(duffing):
    """w over several regimes (from two impacts per forcing period to none at F = 0.8): each
    point's kept impacts are the direct run's last ones, its impacts per period and its
    classification are what the direct run's window shows."""
    ws = [0.6, 0.8, 1.5, 2.5]
    ds = vi.sweep(duffing, "w", ws, workers=1, **FAST)
    assert len({float(v) for v in ds.n_impacts_per_period}) >= 3  # the regimes differ
    for i, w in enumerate(ws):
        traj, period, t_window = _direct(duffing.replace(w=w), SETTINGS)
        imp = traj.impacts
        sel = imp.t >= t_window
        n = int(np.sum(sel))
        assert int(ds.n_impacts[i]) == n
        kept = imp.v_minus[sel][-SETTINGS.keep :]
        assert np.array_equal(ds.v_minus[i, : kept.size].values, kept)
        phase = np.mod(2 * math.pi / period * imp.t[sel][-SETTINGS.keep :], 2 * math.pi)
        assert np.array_equal(ds.phase[i, : kept.size].values, phase)
        if n:
            periodic = _repeats_every_period(imp.t[sel], imp.v_minus[sel][:, None], period)
            assert periodic and str(ds.classification[i].values) == "period-1"
            assert np.all(ds.impact_dof[i, : kept.size].values == 0)
        else:  # the closest approach: s - max x over the window (sampled every 1e-4 s)
            assert str(ds.classification[i].values) == "no impact"
            t = np.arange(t_window, traj.t_end, 1e-4)
            gap = duffing.parameters()["s"] - np.max(traj.state(t)[:, 0])
            assert float(ds.min_gap[i]) == pytest.approx(gap, abs=1e-7)
            assert not bool(ds.grazing[i])


def test_a_soft_stop_sweep_is_classified_by_its_user_events(soft):
    """No declared impact: the kept rows are the user events (touch = 0, leave = 1), the
    classification their repetition; F = 0.05 never reaches the barrier."""
    Fs = [0.05, 0.3, 0.6]
    settings = SETTINGS.replace(transient_periods=200)  # damping c = 0.05: settled to ~1e-10
    ds = vi.sweep(soft, "F", Fs, workers=1, settings=settings, progress=False)
    assert str(ds.classification[0].values) == "no impact"
    for i, F in enumerate(Fs[1:], start=1):
        traj, period, t_window = _direct(soft.replace(F=F), settings)
        user = [e for e in traj.events if e.kind == "event" and e.t >= t_window]
        t = np.array([e.t for e in user])
        y = np.array([e.y_before for e in user])
        assert _repeats_every_period(t, y, period)
        assert str(ds.classification[i].values) == "period-1"
        assert float(ds.n_impacts_per_period[i]) == 2.0
        kinds = [0 if e.name == "touch" else 1 for e in user][-settings.keep :]
        assert ds.impact_stop[i, : len(kinds)].values.tolist() == kinds
        assert np.all(np.isnan(ds.v_minus[i].values))


def test_a_general_sweep_resumes_from_its_store_and_keeps_its_equations(duffing, tmp_path):
    """Interrupted after one point, resumed: identical to an uninterrupted run; the file's
    provenance rebuilds the model; a store of other equations is refused."""

    class Stop(Exception):
        pass

    def stop_after(k):
        return lambda done, total: (_ for _ in ()).throw(Stop()) if done >= k else None

    ws = [0.8, 1.5, 2.5]
    reference = vi.sweep(duffing, "w", ws, workers=1, **FAST)
    assert "failed" not in [str(c) for c in reference.classification.values]
    out = tmp_path / "s.nc"
    with pytest.raises(Stop):
        vi.sweep(duffing, "w", ws, workers=1, out=out, settings=SETTINGS, progress=stop_after(1))
    with pytest.raises(ParameterError):  # other equations: not the same sweep
        other = load_general_model(EXAMPLES / "duffing_impact_delay.toml").replace(b=0.6, F=0.8)
        vi.sweep(other, "w", ws, workers=1, out=out, **FAST)
    ds = vi.sweep(duffing, "w", ws, workers=1, out=out, **FAST)
    xr.testing.assert_identical(ds, reference)
    from vibroimpact.serialize import rebuild_model

    assert rebuild_model(vi.load(out).attrs) == duffing


@pytest.mark.slow  # two worker processes, each compiling the model's functions (or its cache)
def test_a_general_sweep_gives_the_same_dataset_on_two_processes(duffing):
    """Local processes give the in-process dataset (each point's result depends on it only)."""
    ws = [0.8, 1.5, 2.5]
    xr.testing.assert_identical(
        vi.sweep(duffing, "w", ws, workers=2, **FAST), vi.sweep(duffing, "w", ws, workers=1, **FAST)
    )


@pytest.mark.slow  # a cluster of two worker processes: ~10 s to start
def test_a_general_sweep_gives_the_same_dataset_on_dask(duffing):
    """A Dask cluster of two worker processes gives the in-process dataset."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = distributed.Client(cluster, set_as_default=False)
    try:
        ws = [0.8, 1.5]
        xr.testing.assert_identical(
            vi.sweep(duffing, "w", ws, scheduler=client, **FAST),
            vi.sweep(duffing, "w", ws, workers=1, **FAST),
        )
    finally:
        client.close()
        cluster.close()


def test_a_general_sweep2d_is_the_1d_sweeps_side_by_side(duffing):
    """sweep2d over (w, F): each row is the 1-D sweep over F at that w (same points)."""
    ws, Fs = [0.8, 1.5], [0.4, 0.8]
    ds2 = vi.sweep2d(duffing, "w", ws, "F", Fs, workers=1, **FAST)
    assert ds2.classification.shape == (2, 2)
    for i, w in enumerate(ws):
        row = vi.sweep(duffing.replace(w=w), "F", Fs, workers=1, **FAST)
        for name in ("v_minus", "phase", "n_impacts", "period_n", "min_gap"):
            assert np.array_equal(ds2[name][i].values, row[name].values, equal_nan=True), name
