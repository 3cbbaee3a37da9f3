"""Long runs kept as impacts, events and a decimated trace (``simulate(..., keep=...)``).

The reference of every comparison is the same run with the full dense record (``keep='all'``,
one continuous run). The segmented run restarts each segment exactly from the engine's state
(see :mod:`vibroimpact.engine.longrun`), so the comparisons are bitwise: any missing
breakpoint, a wrong first step, a history window one step short or a sample taken from the
wrong step changes the steps after it, and with them every later impact time at the level of
the tolerance (1e-10), which exact equality sees. A restart at the step length the run
*proposed* instead of the one it went on with failed these tests (step underflow at the
second restart of the 1-DOF run).
"""

from __future__ import annotations

import dataclasses
import tracemalloc

import numpy as np
import pytest

import vibroimpact as vi
from tolerances import STATE_X
from vibroimpact.engine.longrun import KeepEvents, load_kept, save_kept
from vibroimpact.errors import ParameterError
from vibroimpact.trajectory import DecimatedTrajectory

CASES = {
    # name: (model, t_end, segment, keyword arguments of simulate)
    "1dof": (lambda: vi.preset("paper-1dof", q=-0.01), 600.0, 100.0, {}),
    "2dof": (lambda: vi.preset("paper-2dof"), 3000.0, 400.0, {}),
    # the stop below the equilibrium: chatter, resting on the stop and release every period
    "chatter": (lambda: vi.preset("paper-1dof", s=-0.001), 400.0, 150.0, {"x0": -0.002}),
    # settled into chatter: a chatter event, rest and release in every period, no period
    # without them (a restart needs an impact between a release and the next sequence's end)
    "chatter-settled": (
        lambda: vi.preset("paper-1dof", s=-0.001),
        2000.0,
        300.0,
        {"x0": -0.002},
    ),
    "kick": (
        lambda: vi.preset("paper-1dof", q=-0.01),
        600.0,
        100.0,
        {"kicks": [vi.Kick(200.0, 0, 0.005)]},
    ),
    "loop-off": (lambda: vi.preset("paper-1dof"), 600.0, 100.0, {"loop": "off"}),
    # loose tolerances, two breakpoints per jump, a late start away from rest
    "options": (
        lambda: vi.preset("paper-1dof", q=-0.01),
        3000.0,
        100.0,
        {
            "options": vi.SolverOptions(rtol=1e-6, atol=1e-9, breakpoint_depth=2),
            "t_start": 57.3,
            "x0": -0.001,
        },
    ),
    # plastic impacts: the mass rests on the stop after every impact, released every period
    "plastic": (lambda: vi.preset("paper-1dof", s=-0.001, R=0.0), 1500.0, 200.0, {"x0": -0.002}),
    # The cases above run the default options, adaptive breakpoints: each impact's windows
    # (depth and widths from its jump) carried across the restart, the restarting impact's own
    # scheduled at its start. These run every breakpoint at full depth, exactly.
    "1dof-exact": (
        lambda: vi.preset("paper-1dof", q=-0.01),
        600.0,
        100.0,
        {"options": vi.SolverOptions(adaptive_breakpoints=False)},
    ),
    "2dof-exact": (
        lambda: vi.preset("paper-2dof"),
        3000.0,
        400.0,
        {"options": vi.SolverOptions(adaptive_breakpoints=False)},
    ),
    "chatter-exact": (
        lambda: vi.preset("paper-1dof", s=-0.001),
        400.0,
        150.0,
        {"x0": -0.002, "options": vi.SolverOptions(adaptive_breakpoints=False)},
    ),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def pair(request):
    """(continuous run, segmented run) of one case."""
    make, t_end, segment, kw = CASES[request.param]
    model = make()
    full = vi.simulate(model, t_end=t_end, **kw)
    kept = vi.simulate(model, t_end=t_end, keep=KeepEvents(segment=segment), **kw)
    return full, kept


def _same_impacts(a, b) -> bool:
    return all(
        np.array_equal(getattr(a.impacts, f), getattr(b.impacts, f))
        for f in ("t", "dof", "stop", "v_minus", "v_plus")
    )


def test_segmented_run_has_the_continuous_runs_impacts_to_the_bit(pair):
    """Impacts, events, regimes, status and step count equal the continuous run's exactly.

    Each case runs in at least three segments; every restart's overlap repeated the previous
    segment to the bit (``restart_mismatches`` empty) and none fell back to an inexact one.
    """
    full, kept = pair
    assert isinstance(kept, DecimatedTrajectory)
    assert kept.info["segments"] >= 3
    assert kept.info["restart_mismatches"] == []
    assert kept.info["inexact_restarts"] == []
    assert len(full.impacts) > 10
    assert _same_impacts(full, kept)
    assert kept.events == full.events
    assert kept.regimes() == full.regimes()
    assert kept.status == full.status and kept.t_end == full.t_end
    assert kept.n_steps == full.n_steps
    assert np.array_equal(kept.loop_intervals, full.loop_intervals)


def test_decimated_trace_is_the_full_runs_state_at_the_sample_times(pair):
    """sample_y equals Trajectory.state(sample_t) of the continuous run, to the bit.

    The samples are taken from each segment's steps with its past in front, which are the
    continuous run's steps; a sample read from the wrong step near a boundary differs by the
    interpolation error (~1e-12), which exact equality sees.
    """
    full, kept = pair
    dt = kept.sample_dt
    assert kept.sample_t.size == int(np.floor((full.t_end - full.t_start) / dt)) + 1
    assert np.array_equal(kept.sample_t, full.t_start + dt * np.arange(kept.sample_t.size))
    assert np.array_equal(kept.sample_y, full.state(kept.sample_t))
    assert np.array_equal(kept.state(kept.sample_t[5:9]), full.state(kept.sample_t[5:9]))


def test_tail_keeps_both_limits_at_the_last_impacts(pair):
    """The last delay is dense: both one-sided limits at its impacts, as in the full run."""
    full, kept = pair
    t_imp = full.impacts.t[full.impacts.t >= full.t_end - full.T]
    if t_imp.size == 0:
        pytest.skip("no impact in the last delay of this case")
    for side in ("left", "right"):
        assert np.array_equal(kept.state(t_imp, side), full.state(t_imp, side))
    tt = np.linspace(full.t_end - full.T, full.t_end, 7)
    assert np.array_equal(kept.state(tt), full.state(tt))


def test_settling_time_is_the_full_runs(pair):
    """settling_time() equals vi.settling_time of the continuous run, to the bit."""
    full, kept = pair
    if getattr(full.model, "mu", None) is None:
        pytest.skip("no mu")
    assert kept.settling_time().per_dof == vi.settling_time(full).per_dof
    assert kept.settling_time().mu == full.model.mu


def test_the_overlap_check_sees_a_restart_without_its_pending_breakpoints(monkeypatch):
    """A restart whose history forgets the jumps (their breakpoints) is flagged, not hidden.

    Without the breakpoints t_j + j T still pending at the boundary, the steps after it are
    no longer the continuous run's: the overlap check lists those boundaries and the impacts
    differ from the continuous run's (so the bitwise tests above would fail too).
    """
    from vibroimpact.engine import longrun

    init = longrun.SegmentHistory.__init__

    def forgetful(self, t0, h, y0, F, jumps, y_hist, *scheduled):
        init(self, t0, h, y0, F, (), y_hist)

    monkeypatch.setattr(longrun.SegmentHistory, "__init__", forgetful)
    model = vi.preset("paper-1dof", q=-0.01)
    kept = vi.simulate(model, t_end=600.0, keep=KeepEvents(segment=100.0))
    full = vi.simulate(model, t_end=600.0)
    assert kept.info["restart_mismatches"]
    assert not _same_impacts(full, kept)


@pytest.mark.parametrize("forget", ["start", "widths"])
def test_the_overlap_check_sees_a_restart_without_its_adaptive_windows(monkeypatch, forget):
    """With adaptive breakpoints, a restart that schedules exact breakpoints is flagged.

    ``start``: the restarting impact's breakpoints at full depth and zero width (what the
    start of a run schedules), ``widths``: the pending windows of the earlier impacts at zero
    width (their centres). Either changes the steps after the boundary on the 1-DOF paper run
    (measured: 3 of 7 restarts), so the overlap check lists boundaries and the impacts differ:
    the windows carried by SegmentHistory are what makes the adaptive cases above exact.
    """
    from vibroimpact.engine import longrun

    init = longrun.SegmentHistory.__init__

    def exact(self, t0, h, y0, F, jumps, y_hist, windows=(), start_jump=np.inf):
        if forget == "start":
            start_jump = np.inf
        else:
            windows = [(0.5 * (e + s), 0.5 * (e + s)) for e, s in windows]
        init(self, t0, h, y0, F, jumps, y_hist, windows, start_jump)

    monkeypatch.setattr(longrun.SegmentHistory, "__init__", exact)
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(adaptive_breakpoints=True)
    kept = vi.simulate(model, t_end=600.0, keep=KeepEvents(segment=100.0), options=opts)
    full = vi.simulate(model, t_end=600.0, options=opts)
    assert kept.info["restart_mismatches"]
    assert not _same_impacts(full, kept)


def test_python_engine_segmented_exact_equals_the_compiled_continuous_run():
    """With every breakpoint exact (adaptive_breakpoints=False), as with the default below."""
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(adaptive_breakpoints=False)
    full = vi.simulate(model, t_end=200.0, engine="compiled", options=opts)
    kept = vi.simulate(
        model, t_end=200.0, engine="python", keep=KeepEvents(segment=90.0), options=opts
    )
    assert kept.info["engine"] == "python" and kept.info["segments"] >= 2
    assert kept.info["restart_mismatches"] == []
    assert _same_impacts(full, kept)


def test_settling_off_and_no_mu():
    """KeepEvents(settling=False), or a bare LinearSystem: no settling time, a clear error."""
    model = vi.preset("paper-1dof", q=-0.01)
    kept = vi.simulate(model, t_end=200.0, keep=KeepEvents(segment=100.0, settling=False))
    bare = vi.simulate(model.system(), t_end=200.0, keep=KeepEvents(segment=100.0))
    for run in (kept, bare):
        assert run.settling is None
        with pytest.raises(ValueError, match="computed no settling time"):
            run.settling_time()
    with pytest.raises(ParameterError, match="'settling'"):
        KeepEvents(settling=1)  # type: ignore[arg-type]


def test_max_steps_ends_the_kept_run_where_it_ends_the_continuous_one():
    """max_steps counts the whole run's accepted steps: the same end, impacts and message."""
    model = vi.preset("paper-1dof", q=-0.01)
    opts = vi.SolverOptions(max_steps=3000)
    full = vi.simulate(model, t_end=600.0, options=opts)
    kept = vi.simulate(model, t_end=600.0, options=opts, keep=KeepEvents(segment=100.0))
    assert full.status is vi.Status.MAX_STEPS and kept.info["segments"] >= 3
    assert (kept.status, kept.t_end, kept.message) == (full.status, full.t_end, full.message)
    assert kept.n_steps == full.n_steps == 3000
    assert _same_impacts(full, kept)
    assert np.array_equal(kept.sample_y, full.state(kept.sample_t))


def test_state_outside_what_was_kept_is_a_clear_error():
    """Between samples, or as a left limit at a sample, before the tail: a ValueError."""
    model = vi.preset("paper-1dof", q=-0.01)
    kept = vi.simulate(model, t_end=300.0, keep=KeepEvents(segment=100.0))
    with pytest.raises(ValueError, match="was not kept.*keep='all'"):
        kept.state(kept.sample_t[3] + 1e-3)
    with pytest.raises(ValueError, match="was not kept"):
        kept.state(kept.sample_t[3], side="left")
    with pytest.raises(AttributeError, match="keep='all'"):
        _ = kept.t0
    with pytest.raises(ValueError, match="mu = 1e-06"):
        kept.settling_time(mu=1e-3)
    with pytest.raises(ValueError, match="after the end"):
        kept.state(301.0)
    with pytest.raises(ValueError, match="run.tail.plot"):
        kept.plot("time")
    with pytest.raises(AttributeError, match="grazing.*keep='all'"):
        kept.grazing()


def test_python_engine_segmented_equals_the_compiled_continuous_run():
    """The Python twin runs segments the same way: impacts equal the compiled continuous run's.

    Both twins are bitwise identical on a continuous run, so a difference here is the
    segmented run's (the Python twin reads the past through SegmentHistory.evaluate, the
    kernels from the prepended table).
    """
    model = vi.preset("paper-1dof", q=-0.01)
    full = vi.simulate(model, t_end=200.0, engine="compiled")
    kept = vi.simulate(model, t_end=200.0, engine="python", keep=KeepEvents(segment=90.0))
    assert kept.info["engine"] == "python" and kept.info["segments"] >= 2
    assert kept.info["restart_mismatches"] == []
    assert _same_impacts(full, kept)
    assert np.array_equal(kept.sample_y, full.state(kept.sample_t))


def test_a_run_started_on_a_periodic_orbit_segments_exactly():
    """From a tabulated orbit history: its jumps' breakpoints reach the later segments too."""
    from vibroimpact import analysis as an

    model = vi.preset("paper-1dof", q=-0.01)
    orbit = an.find_periodic_orbit(model)
    full = vi.simulate(model, t_end=400.0, history=orbit, t_start=3.0)
    kept = vi.simulate(
        model, t_end=400.0, history=orbit, t_start=3.0, keep=KeepEvents(segment=100.0)
    )
    assert kept.info["segments"] >= 4
    assert _same_impacts(full, kept)
    assert np.array_equal(kept.sample_y, full.state(kept.sample_t))


def test_without_impacts_the_restart_is_within_the_tolerance():
    """No impact to restart at: after 16 segment lengths an ordinary step boundary is used.

    The engine then schedules breakpoints at the restart that the continuous run does not
    have, so the steps differ and the run is not bitwise the same (``inexact_restarts`` and
    ``restart_mismatches`` say where); both are within the method's error of the exact
    solution, whose free flight of a damped linear oscillator keeps them within
    ``STATE_X * rtol`` (tests/tolerances.py) of each other.
    """
    model = vi.preset("paper-1dof", q=-0.01, s=1.0)  # the stop out of reach
    full = vi.simulate(model, t_end=2000.0)
    kept = vi.simulate(model, t_end=2000.0, keep=KeepEvents(segment=100.0))
    assert len(full.impacts) == 0 and len(kept.impacts) == 0
    assert kept.info["inexact_restarts"]
    assert set(kept.info["restart_mismatches"]) <= set(kept.info["inexact_restarts"])
    err = np.abs(kept.sample_y - full.state(kept.sample_t)).max()
    assert 0.0 < err < STATE_X * full.options.rtol


def _peak(model, t_end, **kw) -> int:
    tracemalloc.start()
    try:
        run = vi.simulate(model, t_end=t_end, **kw)
        assert run.status.ok
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_of_a_kept_run_is_bounded():
    """tracemalloc peak of a 10x longer run: ~10x with the full record, bounded when kept.

    tracemalloc sees the kernels' arrays too (numba's allocations go through Python's
    allocator). The full record is linear in t_end (144 B a step), so its peak grows ~10x; the
    kept run's is one segment's record plus the impacts and a trace at one sample a period,
    which grow by ~35 kB over the 10x (measured ratio ~1.1): below 2x, while a kept run that
    held every segment's record would grow ~10x like the full one.
    """
    model = vi.preset("paper-1dof", q=-0.01)
    vi.simulate(model, t_end=10.0)  # the kernels loaded before measuring
    keep = KeepEvents(segment=100.0, sample_dt=model.system().period)
    short, long = _peak(model, 300.0, keep=keep), _peak(model, 3000.0, keep=keep)
    assert long < 2.0 * short
    full_short, full_long = _peak(model, 300.0), _peak(model, 3000.0)
    assert full_long > 6.0 * full_short
    assert long < full_long / 3.0


def test_kept_run_file_round_trip(tmp_path):
    """save_kept writes what was kept; load_kept reads the same arrays back, to the bit."""
    model = vi.preset("paper-1dof", q=-0.01)
    kept = vi.simulate(model, t_end=300.0, keep=KeepEvents(segment=100.0))
    back = load_kept(save_kept(kept, tmp_path / "run.nc"))
    assert isinstance(back, DecimatedTrajectory)
    assert _same_impacts(kept, back)
    assert back.events == kept.events and back.status == kept.status
    assert np.array_equal(back.sample_t, kept.sample_t)
    assert np.array_equal(back.sample_y, kept.sample_y)
    t = np.linspace(kept.tail.t_start, kept.t_end, 9)
    assert np.array_equal(back.state(t), kept.state(t))
    assert back.settling_time().per_dof == kept.settling_time().per_dof
    assert back.model == model and back.info == kept.info


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"sample_dt": 0.0}, "sample_dt"),
        ({"sample_dt": -0.1}, "sample_dt"),
        ({"sample_dt": float("nan")}, "sample_dt"),
        ({"segment": 0.0}, "segment"),
        ({"mu": -1.0}, "mu"),
    ],
)
def test_bad_keep_options_are_parameter_errors(kw, name):
    """Each names its parameter, the value and the valid range."""
    with pytest.raises(ParameterError, match=f"'{name}'.*> 0") as info:
        KeepEvents(**kw)
    assert info.value.name == name


def test_cases_that_cannot_be_segmented_are_refused():
    """keep='events' with friction, a supervised loop, a general model, a bad keep value."""
    model = vi.preset("paper-1dof", q=-0.01)
    with pytest.raises(ParameterError, match="'keep'.*supervised loop.*keep='all'"):
        vi.simulate(model, t_end=100.0, keep="events", loop="supervised")
    with pytest.raises(ParameterError, match="'keep'.*friction.*keep='all'"):
        vi.simulate(vi.preset("paper-2dof", f=0.05), t_end=100.0, keep="events")
    with pytest.raises(ParameterError, match="'keep' = 'dense'.*'all'.*'events'"):
        vi.simulate(model, t_end=100.0, keep="dense")
    with pytest.raises(ParameterError, match="'segment' = 50.0.*>= 89.7"):
        vi.simulate(model, t_end=100.0, keep=KeepEvents(segment=50.0))
    from vibroimpact.models.general import load_general_model

    general = load_general_model("examples/soft_stop.toml")
    with pytest.raises(ParameterError, match="'keep'.*general model"):
        vi.simulate(general, t_end=10.0, keep="events")


def test_keep_all_is_the_default_and_unchanged():
    """keep='all' returns the Trajectory simulate always returned (the same steps)."""
    model = vi.preset("paper-1dof", q=-0.01)
    a = vi.simulate(model, t_end=50.0)
    b = vi.simulate(model, t_end=50.0, keep="all")
    assert type(a) is type(b) is vi.Trajectory
    assert np.array_equal(a.t0, b.t0) and np.array_equal(a.F, b.F)
    assert dataclasses.replace(b, info=a.info).info == a.info
