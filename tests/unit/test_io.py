"""Saving and loading runs: exact NetCDF round trips, CSV export, atomic writes."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import io
from vibroimpact.errors import ParameterError
from vibroimpact.models import Friction, LinearSystem, Stop


@pytest.fixture(scope="module")
def traj():
    """1-DOF paper case with the supervised loop and a kick: impacts, events, loop intervals."""
    model = vi.preset("paper-1dof", q=-0.01)
    return vi.simulate(model, t_end=30.0, loop="supervised", kicks=[vi.Kick(t=10.0, dv=0.01)])


@pytest.fixture(scope="module")
def traj_system():
    """A bare LinearSystem (no model) with ground friction and a loop."""
    system = LinearSystem(
        M=[[1.0]],
        C=[[0.1]],
        K=[[4.0]],
        f_cos=[1.0],
        f_sin=[0.0],
        omega=2.0,
        stops=(Stop(0, 0.1, 1, 0.8),),
        friction=(Friction(0, None, 0.05),),
        G_v=[[-0.05]],
        delay=math.pi,
    )
    return vi.simulate(system, t_end=8.0)


ARRAYS = ("t0", "h", "y0", "F", "y_hist", "loop_intervals")
IMPACT_COLUMNS = ("t", "dof", "stop", "v_minus", "v_plus")


def assert_same(a, b):
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert np.array_equal(x, y), name
    for col in IMPACT_COLUMNS:
        x, y = getattr(a.impacts, col), getattr(b.impacts, col)
        assert x.dtype.kind == y.dtype.kind, col
        assert np.array_equal(x, y), col
    assert a.events == b.events
    assert (a.t_start, a.t_end, a.status, a.message) == (b.t_start, b.t_end, b.status, b.message)
    assert a.loop_mode == b.loop_mode
    assert a.options == b.options
    assert a.info == b.info
    assert a.model == b.model
    sa, sb = a.system, b.system
    for name in ("M", "C", "K", "f_cos", "f_sin", "G_x", "G_v"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    assert (sa.omega, sa.delay, sa.stops, sa.friction, sa.names) == (
        sb.omega,
        sb.delay,
        sb.stops,
        sb.friction,
        sb.names,
    )


def test_netcdf_round_trip_is_exact(traj, tmp_path):
    assert len(traj.impacts) > 3 and traj.events and traj.loop_intervals.size
    path = vi.save(traj, tmp_path / "run.nc")
    assert path == tmp_path / "run.nc"
    back = vi.load(path)
    assert_same(traj, back)
    assert type(back.model) is vi.OneDOF and back.model.parameters() == traj.model.parameters()
    # dense evaluation is identical, including both limits at an impact
    t = traj.sample(50)
    assert np.array_equal(back.state(t), traj.state(t))
    assert np.array_equal(back.delay_difference(t), traj.delay_difference(t))
    ti = float(traj.impacts.t[2])
    left, right = traj.state(ti, side="left"), traj.state(ti, side="right")
    assert left[1] != right[1]  # the velocity jumps there
    assert np.array_equal(back.state(ti, side="left"), left)
    assert np.array_equal(back.state(ti, side="right"), right)
    assert back.settling_time() == traj.settling_time()


def test_netcdf_round_trip_without_model_and_with_friction(traj_system, tmp_path):
    assert traj_system.model is None and len(traj_system.events) > 0
    back = vi.load(vi.save(traj_system, tmp_path / "sys.nc"))
    assert_same(traj_system, back)
    assert back.model is None
    assert back.system.friction[0].b is None


def test_netcdf_round_trip_two_dof(tmp_path):
    tr = vi.simulate(vi.preset("paper-2dof", f=0.01, q=-0.05), t_end=15.0)
    back = vi.load(vi.save(tr, tmp_path / "two.nc"))
    assert_same(tr, back)
    assert back.system.friction == tr.system.friction


def test_netcdf_round_trip_empty_tables(tmp_path):
    tr = vi.simulate(vi.preset("paper-1dof", s=1.0), t_end=3.0, loop="off")
    assert len(tr.impacts) == 0 and tr.events == () and tr.loop_intervals.size == 0
    back = vi.load(vi.save(tr, tmp_path / "empty.nc"))
    assert_same(tr, back)


def test_netcdf_file_carries_version_and_parameters(traj, tmp_path):
    import xarray as xr

    path = vi.save(traj, tmp_path / "run.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["vibroimpact_version"] == vi.__version__
        assert ds.attrs["model_class"] == "OneDOF"
        assert json.loads(ds.attrs["model_parameters"]) == traj.model.parameters()


def read_csv(path):
    lines = path.read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if not ln.startswith("#")]
    assert lines[: len(header)] == header  # the comment block comes first
    columns = body[0].split(",")
    rows = np.array([[float(v) for v in ln.split(",")] for ln in body[1:]]).reshape(
        -1, len(columns)
    )
    return header, columns, rows


def header_value(header, key):
    for ln in header:
        if ln.startswith(f"# {key}: "):
            return ln[len(f"# {key}: ") :]
    raise AssertionError(f"no {key!r} in header")


def test_csv_content(traj, tmp_path):
    path = vi.save(traj, tmp_path / "run.csv", n_per_period=40)
    header, columns, rows = read_csv(path)
    assert columns == ["t", "x1", "v1", "dx1", "loop_on"]
    assert json.loads(header_value(header, "parameters")) == traj.model.parameters()
    assert vi.__version__ in header[0]
    t = traj.sample(40)
    assert rows.shape == (t.size, 5)
    # floats are written unrounded
    assert np.array_equal(rows[:, 0], t)
    assert np.array_equal(rows[:, 1], traj.x(t)[:, 0])
    assert np.array_equal(rows[:, 2], traj.v(t)[:, 0])
    assert np.array_equal(rows[:, 3], traj.delay_difference(t)[:, 0])
    assert np.array_equal(rows[:, 4].astype(bool), traj.loop_on(t))
    assert 0 < rows[:, 4].sum() < t.size  # the supervised loop switched on after t = 0

    ipath = tmp_path / "run_impacts.csv"
    iheader, icolumns, irows = read_csv(ipath)
    assert icolumns == list(IMPACT_COLUMNS)
    assert json.loads(header_value(iheader, "parameters")) == traj.model.parameters()
    assert irows.shape == (len(traj.impacts), 5)
    for j, col in enumerate(IMPACT_COLUMNS):
        assert np.array_equal(irows[:, j], getattr(traj.impacts, col))


def test_csv_two_dof_columns(tmp_path):
    tr = vi.simulate(vi.preset("paper-2dof"), t_end=10.0)
    _, columns, rows = read_csv(vi.save_csv(tr, tmp_path / "two.csv", n_per_period=20))
    assert columns == ["t", "x1", "x2", "v1", "v2", "dx1", "dx2", "loop_on"]
    assert rows.shape == (tr.sample(20).size, 8)


@pytest.mark.parametrize("name", ["run.txt", "run.png", "run"])
def test_unsupported_suffix_names_out(traj, tmp_path, name):
    with pytest.raises(ParameterError) as exc:
        vi.save(traj, tmp_path / name)
    assert exc.value.name == "out"
    assert list(tmp_path.iterdir()) == []


def test_load_rejects_other_files(tmp_path, traj):
    vi.save(traj, tmp_path / "run.csv")
    with pytest.raises(ParameterError):
        vi.load(tmp_path / "run.csv")
    with pytest.raises(FileNotFoundError):
        vi.load(tmp_path / "missing.nc")
    import xarray as xr

    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(tmp_path / "other.nc", engine="h5netcdf")
    with pytest.raises(ParameterError, match="not a vibroimpact"):
        vi.load(tmp_path / "other.nc")


def test_netcdf_write_failure_leaves_nothing(traj, tmp_path, monkeypatch):
    import xarray as xr

    target = tmp_path / "run.nc"
    target.write_bytes(b"previous content")

    real = xr.Dataset.to_netcdf

    def half_then_fail(self, path, *args, **kwargs):
        real(self, path, *args, **kwargs)  # the temporary file is complete ...
        with open(path, "r+b") as fh:  # ... then damaged, and the writer fails
            fh.truncate(100)
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_then_fail)
    with pytest.raises(RuntimeError, match="disk full"):
        vi.save(traj, target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]
    assert target.read_bytes() == b"previous content"


def test_csv_write_failure_leaves_nothing(traj, tmp_path, monkeypatch):
    calls = []
    real = io._write_lines

    def fail_on_second(path, lines):
        calls.append(path)
        if len(calls) == 2:
            with open(path, "w") as fh:
                fh.write("partial")
            raise OSError(28, "No space left on device")
        real(path, lines)

    monkeypatch.setattr(io, "_write_lines", fail_on_second)
    with pytest.raises(OSError, match="No space"):
        vi.save(traj, tmp_path / "run.csv")
    assert len(calls) == 2
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_success_and_mode(tmp_path):
    target = tmp_path / "a.txt"
    with io.atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("done")
        assert not target.exists()
    assert target.read_text() == "done"
    assert list(tmp_path.iterdir()) == [target]
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert os.stat(target).st_mode == os.stat(plain).st_mode  # not mkstemp's 0600


def test_write_into_missing_directory_names_target(traj, tmp_path):
    with pytest.raises(FileNotFoundError) as exc:
        vi.save(traj, tmp_path / "nope" / "run.nc")
    assert "nope" in str(exc.value.filename) and ".tmp" not in str(exc.value.filename)
