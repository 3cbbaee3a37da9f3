"""Models of compiled functions (``from_functions(..., method="numba")``) pickle by reference.

A sweep sends each point's model to its worker processes by pickling it; a model of compiled
functions pickles as its right-hand side functions (by module and name) and the traced text of
the rest, and is rebuilt from them. The checks are exact: the rebuilt model is compiled by numba
from the same functions, so its run is the original's bit for bit (any part of the model lost
or changed on the way, a parameter, a delay, an event, a mode's function, the history, moves
the run's steps). A function that cannot be found by reference (a lambda, a closure) cannot
go: pickling says so, naming it.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import vibroimpact as vi
from numba_models import soft_stop, soft_stop_if
from vibroimpact.models.functions import FunctionModelError
from vibroimpact.models.general import GeneralModel
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
from vibroimpact.sweep.backends import run_inprocess, run_processes

SETTINGS = SweepSettings(transient_periods=20, periods_kept=4, keep=8, period="2*pi/w")


def _same_run(a, b) -> None:
    """Bitwise: the steps, the dense output, the events."""
    for name in ("t0", "h", "y0", "F"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert [(e.t, e.name, tuple(e.y_after)) for e in a.events] == [
        (e.t, e.name, tuple(e.y_after)) for e in b.events
    ]


def test_a_numba_model_round_trips_through_pickle_and_runs_the_same():
    """The rebuilt model equals the original and runs bitwise the same (both modes' functions,
    the traced event, delay and history); replace() on it works as on the original."""
    m = soft_stop()
    back = pickle.loads(pickle.dumps(m))
    assert back == m
    assert back.functions.rhs is soft_stop_if
    a, b = vi.simulate(m, 40.0), vi.simulate(back, 40.0)
    assert len([e for e in a.events if e.name == "touch"]) > 3  # both modes run
    _same_run(a, b)
    _same_run(vi.simulate(m.replace(F=0.5), 20.0), vi.simulate(back.replace(F=0.5), 20.0))


def test_a_numba_model_of_a_closure_cannot_be_pickled_and_says_what_to_do():
    """A closure is not found by its module and name: the error names it and the two ways out."""

    def make():
        def local_rhs(t, y, yd, p):
            return (y.v, -p.k * y.x)

        return local_rhs

    m = GeneralModel.from_functions(
        make(), states=["x", "v"], parameters={"k": 1.0}, initial=[1.0, 0.0], method="numba"
    )
    with pytest.raises(FunctionModelError, match="local_rhs") as err:
        pickle.dumps(m)
    assert "module level" in str(err.value) and "method='trace'" in str(err.value)
    assert isinstance(err.value, vi.ParameterError)
    traj = vi.simulate(m, 1.0)  # the model itself runs in this process
    assert traj.state(1.0)[0] == pytest.approx(math.cos(1.0), abs=1e-8)


def _same_points(got: list[dict], want: list[dict]) -> None:
    got, want = sorted(got, key=lambda r: r["index"]), sorted(want, key=lambda r: r["index"])
    assert [r["index"] for r in got] == [r["index"] for r in want]
    for g, w in zip(got, want, strict=True):
        assert g.keys() == w.keys()
        for key in w:
            np.testing.assert_array_equal(np.asarray(g[key]), np.asarray(w[key]), err_msg=key)


def test_a_process_pool_gives_the_serial_points_of_a_numba_model():
    """Two points of a numba model through the sweep's worker processes (the models pickled
    to them and rebuilt there) give the in-process points exactly."""
    m = soft_stop()
    tasks = [(i, m.replace(F=F), SETTINGS, DEFAULT_OPTIONS) for i, F in enumerate([0.3, 0.6])]
    serial = list(run_inprocess(tasks))
    assert {str(r["classification"]) for r in serial} != {"failed"}
    _same_points(list(run_processes(tasks, 2, lambda: "")), serial)


def test_a_sweep_of_a_numba_model_runs_on_two_processes_as_serially():
    """vi.sweep of a numba model: two worker processes give the serial dataset."""
    import xarray as xr

    m = soft_stop()
    fs = [0.3, 0.6]
    serial = vi.sweep(m, "F", fs, workers=1, settings=SETTINGS, progress=False)
    xr.testing.assert_identical(
        vi.sweep(m, "F", fs, workers=2, settings=SETTINGS, progress=False), serial
    )


def _run_arrays(model) -> tuple:
    traj = vi.simulate(model, 40.0)
    return traj.t0, traj.h, traj.y0, traj.F, [(e.t, e.name, tuple(e.y_after)) for e in traj.events]


@pytest.mark.slow  # a spawned interpreter: imports, loads the kernels, compiles the function
def test_a_fresh_process_rebuilds_the_model_and_runs_it_bitwise():
    """Spawned (nothing inherited: the function is imported and compiled there), the model
    unpickled in a new interpreter runs bitwise as here."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    m = soft_stop()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as ex:
        there = ex.submit(_run_arrays, m).result(timeout=600)
    here = _run_arrays(m)
    for a, b in zip(there[:4], here[:4], strict=True):
        assert a.tobytes() == b.tobytes()
    assert there[4] == here[4]


def test_a_numba_models_sweep_file_names_its_functions_and_loads_without_the_model(tmp_path):
    """The sweep's file records the right-hand side by reference (no text form exists).

    Written to ``out`` and asked for again, the sweep is read back (the record compares equal,
    so nothing is recomputed: the dataset is identical). Loading the file gives the dataset
    with its points and the record; the recorded reference is the test module's function, the
    one pickling uses. A record that held nothing of the model would
    let another model's file be read back as this one's: the recorded reference guards it.
    """
    import xarray as xr

    m = soft_stop()
    out = tmp_path / "numba.nc"
    first = vi.sweep(m, "F", [0.3, 0.6], workers=1, settings=SETTINGS, progress=False, out=out)
    again = vi.sweep(m, "F", [0.3, 0.6], workers=1, settings=SETTINGS, progress=False, out=out)
    xr.testing.assert_identical(first, again)
    assert f"{soft_stop_if.__module__}:" in first.attrs["model_functions"]
    loaded = vi.load(out)
    assert loaded.attrs["model_functions"] == first.attrs["model_functions"]
    np.testing.assert_array_equal(np.asarray(loaded["F"]), [0.3, 0.6])


def test_a_file_of_a_numba_model_is_loaded_without_its_model_and_says_why():
    """A numba model's record: refused for a run's file, by reference for a sweep's.

    serialize.rebuild_model of the record by reference: None with a warning naming the rhs.

    The functions are code no file holds (a file never names code to import): the record
    keeps the reference for the reader, and rebuilding says what to do instead of failing.
    """
    from vibroimpact.serialize import provenance, rebuild_model

    with pytest.raises(vi.ParameterError, match="no file can store"):
        provenance("vibroimpact.example", 1, soft_stop())  # a run's file needs its model
    attrs = provenance("vibroimpact.example", 1, soft_stop(), by_reference=True)
    assert "model_definition" not in attrs
    with pytest.warns(UserWarning, match=r"built from Python functions \(rhs numba_models:"):
        assert rebuild_model(attrs) is None
