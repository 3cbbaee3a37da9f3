"""A kept run (``keep="events"``) started on a periodic orbit saves and loads (``vi.save``).

The run's initial history is then the orbit's tabulated past (an OrbitHistory), which the kept
run's file stores as a Trajectory's file does (the orbit's fields). Checked exactly: the loaded
run's impacts, events, trace and tail are the saved arrays to the bit, its history evaluates
bitwise as the saved one before the start, and a new run from the loaded history gives the
saved run's impacts to the bit (the same engine from the same start: any field of the orbit
lost or changed on the way moves them).
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.trajectory import DecimatedTrajectory


@pytest.fixture(scope="module")
def started_on_orbit():
    model = vi.preset("paper-1dof")
    orbit = an.find_periodic_orbit(model)
    return model, orbit, vi.simulate(model, 60.0, history=orbit, keep="events")


def _same_impacts(a, b) -> bool:
    return all(
        np.array_equal(getattr(a.impacts, k), getattr(b.impacts, k))
        for k in ("t", "dof", "stop", "v_minus", "v_plus")
    )


def test_a_kept_run_from_an_orbit_round_trips(started_on_orbit, tmp_path):
    model, orbit, run = started_on_orbit
    assert run.history is not None and len(run.impacts) > 10
    back = vi.load(vi.save(run, tmp_path / "kept.nc"))
    assert isinstance(back, DecimatedTrajectory)
    assert _same_impacts(back, run)
    assert back.events == run.events and back.status == run.status
    assert np.array_equal(back.sample_t, run.sample_t)
    assert np.array_equal(back.sample_y, run.sample_y)
    t = np.linspace(run.tail.t_start, run.t_end, 9)
    assert np.array_equal(back.state(t), run.state(t))
    assert back.model == model and back.info == run.info
    before = np.linspace(run.t_start - run.system.delay, run.t_start, 7)
    for side in (-1, 0, 1):
        for tb in before:
            assert np.array_equal(back.history.evaluate(tb, side), run.history.evaluate(tb, side))
    again = vi.simulate(back.model, 60.0, history=back.history.orbit, keep="events")
    assert _same_impacts(again, run)


def test_a_kept_run_without_a_history_still_loads_without_one(tmp_path):
    """The constant start: the file and the loaded run as before (history None)."""
    model = vi.preset("paper-1dof")
    run = vi.simulate(model, 30.0, keep="events")
    back = vi.load(vi.save(run, tmp_path / "kept.nc"))
    assert back.history is None and _same_impacts(back, run)


def test_a_kept_run_from_an_orbit_is_written_once_and_read_once(started_on_orbit, tmp_path):
    """One dataset written once (the history's variables joined before the write, not a file
    written, reopened and rewritten) and one file opened on load; the loaded run is the saved
    one (the round trip above). Fails on a save that writes the kept part first."""
    from unittest import mock

    from vibroimpact import io

    _, _, run = started_on_orbit
    with mock.patch.object(io, "write_netcdf", wraps=io.write_netcdf) as w:
        path = vi.save(run, tmp_path / "kept.nc")
    assert w.call_count == 1
    with mock.patch.object(io, "open_result", wraps=io.open_result) as o:
        back = vi.load(path)
    assert o.call_count == 1 and _same_impacts(back, run)
