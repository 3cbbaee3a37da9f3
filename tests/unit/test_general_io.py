"""A general model's results in files: the equations go in, the same model comes out.

NetCDF (complete, reloadable by ``vi.load``) and CSV (a sampled export with the definition in
its header) of a general model's Trajectory. Comparisons are exact: the files store float64
unrounded and the model's definition as JSON with every float's repr, so anything short of
equality is a lost or altered field.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import io
from vibroimpact.models.general import load_general_model
from vibroimpact.serialize import provenance, rebuild_model
from vibroimpact.trajectory import ImpactTable, Status, Trajectory

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = ("duffing_impact_delay", "soft_stop", "rocking_block", "paper_1dof", "paper_2dof")


@pytest.mark.parametrize("name", NAMES)
def test_the_provenance_of_a_general_model_rebuilds_it(name):
    """provenance() stores the definition; rebuild_model parses it back to an equal model
    (same equations, parameters, start, history, source), also after replace()."""
    model = load_general_model(EXAMPLES / f"{name}.toml")
    first = next(iter(model.parameters()))
    changed = model.replace(**{first: model.parameters()[first] * 0.5 + 0.125})
    for m in (model, changed):
        attrs = provenance("vibroimpact.example", 1, m)
        attrs = json.loads(json.dumps(attrs))  # as a file gives it back: text
        back = rebuild_model(attrs)
        assert back == m and back is not m
        assert back.definition() == m.definition() and back.parameters() == m.parameters()


def test_a_built_in_models_provenance_carries_no_definition():
    """Built-in models keep their record (class + parameters), unchanged."""
    attrs = provenance("vibroimpact.example", 1, vi.preset("paper-1dof"))
    assert "model_definition" not in attrs and rebuild_model(attrs) == vi.preset("paper-1dof")


def _constructed(model) -> Trajectory:
    """A Trajectory of a general model built from the contract's fields (no engine): three
    steps of arbitrary degree-7 interpolants, so the comparison sees every coefficient."""
    rng = np.random.default_rng(7)
    n = model.n_states
    t0 = np.array([0.0, 0.3, 0.8])
    h = np.array([0.3, 0.5, 0.7])
    return Trajectory(
        system=None,
        model=model,
        t_start=0.0,
        t_end=1.5,
        t0=t0,
        h=h,
        y0=rng.normal(size=(3, n)),
        F=rng.normal(size=(3, 7, n)),
        y_hist=np.array(model.initial_state),
        impacts=ImpactTable.from_rows([]),
        loop_intervals=np.empty((0, 2)),
        events=(),
        status=Status.SUCCESS,
        message="",
        loop_mode="off",
        info={"engine": "python", "terminal": None, "mode": model.mode_names[0]},
    )


def test_a_constructed_general_trajectory_round_trips_through_netcdf(tmp_path):
    """Save and vi.load: the model equals the original, the states evaluate bitwise the same
    (inside steps, on both sides of each step boundary, and on the constant history)."""
    model = load_general_model(EXAMPLES / "soft_stop.toml").replace(kc=30.0)
    tr = _constructed(model)
    back = vi.load(io.save(tr, tmp_path / "run.nc"))
    assert back.model == model and back.model.parameters()["kc"] == 30.0
    assert back.system is None and back.info == tr.info and back.status is Status.SUCCESS
    t = np.concatenate([np.linspace(-0.5, 1.5, 101), [0.3, 0.8]])
    for side in ("left", "right"):
        assert np.array_equal(back.state(t, side=side), tr.state(t, side=side))
    for name in ("t0", "h", "y0", "F", "y_hist"):
        assert np.array_equal(getattr(back, name), getattr(tr, name))


def test_a_general_trajectory_file_needs_the_reader_of_its_version(tmp_path):
    """A general run is written as layout 3; a file of a newer layout is refused, naming it."""
    import xarray as xr

    path = io.save(_constructed(load_general_model(EXAMPLES / "soft_stop.toml")), tmp_path / "a.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["format_version"] == 3 and ds.attrs["layout"] == "general"
        newer = ds.load()
    newer.attrs["format_version"] = 4
    newer.to_netcdf(tmp_path / "b.nc", engine="h5netcdf")
    with pytest.raises(vi.ParameterError, match="format version 4"):
        vi.load(tmp_path / "b.nc")


def _events_equal(a, b) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x.t, x.kind, x.detail, x.name, x.mode_before, x.mode_after) == (
            y.t,
            y.kind,
            y.detail,
            y.name,
            y.mode_before,
            y.mode_after,
        )
        assert x.y_before == y.y_before and x.y_after == y.y_after


@pytest.mark.parametrize(
    ("name", "t_end"), [("duffing_impact_delay", 30.0), ("rocking_block", 6.0)]
)
def test_a_simulated_general_trajectory_round_trips_through_netcdf(tmp_path, name, t_end):
    """vi.simulate's Trajectory, saved and loaded: equal model, the same events (every field),
    impacts, info, status, and bitwise the same states on the history (the Duffing example's
    is an expression, rest before the blow at t = 0), on the run and on both sides of every
    event."""
    model = load_general_model(EXAMPLES / f"{name}.toml")
    tr = vi.simulate(model, t_end)
    back = vi.load(io.save(tr, tmp_path / "run.nc"))
    assert back.model == model and back.model.definition() == model.definition()
    _events_equal(back.events, tr.events)
    for field in ("t", "dof", "stop", "v_minus", "v_plus"):
        assert np.array_equal(getattr(back.impacts, field), getattr(tr.impacts, field))
    assert back.info == tr.info and back.status == tr.status and back.message == tr.message
    t = np.concatenate([np.linspace(-1.0, t_end, 2001), [e.t for e in tr.events]])
    for side in ("left", "right"):
        assert np.array_equal(back.state(t, side=side), tr.state(t, side=side))


def test_a_run_continued_from_a_loaded_run_is_the_run_continued_from_the_original(tmp_path):
    """history=<a loaded Trajectory> gives bitwise the run that history=<the original> gives."""
    model = load_general_model(EXAMPLES / "duffing_impact_delay.toml")
    first = vi.simulate(model, 10.0)
    back = vi.load(io.save(first, tmp_path / "first.nc"))
    y = {s: float(v) for s, v in zip(model.states, first.state(10.0), strict=True)}
    a = vi.simulate(model, 20.0, t_start=10.0, y0=y, history=first)
    b = vi.simulate(back.model, 20.0, t_start=10.0, y0=y, history=back)
    t = np.linspace(10.0, 20.0, 501)
    assert np.array_equal(a.state(t), b.state(t))


def test_a_general_trajectory_exports_to_csv_with_its_equations(tmp_path):
    """The CSV's rows are the trajectory's states at the sample times (floats written by repr,
    so exactly), its mode column follows the events, the events file lists every user event,
    and model_from_csv rebuilds the model from the header."""
    model = load_general_model(EXAMPLES / "soft_stop.toml")
    tr = vi.simulate(model, 20.0)
    path = io.save(tr, tmp_path / "run.csv", n_per_period=10)
    assert io.model_from_csv(path) == model
    assert io.model_from_csv(io.events_csv_path(path)) == model
    rows = [ln.split(",") for ln in path.read_text().splitlines() if not ln.startswith("#")]
    assert rows[0] == ["t", "x", "v", "mode"]
    t = np.array([float(r[0]) for r in rows[1:]])
    assert np.array_equal(t, 0.1 * np.arange(201))
    y = np.array([[float(c) for c in r[1:3]] for r in rows[1:]])
    assert np.array_equal(y, tr.state(t))
    s = model.parameters()["s"]
    for r in rows[1:]:  # a sample at x > s is in contact, below s free
        assert r[3] == ("contact" if float(r[1]) > s else "free") or abs(float(r[1]) - s) < 1e-9
    events = [ln.split(",") for ln in io.events_csv_path(path).read_text().splitlines()]
    events = [e for e in events if not e[0].startswith("#")]
    assert events[0] == ["t", "name", "mode_before", "mode_after"] + [
        "x_before",
        "v_before",
        "x_after",
        "v_after",
    ]
    user = [e for e in tr.events if e.kind == "event"]
    assert [float(e[0]) for e in events[1:]] == [e.t for e in user]
    assert [e[1] for e in events[1:]] == [e.name for e in user]
