"""The command line and its config parsing: JSON output agrees with the API, errors are one line."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tomllib

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.cli import default_t_end, main, simulate_summary
from vibroimpact.config import load_config, parse_set
from vibroimpact.errors import ParameterError
from vibroimpact.sweep import SweepSettings

KEYS = {"status", "message", "t_end", "impacts", "settling_time", "loop_intervals", "parameters"}


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(err: str) -> str:
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vibroimpact: error: ")
    assert "Traceback" not in err
    return lines[0]


# --- parse_set / load_config ----------------------------------------------------------------
def test_parse_set_types():
    got = parse_set(["q=-0.01", "k=2", "s=5e-4", "omega=none", " p = 1 "])
    assert got == {"q": -0.01, "k": 2, "s": 5e-4, "omega": None, "p": 1}
    assert type(got["k"]) is int and type(got["q"]) is float
    assert parse_set(["q=abc"]) == {"q": "abc"}  # left to the model to reject, by name
    assert parse_set([]) == {} and parse_set(None) == {}


@pytest.mark.parametrize("item", ["q", "=1", "q=", "1q=2", "a-b=1"])
def test_parse_set_bad_syntax(item):
    with pytest.raises(ParameterError) as exc:
        parse_set([item])
    assert exc.value.name == "set"


def test_parse_set_twice():
    with pytest.raises(ParameterError) as exc:
        parse_set(["q=1", "q=2"])
    assert exc.value.name == "set"


def write(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_config_preset_with_overrides(tmp_path):
    p = write(tmp_path, 'preset = "paper-1dof"\n[parameters]\nq = -0.01\nk = 2\n')
    assert load_config(p) == vi.preset("paper-1dof", q=-0.01, k=2)


def test_config_model_class(tmp_path):
    p = write(tmp_path, 'model = "TwoDOF"\n[parameters]\nq = -0.05\ns = 0.3\n')
    assert load_config(p) == vi.TwoDOF(q=-0.05, s=0.3)
    p = write(tmp_path, 'model = "OneDOF"\n[parameters]\nomega_ratio = 0.99\nq = -0.01\n')
    assert load_config(p) == vi.OneDOF(omega_ratio=0.99, q=-0.01)


def test_config_unknown_top_level_key(tmp_path):
    p = write(tmp_path, 'preset = "paper-1dof"\nsolver = 1\n')
    with pytest.raises(ParameterError) as exc:
        load_config(p)
    assert exc.value.name == "solver"
    for key in ("preset", "model", "parameters"):
        assert key in str(exc.value)


@pytest.mark.parametrize("base", ['preset = "paper-2dof"', 'model = "TwoDOF"'])
def test_config_unknown_parameter_lists_valid(tmp_path, base):
    p = write(tmp_path, base + "\n[parameters]\nqq = 1.0\n")
    with pytest.raises(ParameterError) as exc:
        load_config(p)
    assert exc.value.name == "qq"
    for name in vi.TwoDOF.parameter_names():
        assert name in str(exc.value)


def test_config_wrong_type_names_parameter(tmp_path):
    p = write(tmp_path, 'preset = "paper-1dof"\n[parameters]\nq = "abc"\n')
    with pytest.raises(ParameterError) as exc:
        load_config(p)
    assert exc.value.name == "q" and "'q'" in str(exc.value)


@pytest.mark.parametrize(
    "text",
    ['preset = "paper-1dof"\nmodel = "OneDOF"\n', "[parameters]\nq = 1.0\n", 'model = "Chain9"'],
)
def test_config_needs_exactly_one_known_base(tmp_path, text):
    with pytest.raises(ParameterError):
        load_config(write(tmp_path, text))


def test_config_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "missing.toml")
    with pytest.raises(tomllib.TOMLDecodeError):
        load_config(write(tmp_path, 'preset = "paper-1dof\n'))


def test_default_t_end():
    assert default_t_end(vi.preset("paper-1dof")) == 150.0
    assert default_t_end(vi.preset("paper-2dof")) == 200.0


# --- simulate ---------------------------------------------------------------------------------
def test_json_matches_api(capsys):
    rc, out, err = run(
        capsys, "simulate", "--preset", "paper-1dof", "--set", "q=-0.01", "--t-end", "20", "--json"
    )
    assert rc == 0 and err == ""
    assert out.count("\n") == 1
    got = json.loads(out)
    assert KEYS <= set(got)
    assert set(got["impacts"]) == {"count", "last"}
    assert set(got["settling_time"]) == {"mu", "per_dof", "names"}

    model = vi.preset("paper-1dof", q=-0.01)
    tr = vi.simulate(model, 20.0)
    assert got["parameters"] == model.parameters()
    assert got["parameters"]["q"] == -0.01  # --set reached the model
    assert got["status"] == tr.status.value == "success"
    assert got["message"] == tr.message
    assert got["t_end"] == tr.t_end == 20.0
    assert got["impacts"]["count"] == len(tr.impacts) > 5
    assert len(got["impacts"]["last"]) == 5
    assert got["impacts"]["last"] == [
        {k: r[k] for k in ("t", "dof", "v_minus", "v_plus")} for r in tr.impacts.rows(last=5)
    ]
    st = tr.settling_time()
    assert got["settling_time"] == {
        "mu": st.mu,
        "per_dof": list(st.per_dof),
        "names": list(st.names),
    }
    assert got["loop_intervals"] == tr.loop_intervals.tolist()
    assert got == json.loads(json.dumps(simulate_summary(tr)))


def test_json_loop_off_and_tolerances(capsys):
    rc, out, _ = run(
        capsys,
        "simulate",
        "--preset",
        "paper-2dof",
        "--t-end",
        "10",
        "--loop",
        "off",
        "--rtol",
        "1e-8",
        "--atol",
        "1e-10",
        "--json",
    )
    assert rc == 0
    got = json.loads(out)
    tr = vi.simulate(vi.preset("paper-2dof"), 10.0, loop="off", rtol=1e-8, atol=1e-10)
    assert got["loop_intervals"] == []
    assert got["impacts"]["count"] == len(tr.impacts)
    assert len(got["settling_time"]["per_dof"]) == 2
    assert all(v is None or isinstance(v, float) for v in got["settling_time"]["per_dof"])


def test_human_summary(capsys):
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--t-end", "10")
    assert rc == 0 and err == ""
    assert "impacts:" in out and "settling time" in out and "success" in out


def test_config_and_set_combine(capsys, tmp_path):
    p = write(tmp_path, 'preset = "paper-1dof"\n[parameters]\nq = -0.02\nk = 2\n')
    rc, out, _ = run(
        capsys, "simulate", "--config", str(p), "--set", "q=-0.01", "--t-end", "10", "--json"
    )
    assert rc == 0
    params = json.loads(out)["parameters"]
    assert params["q"] == -0.01 and params["k"] == 2


def test_out_nc_loads_back(capsys, tmp_path):
    path = tmp_path / "run.nc"
    rc, out, _ = run(
        capsys, "simulate", "--preset", "paper-1dof", "--t-end", "15", "--out", str(path)
    )
    assert rc == 0 and f"wrote {path}" in out
    back = vi.load(path)
    tr = vi.simulate(vi.preset("paper-1dof"), 15.0)
    assert back.model == tr.model
    assert np.array_equal(back.t0, tr.t0) and np.array_equal(back.F, tr.F)
    assert np.array_equal(back.impacts.t, tr.impacts.t)
    t = tr.sample(20)
    assert np.array_equal(back.state(t), tr.state(t))


def test_out_csv_and_plot(capsys, tmp_path):
    rc, out, _ = run(
        capsys,
        "simulate",
        "--preset",
        "paper-1dof",
        "--t-end",
        "10",
        "--out",
        str(tmp_path / "r.csv"),
        "--plot",
        str(tmp_path / "r.png"),
        "--json",
    )
    assert rc == 0
    json.loads(out)  # still exactly one JSON object on stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.png", "r_impacts.csv"]
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


def test_unknown_set_name(capsys):
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--set", "qq=1")
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert "'qq'" in line
    for name in vi.OneDOF.parameter_names():
        assert name in line


def test_bad_value_type(capsys):
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--set", "q=abc")
    assert rc == 2 and out == ""
    assert "'q'" in one_error_line(err)


def test_bad_set_syntax(capsys):
    rc, _, err = run(capsys, "simulate", "--preset", "paper-1dof", "--set", "q")
    assert rc == 2
    assert "'set'" in one_error_line(err)


def test_missing_config_file(capsys, tmp_path):
    rc, out, err = run(capsys, "simulate", "--config", str(tmp_path / "none.toml"))
    assert rc == 2 and out == ""
    assert "none.toml" in one_error_line(err)


def test_unknown_config_key(capsys, tmp_path):
    p = write(tmp_path, 'preset = "paper-1dof"\nsolver = 1\n')
    rc, _, err = run(capsys, "simulate", "--config", str(p))
    assert rc == 2
    line = one_error_line(err)
    assert "solver" in line and "parameters" in line


def test_invalid_toml(capsys, tmp_path):
    rc, _, err = run(capsys, "simulate", "--config", str(write(tmp_path, "preset = \n")))
    assert rc == 2
    assert "TOML" in one_error_line(err)


def test_unknown_preset(capsys):
    rc, _, err = run(capsys, "simulate", "--preset", "paper-3dof")
    assert rc == 2
    assert "paper-1dof" in one_error_line(err)


@pytest.mark.parametrize("name", ["run.txt", "run.xyz.png.bogus"])
def test_bad_out_suffix_fails_before_run(capsys, tmp_path, name):
    rc, _, err = run(capsys, "simulate", "--preset", "paper-1dof", "--out", str(tmp_path / name))
    assert rc == 2
    assert "'out'" in one_error_line(err)
    assert list(tmp_path.iterdir()) == []


def test_out_in_missing_directory(capsys, tmp_path):
    out = tmp_path / "no" / "run.nc"
    rc, _, err = run(capsys, "simulate", "--preset", "paper-1dof", "--out", str(out))
    assert rc == 2
    assert str(tmp_path / "no") in one_error_line(err)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["simulate"],
        ["simulate", "--preset", "paper-1dof", "--config", "x.toml"],
        ["simulate", "--preset", "paper-1dof", "--t-end", "abc"],
        ["simulate", "--preset", "paper-1dof", "--loop", "maybe"],
        ["nosuch"],
    ],
)
def test_usage_errors_are_one_line(capsys, argv):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    one_error_line(err)


def test_invalid_t_end_value(capsys):
    rc, _, err = run(capsys, "simulate", "--preset", "paper-1dof", "--t-end", "-1")
    assert rc == 2
    assert "t_end" in one_error_line(err)


def test_help_exits_zero(capsys):
    rc, out, _ = run(capsys, "simulate", "--help")
    assert rc == 0 and "--preset" in out and "--t-end" in out


def test_installed_console_script(tmp_path):
    exe = shutil.which("vibroimpact") or str(
        __import__("pathlib").Path(sys.executable).parent / "vibroimpact"
    )
    cmd = [exe] if shutil.which(exe) else [sys.executable, "-m", "vibroimpact"]
    ok = subprocess.run(
        [*cmd, "simulate", "--preset", "paper-1dof", "--t-end", "5", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["t_end"] == 5.0
    bad = subprocess.run(
        [sys.executable, "-m", "vibroimpact", "simulate", "--preset", "paper-1dof", "--set", "x=1"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    one_error_line(bad.stderr)


# --- start state ----------------------------------------------------------------------------
def test_simulate_start_state_is_the_apis(capsys):
    # the CLI's --x0/--v0 reach simulate(): same impacts as the API from that start, and a
    # different run from rest (so the options cannot be silently ignored)
    rc, out, _ = run(
        capsys,
        "simulate",
        "--preset",
        "paper-1dof",
        "--t-end",
        "20",
        "--x0",
        "-0.004",
        "--v0",
        "0.03",
        "--json",
    )
    assert rc == 0
    got = json.loads(out)["impacts"]
    model = vi.preset("paper-1dof")
    want = vi.simulate(model, 20.0, x0=[-0.004], v0=[0.03]).impacts
    rest = vi.simulate(model, 20.0).impacts
    assert got["count"] == len(want)
    np.testing.assert_array_equal([r["t"] for r in got["last"]], want.t[-len(got["last"]) :])
    assert not np.array_equal(want.t[: len(rest)], rest.t[: len(want)])


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["--x0", "0.1,abc"], "x0"),
        (["--v0", ""], "v0"),
        (["--x0", "0.001,0.002"], "x0"),  # two values for a 1-DOF model
        (["--x0", "0.01"], "x0"),  # beyond the stop at s = 5e-4
    ],
)
def test_bad_start_states_are_one_line_errors(capsys, argv, name):
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--t-end", "1", *argv)
    assert rc == 2 and out == ""
    assert name in one_error_line(err)


def test_sweep_start_state_is_the_apis(capsys, tmp_path):
    args = ["--transient-periods", "10", "--keep", "4", "--workers", "1", "--json"]
    rc, out, _ = run(
        capsys,
        "sweep",
        "--preset",
        "paper-1dof",
        "--param",
        "omega_ratio=0.9:1.0:2",
        "--x0",
        "0.0002",
        "--v0",
        "0.01",
        "--out",
        str(tmp_path / "s.nc"),
        *args,
    )
    assert rc == 0
    with xr.open_dataset(tmp_path / "s.nc") as f:
        got = f["v_minus"].values
    want = vi.sweep(
        vi.preset("paper-1dof"),
        "omega_ratio",
        [0.9, 1.0],
        settings=SweepSettings(transient_periods=10, keep=4, x0=(0.0002,), v0=(0.01,)),
        workers=1,
        progress=False,
    )
    np.testing.assert_array_equal(got, want["v_minus"].values)
    rest = vi.sweep(
        vi.preset("paper-1dof"),
        "omega_ratio",
        [0.9, 1.0],
        settings=SweepSettings(transient_periods=10, keep=4),
        workers=1,
        progress=False,
    )
    assert not np.array_equal(got, rest["v_minus"].values, equal_nan=True)
    assert json.loads(out)["points"] == 2
