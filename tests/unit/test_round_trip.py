"""Every result the package saves loads back whole: every field, every evaluation.

One generic comparison (:func:`assert_same`) walks a result and its reloaded copy field by field
(dataclass fields, dataset variables and attributes, the attributes of plain objects, arrays,
dicts, tuples), so a field that a saver forgets fails here without anyone having to name it. On
top, a trajectory is evaluated where a file can lose information: on its initial history (the
first delay before the start), in ``delay_difference`` over the first delay after it, on both
sides of every impact.

The comparisons are exact (bitwise, NaN equal to NaN): the files store float64 unrounded, so
anything short of equality is a lost or altered field, not rounding.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.models import Friction, LinearSystem, Stop
from vibroimpact.sweep import SweepSettings


def assert_same(a, b, where: str = "result") -> None:
    """Assert that ``b`` holds exactly what ``a`` holds, recursively; name the first difference."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape, f"{where}: shape {a.shape} != {b.shape}"
        if a.dtype.kind in "OUS" and b.dtype.kind in "OUS":  # NetCDF gives strings as objects
            assert [str(v) for v in a.ravel()] == [str(v) for v in b.ravel()], f"{where}"
            return
        assert a.dtype.kind == b.dtype.kind, f"{where}: dtype {a.dtype} != {b.dtype}"
        if a.dtype.kind in "fc":
            assert np.array_equal(a, b, equal_nan=True), f"{where}: values differ"
        else:
            assert np.array_equal(a, b), f"{where}: values differ"
        return
    if isinstance(a, xr.Dataset):
        assert isinstance(b, xr.Dataset), f"{where}: Dataset != {type(b).__name__}"
        assert set(a.variables) == set(b.variables), f"{where}: variables differ"
        for name, var in a.variables.items():
            assert var.dims == b[name].dims, f"{where}[{name!r}]: dims differ"
            assert_same(var.values, b[name].values, f"{where}[{name!r}]")
            assert_same(dict(var.attrs), dict(b[name].attrs), f"{where}[{name!r}].attrs")
        assert_same(dict(a.attrs), dict(b.attrs), f"{where}.attrs")
        return
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
        return
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {set(a)} != {set(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
        return
    if isinstance(a, (tuple, list)):
        assert isinstance(b, (tuple, list)) and len(a) == len(b), f"{where}: length differs"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
        return
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        assert math.isnan(b), f"{where}: nan != {b!r}"
        return
    if a is None or isinstance(a, (bool, int, float, complex, str, enum.Enum, np.generic)):
        assert type(a) is type(b) or (
            isinstance(a, (int, float, np.generic)) and isinstance(b, (int, float, np.generic))
        ), f"{where}: type {type(a).__name__} != {type(b).__name__}"
        assert a == b, f"{where}: {a!r} != {b!r}"
        return
    # a plain object (e.g. the tabulated orbit history): compare what it holds
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    va = {k: v for k, v in vars(a).items() if not k.startswith("_")}
    vb = {k: v for k, v in vars(b).items() if not k.startswith("_")}
    assert_same(va, vb, where)


def assert_same_evaluation(a, b) -> None:
    """The dense output of two trajectories agrees bitwise wherever it can be evaluated."""
    T = a.T
    before = np.linspace(a.t_start - T, a.t_start, 97, endpoint=False)
    first = np.linspace(a.t_start, min(a.t_start + T, a.t_end), 97)
    run = np.concatenate([first, a.sample(40)])
    for side in ("left", "right"):
        assert np.array_equal(a.state(before, side=side), b.state(before, side=side)), (
            f"history before the start ({side})"
        )
    assert np.array_equal(a.delay_difference(run), b.delay_difference(run)), "delay_difference"
    assert np.array_equal(a.state(run), b.state(run)), "state on the run"
    ti = np.asarray(a.impacts.t)
    for side in ("left", "right"):
        assert np.array_equal(a.state(ti, side=side), b.state(ti, side=side)), f"impacts {side}"
    mu = None if a.model is not None else 1e-6
    assert a.settling_time(mu) == b.settling_time(mu)


def _system_with_friction():
    return LinearSystem(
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


def _on_orbit(name: str, periods: float, **kw):
    """A run started on the model's periodic orbit at t_start = 3 periods, nudged by a kick."""
    model = vi.preset(name, **kw)
    orbit = an.find_periodic_orbit(model)
    t0 = 3 * orbit.period
    kick = vi.Kick(t=t0 + 0.5 * orbit.period, dv=0.01)
    return vi.simulate(model, t0 + periods * orbit.period, t_start=t0, history=orbit, kicks=[kick])


def _branch():
    return an.continue_orbit(
        vi.preset("paper-1dof"),
        "omega_ratio",
        0.8,
        options=an.ContinuationOptions(max_steps=6),
    )


def _curve():
    model = vi.preset("paper-1dof")
    down = an.continue_orbit(model, "omega_ratio", 0.7, delayed=False)
    grazing = down.special_points("grazing")[0]
    return an.continue_special_point(model, "grazing", "omega_ratio", "s", 0.0006, point=grazing)


def _chart():
    return an.design.stability_chart(
        vi.preset("paper-1dof"), np.linspace(-0.3, 0.3, 3), np.linspace(-0.06, 0.02, 3)
    )


def _sweep(path):
    ds = vi.sweep(
        vi.preset("paper-1dof"),
        "omega_ratio",
        [0.9, 1.0],
        settings=SweepSettings(transient_periods=5, periods_kept=3, keep=4),
        workers=1,
        out=path,
        progress=False,
    )
    return ds, path


def _saved(make):
    """A case whose result is saved after it is made (by ``vi.save`` or its ``save`` method)."""

    def case(path):
        result = make()
        if isinstance(result, vi.Trajectory):
            return result, vi.save(result, path)
        return result, result.save(path)

    return case


#: Every kind of result the package saves, each made by the public function that produces it:
#: ``case(path) -> (result, file)``.
RESULTS = {
    "trajectory-1dof-from-rest-supervised-kick": _saved(
        lambda: vi.simulate(
            vi.preset("paper-1dof", q=-0.01),
            30.0,
            loop="supervised",
            kicks=[vi.Kick(t=10.0, dv=0.01)],
        )
    ),
    "trajectory-2dof-from-rest-friction": _saved(
        lambda: vi.simulate(vi.preset("paper-2dof", f=0.01), 15.0)
    ),
    "trajectory-1dof-on-orbit": _saved(lambda: _on_orbit("paper-1dof", 6.0, q=-0.01)),
    "trajectory-2dof-on-orbit": _saved(lambda: _on_orbit("paper-2dof", 4.0, q=-0.05)),
    "trajectory-system-without-model": _saved(lambda: vi.simulate(_system_with_friction(), 8.0)),
    "trajectory-1dof-start-state-python-engine": _saved(
        lambda: vi.simulate(vi.preset("paper-1dof"), 10.0, x0=-0.004, v0=0.03, engine="python")
    ),
    "branch-continue_orbit": _saved(_branch),
    "curve-continue_special_point": _saved(_curve),
    "chart-stability_chart": _saved(_chart),
    "sweep-sweep": _sweep,
}


@pytest.mark.parametrize("case", sorted(RESULTS))
def test_round_trip(case, tmp_path):
    """Save, then ``vi.load`` (dispatching on the file's format): the same type, every field
    bitwise; a trajectory also evaluates bitwise the same (history, delay_difference, impacts)."""
    result, path = RESULTS[case](tmp_path / "result.nc")
    back = vi.load(path)
    assert_same(result, back, case)
    if isinstance(result, vi.Trajectory):
        assert_same_evaluation(result, back)


def test_orbit_history_is_not_the_constant_state():
    """Guard of the orbit cases above: the orbit's past differs from the start state held
    constant, so a file that kept only ``y_hist`` could not pass the round trip."""
    tr = _on_orbit("paper-1dof", 6.0, q=-0.01)
    t = tr.t_start - 0.37 * tr.T
    assert tr.history is not None
    assert np.max(np.abs(tr.state(t) - tr.y_hist)) > 1e-3


def test_load_refuses_unknown_formats_by_name(tmp_path):
    """A NetCDF file of another format, or of none, is refused naming the file and the format."""
    import xarray as xr

    for name, attrs in (("other.nc", {"format": "vibroimpact.nonsense"}), ("none.nc", {})):
        xr.Dataset({"a": ("x", np.arange(3.0))}, attrs=attrs).to_netcdf(
            tmp_path / name, engine="h5netcdf"
        )
        with pytest.raises(vi.ParameterError) as exc:
            vi.load(tmp_path / name)
        assert exc.value.name == "path" and name in str(exc.value.value)
        assert ("vibroimpact.nonsense" if attrs else "no format attribute") in str(exc.value)
        assert "vibroimpact.trajectory" in str(exc.value)  # and says what it does read


def test_trajectory_file_of_format_version_1_loads(tmp_path):
    """A file of the first layout (no history attributes: the constant start state) loads whole."""
    import xarray as xr

    tr, path = RESULTS["trajectory-1dof-from-rest-supervised-kick"](tmp_path / "new.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds = ds.load()
    assert ds.attrs.pop("history") == "constant"
    ds.attrs["format_version"] = 1
    enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
    ds.to_netcdf(tmp_path / "v1.nc", engine="h5netcdf", encoding=enc)
    back = vi.load(tmp_path / "v1.nc")
    assert_same(tr, back, "v1")
    assert_same_evaluation(tr, back)
