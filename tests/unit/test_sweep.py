"""Parameter sweeps: classification, independence of workers and order, resume, CLI, bad input."""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import vibroimpact as vi
from vibroimpact import plot
from vibroimpact.cli import main
from vibroimpact.errors import ParameterError
from vibroimpact.sweep import SweepSettings, classify_impacts
from vibroimpact.sweep import point as sweep_point

# the module (the package attribute `vibroimpact.sweep` is the function)
sweep_module = importlib.import_module("vibroimpact.sweep")

# small and fast: 60 periods per point, well settled near the paper's point (|gamma| = 0.635)
SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)
FAST = dict(settings=SETTINGS, progress=False)


def fast(**changes):
    """FAST with some settings changed."""
    return dict(settings=SETTINGS.replace(**changes), progress=False)


VALUES = np.linspace(0.95, 1.03, 6)


@pytest.fixture(scope="module")
def model():
    return vi.preset("paper-1dof")


@pytest.fixture(scope="module")
def reference(model):
    """The sweep of VALUES computed in this process, point by point in index order."""
    return vi.sweep(model, "omega_ratio", VALUES, workers=1, **FAST)


def read(path):
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


# --- the dataset --------------------------------------------------------------------------
def test_dataset_layout(reference, model):
    ds = reference
    assert dict(ds.sizes) == {"omega_ratio": 6, "impact": 8, "dof": 1, "axis": 1}
    np.testing.assert_array_equal(ds.omega_ratio.values, VALUES)
    assert ds.v_minus.dims == ("omega_ratio", "impact")
    assert ds.phase.dims == ("omega_ratio", "impact")
    assert ds.settling_time.dims == ("omega_ratio", "dof")
    for name in ("period_n", "classification", "status", "n_impacts_per_period", "min_v_minus"):
        assert ds[name].dims == ("omega_ratio",)
    for name in ("min_gap", "amplitude", "peak_speed", "grazing"):
        assert ds[name].dims == ("omega_ratio",)
    for name in ("transition", "grazing_transition", "grazing_parameter"):
        assert ds[name].dims == ("omega_ratio", "axis")
    assert list(ds.axis.values) == ["omega_ratio"]
    assert ds.attrs["format_version"] == 4 and ds.attrs["format"] == "vibroimpact.sweep"
    assert json.loads(ds.attrs["x0"]) is None and json.loads(ds.attrs["v0"]) is None
    assert ds.period_n.dtype == np.int64
    assert list(ds.dof.values) == ["x"]
    assert ds.attrs["model_class"] == "OneDOF"
    assert json.loads(ds.attrs["model_parameters"]) == json.loads(json.dumps(model.parameters()))
    assert json.loads(ds.attrs["parameters"]) == ["omega_ratio"]
    assert ds.attrs["transient_periods"] == 52 and ds.attrs["keep"] == 8
    assert ds.attrs["vibroimpact_version"] == vi.__version__
    assert set(ds.status.values) == {"success"}


def test_phase_and_impacts_per_period(reference, model):
    ds = reference
    assert np.all((ds.phase >= 0) & (ds.phase < 2 * math.pi))
    # near resonance one impact per period
    np.testing.assert_array_equal(ds.n_impacts_per_period.values, 1.0)
    assert np.all(ds.impact_stop.values == 0) and np.all(ds.impact_dof.values == 0)


# --- classification -----------------------------------------------------------------------
def test_paper_point_is_period_1_on_the_periodic_orbit(model):
    ds = vi.sweep(model, "omega_ratio", [0.99], workers=1, **FAST)
    assert str(ds.classification.values[0]) == "period-1"
    assert int(ds.period_n.values[0]) == 1
    orbit = vi.analysis.find_periodic_orbit(model)
    assert np.all(np.abs(ds.v_minus.values[0] - orbit.v_minus[0]) < 1e-8)
    phase = (model.omega * orbit.t[0]) % (2 * math.pi)
    assert np.all(np.abs(ds.phase.values[0] - phase) < 1e-8)
    # the settling time is the paper's measure of the same run
    traj = vi.simulate(model, 60 * model.T, rtol=1e-9, atol=1e-12)
    assert ds.settling_time.values[0, 0] == traj.settling_time().per_dof[0]


def test_far_stop_is_no_impact(model):
    ds = vi.sweep(model.replace(s=0.1), "omega_ratio", [0.5, 0.99, 1.5], workers=1, **FAST)
    assert [str(c) for c in ds.classification.values] == ["no impact"] * 3
    np.testing.assert_array_equal(ds.period_n.values, 0)
    np.testing.assert_array_equal(ds.n_impacts.values, 0)
    assert np.all(np.isnan(ds.v_minus.values)) and np.all(ds.impact_dof.values == -1)


def test_period_2():
    # a weakly damped stop at omega/alpha = 0.7: four impacts every two periods
    ds = vi.sweep(
        vi.preset("paper-1dof", R=0.95),
        "omega_ratio",
        [0.7],
        workers=1,
        settings=SweepSettings(transient_periods=200, keep=40),
        progress=False,
    )
    assert str(ds.classification.values[0]) == "period-2"
    assert float(ds.n_impacts_per_period.values[0]) == 2.0
    v = ds.v_minus.values[0]
    assert np.all(np.isfinite(v))
    np.testing.assert_allclose(v[4:], v[:-4], rtol=1e-4)
    assert np.max(np.abs(v[2:] - v[:-2])) > 1e-2 * v.max()  # not period 1
    assert math.isnan(ds.settling_time.values[0, 0])  # never T-periodic


def test_padding(model):
    ds = vi.sweep(model, "omega_ratio", [0.99], workers=1, **fast(keep=12))
    assert int(ds.n_impacts.values[0]) == 8  # 8 periods kept, one impact each
    assert np.all(np.isfinite(ds.v_minus.values[0, :8]))
    assert np.all(np.isnan(ds.v_minus.values[0, 8:])) and np.all(np.isnan(ds.phase.values[0, 8:]))
    assert np.all(ds.impact_dof.values[0, 8:] == -1) and np.all(ds.impact_stop.values[0, 8:] == -1)


def test_chatter(model):
    # stop at the rest position, very low frequency: the mass chatters on the stop each period
    ds = vi.sweep(
        model.replace(s=0.0),
        "omega_ratio",
        [0.3],
        workers=1,
        settings=SweepSettings(transient_periods=4, periods_kept=2, keep=16),
        progress=False,
    )
    assert str(ds.classification.values[0]) == "chatter"
    assert float(ds.n_impacts_per_period.values[0]) >= 20
    assert np.all(np.isfinite(ds.v_minus.values[0]))
    # the chatter sequence's last impacts are slower than grazing_velocity = 1e-6 m/s
    assert bool(ds.grazing.values[0]) and float(ds.min_v_minus.values[0]) < 1e-6


def test_classify_impacts_synthetic():
    P = 2.0
    stop = np.zeros(12, int)
    t1 = 0.3 + P * np.arange(12)
    assert classify_impacts(t1, np.full(12, 0.5), stop, P, 6, 1e-6) == 1
    v2 = np.tile([0.5, 0.2], 6)
    assert classify_impacts(t1, v2, stop, P, 6, 1e-6) == 2
    # 2 impacts every 3 periods
    t3 = np.sort(np.concatenate([0.1 + 3 * P * np.arange(6), 0.9 + 3 * P * np.arange(6)]))
    assert classify_impacts(t3, np.tile([0.4, 0.6], 6), stop, P, 6, 1e-6) == 3
    # repeats only after more than half the window: not found
    assert (
        classify_impacts(t1, np.tile([0.5, 0.2, 0.3, 0.1, 0.7, 0.9, 0.8], 2)[:12], stop, P, 6, 1e-6)
        == -1
    )
    rng = np.random.default_rng(1)
    assert (
        classify_impacts(np.sort(rng.uniform(0, 24, 12)), rng.uniform(0, 1, 12), stop, P, 6, 1e-6)
        == -1
    )
    # a drift larger than the tolerance is not a repetition
    assert classify_impacts(t1, 0.5 + 1e-3 * np.arange(12), stop, P, 6, 1e-4) == -1
    assert classify_impacts(t1[:1], np.ones(1), stop[:1], P, 6, 1e-6) == -1


# --- independence of workers and order ----------------------------------------------------
def test_workers_1_and_2_identical(model, reference):
    ds2 = vi.sweep(model, "omega_ratio", VALUES, workers=2, **FAST)
    xr.testing.assert_identical(ds2, reference)


def test_order_independent(model, reference):
    rev = vi.sweep(model, "omega_ratio", VALUES[::-1], workers=2, **FAST)
    xr.testing.assert_identical(rev.isel(omega_ratio=slice(None, None, -1)), reference)
    # points computed one by one in a shuffled order give the same results
    opts = vi.SolverOptions(rtol=1e-9, atol=1e-12)
    for p in np.random.default_rng(0).permutation(VALUES.size)[:3]:
        point_model = model.replace(omega_ratio=VALUES[p])
        got = sweep_point.compute_point(int(p), point_model, SETTINGS, opts)
        np.testing.assert_array_equal(got["v_minus"], reference.v_minus.values[p])
        assert got["classification"] == reference.classification.values[p]


def test_sweep2d_matches_1d(model, reference):
    ds = vi.sweep2d(model, "omega_ratio", VALUES[:3], "R", [0.65, 0.6], workers=2, **FAST)
    assert ds.v_minus.dims == ("omega_ratio", "R", "impact")
    assert ds.settling_time.dims == ("omega_ratio", "R", "dof")
    assert ds.period_n.shape == (3, 2)
    np.testing.assert_array_equal(ds.R.values, [0.65, 0.6])
    assert json.loads(ds.attrs["parameters"]) == ["omega_ratio", "R"]
    # the R = 0.65 column is the 1-D sweep of the same model (attrs differ: what was swept;
    # the transitions are between the points of each grid, over both axes here)
    marks = ["transition", "grazing_transition", "grazing_parameter", "axis"]
    xr.testing.assert_equal(
        ds.sel(R=0.65, drop=True).drop_vars(marks),
        reference.isel(omega_ratio=slice(0, 3)).drop_vars(marks),
    )
    assert list(ds.axis.values) == ["omega_ratio", "R"]
    assert ds.transition.dims == ("omega_ratio", "R", "axis")
    assert not ds.transition.any()  # all period-1, one impact per period
    assert not np.array_equal(ds.v_minus.values[:, 1], ds.v_minus.values[:, 0])


# --- files and resume ---------------------------------------------------------------------
def test_out_file_is_the_dataset(model, reference, tmp_path):
    out = tmp_path / "s.nc"
    ds = vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    xr.testing.assert_identical(ds, reference)
    xr.testing.assert_identical(read(out), reference)
    assert not (tmp_path / "s.nc.partial").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.nc"]


class Stop(Exception):
    pass


def stop_after(k):
    def callback(done, total):
        if done >= k:
            raise Stop(done)

    return callback


def count_computations(monkeypatch):
    calls = []
    real = sweep_point.compute_point

    def counted(index, model, s, options):
        calls.append(index)
        return real(index, model, s, options)

    monkeypatch.setattr(sweep_point, "compute_point", counted)
    return calls


def test_resume_after_interruption(model, reference, tmp_path, monkeypatch):
    out = tmp_path / "s.nc"
    kw = {**FAST, "progress": stop_after(2)}
    with pytest.raises(Stop):
        vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **kw)
    partial = tmp_path / "s.nc.partial"
    assert not out.exists()
    points = sorted(p.name for p in partial.glob("p*.json"))
    assert points == ["p0000000.json", "p0000001.json"]
    assert (partial / "manifest.json").is_file()

    calls = count_computations(monkeypatch)
    seen = []
    ds = vi.sweep(
        model,
        "omega_ratio",
        VALUES,
        workers=1,
        out=out,
        **{**FAST, "progress": lambda d, n: seen.append((d, n))},
    )
    assert sorted(calls) == [2, 3, 4, 5]  # the two stored points were not recomputed
    assert seen[0] == (2, 6) and seen[-1] == (6, 6)
    xr.testing.assert_identical(ds, reference)
    xr.testing.assert_identical(read(out), reference)
    assert not partial.exists()


def test_resume_with_processes(model, reference, tmp_path):
    out = tmp_path / "s.nc"
    with pytest.raises(Stop):
        vi.sweep(
            model, "omega_ratio", VALUES, workers=1, out=out, **{**FAST, "progress": stop_after(3)}
        )
    ds = vi.sweep(model, "omega_ratio", VALUES, workers=2, out=out, **FAST)
    xr.testing.assert_identical(ds, reference)


@pytest.mark.slow
def test_resume_after_kill(model, reference, tmp_path, monkeypatch):
    """A hard kill (SIGKILL, no clean-up) after some points; the re-run finishes the rest."""
    if not hasattr(os, "kill") or sys.platform == "win32":
        pytest.skip("needs POSIX signals")
    out = tmp_path / "s.nc"
    script = textwrap.dedent(f"""
        import os, signal
        import numpy as np
        import vibroimpact as vi
        from vibroimpact.sweep import SweepSettings

        def die(done, total):
            if done >= 3:
                os.kill(os.getpid(), signal.SIGKILL)

        vi.sweep(vi.preset("paper-1dof"), "omega_ratio", np.linspace(0.95, 1.03, 6),
                 settings=SweepSettings(transient_periods=52, periods_kept=8, keep=8),
                 workers=1, out={str(out)!r}, progress=die)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=120)
    assert proc.returncode == -9, proc.stderr.decode()
    assert len(list((tmp_path / "s.nc.partial").glob("p*.json"))) == 3
    calls = count_computations(monkeypatch)
    ds = vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    assert sorted(calls) == [3, 4, 5]
    xr.testing.assert_identical(ds, reference)
    xr.testing.assert_identical(read(out), reference)


def test_resume_refuses_an_old_format(model, tmp_path):
    out = tmp_path / "s.nc"
    with pytest.raises(Stop):
        vi.sweep(
            model, "omega_ratio", VALUES, workers=1, out=out, **{**FAST, "progress": stop_after(1)}
        )
    manifest = tmp_path / "s.nc.partial" / "manifest.json"
    stored = json.loads(manifest.read_text())
    assert stored["format_version"] == sweep_module.FORMAT_VERSION == 4
    del stored["format_version"]  # as format version 1 wrote it (its points lack min_gap, ...)
    manifest.write_text(json.dumps(stored))
    with pytest.raises(ParameterError) as exc:
        vi.sweep(model, "omega_ratio", VALUES, workers=1, out=out, **FAST)
    assert exc.value.name == "out"
    assert "format version 1" in str(exc.value) and "format version 4" in str(exc.value)
    assert len(list((tmp_path / "s.nc.partial").glob("p*.json"))) == 1  # left as it was


SETTING_NAMES = {f.name for f in dataclasses.fields(SweepSettings)}


def split(kwargs):
    """Keyword arguments of sweep: settings and options fields go into those objects."""
    settings = {k: v for k, v in kwargs.items() if k in SETTING_NAMES}
    options = {k: v for k, v in kwargs.items() if k in ("rtol", "atol")}
    rest = {k: v for k, v in kwargs.items() if k not in settings and k not in options}
    kw = {**FAST, "settings": SETTINGS.replace(**settings), **rest}
    if options:
        kw["options"] = vi.SolverOptions(**{"rtol": 1e-9, "atol": 1e-12, **options})
    return kw


@pytest.mark.parametrize(
    "change",
    [
        {"transient_periods": 40},
        {"x0": [0.0001]},
        {"keep": 6},
        {"rtol": 1e-10},
        {"values": VALUES[:5]},
        {"model": {"q": -0.01}},
    ],
)
def test_resume_refuses_other_settings(model, tmp_path, change):
    out = tmp_path / "s.nc"
    with pytest.raises(Stop):
        vi.sweep(
            model, "omega_ratio", VALUES, workers=1, out=out, **{**FAST, "progress": stop_after(1)}
        )
    change = dict(change)
    values = change.pop("values", VALUES)
    other = model.replace(**change.pop("model", {}))
    kw = split(change)
    with pytest.raises(ParameterError) as exc:
        vi.sweep(other, "omega_ratio", values, workers=1, out=out, **kw)
    assert exc.value.name == "out"
    assert "different settings" in str(exc.value)
    assert len(list((tmp_path / "s.nc.partial").glob("p*.json"))) == 1  # left as it was


# --- progress -----------------------------------------------------------------------------
def test_progress_goes_to_stderr_only(model, capsys):
    vi.sweep(model, "omega_ratio", [0.99, 1.0], workers=1, **{**FAST, "progress": True})
    out, err = capsys.readouterr()
    assert out == ""
    assert "2/2" in err
    vi.sweep(model, "omega_ratio", [0.99, 1.0], workers=1, **FAST)
    assert capsys.readouterr() == ("", "")


# --- bad input ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "kwargs", "name", "text"),
    [
        (("omega_rat", [1.0]), {}, "parameter", "valid names are: m, c1"),
        (("omega_ratio", []), {}, "values", "empty"),
        (("omega_ratio", [0.9, float("nan")]), {}, "values", "finite"),
        (("omega_ratio", [[0.9, 1.0]]), {}, "values", "1-D"),
        (("omega_ratio", ["a"]), {}, "values", "real numbers"),
        (("omega_ratio", [1.0]), {"keep": 0}, "keep", ">= 1"),
        (("omega_ratio", [1.0]), {"transient_periods": -1}, "transient_periods", ">= 0"),
        (("omega_ratio", [1.0]), {"periods_kept": 1}, "periods_kept", ">= 2"),
        (("omega_ratio", [1.0]), {"workers": 0}, "workers", ">= 1"),
        (("omega_ratio", [1.0]), {"workers": 2, "scheduler": "tcp://x:1"}, "workers", "not both"),
        (("omega_ratio", [1.0]), {"out": "x.csv"}, "out", ".nc"),
        (("omega_ratio", [1.0]), {"loop": "sometimes"}, "loop", "'on'"),
        (("omega_ratio", [1.0]), {"rtol": 2.0}, "rtol", "< 1"),
        (("omega_ratio", [-1.0]), {}, "omega_ratio", "> 0"),
        (("R", [0.5, 1.5]), {}, "R", "<= 1"),
        (("s", [0.001, -0.001]), {}, "s", "start at rest"),
        (("s", [0.001, 0.0002]), {"x0": [0.0005]}, "s", "start x0 = [0.0005]"),
        (("omega_ratio", [1.0]), {"x0": [0.0, 0.0]}, "x0", "1 finite real number (one per DOF)"),
        (("omega_ratio", [1.0]), {"v0": ["a"]}, "v0", "real numbers, one per DOF"),
        # refused up front (before: accepted, coerced, or an error after every point ran)
        (("omega_ratio", [1.0]), {"keep": 1e300}, "keep", "<= 100_000"),
        (("omega_ratio", [1.0]), {"transient_periods": 1e300}, "transient_periods", "<= 10_000"),
        (("omega_ratio", [1.0]), {"periods_kept": 10**8}, "periods_kept", "<= 10_000_000"),
        (("omega_ratio", [1.0]), {"tol": 1e300}, "tol", "< 1"),
        (("omega_ratio", [1.0]), {"tol": 0.0}, "tol", "> 0"),
        (("omega_ratio", [0.9, True]), {}, "values", "boolean"),
        (("omega_ratio", np.array([0.9, True], dtype=object)), {}, "values", "boolean"),
        (("omega_ratio", [1.0]), {"out": 1.0}, "out", "path to a .nc file"),
        (("omega_ratio", [1.0]), {"x0": [True]}, "x0", "no booleans"),
        (("omega_ratio", [1.0]), {"v0": True}, "v0", "no booleans"),
        (("omega_ratio", [1.0]), {"x0": [float("nan")]}, "x0", "NaN"),
        (("omega_ratio", [1.0]), {"mu": 0.0}, "mu", "> 0"),
        (("omega_ratio", [1.0]), {"engine": "fast"}, "engine", "'compiled'"),
        (("omega_ratio", [1.0]), {"settings": {"keep": 8}}, "settings", "SweepSettings"),
        (("omega_ratio", [1.0]), {"options": {"rtol": 1e-9}}, "options", "SolverOptions"),
    ],
)
def test_bad_input(model, args, kwargs, name, text):
    with pytest.raises(ParameterError) as exc:
        vi.sweep(model, *args, **split(kwargs))
    assert exc.value.name == name
    assert text in str(exc.value)


def test_bad_input_2d_and_model(model):
    with pytest.raises(ParameterError) as exc:
        vi.sweep2d(model, "q", [0.0], "q", [0.1], **FAST)
    assert exc.value.name == "parameter2"
    with pytest.raises(ParameterError) as exc:
        vi.sweep2d(model, "q", [0.0], "qq", [0.1], **FAST)
    assert exc.value.name == "parameter2" and "valid names" in str(exc.value)
    with pytest.raises(ParameterError) as exc:
        vi.sweep(model.system(), "q", [0.0], **FAST)
    assert exc.value.name == "model"


def test_missing_distributed_is_a_clear_error(model, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ParameterError) as exc:
        vi.sweep(model, "omega_ratio", [0.99], scheduler="tcp://127.0.0.1:1", **FAST)
    assert exc.value.name == "scheduler" and "vibroimpact[dask]" in str(exc.value)


# --- plots --------------------------------------------------------------------------------
def test_bifurcation_diagram(reference):
    ax = Figure().add_subplot()
    drawn = plot.bifurcation_diagram(reference, ax=ax, mark=0.99)
    assert len(drawn) == 2 and all(a.axes is ax for a in drawn)
    assert drawn[0].get_offsets().shape == (int(np.isfinite(reference.v_minus).sum()), 2)
    assert list(drawn[1].get_xdata()) == [0.99, 0.99]
    drawn = plot.bifurcation_diagram(reference, var="phase")
    assert len(drawn) == 1 and drawn[0].axes.get_xlabel() == plot.parameter_label("omega_ratio")
    with pytest.raises(ParameterError):
        plot.bifurcation_diagram(reference, var="period_n")
    with pytest.raises(ParameterError):
        plot.sweep_map(reference)


def test_sweep_map(model):
    ds = vi.sweep2d(model, "omega_ratio", [0.99, 1.0], "q", [0.0], workers=1, **FAST)
    for var in ("period_n", "classification"):
        mesh, cbar = plot.sweep_map(ds, var=var)
        assert mesh.get_array().size == 2
        assert [t.get_text() for t in cbar.ax.get_yticklabels()] == ["period-1"]
    with pytest.raises(ParameterError):
        plot.bifurcation_diagram(ds)


# --- CLI ----------------------------------------------------------------------------------
def test_cli_sweep_writes_nc_and_png(tmp_path, capsys):
    out, png = tmp_path / "s.nc", tmp_path / "s.png"
    rc = main(
        [
            "sweep",
            "--preset",
            "paper-1dof",
            "--param",
            "omega_ratio=0.95:1.03:6",
            "--transient-periods",
            "52",
            "--periods-kept",
            "8",
            "--keep",
            "8",
            "--workers",
            "2",
            "--out",
            str(out),
            "--plot",
            str(png),
            "--json",
        ]
    )
    stdout, stderr = capsys.readouterr()
    assert rc == 0, stderr
    summary = json.loads(stdout)
    assert summary["points"] == 6 and sum(summary["counts"].values()) == 6
    assert summary["grazing_transitions"] == 0 and summary["grazing_points"] == 0
    assert summary["out"] == str(out) and summary["plot"] == str(png)
    assert summary["parameters"] == {"omega_ratio": {"start": 0.95, "stop": 1.03, "num": 6}}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ds = read(out)
    expected = vi.sweep(
        vi.preset("paper-1dof"), "omega_ratio", np.linspace(0.95, 1.03, 6), workers=1, **FAST
    )
    xr.testing.assert_identical(ds, expected)


def test_cli_sweep_2d_human(tmp_path, capsys):
    png = tmp_path / "m.png"
    rc = main(
        [
            "sweep",
            "--preset",
            "paper-1dof",
            "--set",
            "y0=0.011",
            "--param",
            "omega_ratio=0.99:1:2",
            "--param2",
            "R=0.6:0.65:2",
            "--transient-periods",
            "52",
            "--keep",
            "8",
            "--workers",
            "1",
            "--plot",
            str(png),
        ]
    )
    stdout, _ = capsys.readouterr()
    assert rc == 0
    assert "omega_ratio (2 values) x R (2 values), 4 points" in stdout
    assert "grazing transitions: 0" in stdout
    assert png.is_file()


@pytest.mark.parametrize(
    "argv",
    [
        ["--param", "omega_ratio=0.9:1.1"],
        ["--param", "omega_ratio=0.9:1.1:x"],
        ["--param", "omega_ratio=0.9:1.1:0"],
        ["--param", "nope=0.9:1.1:3"],
        ["--param", "omega_ratio=0.9:1.1:3", "--out", "s.txt"],  # .csv is a table now
        ["--param", "omega_ratio=0.9:1.1:3", "--workers", "2", "--scheduler", "tcp://x:1"],
    ],
)
def test_cli_sweep_errors(argv, capsys):
    rc = main(["sweep", "--preset", "paper-1dof", *argv])
    _, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vibroimpact: error: "), err


# --- the API ------------------------------------------------------------------------------
def test_public_names_stay_importable_from_vibroimpact_sweep():
    for name in (
        "sweep",
        "sweep2d",
        "grazing_transitions",
        "classify_impacts",
        "CLASSIFICATIONS",
        "CHATTER_IMPACTS_PER_PERIOD",
        "GRAZING_SPACINGS",
        "GRAZING_MEASURE",
        "SweepSettings",
        "load_sweep",
    ):
        assert name in sweep_module.__all__ and hasattr(sweep_module, name)
    assert vi.sweep is sweep_module.sweep and vi.sweep2d is sweep_module.sweep2d


def test_the_solver_options_reach_every_point(model):
    """A sweep's points are the runs simulate() makes with the same options and start.

    The last impacts of the kept window equal those of simulate(model, t_end, options=...)
    bit for bit, and differ from a run at the sweep's default tolerances (so the options are
    not ignored).
    """
    opts = vi.SolverOptions(rtol=1e-11, atol=1e-13)
    s = SETTINGS.replace(x0=(0.0002,))
    ds = vi.sweep(model, "omega_ratio", [0.97], workers=1, settings=s, options=opts, progress=False)
    assert ds.attrs["rtol"] == 1e-11 and json.loads(ds.attrs["options"])["atol"] == 1e-13
    point = model.replace(omega_ratio=0.97)
    period = point.system().period
    t_end = (s.transient_periods + s.window) * period
    for options, same in ((opts, True), (sweep_module.DEFAULT_OPTIONS, False)):
        traj = vi.simulate(point, t_end, x0=s.x0, options=options)
        v = traj.impacts.v_minus[traj.impacts.t >= s.transient_periods * period]
        assert np.array_equal(ds.v_minus.values[0], v[-s.keep :]) == same


def test_sweep_settings_defaults_and_replace():
    s = SweepSettings()
    assert (s.transient_periods, s.keep, s.window, s.tol, s.loop, s.engine) == (
        200,
        32,
        32,
        1e-4,
        "on",
        "auto",
    )
    assert s.replace(keep=1).window == 2 and s.replace(periods_kept=5).window == 5
    assert SweepSettings(x0=0.001).x0 == (0.001,) and SweepSettings(v0=np.array([1])).v0 == (1.0,)
    with pytest.raises(ParameterError) as exc:
        s.replace(keep=0)
    assert exc.value.name == "keep"
