"""Run configs: a TOML file holds everything a run needs; the command line overrides it; unknown
keys are one line naming the file and the key."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import vibroimpact as vi
from vibroimpact.cli import main
from vibroimpact.config import load_run_config
from vibroimpact.errors import ParameterError

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "run_paper_1dof.toml"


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


def write(tmp_path, text, name="run.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_example_run_config_is_the_apis_run(capsys):
    """The shipped example is the paper's supervisor scenario: its run from the shell is the
    API's run with the same settings (loop intervals and impact times bitwise equal)."""
    cfg = load_run_config(EXAMPLE)
    assert cfg.run["loop"] == "supervised" and cfg.run["kicks"] == (vi.Kick(t=100.0, dv=0.005),)
    rc, out, _ = run(capsys, "simulate", "--config", str(EXAMPLE), "--json")
    assert rc == 0
    got = json.loads(out)
    want = vi.simulate(
        vi.preset("paper-1dof", q=-0.01),
        200.0,
        loop="supervised",
        kicks=[vi.Kick(t=100.0, dv=0.005)],
        rtol=1e-10,
        atol=1e-12,
    )
    assert got["loop_intervals"] == want.loop_intervals.tolist()
    assert [r["t"] for r in got["impacts"]["last"]] == want.impacts.t[-5:].tolist()
    assert got["kicks"] == [{"t": 100.0, "dof": 0, "dv": 0.005, "dx": 0.0}]
    assert got["loop"] == "supervised" and got["parameters"]["q"] == -0.01


def test_command_line_overrides_the_file(capsys, tmp_path):
    """--t-end, --loop and --kick replace the file's; the rest of the file still applies."""
    path = write(
        tmp_path,
        'preset = "paper-1dof"\n[parameters]\nq = -0.02\n[run]\nt_end = 50.0\nloop = "on"\n'
        "kicks = [{ t = 20.0, dv = 0.01 }]\nrtol = 1e-9\n[output]\njson = true\n",
    )
    rc, out, _ = run(
        capsys, "simulate", "--config", str(path), "--t-end", "30", "--loop", "off", "--kick",
        "10:0:0.002",
    )  # fmt: skip
    assert rc == 0
    got = json.loads(out)  # [output] json = true: JSON without --json
    assert got["t_end"] == 30.0 and got["loop"] == "off" and got["tolerances"]["rtol"] == 1e-9
    assert got["kicks"] == [{"t": 10.0, "dof": 0, "dv": 0.002, "dx": 0.0}]
    want = vi.simulate(
        vi.preset("paper-1dof", q=-0.02),
        30.0,
        loop="off",
        kicks=[vi.Kick(t=10.0, dv=0.002)],
        rtol=1e-9,
    )
    assert got["impacts"]["count"] == len(want.impacts)
    assert [r["t"] for r in got["impacts"]["last"]] == want.impacts.t[-5:].tolist()


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ("[run]\nt_ned = 1.0\n", "run.t_ned"),
        ("[output]\nouts = 'a.nc'\n", "output.outs"),
        ("[run]\nkicks = [{ t = 1.0, dw = 1.0 }]\n", "run.kicks[0].dw"),
        ("[run]\nt_end = 'long'\n", "run.t_end"),
        ("[run]\nloop = 'sometimes'\n", "run.loop"),
        ("[run]\nengine = 'fast'\n", "run.engine"),
        ("[run]\nstate = { x = 1.0 }\n", "run.state"),
        ("[output]\njson = 'yes'\n", "output.json"),
        ("[solver]\nrtol = 1e-9\n", "solver"),
    ],
)
def test_bad_keys_are_one_line_naming_file_and_key(capsys, tmp_path, table, key):
    path = write(tmp_path, 'preset = "paper-1dof"\n' + table)
    with pytest.raises(ParameterError):
        load_run_config(path)
    rc, out, err = run(capsys, "simulate", "--config", str(path))
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert f"'{key}'" in line and str(path) in line


def test_output_table_writes_the_file(capsys, tmp_path):
    out = tmp_path / "r.nc"
    path = write(tmp_path, f'preset = "paper-1dof"\n[run]\nt_end = 5.0\n[output]\nout = "{out}"\n')
    rc, text, _ = run(capsys, "simulate", "--config", str(path))
    assert rc == 0 and out.exists() and f"wrote {out}" in text
    assert vi.load(out).t_end == 5.0
